"""The batch family (convert, rotate_vectors, compose): wire shapes, expected values (mpmath,
per item, exactly as the single operations), cases and the scipy witness.

Each item of a batch is the single operation's answer: convert is to_Y(from_X(item)) computed
at 50 digits from the exact f64 item (the quaternion in between is not rounded), rotate_vectors
is rotate_vector and compose is multiply, per item. Tolerances: the single operation's; for a
chain X -> Y, tol(to_Y) + K tol(from_X) with K = 4 (the Lipschitz constant of every to_Y in
the quaternion, for the well-conditioned items used here; times 180/pi in degrees).
"""

import math
import random

from mpmath import mp, mpf

import mpq
from mpq import Refused, f64

U = 2.0 ** -53
DEG = 180 / mp.pi

WIDTH = {"quaternion": 4, "matrix": 9, "axis_angle": 4, "rotation_vector": 3, "euler": 3, "mrp": 3}
REPRS = tuple(WIDTH)
LAYOUTS = ("wxyz", "xyzw")

# fields whose numbers are checked per item (the code depends on the representation)
PER_ITEM = {"data", "quaternions", "vectors", "a", "b"}


def items(xs, w, field):
    if len(xs) % w:
        raise Refused("shape_mismatch", f"{field}: {len(xs)} numbers, not a multiple of {w}")
    return [xs[i:i + w] for i in range(0, len(xs), w)]


def finite(c):
    if not all(math.isfinite(x) for x in c):
        raise Refused("non_finite_input", "non-finite number")


def q_in(c, layout):
    q = (c[0], c[1], c[2], c[3]) if layout == "wxyz" else (c[3], c[0], c[1], c[2])
    if not all(math.isfinite(x) for x in q):
        raise Refused("invalid_quaternion", "non-finite")
    return tuple(mpf(x) for x in q)


def q_out(q, layout):
    return list(q) if layout == "wxyz" else [q[1], q[2], q[3], q[0]]


def check_seq(s):
    from expect import check_seq as cs
    cs(s)


# ---------------------------------------------------------------- per item, at 50 digits
def from_item(rep, c, p):
    """(unit quaternion at 50 digits, its tolerance as the single from_X, whether canonical)."""
    deg = p.get("degrees", False)
    rad = (lambda x: mpf(x) / DEG) if deg else mpf
    if rep == "quaternion":
        return mpq.qunit(q_in(c, p.get("layout", "wxyz"))), 4 * U, False
    finite(c)
    if rep == "matrix":
        m = [[mpf(x) for x in c[i:i + 3]] for i in (0, 3, 6)]
        orth = p.get("orthonormalize", False)
        q, err = mpq.from_matrix(m, orth, mpf(p.get("tolerance", 1e-6)))
        tol = 16 * U * max(1, 1 / (1 - min(err, mpf("0.5")))) if orth else 8 * U + 2 * err
        return q, tol, True
    if rep == "axis_angle":
        th = rad(c[3])
        q = mpq.axis_angle_quat(c[:3], th)
        return q, (8 * U * max(1, abs(th)) if deg else 8 * U), False
    if rep == "rotation_vector":
        v = [rad(x) for x in c]
        th = mp.sqrt(sum(x * x for x in v))
        f64(th)  # |v| beyond f64 is refused with overflow
        if th == 0:
            q = (mpf(1), mpf(0), mpf(0), mpf(0))
        else:
            q = mpq.axis_angle_quat(v, th)
        return q, 8 * U * max(1, th), False
    if rep == "euler":
        ang = [rad(x) for x in c]
        q = mpq.canonical(mpq.from_euler(p["seq"], ang))
        return q, 8 * U * max(1, max(abs(a) for a in ang)), True
    if rep == "mrp":
        pv = [mpf(x) for x in c]
        n2 = sum(x * x for x in pv)
        q = mpq.canonical(((1 - n2) / (1 + n2),) + tuple(2 * x / (1 + n2) for x in pv))
        return q, 8 * U, True
    raise AssertionError(rep)


