# Shared by the consumer checks (scripts/consumer/*.sh): the release binary, the Python venv,
# and one `versor serve` on two free loopback ports, stopped by a trap.
#
# Environment:
#   VERSOR_BIN             the versor binary (default target/release/versor, built when missing)
#   VERSOR_CONSUMER_VENV   the Python venv (default target/consumer/venv; created when missing)
#   PYTHON                 the interpreter that creates it (default python3)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
OUT=$ROOT/target/consumer
mkdir -p "$OUT"
VENV=${VERSOR_CONSUMER_VENV:-$OUT/venv}
VERSOR_BIN=${VERSOR_BIN:-$ROOT/target/release/versor}

say() { printf -- '-- %s\n' "$*"; }

need_bin() {
    [ -x "$VERSOR_BIN" ] || cargo build --release --locked --bin versor
}

need_venv() {
    # A venv cut short (an interrupted run) has python but no pip: make it again.
    [ -x "$VENV/bin/pip" ] || "${PYTHON:-python3}" -m venv --clear "$VENV"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
        -r scripts/consumer/requirements.txt
}

# Starts `versor serve`; sets HTTP_URL, GRPC_TARGET, SERVER_PID. Needs python3 for the ports.
start_server() {
    need_bin
    local ports
    ports=$(python3 -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))')
    read -r HTTP_PORT GRPC_PORT <<<"$ports"
    HTTP_URL=http://127.0.0.1:$HTTP_PORT
    GRPC_TARGET=127.0.0.1:$GRPC_PORT
    SERVER_LOG=$(mktemp -t versor-consumer.XXXXXX.log)
    "$VERSOR_BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "$GRPC_TARGET" \
        >"$SERVER_LOG" 2>&1 &
    SERVER_PID=$!
    trap 'status=$?; stop_server; [ $status -eq 0 ] || { echo "-- server log (its end)"; tail -n 60 "$SERVER_LOG"; }; rm -f "$SERVER_LOG"; exit $status' EXIT
    for _ in $(seq 1 100); do
        if curl -fsS -o /dev/null "$HTTP_URL/readyz" 2>/dev/null; then
            export HTTP_URL GRPC_TARGET
            export VERSOR_HTTP_URL=$HTTP_URL VERSOR_GRPC_TARGET=$GRPC_TARGET
            return 0
        fi
        sleep 0.1
    done
    echo "versor serve did not become ready on $HTTP_URL" >&2
    return 1
}

stop_server() {
    if [ -n "${SERVER_PID:-}" ] && kill -0 "$SERVER_PID" 2>/dev/null; then
        kill -TERM "$SERVER_PID"
        wait "$SERVER_PID" || true
    fi
}
