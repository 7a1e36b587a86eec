#!/usr/bin/env bash
# Regenerates docs/scoreboard.md from real runs: builds the runner, sets up every adapter under
# conformance/adapters/ (venvs, npm, cargo: each adapter's own setup.sh), runs each through
# `versor conformance --exec`, adds versor's own row (its built-in adapter, same runner), and
# writes the page with scripts/scoreboard.py. The convention is in docs/conformance.md, section 3.
#
#   bash scripts/scoreboard.sh                 # everything
#   bash scripts/scoreboard.sh python/scipy    # only these adapters (plus versor's row)
#   VERSOR=path/to/versor bash scripts/scoreboard.sh   # skip the build
# A CARGO_TARGET_DIR is used for versor's build; the adapters' own setups (the Rust adapters
# build into conformance/adapters/rust/target) run without it.
# The vectors are this checkout's (vectors/), not the copy built into the binary.
#   SCOREBOARD_OUT=dir ...                     # where the JSON reports go (default target/scoreboard)
#   SCOREBOARD_PAGE=file ...                   # the page (default docs/scoreboard.md)
#   SCOREBOARD_UPDATE_EXPECTED=1 ...           # rewrite each adapter's expected.txt from its run
set -uo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=${SCOREBOARD_OUT:-$root/target/scoreboard}
page=${SCOREBOARD_PAGE:-$root/docs/scoreboard.md}
# Generous: the first answer includes the import of the library (numba, matplotlib) on a busy machine.
timeout=${EXEC_TIMEOUT_SECS:-60}

if [ -z "${VERSOR:-}" ]; then
    echo "==> cargo build --release --bin versor"
    cargo build --release --locked --bin versor || exit 1
    VERSOR=${CARGO_TARGET_DIR:-$root/target}/release/versor
fi
VERSOR=$(cd "$(dirname "$VERSOR")" && pwd)/$(basename "$VERSOR")
rm -rf "$out" && mkdir -p "$out"

if [ $# -gt 0 ]; then
    dirs=()
    for a in "$@"; do dirs+=("conformance/adapters/$a"); done
else
    mapfile -t dirs < <(ls -d conformance/adapters/*/*/ 2>/dev/null | sed 's#/$##' | sort)
fi

declare -A lang_done=()
status=0
for dir in "${dirs[@]}"; do
    lib=$(basename "$dir")
    lang=$(basename "$(dirname "$dir")")
    case "$lib$lang" in _*) continue ;; esac
    [ -f "$dir/command" ] || continue
    name="$lang-$lib"
    echo "==> $name"
    if [ -z "${lang_done[$lang]:-}" ] && [ -f "conformance/adapters/$lang/setup.sh" ]; then
        (cd "conformance/adapters/$lang" && env -u CARGO_TARGET_DIR bash setup.sh) || { echo "setup of $lang failed"; status=1; continue; }
    fi
    lang_done[$lang]=1
    if [ -f "$dir/setup.sh" ]; then
        (cd "$dir" && env -u CARGO_TARGET_DIR bash setup.sh) > "$out/$name.setup.log" 2>&1 || {
            echo "setup failed (see $out/$name.setup.log)"; tail -5 "$out/$name.setup.log"; status=1; continue; }
    fi
    cmd=$(head -n1 "$dir/command")
    t0=$SECONDS
    (cd "$dir" && "$VERSOR" conformance --vectors "$root/vectors" --exec "$cmd" \
        --exec-timeout-secs "$timeout" --format json) \
        > "$out/$name.json" 2> "$out/$name.stderr"
    rc=$?
    if [ $rc -gt 1 ] || ! python3 -c 'import json,sys; json.load(open(sys.argv[1]))' "$out/$name.json" 2>/dev/null; then
        echo "the run of $name gave no report (exit $rc):"; tail -5 "$out/$name.stderr"; rm -f "$out/$name.json"; status=1; continue
    fi
    python3 - "$out/$name.json" "$((SECONDS - t0))" <<'PY'
import json, sys
r = json.load(open(sys.argv[1])); a = r.get("about") or {}; s = r["summary"]
print(f"    {a.get('library')} {a.get('version')} ({a.get('language')}): {s['passed']} passed, "
      f"{s['failed']} failed, {s['errored']} errored, {s['skipped']} skipped ({sys.argv[2]} s)")
PY
    # The adapter's committed expected results (scripts/expected_results.py): checked, or
    # rewritten with SCOREBOARD_UPDATE_EXPECTED=1 (after a change of the corpus or a library).
    if [ "${SCOREBOARD_UPDATE_EXPECTED:-0}" = 1 ]; then
        python3 scripts/expected_results.py update "$out/$name.json" "$dir/expected.txt"
    else
        python3 scripts/expected_results.py check "$out/$name.json" "$dir/expected.txt" || status=1
    fi
done

echo "==> versor (built-in adapter around versor-core)"
"$VERSOR" conformance --vectors "$root/vectors" --exec "'$VERSOR' conformance --adapter" --format json > "$out/versor.json" 2> "$out/versor.stderr"
echo "==> $page"
python3 scripts/scoreboard.py "$out" > "$page.tmp" && mv "$page.tmp" "$page" || status=1
exit $status
