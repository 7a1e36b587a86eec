#!/usr/bin/env python3
"""Generate the versor test-vector corpus: vectors/{op}.json and vectors/lecture.json.

    python vectors/gen/generate.py            # write the files
    python vectors/gen/generate.py --check    # exit 1 if a committed file differs

Deterministic: inputs come from cases.py (seeded), expected values from expect.py (mpmath at
50 digits, each checked by a second formula), scipy's agreement from scipy_check.py.
"""

import argparse
import json
import math
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import cases  # noqa: E402
import expect  # noqa: E402
import rules  # noqa: E402
import releases  # noqa: E402
import scipy_check  # noqa: E402
from mpq import Refused  # noqa: E402
from wire import OPS, parse  # noqa: E402

VECTORS = os.path.dirname(HERE)
SCHEMA = "versor-vectors-v2.schema.json"

FLAGS = {
    "Identity": "The identity rotation (or its negative).",
    "HalfTurn": "A rotation by exactly pi (w = 0 in exact arithmetic): the sign of the axis is "
                "not fixed by the rotation.",
    "NearHalfTurn": "A rotation within 1e-3 of pi (pi - 1e-9, pi - 1e-6, ...): trace near -1.",
    "SmallAngle": "A rotation angle between 1e-12 and 1e-6: tests atan2 (not acos) and sinc forms.",
    "TinyNorm": "A quaternion or vector of norm ~1e-150 (or smaller): squares underflow without "
                "scaling.",
    "LargeNorm": "A quaternion or vector of norm ~1e150 or more: squares overflow without scaling.",
    "NonUnit": "A non-unit quaternion (norm 4, or the lecture's qa, qb).",
    "Subnormal": "Subnormal components.",
    "Random": "Seeded random input (cases.py), for coverage.",
    "Basis": "Products of the basis quaternions i, j, k.",
    "Antipodal": "q and -q, or nearly so: the same rotation.",
    "NearlyEqual": "Two (nearly) equal rotations.",
    "Cancellation": "The exact result is much smaller than the inputs.",
    "PureVector": "A quaternion with w = 0.",
    "NegativeReal": "A negative real quaternion: log has no unique axis; versor uses i.",
    "PrincipalBranch": "log and power use the principal branch of the quaternion (angle "
                       "atan2(|v|, w) up to pi), not the short arc of the rotation.",
    "Degrees": "Angles in degrees (\"degrees\": true).",
    "Extrapolation": "slerp with t outside [0, 1].",
    "LongArc": "slerp with \"shortest\": false and q0 . q1 < 0.",
    "SignFlip": "mean with members given as -q: the mean is invariant to each member's sign.",
    "Weighted": "Uneven weights.",
    "ZeroWeight": "Some weights are 0: those members or pairs do not count.",
    "EmptyWeights": "An empty list of weights means equal weights, as a missing one: proto3 "
                    "cannot tell an empty repeated field from an absent one, so neither door does.",
    "SinglePair": "align_vectors with one pair: the shortest arc taking b/|b| to a/|a| (as scipy).",
    "NonUniqueAlignment": "align_vectors whose answer is not unique (one anti-parallel pair): rule "
                          "align_single, warning rotation_not_unique.",
    "HaarStatistics": "random with a large count: checked statistically (rule haar_statistics).",
    "Reproducible": "random: the exact quaternions of SplitMix64 + Shoemake (docs/api.md).",
    "NonOrthogonal": "A matrix measurably non-orthogonal (max|R^T R - I| > 1e-12) accepted within "
                     "the tolerance: expected is the nearest rotation, tol covers the error.",
    "Orthonormalize": "\"orthonormalize\": true: the nearest rotation (SVD polar factor).",
    "Tolerance": "An explicit \"tolerance\".",
    "Reflection": "A matrix with det < 0.",
    "NotARotation": "A matrix that is not a rotation within the tolerance.",
    "NearGimbalLock": "Euler middle angle within 1e-6 of its singular value.",
    "GimbalThreshold": "Euler middle angle within rounding of the 1e-7 threshold: gimbal_lock is "
                       "not compared.",
    "SignAmbiguous": "Canonical output with w within rounding of 0: compared up to sign "
                     "(rule rotation).",
    "Lecture": "A worked example of the lecture; its printed 4-digit value is in the comment.",
    "BugNalgebra180": "nalgebra returned the identity for this 180-degree matrix.",
    "BugGlamEulerRange": "glam returned Euler angles beyond +-pi near gimbal lock.",
    "BugSlerpNaN": "Libraries returned NaN from slerp of (nearly) equal quaternions.",
    "BugMeanAntipodalNaN": "Libraries returned NaN for the mean of [q, -q].",
    "BugReflectionAccepted": "Libraries accepted a reflection as a 180-degree rotation.",
    "BugLogFactor2": "Libraries returned log of a unit quaternion off by a factor 2.",
    "Malformed": "The request does not match the wire format (missing, unknown or mistyped "
                 "field, wrong length).",
    "NonFinite": "NaN or +-Infinity (as the strings \"NaN\", \"Infinity\", \"-Infinity\").",
    "ZeroQuaternion": "A zero (or subnormal-only) quaternion where a rotation or an inverse is "
                      "needed.",
    "Overflow": "The exact result is beyond the f64 range: refused with overflow.",
    "ShapeMismatch": "Lists of mismatched or zero length.",
    "BadWeights": "A negative weight, or all weights zero.",
    "InvalidAxis": "A zero axis or vector where a direction is needed.",
    "BadSequence": "Not one of the 24 Euler sequences.",
    "Layout": "Flat quaternions in an explicit \"layout\" (\"wxyz\" or \"xyzw\"), or \"to_layout\".",
    "Broadcast": "One quaternion (or vector) for N of the other operand.",
    "GimbalLock": "Some items are Euler angles in gimbal lock: their indices are in gimbal_lock.",
    "BatchTooLarge": "More items than the service's limit (default 10,000,000).",
}
import cases_more  # noqa: E402

