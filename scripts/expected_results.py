#!/usr/bin/env python3
"""An adapter's expected results: the vectors its library does not pass, committed beside the
adapter as `expected.txt`, so that CI notices both directions of change (issue 31):

- a vector listed there now passes: the library (or the corpus) improved; update the file so
  the gain is kept (a ratchet);
- a vector not listed there fails or errors: a regression, of the library or of the adapter.

    expected_results.py check  REPORT.json EXPECTED.txt   # exit 1 on any difference
    expected_results.py update REPORT.json EXPECTED.txt   # rewrite the file from the report

REPORT.json is `versor conformance --exec ... --format json`. The file has one line per vector
that did not pass, `id outcome` (failed or errored), sorted, after comment lines naming the
library and version the list was made with. Skipped vectors (an operation the adapter does not
map) are not listed: the adapter says which operations it maps.
"""

import json
import sys


def not_passed(report):
    return {r["id"]: r["outcome"] for r in report["results"]
            if r["outcome"] in ("failed", "errored")}


def read(path):
    out = {}
    for line in open(path):
        line = line.strip()
        if line and not line.startswith("#"):
            tid, outcome = line.split()
            out[tid] = outcome
    return out


def render(report):
    about = report.get("about") or {}
    lines = [f"# {about.get('library')} {about.get('version')} ({about.get('language')}): the "
             f"vectors it does not pass. Written by scripts/expected_results.py update; CI "
             f"fails when one of them passes or another one fails.", "#"]
    lines += [f"{tid} {o}" for tid, o in sorted(not_passed(report).items())]
    return "\n".join(lines) + "\n"


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("check", "update"):
        sys.exit(__doc__)
    mode, report_path, expected_path = sys.argv[1:]
    report = json.load(open(report_path))
    if mode == "update":
        open(expected_path, "w").write(render(report))
        print(f"{expected_path}: {len(not_passed(report))} vectors not passed")
        return
    want, got = read(expected_path), not_passed(report)
    fixed = sorted(set(want) - set(got))
    broke = sorted(set(got) - set(want))
    changed = sorted(t for t in set(want) & set(got) if want[t] != got[t])
    for tid in fixed:
        print(f"{expected_path}: {tid} was expected to be {want[tid]}, and now passes")
    for tid in broke:
        print(f"{expected_path}: {tid} is {got[tid]}, and not expected to be")
    for tid in changed:
        print(f"{expected_path}: {tid} was expected {want[tid]}, now {got[tid]}")
    if fixed or broke or changed:
        print(f"{expected_path}: {len(fixed)} now pass, {len(broke)} newly not passed, "
              f"{len(changed)} changed; if that is right, run: python3 "
              f"scripts/expected_results.py update {report_path} {expected_path}")
        sys.exit(1)
    print(f"{expected_path}: as expected ({len(want)} vectors not passed)")


if __name__ == "__main__":
    main()
