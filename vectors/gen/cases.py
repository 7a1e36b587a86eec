"""The test cases: inputs only. Expected values come from expect.py, never from here.

Each builder returns a list of cases: dict(slug, comment, flags, input[, error][, op]).
An id is "{op}/{slug}": slugs say what the test is, so adding a case never renumbers others.
Random families draw from their own seeded generator (random.Random("versor/" + family)).
"""

import math
import random

from expect import SEQS
from wire import OPS

PI = math.pi
S3 = math.sqrt(3.0)


def Q(w, x, y, z):
    return {"w": float(w), "x": float(x), "y": float(y), "z": float(z)}


def T(q):
    return (q["w"], q["x"], q["y"], q["z"])


def scale(q, s):
    return Q(*(c * s for c in T(q)))


def rng(name):
    return random.Random("versor/" + name)


def rand_unit(r):
    while True:
        v = [r.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(c * c for c in v))
        if n > 1e-3:
            return Q(*(c / n for c in v))


def rand_vec(r, s=1.0):
    return [r.uniform(-s, s) for _ in range(3)]


def aa(axis, angle):
    n = math.sqrt(sum(c * c for c in axis))
    s = math.sin(angle / 2) / n
    return Q(math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def case(slug, comment, input_, flags=(), error=None, **kw):
    c = {"slug": slug, "comment": comment, "flags": list(flags), "input": input_}
    if error:
        c["error"] = error
    c.update(kw)
    return c


OBL = [1.0, 2.0, 3.0]
ID = Q(1, 0, 0, 0)
QA = Q(1, 1, 0, 0)
QB = Q(2, 0, -2 * S3, 0)
X90 = aa([1, 0, 0], PI / 2)

SCALES = [("1e-150", 1e-150, "TinyNorm"), ("1e150", 1e150, "LargeNorm"), ("4", 4.0, "NonUnit")]
SCALE_200 = ("1e200", 1e200, "LargeNorm")

SPECIAL_UNARY = [
    ("identity", ID, ["Identity"]),
    ("minus-identity", Q(-1, 0, 0, 0), ["Identity"]),
    ("i", Q(0, 1, 0, 0), ["HalfTurn"]),
    ("j", Q(0, 0, 1, 0), ["HalfTurn"]),
    ("k", Q(0, 0, 0, 1), ["HalfTurn"]),
    ("half-turn-oblique", aa(OBL, PI), ["HalfTurn"]),
    ("all-halves", Q(0.5, 0.5, 0.5, 0.5), []),
    ("x90", X90, []),
    ("y-minus-120", aa([0, 1, 0], -2 * PI / 3), []),
    ("half-turn-minus-1e-9", aa(OBL, PI - 1e-9), ["NearHalfTurn"]),
    ("half-turn-minus-1e-6", aa(OBL, PI - 1e-6), ["NearHalfTurn"]),
    ("angle-1e-12", aa(OBL, 1e-12), ["SmallAngle"]),
    ("angle-1e-9", aa(OBL, 1e-9), ["SmallAngle"]),
    ("angle-1e-6", aa(OBL, 1e-6), ["SmallAngle"]),
    ("w-negative", Q(-0.8, 0.36, -0.48, 0.0), []),
    ("lecture-qa", QA, ["NonUnit"]),
    ("lecture-qb", QB, ["NonUnit"]),
]


def unary_pool(name, scales=SCALES, n_random=26):
    out = []
    for slug, q, fl in SPECIAL_UNARY:
        out.append((slug, q, fl))
    base = aa(OBL, 0.7)
    for sname, s, fl in scales:
        out.append((f"norm-{sname}", scale(base, s), [fl]))
        out.append((f"norm-{sname}-w-negative", scale(Q(-0.8, 0.36, -0.48, 0.0), s), [fl]))
    r = rng(name)
    for i in range(n_random):
        q = rand_unit(r)
        if i % 3 == 1:
            q = scale(q, r.uniform(0.1, 10))
        out.append((f"random-{i}", q, ["Random"]))
    return out


def unary_cases(op, scales=SCALES, extra=(), n_random=26, key="q", flags_for=None):
    out = []
    for slug, q, fl in unary_pool(op, scales, n_random):
        out.append(case(slug, f"{op} of {slug}", {key: q}, fl))
    out.extend(extra)
    return out


PAIRS_SPECIAL = [
    ("identity-identity", ID, ID, ["Identity"]),
    ("i-j", Q(0, 1, 0, 0), Q(0, 0, 1, 0), ["Basis"]),
    ("j-i", Q(0, 0, 1, 0), Q(0, 1, 0, 0), ["Basis"]),
    ("j-k", Q(0, 0, 1, 0), Q(0, 0, 0, 1), ["Basis"]),
    ("k-i", Q(0, 0, 0, 1), Q(0, 1, 0, 0), ["Basis"]),
    ("i-i", Q(0, 1, 0, 0), Q(0, 1, 0, 0), ["Basis"]),
    ("q-minus-q", X90, scale(X90, -1.0), ["Antipodal"]),
    ("q-q", X90, X90, []),
    ("lecture-qa-qb", QA, QB, ["NonUnit"]),
    ("lecture-qb-qa", QB, QA, ["NonUnit"]),
    ("half-turns-x-y", Q(0, 1, 0, 0), aa([0, 1, 0], PI), ["HalfTurn"]),
    ("near-equal", aa(OBL, 0.3), aa(OBL, 0.3 + 1e-9), ["NearlyEqual"]),
    ("orthogonal", Q(0.5, 0.5, 0.5, 0.5), Q(0.5, -0.5, 0.5, -0.5), []),
]


def binary_pool(name, scales, n_random=28):
    out = list(PAIRS_SPECIAL)
    a0, b0 = aa(OBL, 0.7), aa([-2, 0.5, 1], 2.1)
    for sname, s, fl in scales:
        out.append((f"norms-{sname}", scale(a0, s), scale(b0, s), [fl]))
        out.append((f"norms-1-{sname}", a0, scale(b0, s), [fl]))
    r = rng(name)
    for i in range(n_random):
        a, b = rand_unit(r), rand_unit(r)
        if i % 2:
            a, b = scale(a, r.uniform(0.1, 10)), scale(b, r.uniform(0.1, 10))
        out.append((f"random-{i}", a, b, ["Random"]))
    return out


def binary_cases(op, scales=SCALES, keys=("a", "b"), n_random=28):
    return [case(slug, f"{op}({keys[0]}, {keys[1]}) for {slug}", {keys[0]: a, keys[1]: b}, fl)
            for slug, a, b, fl in binary_pool(op, scales, n_random)]


# ---------------------------------------------------------------- generic invalid inputs
WRONG_TYPE = {"Q": [1.0, 0.0, 0.0, 0.0], "V": "1, 2, 3", "num": "1.5", "bool": "yes", "seq": 123,
              "u64": 1.5, "M": [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
              "listQ": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}, "listV": [1.0, 0.0, 0.0],
              "listnum": 1.0}


def wrong_shape(t, v):
    if t == "Q":
        return {k: v[k] for k in "wxy"}
    if t == "V":
        return v[:2]
    if t == "M":
        return [v[0], v[1][:2], v[2]]
    if t == "listV":
        return [v[0] + [0.0]] + v[1:]
    if t == "listQ":
        return [{k: v[0][k] for k in "wxy"}] + v[1:]
    if t == "u64":
        return -1
    if t == "num":
        return [v]
    return None


def malformed(op, base):
    _, req, opt, _, _ = OPS[op]
    out = []
    first = next(iter(req))
    t = req[first]
    inp = {k: v for k, v in base.items() if k != first}
    out.append(case(f"malformed-missing-{first}", f"required field {first!r} missing", inp,
                    ["Malformed"], "malformed_request"))
    for k, t in req.items():
        inp = dict(base)
        inp[k] = WRONG_TYPE[t]
        out.append(case(f"malformed-type-{k}", f"{k!r} has the wrong JSON type", inp,
                        ["Malformed"], "malformed_request"))
    inp = dict(base)
    if "degrees" in opt:
        inp["degree"] = True
        out.append(case("malformed-unknown-degree", "mistyped option 'degree' (must not mean "
                        "radians silently)", inp, ["Malformed"], "malformed_request"))
    inp = dict(base)
    inp["extra"] = 1.0
    out.append(case("malformed-unknown-field", "unknown field 'extra'", inp, ["Malformed"],
                    "malformed_request"))
    for k, t in req.items():
        ws = wrong_shape(t, base[k])
        if ws is not None:
            inp = dict(base)
            inp[k] = ws
            out.append(case(f"malformed-shape-{k}", f"{k!r} has the wrong length or shape", inp,
                            ["Malformed"], "malformed_request"))
    if any(t == "Q" for t in req.values()):
        k = next(k for k, t in req.items() if t == "Q")
        inp = dict(base)
        inp[k] = dict(base[k], v=0.0)
        out.append(case(f"malformed-extra-key-{k}", f"{k!r} has a fifth key", inp,
                        ["Malformed"], "malformed_request"))
        inp = dict(base)
        inp[k] = dict(base[k], w="one")
        out.append(case(f"malformed-string-number-{k}", f"{k}.w is a string that is not "
                        "NaN/Infinity/-Infinity", inp, ["Malformed"], "malformed_request"))
    for k, t in opt.items():
        if t == "bool":
            inp = dict(base)
            inp[k] = 1
            out.append(case(f"malformed-type-{k}", f"option {k!r} is a number, not a boolean",
                            inp, ["Malformed"], "malformed_request"))
    out.append(case("malformed-not-object", "the body is a JSON array", [base],
                    ["Malformed"], "malformed_request"))
    return out


def nonfinite(op, base):
    _, req, opt, rotq, _ = OPS[op]
    out = []
    specials = ["NaN", "Infinity", "-Infinity"]
    for k, t in req.items():
        code = "invalid_quaternion" if k in rotq else "non_finite_input"
        for i, s in enumerate(specials):
            inp = dict(base)
            if t == "Q":
                inp[k] = dict(base[k], **{"wxyz"[i + 1]: s})
                where = f"{k}.{'wxyz'[i + 1]}"
            elif t == "V":
                inp[k] = list(base[k])
                inp[k][i] = s
                where = f"{k}[{i}]"
            elif t == "M":
                inp[k] = [list(r) for r in base[k]]
                inp[k][i][2 - i] = s
                where = f"{k}[{i}][{2 - i}]"
            elif t == "num":
                inp[k] = s
                where = k
            elif t == "listQ":
                inp[k] = [dict(q) for q in base[k]]
                inp[k][-1]["wxyz"[i]] = s
                where = f"{k}[-1].{'wxyz'[i]}"
            elif t == "listV":
                inp[k] = [list(v) for v in base[k]]
                inp[k][-1][i] = s
                where = f"{k}[-1][{i}]"
            else:
                continue
            out.append(case(f"nonfinite-{k}-{s.lower().lstrip('-') + ('-neg' if s[0] == '-' else '')}",
                            f"{where} is {s}", inp, ["NonFinite"], code))
    for k, t in opt.items():
        if t == "listnum" and k in base:
            for i, s in enumerate(specials):
                inp = dict(base)
                inp[k] = list(base[k])
                inp[k][i % len(inp[k])] = s
                out.append(case(f"nonfinite-{k}-{s.lower().lstrip('-') + ('-neg' if s[0] == '-' else '')}",
                                f"{k}[{i % len(inp[k])}] is {s}", inp, ["NonFinite"],
                                "non_finite_input"))
    return out


def zero_rotation(op, base, keys):
    out = []
    for k in keys:
        b = base[k]
        for slug, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(-0.0, 0, -0.0, 0)),
                        ("subnormal", Q(5e-324, 0, 0, 0)),
                        ("subnormal-mixed", Q(1e-310, -2e-310, 0, 3e-320))):
            inp = dict(base)
            if isinstance(b, list):
                inp[k] = list(b) + [q]
            else:
                inp[k] = q
            out.append(case(f"{k}-{slug}", f"{k} is a {slug.replace('-', ' ')} quaternion: no "
                            "rotation", inp, ["ZeroQuaternion"], "invalid_quaternion"))
    return out


