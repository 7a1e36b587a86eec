"""Writes tests/data/exact_cases.json: the hardest inputs the accuracy search found before
issue 28's exact paths (each group's worst input in a results file), with their exact answers.

    .venv/bin/python scripts/accuracy/exact_cases.py target/accuracy/results-n20000.json

The exact answers are the cache's (mpmath at 50 digits from the exact f64 inputs, refs.py), each
number written as [hi, lo]: hi the f64 nearest, lo the f64 nearest to the rest, so a test can
measure an error far below an ulp. tests/service/exact_cases.rs runs every input through the
operation table and holds each part of the answer to 1 eps of the exact one, normwise.
"""

import json
import os
import sys

from mpmath import mp, mpf

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
OPS = ["power", "power_batch", "slerp", "slerp_batch", "interpolate", "integrate", "mean",
       "angular_distance", "angular_velocity", "approx_equal", "relative", "align_vectors",
       "to_matrix", "rotate_vector", "to_euler"]
mp.dps = 60


def pair(x):
    v = mpf(x[1:])
    hi = float(v)
    return [hi, float(v - mpf(hi))]


def encode(x):
    if isinstance(x, str) and x.startswith("m"):
        return pair(x)
    if isinstance(x, dict):
        return {k: encode(v) for k, v in x.items()}
    if isinstance(x, list):
        return [encode(v) for v in x]
    return x


def main():
    results = json.load(open(sys.argv[1]))
    cache = os.path.join(ROOT, "target", "accuracy")
    cases = []
    for op in OPS:
        wanted = [g["worst"]["input"] for g in results["groups"][op].values() if g.get("worst")]
        keys = {json.dumps(w, sort_keys=True) for w in wanted}
        files = sorted(f for f in os.listdir(cache) if f.startswith(op + "-seed") and f.endswith(".jsonl"))
        for f in files:
            for line in open(os.path.join(cache, f)):
                d = json.loads(line)
                k = json.dumps(d["input"], sort_keys=True)
                if k in keys and d.get("exact") is not None:
                    keys.discard(k)
                    cases.append({"op": op, "group": d["group"], "rule": d.get("rule"),
                                  "input": d["input"], "exact": encode(d["exact"])})
    out = os.path.join(ROOT, "tests", "data", "exact_cases.json")
    with open(out, "w") as fh:
        json.dump({"from": f"scripts/accuracy/exact_cases.py on the search of commit {results['commit']}",
                   "cases": cases}, fh, indent=1)
        fh.write("\n")
    print(f"{len(cases)} cases -> {out}")


if __name__ == "__main__":
    main()
