"""The accuracy search: versor (and scipy) against unrounded mpmath, in units of eps = 2**-52.

    nice -n 10 .venv/bin/python scripts/accuracy/run.py --n 20000        # search + corpus + page

Per operation it generates N inputs (inputs.py, seeded), computes the exact answers with the
corpus generator's mpmath evaluator without its final rounding (refs.py), and caches both in
target/accuracy/<op>-seed<S>-n<N>.jsonl. It then runs every input through versor's operation
table (the `probe` example: cargo build --release --locked --example probe) and through scipy,
measures the errors (metric.py), and writes docs/accuracy.md. A second run with the same N and
seed only re-runs the probe, scipy and the comparison: minutes, not the mpmath hour.
"""

import argparse
import datetime
import hashlib
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import refs  # noqa: E402
import inputs  # noqa: E402
import metric  # noqa: E402
import scipy_ref  # noqa: E402

# Ops whose mpmath reference costs many times a simple op's: searched with N / factor inputs.
COST = {"spline": 50, "align_vectors": 10, "mean": 5, "from_matrix": 5, "relative_batch": 8,
        "angular_distance_batch": 8, "approx_equal_batch": 8, "slerp_batch": 8,
        "magnitude_batch": 8, "inverse_batch": 8, "power_batch": 8, "interpolate": 3}
BATCH_ITEMS = 8
# Why an operation may stay above 2 eps (issue 28): the page prints these for the operations
# that do, and flags any other operation above 2 eps as a regression.
# Why a corpus vector may stay above 2 eps: the corpus holds edge cases on purpose, some where
# the contract's answer is not the reference's exact one.
CORPUS_NOTES = {
    "align_vectors": "the fits with a primary pair (`primary-*`): their rotation is scipy's "
                     "closed form about the primary axis in f64, and where the fit is exact the "
                     "rssd (~1e-17) is the residual of that rounded rotation. The other fits "
                     "refine the rotation against Davenport's K and take the rssd from it "
                     "unrounded, and one pair's rssd is the difference of the lengths.",
    "spline": "the angular rates and accelerations come from the key rates' linear system "
              "solved in f64 (as scipy's RotationSpline), accurate to a few ulps of the largest "
              "rate: up to ~22 ε of a smaller rate, and a steady turn's accelerations are "
              "exactly 0.0 against an exact ~1e-17; quaternions extrapolated past the keys "
              "(`extrapolate-after`, 15 ε) carry that error times the cubic's growth. Within "
              "the keys the search's quaternions are within 1.64 ε. The corpus bounds the "
              "body absolutely (vectors/README.md). Solving the system in twice the precision "
              "is left for later.",
    "from_matrix": "matrices that are not orthogonal (up to the request's tolerance): versor's "
                   "contract is Shepperd on the matrix as given, normalised; the reference is "
                   "the nearest rotation (polar factor). They differ by about the orthogonality "
                   "error, which the corpus tolerance allows (vectors/README.md).",
    "convert": "the same non-orthogonal matrices as `from_matrix`, through the batch.",
    "to_davenport": "at and near gimbal lock: at the lock the outer angles are split "
                    "differently from the reference (the rotation is the same; the corpus rule "
                    "`davenport` compares rotations, this page compares angles), and at a "
                    "distance d from it their condition number is ~1/d (4e8 ε at d = 1e-9).",
}
EXCEPTIONS: dict = {
    # op: "why it stays above 2 eps" (none since issue 28; the page flags any that appears)
}
NOT_MEASURED = {"random": "its bits are specified (SplitMix64 + Shoemake) and checked by the corpus",
                "identity": "a constant"}


def log(*a):
    print(*a, file=sys.stderr, flush=True)


def probe_path():
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target, "release", "examples", "probe")


