#!/usr/bin/env bash
# Python grpcio over TLS and mTLS against the release binary, for .ci/run: openssl makes a CA,
# a server certificate for localhost, a client CA with one client certificate, and an unrelated
# CA; `versor serve --tls-cert --tls-key --tls-client-ca` runs; scripts/tls/grpcio_tls.py checks
# that the good client connects and the others are refused. About 10 s when the venv exists.
#
# Environment:
#   VERSOR_BIN         the versor binary (default target/release/versor, built when missing)
#   VERSOR_GRPC_VENV   the Python virtualenv with grpcio (default ./.venv-grpc, as
#                      scripts/grpc-clients.sh makes it; created when missing)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
VENV=${VERSOR_GRPC_VENV:-$ROOT/.venv-grpc}
BIN=${VERSOR_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/versor}
[ -x "$BIN" ] || cargo build --quiet --release --locked --bin versor
if [ ! -x "$VENV/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r clients/python/requirements.txt

DIR=$(mktemp -d -t versor-tls.XXXXXX)
LOG=$DIR/versor.log
cleanup() {
    status=$?
    if [ -n "${SERVER:-}" ] && kill -0 "$SERVER" 2>/dev/null; then
        kill -TERM "$SERVER"
        wait "$SERVER" || true
    fi
    [ $status -eq 0 ] || cat "$LOG" 2>/dev/null || true
    rm -rf "$DIR"
    exit $status
}
trap cleanup EXIT

cd "$DIR"
ca() { # name subject
    openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 2 \
        -subj "/CN=$2" -keyout "$1.key" -out "$1.pem" 2>/dev/null
}
leaf() { # name ca subject
    openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj "/CN=$3" \
        -keyout "$1.key" -out "$1.csr" 2>/dev/null
    printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\n' >"$1.ext"
    openssl x509 -req -in "$1.csr" -CA "$2.pem" -CAkey "$2.key" -CAcreateserial -days 2 \
        -extfile "$1.ext" -out "$1.pem" 2>/dev/null
}
ca ca "versor test CA"
ca client-ca "versor client CA"
ca other-ca "unrelated CA"
leaf server ca "versor"
leaf client client-ca "a client"
cd "$ROOT"

read -r PORT HTTP_PORT < <("$VENV/bin/python" -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))')
"$BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$PORT" \
    --tls-cert "$DIR/server.pem" --tls-key "$DIR/server.key" \
    --tls-client-ca "$DIR/client-ca.pem" >"$LOG" 2>&1 &
SERVER=$!
for _ in $(seq 100); do
    grep -q "gRPC listening" "$LOG" && break
    sleep 0.1
done
"$VENV/bin/python" scripts/tls/grpcio_tls.py "127.0.0.1:$PORT" "$DIR"