def to_item(rep, q, p):
    """(numbers at 50 digits, tolerance as the single to_Y, gimbal lock)."""
    deg = p.get("degrees", False)
    out_deg = (lambda x: x * DEG) if deg else (lambda x: x)
    if rep == "quaternion":
        return q_out(q, p.get("to_layout", p.get("layout", "wxyz"))), 0.0, False
    if rep == "matrix":
        return [x for row in mpq.rot_matrix(q) for x in row], 16 * U, False
    if rep == "axis_angle":
        axis, ang = mpq.to_axis_angle(q)
        return axis + [out_deg(ang)], (8 * U * 180 if deg else 8 * U), False
    if rep == "rotation_vector":
        axis, ang = mpq.to_axis_angle(q)
        return [out_deg(a * ang) for a in axis], (8 * U * 180 if deg else 8 * U), False
    if rep == "euler":
        ang, dist = mpq.to_euler(q, p.get("to_seq", p.get("seq")))
        assert abs(dist - mpf(1e-7)) > mpf("1e-9"), "gimbal threshold: not in a batch vector"
        return [out_deg(a) for a in ang], 16 * U, bool(dist <= mpf(1e-7))
    if rep == "mrp":
        u = q if q[0] >= 0 else mpq.qscale(q, -1)
        return [x / (1 + u[0]) for x in u[1:]], 8 * U, False
    raise AssertionError(rep)


def e_convert(p, flags):
    src, dst = p["from"], p["to"]
    if src == "euler":
        if "seq" not in p:
            raise Refused("malformed_request", "seq is required for euler")
        check_seq(p["seq"])
    if dst == "euler":
        if "seq" not in p and "to_seq" not in p:
            raise Refused("malformed_request", "seq or to_seq is required for euler")
        check_seq(p.get("to_seq", p.get("seq")))
    if "tolerance" in p and not p["tolerance"] > 0:
        raise Refused("malformed_request", "tolerance")
    its = items(p["data"], WIDTH[src], "data")
    data, locks, tol, canon_w = [], [], 0.0, []
    deg_factor = float(DEG) if p.get("degrees", False) and dst in (
        "axis_angle", "rotation_vector", "euler") else 1.0
    for i, c in enumerate(its):
        q, t_from, canonical = from_item(src, c, p)
        if dst == "quaternion" and canonical:
            canon_w.append(q[0])
        vals, t_to, lock = to_item(dst, q, p)
        if dst == "quaternion":
            t = t_from
        elif src == "quaternion":
            t = t_to
        else:
            t = t_to + 4 * float(t_from) * deg_factor
        tol = max(tol, float(t))
        data += vals
        if lock:
            locks.append(i)
    body = {"data": [f64(x) for x in data]}
    if locks:
        body["gimbal_lock"] = locks
    if dst == "euler":
        if locks:
            flags.append("GimbalLock")
        return body, "euler_items", tol
    if dst == "quaternion" and any(abs(w) <= 100 * tol for w in canon_w):
        flags.append("SignAmbiguous")
        return body, "rotation_items", tol
    return body, "abs", tol


def e_rotate_vectors(p, flags):
    lay = p.get("layout", "wxyz")
    qs = items(p["quaternions"], 4, "quaternions")
    vs = items(p["vectors"], 3, "vectors")
    n = broadcast(len(qs), len(vs))
    out = []
    for i in range(n):
        q = mpq.qunit(q_in(qs[0 if len(qs) == 1 else i], lay))
        v = vs[0 if len(vs) == 1 else i]
        finite(v)
        out += [mpq.f64(x) for x in mpq.rotate(q, [mpf(x) for x in v])]
    return {"vectors": out}, "rel", 16 * U


def e_compose(p, flags):
    lay = p.get("layout", "wxyz")
    a = items(p["a"], 4, "a")
    b = items(p["b"], 4, "b")
    n = broadcast(len(a), len(b))
    out = []
    for i in range(n):
        ca, cb = a[0 if len(a) == 1 else i], b[0 if len(b) == 1 else i]
        finite(ca)
        finite(cb)
        qa = tuple(mpf(x) for x in (ca if lay == "wxyz" else ca[3:] + ca[:3]))
        qb = tuple(mpf(x) for x in (cb if lay == "wxyz" else cb[3:] + cb[:3]))
        r = mpq.qmul(qa, qb)
        out += [mpq.f64(x) for x in q_out(r, lay)]
    return {"quaternions": out}, "rel", 9 * U


