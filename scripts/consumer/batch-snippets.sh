#!/usr/bin/env bash
# docs/batch.md's Python examples (HTTP .npy with requests, gRPC bytes with grpcio), run as a
# numpy user would against the release binary, their printed output compared with the page's.
# Its venv: scripts/consumer/batch_requirements.txt (numpy, requests, grpcio, grpcio-tools, scipy).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
BATCH_VENV=${VERSOR_BATCH_VENV:-$ROOT/.venv-batch}
[ -x "$BATCH_VENV/bin/python" ] || "${PYTHON:-python3}" -m venv "$BATCH_VENV"
"$BATCH_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r scripts/consumer/batch_requirements.txt
start_server
stubs=$OUT/batch-python
rm -rf "$stubs"
mkdir -p "$stubs"
"$BATCH_VENV/bin/python" -m grpc_tools.protoc -Iproto --python_out="$stubs" \
    --grpc_python_out="$stubs" proto/versor/v1/versor.proto
python3 scripts/consumer/batch_snippets.py "$BATCH_VENV/bin/python" "$stubs"
