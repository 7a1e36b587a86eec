"""The corpus's version, bug types and id history (format v2, issue 31).

- The version is the top entry of vectors/CHANGELOG.md (`## X.Y.Z (date)`), the one place it is
  written; the generator copies it into every file.
- Every note (flag) has a bug type from BUG_TYPES; FLAG_BUG_TYPE gives it, and the generator
  stops on a flag without one, so the table cannot fall behind the flags.
- vectors/ids/X.Y.Z.txt lists every test id of release X.Y.Z with a digest of what a consumer
  compares (input, result, expected, rule, tol, error). The lint holds each release to the
  rules of vectors/README.md: an id once released never disappears unless it is listed in
  vectors/ids/retired.txt, a retired id never comes back, and a changed digest needs a new
  major version.
"""

import hashlib
import json
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
VECTORS = os.path.dirname(HERE)
IDS = os.path.join(VECTORS, "ids")
CHANGELOG = os.path.join(VECTORS, "CHANGELOG.md")

BUG_TYPES = {
    "edge_case": "a boundary of the domain: the identity, a half turn, an empty or repeated "
                 "input, a query on a key",
    "gimbal_lock": "Euler or Davenport angles at or near the singular middle angle",
    "double_cover": "q and -q are one rotation: signs, short and long arcs, branches",
    "non_unit_input": "a quaternion that is not of norm 1, which must be normalised first",
    "non_orthogonal_input": "a matrix that is not exactly a rotation: non-orthogonal, a "
                            "reflection, or far from any rotation",
    "convention": "a choice a library makes silently: units, layouts, frames, orders, axes",
    "precision": "an answer that cancellation or a poorly conditioned formula loses digits of: "
                 "small angles, nearly equal rotations, near half turns",
    "scale": "magnitudes whose squares overflow or underflow, subnormals, extreme time steps",
    "invalid_input": "a request that must be refused, with the contract's error code",
    "coverage": "ordinary inputs, seeded or worked by hand, that exercise the operation widely",
    "peer_difference": "a named reason why scipy's answer differs (scipy is a witness, not the "
                       "reference)",
}

FLAG_BUG_TYPE = {
    "Antipodal": "double_cover", "SignFlip": "double_cover", "SignAmbiguous": "double_cover",
    "ShortArc": "double_cover", "LongArc": "double_cover", "PrincipalBranch": "double_cover",
    "NegativeReal": "double_cover", "BugMeanAntipodalNaN": "double_cover",
    "Identity": "edge_case", "HalfTurn": "edge_case", "OnKey": "edge_case",
    "RepeatedKey": "edge_case", "PureVector": "edge_case", "SinglePair": "edge_case",
    "NonUniqueAlignment": "edge_case", "ZeroWeight": "edge_case", "EmptyWeights": "edge_case",
    "BackwardStep": "edge_case", "GyroWrap": "edge_case", "BugNalgebra180": "edge_case",
    "BugSlerpNaN": "edge_case", "NearThreshold": "edge_case",
    "NearGimbalLock": "gimbal_lock", "GimbalThreshold": "gimbal_lock", "GimbalLock": "gimbal_lock",
    "BugGlamEulerRange": "gimbal_lock",
    "NonUnit": "non_unit_input",
    "NonOrthogonal": "non_orthogonal_input", "Orthonormalize": "non_orthogonal_input",
    "Tolerance": "non_orthogonal_input", "Reflection": "non_orthogonal_input",
    "NotARotation": "non_orthogonal_input", "BugReflectionAccepted": "non_orthogonal_input",
    "Degrees": "convention", "Layout": "convention", "BodyFrame": "convention",
    "WorldFrame": "convention", "Davenport": "convention", "DavenportFlip": "convention",
    "Inverse": "convention", "Extrapolation": "convention", "Extrapolate": "convention",
    "BugLogFactor2": "convention",
    "SmallAngle": "precision", "NearHalfTurn": "precision", "NearHalfTurnStep": "precision",
    "CloseRotations": "precision", "NearlyEqual": "precision", "Cancellation": "precision",
    "TinyStep": "precision",
    "TinyNorm": "scale", "LargeNorm": "scale", "Subnormal": "scale", "AxisScale": "scale",
    "LargeDt": "scale",
    "Malformed": "invalid_input", "NonFinite": "invalid_input", "ZeroQuaternion": "invalid_input",
    "Overflow": "invalid_input", "ShapeMismatch": "invalid_input", "BadWeights": "invalid_input",
    "InvalidAxis": "invalid_input", "BadSequence": "invalid_input", "BadFrame": "invalid_input",
    "BadOrder": "invalid_input", "BadTolerance": "invalid_input",
    "NonIncreasing": "invalid_input", "OutOfRange": "invalid_input",
    "BatchTooLarge": "invalid_input", "NotOrthogonal": "invalid_input",
    "Random": "coverage", "Basis": "coverage", "Lecture": "coverage", "Gathered": "coverage",
    "Reproducible": "coverage", "HaarStatistics": "coverage", "Weighted": "coverage",
    "Broadcast": "coverage", "BroadcastDt": "coverage", "PrimaryPair": "coverage",
    "Sensitivity": "coverage", "SplineOrder1": "coverage", "SplineOrder2": "coverage",
}


