#!/usr/bin/env bash
# The scale-out test (issue 17): three `versor serve` instances on loopback behind Debian's nginx
# (HTTP proxy_pass with keepalive upstreams, gRPC grpc_pass), plus grpcio's client-side
# round_robin over the three gRPC addresses. Checks, in order:
#   1. `versor conformance` passes through nginx over HTTP and gRPC;
#   2. throughput direct to one instance vs through nginx to three (wrk, grpcio), peak memory;
#   3. a rolling restart under load (SIGTERM one instance at a time, restart, wait healthy):
#      zero failed requests through nginx (HTTP) and with the published retry policy (gRPC);
#   4. one instance SIGKILLed mid-load, restarted 5 s later: the same targets, except that gRPC
#      may lose at most 2 calls there (a call already being answered cannot be retried).
# Failed requests are counted, never hidden: the figures go to $OUT/results.json and the log,
# and the script fails when a zero target is missed. Every load is bounded (seconds and
# connections below); all traffic is on 127.0.0.1. About 90 s.
#
# Needs: nginx and wrk (Debian), Python 3.11 (a venv with deploy/requirements.txt is created).
# Environment:
#   VERSOR_BIN   the versor binary (default target/release/versor, built when missing)
#   DEPLOY_VENV  the Python venv (default target/deploy-venv)
#   OUT          where logs and results go (default target/scale-out)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
BIN=${VERSOR_BIN:-$ROOT/target/release/versor}
VENV=${DEPLOY_VENV:-$ROOT/target/deploy-venv}
OUT=${OUT:-$ROOT/target/scale-out}
CONNS=16        # wrk connections (HTTP) per load
WORKERS=8       # grpcio threads per gRPC load
SVC_CONFIG=$ROOT/deploy/grpc-service-config.json

say() { printf '\n-- %s\n' "$*"; }
[ -x "$BIN" ] || cargo build --release --locked --bin versor
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/pip" install --quiet --disable-pip-version-check -r deploy/requirements.txt
PY=$VENV/bin/python

rm -rf "$OUT" && mkdir -p "$OUT"/{body,proxy,fastcgi,uwsgi,scgi}
read -r NH NG DH DG H1 H2 H3 G1 G2 G3 < <("$PY" -c '
import socket
ss = [socket.socket() for _ in range(10)]
for s in ss: s.bind(("127.0.0.1", 0))
print(*[s.getsockname()[1] for s in ss])')
HTTP=(0 "$H1" "$H2" "$H3")
GRPC=(0 "$G1" "$G2" "$G3")
PIDS=(0 0 0 0)
NGINX_PID=

cleanup() {
    for i in 1 2 3; do
        [ "${PIDS[$i]}" != 0 ] && kill "${PIDS[$i]}" 2>/dev/null || true
    done
    [ -n "$NGINX_PID" ] && kill "$NGINX_PID" 2>/dev/null || true
    wait 2>/dev/null || true
}
trap cleanup EXIT

start() { # start instance $1 and wait until both doors answer healthy (at most 10 s)
    local i=$1
    "$BIN" serve --http-addr "127.0.0.1:${HTTP[$i]}" --grpc-addr "127.0.0.1:${GRPC[$i]}" \
        >>"$OUT/versor-$i.log" 2>&1 &
    PIDS[i]=$!
    for _ in $(seq 100); do
        if "$BIN" health --http "127.0.0.1:${HTTP[$i]}" --grpc "127.0.0.1:${GRPC[$i]}" \
            --timeout 1 >/dev/null 2>&1; then return 0; fi
        sleep 0.1
    done
    echo "instance $i did not become healthy" >&2
    return 1
}

now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }

for i in 1 2 3; do start "$i"; done
sed -e "s|@DIR@|$OUT|g" -e "s|@NH@|$NH|" -e "s|@NG@|$NG|" -e "s|@DH@|$DH|" -e "s|@DG@|$DG|" \
    -e "s|@H1@|$H1|" -e "s|@H2@|$H2|" -e "s|@H3@|$H3|" \
    -e "s|@G1@|$G1|" -e "s|@G2@|$G2|" -e "s|@G3@|$G3|" deploy/nginx.conf.in >"$OUT/nginx.conf"
