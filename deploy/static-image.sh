#!/usr/bin/env bash
# The part of the container recipe this machine can build without a registry: a fully static
# versor (crt-static on x86_64-unknown-linux-gnu, its own target dir: a full release build,
# about 4-9 min here), checked to need no dynamic loader and to serve a request; then, when
# podman is present, a FROM scratch image of it (deploy/Containerfile.scratch) built and, where
# this kernel lets podman run containers, started and probed.
#
# Environment:
#   STATIC_TARGET_DIR  cargo's target dir for the static build (default target/static)
#   REQUIRE_IMAGE_RUN  1: fail when the image cannot be started (default 0: report it)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
DIR=${STATIC_TARGET_DIR:-$ROOT/target/static}
BIN=$DIR/x86_64-unknown-linux-gnu/release/versor

RUSTFLAGS='-C target-feature=+crt-static' CARGO_TARGET_DIR=$DIR \
    cargo build --release --locked --target x86_64-unknown-linux-gnu --bin versor

# glibc's crt-static gives a static PIE: ldd says "statically linked" (older ldd: "not a dynamic
# executable"). Either way there must be no program interpreter and no needed library.
echo "ldd: $(ldd "$BIN" 2>&1 || true)"
ldd "$BIN" 2>&1 | grep -Eq 'statically linked|not a dynamic executable' || { echo "not static" >&2; exit 1; }
if readelf -ld "$BIN" | grep -Eq 'INTERP|NEEDED'; then echo "has an interpreter or NEEDED" >&2; exit 1; fi

read -r HP GP < <(python3 -c '
import socket
a, b = socket.socket(), socket.socket()
a.bind(("127.0.0.1", 0)); b.bind(("127.0.0.1", 0))
print(a.getsockname()[1], b.getsockname()[1])')
PIDS=()
CONTAINER=
cleanup() {
    for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
    [ -n "$CONTAINER" ] && podman --storage-driver vfs rm -f "$CONTAINER" >/dev/null 2>&1 || true
    wait 2>/dev/null || true
}
trap cleanup EXIT

"$BIN" serve --http-addr "127.0.0.1:$HP" --grpc-addr "127.0.0.1:$GP" >/dev/null 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do "$BIN" health --http "127.0.0.1:$HP" --grpc "127.0.0.1:$GP" \
    --timeout 1 >/dev/null 2>&1 && break; sleep 0.1; done
"$BIN" health --http "127.0.0.1:$HP" --grpc "127.0.0.1:$GP"
answer=$(python3 -c '
import json, sys, urllib.request
body = json.dumps({"a": {"w": 0, "x": 1, "y": 0, "z": 0}, "b": {"w": 0, "x": 0, "y": 1, "z": 0}})
req = urllib.request.Request(sys.argv[1] + "/v1/multiply", body.encode(),
                             {"Content-Type": "application/json"})
print(json.load(urllib.request.urlopen(req, timeout=5))["quaternion"])' "http://127.0.0.1:$HP")
# i * j = k (Hamilton): an answer the static binary can only get right by computing it.
[ "$answer" = "{'w': 0.0, 'x': 0.0, 'y': 0.0, 'z': 1.0}" ] || { echo "i*j = $answer" >&2; exit 1; }
echo "static binary serves: i*j = $answer"

if ! command -v podman >/dev/null; then echo "podman: not installed, no image"; exit 0; fi
CTX=$(mktemp -d)
cp "$BIN" "$CTX/versor"
cp deploy/Containerfile.scratch "$CTX/Containerfile"
podman --storage-driver vfs build -q --format docker -t localhost/versor:static "$CTX" >/dev/null
rm -rf "$CTX"
echo "podman: built localhost/versor:static ($(podman --storage-driver vfs image inspect \
    --format '{{.Size}}' localhost/versor:static) bytes)"

# Host networking keeps the container on this machine's loopback.
read -r CHP CGP < <(python3 -c '
import socket
a, b = socket.socket(), socket.socket()
a.bind(("127.0.0.1", 0)); b.bind(("127.0.0.1", 0))
print(a.getsockname()[1], b.getsockname()[1])')
# The ulimits are this machine's own: podman otherwise sets its defaults with setrlimit.
podman --storage-driver vfs rm -f versor-static-check >/dev/null 2>&1 || true
if CONTAINER=$(podman --storage-driver vfs run -d --name versor-static-check --network host \
        --ulimit "nofile=$(ulimit -n):$(ulimit -Hn)" --ulimit "nproc=$(ulimit -u):$(ulimit -Hu)" \
        -e VERSOR_HTTP_ADDR="127.0.0.1:$CHP" -e VERSOR_GRPC_ADDR="127.0.0.1:$CGP" \
        localhost/versor:static 2>"$DIR/podman-run.err"); then
    for _ in $(seq 50); do "$BIN" health --http "127.0.0.1:$CHP" --grpc "127.0.0.1:$CGP" \
        --timeout 1 >/dev/null 2>&1 && break; sleep 0.1; done
    "$BIN" health --http "127.0.0.1:$CHP" --grpc "127.0.0.1:$CGP"
    echo "podman: the FROM scratch image runs and answers healthy"
else
    CONTAINER=
    echo "podman: cannot run a container here: $(tail -n 3 "$DIR/podman-run.err")"
    podman --storage-driver vfs rm -f versor-static-check >/dev/null 2>&1 || true
    if [ "${REQUIRE_IMAGE_RUN:-0}" = 1 ]; then exit 1; fi
fi