FLAGS.update(cases_more.FLAGS)
for k, v in scipy_check.REASONS.items():
    FLAGS[k] = "scipy differs: " + v + "."

import cases_motion  # noqa: E402

cases_motion.install(cases, expect, FLAGS)
import cases_spline  # noqa: E402

cases_spline.install(cases, expect, FLAGS)
import cases_close  # noqa: E402

cases_close.install(cases, cases_more, FLAGS)
# align_vectors' primary pair and sensitivity (cases_more.py) extend the base op's truth.
expect.e_align_vectors = cases_more.align_vectors_with_extensions(expect.e_align_vectors)
cases.c_align_vectors = cases_more.c_align_vectors_with_extensions(cases.c_align_vectors)
FLAGS.update(cases_more.FLAGS)

# Upstream reports behind a flag: {"project": "owner/name", "issue": number, "url": ...}.
def _gh(project, issue):
    return {"project": project, "issue": issue,
            "url": f"https://github.com/{project}/issues/{issue}"}


LINKS = {
    "BugNalgebra180": [_gh("dimforge/nalgebra", 1078), _gh("dimforge/nalgebra", 1512)],
    "BugSlerpNaN": [_gh("dfki-ric/pytransform3d", 45), _gh("mosra/magnum", 117),
                    _gh("playcanvas/engine", 39)],
}

HEADERS = {
    "algebra": "Quaternion algebra: the quaternion is just four numbers; nothing is normalised.",
    "rotation": "Rotations: every quaternion is normalised first; zero, subnormal-only or "
                "non-finite ones are invalid_quaternion.",
    "conversion": "Conversions between rotation representations (docs/conventions.md).",
    "batch": "Batches: flat arrays of N items; each item is exactly the single operation's answer "
             "(convert: to_Y(from_X(item)); rotate_vectors: rotate_vector; compose: multiply).",
}