nginx -p "$OUT" -c "$OUT/nginx.conf" -g 'daemon off;' 2>>"$OUT/error.log" &
NGINX_PID=$!
for _ in $(seq 50); do
    "$BIN" health --http "127.0.0.1:$NH" --grpc "127.0.0.1:$NG" --timeout 1 >/dev/null 2>&1 && break
    sleep 0.1
done
RR_TARGET="ipv4:127.0.0.1:$G1,127.0.0.1:$G2,127.0.0.1:$G3"

# nginx's defaults (keepalive_requests 1000): the gRPC run gets a GOAWAY every 1000 calls, and
# the runner must retry what they refuse; "errored" must still be 0 (the exit status says so).
say "1. conformance through nginx with its defaults (HTTP :$DH, gRPC :$DG)"
if ! "$BIN" conformance --http "http://127.0.0.1:$DH" --grpc "127.0.0.1:$DG" \
    >"$OUT/conformance.txt" 2>&1; then
    grep -v '^ *ok\|^PASS\|^  *[0-9]* passed' "$OUT/conformance.txt" | head -n 60
    echo "scale-out: 0 passed, 1 failed (conformance through nginx)"
    exit 1
fi
tail -n 3 "$OUT/conformance.txt"

# Load helpers: each prints one JSON line (wrk through its done() hook).
http_load() { # URL SECONDS
    wrk -t2 -c"$CONNS" -d"$2"s --timeout 5s -s deploy/wrk-mixed.lua "$1" | sed -n 's/^WRK_JSON //p'
}
grpc_load() { # TARGET SECONDS [service config]
    "$PY" deploy/grpc_load.py --target "$1" --seconds "$2" --workers "$WORKERS" \
        ${3:+--service-config "$3"}
}
# Requests per instance in the access log since line $1: "door instance count" per line; a
# request retried elsewhere counts for the instance that answered (the last in the list).
spread() {
    tail -n +"$(( $1 + 1 ))" "$OUT/access.log" |
        awk '{ n = split($0, f, /[ ,]+/); door = (f[1] == '"$NH"') ? "http" : "grpc";
               c[door " " f[n-1]]++; if (n > 3) r[door]++ }
             END { for (k in c) print k, c[k]; for (d in r) print d, "retried", r[d] }' | sort
}
lines() { wc -l <"$OUT/access.log"; }

say "2. throughput: direct to one instance vs through nginx to three (5 s each)"
DIRECT_HTTP=$(http_load "http://127.0.0.1:$H1" 5)
NGINX_HTTP=$(http_load "http://127.0.0.1:$NH" 5)
DIRECT_GRPC=$(grpc_load "127.0.0.1:$G1" 5)
NGINX_GRPC=$(grpc_load "127.0.0.1:$NG" 5)
RR_GRPC=$(grpc_load "$RR_TARGET" 5 "$SVC_CONFIG")
printf 'HTTP direct %s\nHTTP nginx  %s\ngRPC direct %s\ngRPC nginx  %s\ngRPC round_robin %s\n' \
    "$DIRECT_HTTP" "$NGINX_HTTP" "$DIRECT_GRPC" "$NGINX_GRPC" "$RR_GRPC"
PEAK_RSS_KB=$(for i in 1 2 3; do awk '/VmHWM/ {print $2}' "/proc/${PIDS[$i]}/status"; done |
    sort -n | tail -n 1)
echo "peak RSS of an instance: ${PEAK_RSS_KB} kB"

# Four loads at once for $1 seconds (HTTP via nginx; gRPC via nginx without client retries, so
# only nginx's own retries count; gRPC round_robin, and gRPC via nginx, with the published retry
# policy) while the function named $2 disrupts the instances; results in $OUT/$3-*.json.
under_load() {
    local secs=$1 disrupt=$2 tag=$3 from
    from=$(lines)
    http_load "http://127.0.0.1:$NH" "$secs" >"$OUT/$tag-http.json" &
    local p1=$!
    grpc_load "127.0.0.1:$NG" "$secs" >"$OUT/$tag-grpc-nginx.json" &
    local p2=$!
    grpc_load "$RR_TARGET" "$secs" "$SVC_CONFIG" >"$OUT/$tag-grpc-rr.json" &
    local p3=$!
    grpc_load "127.0.0.1:$NG" "$secs" "$SVC_CONFIG" >"$OUT/$tag-grpc-nginx-retry.json" &
    local p4=$!
    "$disrupt"
    wait "$p1" "$p2" "$p3" "$p4"
    spread "$from" >"$OUT/$tag-spread.txt"
    printf '%s: HTTP via nginx %s\n' "$tag" "$(cat "$OUT/$tag-http.json")"
    printf '%s: gRPC via nginx, no client retries %s\n' "$tag" "$(cat "$OUT/$tag-grpc-nginx.json")"
    printf '%s: gRPC round_robin + retry policy %s\n' "$tag" "$(cat "$OUT/$tag-grpc-rr.json")"
    printf '%s: gRPC via nginx + retry policy %s\n' "$tag" "$(cat "$OUT/$tag-grpc-nginx-retry.json")"
    echo "$tag: requests per instance (from nginx's access log):"
    sed 's/^/    /' "$OUT/$tag-spread.txt"
}

