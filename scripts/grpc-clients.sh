#!/usr/bin/env bash
# The gRPC client checks, for .ci/run: buf lint of proto/, then the Python (grpcio) and Node
# (@grpc/grpc-js) client suites against one `versor serve` (both doors: the batch checks compare
# gRPC answers with HTTP ones), which must then stop cleanly on SIGTERM. Needs only Rust,
# Python 3.11 + pip and Node 20 (no system protoc: grpcio-tools and @grpc/proto-loader read the
# protos, buf comes from npm).
#
# Environment:
#   CARGO_TARGET_DIR   where cargo builds (default ./target)
#   VERSOR_BIN         use this versor binary instead of building one
#   VERSOR_GRPC_VENV   the Python virtualenv (default ./.venv-grpc; created when missing)
#   PYTHON             the interpreter that creates it (default python3)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
VENV=${VERSOR_GRPC_VENV:-$ROOT/.venv-grpc}
PYTHON=${PYTHON:-python3}

step() { printf '\n== %s\n' "$*"; }

step "Python environment ($VENV)"
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r clients/python/requirements.txt

step "Node packages (npm ci)"
(cd clients/node && npm ci --no-audit --no-fund --loglevel=error)

step "buf lint proto/"
clients/node/node_modules/.bin/buf lint proto

if [ -z "${VERSOR_BIN:-}" ]; then
    step "cargo build --bin versor"
    cargo build --quiet --bin versor
    VERSOR_BIN=${CARGO_TARGET_DIR:-$ROOT/target}/debug/versor
fi

# Two free ports: gRPC, and HTTP (the batch checks compare the two doors' answers).
read -r PORT HTTP_PORT < <("$VENV/bin/python" -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))')
export VERSOR_GRPC_TARGET=127.0.0.1:$PORT
export VERSOR_HTTP_URL=http://127.0.0.1:$HTTP_PORT
LOG=$(mktemp -t versor-grpc-clients.XXXXXX.log)

step "versor serve (gRPC on $VERSOR_GRPC_TARGET, HTTP on $VERSOR_HTTP_URL, log $LOG)"
"$VERSOR_BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "$VERSOR_GRPC_TARGET" >"$LOG" 2>&1 &
SERVER=$!
stop_server() {
    if kill -0 "$SERVER" 2>/dev/null; then
        kill -TERM "$SERVER"
        wait "$SERVER"
    fi
}
trap 'status=$?; stop_server || true; [ $status -eq 0 ] || cat "$LOG"; exit $status' EXIT

step "Python client suite (pytest clients/python)"
"$VENV/bin/python" -m pytest -q -p no:cacheprovider clients/python

step "Node client suite (node --test)"
(cd clients/node && npm test --silent)

step "SIGTERM drains and stops the server"
kill -TERM "$SERVER"
if ! wait "$SERVER"; then
    echo "versor serve did not exit cleanly after SIGTERM" >&2
    exit 1
fi
trap - EXIT
rm -f "$LOG"
echo "gRPC client checks passed"