def broadcast(na, nb):
    if na == nb or nb == 1:
        return na
    if na == 1:
        return nb
    raise Refused("shape_mismatch", f"{na} vs {nb} items")


# ---------------------------------------------------------------- f64 inputs for the cases
def rand_unit(r):
    while True:
        v = [r.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(c * c for c in v))
        if n > 1e-3:
            return [c / n for c in v]


def rand_rot(r, lo=0.0, hi=math.pi):
    """A random unit quaternion (w >= 0) whose angle lies in [lo, hi]."""
    while True:
        q = rand_unit(r)
        if q[0] < 0:
            q = [-c for c in q]
        ang = 2 * math.atan2(math.sqrt(q[1] ** 2 + q[2] ** 2 + q[3] ** 2), q[0])
        if lo <= ang <= hi:
            return q


def f_matrix(q):
    w, x, y, z = q
    return [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]


def f_axis_angle(q, deg):
    w, x, y, z = q
    n = math.sqrt(x * x + y * y + z * z)
    ang = 2 * math.atan2(n, w)
    return [x / n, y / n, z / n, math.degrees(ang) if deg else ang]


def f_rotvec(q, deg):
    a = f_axis_angle(q, deg)
    return [c * a[3] for c in a[:3]]


def f_euler(q, seq, deg):
    from scipy.spatial.transform import Rotation as R
    return [float(a) for a in R.from_quat([q[1], q[2], q[3], q[0]]).as_euler(seq, degrees=deg)]


def f_mrp(q):
    w, x, y, z = q
    return [x / (1 + w), y / (1 + w), z / (1 + w)]


def encode(rep, q, p):
    deg = p.get("degrees", False)
    if rep == "quaternion":
        return q_out(q, p.get("layout", "wxyz"))
    if rep == "matrix":
        return f_matrix(q)
    if rep == "axis_angle":
        return f_axis_angle(q, deg)
    if rep == "rotation_vector":
        return f_rotvec(q, deg)
    if rep == "euler":
        return f_euler(q, p["seq"], deg)
    return f_mrp(q)


def rng(name):
    return random.Random("versor/" + name)


def case(slug, comment, inp, flags=(), error=None):
    c = {"slug": slug, "comment": comment, "flags": list(flags), "input": inp}
    if error:
        c["error"] = error
    return c


def batch_input(src, dst, qs, **opts):
    p = {"from": src, "to": dst, **opts}
    data = []
    for q in qs:
        data += encode(src, q, p)
    p["data"] = data
    return p


