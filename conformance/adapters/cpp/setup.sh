#!/usr/bin/env bash
# Builds the Eigen adapter (../build/eigen-adapter) with g++ against Debian's Eigen
# (libeigen3-dev) and nlohmann-json (nlohmann-json3-dev), installing them with apt-get when
# they are missing and we are root (as in CI). Idempotent: rebuilds only when the source is
# newer than the binary. Release flags (-O2 -DNDEBUG), as programs ship Eigen.
set -euo pipefail
cd "$(dirname "$0")"
if [ ! -f /usr/include/eigen3/Eigen/Geometry ] || [ ! -f /usr/include/nlohmann/json.hpp ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get install -y -q libeigen3-dev nlohmann-json3-dev >/dev/null \
      || { apt-get update -q >/dev/null && apt-get install -y -q libeigen3-dev nlohmann-json3-dev >/dev/null; }
  else
    echo "setup.sh: needs libeigen3-dev and nlohmann-json3-dev (apt-get install, as root)" >&2
    exit 1
  fi
fi
mkdir -p build
if [ ! -x build/eigen-adapter ] || [ eigen/adapter.cpp -nt build/eigen-adapter ]; then
  g++ -std=c++17 -O2 -DNDEBUG -Wall -Wextra -isystem /usr/include/eigen3 eigen/adapter.cpp \
    -o build/eigen-adapter
fi
