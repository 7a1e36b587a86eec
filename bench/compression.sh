#!/usr/bin/env bash
# gzip against identity for batch answers on loopback (bench/compression.py): three servers,
# --batch-compression off / fastest / default, JSON and .npy answers, curl and requests.
#
#   bash bench/compression.sh [N, default 1e5]
#
# Uses the venv of bench/python_clients.sh (.venv-bench) and the release binary. Not run by CI.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VERSOR_BENCH_VENV:-.venv-bench}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r bench/python_clients_requirements.txt
bin=${CARGO_TARGET_DIR:-target}/release/versor
[ -x "$bin" ] || cargo build --release --quiet --bin versor
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true' EXIT
port=18280
for policy in off fastest default; do
    "$bin" serve --http-addr 127.0.0.1:$port --grpc-addr 127.0.0.1:$((port + 1)) \
        --max-body-bytes $((512 * 1024 * 1024)) --batch-compression $policy >/dev/null 2>&1 &
    pids+=($!)
    port=$((port + 2))
done
for p in 18280 18282 18284; do
    for _ in $(seq 1 100); do
        curl -fsS -o /dev/null http://127.0.0.1:$p/readyz 2>/dev/null && break
        sleep 0.1
    done
done
"$VENV/bin/python" bench/compression.py "${1:-1e5}" http://127.0.0.1:18280 \
    http://127.0.0.1:18282 http://127.0.0.1:18284
