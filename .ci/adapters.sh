#!/usr/bin/env bash
# The adapter protocol cannot rot: runs the scipy adapter and one JavaScript adapter through
# `versor conformance --exec` (via scripts/scoreboard.sh, on the release binary CI built), then
# checks each report: the library said who it is, nothing errored (no hang, crash or garbage),
# and it passed vectors of every op it maps. Failures of the library itself are expected (they
# are the scoreboard's findings): each adapter's committed expected.txt lists them, and
# scripts/scoreboard.sh fails when one of them passes or another vector fails (a ratchet).
# The full scoreboard stays outside CI.
set -euo pipefail
cd "$(dirname "$0")/.."
adapters=(python/scipy)
for js in js/gl-matrix js/three; do
    if [ -f "conformance/adapters/$js/command" ]; then adapters+=("$js"); break; fi
done
out=$(mktemp -d)
VERSOR=${VERSOR:-target/release/versor} SCOREBOARD_OUT="$out" SCOREBOARD_PAGE="$out/scoreboard.md" \
    bash scripts/scoreboard.sh "${adapters[@]}"
python3 - "$out" "${adapters[@]}" <<'PY'
import json, sys
out, names = sys.argv[1], sys.argv[2:]
if not any(n.startswith("js/") for n in names):
    sys.exit("no JavaScript adapter under conformance/adapters/js/")
for n in names + ["versor"]:
    r = json.load(open(f"{out}/{n.replace('/', '-')}.json"))
    s, about = r["summary"], r.get("about") or {}
    print(f"{n}: {about.get('library')} {about.get('version')}: {s}")
    assert about.get("library"), f"{n}: no about answer"
    assert s["errored"] == 0, f"{n}: {s['errored']} vectors errored"
    mapped = [op for op, c in r["by_op"].items() if c["passed"] + c["failed"] > 0]
    dead = [op for op in mapped if r["by_op"][op]["passed"] == 0]
    assert len(mapped) >= 5 and not dead, f"{n}: ops with no passing vector: {dead}"
    if n == "versor":
        assert s["passed"] == s["total"], f"versor's own adapter must pass everything: {s}"
print("adapters: the protocol works")
PY
