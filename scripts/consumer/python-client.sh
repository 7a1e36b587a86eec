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
# The served document, less the batch operations' binary content types (.npy, .npz, raw f64):
# openapi-python-client 0.29.1 warns that it does not support them, and for a body with more
# than one content type it generates code that does not import (NameError: Unset). A Python
# user of the binary forms uses numpy and requests directly (docs/batch.md, checked by
# batch-snippets.sh); the JSON forms are what this generated client is for.
"$VENV/bin/python" - "$HTTP_URL/openapi.json" "$OUT/python/openapi-json-only.json" <<'PY'
import json, sys, urllib.request
doc = json.load(urllib.request.urlopen(sys.argv[1], timeout=30))
for item in doc["paths"].values():
    for op in item.values():
        bodies = [op.get("requestBody", {})] + list(op.get("responses", {}).values())
        for b in bodies:
            content = b.get("content")
            if content and "application/json" in content:
                for media in [m for m in content if m != "application/json"]:
                    del content[media]
json.dump(doc, open(sys.argv[2], "w"))
PY
PATH="$VENV/bin:$PATH" "$VENV/bin/openapi-python-client" generate \
    --path "$OUT/python/openapi-json-only.json" \
    --meta none --output-path "$OUT/python/versor_client" >"$OUT/python/generate.txt" 2>&1
cat "$OUT/python/generate.txt"
warnings=$(grep -ciE 'warning|unable to process' "$OUT/python/generate.txt" || true)
echo "generator warnings: $warnings"
[ "$warnings" -eq 0 ] || { echo "openapi-python-client warned" >&2; exit 1; }

say "the corpus through the generated client"
"$VENV/bin/python" scripts/consumer/test_python_client.py