def floats(x, key=None):
    """JSON numbers of an input as floats (1 -> 1.0), except the integers seed and count."""
    if isinstance(x, dict):
        return {k: floats(v, k) for k, v in x.items()}
    if isinstance(x, list):
        return [floats(v, key) for v in x]
    if isinstance(x, int) and not isinstance(x, bool) and key not in ("seed", "count", "primary", "order"):
        return float(x)
    return x


# Flags of inputs whose answer is the difference of nearly equal rotations, where scipy's f64
# relative rotation may miss a relative tolerance (scipy_check.REASONS["ScipyCancellation"]).
CLOSE_HINTS = {"CloseRotations", "SmallAngle", "NearlyEqual", "TinyStep"}


def small_step(op, inp, body):
    """True when the answer is the (relative-tolerance) angle or rate of a step below 0.1 rad, or
    a part of a relative rotation below 0.1."""
    deg = math.pi / 180 if inp.get("degrees", False) else 1.0
    if op in ("angular_distance", "approx_equal"):
        angs = [body["angle"]]
    elif op in ("angular_distance_batch", "approx_equal_batch"):
        angs = body["angles"]
    elif op == "angular_velocity":
        angs = [math.sqrt(sum(c * c for c in body["angular_velocity"])) * inp["dt"]]
    elif op == "relative":
        q = body["quaternion"]
        angs = [abs(q["w"]), max(abs(q[k]) for k in "xyz")]  # rel_parts: either part small
    else:
        return False
    return any(0 < a * deg < 0.1 for a in angs)


def build_test(op, c, tid):
    inp = c["input"] = floats(c["input"])
    t = {"id": tid}
    if op is None:
        t["op"] = c["op"]
    real_op = op or c["op"]
    t["comment"] = c["comment"]
    flags = list(c["flags"])
    source = "lecture" if "lecture" in c else "mpmath"
    if "error" in c:
        try:
            parse(real_op, inp) if isinstance(inp, dict) else parse(real_op, inp)
            expect.expect(real_op, inp)
            raise AssertionError(f"{tid}: expected {c['error']}, but the input is accepted")
        except Refused as e:
            assert e.code == c["error"], f"{tid}: expected {c['error']}, reference says {e.code}"
        sc, reason = scipy_check.compare_invalid(real_op, inp, c["error"], flags)
        flags = [f for f in flags if f not in scipy_check.REASONS] + ([reason] if reason else [])
        t.update(flags=sorted(set(flags)), source=source, input=inp, result="invalid",
                 error=c["error"], scipy=sc)
        return t
    try:
        body, rule, tol, extra = expect.expect(real_op, inp)
    except Refused as e:
        raise AssertionError(f"{tid}: refused with {e.code}: {e}") from None
    # the generator's stated reason for an absolute tolerance the lint would refuse
    why = [f for f in extra if f.startswith(rules.TOL_MARK)]
    flags += [f for f in extra if f not in why]
    if why:
        t["comment"] = f"{c['comment']}; {why[0]}"
    if "lecture" in c:
        check_lecture(tid, real_op, inp, body, c["lecture"])
    t.update(flags=sorted(set(flags)), source=source, input=inp, result="valid", expected=body,
             rule=rule, tol=tol)
    if set(t["flags"]) & CLOSE_HINTS or small_step(real_op, inp, body):
        # a hint only: the vector keeps it where scipy really differs (below)
        t["flags"] = sorted(set(t["flags"]) | {"ScipyCancellation"})
    probe = {"rule": rule, "tol": tol, "expected": body, "input": inp, "flags": t["flags"]}
    if rule != "haar_statistics":
        assert rules.check(probe, body) is None, (tid, rules.check(probe, body))
        sc, reason = scipy_check.compare(real_op, inp, body, rule, tol, t["flags"])
    else:
        sc, reason = {"status": "not_applicable"}, None
    # scipy-reason flags in cases are hints: a vector carries one only where scipy really differs
    t["flags"] = sorted({f for f in t["flags"] if f not in scipy_check.REASONS}
                        | ({reason} if reason else set()))
    t["scipy"] = sc
    return t


