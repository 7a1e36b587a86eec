#!/usr/bin/env bash
# The README's gRPC snippets, run as a reader would, and reflection serving comments: Python stubs generated with grpcio-tools
# as the README says (in the gRPC clients' venv, clients/python/requirements.txt), the Node
# snippet from clients/node after npm ci.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
GRPC_VENV=${VERSOR_GRPC_VENV:-$ROOT/.venv-grpc}
[ -x "$GRPC_VENV/bin/python" ] || "${PYTHON:-python3}" -m venv "$GRPC_VENV"
"$GRPC_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r clients/python/requirements.txt
[ -d clients/node/node_modules ] || (cd clients/node && npm ci --no-audit --no-fund --loglevel=error)
start_server
stubs=$OUT/readme-python
rm -rf "$stubs"
mkdir -p "$stubs"
"$GRPC_VENV/bin/python" -m grpc_tools.protoc -Iproto --python_out="$stubs" \
    --grpc_python_out="$stubs" proto/versor/v1/versor.proto
python3 scripts/consumer/readme_snippets.py "$GRPC_VENV/bin/python" "$ROOT/clients/node" "$stubs"
"$GRPC_VENV/bin/python" scripts/consumer/reflection_comments.py