DRAINS=()
rolling() {
    sleep 4
    for i in 1 2 3; do
        local t0 t1
        t0=$(now)
        kill -TERM "${PIDS[$i]}"
        wait "${PIDS[$i]}" || true
        t1=$(now)
        DRAINS+=("$(secs "$t0" "$t1")")
        start "$i"
        echo "instance $i: SIGTERM, exited after ${DRAINS[-1]} s, restarted healthy after $(secs "$t0" "$(now)") s"
        sleep 3
    done
}
sigkill() {
    sleep 4
    kill -KILL "${PIDS[2]}"
    wait "${PIDS[2]}" 2>/dev/null || true
    echo "instance 2: SIGKILL"
    sleep 5
    start 2
    echo "instance 2: restarted healthy"
}

say "3. rolling restart under load (30 s, HTTP $CONNS connections + 3 x $WORKERS gRPC workers)"
under_load 30 rolling rolling
say "4. SIGKILL of instance 2 under load (15 s)"
under_load 15 sigkill sigkill

failed() { "$PY" -c 'import json,sys; d=json.load(open(sys.argv[1]))
print(d["failed"] if "failed" in d else d["non_2xx"]+d["connect"]+d["read"]+d["write"]+d["timeout"])' "$1"; }
RESULT=0 PASSED=0 FAILED=0
for tag in rolling sigkill; do
    for load in http grpc-nginx grpc-rr grpc-nginx-retry; do
        n=$(failed "$OUT/$tag-$load.json")
        echo "$tag $load: $n failed"
        # The targets of issue 17: zero for HTTP through nginx and for gRPC with the retry
        # policy. gRPC through nginx without client retries is measured, not required.
        if [ "$load" = grpc-nginx ]; then continue; fi
        # Except one case: a gRPC call whose answer had begun when its instance was SIGKILLed is
        # committed, and gRPC's retry policy never retries a committed call, so zero cannot be
        # promised there. At most 2 (seen: 0 or 1 a run; 2-6 without retries), so a policy that
        # does not retry still fails the check.
        allowed=0
        if [ "$tag" = sigkill ] && [ "$load" != http ]; then allowed=2; fi
        if [ "$n" -le "$allowed" ]; then PASSED=$((PASSED + 1)); else FAILED=$((FAILED + 1)) RESULT=1; fi
    done
done
"$PY" - "$OUT" "${DRAINS[*]}" "$PEAK_RSS_KB" <<EOF >"$OUT/results.json"
import json, sys
out, drains, rss = sys.argv[1], sys.argv[2].split(), int(sys.argv[3])
load = lambda name: json.load(open(f"{out}/{name}.json"))
print(json.dumps({
    "throughput": {"http_direct": $DIRECT_HTTP, "http_nginx": $NGINX_HTTP,
                   "grpc_direct": $DIRECT_GRPC, "grpc_nginx": $NGINX_GRPC,
                   "grpc_round_robin": $RR_GRPC},
    "peak_rss_kb": rss, "drain_seconds": [float(d) for d in drains],
    **{f"{t}_{l}": load(f"{t}-{l}") for t in ("rolling", "sigkill")
       for l in ("http", "grpc-nginx", "grpc-rr", "grpc-nginx-retry")},
    **{f"{t}_spread": open(f"{out}/{t}-spread.txt").read().splitlines()
       for t in ("rolling", "sigkill")},
}, indent=1))
EOF
echo "results: $OUT/results.json"
# Conformance (1.) already passed, or set -e would have stopped the script.
echo "scale-out: $((PASSED + 1)) passed, $FAILED failed"
exit "$RESULT"
