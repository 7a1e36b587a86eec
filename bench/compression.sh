#!/usr/bin/env bash
# Compression of batch answers against identity on loopback (bench/compression.py): four
# servers, --batch-compression off / fastest / zstd / br, JSON and .npy answers, requests as
# the client with each encoding and with its defaults.
#
#   bash bench/compression.sh [N ...]      (default: 1e4 1e5 1e6; RUNS=5 runs each)
#
# Uses the venv of bench/python_clients.sh (.venv-bench) plus zstandard and brotli, and the
# release binary. Not run by CI.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VERSOR_BENCH_VENV:-.venv-bench}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r bench/python_clients_requirements.txt zstandard==0.25.0 brotli==1.2.1
bin=${CARGO_TARGET_DIR:-target}/release/versor
[ -x "$bin" ] || cargo build --release --locked --quiet --bin versor
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true' EXIT
port=18280
urls=()
for policy in off fastest zstd br; do
    "$bin" serve --http-addr 127.0.0.1:$port --grpc-addr 127.0.0.1:$((port + 1)) \
        --max-body-bytes $((512 * 1024 * 1024)) --max-response-bytes $((512 * 1024 * 1024)) \
        --batch-compression $policy >/dev/null 2>&1 &
    pids+=($!)
    urls+=(http://127.0.0.1:$port)
    port=$((port + 2))
done
for u in "${urls[@]}"; do
    for _ in $(seq 1 100); do
        curl -fsS -o /dev/null "$u/readyz" 2>/dev/null && break
        sleep 0.1
    done
done
uptime
if [ $# -eq 0 ]; then set -- 1e4 1e5 1e6; fi
"$VENV/bin/python" bench/compression.py "${urls[@]}" "$@"