def run_probe(probe, requests):
    data = "".join(json.dumps({"op": op, "input": body}) + "\n" for op, body in requests)
    out = subprocess.run([probe], input=data.encode(), capture_output=True, check=True).stdout
    lines = out.decode().splitlines()
    assert len(lines) == len(requests), (len(lines), len(requests))
    return [json.loads(x) for x in lines]


# ---------------------------------------------------------------- cache
def load_or_make(op, n, seed, cache):
    path = os.path.join(cache, f"{op}-seed{seed}-n{n}.jsonl")
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            rows = [json.loads(x) for x in f]
        for r in rows:
            r["exact"] = refs.from_json(r["exact"])
        return rows, False
    t0 = time.time()
    rows, refused = [], 0
    for group, body in inputs.cases(op, n, seed):
        try:
            ex, rule = refs.exact(op, body)
        except refs.Refused:
            refused += 1
            continue
        except AssertionError as e:  # one of the generator's own cross-checks failed
            log(f"  {op}: the reference's cross-check failed on {json.dumps(body)}: {e!r:.200}")
            refused += 1
            continue
        rows.append({"group": group, "input": body, "exact": ex, "rule": rule})
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(dict(r, exact=refs.to_json(r["exact"]))) + "\n")
    os.replace(tmp, path)
    with open(path[:-len(".jsonl")] + ".meta.json", "w", encoding="utf-8") as f:
        json.dump({"seconds": time.time() - t0, "refused": refused}, f)
    log(f"  {op}: {len(rows)} exact references in {time.time() - t0:.0f} s"
        + (f" ({refused} inputs refused by the reference, dropped)" if refused else ""))
    return rows, True


def corpus_rows(cache, handled):
    path = os.path.join(cache, "corpus.jsonl")
    known = {}
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for x in f:
                r = json.loads(x)
                known[r["key"]] = r
    rows, new = [], []
    for name in sorted(os.listdir(os.path.join(ROOT, "vectors"))):
        if not name.endswith(".json"):
            continue
        with open(os.path.join(ROOT, "vectors", name), encoding="utf-8") as f:
            doc = json.load(f)
        for t in doc["tests"]:
            op = t.get("op", doc["op"]) if doc["op"] == "mixed" else doc["op"]
            if t["result"] != "valid" or op not in handled:
                continue
            key = hashlib.sha1(json.dumps([op, t["input"]], sort_keys=True).encode()).hexdigest()
            r = known.get(key)
            if r is None:
                try:
                    ex, rule = refs.exact(op, t["input"])
                except refs.Refused as e:
                    log(f"  corpus {name}/{t['id']}: refused by the reference ({e.code}), skipped")
                    continue
                except AssertionError as e:
                    log(f"  corpus {name}/{t['id']}: the reference's cross-check failed "
                        f"({e!r:.150}), skipped")
                    continue
                r = {"key": key, "exact": refs.to_json(ex), "rule": rule}
                new.append(r)
                known[key] = r
            rows.append({"op": op, "id": t["id"], "input": t["input"],
                         "exact": refs.from_json(r["exact"]), "rule": r["rule"], "group": "corpus"})
    if new:
        with open(path, "a", encoding="utf-8") as f:
            for r in new:
                f.write(json.dumps(r) + "\n")
    return rows


# ---------------------------------------------------------------- measuring
def measure(op, rows, answers, with_scipy=True):
    """Adds 'versor', 'note', 'scipy' (errors in eps, or None) to each row."""
    for r, a in zip(rows, answers):
        if "error" in a:
            r["versor"], r["note"] = None, "refused: " + a["error"]
        else:
            try:
                r["versor"], r["note"] = metric.error(op, a["output"], r["exact"], r["rule"],
                                                      r["input"])
            except (ValueError, KeyError, TypeError) as e:
                r["versor"], r["note"] = None, f"unreadable answer: {e}"
        r["scipy"] = None
        if with_scipy:
            try:
                s = scipy_ref.answer(op, r["input"])
            except Exception:  # scipy refuses (e.g. a zero vector): no witness
                s = None
            if s is not None:
                try:
                    r["scipy"], _ = metric.error(op, s, r["exact"], r["rule"], r["input"],
                                                 sign_free=True)
                except (ValueError, KeyError, TypeError):
                    r["scipy"] = None


