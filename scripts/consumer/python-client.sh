#!/usr/bin/env bash
# openapi-python-client (PyPI) generates a client from the served document, with no warning;
# test_python_client.py then runs the lecture's examples and a valid and an invalid vector per
# operation through its typed functions against the real server.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
need_venv
start_server

say "openapi-python-client $("$VENV/bin/pip" show openapi-python-client | sed -n 's/^Version: //p') generate"
rm -rf "$OUT/python/versor_client"
mkdir -p "$OUT/python"
# The venv's bin on PATH: the generator formats its output with the ruff it installs.
PATH="$VENV/bin:$PATH" "$VENV/bin/openapi-python-client" generate --url "$HTTP_URL/openapi.json" \
    --meta none --output-path "$OUT/python/versor_client" >"$OUT/python/generate.txt" 2>&1
cat "$OUT/python/generate.txt"
warnings=$(grep -ciE 'warning|unable to process' "$OUT/python/generate.txt" || true)
echo "generator warnings: $warnings"
[ "$warnings" -eq 0 ] || { echo "openapi-python-client warned" >&2; exit 1; }

say "the corpus through the generated client"
"$VENV/bin/python" scripts/consumer/test_python_client.py
