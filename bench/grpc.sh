#!/usr/bin/env bash
# gRPC throughput and tail latency of versor beside a minimal tonic server that returns the same
# MultiplyResponse without computing (bench/servers/src/bin/grpc_baseline.rs, same proto), measured in the
# same run by bench/servers/src/bin/grpc_load.rs (a tonic client: 64 unary calls always in flight over 4
# HTTP/2 connections on loopback). Prints RPCs/s, p50 and p99 latency and the versor / baseline
# ratios; then rotations/s for 1e6 matrices → quaternions through the unary Convert and through
# ConvertStream (chunks of 50,000).
#
#   bash bench/grpc.sh [seconds per Multiply run, default 10]     ROUNDS=3 N=1000000 by default
#
# The servers and the load generator share this machine's cores (2 on the reference machine):
# absolute figures depend on the machine, the ratio is the result. Do not run it while other
# builds are busy (pgrep rustc): the timings would be garbage.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-10}
N=${N:-1000000}
ROUNDS=${ROUNDS:-3}
cargo build --release --quiet --bin versor
cargo build --release --quiet -p versor-bench --bin grpc_load --bin grpc_baseline
target=${CARGO_TARGET_DIR:-target}/release
busy=$(pgrep -c rustc || true)
if [ "${busy:-0}" -gt 0 ]; then
    echo "warning: $busy rustc processes are running: the timings are not trustworthy" >&2
fi
echo "# machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores shared by servers and load generator" >&2
# 1e6 matrices are a 72 MB message: above the default 64 MiB limit, hence --max-body-bytes.
"$target/versor" serve --http-addr 127.0.0.1:18082 --grpc-addr 127.0.0.1:18083 \
    --max-body-bytes 536870912 --request-timeout-secs 120 >/dev/null 2>&1 &
v=$!
"$target/grpc_baseline" 127.0.0.1:18091 >/dev/null 2>&1 &
b=$!
trap 'kill $v $b 2>/dev/null || true' EXIT
sleep 1
load="$target/grpc_load"

# Rounds alternate versor and baseline, so that a burst of other load on the machine hits both;
# the ratio is of the totals over the rounds (p99: of the worst round of each).
printf '%-10s %-9s %5s %12s %9s %9s %7s\n' rpc server round rpc/s p50_us p99_us errors
vsum=0 bsum=0 vp99max=0 bp99max=0
for round in $(seq "$ROUNDS"); do
    read -r _ _ vr vp50 vp99 verr < <("$load" multiply http://127.0.0.1:18083 --secs "$secs")
    printf '%-10s %-9s %5s %12s %9s %9s %7s\n' Multiply versor "$round" "$vr" "$vp50" "$vp99" "$verr"
    read -r _ _ br bp50 bp99 berr < <("$load" multiply http://127.0.0.1:18091 --secs "$secs")
    printf '%-10s %-9s %5s %12s %9s %9s %7s\n' Multiply baseline "$round" "$br" "$bp50" "$bp99" "$berr"
    vsum=$((vsum + vr)) bsum=$((bsum + br))
    [ "$vp99" -gt "$vp99max" ] && vp99max=$vp99
    [ "$bp99" -gt "$bp99max" ] && bp99max=$bp99
done
awk -v a="$vsum" -v b="$bsum" -v pa="$vp99max" -v pb="$bp99max" \
    'BEGIN {printf "Multiply   ratio versor/baseline: rpc/s %.2f (target >= 0.8), p99 %.2f\n", a/b, pa/pb}'

echo
printf '%-46s %9s %14s\n' path N rotations/s
"$load" convert http://127.0.0.1:18083 --n "$N" | awk '{printf "%-46s %9s %14.3g\n", $2, $3, $4}'
"$load" stream http://127.0.0.1:18083 --n "$N" | awk '{printf "%-46s %9s %14.3g\n", $2, $3, $4}'