def summary(rows):
    vs = [r["versor"] for r in rows if r["versor"] is not None]
    ss = [r["scipy"] for r in rows if r["scipy"] is not None]
    worst = max((r for r in rows if r["versor"] is not None), key=lambda r: r["versor"],
                default=None)
    return {
        "n": len(rows), "max": max(vs) if vs else None, "scipy_n": len(ss),
        "scipy_max": max(ss) if ss else None,
        "over1": sum(v > 1 for v in vs), "over2": sum(v > 2 for v in vs),
        "refused": sum(r["versor"] is None for r in rows),
        "notes": sorted({r["note"] for r in rows if r["note"]})[:5],
        "worst": worst and {"input": worst["input"], "group": worst["group"],
                            "id": worst.get("id"), "err": worst["versor"]},
    }


def by_group(rows):
    groups = {}
    for r in rows:
        groups.setdefault(r["group"], []).append(r)
    return {g: summary(rs) for g, rs in groups.items()}


# ---------------------------------------------------------------- the page
def fmt(x):
    if x is None:
        return "–"
    if x < 10:
        return f"{x:.2f}"
    if x < 1e4:
        return f"{x:.0f}"
    return f"{x:.1e}"


def cell(x):
    """Text for a table cell: a | would end the cell."""
    return str(x).replace("|", "\\|")


