#!/usr/bin/env bash
# schemathesis (PyPI, 4.x) against the real server's /openapi.json: every operation with
# generated valid and invalid requests and all of its checks (no 5xx, answers that match the
# document, problem+json where the document says so, ...). The example count is bounded so
# the step takes about a minute; SCHEMATHESIS_MAX_EXAMPLES raises it for a longer run.
#
# Its own venv (target/consumer/schemathesis-venv): schemathesis pins versions of its own that
# need not agree with the other consumer tools'.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
ST_VENV=${VERSOR_SCHEMATHESIS_VENV:-$OUT/schemathesis-venv}
[ -x "$ST_VENV/bin/pip" ] || "${PYTHON:-python3}" -m venv "$ST_VENV"
"$ST_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r scripts/consumer/schemathesis-requirements.txt
start_server

say "schemathesis $("$ST_VENV/bin/pip" show schemathesis | sed -n 's/^Version: //p') run"
"$ST_VENV/bin/schemathesis" --config-file scripts/consumer/schemathesis.toml \
    run "$HTTP_URL/openapi.json" \
    --checks all \
    --max-examples "${SCHEMATHESIS_MAX_EXAMPLES:-25}" \
    --workers 2 \
    --seed 1 \
    --no-color \
    --report junit --report-dir "$OUT/schemathesis"