def c_convert():
    out = []
    r = rng("convert")
    # every pair of representations, on random rotations away from the identity and from half
    # turns (where to_axis_angle's axis and the canonical sign are well conditioned)
    for src in REPRS:
        for dst in REPRS:
            opts = {}
            if "euler" in (src, dst):
                opts["seq"] = "ZYX"
            qs = [rand_rot(r, 0.5, 2.8) for _ in range(5)]
            out.append(case(f"{src}-to-{dst}", f"{src} -> {dst}, 5 random rotations",
                            batch_input(src, dst, qs, **opts), ["Random"]))
    # layouts, sequences, degrees
    for lay in LAYOUTS:
        qs = [rand_rot(r, 0.5, 2.8) for _ in range(4)]
        out.append(case(f"quaternion-{lay}-to-matrix", f"layout {lay}",
                        batch_input("quaternion", "matrix", qs, layout=lay), ["Layout"]))
        out.append(case(f"matrix-to-quaternion-{lay}", f"layout {lay} for the output",
                        batch_input("matrix", "quaternion", qs, layout=lay), ["Layout"]))
    qs = [rand_rot(r, 0.5, 2.8) for _ in range(4)]
    out.append(case("quaternion-wxyz-to-xyzw", "to_layout: the same rotations reordered",
                    batch_input("quaternion", "quaternion", qs, layout="wxyz", to_layout="xyzw"),
                    ["Layout"]))
    for seq in ("XYZ", "zyx", "ZYZ", "xzx", "YXZ", "yxy"):
        qs = [rand_rot(r, 0.3, 3.0) for _ in range(4)]
        out.append(case(f"quaternion-to-euler-{seq}", f"to Euler {seq}",
                        batch_input("quaternion", "euler", qs, seq=seq), []))
        out.append(case(f"euler-{seq}-to-matrix", f"Euler {seq} to matrices",
                        batch_input("euler", "matrix", qs, seq=seq), []))
    qs = [rand_rot(r, 0.3, 3.0) for _ in range(4)]
    out.append(case("euler-ZYX-to-euler-zxz", "Euler to Euler: to_seq",
                    batch_input("euler", "euler", qs, seq="ZYX", to_seq="zxz"), []))
    for src, dst in (("euler", "quaternion"), ("quaternion", "euler"), ("axis_angle", "matrix"),
                     ("rotation_vector", "quaternion"), ("matrix", "rotation_vector"),
                     ("euler", "axis_angle")):
        qs = [rand_rot(r, 0.5, 2.8) for _ in range(4)]
        opts = {"degrees": True}
        if "euler" in (src, dst):
            opts["seq"] = "zyx"
        out.append(case(f"deg-{src}-to-{dst}", f"{src} -> {dst} in degrees",
                        batch_input(src, dst, qs, **opts), ["Degrees"]))
    # half turns and the identity, where the output keeps no sign freedom or the rule allows it
    special = [[1.0, 0, 0, 0], [0.0, 1, 0, 0], [0.0, 0, 1, 0], [0.0, 0, 0, 1],
               [0.0, 0.6, 0.0, -0.8], [0.5, 0.5, 0.5, 0.5]]
    out.append(case("matrix-half-turns-to-quaternion", "half turns: w = 0, canonical sign",
                    batch_input("matrix", "quaternion", special), ["HalfTurn"]))
    out.append(case("quaternion-half-turns-to-matrix", "half turns to matrices",
                    batch_input("quaternion", "matrix", special), ["HalfTurn"]))
    out.append(case("quaternion-special-to-euler-ZYZ", "identity and half turns: gimbal lock",
                    batch_input("quaternion", "euler", special, seq="ZYZ"), ["HalfTurn"]))
    out.append(case("euler-near-half-turn-to-quaternion", "Euler angles of nearly half turns: "
                    "w within rounding of 0",
                    {"from": "euler", "to": "quaternion", "seq": "XYZ",
                     "data": [math.pi, 0.0, 0.0, 0.0, math.pi, 0.0, 0.3, 0.2, 0.1]}, ["HalfTurn"]))
    # matrices: tolerance and orthonormalize
    qs = [rand_rot(r, 0.5, 2.8) for _ in range(3)]
    ms = []
    for q in qs:
        ms += [c + 2e-7 * r.uniform(-1, 1) for c in f_matrix(q)]
    out.append(case("matrix-nonorth-2e-7", "perturbed by ~2e-7, accepted at 1e-6",
                    {"from": "matrix", "to": "quaternion", "data": ms}, ["NonOrthogonal"]))
    out.append(case("matrix-nonorth-orthonormalize", "the same, orthonormalize",
                    {"from": "matrix", "to": "quaternion", "data": ms, "orthonormalize": True},
                    ["Orthonormalize"]))
    out.append(case("matrix-nonorth-tolerance", "the same, tolerance 1e-5",
                    {"from": "matrix", "to": "quaternion", "data": ms, "tolerance": 1e-5},
                    ["NonOrthogonal", "Tolerance"]))
    out.append(case("empty", "no items: no data", {"from": "matrix", "to": "quaternion",
                                                   "data": []}, []))
    out.append(case("one-item", "one item", batch_input("matrix", "euler", [[0.5, 0.5, 0.5, 0.5]],
                                                        seq="xyz"), []))
    qs = [rand_rot(r, 0.5, 2.8) for _ in range(300)]
    out.append(case("matrix-to-quaternion-300", "300 matrices: more than one chunk",
                    batch_input("matrix", "quaternion", qs), ["Random"]))
    # invalid
    I9 = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    out += [
        case("shape-matrix-10", "10 numbers are not whole matrices",
             {"from": "matrix", "to": "quaternion", "data": I9 + [1.0]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("shape-quaternion-3", "3 numbers are not a quaternion",
             {"from": "quaternion", "to": "matrix", "data": [1.0, 0, 0]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("matrix-nan-item-1", "the second matrix has a NaN",
             {"from": "matrix", "to": "quaternion", "data": I9 + I9[:4] + ["NaN"] + I9[5:]},
             ["NonFinite"], "non_finite_input"),
        case("euler-infinity", "an infinite angle",
             {"from": "euler", "to": "quaternion", "seq": "ZYX", "data": [0.1, "Infinity", 0.0]},
             ["NonFinite"], "non_finite_input"),
        case("quaternion-nan", "a quaternion used as a rotation with a NaN",
             {"from": "quaternion", "to": "matrix", "data": [1.0, 0, 0, 0, "NaN", 0, 0, 0]},
             ["NonFinite"], "invalid_quaternion"),
        case("quaternion-zero", "a zero quaternion",
             {"from": "quaternion", "to": "euler", "seq": "ZYX", "data": [1.0, 0, 0, 0, 0.0, 0, 0, 0]},
             ["ZeroQuaternion"], "invalid_quaternion"),
        case("matrix-reflection", "the second matrix is a reflection",
             {"from": "matrix", "to": "quaternion", "data": I9 + [1.0, 0, 0, 0, 1.0, 0, 0, 0, -1.0]},
             ["Reflection"], "not_a_rotation"),
        case("matrix-scaled", "2 I is not a rotation",
             {"from": "matrix", "to": "euler", "seq": "ZYX",
              "data": [2.0, 0, 0, 0, 2.0, 0, 0, 0, 2.0]}, ["NotARotation"], "not_a_rotation"),
        case("matrix-tolerance-1e-8", "perturbed by ~2e-7: refused at tolerance 1e-8",
             {"from": "matrix", "to": "quaternion", "data": ms, "tolerance": 1e-8},
             ["NotARotation", "Tolerance"], "not_a_rotation"),
        case("axis-angle-zero-axis", "a zero axis with angle 1",
             {"from": "axis_angle", "to": "quaternion", "data": [0.0, 0.0, 0.0, 1.0]},
             ["InvalidAxis"], "invalid_axis"),
        case("rotation-vector-overflow", "|v| beyond f64",
             {"from": "rotation_vector", "to": "quaternion",
              "data": [1.7976931348623157e308] * 3}, ["Overflow"], "overflow"),
        case("bad-seq", "not an Euler sequence",
             {"from": "euler", "to": "quaternion", "seq": "ZZY", "data": [0.1, 0.2, 0.3]},
             ["BadSequence"], "invalid_euler_sequence"),
        case("bad-to-seq", "to_seq mixes cases",
             {"from": "quaternion", "to": "euler", "to_seq": "Zyx", "data": [1.0, 0, 0, 0]},
             ["BadSequence"], "invalid_euler_sequence"),
        case("missing-seq", "euler without seq",
             {"from": "euler", "to": "quaternion", "data": [0.1, 0.2, 0.3]}, ["Malformed"],
             "malformed_request"),
        case("unknown-representation", "an unknown representation",
             {"from": "rodrigues", "to": "quaternion", "data": [0.1, 0.2, 0.3]}, ["Malformed"],
             "malformed_request"),
        case("bad-layout", "layout \"scalar_last\"",
             {"from": "quaternion", "to": "matrix", "layout": "scalar_last", "data": [1.0, 0, 0, 0]},
             ["Malformed"], "malformed_request"),
        case("data-not-a-list", "data as one number",
             {"from": "matrix", "to": "quaternion", "data": 1.0}, ["Malformed"],
             "malformed_request"),
        case("data-nested", "data as nested matrices",
             {"from": "matrix", "to": "quaternion", "data": [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]},
             ["Malformed"], "malformed_request"),
        case("unknown-field", "a mistyped option",
             {"from": "euler", "to": "quaternion", "seq": "ZYX", "data": [0.1, 0.2, 0.3],
              "degree": True}, ["Malformed"], "malformed_request"),
        case("missing-to", "no to",
             {"from": "matrix", "data": I9}, ["Malformed"], "malformed_request"),
        case("tolerance-zero", "tolerance 0",
             {"from": "matrix", "to": "quaternion", "data": I9, "tolerance": 0.0}, ["Malformed"],
             "malformed_request"),
        # Last, so that the OpenAPI examples (the first vectors of each kind) stay as they were.
        case("data-nested-batch", "data as two nested 3x3 matrices, shape (2, 3, 3), not 18 flat "
             "numbers", {"from": "matrix", "to": "quaternion",
                         "data": [[I9[0:3], I9[3:6], I9[6:9]]] * 2}, ["Malformed"],
             "malformed_request"),
        case("data-nested-quaternions", "data as rows [w, x, y, z], shape (2, 4), not 8 flat "
             "numbers", {"from": "quaternion", "to": "matrix",
                         "data": [[1.0, 0, 0, 0], [0.0, 1, 0, 0]]}, ["Malformed"],
             "malformed_request"),
    ]
    return out


def c_rotate_vectors():
    out = []
    r = rng("rotate_vectors")
    for n in (1, 2, 5, 40):
        qs = [c for _ in range(n) for c in rand_unit(r)]
        vs = [r.uniform(-1, 1) for _ in range(3 * n)]
        out.append(case(f"random-{n}", f"{n} random rotations and vectors",
                        {"quaternions": qs, "vectors": vs}, ["Random"]))
    for lay in LAYOUTS:
        qs = [c for _ in range(3) for c in rand_unit(r)]
        vs = [r.uniform(-1, 1) for _ in range(9)]
        out.append(case(f"layout-{lay}", f"layout {lay}",
                        {"quaternions": qs, "vectors": vs, "layout": lay}, ["Layout"]))
    qs = rand_unit(r)
    out.append(case("broadcast-quaternion", "one rotation for 6 vectors",
                    {"quaternions": qs, "vectors": [r.uniform(-1, 1) for _ in range(18)]},
                    ["Broadcast"]))
    out.append(case("broadcast-vector", "one vector by 5 rotations",
                    {"quaternions": [c for _ in range(5) for c in rand_unit(r)],
                     "vectors": [1.0, 2.0, 3.0]}, ["Broadcast"]))
    for sname, s, fl in (("1e-150", 1e-150, "TinyNorm"), ("1e150", 1e150, "LargeNorm"),
                         ("4", 4.0, "NonUnit")):
        qs = [c * s for _ in range(3) for c in rand_unit(r)]
        out.append(case(f"quaternion-norm-{sname}", f"quaternions of norm ~{sname}",
                        {"quaternions": qs, "vectors": [r.uniform(-1, 1) for _ in range(9)]},
                        [fl]))
        vs = [r.uniform(-1, 1) * s for _ in range(9)]
        out.append(case(f"vector-norm-{sname}", f"vectors of norm ~{sname}",
                        {"quaternions": [c for _ in range(3) for c in rand_unit(r)],
                         "vectors": vs}, [fl]))
    out.append(case("zero-vectors", "zero vectors stay zero",
                    {"quaternions": [0.5, 0.5, 0.5, 0.5] * 2, "vectors": [0.0] * 6}, []))
    out.append(case("x90", "90 deg about x takes y to z and z to -y",
                    {"quaternions": [math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0],
                     "vectors": [0.0, 1.0, 0.0, 0.0, 0.0, 1.0]}, ["Broadcast"]))
    out.append(case("empty", "no items", {"quaternions": [], "vectors": []}, []))
    for i in range(30):
        n = 1 + i % 4
        out.append(case(f"mixed-{i}", "random rotations and vectors of varied scale",
                        {"quaternions": [c for _ in range(n) for c in rand_unit(r)],
                         "vectors": [r.uniform(-10, 10) for _ in range(3 * n)]}, ["Random"]))
    out += [
        case("shape-count", "2 quaternions, 3 vectors",
             {"quaternions": [1.0, 0, 0, 0] * 2, "vectors": [1.0, 0, 0] * 3}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("shape-width", "a vector of 2",
             {"quaternions": [1.0, 0, 0, 0], "vectors": [1.0, 0]}, ["ShapeMismatch"],
             "shape_mismatch"),
        case("zero-quaternion", "a zero quaternion",
             {"quaternions": [1.0, 0, 0, 0, 0.0, 0, 0, 0], "vectors": [1.0, 0, 0] * 2},
             ["ZeroQuaternion"], "invalid_quaternion"),
        case("nan-quaternion", "a NaN in a quaternion",
             {"quaternions": [1.0, "NaN", 0, 0], "vectors": [1.0, 0, 0]}, ["NonFinite"],
             "invalid_quaternion"),
        case("infinite-vector", "an infinite vector",
             {"quaternions": [1.0, 0, 0, 0], "vectors": [1.0, 0, 0, "-Infinity", 0, 0]},
             ["NonFinite"], "non_finite_input"),
        case("overflow", "45 deg about z of [MAX, MAX, 0]",
             {"quaternions": [math.cos(math.pi / 8), 0.0, 0.0, math.sin(math.pi / 8)],
              "vectors": [1.7976931348623157e308, 1.7976931348623157e308, 0.0]}, ["Overflow"],
             "overflow"),
        case("missing-vectors", "no vectors", {"quaternions": [1.0, 0, 0, 0]}, ["Malformed"],
             "malformed_request"),
        case("objects", "quaternions as objects",
             {"quaternions": [{"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}], "vectors": [1.0, 0, 0]},
             ["Malformed"], "malformed_request"),
        case("vectors-nested", "vectors as rows [x, y, z], shape (2, 3), not 6 flat numbers",
             {"quaternions": [1.0, 0, 0, 0], "vectors": [[1.0, 0, 0], [0.0, 1, 0]]},
             ["Malformed"], "malformed_request"),
        case("unknown-field", "a mistyped option 'layuot'",
             {"quaternions": [1.0, 0, 0, 0], "vectors": [1.0, 0, 0], "layuot": "xyzw"},
             ["Malformed"], "malformed_request"),
    ]
    return out


def c_compose():
    out = []
    r = rng("compose")
    for n in (1, 3, 8, 40):
        a = [c for _ in range(n) for c in rand_unit(r)]
        b = [c for _ in range(n) for c in rand_unit(r)]
        out.append(case(f"random-{n}", f"{n} random products", {"a": a, "b": b}, ["Random"]))
    for lay in LAYOUTS:
        a = [c for _ in range(3) for c in rand_unit(r)]
        b = [c for _ in range(3) for c in rand_unit(r)]
        out.append(case(f"layout-{lay}", f"layout {lay}", {"a": a, "b": b, "layout": lay},
                        ["Layout"]))
    out.append(case("broadcast-a", "one a for 4 b",
                    {"a": rand_unit(r), "b": [c for _ in range(4) for c in rand_unit(r)]},
                    ["Broadcast"]))
    out.append(case("broadcast-b", "4 a with one b",
                    {"a": [c for _ in range(4) for c in rand_unit(r)], "b": rand_unit(r)},
                    ["Broadcast"]))
    out.append(case("basis", "i j = k, j k = i, k i = j",
                    {"a": [0.0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
                     "b": [0.0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0]}, ["Basis"]))
    for sname, s, fl in (("1e-150", 1e-150, "TinyNorm"), ("1e150", 1e150, "LargeNorm"),
                         ("4", 4.0, "NonUnit")):
        a = [c * s for _ in range(3) for c in rand_unit(r)]
        b = [c * s for _ in range(3) for c in rand_unit(r)]
        out.append(case(f"norms-{sname}", f"both of norm ~{sname}", {"a": a, "b": b}, [fl]))
    out.append(case("zero", "a zero factor gives zero",
                    {"a": [0.0, 0, 0, 0], "b": [0.5, 0.5, 0.5, 0.5]}, []))
    out.append(case("empty", "no items", {"a": [], "b": []}, []))
    for i in range(30):
        n = 1 + i % 4
        out.append(case(f"mixed-{i}", "random products, non-unit",
                        {"a": [c * 2.0 for _ in range(n) for c in rand_unit(r)],
                         "b": [c * 0.5 for _ in range(n) for c in rand_unit(r)]}, ["Random"]))
    out += [
        case("shape-count", "2 and 3 items", {"a": [1.0, 0, 0, 0] * 2, "b": [1.0, 0, 0, 0] * 3},
             ["ShapeMismatch"], "shape_mismatch"),
        case("shape-width", "5 numbers", {"a": [1.0, 0, 0, 0, 1.0], "b": [1.0, 0, 0, 0]},
             ["ShapeMismatch"], "shape_mismatch"),
        case("nan", "a NaN", {"a": [1.0, 0, 0, 0], "b": [1.0, "NaN", 0, 0]}, ["NonFinite"],
             "non_finite_input"),
        case("overflow", "the product of two 1e200 quaternions",
             {"a": [1e200, 0, 0, 0], "b": [1e200, 0, 0, 0]}, ["Overflow"], "overflow"),
        case("missing-b", "no b", {"a": [1.0, 0, 0, 0]}, ["Malformed"], "malformed_request"),
        case("bad-layout", "layout as a number", {"a": [1.0, 0, 0, 0], "b": [1.0, 0, 0, 0],
                                                  "layout": 1}, ["Malformed"],
             "malformed_request"),
        case("a-nested", "a as rows [w, x, y, z], shape (2, 4), not 8 flat numbers",
             {"a": [[1.0, 0, 0, 0], [0.0, 1, 0, 0]], "b": [1.0, 0, 0, 0]}, ["Malformed"],
             "malformed_request"),
        case("unknown-field", "a mistyped option 'layuot'",
             {"a": [1.0, 0, 0, 0], "b": [1.0, 0, 0, 0], "layuot": "xyzw"}, ["Malformed"],
             "malformed_request"),
    ]
    return out


# ---------------------------------------------------------------- scipy, the witness
def scipy_body(op, p, expected):
    import numpy as np
    from scipy.spatial.transform import Rotation as R

    def rot_of(data, lay):
        qs = np.array(data, dtype=float).reshape(-1, 4)
        return R.from_quat(qs if lay == "xyzw" else qs[:, [1, 2, 3, 0]])

    if op == "rotate_vectors":
        if not p["quaternions"]:
            return {"vectors": []}
        rs = rot_of(p["quaternions"], p.get("layout", "wxyz"))
        vs = np.array(p["vectors"], dtype=float).reshape(-1, 3)
        if len(rs) == 1 and len(vs) > 1:
            rs = R.concatenate([rs] * len(vs))
        if len(vs) == 1 and len(rs) > 1:
            vs = np.repeat(vs, len(rs), axis=0)
        return {"vectors": [float(x) for x in rs.apply(vs).ravel()]}
    if op == "compose":
        return None  # not a rotation op for non-unit factors: compared in multiply.json
    src, dst = p["from"], p["to"]
    data = np.array(p["data"], dtype=float)
    if data.size == 0:
        return {"data": []}
    deg = p.get("degrees", False)
    w = WIDTH[src]
    d = data.reshape(-1, w)
    if src == "quaternion":
        r = rot_of(data, p.get("layout", "wxyz"))
    elif src == "matrix":
        r = R.from_matrix(d.reshape(-1, 3, 3))
    elif src == "axis_angle":
        ax = d[:, :3] / np.linalg.norm(d[:, :3], axis=1)[:, None]
        r = R.from_rotvec(ax * d[:, 3:4], degrees=deg)
    elif src == "rotation_vector":
        r = R.from_rotvec(d, degrees=deg)
    elif src == "euler":
        r = R.from_euler(p["seq"], d, degrees=deg)
    else:
        r = R.from_mrp(d)
    body = {}
    if dst == "quaternion":
        q = r.as_quat()
        lay = p.get("to_layout", p.get("layout", "wxyz"))
        out = q if lay == "xyzw" else q[:, [3, 0, 1, 2]]
    elif dst == "matrix":
        out = r.as_matrix()
    elif dst == "axis_angle":
        rv = r.as_rotvec(degrees=deg)
        ang = np.linalg.norm(rv, axis=1)
        out = np.hstack([rv / ang[:, None], ang[:, None]])
    elif dst == "rotation_vector":
        out = r.as_rotvec(degrees=deg)
    elif dst == "euler":
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = r.as_euler(p.get("to_seq", p.get("seq")), degrees=deg)
        if "gimbal_lock" in expected:
            body["gimbal_lock"] = expected["gimbal_lock"]
    else:
        out = r.as_mrp()
    body["data"] = [float(x) for x in np.asarray(out).ravel()]
    return body
