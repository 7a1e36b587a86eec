#!/usr/bin/env bash
# Fuzz one target until it has had a given amount of CPU time, in slices, and print one table
# row per target for docs/testing.md. The slices are wall-clock bounded (libFuzzer's
# -max_total_time), but the budget is CPU time measured by the kernel, so a run that shares the
# machine (nice'd under a build, say) still gets the CPU it is credited with.
#
#   scripts/fuzz/hours.sh TARGET [CPU_SECONDS=3600] [SLICE_SECONDS=600]
#
#   scripts/fuzz/hours.sh --cmin TARGET
#
# Runs the binary `cargo +nightly fuzz build -s none` left in fuzz/target (build it first; the
# script never rebuilds, so editing the tree while it runs is safe). The run reads the committed
# fuzz/corpus/TARGET and writes what it finds to fuzz/new/TARGET (not committed), so the working
# tree stays clean; `--cmin` then minimises both into fuzz/corpus/TARGET (what `cargo fuzz cmin`
# does, with the binary as built) and empties fuzz/new/TARGET. FUZZ_BIN overrides the folder of
# the binaries. Logs go to fuzz/logs/TARGET/ (not committed).
set -euo pipefail
cd "$(dirname "$0")/../.."
cmin=0
if [[ ${1:-} == --cmin ]]; then cmin=1; shift; fi
target=${1:?usage: hours.sh [--cmin] TARGET [CPU_SECONDS] [SLICE_SECONDS]}
budget=${2:-3600}
slice=${3:-600}
bin=${FUZZ_BIN:-fuzz/target/x86_64-unknown-linux-gnu/release}/$target
[[ -x $bin ]] || { echo "no fuzz binary $bin: run cargo +nightly fuzz build -s none" >&2; exit 2; }
logs=fuzz/logs/$target
mkdir -p "$logs" "fuzz/artifacts/$target" "fuzz/corpus/$target" "fuzz/new/$target"
if (( cmin )); then
    out=$(mktemp -d "fuzz/new/.cmin-$target.XXXXXX")
    "$bin" -merge=1 "$out" "fuzz/corpus/$target" "fuzz/new/$target" >"$logs/cmin.log" 2>&1 || {
        tail -n 20 "$logs/cmin.log" >&2; rm -rf "$out"; exit 1; }
    before=$(ls "fuzz/corpus/$target" | wc -l)
    rm -rf "fuzz/corpus/$target" "fuzz/new/$target"
    mv "$out" "fuzz/corpus/$target"
    echo "$target: $before committed + new inputs minimised to $(ls "fuzz/corpus/$target" | wc -l)"
    exit 0
fi
used=0 execs=0 n=0 last=""
while (( used < budget )); do
    n=$((n + 1))
    log=$logs/slice-$n.log
    # One process, one core: -fork would spread the CPU but hides the per-run figures.
    /usr/bin/time -f '%U %S' -o "$logs/slice-$n.time" \
        "$bin" "fuzz/new/$target" "fuzz/corpus/$target" -artifact_prefix="fuzz/artifacts/$target/" \
        -max_total_time="$slice" -print_final_stats=1 >"$log" 2>&1 || {
        echo "==> $target: a broken promise (or a crash) in slice $n; see $log and fuzz/artifacts/$target/" >&2
        tail -n 40 "$log" >&2
        exit 1
    }
    read -r u s <"$logs/slice-$n.time"
    used=$(python3 -c "print(int($used + $u + $s))")
    e=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    execs=$((execs + ${e:-0}))
    last=$(grep -E '^#[0-9]+[[:space:]]+(DONE|pulse|NEW|REDUCE)' "$log" | tail -n 1 || true)
    echo "$target slice $n: cpu $used/$budget s, $execs executions; $last"
done
cov=$(sed -n 's/.*cov: \([0-9]*\) ft: \([0-9]*\).*/\1 \/ \2/p' <<<"$last")
printf '| `%s` | %d s | %d | %d | %s | %s |\n' "$target" "$used" "$execs" \
    "$((execs / (used > 0 ? used : 1)))" "$cov" "$(ls "fuzz/new/$target" | wc -l) new, before --cmin"