def invalid_generic(op, base, rot_keys=()):
    return malformed(op, base) + nonfinite(op, base) + (zero_rotation(op, base, rot_keys)
                                                        if rot_keys else [])


def overflow_cases(op, inputs):
    return [case(f"overflow-{slug}", comment, inp, ["Overflow"], "overflow")
            for slug, comment, inp in inputs]


BIG = 1.7e308
QBIG = Q(BIG, BIG, -BIG, BIG)


# ---------------------------------------------------------------- algebra
def c_add():
    out = binary_cases("add", SCALES + [("1e300", 1e300, "LargeNorm")])
    out.append(case("cancellation", "a + b with b = -a + 1 ulp", {"a": Q(1, 0.1, 0.2, 0.3),
               "b": Q(-1, -0.1, -0.2, -0.30000000000000004)}, ["Cancellation"]))
    out += invalid_generic("add", {"a": QA, "b": QB})
    out += overflow_cases("add", [
        ("1e308", "1e308 + 1e308 overflows", {"a": Q(1e308, 0, 0, 0), "b": Q(1e308, 0, 0, 0)}),
        ("max-z", "z: 1.7e308 + 1.7e308", {"a": Q(0, 0, 0, BIG), "b": Q(1, 0, 0, BIG)}),
        ("neg", "x: -1e308 - 1e308", {"a": Q(0, -1e308, 0, 0), "b": Q(0, -1e308, 0, 0)}),
    ])
    return out


def c_subtract():
    out = binary_cases("subtract", SCALES + [("1e300", 1e300, "LargeNorm")])
    out.append(case("equal", "a - a = 0", {"a": QB, "b": QB}, []))
    out += invalid_generic("subtract", {"a": QA, "b": QB})
    out += overflow_cases("subtract", [
        ("1e308", "1e308 - (-1e308)", {"a": Q(1e308, 0, 0, 0), "b": Q(-1e308, 0, 0, 0)}),
        ("max-y", "y: 1.7e308 - (-1.7e308)", {"a": Q(0, 0, BIG, 0), "b": Q(0, 0, -BIG, 0)}),
        ("neg", "z: -1e308 - 1e308", {"a": Q(0, 0, 0, -1e308), "b": Q(0, 0, 0, 1e308)}),
    ])
    return out


def c_multiply():
    out = binary_cases("multiply", SCALES + [("mixed", 1e-100, "TinyNorm")])
    out.append(case("norms-1e200-1e-200", "1e200 * 1e-200: no overflow in between",
                    {"a": scale(aa(OBL, 0.7), 1e200), "b": scale(aa([1, 0, 0], 1), 1e-200)},
                    ["LargeNorm"]))
    out += invalid_generic("multiply", {"a": QA, "b": QB})
    out += overflow_cases("multiply", [
        ("1e200", "1e200 * 1e200", {"a": Q(1e200, 0, 0, 0), "b": Q(1e200, 0, 0, 0)}),
        ("1e160-vectors", "i*j parts: 1e160 * 1e160", {"a": Q(0, 1e160, 0, 0),
                                                      "b": Q(0, 0, 1e160, 0)}),
        ("max", "1.7e308 * 2", {"a": QBIG, "b": Q(2, 0, 0, 0)}),
    ])
    return out


def c_conjugate():
    out = unary_cases("conjugate", SCALES + [SCALE_200, ("1e300", 1e300, "LargeNorm")])
    out.append(case("max", "components at 1.7e308", {"q": QBIG}, ["LargeNorm"]))
    out += invalid_generic("conjugate", {"q": QA})
    return out


def c_norm():
    out = unary_cases("norm", SCALES + [SCALE_200, ("1e300", 1e300, "LargeNorm"),
                                        ("1e-300", 1e-300, "TinyNorm")])
    out += [
        case("3-4", "|[3, 4, 0, 0]| = 5 exactly", {"q": Q(3, 4, 0, 0)}, []),
        case("zero", "|0| = 0", {"q": Q(0, 0, 0, 0)}, ["ZeroQuaternion"]),
        case("subnormal", "a subnormal norm is exact with scaling", {"q": Q(5e-324, 0, 0, 0)},
             ["Subnormal"]),
        case("subnormal-4", "|[1e-310]*4| = 2e-310", {"q": Q(1e-310, 1e-310, 1e-310, 1e-310)},
             ["Subnormal"]),
        case("max-half", "|[0.8e308]*4| = 1.6e308: scaled, no overflow",
             {"q": Q(0.8e308, 0.8e308, -0.8e308, 0.8e308)}, ["LargeNorm"]),
    ]
    out += invalid_generic("norm", {"q": QA})
    out += overflow_cases("norm", [
        ("max", "|[1.7e308]*4| = 3.4e308", {"q": QBIG}),
        ("two-max", "|[1.7e308, 1.7e308, 0, 0]| = 2.4e308", {"q": Q(BIG, BIG, 0, 0)}),
        ("1e308-4", "|[1e308]*4| = 2e308", {"q": Q(1e308, 1e308, 1e308, 1e308)}),
    ])
    return out


