#!/usr/bin/env bash
# From Python, the numpy user's ways to convert N random matrices to quaternions through versor
# (HTTP JSON with requests' defaults, HTTP .npy, HTTP octet-stream, gRPC packed doubles, gRPC
# bytes, ConvertStream) beside scipy in-process, in one run (bench/python_clients.py).
#
#   bash bench/python_clients.sh [N ...]      (default 1e4 1e5 1e6)
#
# Its own venv (.venv-bench, bench/python_clients_requirements.txt) and the release binary
# (built when missing). Not run by CI: it times things. The server runs with a body and message
# limit of 512 MiB, since 1e6 matrices are 72 MB as f64 and 170 MB as JSON (the default limit,
# 64 MiB, holds 8.3e5 matrices in binary form).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VERSOR_BENCH_VENV:-.venv-bench}
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r bench/python_clients_requirements.txt
bin=${CARGO_TARGET_DIR:-target}/release/versor
[ -x "$bin" ] || cargo build --release --quiet --bin versor
stubs=$(mktemp -d)
"$VENV/bin/python" -m grpc_tools.protoc -Iproto --python_out="$stubs" --grpc_python_out="$stubs" \
    proto/versor/v1/versor.proto
"$bin" serve --http-addr 127.0.0.1:18181 --grpc-addr 127.0.0.1:18182 \
    --max-body-bytes $((512 * 1024 * 1024)) --max-response-bytes $((512 * 1024 * 1024)) \
    >/dev/null 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true; rm -rf "$stubs"' EXIT
for _ in $(seq 1 100); do
    curl -fsS -o /dev/null http://127.0.0.1:18181/readyz 2>/dev/null && break
    sleep 0.1
done
"$VENV/bin/python" bench/python_clients.py http://127.0.0.1:18181 127.0.0.1:18182 "$stubs" "$@"
