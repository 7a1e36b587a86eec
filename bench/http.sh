#!/usr/bin/env bash
# HTTP throughput and tail latency of versor beside a minimal axum handler that returns the same
# JSON (bench/servers/src/bin/http_baseline.rs), measured in the same run with wrk at 64 connections on
# loopback. Prints requests/s, p99 latency, and the versor / baseline ratios.
#
#   bash bench/http.sh [seconds per run, default 10]
#   VERSOR_BENCH_ROUNDS=N (default 3): rounds, each versor then baseline, per operation
#
# VERSOR_BENCH_LOG=FILE keeps versor's log (the access log included) in FILE instead of /dev/null.
# Needs wrk (Debian: apt-get install wrk). Both servers and wrk share this machine's cores, so
# absolute figures depend on the machine; the ratio is the result.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-10}
command -v wrk >/dev/null || { echo "bench/http.sh needs wrk (apt-get install wrk)" >&2; exit 2; }
cargo build --release --quiet --bin versor && cargo build --release --quiet -p versor-bench --bin http_baseline
target=${CARGO_TARGET_DIR:-target}/release
"$target/versor" serve --http-addr 127.0.0.1:18081 >/dev/null 2>"${VERSOR_BENCH_LOG:-/dev/null}" &
v=$!
"$target/http_baseline" 127.0.0.1:18090 >/dev/null 2>&1 &
b=$!
trap 'kill $v $b 2>/dev/null || true' EXIT
sleep 1

lua=$(mktemp --suffix .lua)
run() { # url body -> "rps p99_ms"
  cat >"$lua" <<LUA
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = '$2'
LUA
  wrk -t2 -c64 -d"${secs}s" --latency -s "$lua" "$1" | awk '
    /Requests\/sec/ {rps=$2}
    /^ +99%/ {v=$2; if (v ~ /us$/) {sub(/us/,"",v); v=v/1000} else if (v ~ /ms$/) {sub(/ms/,"",v)} else if (v ~ /s$/) {sub(/s/,"",v); v=v*1000}; p99=v}
    / [0-9]+ requests in/ {}
    /Non-2xx/ {bad=$4}
    END {printf "%s %s %s\n", rps, p99, (bad==""?0:bad)}'
}

multiply='{"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 2, "x": 0, "y": -3.4641016151377544, "z": 0}}'
from_matrix='{"matrix": [[-0.5, 0, -0.8660254037844386], [0, 1, 0], [0.8660254037844386, 0, -0.5]]}'

# Rounds alternate versor and the baseline, so a slow spell of this shared machine (other
# tenants move it by tens of per cent within a minute) falls on both; the median round ratio
# is the result.
rounds=${VERSOR_BENCH_ROUNDS:-3}
printf '%-12s %-6s %-9s %12s %10s %8s\n' op round server req/s p99_ms non2xx
for op in multiply from_matrix; do
  body=${!op}
  ratios=()
  for round in $(seq 1 "$rounds"); do
    read -r vr vp vbad < <(run "http://127.0.0.1:18081/v1/$op" "$body")
    read -r br bp bbad < <(run "http://127.0.0.1:18090/v1/$op" "$body")
    printf '%-12s %-6s %-9s %12s %10s %8s\n' "$op" "$round" versor "$vr" "$vp" "$vbad"
    printf '%-12s %-6s %-9s %12s %10s %8s\n' "$op" "$round" baseline "$br" "$bp" "$bbad"
    ratios+=("$(awk -v a="$vr" -v b="$br" 'BEGIN {printf "%.3f", a/b}')")
  done
  printf '%s\n' "${ratios[@]}" | sort -n | awk -v op="$op" '
    {r[NR]=$1} END {m=(NR%2)?r[(NR+1)/2]:(r[NR/2]+r[NR/2+1])/2;
      printf "%-12s ratio  req/s median %.2f  (rounds: min %.2f, max %.2f; versor/baseline)\n", op, m, r[1], r[NR]}'
done