def c_normalize():
    out = unary_cases("normalize", SCALES + [SCALE_200, ("1e300", 1e300, "LargeNorm"),
                                             ("1e-300", 1e-300, "TinyNorm")])
    out += [case("3-4", "[3, 4, 0, 0] / 5", {"q": Q(3, 4, 0, 0)}, []),
            case("max", "components at 1.7e308", {"q": QBIG}, ["LargeNorm"]),
            case("minus-identity-sign-kept", "normalize keeps the sign of [-2, 0, 0, 0]",
                 {"q": Q(-2, 0, 0, 0)}, [])]
    out += invalid_generic("normalize", {"q": QA})
    out += [case(f"q-{s}", f"normalize of a {s} quaternion", {"q": q}, ["ZeroQuaternion"],
                 "invalid_quaternion")
            for s, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(-0.0, -0.0, 0, 0)),
                         ("subnormal", Q(5e-324, 0, 0, 0)),
                         ("subnormal-mixed", Q(1e-310, 0, -2e-309, 4e-320)))]
    return out


def c_inverse():
    out = unary_cases("inverse", SCALES + [("1e300", 1e300, "LargeNorm")])
    out += [case("max", "components at 1.7e308: |q|^2 would overflow", {"q": QBIG},
                 ["LargeNorm"]),
            case("min-normal", "q = [2.3e-308, 0, 0, 0]: inverse 4.3e307",
                 {"q": Q(2.3e-308, 0, 0, 0)}, ["TinyNorm"])]
    out += invalid_generic("inverse", {"q": QA})
    out += [case(f"q-{s}", f"inverse of {s}", {"q": q}, ["ZeroQuaternion"], "invalid_quaternion")
            for s, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(0, -0.0, 0, -0.0)),
                         ("zero-again", Q(0.0, 0.0, -0.0, 0.0)))]
    out += overflow_cases("inverse", [
        ("subnormal", "inverse of [5e-324, 0, 0, 0] is 2e323", {"q": Q(5e-324, 0, 0, 0)}),
        ("subnormal-1e-310", "inverse of [1e-310, 0, 0, 0] is 1e310", {"q": Q(1e-310, 0, 0, 0)}),
        ("subnormal-x", "inverse of [0, 1e-315, 0, 0]", {"q": Q(0, 1e-315, 0, 0)}),
    ])
    return out


def _div(op):
    out = binary_cases(op, SCALES)
    out += invalid_generic(op, {"a": QA, "b": QB})
    z = "a" if op == "divide_left" else "b"
    o = "b" if z == "a" else "a"
    for s, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(-0.0, 0, 0, 0)),
                 ("zero-again", Q(0, 0, -0.0, 0))):
        out.append(case(f"{z}-{s}", f"{z} = {s}: no inverse", {z: q, o: QB}, ["ZeroQuaternion"],
                        "invalid_quaternion"))
    out += overflow_cases(op, [
        ("tiny-huge", f"{z} = 1e-300, {o} = 1e300", {z: Q(1e-300, 0, 0, 0), o: Q(1e300, 0, 0, 0)}),
        ("tiny-huge-vector", f"{z} = 1e-200 k, {o} = 1e200 i",
         {z: Q(0, 0, 0, 1e-200), o: Q(0, 1e200, 0, 0)}),
        ("subnormal", f"{z} = 5e-324, {o} = 1", {z: Q(5e-324, 0, 0, 0), o: Q(1, 0, 0, 0)}),
    ])
    return sorted_inputs(out)


def sorted_inputs(out):
    for c in out:
        if isinstance(c["input"], dict) and "a" in c["input"] and "b" in c["input"]:
            c["input"] = {k: c["input"][k] for k in ("a", "b")} | {
                k: v for k, v in c["input"].items() if k not in ("a", "b")}
    return out


def c_divide_left():
    return _div("divide_left")


def c_divide_right():
    return _div("divide_right")


def c_dot():
    out = binary_cases("dot", SCALES)
    out.append(case("cancel-to-zero", "products cancel exactly",
                    {"a": Q(0.1, 0.2, 0.3, 0.4), "b": Q(0.2, -0.1, 0.4, -0.3)}, ["Cancellation"]))
    out += invalid_generic("dot", {"a": QA, "b": QB})
    out += overflow_cases("dot", [
        ("1e200", "1e200 * 1e200", {"a": Q(1e200, 0, 0, 0), "b": Q(1e200, 0, 0, 0)}),
        ("max", "4 * 1.7e308 * 1", {"a": QBIG, "b": Q(1, 1, -1, 1)}),
        ("1e160", "1e160 * 1e160 in z", {"a": Q(0, 0, 0, 1e160), "b": Q(0, 0, 0, 1e160)}),
    ])
    return out


def c_exp():
    out = []
    for slug, v in (("zero", [0, 0, 0]), ("x-pi-2", [PI / 2, 0, 0]), ("y-pi", [0, PI, 0]),
                    ("z-3", [0, 0, 3.0]), ("oblique-1", [0.2, -0.4, 0.6]),
                    ("tiny-1e-12", [1e-12, 0, -2e-12]), ("tiny-1e-200", [1e-200, 0, 0]),
                    ("axis-1000", [1000.0, 0, 0]), ("axis-minus-30", [0, -30.0, 0]),
                    ("oblique-5", [3.0, -4.0, 0.0])):
        out.append(case(f"pure-{slug}", f"exp of the pure quaternion {v}",
                        {"q": Q(0, *v)}, ["PureVector"]))
    for w in (1.0, -1.0, 0.5, 700.0, 709.0, -50.0, -700.0):
        out.append(case(f"w-{w:g}", f"exp with w = {w:g}", {"q": Q(w, 0.3, -0.2, 0.1)},
                        ["LargeNorm" if w > 100 else "NonUnit"]))
    out.append(case("real-2", "exp(2) is real", {"q": Q(2, 0, 0, 0)}, []))
    out.append(case("lecture-qa", "exp of [1, 1, 0, 0]", {"q": QA}, []))
    r = rng("exp")
    for i in range(26):
        out.append(case(f"random-{i}", "exp of a random quaternion",
                        {"q": Q(r.uniform(-3, 3), *rand_vec(r, 2.0))}, ["Random"]))
    out += invalid_generic("exp", {"q": QA})
    out += overflow_cases("exp", [
        ("w-1000", "e^1000", {"q": Q(1000, 0, 0, 0)}),
        ("w-710", "e^710 > 1.8e308", {"q": Q(710, 0.5, 0, 0)}),
        ("w-1e300", "e^1e300", {"q": Q(1e300, 0, 0, 1)}),
    ])
    return out


def c_log():
    extra = [
        case("minus-2", "log of [-2, 0, 0, 0]: [ln 2, pi, 0, 0] (the i axis, docs/api.md)",
             {"q": Q(-2, 0, 0, 0)}, ["NegativeReal"]),
        case("real-3", "log of 3 is real", {"q": Q(3, 0, 0, 0)}, []),
        case("x90-factor-2", "unit rotation of 90 deg about x: log = [0, pi/4, 0, 0], not pi/2 "
             "(the factor-2 bug reported against other libraries)", {"q": X90}, ["BugLogFactor2"]),
        case("w-negative-unit", "unit, w < 0: principal log has angle > pi/2 (not short arc)",
             {"q": aa([0, 0, 1], 3.0 * 2 / 1.5 + 0.5)}, ["PrincipalBranch", "ScipyShortArc"]),
        case("1e-300", "log of [1e-300, 1e-300, 0, 0]: ln|q| = -690", {"q": Q(1e-300, 1e-300, 0, 0)},
             ["TinyNorm"]),
        case("1e300", "log of [0, 0, 1e300, 0]", {"q": Q(0, 0, 1e300, 0)}, ["LargeNorm"]),
    ]
    out = []
    for slug, q, fl in unary_pool("log", SCALES + [SCALE_200], 24):
        fl = list(fl)
        if abs(math.sqrt(sum(c * c for c in T(q))) - 1) < 1e-15 and q["w"] < 0:
            fl += ["PrincipalBranch", "ScipyShortArc"]
        out.append(case(slug, f"log of {slug}", {"q": q}, fl))
    out += extra
    out += invalid_generic("log", {"q": QA})
    out += [case(f"q-{s}", f"log of {s}", {"q": q}, ["ZeroQuaternion"], "invalid_quaternion")
            for s, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(-0.0, 0, 0, 0)),
                         ("zero-again", Q(0, -0.0, -0.0, 0)))]
    return out