def bug_type(flag):
    """The bug type of a flag; every scipy reason is a peer difference."""
    if flag.startswith("Scipy"):
        return "peer_difference"
    assert flag in FLAG_BUG_TYPE, f"flag {flag} has no bug type: add it to FLAG_BUG_TYPE"
    return FLAG_BUG_TYPE[flag]


def version():
    """The corpus version: the first `## X.Y.Z` heading of vectors/CHANGELOG.md."""
    for line in open(CHANGELOG):
        m = re.match(r"## (\d+)\.(\d+)\.(\d+)\b", line)
        if m:
            return ".".join(m.groups())
    raise SystemExit("vectors/CHANGELOG.md has no '## X.Y.Z' release heading")


def digest(test):
    """What a consumer compares, hashed: a change of any of it is a major change."""
    keep = {k: test.get(k) for k in ("input", "result", "expected", "rule", "tol", "error")}
    text = json.dumps(keep, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def ids_text(tests):
    return "".join(f"{t['id']} {digest(t)}\n" for t in sorted(tests, key=lambda t: t["id"]))


def releases():
    """Every released id list, oldest first: [(version tuple, {id: digest})]."""
    out = []
    for name in os.listdir(IDS):
        m = re.fullmatch(r"(\d+)\.(\d+)\.(\d+)\.txt", name)
        if m:
            pairs = (line.split() for line in open(os.path.join(IDS, name)) if line.strip())
            out.append((tuple(int(g) for g in m.groups()), dict(pairs)))
    return sorted(out)


def retired():
    path = os.path.join(IDS, "retired.txt")
    if not os.path.exists(path):
        return set()
    return {line.split()[0] for line in open(path) if line.strip() and not line.startswith("#")}


def check(tests):
    """The release rules over the current tests; a list of problems."""
    problems = []
    cur = tuple(int(x) for x in version().split("."))
    now = {t["id"]: digest(t) for t in tests}
    gone = retired()
    for tid in sorted(gone & set(now)):
        problems.append(f"{tid}: a retired id is back (vectors/ids/retired.txt)")
    rels = releases()
    if not rels or rels[-1][0] != cur:
        problems.append(f"vectors/ids/{version()}.txt is missing: run vectors/gen/generate.py")
    for ver, ids in rels:
        if ver > cur:
            problems.append(f"vectors/ids/{'.'.join(map(str, ver))}.txt is newer than the "
                            f"CHANGELOG's version {version()}")
            continue
        name = ".".join(map(str, ver))
        for tid in sorted(set(ids) - set(now) - gone):
            problems.append(f"{tid}: released in {name}, now missing and not retired")
        if ver[0] < cur[0] or ver == cur:
            continue
        for tid in sorted(set(ids) & set(now)):
            if ids[tid] != now[tid]:
                problems.append(f"{tid}: its input, expected value or rule changed since {name}: "
                                f"a major change (bump the major version in CHANGELOG.md)")
    return problems
