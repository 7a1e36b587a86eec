#!/usr/bin/env bash
# Shedding large bodies (issue 14, item 6): `versor serve --max-concurrency 8` and 256
# connections posting a ~187 kB `convert` body. Most requests are shed with 503 `overloaded`;
# the target is that every client gets its status: 0 socket errors (connect, read, write,
# timeout) in wrk's report.
#
#   bash scripts/soak/shed.sh                    # 20 s
#   SOAK_SECS=60 bash scripts/soak/shed.sh
#
# Needs wrk (apt-get install -y wrk), curl and python3; builds target/release/versor when
# missing. Exits 1 when wrk reports socket errors.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
BIN=${VERSOR_BIN:-target/release/versor}
SECS=${SOAK_SECS:-20}
CONNS=${SOAK_CONNECTIONS:-256}
command -v wrk >/dev/null || { echo "wrk is missing: apt-get install -y wrk" >&2; exit 2; }
[ -x "$BIN" ] || cargo build --release --locked --bin versor
WORK=$(mktemp -d -t versor-shed.XXXXXX)
read -r HTTP_PORT GRPC_PORT < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1", 0)) for x in s]
print(*(x.getsockname()[1] for x in s))')
URL=http://127.0.0.1:$HTTP_PORT
"$BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" \
    --max-concurrency 8 >"$WORK/server.log" 2>&1 &
PID=$!
trap 'kill -TERM $PID 2>/dev/null; wait $PID 2>/dev/null; rm -rf "$WORK"' EXIT
for _ in $(seq 1 100); do curl -fsS -o /dev/null "$URL/readyz" 2>/dev/null && break; sleep 0.1; done
python3 - "$WORK/body.json" <<'PY'
import json, math, sys
# 2,500 unit quaternions to matrices: about 187 kB of JSON.
data = []
for i in range(2500):
    a = 0.001 * i
    data += [math.cos(a), math.sin(a), 0.0, 0.0]
json.dump({"from": "quaternion", "to": "matrix", "data": data}, open(sys.argv[1], "w"))
PY
cat >"$WORK/post.lua" <<LUA
local f = io.open("$WORK/body.json", "rb")
wrk.method = "POST"
wrk.body = f:read("*a")
f:close()
wrk.headers["Content-Type"] = "application/json"
LUA
echo "body: $(stat -c %s "$WORK/body.json") bytes, $CONNS connections, --max-concurrency 8, $SECS s"
wrk -t2 -c"$CONNS" -d"${SECS}s" --timeout 10s -s "$WORK/post.lua" "$URL/v1/convert" | tee "$WORK/wrk.txt"
if grep -q 'Socket errors' "$WORK/wrk.txt"; then
    echo "socket errors: $(grep 'Socket errors' "$WORK/wrk.txt")"
    exit 1
fi
echo "socket errors: 0"