def check_lecture(tid, op, inp, body, value):
    if op == "to_euler":
        test = {"rule": "euler", "tol": 1e-4, "expected": value, "input": inp, "flags": []}
    elif "quaternion" in value:
        test = {"rule": "rotation" if op in ("normalize",) else "abs", "tol": 1e-4,
                "expected": value, "input": inp, "flags": []}
    else:
        test = {"rule": "abs", "tol": 1e-4, "expected": value, "input": inp, "flags": []}
    why = rules.check(test, body)
    assert why is None, f"{tid}: mpmath disagrees with the lecture: {why}"


def note(flag):
    """A flag's note: its description, bug type and upstream links (where there are any)."""
    n = {"description": FLAGS[flag], "bugType": releases.bug_type(flag)}
    if flag in LINKS:
        n["links"] = LINKS[flag]
    return n


def build_file(op, clist):
    tests = []
    for c in clist:
        tid = f"{op or 'lecture'}/{c['slug']}"
        tests.append(build_test(op, c, tid))
    if op is None:
        header = ["The lecture's worked examples (several operations: each test names its op).",
                  "source \"lecture\": the value the lecture prints (4 digits, in the comment), "
                  "computed here exactly by mpmath from the f64 input."]
    else:
        fam = OPS[op][0]
        header = [f"Test vectors for POST /v1/{op}.", HEADERS[fam],
                  "Generated by vectors/gen/generate.py: do not edit by hand."]
    used = sorted({f for t in tests for f in t["flags"]})
    doc = {"schema": SCHEMA, "version": releases.version()}
    doc["op"] = op or "mixed"
    doc["header"] = header if op else header + ["Generated by vectors/gen/generate.py: do not "
                                                "edit by hand."]
    doc["notes"] = {f: note(f) for f in used}
    doc["numberOfTests"] = len(tests)
    doc["tests"] = tests
    return doc


