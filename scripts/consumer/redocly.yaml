# redocly lint rules for openapi.yaml (scripts/consumer/openapi-lint.sh): the recommended set,
# with two rules off for stated reasons. Everything else in `recommended` is an error or a
# warning as Redocly ships it, and the check fails on either (--max-problems 0 is not used:
# `lint` exits non-zero on errors, and the script fails on any warning too).
extends:
  - recommended
rules:
  # versor has no authentication: it listens on loopback by default and is meant to sit behind
  # the deployment's own gateway. An empty security requirement would only restate that.
  security-defined: off
  # Each operation's request examples include, after the valid ones, invalid vectors of the
  # corpus (a quaternion sent as an array, a missing field) with the problem+json they get.
  # Those examples break the schema on purpose. The valid examples and the 200 examples are
  # checked against their schemas by scripts/consumer/check_openapi.py instead.
  no-invalid-media-type-examples: off
  # Stricter than recommended:
  operation-4xx-response: error
  operation-operationId: error
  operation-summary: error
  tag-description: error
  info-license-strict: error
  no-server-example.com: error
