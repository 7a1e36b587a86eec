# Shared by scripts/operate/*.sh: the release binary, free loopback ports, one `versor serve`
# with extra flags, stopped by a trap.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
VERSOR_BIN=${VERSOR_BIN:-$ROOT/target/release/versor}
OUT=$ROOT/target/operate
mkdir -p "$OUT"
PIDS=()
trap 'status=$?; for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; [ $status -eq 0 ] || { [ -f "$OUT/server.log" ] && tail -50 "$OUT/server.log"; }; exit $status' EXIT

say() { printf -- '-- %s\n' "$*"; }

# free_ports N: N loopback ports free a moment ago, on one line.
free_ports() {
    python3 -c '
import socket, sys
socks = [socket.socket() for _ in range(int(sys.argv[1]))]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))' "$1"
}

# start_versor FLAGS...: sets HTTP_URL and GRPC_TARGET, waits for /readyz.
start_versor() {
    [ -x "$VERSOR_BIN" ] || cargo build --release --locked --bin versor
    local hp gp
    read -r hp gp < <(free_ports 2)
    HTTP_URL=http://127.0.0.1:$hp
    GRPC_TARGET=127.0.0.1:$gp
    "$VERSOR_BIN" serve --http-addr "127.0.0.1:$hp" --grpc-addr "$GRPC_TARGET" "$@" \
        >"$OUT/server.log" 2>&1 &
    PIDS+=($!)
    for _ in $(seq 1 100); do
        curl -fsS -o /dev/null "$HTTP_URL/readyz" 2>/dev/null && return 0
        sleep 0.1
    done
    echo "versor serve did not become ready on $HTTP_URL" >&2
    return 1
}
