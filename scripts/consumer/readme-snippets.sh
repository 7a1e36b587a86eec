#!/usr/bin/env bash
# The README's gRPC snippets, run as a reader would, and reflection serving comments. The
# Python quick start runs its own commands (a venv, grpcio-tools stubs) in a fresh folder
# outside the clone (readme_snippets.py); the Node snippet runs from clients/node after npm ci;
# reflection_comments.py uses the gRPC clients' venv (clients/python/requirements.txt).
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
GRPC_VENV=${VERSOR_GRPC_VENV:-$ROOT/.venv-grpc}
[ -x "$GRPC_VENV/bin/python" ] || "${PYTHON:-python3}" -m venv "$GRPC_VENV"
"$GRPC_VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r clients/python/requirements.txt
[ -d clients/node/node_modules ] || (cd clients/node && npm ci --no-audit --no-fund --loglevel=error)
start_server
python3 scripts/consumer/readme_snippets.py "$ROOT/clients/node"
"$GRPC_VENV/bin/python" scripts/consumer/reflection_comments.py