# ---------------------------------------------------------------- canonical JSON
def dumps(x, indent=0):
    compact = json.dumps(x, ensure_ascii=False, allow_nan=False, separators=(", ", ": "))
    if not isinstance(x, (dict, list)) or (len(compact) + indent <= 100 and not _has_big(x)):
        return compact
    pad = " " * (indent + 2)
    if isinstance(x, dict):
        if not x:
            return "{}"
        items = [f"{pad}{json.dumps(k)}: {dumps(v, indent + 2)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"
    if not x:
        return "[]"
    items = [pad + dumps(v, indent + 2) for v in x]
    return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"


def _has_big(x):
    return isinstance(x, dict) and ("tests" in x or "input" in x)


def render(doc):
    return dumps(doc) + "\n"


def machine_free(path, text):
    """What --check compares: everything but the scipy cross-check's annotations.

    scipy's answers differ in the last bits from one CPU to another (numpy and OpenBLAS pick
    their SIMD kernels at run time), so its `max_diff`, and for a few borderline vectors its
    agree/differ status and reason flag, are facts about the machine that ran the generator.
    The inputs, expected values, rules, tolerances and the other flags are not, and must match
    exactly. The cross-check itself still runs: a difference without a reason flag fails.
    """
    if path.endswith(".txt"):  # an ids file: ids and digests of what is compared, no scipy
        return text
    if path.endswith(".md"):
        keep, skip = [], False
        for line in text.splitlines():
            if line.startswith("| scipy | vectors |"):
                skip = True
            elif skip and not line.startswith("|"):
                skip = False
            # the bug types' row of the scipy reasons counts what the scipy table counts
            if not skip and not line.startswith("| `peer_difference`"):
                keep.append(line)
        return "\n".join(keep)
    doc = json.loads(text)
    for t in doc.get("tests", []):
        t.pop("scipy", None)
        t["flags"] = [f for f in t.get("flags", []) if f not in scipy_check.REASONS]
    return doc


# ---------------------------------------------------------------- counts
def counts_table(docs):
    lines = ["| file | valid | invalid | total |", "|---|---:|---:|---:|"]
    tv = ti = 0
    for name, doc in docs:
        v = sum(t["result"] == "valid" for t in doc["tests"])
        i = len(doc["tests"]) - v
        tv += v
        ti += i
        lines.append(f"| {name} | {v} | {i} | {v + i} |")
    lines.append(f"| **all** | **{tv}** | **{ti}** | **{tv + ti}** |")
    return "\n".join(lines)


def scipy_summary(docs):
    from collections import Counter
    c = Counter()
    for _, doc in docs:
        for t in doc["tests"]:
            s = t["scipy"]
            why = [f for f in t["flags"] if f in scipy_check.REASONS]
            c[(s["status"], why[0] if why else "")] += 1
    lines = ["| scipy | vectors |", "|---|---:|"]
    for (st, reason), n in sorted(c.items()):
        lines.append(f"| {st}{': ' + reason if reason else ''} | {n} |")
    return "\n".join(lines)


BEGIN, END = "<!-- BEGIN GENERATED COUNTS -->", "<!-- END GENERATED COUNTS -->"


def bug_type_table(docs):
    from collections import Counter
    tests, flags = Counter(), {}
    for _, doc in docs:
        for t in doc["tests"]:
            for kind in {releases.bug_type(f) for f in t["flags"]}:
                tests[kind] += 1
        for f in doc["notes"]:
            flags.setdefault(releases.bug_type(f), set()).add(f)
    lines = ["| bugType | what it catches | flags | tests |", "|---|---|---|---:|"]
    for kind, what in releases.BUG_TYPES.items():
        names = ", ".join(f"`{f}`" for f in sorted(flags.get(kind, ())))
        lines.append(f"| `{kind}` | {what} | {names} | {tests[kind]} |")
    return "\n".join(lines)


def readme_with_counts(text, docs):
    block = (f"{BEGIN}\n{counts_table(docs)}\n\n{scipy_summary(docs)}\n\nBug types (a test counts "
             f"once for each type among its flags):\n\n{bug_type_table(docs)}\n{END}")
    if BEGIN in text:
        a, rest = text.split(BEGIN, 1)
        _, b = rest.split(END, 1)
        return a + block + b
    return text + "\n" + block + "\n"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true", help="exit 1 if a committed file differs")
    ap.add_argument("--only", help="generate one op (debugging)")
    args = ap.parse_args()
    t0 = time.time()
    docs = []
    ops = [args.only] if args.only else list(OPS)
    for op in ops:
        if op == "lecture":
            docs.append(("lecture.json", build_file(None, cases.c_lecture())))
            continue
        clist = getattr(cases, "c_" + op, None) or getattr(cases_more, "c_" + op)
        clist = clist()
        docs.append((f"{op}.json", build_file(op, clist)))
    if not args.only:
        docs.append(("lecture.json", build_file(None, cases.c_lecture())))
    ids = [t["id"] for _, d in docs for t in d["tests"]]
    dup = {i for i in ids if ids.count(i) > 1} if len(ids) != len(set(ids)) else set()
    assert not dup, f"duplicate ids: {sorted(dup)[:10]}"
    files = {os.path.join(VECTORS, name): render(doc) for name, doc in docs}
    if not args.only:
        tests = [t for _, d in docs for t in d["tests"]]
        files[os.path.join(releases.IDS, releases.version() + ".txt")] = releases.ids_text(tests)
    if not args.only:
        rp = os.path.join(VECTORS, "README.md")
        old = open(rp).read() if os.path.exists(rp) else ""
        files[rp] = readme_with_counts(old, docs)
    bad = []
    for path, text in files.items():
        if args.check:
            cur = open(path).read() if os.path.exists(path) else None
            if cur is None or machine_free(path, cur) != machine_free(path, text):
                bad.append(os.path.relpath(path, VECTORS))
        else:
            with open(path, "w") as f:
                f.write(text)
    print(counts_table(docs))
    print(scipy_summary(docs))
    print(f"{len(ids)} vectors in {len(docs)} files, {time.time() - t0:.1f} s")
    if bad:
        print("differs from the generator:", ", ".join(bad), file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
