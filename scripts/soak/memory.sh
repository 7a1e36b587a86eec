#!/usr/bin/env bash
# Memory under heavy load (issue 14, item 1): the resident set (RSS) of the release binary
# idle, at its peak during `convert` of 10^4 matrices per request from 64 connections, and
# 10 s after the load stops. The target: the peak bounded by the memory budget
# (--max-inflight-bytes, default 1 GiB), and 10 s after the load at most twice the idle RSS.
#
#   bash scripts/soak/memory.sh                  # 25 s of load, 64 connections
#   SOAK_SECS=120 SOAK_CONNECTIONS=256 bash scripts/soak/memory.sh
#
# Needs wrk (apt-get install -y wrk), curl and python3; builds target/release/versor when
# missing. Extra `versor serve` flags go in VERSOR_SERVE_ARGS. Prints one line per figure and
# exits 1 when a target is missed.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
BIN=${VERSOR_BIN:-target/release/versor}
SECS=${SOAK_SECS:-25}
CONNS=${SOAK_CONNECTIONS:-64}
ITEMS=${SOAK_ITEMS:-10000}
command -v wrk >/dev/null || { echo "wrk is missing: apt-get install -y wrk" >&2; exit 2; }
[ -x "$BIN" ] || cargo build --release --locked --bin versor
WORK=$(mktemp -d -t versor-soak.XXXXXX)
read -r HTTP_PORT GRPC_PORT < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1", 0)) for x in s]
print(*(x.getsockname()[1] for x in s))')
URL=http://127.0.0.1:$HTTP_PORT
# shellcheck disable=SC2086
"$BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" \
    ${VERSOR_SERVE_ARGS:-} >"$WORK/server.log" 2>&1 &
PID=$!
trap 'kill -TERM $PID 2>/dev/null; wait $PID 2>/dev/null; rm -rf "$WORK"' EXIT
for _ in $(seq 1 100); do curl -fsS -o /dev/null "$URL/readyz" 2>/dev/null && break; sleep 0.1; done

rss_mib() { awk '/^VmRSS:/ {printf "%.1f", $2 / 1024}' "/proc/$PID/status"; }

# The request: ITEMS random rotation matrices, made by the server itself (random, then
# convert to matrices), so every item is a valid rotation.
curl -fsS "$URL/v1/random" -H 'content-type: application/json' \
    -d "{\"seed\": 14, \"count\": $ITEMS}" >"$WORK/random.json"
python3 - "$WORK" <<'PY'
import json, sys
work = sys.argv[1]
qs = json.load(open(f"{work}/random.json"))["quaternions"]
flat = [c for q in qs for c in (q["w"], q["x"], q["y"], q["z"])]
json.dump({"from": "quaternion", "to": "matrix", "data": flat}, open(f"{work}/q.json", "w"))
PY
curl -fsS "$URL/v1/convert" -H 'content-type: application/json' -d @"$WORK/q.json" \
    | python3 -c 'import json,sys; d=json.load(sys.stdin)["data"]; json.dump({"from": "matrix", "to": "quaternion", "data": d}, open(sys.argv[1], "w"))' "$WORK/body.json"
BODY_BYTES=$(stat -c %s "$WORK/body.json")
cat >"$WORK/post.lua" <<LUA
local f = io.open("$WORK/body.json", "rb")
wrk.method = "POST"
wrk.body = f:read("*a")
f:close()
wrk.headers["Content-Type"] = "application/json"
LUA

sleep 1
IDLE=$(rss_mib)
PEAK=$IDLE
wrk -t2 -c"$CONNS" -d"${SECS}s" --timeout 30s -s "$WORK/post.lua" "$URL/v1/convert" \
    >"$WORK/wrk.txt" 2>&1 &
WRK=$!
while kill -0 $WRK 2>/dev/null; do
    now=$(rss_mib)
    PEAK=$(python3 -c "print(max($PEAK, $now))")
    sleep 0.25
done
wait $WRK || true
sleep 10
AFTER=$(rss_mib)
echo "body: $BODY_BYTES bytes ($ITEMS matrices), $CONNS connections, $SECS s"
grep -E 'Requests/sec|requests in|Non-2xx|Socket errors' "$WORK/wrk.txt" || true
echo "rss idle: $IDLE MiB"
echo "rss peak: $PEAK MiB"
echo "rss 10 s after: $AFTER MiB"
python3 -c "
idle, peak, after = $IDLE, $PEAK, $AFTER
ok = after <= 2 * idle and peak <= 1024 + idle
print('after/idle: %.2f (target <= 2); peak %s the 1 GiB budget' % (after / idle, 'within' if peak <= 1024 + idle else 'OVER'))
raise SystemExit(0 if ok else 1)"