def page(res, args, elapsed):
    n, seed = res.get("args", {}).get("n", args.n), res.get("args", {}).get("seed", args.seed)
    ref_min = res.get("ref_seconds", 0) / 60
    L = []
    a = L.append
    a("# Accuracy")
    a("")
    a("<!-- Generated by scripts/accuracy/run.py: do not edit by hand. -->")
    a("")
    a("*This page is generated:* `nice -n 10 .venv/bin/python scripts/accuracy/run.py "
      f"--n {n} --seed {seed}` (after `cargo build --release --locked --example probe`). "
      f"Measured {res['when']} on commit `{res['commit']}`.")
    a("")
    a("How close is each answer of versor to the exact answer of the f64 numbers it was given? "
      "Every number below is an error in units of **ε = 2⁻⁵² ≈ 2.2e-16**, the spacing of f64 "
      "numbers just above 1: an answer correctly rounded in every component is within 0.5 ε, and "
      "1 ε is the last bit.")
    a("")
    a("## The metric")
    a("")
    a("- The **exact answer** is computed by mpmath at 50 digits from the exact f64 inputs, by the "
      "corpus generator's own evaluator (`vectors/gen/expect.py`, the same formulas and checks "
      "that make the corpus) with its final rounding to f64 taken out. Nothing here comes from "
      "versor's or scipy's output.")
    a("- The **error** of an answer is normwise relative: for each part of the answer (a "
      "quaternion, a vector, a matrix, the three Euler angles, an angle; each item of a batch or "
      "a list) max|got − exact| / max|exact|, in ε; the answer's error is the largest over its "
      "parts. Where the exact part is zero it is the absolute error in ε.")
    a("- A quaternion is compared **up to sign** where the sign is not part of the answer (the "
      "corpus rule `rotation`, e.g. a half turn's canonical sign), and always for scipy, whose "
      "sign conventions differ from versor's contract.")
    a("- **Euler angles** are compared angle by angle when versor and the reference are on the "
      "same branch; near gimbal lock they may split the angles differently (both reproduce the "
      "rotation), and then the error is that of the quaternion of the returned angles against the "
      "quaternion of the exact angles.")
    a("- The corpus holds norms from 1e-150 to 1e300, where scipy overflows or underflows (the "
      "corpus flags `ScipyOverflow`), and half turns where it takes the other arc: a corpus, "
      "scipy figure of ~4.5e15 ε (an error as large as the answer) is one of those.")
    a("- **scipy** (`scipy.spatial.transform`) answers the same inputs where it has the operation "
      "(without `degrees`; `power` only for w ≥ 0, where scipy's short arc is versor's principal branch; `slerp` for t in [0, 1]).")
    a("")
    a("### Reading the large numbers")
    a("")
    a("The error is measured against the exact answer *of the f64 input*, so it counts every "
      "digit lost inside the computation, including where the answer is ill-conditioned and "
      "plain f64 arithmetic cannot avoid the loss:")
    a("")
    a("- **Differences of nearly equal rotations** (relative, angular_distance, approx_equal's "
      "angle, angular_velocity, the spline's segments, slerp's relative rotation): in plain f64 "
      "the vector part of â⁻¹·b̂ is a sum of products of size ~1 that cancel to size ~|δ|, so "
      "its relative error is ~ε/|δ|: about 10³ ε at |δ| = 1e-3 and no digit at 1e-15 (scipy's "
      "column shows it). versor forms a⁻¹·b from the quaternions *as given* (a rotation keeps "
      "them beside its unit quaternion), with exact products and sums to twice the precision, "
      "and carries the norm, the angle and the rotation vector to twice the precision before "
      "rounding once (docs/architecture.md, \"Exact differences\"; the cost is in "
      "docs/performance.md). Where even twice the precision is not enough (a component that "
      "cancels below 2^-40 of its products: the *equal* group, b = a with both scaled by "
      "different factors and rounded, so the true angle is ~1e-16, not 0), the sum is redone "
      "with SumK (K = 3). The angle itself is an atan2 to twice the precision, not libm's.")
    a("- A normwise metric of a quaternion hides the relative error of its small components: "
      "the vector part of `relative` (size ~δ) is rounded once as well, which the corpus checks "
      "part by part (its rule `rel_parts`).")
    a("- **Tiny answers by cancellation** elsewhere: `dot` of non-unit quaternions (summed "
      "with SumK), the `rssd` of `align_vectors` with an almost perfect fit (its residuals and "
      "their squares summed to twice the precision), a spline's angular accelerations on a "
      "steady turn (exactly 0.0 against an exact ~1e-17).")
    a("- **Large arguments**: `power` with |t| up to 100 (and with w < 0, whose principal angle is "
      "near π, so t·θ is large even for |t| ≤ 3) and `from_rotation_vector` with |v| up to 20 "
      "take sines of arguments ~|t|·θ, whose rounding alone would be |t|·θ·ε/2 absolute (scipy's "
      "column shows it). versor carries θ (an atan2 to twice the precision), t·θ and |v| to "
      "twice the precision, so only the sine's and cosine's own rounding is left.")
    a("- **Euler angles near gimbal lock**: the first and third angles have condition ~1/d at "
      "a distance d from the singular middle angle (the rotation is still reproduced to ~1 ε).")
    a("- **from_matrix on a non-orthogonal matrix** (corpus only): versor's contract is Shepperd on "
      "the matrix as given, normalised; the reference is the nearest rotation (polar factor). They "
      "differ by ~ the orthogonality error, which the corpus tolerance allows (vectors/README.md).")
    a("")
    a("## How to run it")
    a("")
    a("```sh")
    a("cargo build --release --locked --example probe")
    a(f"nice -n 10 .venv/bin/python scripts/accuracy/run.py --n {n}")
    a(".venv/bin/python scripts/accuracy/test_metric.py   # the harness's own test, a second")
    a("```")
    a("")
    a("`.venv` is the corpus generator's (vectors/README.md: `pip install -r "
      "vectors/gen/requirements.txt`, i.e. mpmath, numpy, scipy); nothing else is needed. "
      f"At N = {n}, computing the exact answers (mpmath, one core) took {ref_min:.0f} minutes; "
      "they are cached in `target/accuracy/` by operation, N and seed, and a run from the cache "
      f"(a new build of versor: the probe, scipy and the comparison) took {elapsed / 60:.0f} "
      "minutes. `--ops a,b` limits the run to some operations, `--n` sets the inputs per "
      "operation (expensive references get N divided by a factor, shown in the table), "
      "`--seed` another set of inputs. The inputs (`scripts/accuracy/inputs.py`) are Haar-random "
      "rotations with non-unit scales 1e-3…1e3, random vectors, and adversarial groups: angles 0, "
      "1e-12, 1e-8, π − 1e-8, π, 2π − 1e-8, gimbal lock, and for the operations that form a "
      "difference pairs b = a·Exp(δ) with |δ| = 1e-3 … 1e-15, rounded to f64 and not unit.")
    a("")
    ops = res["ops"]
    a("## Every operation")
    a("")
    a("Largest error in ε; *N* inputs of the search (a batch op's N counts batches of "
      f"{BATCH_ITEMS} items). A dash: no such inputs, or scipy has no such operation.")
    a("")
    a("| operation | corpus | corpus, scipy | search | N | search, scipy | > 1 ε | > 2 ε | worst input (group) |")
    a("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    order = list(inputs.OPS)
    names = sorted(set(ops) | set(res["corpus"]),
                   key=lambda o: (o not in inputs.OPS, order.index(o) if o in order else 0, o))
    for op in names:
        s = ops.get(op)
        c = res["corpus"].get(op)
        worst = s["worst"]["group"] if s and s["worst"] else (c["worst"]["id"] if c and c["worst"] else "")
        a(f"| {op} | {fmt(c and c['max'])} | {fmt(c and c['scipy_max'])} | {fmt(s and s['max'])} | "
          f"{s['n'] if s else '–'} | {fmt(s and s['scipy_max'])} | {s['over1'] if s else '–'} | "
          f"{s['over2'] if s else '–'} | {cell(worst)} |")
    a("")
    a("Not searched: " + "; ".join(f"`{k}` ({v})" for k, v in NOT_MEASURED.items())
      + "; `conjugate` (exact sign flips), `convert`, `compose`, `rotate_vectors`, `mean_batch`, "
      "`from_davenport`, `to_davenport` (the code of their single or Euler forms): these are "
      "measured on the corpus only.")
    a("")
    a("## Nearly equal rotations")
    a("")
    a("The operations that form the difference of two rotations, on pairs b = a·Exp(δ) "
      "(a Haar-random, δ about a random axis, both then scaled by random factors and rounded): "
      "the largest error in ε of versor / scipy at each |δ|. An error of k ε at |δ| = 1e-12 "
      "means the answer is right to about k·2.2e-16 relative, e.g. 1e12 ε is no digit at all.")
    a("")
    deltas = [f"delta {d:g}" for d in inputs.DELTAS]
    a("| operation | " + " | ".join(d.replace("delta ", "δ = ") for d in deltas) + " | random pairs | equal (δ ~ 1e-16) |")
    a("|---|" + "---:|" * (len(deltas) + 2))
    for op in inputs.DIFFERENCE_OPS:
        g = res["groups"].get(op)
        if not g:
            continue
        cells = []
        for d in deltas + ["random", "equal"]:
            # spline's groups are named by the step between its keys (0.5: the random column)
            s = g.get(d) or g.get(d.replace("delta", "key steps").replace("random", "key steps 0.5"))
            cells.append(f"{fmt(s and s['max'])} / {fmt(s and s['scipy_max'])}" if s else "–")
        a(f"| {op} | " + " | ".join(cells) + " |")
    a("")
    a("### Issue 28's figures, measured again")
    a("")
    a("Issue 28 quoted these (30 pairs per size, and 510 hidden high-precision cases); the same "
      "quantity from this search, for a check of the harness:")
    a("")
    a("| figure | issue 28 | this search |")
    a("|---|---:|---:|")
    ad = res["groups"].get("angular_distance", {})
    for d, quoted in ((1e-3, 9.6e-14), (1e-6, 9.9e-11), (1e-9, 1.5e-7), (1e-12, 1.7e-4)):
        s = ad.get(f"delta {d:g}")
        mine = f"{s['max'] * 2.0 ** -52:.1e}" if s and s["max"] is not None else "–"
        a(f"| angular_distance at δ = {d:g}, relative error | {quoted:.1e} | {mine} |")
    for op, quoted in (("rotate_vector", 4.1), ("to_euler", 5.2), ("power", 3.1), ("mean", 2.6),
                       ("to_matrix", 1.7)):
        s = ops.get(op)
        rnd = res["groups"].get(op, {}).get("random") or \
            res["groups"].get(op, {}).get("cluster spread 0.3")
        mine = f"{fmt(s and s['max'])} (random group: {fmt(rnd and rnd['max'])})" if s else "–"
        a(f"| {op}, max ε | {quoted} | {mine} |")
    a("")
    a("## Where versor is above 1 ε and 2 ε today")
    a("")
    over = [(op, s) for op, s in ops.items() if s["max"] is not None and s["max"] > 1]
    over.sort(key=lambda x: -x[1]["max"])
    corpus_over = [(op, c) for op, c in res["corpus"].items() if c["max"] is not None and c["max"] > 2]
    if not over and not corpus_over:
        a("None: every operation is within 1 ε on every input.")
    a(f"Above 2 ε in the search: {', '.join(f'`{op}`' for op, s in over if s['max'] > 2) or 'none'}. "
      f"Above 1 ε only: {', '.join(f'`{op}`' for op, s in over if s['max'] <= 2) or 'none'}. "
      "The worst input of each (a request body for `POST /v1/{op}`):")
    a("")
    for op, s in over:
        w = s["worst"]
        a(f"- `{op}`: {fmt(w['err'])} ε ({w['group']}; {s['over2']} of {s['n']} inputs above 2 ε, "
          f"{s['over1']} above 1 ε):")
        text = json.dumps(w["input"])
        if len(text) > 700:
            text = text[:300] + " …"
            a(f"  `{text}` (a batch: the whole input is in `target/accuracy/results-n{n}.json`)")
        else:
            a(f"  `{text}`")
    a("")
    a("### The exceptions, and why")
    a("")
    a("Issue 28 asks for every operation within 2 ε on the search, or a reason. These are "
      "the operations above 2 ε in this run, with the reason each is not closer; an operation "
      "above 2 ε without a recorded reason is listed as a regression to look at.")
    a("")
    for op, s_ in over:
        if s_["max"] <= 2:
            continue
        why = EXCEPTIONS.get(op)
        a(f"- `{op}` ({fmt(s_['max'])} ε; {s_['over2']} of {s_['n']} inputs above 2 ε): "
          + (why or "**no reason recorded: a regression to look at.**"))
    if not [op for op, s_ in over if s_["max"] > 2]:
        a("None: every operation is within 2 ε on every input of the search.")
    a("")
    a("### By input group")
    a("")
    a("The largest error in ε per group of inputs (inputs.py), for the operations above 1 ε "
      "that do not form differences (those are in the table by angle difference):")
    a("")
    a("| operation | group: versor / scipy |")
    a("|---|---|")
    for op, s in over:
        if op in inputs.DIFFERENCE_OPS:
            continue  # in the table by angle difference above
        g = res["groups"][op]
        cells = [f"{name} {fmt(v['max'])} / {fmt(v['scipy_max'])}" for name, v in g.items()]
        a(f"| {op} | " + cell("; ".join(cells)) + " |")
    a("")
    if corpus_over:
        a("Above 2 ε on the corpus (the worst vector's id, and why; an operation without a "
          "recorded reason is a regression to look at):")
        a("")
        for op, c in sorted(corpus_over, key=lambda x: -x[1]["max"]):
            why = CORPUS_NOTES.get(op) or "**no reason recorded: a regression to look at.**"
            a(f"- `{op}`: {fmt(c['max'])} ε, `{c['worst']['id']}` ({c['over2']} of {c['n']} "
              f"vectors above 2 ε): {why}")
        a("")
    refused = [(op, s) for op, s in list(ops.items()) if s["refused"]]
    if refused:
        a("Inputs the reference answers but versor refused (not counted in the maxima): "
          + "; ".join(f"`{op}` {s['refused']} ({', '.join(s['notes'])})" for op, s in refused) + ".")
        a("")
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=20000, help="inputs per operation (default 20000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ops", help="comma-separated operations (default: all searched)")
    ap.add_argument("--probe", default=probe_path())
    ap.add_argument("--cache", default=os.path.join(ROOT, "target", "accuracy"))
    ap.add_argument("--page", default=os.path.join(ROOT, "docs", "accuracy.md"))
    ap.add_argument("--no-page", action="store_true")
    ap.add_argument("--no-corpus", action="store_true")
    ap.add_argument("--json", help="write the full results here (default: target/accuracy/results-n<N>.json)")
    ap.add_argument("--page-from", metavar="JSON", help="only write the page from a results file")
    args = ap.parse_args()
    if args.page_from:
        with open(args.page_from, encoding="utf-8") as f:
            res = json.load(f)
        with open(args.page, "w", encoding="utf-8") as f:
            f.write(page(res, args, res.get("elapsed", 0)) + "\n")
        log(f"wrote {args.page}")
        return
    os.makedirs(args.cache, exist_ok=True)
    t0 = time.time()
    ops = args.ops.split(",") if args.ops else list(inputs.OPS)
    res = {"ops": {}, "groups": {}, "corpus": {},
           "when": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
           "commit": subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                    capture_output=True, text=True).stdout.strip()}
    for op in ops:
        n = max(1, args.n // COST.get(op, 1))
        rows, _ = load_or_make(op, n, args.seed, args.cache)
        answers = run_probe(args.probe, [(op, r["input"]) for r in rows])
        measure(op, rows, answers)
        res["ops"][op] = summary(rows)
        res["groups"][op] = by_group(rows)
        s = res["ops"][op]
        log(f"{op}: n={s['n']} max {fmt(s['max'])} eps, scipy {fmt(s['scipy_max'])}, "
            f">2 eps {s['over2']}, refused {s['refused']}")
    if not args.no_corpus:
        handled = {op for op in refs.wire.OPS if op not in NOT_MEASURED}
        rows = corpus_rows(args.cache, handled)
        answers = run_probe(args.probe, [(r["op"], r["input"]) for r in rows])
        by_op = {}
        for r, ans in zip(rows, answers):
            by_op.setdefault(r["op"], []).append((r, ans))
        for op, pairs in by_op.items():
            rs = [p[0] for p in pairs]
            measure(op, rs, [p[1] for p in pairs])
            res["corpus"][op] = summary(rs)
        log(f"corpus: {len(rows)} valid vectors of {len(by_op)} operations")
    elapsed = time.time() - t0
    res["elapsed"] = elapsed
    res["args"] = {"n": args.n, "seed": args.seed}
    res["ref_seconds"] = 0
    for op in ops:
        meta = os.path.join(args.cache, f"{op}-seed{args.seed}-n{max(1, args.n // COST.get(op, 1))}.meta.json")
        if os.path.exists(meta):
            with open(meta, encoding="utf-8") as f:
                res["ref_seconds"] += json.load(f)["seconds"]
    args.json = args.json or os.path.join(args.cache, f"results-n{args.n}.json")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(res, f, indent=1, default=str)
    if not args.no_page:
        with open(args.page, "w", encoding="utf-8") as f:
            f.write(page(res, args, elapsed) + "\n")
        log(f"wrote {args.page}")
    log(f"done in {elapsed:.0f} s")


if __name__ == "__main__":
    main()
