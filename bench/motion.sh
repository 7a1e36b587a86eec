#!/usr/bin/env bash
# versor against scipy on rotations over time (interpolate, spline, integrate) at N items (default
# 10^6), both in-process and single-threaded, in the same run: prints each side's ns per item
# (min, median) and the ratio of the medians (scipy / versor: above 1, versor is faster).
#
#     bash bench/motion.sh [N]      (needs the corpus venv: .venv with scipy, see .ci/run)
set -euo pipefail
cd "$(dirname "$0")/.."
n="${1:-1000000}"
py="${PYTHON:-.venv/bin/python}"
out=$(mktemp)
cargo bench -q -p versor-core --bench motion -- "$n" | tee "$out"
"$py" bench/scipy_motion.py "$n" | tee -a "$out"
awk '{med[$1" "$2]=$5} END {
  for (op in med) { split(op, p, " "); if (p[1]=="versor") {
    printf "%-12s scipy/versor median ratio %.1f\n", p[2], med["scipy "p[2]]/med[op] } } }' "$out"
rm -f "$out"
