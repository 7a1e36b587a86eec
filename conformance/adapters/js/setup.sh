#!/usr/bin/env bash
# Installs the pinned three and gl-matrix (package-lock.json) into ./node_modules, shared by the
# JavaScript adapters. Idempotent; needs node >= 18 and npm.
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v npm >/dev/null; then
  echo "setup.sh: npm not found (apt-get install nodejs npm)" >&2
  exit 1
fi
npm ci --no-audit --no-fund --loglevel=error
