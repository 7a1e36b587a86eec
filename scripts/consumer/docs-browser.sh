#!/usr/bin/env bash
# /docs in a real browser: Debian's chromium + chromium-driver (installed by .ci/run), driven
# with Selenium (PyPI) by docs_browser.py. Leaves target/consumer/docs.png.
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
for tool in /usr/bin/chromium /usr/bin/chromedriver; do
    [ -x "$tool" ] || { echo "$tool is missing: apt-get install chromium chromium-driver" >&2; exit 1; }
done
need_venv
start_server
curl -fsS "$HTTP_URL/openapi.json" -o "$OUT/openapi.json"
# Selenium Manager would otherwise look for a driver on the network; both paths are given.
SE_OFFLINE=true timeout 300 "$VENV/bin/python" scripts/consumer/docs_browser.py