def c_power():
    out = []
    r = rng("power")
    qs = [("x90", X90), ("oblique-2", aa(OBL, 2.0)), ("w-negative", aa([1, -1, 0.5], 4.0)),
          ("minus-identity", Q(-1, 0, 0, 0)), ("identity", ID), ("half-turn", Q(0, 0, 1, 0)),
          ("norm-4", scale(aa(OBL, 1.0), 4.0)), ("norm-1e-150", scale(aa(OBL, 1.0), 1e-150)),
          ("norm-1e200", scale(aa(OBL, 1.0), 1e200)), ("tiny-angle", aa(OBL, 1e-9)),
          ("lecture-qb", QB)]
    for qslug, q in qs:
        for t in (0.0, 1.0, 0.5, 2.0, -1.0, 1e-9, 10.0, -0.3):
            fl = []
            if q["w"] < 0 and t not in (0.0, 1.0, 2.0, -1.0, 10.0):
                fl = ["PrincipalBranch", "ScipyShortArc"]
            if qslug == "norm-1e200":
                fl.append("ScipyOverflow")
            if qslug in ("minus-identity", "w-negative") and t != 0.0:
                fl = ["PrincipalBranch", "ScipyShortArc"] + [f for f in fl if f.startswith("X")]
            out.append(case(f"{qslug}-t-{t:g}", f"power({qslug}, {t:g})", {"q": q, "t": t}, fl))
    for i in range(6):
        q = rand_unit(r)
        if q["w"] < 0:
            q = scale(q, -1)
        out.append(case(f"random-{i}", "random q (w > 0), random t",
                        {"q": q, "t": r.uniform(-3, 3)}, ["Random"]))
    out += invalid_generic("power", {"q": QA, "t": 0.5})
    out += [case(f"q-{s}", f"power of {s}", {"q": q, "t": 0.5}, ["ZeroQuaternion"],
                 "invalid_quaternion")
            for s, q in (("zero", Q(0, 0, 0, 0)), ("minus-zero", Q(-0.0, 0, 0, 0)),
                         ("zero-again", Q(0, 0, 0, -0.0)))]
    return out


# ---------------------------------------------------------------- rotations
def c_rotate_vector():
    out = []
    basis = ([1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0])
    for slug, q, fl in (("x90", X90, []), ("y90", aa([0, 1, 0], PI / 2), []),
                        ("z90", aa([0, 0, 1], PI / 2), []), ("i", Q(0, 1, 0, 0), ["HalfTurn"]),
                        ("identity", ID, ["Identity"])):
        for n, v in zip("xyz", basis):
            out.append(case(f"{slug}-e{n}", f"rotate e_{n} by {slug}", {"q": q, "v": v}, fl))
    for slug, q, fl in unary_pool("rotate_vector", SCALES + [SCALE_200], 12):
        if slug.startswith("norm-1e200"):
            fl = fl + ["ScipyOverflow"]
        out.append(case(slug, f"rotate [1, -2, 0.5] by {slug}", {"q": q, "v": [1.0, -2.0, 0.5]}, fl))
    out.append(case("zero-vector", "R 0 = 0", {"q": X90, "v": [0.0, 0, 0]}, []))
    for slug, q, fl in (("x90", X90, []), ("oblique", aa(OBL, 1), []), ("i", Q(0, 1, 0, 0), ["HalfTurn"]),
                        ("norm-4", scale(aa([-2, 0.5, 1], 2.1), 4.0), ["NonUnit"])):
        for inv in (True, False):
            out.append(case(f"inverse-{str(inv).lower()}-{slug}", f"R(q)^T v for {slug}" if inv
                            else f"inverse: false is the default, for {slug}",
                            {"q": q, "v": [1.0, -2.0, 0.5], "inverse": inv}, fl + ["Inverse"]))
    out.append(case("vector-1e150", "large vector", {"q": aa(OBL, 1), "v": [1e150, -3e150, 2e150]},
                    ["LargeNorm"]))
    out.append(case("vector-1e-150", "tiny vector", {"q": aa(OBL, 1), "v": [1e-150, 0, 2e-150]},
                    ["TinyNorm"]))
    base = {"q": X90, "v": [1.0, 2.0, 3.0]}
    out += invalid_generic("rotate_vector", base, ["q"])
    out += overflow_cases("rotate_vector", [
        ("z45", "rotate [1.7e308, 1.7e308, 0] by 45 deg about z: y' = 2.4e308",
         {"q": aa([0, 0, 1], PI / 4), "v": [BIG, BIG, 0.0]}),
        ("x45", "rotate [0, 1.5e308, 1.5e308] by 45 deg about x",
         {"q": aa([1, 0, 0], PI / 4), "v": [0.0, 1.5e308, 1.5e308]}),
        ("y-45", "rotate [1.6e308, 0, -1.6e308] by -45 deg about y",
         {"q": aa([0, 1, 0], -PI / 4), "v": [1.6e308, 0.0, 1.6e308]}),
    ])
    return out


def c_relative():
    out = []
    for slug, a, b, fl in binary_pool("relative", SCALES + [SCALE_200], 24):
        if "1e200" in slug:
            fl = fl + ["ScipyOverflow"]
        out.append(case(slug, f"relative(a, b) = a^-1 b for {slug}", {"a": a, "b": b}, fl))
    out += invalid_generic("relative", {"a": QA, "b": QB}, ["a", "b"])
    return out


def c_angular_distance():
    out = []
    for slug, a, b, fl in binary_pool("angular_distance", SCALES + [SCALE_200], 16):
        if "1e200" in slug:
            fl = fl + ["ScipyOverflow"]
        out.append(case(slug, f"angle of a^-1 b for {slug}", {"a": a, "b": b}, fl))
    base = aa(OBL, 0.4)
    for name, ang in (("1e-12", 1e-12), ("1e-9", 1e-9), ("1e-6", 1e-6), ("pi-minus-1e-9", PI - 1e-9),
                      ("pi-minus-1e-6", PI - 1e-6), ("pi", PI), ("2", 2.0)):
        b = Q(*T(aa(OBL, 0.4 + ang)))
        out.append(case(f"apart-{name}", f"rotations {name} rad apart about one axis",
                        {"a": base, "b": b}, ["SmallAngle" if ang < 1e-3 else "NearHalfTurn"]))
    for slug, a, b in (("deg-x90", ID, X90), ("deg-qa-qb", QA, QB),
                       ("deg-half-turn", ID, Q(0, 0, 1, 0)), ("deg-small", base, aa(OBL, 0.4 + 1e-9))):
        out.append(case(slug, "degrees: true", {"a": a, "b": b, "degrees": True},
                        ["Degrees"] + (["SmallAngle"] if slug == "deg-small" else [])))
    out += invalid_generic("angular_distance", {"a": QA, "b": QB}, ["a", "b"])
    return out


def c_slerp():
    out = []
    q0, q1 = aa(OBL, 0.3), aa([-1, 0.5, 2], 2.0)
    ts = [0.0, 1.0, 0.5, 1e-9, 1 - 1e-9, -0.5, 1.5, 0.25, 3.0]
    for t in ts:
        out.append(case(f"generic-t-{'1-minus-1e-9' if t == 1 - 1e-9 else format(t, 'g')}", f"slerp of two rotations at t = {t!r}",
                        {"q0": q0, "q1": q1, "t": t}, ["Extrapolation"] if not 0 <= t <= 1 else []))
    neg = scale(q1, -1)
    for t in (0.0, 0.5, 1.0, 1.5):
        out.append(case(f"negative-dot-t-{t:g}", "q0 . q1 < 0: q1 negated (shortest path)",
                        {"q0": q0, "q1": neg, "t": t}, []))
        out.append(case(f"long-arc-t-{t:g}", "shortest: false with q0 . q1 < 0: the long arc",
                        {"q0": q0, "q1": neg, "t": t, "shortest": False},
                        ["LongArc"] + (["ScipyShortArc"] if t not in (0.0, 1.0) else [])))
    for t in (0.0, 0.5, 1.0, 1.5):
        out.append(case(f"equal-t-{t:g}", "q0 = q1: the result is q0 (no 0/0)",
                        {"q0": q0, "q1": q0, "t": t}, ["NearlyEqual", "BugSlerpNaN"]))
    for t in (0.5, 1e-9, 2.0):
        out.append(case(f"nearly-equal-1e-15-t-{t:g}", "ends 1e-15 rad apart: no NaN",
                        {"q0": q0, "q1": aa(OBL, 0.3 + 1e-15), "t": t},
                        ["NearlyEqual", "BugSlerpNaN"]))
        out.append(case(f"nearly-equal-1e-9-t-{t:g}", "ends 1e-9 rad apart",
                        {"q0": q0, "q1": aa(OBL, 0.3 + 1e-9), "t": t}, ["NearlyEqual"]))
    for t in (0.0, 0.5, 1.0):
        out.append(case(f"antipodal-t-{t:g}", "q1 = -q0: same rotation, the result is q0",
                        {"q0": q0, "q1": scale(q0, -1), "t": t}, ["Antipodal"]))
        out.append(case(f"nearly-antipodal-t-{t:g}", "q1 = -(q0 turned by 1e-9): shortest path",
                        {"q0": q0, "q1": scale(aa(OBL, 0.3 + 1e-9), -1), "t": t}, ["Antipodal"]))
    for t in (0.25, 0.5, 1.0):
        out.append(case(f"dot-zero-t-{t:g}", "q0 . q1 = 0 exactly (a 180 deg turn apart)",
                        {"q0": Q(1, 0, 0, 0), "q1": Q(0, 1, 0, 0), "t": t}, ["HalfTurn", "ScipyHalfTurnAxis"]))
        out.append(case(f"dot-zero-long-t-{t:g}", "q0 . q1 = 0, shortest false: same path",
                        {"q0": Q(0.5, 0.5, 0.5, 0.5), "q1": Q(0.5, -0.5, 0.5, -0.5), "t": t,
                         "shortest": False}, ["HalfTurn", "ScipyHalfTurnAxis"]))
    out.append(case("non-unit-ends", "ends of norm 4 and 1e-150 are normalised",
                    {"q0": scale(q0, 4.0), "q1": scale(q1, 1e-150), "t": 0.3}, ["NonUnit"]))
    out.append(case("non-unit-1e200", "ends of norm 1e200", {"q0": scale(q0, 1e200),
                    "q1": scale(q1, 1e200), "t": 0.7}, ["LargeNorm", "ScipyOverflow"]))
    r = rng("slerp")
    for i in range(8):
        out.append(case(f"random-{i}", "random ends and t",
                        {"q0": rand_unit(r), "q1": rand_unit(r), "t": r.uniform(-0.5, 1.5)},
                        ["Random"]))
    out += invalid_generic("slerp", {"q0": q0, "q1": q1, "t": 0.5}, ["q0", "q1"])
    return out


