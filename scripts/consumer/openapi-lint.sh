#!/usr/bin/env bash
# The OpenAPI document as validators read it: openapi-spec-validator (PyPI) on the served
# /openapi.json and the committed openapi.yaml, check_openapi.py (PyYAML, examples against
# schemas, links), and `redocly lint` (@redocly/cli 2.77.0) with scripts/consumer/redocly.yaml,
# which must report no error and no warning.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
need_venv
(cd clients/typescript && npm ci --no-audit --no-fund --loglevel=error)
start_server

curl -fsS "$HTTP_URL/openapi.json" -o "$OUT/openapi.json"
say "openapi-spec-validator $("$VENV/bin/pip" show openapi-spec-validator | sed -n 's/^Version: //p')"
"$VENV/bin/openapi-spec-validator" "$OUT/openapi.json" openapi.yaml
say "check_openapi.py"
"$VENV/bin/python" scripts/consumer/check_openapi.py

say "redocly lint ($(clients/typescript/node_modules/.bin/redocly --version 2>/dev/null | tail -1))"
report=$OUT/redocly.txt
status=0
clients/typescript/node_modules/.bin/redocly lint --config scripts/consumer/redocly.yaml \
    --format=summary "$OUT/openapi.json" openapi.yaml >"$report" 2>&1 || status=$?
grep -v -e '^ *║' -e '^ *╔' -e '^ *╚' "$report" | sed '/^$/d'
if [ $status -ne 0 ] || grep -qiE '^(error|warning) ' "$report"; then
    echo "redocly lint reported problems" >&2
    exit 1
fi
echo "openapi checks passed"
