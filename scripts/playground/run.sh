#!/usr/bin/env bash
# The playground checks, for .ci/run: eslint on the page's modules (web/), then the browser
# suite (scripts/playground/test_playground.py: Selenium driving Debian's headless chromium
# through chromium-driver) against one `versor serve` on loopback ports, which must then stop
# cleanly on SIGTERM. Installs what it needs: the two Debian packages (when missing), a Python
# venv with Selenium and pytest, the npm packages of web/.
#
# Environment:
#   VERSOR_BIN               the versor binary (default: cargo build --release --bin versor)
#   VERSOR_PLAYGROUND_VENV   the Python virtualenv (default ./.venv-playground)
#   VERSOR_PLAYGROUND_SHOTS  where the screenshots go (default: a new temporary directory)
#   PYTHON                   the interpreter that creates the venv (default python3)
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$ROOT"
VENV=${VERSOR_PLAYGROUND_VENV:-$ROOT/.venv-playground}
PYTHON=${PYTHON:-python3}
export VERSOR_PLAYGROUND_SHOTS=${VERSOR_PLAYGROUND_SHOTS:-$(mktemp -d -t versor-playground-shots.XXXXXX)}

step() { printf '\n== %s\n' "$*"; }

step "Debian chromium + chromium-driver"
if ! command -v chromium >/dev/null || ! command -v chromedriver >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null
fi
chromium --version

step "eslint web/"
(cd web && npm ci --no-audit --no-fund --loglevel=error && npm run --silent lint)

step "Python environment ($VENV)"
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    -r scripts/playground/requirements.txt

if [ -z "${VERSOR_BIN:-}" ]; then
    step "cargo build --release --bin versor"
    cargo build --quiet --release --locked --bin versor
    VERSOR_BIN=${CARGO_TARGET_DIR:-$ROOT/target}/release/versor
fi

read -r HTTP_PORT GRPC_PORT < <("$VENV/bin/python" -c '
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))')
export VERSOR_PLAYGROUND_URL=http://127.0.0.1:$HTTP_PORT
LOG=$(mktemp -t versor-playground.XXXXXX.log)

step "versor serve (HTTP on $VERSOR_PLAYGROUND_URL, log $LOG)"
"$VERSOR_BIN" serve --http-addr "127.0.0.1:$HTTP_PORT" --grpc-addr "127.0.0.1:$GRPC_PORT" >"$LOG" 2>&1 &
SERVER=$!
stop_server() {
    if kill -0 "$SERVER" 2>/dev/null; then
        kill -TERM "$SERVER"
        wait "$SERVER"
    fi
}
PYTEST_OUT=$(mktemp -t versor-playground-pytest.XXXXXX.txt)
# On failure: the server log's end, then pytest's own report last, so the tail of a CI log
# (all a CI summary may show) names the failing test rather than the server's shutdown.
trap 'status=$?; stop_server || true; if [ $status -ne 0 ]; then echo "-- server log (end of $LOG)"; tail -n 40 "$LOG"; echo "-- pytest"; tail -n 60 "$PYTEST_OUT"; fi; exit $status' EXIT
for _ in $(seq 1 100); do
    if "$VENV/bin/python" -c "import urllib.request; urllib.request.urlopen('$VERSOR_PLAYGROUND_URL/readyz', timeout=1)" 2>/dev/null; then
        break
    fi
    sleep 0.1
done

step "browser suite (pytest scripts/playground)"
"$VENV/bin/python" -m pytest -q -rfE -p no:cacheprovider scripts/playground 2>&1 | tee "$PYTEST_OUT"
echo "screenshots in $VERSOR_PLAYGROUND_SHOTS"

step "SIGTERM drains and stops the server"
kill -TERM "$SERVER"
if ! wait "$SERVER"; then
    echo "versor serve did not exit cleanly after SIGTERM" >&2
    exit 1
fi
trap - EXIT
rm -f "$LOG"
echo "playground checks passed"