def c_mean():
    out = []
    q = aa(OBL, 0.5)
    out.append(case("q-minus-q", "[q, -q] is q (canonical), not NaN", {"quaternions": [q, scale(q, -1)]},
                    ["SignFlip", "BugMeanAntipodalNaN"]))
    out.append(case("single", "the mean of one rotation", {"quaternions": [q]}, []))
    out.append(case("single-w-negative", "the mean of one rotation with w < 0 is canonical",
                    {"quaternions": [scale(q, -1)]}, []))
    r = rng("mean")
    for i in range(12):
        c = rand_unit(r)
        members = []
        for k in range(3 + i % 4):
            d = aa(rand_vec(r), r.uniform(0.05, 0.6))
            m = Q(*rules_qmul(T(c), T(d)))
            if k % 2:
                m = scale(m, -1)
            members.append(m)
        out.append(case(f"cluster-sign-flipped-{i}", "a cluster of rotations, every other "
                        "member sign-flipped", {"quaternions": members}, ["SignFlip"]))
        w = [r.uniform(0.1, 5.0) for _ in members]
        out.append(case(f"cluster-weighted-{i}", "the same cluster, uneven weights",
                        {"quaternions": members, "weights": w}, ["SignFlip", "Weighted"]))
        w0 = list(w)
        w0[0] = 0.0
        out.append(case(f"cluster-zero-weight-{i}", "the first member has weight 0",
                        {"quaternions": members, "weights": w0}, ["ZeroWeight"]))
    out.append(case("non-unit-members", "members of norm 4, 1e-150 and 1e150",
                    {"quaternions": [scale(q, 4.0), scale(aa(OBL, 0.6), 1e-150),
                                     scale(aa([1, 0, 0], 0.5), 1e150)]}, ["NonUnit"]))
    out.append(case("zero-weight-outlier", "a far outlier with weight 0 changes nothing",
                    {"quaternions": [q, aa([0, 1, 0], 3.0), aa(OBL, 0.55)],
                     "weights": [1.0, 0.0, 1.0]}, ["ZeroWeight"]))
    base = {"quaternions": [QA, QB], "weights": [1.0, 2.0]}
    out += malformed("mean", base) + nonfinite("mean", base)
    out += zero_rotation("mean", {"quaternions": [QA, QB]}, ["quaternions"])
    out += [
        case("empty", "no quaternions", {"quaternions": []}, ["ShapeMismatch"], "shape_mismatch"),
        case("empty-weights", "no quaternions and no weights", {"quaternions": [], "weights": []},
             ["ShapeMismatch"], "shape_mismatch"),
        case("weights-short", "2 quaternions, 1 weight", {"quaternions": [QA, QB], "weights": [1.0]},
             ["ShapeMismatch"], "shape_mismatch"),
        case("weights-long", "2 quaternions, 3 weights",
             {"quaternions": [QA, QB], "weights": [1.0, 1.0, 1.0]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("weight-negative", "a negative weight", {"quaternions": [QA, QB], "weights": [1.0, -0.5]},
             ["BadWeights"], "invalid_weights"),
        case("weights-zero", "all weights zero", {"quaternions": [QA, QB], "weights": [0.0, 0.0]},
             ["BadWeights"], "invalid_weights"),
        case("weight-minus-zero-all", "weights 0 and -0", {"quaternions": [QA, QB],
             "weights": [0.0, -0.0]}, ["BadWeights"], "invalid_weights"),
        case("weight-negative-tiny", "a weight of -1e-300", {"quaternions": [QA, QB],
             "weights": [1.0, -1e-300]}, ["BadWeights"], "invalid_weights"),
        case("weights-empty", "an empty list of weights: equal weights, as if absent",
             {"quaternions": [QA, QB], "weights": []}, ["EmptyWeights"]),
    ]
    return out


def rules_qmul(a, b):
    import rules
    return rules.qmul(a, b)


def c_align_vectors():
    out = []
    r = rng("align_vectors")
    for n in (2, 3, 4, 5, 7, 10, 20, 40):
        for i in range(5):
            q = rand_unit(r)
            b = [rand_vec(r, 2.0) for _ in range(n)]
            import rules
            a = [rules.rotate(T(q), v) for v in b]
            noisy = i % 2 == 1
            if noisy:
                a = [[c + r.gauss(0, 0.05) for c in v] for v in a]
            inp = {"a": a, "b": b}
            if i >= 3:
                inp["weights"] = [r.uniform(0.2, 3.0) for _ in range(n)]
            out.append(case(f"pairs-{n}-{i}", f"{n} pairs, {'noisy' if noisy else 'exact'}"
                            f"{', weighted' if i >= 3 else ''}", inp,
                            (["Weighted"] if i >= 3 else []) + ["ScipyRssd"]))
    out.append(case("basis", "a = R b for the basis vectors and a 90 deg turn about z",
                    {"a": [[0.0, 1, 0], [-1.0, 0, 0], [0.0, 0, 1]],
                     "b": [[1.0, 0, 0], [0.0, 1, 0], [0.0, 0, 1]]}, ["ScipyRssd"]))
    out.append(case("zero-weight", "a wrong pair with weight 0 is ignored",
                    {"a": [[0.0, 1, 0], [-1.0, 0, 0], [5.0, 5, 5]],
                     "b": [[1.0, 0, 0], [0.0, 1, 0], [0.0, 0, 1]], "weights": [1.0, 1.0, 0.0]},
                    ["ZeroWeight", "ScipyRssd"]))
    for slug, a, b in (("x-to-y", [0.0, 1, 0], [1.0, 0, 0]), ("oblique", [1.0, 2, 3], [-2.0, 0.5, 1]),
                       ("same", [1.0, 1, 0], [2.0, 2, 0]), ("lengths", [0.0, 0, 3], [0.5, 0, 0]),
                       ("nearly-anti", [1.0, 0, 0], [-1.0, 1e-9, 0])):
        out.append(case(f"single-{slug}", "one pair: the shortest arc taking b^ to a^ (as scipy)",
                        {"a": [a], "b": [b]}, []))
    for slug, a, b in (("x", [1.0, 0, 0], [-1.0, 0, 0]), ("oblique", [1.0, 2, 3], [-2.0, -4, -6]),
                       ("z", [0.0, 0, 2], [0.0, 0, -0.5])):
        out.append(case(f"single-antiparallel-{slug}", "one anti-parallel pair: any half turn about "
                        "an axis normal to b; warning rotation_not_unique", {"a": [a], "b": [b]},
                        ["ScipyHalfTurnAxis"]))
    base = {"a": [[1.0, 0, 0], [0, 1.0, 0]], "b": [[0, 1.0, 0], [-1.0, 0, 0]]}
    out += invalid_generic("align_vectors", base)
    out += [
        case("empty", "no pairs", {"a": [], "b": []}, ["ShapeMismatch"], "shape_mismatch"),
        case("lengths-differ", "2 a, 1 b", {"a": base["a"], "b": base["b"][:1]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("lengths-differ-2", "1 a, 2 b", {"a": base["a"][:1], "b": base["b"]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("weights-length", "3 weights for 2 pairs", dict(base, weights=[1.0, 1.0, 1.0]),
             ["ShapeMismatch"], "shape_mismatch"),
        case("weights-empty", "an empty list of weights: equal weights, as if absent",
             dict(base, weights=[]), ["EmptyWeights"]),
        case("weight-negative", "a negative weight", dict(base, weights=[1.0, -1.0]), ["BadWeights"],
             "invalid_weights"),
        case("weights-zero", "all weights zero", dict(base, weights=[0.0, 0.0]), ["BadWeights"],
             "invalid_weights"),
        case("weights-zero-single", "a single pair of weight 0",
             {"a": [[1.0, 0, 0]], "b": [[0.0, 1, 0]], "weights": [0.0]}, ["BadWeights"],
             "invalid_weights"),
        case("single-a-zero", "one pair, a = 0", {"a": [[0.0, 0, 0]], "b": [[1.0, 0, 0]]},
             ["InvalidAxis"], "invalid_axis"),
        case("single-b-zero", "one pair, b = 0", {"a": [[1.0, 0, 0]], "b": [[0.0, 0, 0]]},
             ["InvalidAxis"], "invalid_axis"),
        case("single-both-zero", "one pair, both 0", {"a": [[0.0, 0, 0]], "b": [[0.0, -0.0, 0]]},
             ["InvalidAxis"], "invalid_axis"),
    ]
    return out


def c_random():
    out = []
    for seed in (0, 1, 42, 2**32, 2**63, 2**64 - 1, 123456789):
        for count in (1, 2, 10):
            out.append(case(f"seed-{seed}-count-{count}", f"seed {seed}, count {count}",
                            {"seed": seed, "count": count}, ["Reproducible"]))
    for seed in (0, 7, 2**64 - 1):
        out.append(case(f"seed-{seed}-count-1000", f"seed {seed}, 1000 rotations",
                        {"seed": seed, "count": 1000}, ["Reproducible"]))
    for seed in (3, 5, 99, 2**40 + 1, 31337, 2**64 - 2, 17, 2024, 86400, 65537, 12, 13, 14, 15,
                 16, 18, 19, 20):
        out.append(case(f"seed-{seed}-default-count", f"seed {seed}, count omitted (1)",
                        {"seed": seed}, ["Reproducible"]))
    out.append(case("haar-seed-1-count-100000", "100000 rotations: unit, and the mean of q q^T is "
                    "I/4 within 6 sigma", {"seed": 1, "count": 100000}, []))
    out.append(case("haar-seed-2-64-1-count-100000", "100000 rotations from seed 2^64 - 1",
                    {"seed": 2**64 - 1, "count": 100000}, []))
    base = {"seed": 1, "count": 2}
    out += malformed("random", base)
    out += [
        case("seed-negative", "seed -1 is not a u64", {"seed": -1}, ["Malformed"], "malformed_request"),
        case("seed-2-64", "seed 2^64 is not a u64", {"seed": 2**64}, ["Malformed"],
             "malformed_request"),
        case("seed-bool", "seed true", {"seed": True}, ["Malformed"], "malformed_request"),
        case("count-negative", "count -1", {"seed": 1, "count": -1}, ["Malformed"],
             "malformed_request"),
        case("count-0", "count 0", {"seed": 1, "count": 0}, ["ShapeMismatch"], "shape_mismatch"),
        case("count-0-seed-0", "count 0, seed 0", {"seed": 0, "count": 0}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("count-0-seed-max", "count 0, seed 2^64 - 1", {"seed": 2**64 - 1, "count": 0},
             ["ShapeMismatch"], "shape_mismatch"),
        case("count-10000001", "one above the default limit of 10,000,000",
             {"seed": 1, "count": 10000001}, ["BatchTooLarge"], "batch_too_large"),
        case("count-2-40", "count 2^40", {"seed": 1, "count": 2**40}, ["BatchTooLarge"],
             "batch_too_large"),
        case("count-u64-max", "count 2^64 - 1", {"seed": 1, "count": 2**64 - 1}, ["BatchTooLarge"],
             "batch_too_large"),
    ]
    return out


# ---------------------------------------------------------------- conversions
def c_from_axis_angle():
    out = []
    axes = [("x", [1.0, 0, 0]), ("y", [0, 1.0, 0]), ("z", [0, 0, 1.0]), ("oblique", OBL)]
    angs = [("0", 0.0), ("pi", PI), ("minus-pi", -PI), ("pi-2", PI / 2), ("2pi", 2 * PI),
            ("1e-12", 1e-12), ("1e-6", 1e-6), ("pi-minus-1e-9", PI - 1e-9),
            ("pi-minus-1e-6", PI - 1e-6), ("3pi", 3 * PI), ("100", 100.0)]
    for an, ax in axes:
        for gn, g in angs:
            if an in ("y", "z") and gn in ("1e-6", "pi-minus-1e-6", "100", "3pi", "2pi"):
                continue
            out.append(case(f"{an}-{gn}", f"about {an} by {gn} rad", {"axis": ax, "angle": g},
                            ["HalfTurn"] if "pi" == gn else []))
    for sname, s, fl in SCALES + [SCALE_200]:
        out.append(case(f"axis-norm-{sname}", "the axis is normalised",
                        {"axis": [c * s for c in OBL], "angle": 0.8}, [fl]))
    for slug, ax, d in (("x-90", [1.0, 0, 0], 90.0), ("y-minus-120", [0, 1.0, 0], -120.0),
                        ("z-180", [0, 0, 1.0], 180.0), ("oblique-360", OBL, 360.0),
                        ("oblique-720", OBL, 720.0), ("x-1e-9", [1.0, 0, 0], 1e-9),
                        ("oblique-45", OBL, 45.0), ("y-minus-180", [0, 1.0, 0], -180.0)):
        out.append(case(f"deg-{slug}", f"degrees: true, {d:g} deg",
                        {"axis": ax, "angle": d, "degrees": True}, ["Degrees"]))
    out.append(case("zero-axis-zero-angle", "zero axis with angle 0 is the identity",
                    {"axis": [0.0, 0, 0], "angle": 0.0}, ["Identity"]))
    out.append(case("zero-axis-zero-angle-deg", "zero axis with angle 0 (degrees)",
                    {"axis": [0.0, 0, 0], "angle": 0.0, "degrees": True}, ["Identity", "Degrees"]))
    out += invalid_generic("from_axis_angle", {"axis": OBL, "angle": 1.0})
    out += [case(f"zero-axis-{n}", f"zero axis with angle {g}", {"axis": ax, "angle": g},
                 ["InvalidAxis"], "invalid_axis")
            for n, ax, g in (("1", [0.0, 0, 0], 1.0), ("minus-zero", [-0.0, 0, -0.0], PI),
                             ("tiny-angle", [0.0, 0, 0], 1e-300))]
    return out


QUAT_SET = None


def quat_set(name, n_random=14):
    out = list(SPECIAL_UNARY)
    for sname, s, fl in SCALES + [SCALE_200]:
        out.append((f"norm-{sname}", scale(aa(OBL, 2.5), s), [fl]))
    out.append(("w-zero-oblique", Q(0.0, 0.6, 0.0, -0.8), ["HalfTurn"]))
    out.append(("trace-near-minus-1", aa([0.3, -1, 2], PI - 1e-7), ["NearHalfTurn"]))
    r = rng(name)
    for i in range(n_random):
        out.append((f"random-{i}", rand_unit(r), ["Random"]))
    return out


def conv_from_q(op, deg=False, n_random=14):
    out = []
    for slug, q, fl in quat_set(op, n_random):
        fl = list(fl)
        if slug == "norm-1e200":
            fl.append("ScipyOverflow")
        out.append(case(slug, f"{op} of {slug}", {"q": q}, fl))
        if deg and not slug.startswith("random") and not slug.startswith("norm"):
            out.append(case(f"deg-{slug}", f"{op} of {slug}, degrees", {"q": q, "degrees": True},
                            fl + ["Degrees"]))
    return out


def c_to_axis_angle():
    out = conv_from_q("to_axis_angle", True)
    out += invalid_generic("to_axis_angle", {"q": QA}, ["q"])
    return out


def c_from_rotation_vector():
    out = []
    for slug, v in (("zero", [0.0, 0, 0]), ("x-pi", [PI, 0, 0]), ("y-pi-2", [0, PI / 2, 0]),
                    ("z-minus-pi", [0, 0, -PI]), ("tiny-1e-12", [1e-12, -1e-12, 2e-12]),
                    ("tiny-1e-6", [1e-6, 0, 0]), ("tiny-1e-300", [1e-300, 0, 0]),
                    ("beyond-pi", [0, 4.0, 0]), ("2pi", [0, 0, 2 * PI]),
                    ("oblique", [0.3, -0.2, 1.1]), ("near-pi", [PI - 1e-9, 0, 0]),
                    ("large-100", [100.0, 0, 0]), ("oblique-large", [3.0, -4.0, 12.0])):
        out.append(case(slug, f"rotation vector {slug}", {"rotation_vector": v}, []))
    for slug, v in (("x-90", [90.0, 0, 0]), ("y-minus-120", [0, -120.0, 0]), ("z-180", [0, 0, 180.0]),
                    ("oblique", [10.0, 20.0, -30.0]), ("360", [360.0, 0, 0]),
                    ("tiny", [1e-9, 0, 0])):
        out.append(case(f"deg-{slug}", "degrees: true", {"rotation_vector": v, "degrees": True},
                        ["Degrees"]))
    r = rng("from_rotation_vector")
    for i in range(22):
        out.append(case(f"random-{i}", "random rotation vector",
                        {"rotation_vector": rand_vec(r, 2.5)}, ["Random"]))
    out += invalid_generic("from_rotation_vector", {"rotation_vector": [0.1, 0.2, 0.3]})
    return out


def c_to_rotation_vector():
    out = conv_from_q("to_rotation_vector", True)
    out += invalid_generic("to_rotation_vector", {"q": QA}, ["q"])
    return out


def perturb(m, eps, r):
    return [[c + eps * r.uniform(-1, 1) for c in row] for row in m]


def c_from_matrix():
    import rules
    out = []
    I3 = [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]
    out.append(case("identity", "the identity", {"matrix": I3}, ["Identity"]))
    for slug, m in (("180-about-x", [[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]]),
                    ("180-about-y", [[-1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]]),
                    ("180-about-z", [[-1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0]]),
                    ("180-about-xy", [[0.0, 1, 0], [1.0, 0, 0], [0, 0, -1.0]]),
                    ("180-about-yz", [[-1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])):
        out.append(case(slug, "a half turn: trace = -1, w = 0", {"matrix": m}, ["HalfTurn"]))
    out.append(case("nalgebra-180", "nalgebra returned the identity for this 180 deg matrix "
                    "(orthogonal only to ~1e-8: fine at the default tolerance 1e-6)",
                    {"matrix": [[-1.0, 0, 0], [0, -0.98495889, -0.17278871],
                                [0, -0.17278871, 0.98495889]]},
                    ["HalfTurn", "BugNalgebra180", "NonOrthogonal"]))

    def mat(q):
        n = math.sqrt(sum(c * c for c in T(q)))
        w, x, y, z = (c / n for c in T(q))
        return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    for slug, q, fl in SPECIAL_UNARY:
        if slug in ("identity", "minus-identity", "i", "lecture-qa"):
            continue
        out.append(case(slug, f"the matrix of {slug} (rounded to f64)", {"matrix": mat(q)}, fl))
    for ang in (1e-7, 1e-5, 1e-3):
        out.append(case(f"trace-near-minus-1-{ang:g}", f"pi - {ang:g} about an oblique axis",
                        {"matrix": mat(aa([0.3, -1, 2], PI - ang))}, ["NearHalfTurn"]))
    r = rng("from_matrix")
    for i in range(18):
        out.append(case(f"random-{i}", "a random rotation matrix", {"matrix": mat(rand_unit(r))},
                        ["Random"]))
    for i in range(3):
        m = perturb(mat(rand_unit(r)), 2e-7, r)
        out.append(case(f"nonorth-2e-7-{i}", "perturbed by ~2e-7: accepted at the default "
                        "tolerance", {"matrix": m}, ["NonOrthogonal"]))
        out.append(case(f"nonorth-2e-7-orthonormalize-{i}", "the same, orthonormalize: true",
                        {"matrix": m, "orthonormalize": True}, ["Orthonormalize"]))
        m5 = perturb(mat(rand_unit(r)), 5e-6, r)
        out.append(case(f"nonorth-5e-6-tolerance-{i}", "perturbed by ~5e-6, tolerance 1e-4",
                        {"matrix": m5, "tolerance": 1e-4}, ["NonOrthogonal", "Tolerance"]))
        out.append(case(f"nonorth-5e-6-orthonormalize-{i}", "perturbed by ~5e-6, orthonormalize",
                        {"matrix": m5, "orthonormalize": True}, ["Orthonormalize"]))
        out.append(case(f"nonorth-5e-6-rejected-{i}", "perturbed by ~5e-6: not a rotation at 1e-6",
                        {"matrix": m5}, ["NotARotation", "ScipyNeverRejects"], "not_a_rotation"))
        out.append(case(f"nonorth-2e-7-tolerance-1e-8-{i}", "perturbed by ~2e-7, tolerance 1e-8",
                        {"matrix": m, "tolerance": 1e-8}, ["NotARotation", "Tolerance",
                                                           "ScipyNeverRejects"], "not_a_rotation"))
    out.append(case("scaled-2-orthonormalize", "2 I with orthonormalize is the identity",
                    {"matrix": [[2.0, 0, 0], [0, 2.0, 0], [0, 0, 2.0]], "orthonormalize": True},
                    ["Orthonormalize"]))
    out.append(case("shear-orthonormalize", "a sheared rotation, orthonormalize",
                    {"matrix": [[1.0, 0.3, 0], [0, 1.0, 0], [0, 0, 1.0]], "orthonormalize": True},
                    ["Orthonormalize"]))
    base = {"matrix": I3}
    out += invalid_generic("from_matrix", base)
    refl = [("reflect-z", [[1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]]),
            ("minus-identity", [[-1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]]),
            ("reflect-oblique", [[0.0, 1, 0], [1.0, 0, 0], [0, 0, 1.0]])]
    for slug, m in refl:
        out.append(case(slug, "a reflection (det -1) is not a 180 deg rotation", {"matrix": m},
                        ["Reflection", "BugReflectionAccepted"], "not_a_rotation"))
        out.append(case(f"{slug}-orthonormalize", "a reflection, even with orthonormalize",
                        {"matrix": m, "orthonormalize": True},
                        ["Reflection", "BugReflectionAccepted", "Orthonormalize"], "not_a_rotation"))
    out += [
        case("zero-matrix", "the zero matrix (det 0)", {"matrix": [[0.0] * 3] * 3}, ["NotARotation"],
             "not_a_rotation"),
        case("scaled-2", "2 I: orthogonality error 3", {"matrix": [[2.0, 0, 0], [0, 2.0, 0],
                                                                   [0, 0, 2.0]]},
             ["NotARotation", "ScipyNeverRejects"], "not_a_rotation"),
        case("shear", "a shear", {"matrix": [[1.0, 0.3, 0], [0, 1.0, 0], [0, 0, 1.0]]},
             ["NotARotation", "ScipyNeverRejects"], "not_a_rotation"),
        case("rank-1-orthonormalize", "rank 1 (det 0), orthonormalize",
             {"matrix": [[1.0, 0, 0], [1.0, 0, 0], [1.0, 0, 0]], "orthonormalize": True},
             ["NotARotation"], "not_a_rotation"),
        case("tolerance-zero", "tolerance 0", {"matrix": I3, "tolerance": 0.0}, ["Malformed"],
             "malformed_request"),
        case("tolerance-negative", "tolerance -1e-6", {"matrix": I3, "tolerance": -1e-6},
             ["Malformed"], "malformed_request"),
        case("tolerance-string", "tolerance as a string", {"matrix": I3, "tolerance": "1e-6"},
             ["Malformed"], "malformed_request"),
    ]
    return out


def c_to_matrix():
    out = conv_from_q("to_matrix", False, 20)
    out += invalid_generic("to_matrix", {"q": QA}, ["q"])
    return out


def singular_angles(seq):
    proper = seq[0].lower() == seq[2].lower()
    return [0.0, PI] if proper else [PI / 2, -PI / 2]


def c_from_euler():
    out = []
    r = rng("from_euler")
    for seq in SEQS:
        out.append(case(f"{seq}-random", f"{seq}, random angles",
                        {"seq": seq, "angles": [r.uniform(-PI, PI), r.uniform(-1.5, 1.5),
                                                r.uniform(-PI, PI)]}, ["Random"]))
        mid = singular_angles(seq)[0]
        out.append(case(f"{seq}-gimbal", f"{seq} at gimbal lock (middle {mid:g})",
                        {"seq": seq, "angles": [0.4, mid, -1.1]}, ["NearGimbalLock"]))
        out.append(case(f"{seq}-pi", f"{seq}, first and third angles at +-pi",
                        {"seq": seq, "angles": [PI, 0.5, -PI]}, []))
        out.append(case(f"{seq}-degrees", f"{seq} in degrees",
                        {"seq": seq, "angles": [30.0, -45.0, 120.0], "degrees": True},
                        ["Degrees"]))
    out += invalid_generic("from_euler", {"seq": "ZYX", "angles": [0.1, 0.2, 0.3]})
    for s in ("XXY", "XyZ", "XY", "XYZX", "abc", "", "zz", "XYY", "xyZ"):
        out.append(case(f"seq-{s or 'empty'}", f"sequence {s!r}", {"seq": s, "angles": [0.1, 0.2, 0.3]},
                        ["BadSequence"], "invalid_euler_sequence"))
    return out


def c_to_euler():
    out = []
    r = rng("to_euler")
    import rules
    for seq in SEQS:
        for k, mid in enumerate(singular_angles(seq)):
            for off_name, off in (("at", 0.0), ("0.5e-7", 0.5e-7), ("2e-7", 2e-7), ("1e-6", 1e-6)):
                if k == 1 and off_name in ("2e-7",):
                    continue
                m = mid - math.copysign(off, mid) if mid != 0 else off
                a1, a3 = r.uniform(-PI, PI), r.uniform(-PI, PI)
                q = Q(*rules.euler_to_quat(seq, [a1, m, a3], False))
                side = ["at", "pos", "neg"]
                out.append(case(f"{seq}-lock-{k}-{off_name}",
                                (f"{seq}, middle angle at the singular value {mid:.4g}" if off == 0 else f"{seq}, middle angle {off_name} from the singular value {mid:.4g}"),
                                {"q": q, "seq": seq}, ["ScipyGimbalZeroing"]))
        q = rand_unit(r)
        out.append(case(f"{seq}-random", f"{seq}, a random rotation", {"q": q, "seq": seq},
                        ["Random"]))
        out.append(case(f"{seq}-degrees", f"{seq}, degrees", {"q": q, "seq": seq, "degrees": True},
                        ["Degrees"]))
    for seq in ("ZYX", "XYZ", "zyx"):
        for a in (3.1, -3.1):
            q = Q(*rules.euler_to_quat(seq, [a, PI / 2 - 0.5e-7, a], False))
            out.append(case(f"{seq}-glam-range-{a:g}", "near gimbal lock with first and third "
                            "near +-pi: their sum must be wrapped into [-pi, pi] (glam bug)",
                            {"q": q, "seq": seq}, ["BugGlamEulerRange", "ScipyGimbalZeroing"]))
    out.append(case("identity-ZYZ", "identity, proper Euler: exactly singular, third angle 0",
                    {"q": ID, "seq": "ZYZ"}, ["Identity", "NearGimbalLock"]))
    out.append(case("identity-xyz", "identity, Tait-Bryan", {"q": ID, "seq": "xyz"}, ["Identity"]))
    out.append(case("minus-identity-XYX", "-identity, proper Euler", {"q": Q(-1, 0, 0, 0),
                    "seq": "XYX"}, ["Identity", "NearGimbalLock"]))
    out.append(case("non-unit-1e150-ZYX", "norm 1e150", {"q": scale(aa(OBL, 1.0), 1e150),
                    "seq": "ZYX"}, ["LargeNorm"]))
    out.append(case("non-unit-1e-150-zxz", "norm 1e-150", {"q": scale(aa(OBL, 1.0), 1e-150),
                    "seq": "zxz"}, ["TinyNorm"]))
    out += invalid_generic("to_euler", {"q": QB, "seq": "ZYX"}, ["q"])
    for s in ("XXY", "XyZ", "XY", "XYZX", "abc", "", "ZZY"):
        out.append(case(f"seq-{s or 'empty'}", f"sequence {s!r}", {"q": QB, "seq": s},
                        ["BadSequence"], "invalid_euler_sequence"))
    return out


def c_from_mrp():
    out = []
    for slug, p in (("zero", [0.0, 0, 0]), ("x-0.5", [0.5, 0, 0]), ("unit-x", [1.0, 0, 0]),
                    ("unit-minus-x", [-1.0, 0, 0]), ("unit-oblique", [0.6, 0.8, 0.0]),
                    ("beyond-unit", [0, 2.0, 0]), ("large-1e10", [1e10, 0, 0]),
                    ("large-1e200", [1e200, 0, 0]), ("large-oblique-1e200", [1e200, -2e200, 2e200]),
                    ("tiny", [1e-12, 0, 1e-12]), ("tiny-1e-200", [0, 1e-200, 0]),
                    ("oblique", [0.1, -0.3, 0.2]), ("three", [3.0, 4.0, 12.0])):
        fl = ["ScipyOverflow"] if "1e200" in slug else []
        out.append(case(slug, f"from_mrp {p}", {"mrp": p}, fl))
    r = rng("from_mrp")
    for i in range(28):
        out.append(case(f"random-{i}", "random MRP", {"mrp": rand_vec(r, 1.2)}, ["Random"]))
    out += invalid_generic("from_mrp", {"mrp": [0.1, 0.2, 0.3]})
    return out


def c_to_mrp():
    out = conv_from_q("to_mrp", False, 18)
    out += invalid_generic("to_mrp", {"q": QA}, ["q"])
    return out


# ---------------------------------------------------------------- the lecture's worked examples
def c_lecture():
    """Each case has its own op, and `lecture`: the lecture's value at its 4 printed digits."""
    s3 = 1.7320508075688772
    L = []

    def lec(slug, op, inp, value, comment):
        L.append(case(slug, comment, inp, ["Lecture"], op=op, lecture=value))

    lec("x-90-degrees", "from_axis_angle", {"axis": [1.0, 0, 0], "angle": 90.0, "degrees": True},
        {"quaternion": Q(0.7071, 0.7071, 0, 0)}, "rotation about x by 90 deg = [0.7071, 0.7071, 0, 0]")
    lec("x-90-radians", "from_axis_angle", {"axis": [1.0, 0, 0], "angle": PI / 2},
        {"quaternion": Q(0.7071, 0.7071, 0, 0)}, "the same in radians (pi/2 as f64)")
    lec("y-minus-120-degrees", "from_axis_angle",
        {"axis": [0, 1.0, 0], "angle": -120.0, "degrees": True},
        {"quaternion": Q(0.5, 0, -0.866, 0)}, "rotation about y by -120 deg = [0.5, 0, -0.866, 0]")
    lec("y-minus-120-radians", "from_axis_angle", {"axis": [0, 1.0, 0], "angle": -2 * PI / 3},
        {"quaternion": Q(0.5, 0, -0.866, 0)}, "the same in radians (-2 pi/3 as f64)")
    lec("norm-qa", "norm", {"q": QA}, {"norm": 1.4142}, "|qa| = sqrt 2, qa = [1, 1, 0, 0]")
    lec("norm-qb", "norm", {"q": QB}, {"norm": 4.0}, "|qb| = 4, qb = [2, 0, -2 sqrt 3, 0]")
    lec("normalize-qa", "normalize", {"q": QA}, {"quaternion": Q(0.7071, 0.7071, 0, 0)},
        "qa / |qa|")
    lec("normalize-qb", "normalize", {"q": QB}, {"quaternion": Q(0.5, 0, -0.866, 0)}, "qb / |qb|")
    lec("add", "add", {"a": QA, "b": QB}, {"quaternion": Q(3, 1, -3.4641, 0)}, "qa + qb")
    lec("subtract", "subtract", {"a": QA, "b": QB}, {"quaternion": Q(-1, 1, 3.4641, 0)}, "qa - qb")
    lec("multiply-qa-qb", "multiply", {"a": QA, "b": QB},
        {"quaternion": Q(2, 2, -3.4641, -3.4641)}, "qa qb")
    lec("multiply-qb-qa", "multiply", {"a": QB, "b": QA},
        {"quaternion": Q(2, 2, -3.4641, 3.4641)}, "qb qa: not commutative")
    lec("divide-left", "divide_left", {"a": QA, "b": QB},
        {"quaternion": Q(1, -1, -1.7321, 1.7321)}, "qa^-1 qb")
    lec("divide-right", "divide_right", {"a": QB, "b": QA},
        {"quaternion": Q(1, -1, -1.7321, -1.7321)}, "qb qa^-1")
    lec("relative", "relative", {"a": QA, "b": QB},
        {"quaternion": Q(0.3536, -0.3536, -0.6124, 0.6124)}, "relative(qa, qb) = qa^ ^-1 qb^")
    lec("to-matrix-qb", "to_matrix", {"q": QB},
        {"matrix": [[-0.5, 0, -0.866], [0, 1, 0], [0.866, 0, -0.5]]},
        "the matrix of qb: -120 deg about y")
    for seq, ang in (("ZYX", [180.0, -60.0, 180.0]), ("zyx", [180.0, -60.0, 180.0]),
                     ("ZYZ", [180.0, 120.0, 180.0])):
        lec(f"to-euler-qb-{seq}", "to_euler", {"q": QB, "seq": seq},
            {"angles": [math.radians(a) for a in ang], "gimbal_lock": False},
            f"Euler {seq} of qb (radians); the lecture: {ang} deg")
        lec(f"to-euler-qb-{seq}-degrees", "to_euler", {"q": QB, "seq": seq, "degrees": True},
            {"angles": ang, "gimbal_lock": False}, f"Euler {seq} of qb in degrees: {ang}")
    return L


def c_convert():
    import batch
    return batch.c_convert()


def c_rotate_vectors():
    import batch
    return batch.c_rotate_vectors()


def c_compose():
    import batch
    return batch.c_compose()
