#!/usr/bin/env bash
# CI for operating versor (issue 15), on the release binary built earlier in .ci/run:
# promtool on a real scrape (installs Debian's prometheus for promtool when missing), then CORS
# from headless Chromium (chromium is installed by .ci/run's system-packages step).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
if ! command -v promtool >/dev/null; then
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends prometheus >/dev/null
fi
bash promtool.sh
bash cors-browser.sh
