#!/usr/bin/env bash
# Starts versor on loopback ports and runs the corpus against it: with `versor conformance`
# (the Rust runner, over HTTP and over gRPC) and with vectors/gen/run.py (the standard-library
# Python example runner from docs/conformance.md). Both must pass.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${CARGO_TARGET_DIR:-target}/debug/versor"
[ -x "$bin" ] || cargo build --locked --bin versor
port=${VERSOR_CI_HTTP_PORT:-18480}
grpc_port=${VERSOR_CI_GRPC_PORT:-18481}
url="http://127.0.0.1:$port"
log=$(mktemp)
"$bin" serve --http-addr "127.0.0.1:$port" --grpc-addr "127.0.0.1:$grpc_port" >"$log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  if python3 -c "import urllib.request,sys; urllib.request.urlopen('$url/readyz', timeout=1)" 2>/dev/null; then break; fi
  sleep 0.1
done
"$bin" conformance --http "$url" --grpc "127.0.0.1:$grpc_port"
python3 vectors/gen/run.py --url "$url"
kill -TERM "$pid"
wait "$pid"
echo "server drained and exited cleanly on SIGTERM"
trap - EXIT
