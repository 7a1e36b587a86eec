#!/usr/bin/env bash
# Every benchmark of the batch engine in one go (docs/performance.md):
#   1. the core (benches/batch.rs, divan): versor single-thread and on all cores, and the
#      data-movement floor, N = 1e3 … 1e7; then benches/ratio.rs, the floor ratios measured
#      with kernel and floor interleaved;
#   2. scipy.spatial.transform.Rotation on the same conversions (bench/scipy_bench.py), and
#      nalgebra and glam beside versor in one process (bench/peers, a separate crate so that
#      `cargo test` never builds them);
#   3. end to end: 1e6 matrices through POST /v1/convert over HTTP JSON, beside scipy
#      in-process (bench/http_e2e.py); the server is started here with --max-body-bytes raised
#      to 512 MiB (the default 64 MiB is below the ~170 MB body of 1e6 matrices);
#   4. gRPC end to end: the same 1e6 matrices through versor.v1.VersorService/Convert (one
#      unary message of 72 MB, packed doubles) and through ConvertStream (chunks of 50,000), by
#      bench/servers/src/bin/grpc_load.rs against the same server (bench/grpc.sh has the Multiply RPC rate).
# then prints the tables with the ratios (bench/report.py).
#
#   bench/compare.sh            SAMPLES=15 by default (divan samples per benchmark)
#
# Do not run it while other builds are busy (pgrep rustc): the timings would be garbage.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$ROOT/target}
PY=${PY:-$ROOT/.venv/bin/python}
SAMPLES=${SAMPLES:-15}
E2E_N=${E2E_N:-1000000}
if [ ! -x "$PY" ]; then
    python3 -m venv .venv && .venv/bin/pip install -q -r vectors/gen/requirements.txt
fi
cargo build -q --release --bin versor
cargo build -q --release -p versor-bench --bin grpc_load
cargo bench -q --bench batch --no-run
cargo bench -q --bench ratio --no-run
# The peers crate has its own lockfile; its own target dir keeps it from rebuilding ours.
PEERS_TARGET=$CARGO_TARGET_DIR/peers
CARGO_TARGET_DIR=$PEERS_TARGET cargo build -q --release --manifest-path bench/peers/Cargo.toml
busy=$(pgrep -c rustc || true)
if [ "${busy:-0}" -gt 0 ]; then
    echo "warning: $busy rustc processes are running: the timings are not trustworthy" >&2
fi
OUT=$(mktemp -d)
echo "# machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem/{print $2}') GiB" >&2
echo "# 1/3 core benchmarks (divan, $SAMPLES samples each)" >&2
cargo bench -q --bench batch -- --sample-count "$SAMPLES" --min-time 0 --max-time 3 > "$OUT/divan.txt"
# The floor ratios again, interleaved (kernel and floor alternate, so that both see the same
# state of a shared host); report.py prints them after the divan table.
cargo bench -q --bench ratio > "$OUT/ratio.txt"
echo "# 2/3 scipy, nalgebra and glam" >&2
(unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE; "$PY" bench/scipy_bench.py > "$OUT/scipy.txt")
"$PEERS_TARGET/release/versor-peers" 1000 100000 1000000 10000000 > "$OUT/peers.txt"
echo "# 3/3 end to end over HTTP and gRPC ($E2E_N matrices)" >&2
PORT=${PORT:-18977}
GRPC_PORT=${GRPC_PORT:-18978}
"$CARGO_TARGET_DIR/release/versor" serve --http-addr "127.0.0.1:$PORT" \
    --grpc-addr "127.0.0.1:$GRPC_PORT" \
    --max-body-bytes 536870912 --request-timeout-secs 120 > "$OUT/server.log" 2>&1 &
SERVER=$!
trap 'kill $SERVER 2>/dev/null || true' EXIT
for _ in $(seq 50); do
    curl -sf "http://127.0.0.1:$PORT/healthz" > /dev/null && break
    sleep 0.2
done
(unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE; "$PY" bench/http_e2e.py "http://127.0.0.1:$PORT" "$E2E_N" > "$OUT/e2e.txt")
for mode in convert stream; do
    "$CARGO_TARGET_DIR/release/grpc_load" "$mode" "http://127.0.0.1:$GRPC_PORT" \
        --n "$E2E_N" >> "$OUT/e2e.txt"
done
kill $SERVER
"$PY" bench/report.py "$OUT"
echo "# raw outputs in $OUT" >&2
