"""The rest of scipy's Rotation (issue 18, second half): from_davenport, to_davenport,
magnitude, approx_equal. Their rotation fields (WIRE, merged into wire.ROTATION_FIELDS), expected values at 50
digits (e_*), cases (c_*) and the scipy witness (scipy_body), in one file beside cases.py.

Davenport angles: axes n1, n2, n3 (normalised; adjacent ones orthogonal within 1e-7, else
invalid_axis), "extrinsic" R = R(n3, c) R(n2, b) R(n1, a) or "intrinsic" R = R(n1, a) R(n2, b)
R(n3, c). The angles back are computed here by the decomposition of docs/api.md at 50 digits
and checked by building the rotation again; every case's axes are exactly orthogonal in exact
arithmetic (integer components), so that check is exact.
"""

import math
import random

from mpmath import mp, mpf

import mpq
from mpq import Refused, f64

U = 2.0 ** -53
DEG = 180 / mp.pi
PI = math.pi

# Each operation of this module and its rotation-quaternion fields (merged into
# wire.ROTATION_FIELDS; the wire names and kinds come from registry.json).
WIRE = {"from_davenport": (), "to_davenport": ("q",), "magnitude": ("q",), "approx_equal": ("a", "b")}

FLAGS = {
    "Davenport": "Davenport axes that are not coordinate axes (oblique, or n3 at an angle "
                 "other than 0 or pi/2 from n1).",
    "DavenportFlip": "n3 . (n1 x n2) < 0: the middle angle is measured about -n2 and negated "
                     "back (as scipy).",
    "AxisScale": "Axes of norm 1e-200 or 1e200: normalised in the scaled frame.",
    "NotOrthogonal": "Adjacent Davenport axes not orthogonal (|cos| > 1e-7): invalid_axis.",
    "BadOrder": "An order other than extrinsic/e/intrinsic/i.",
    "BadTolerance": "atol negative or non-finite.",
    "Inverse": "rotate_vector with \"inverse\": true.",
    "NearThreshold": "approx_equal with the angle near (but not within rounding of) atol.",
}


# ---------------------------------------------------------------- truth
def _intrinsic(order):
    if order in ("e", "extrinsic"):
        return False
    if order in ("i", "intrinsic"):
        return True
    raise Refused("malformed_request", f"order {order!r}")


def _unit_axes(axes):
    out = []
    for a in axes:
        m = max(abs(c) for c in a)
        if m < 2.2250738585072014e-308:
            raise Refused("invalid_axis", "zero axis")
        v = [mpf(c) for c in a]
        n = mp.sqrt(sum(c * c for c in v))
        out.append([c / n for c in v])
    for i in range(2):
        if abs(_dot(out[i], out[i + 1])) > mpf(1e-7):
            raise Refused("invalid_axis", "adjacent axes not orthogonal")
    return out


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _about(n, ang):
    s = mp.sin(ang / 2)
    return (mp.cos(ang / 2),) + tuple(s * c for c in n)


def davenport_quat(axes, intrinsic, ang):
    e = [_about(axes[k], ang[k]) for k in range(3)]
    if intrinsic:
        return mpq.qmul(mpq.qmul(e[0], e[1]), e[2])
    return mpq.qmul(mpq.qmul(e[2], e[1]), e[0])


def _wrap(a):
    while a > mp.pi:
        a -= 2 * mp.pi
    while a < -mp.pi:
        a += 2 * mp.pi
    return a


def to_davenport(u, axes, intrinsic):
    """(angles, distance of the proper-Euler middle angle to 0 or pi, lambda)."""
    n1, n2, n3 = (axes[2], axes[1], axes[0]) if intrinsic else tuple(axes)
    e = _cross(n1, n2)
    lam = mp.atan2(_dot(n3, e), _dot(n3, n1))
    flip = lam < 0
    if flip:
        n2, e, lam = [-c for c in n2], [-c for c in e], -lam
    t = mpq.qmul(_about(n2, lam), u)
    v = t[1:]
    a, b, c, d = t[0], _dot(v, n1), _dot(v, n2), _dot(v, e)
    mid = 2 * mp.atan2(mp.hypot(c, d), mp.hypot(a, b))
    hs, hd = mp.atan2(b, a), mp.atan2(d, c)
    first, third = hs - hd, hs + hd
    singular = mp.hypot(c, d) == 0 or mp.hypot(a, b) == 0
    dist = min(abs(mid), abs(mid - mp.pi))
    b2 = mid - lam
    if flip:
        b2 = -b2
    ang = [first, b2, third] if not intrinsic else [third, b2, first]
    if singular:
        # only at an exact singularity: the third angle (sequence order) is 0, the first
        # absorbs it, as for Euler angles
        for cand in (ang[0] + ang[2], ang[0] - ang[2]):
            trial = [cand, ang[1], mpf(0)]
            if mpq.qclose_up_to_sign(davenport_quat(axes, intrinsic, trial), u) < mpq.EPS_CHECK:
                ang = trial
                break
        else:
            raise AssertionError("singular split")
    ang = [_wrap(ang[0]), ang[1], _wrap(ang[2])]
    assert mpq.qclose_up_to_sign(davenport_quat(axes, intrinsic, ang), u) < mpq.EPS_CHECK
    return ang, dist, lam


def _angle_in(p, x):
    return mpf(x) / DEG if p.get("degrees", False) else mpf(x)


def e_from_davenport(p, flags):
    intrinsic = _intrinsic(p["order"])
    axes = _unit_axes(p["axes"])
    ang = [_angle_in(p, a) for a in p["angles"]]
    q = mpq.canonical(davenport_quat(axes, intrinsic, ang))
    # second formula: the product of the three rotation matrices
    mats = [mpq.rot_matrix(_about(axes[k], ang[k])) for k in range(3)]
    order = (0, 1, 2) if intrinsic else (2, 1, 0)
    R = mpq.matmul(mpq.matmul(mats[order[0]], mats[order[1]]), mats[order[2]])
    assert mpq.maxdiff(R, mpq.rot_matrix(q)) < mpq.EPS_CHECK
    tol = 16 * U * max(1, max(abs(a) for a in ang))
    from expect import canonical_rule, qbody
    return qbody(q), canonical_rule(q, tol, flags), tol


def e_to_davenport(p, flags):
    u = mpq.qunit(tuple(mpf(c) for c in p["q"]))
    intrinsic = _intrinsic(p["order"])
    axes = _unit_axes(p["axes"])
    ang, dist, _ = to_davenport(u, axes, intrinsic)
    lock = bool(dist <= mpf(1e-7))
    assert abs(dist - mpf(1e-7)) > mpf("1e-9"), "at the gimbal threshold: not a stable vector"
    if dist <= mpf("1e-6"):
        flags.append("NearGimbalLock")
    if p.get("degrees", False):
        ang = [a * DEG for a in ang]
    body = {"angles": [f64(a) for a in ang], "gimbal_lock": lock}
    lim = mp.pi * (DEG if p.get("degrees", False) else 1)
    outer_near_pi = any(abs(abs(ang[k]) - lim) < mpf(1e-9) for k in (0, 2))
    if dist > mpf("1e-3") and not outer_near_pi:
        # the angles are unique and well conditioned: compare them
        tol = 32 * U / min(1, float(mp.sin(dist)))
        return body, "abs", tol * (float(DEG) if p.get("degrees", False) else 1)
    return body, "davenport", 16 * U


def e_magnitude(p, flags):
    u = mpq.qunit(tuple(mpf(c) for c in p["q"]))
    ang = 2 * mp.atan2(mp.sqrt(sum(c * c for c in u[1:])), abs(u[0]))
    assert abs(ang - 2 * mp.acos(min(1, abs(u[0])))) < mpf(10) ** -20
    if p.get("degrees", False):
        ang *= DEG
    return {"angle": f64(ang)}, "rel", 8 * U  # relative to the angle (issue 28)


def e_approx_equal(p, flags):
    a = mpq.qunit(tuple(mpf(c) for c in p["a"]))
    b = mpq.qunit(tuple(mpf(c) for c in p["b"]))
    # the angle from the exact unnormalised product (scale-free; an exact 0 stays 0)
    r = mpq.qmul(mpq.qconj(tuple(mpf(c) for c in p["a"])), tuple(mpf(c) for c in p["b"]))
    ang = 2 * mp.atan2(mp.sqrt(sum(c * c for c in r[1:])), abs(r[0]))
    # second formula: b a^-1 has the same angle
    r2 = mpq.qmul(b, mpq.qconj(a))
    assert abs(ang - 2 * mp.atan2(mp.sqrt(sum(c * c for c in r2[1:])), abs(r2[0]))) < \
        mpq.EPS_CHECK
    deg = p.get("degrees", False)
    atol = p.get("atol")
    if atol is None:
        atol = mpf(1e-8)
    else:
        if not (math.isfinite(atol) and atol >= 0):
            raise Refused("malformed_request", "atol must be finite and >= 0")
        atol = mpf(atol) / DEG if deg else mpf(atol)
        atol = mpf(f64(atol))  # the service compares with atol rounded to f64
    # the verdict must not depend on rounding: ~1e-15 of slack either way
    assert ang == 0 and atol == 0 or abs(ang - atol) > mpf(1e-13) * max(1, atol), (ang, atol)
    out = ang * DEG if deg else ang
    # rel: S is the angle (the only number); `equal` is compared exactly
    return {"equal": bool(ang < atol), "angle": f64(out)}, "rel", 8 * U


# ---------------------------------------------------------------- cases
def _case(slug, comment, input_, flags=(), error=None):
    c = {"slug": slug, "comment": comment, "flags": list(flags), "input": input_}
    if error:
        c["error"] = error
    return c


X, Y, Z = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
# (slug, axes, flags): every set exactly orthogonal where it must be, in exact arithmetic
AXES = [
    ("xyz", [X, Y, Z], []),
    ("zyz", [Z, Y, Z], []),
    ("zxy", [Z, X, Y], []),
    ("oblique-diag", [[1.0, 1.0, 0.0], Z, [1.0, -1.0, 0.0]], ["Davenport"]),
    ("oblique-122", [[1.0, 2.0, 2.0], [2.0, 1.0, -2.0], [2.0, -2.0, 1.0]], ["Davenport"]),
    ("lambda-atan-4-3", [X, Y, [3.0, 0.0, 4.0]], ["Davenport"]),
    ("lambda-negative", [X, Y, [3.0, 0.0, -4.0]], ["Davenport", "DavenportFlip"]),
    ("lambda-pi", [X, Y, [-1.0, 0.0, 0.0]], ["Davenport"]),
    ("n3-not-n1", [[1.0, 2.0, 2.0], [2.0, 1.0, -2.0], [0.0, 2.0, 1.0]], ["Davenport"]),
    ("scaled", [[1e-200, 1e-200, 0.0], [0.0, 0.0, 1e200], [3.0, -3.0, 0.0]],
     ["Davenport", "AxisScale"]),
]
ANGLES = [("a", [0.3, -0.7, 1.9]), ("b", [-2.8, 1.2, -0.4])]


def c_from_davenport():
    out = []
    for aslug, axes, fl in AXES:
        for order in ("extrinsic", "intrinsic"):
            for gslug, ang in ANGLES:
                out.append(_case(f"{aslug}-{order}-{gslug}",
                                 f"{order} Davenport angles {ang} about {aslug} axes",
                                 {"axes": axes, "order": order, "angles": ang}, fl))
    out.append(_case("short-order-e", "order \"e\" (scipy's short spelling)",
                     {"axes": AXES[3][1], "order": "e", "angles": [0.1, 0.2, 0.3]}, ["Davenport"]))
    out.append(_case("short-order-i", "order \"i\" (scipy's short spelling)",
                     {"axes": AXES[3][1], "order": "i", "angles": [0.1, 0.2, 0.3]}, ["Davenport"]))
    out.append(_case("degrees", "angles in degrees",
                     {"axes": AXES[4][1], "order": "intrinsic", "angles": [30.0, -45.0, 170.0],
                      "degrees": True}, ["Davenport", "Degrees"]))
    out.append(_case("zero-angles", "all angles 0: the identity",
                     {"axes": AXES[4][1], "order": "extrinsic", "angles": [0.0, 0.0, 0.0]},
                     ["Identity"]))
    out.append(_case("large-angles", "angles beyond 2 pi are not wrapped first",
                     {"axes": AXES[5][1], "order": "extrinsic", "angles": [10.0, -20.0, 7.5]},
                     ["Davenport"]))
    out += _invalid_davenport("from_davenport",
                              {"axes": AXES[3][1], "order": "extrinsic", "angles": [0.1, 0.2, 0.3]})
    return out


def _rand_unit(r):
    while True:
        v = [r.gauss(0, 1) for _ in range(4)]
        n = math.sqrt(sum(c * c for c in v))
        if n > 1e-3:
            return {k: c / n for k, c in zip("wxyz", v)}


def _q(w, x, y, z):
    return {"w": float(w), "x": float(x), "y": float(y), "z": float(z)}


def _from_dav_f64(axes, order, ang):
    """A quaternion near the rotation of these angles, rounded to f64 (an input, not a truth)."""
    un = [[mpf(c) for c in a] for a in axes]
    un = [[c / mp.sqrt(sum(x * x for x in a)) for c in a] for a in un]
    q = davenport_quat(un, order == "intrinsic", [mpf(a) for a in ang])
    return _q(*(f64(c) for c in q))


def c_to_davenport():
    out = []
    r = random.Random("versor/to_davenport")
    for aslug, axes, fl in AXES:
        for order in ("extrinsic", "intrinsic"):
            for k in range(2):
                q = _rand_unit(r)
                out.append(_case(f"{aslug}-{order}-random-{k}",
                                 f"{order} Davenport angles about {aslug} axes of a random rotation",
                                 {"q": q, "axes": axes, "order": order}, fl + ["Random"]))
    # gimbal lock: the proper-Euler middle angle at 0 or pi, i.e. b = -lambda or pi - lambda
    for aslug, axes, fl in (AXES[5], AXES[6], AXES[3]):
        un = [[c / math.sqrt(sum(x * x for x in a)) for c in a] for a in axes]
        e = [un[0][1] * un[1][2] - un[0][2] * un[1][1], un[0][2] * un[1][0] - un[0][0] * un[1][2],
             un[0][0] * un[1][1] - un[0][1] * un[1][0]]
        lam = math.atan2(sum(a * b for a, b in zip(un[2], e)), sum(a * b for a, b in zip(un[2], un[0])))
        lam_abs = abs(lam)
        for end, mid in (("low", -lam_abs), ("high", PI - lam_abs)):
            b = -mid if lam < 0 else mid
            for off, extra in (("exact", 0.0), ("1e-9", 1e-9), ("1e-5", 1e-5)):
                q = _from_dav_f64(axes, "extrinsic", [0.4, b + extra, -0.9])
                out.append(_case(f"gimbal-{aslug}-{end}-{off}",
                                 f"middle angle {off} from the {end} end of its range",
                                 {"q": q, "axes": axes, "order": "extrinsic"},
                                 fl + ["ScipyGimbalZeroing"]))
    out.append(_case("identity", "the identity about oblique axes",
                     {"q": _q(1, 0, 0, 0), "axes": AXES[4][1], "order": "intrinsic"}, ["Identity"]))
    out.append(_case("degrees", "angles in degrees",
                     {"q": _q(0.5, 0.5, -0.5, 0.5), "axes": AXES[4][1], "order": "extrinsic",
                      "degrees": True}, ["Davenport", "Degrees"]))
    out.append(_case("non-unit", "a quaternion of norm 4 is normalised first",
                     {"q": _q(2, 2, -2, 2), "axes": AXES[3][1], "order": "e"}, ["NonUnit"]))
    out.append(_case("large-norm", "a quaternion of norm ~1e150",
                     {"q": _q(1e150, 2e150, -1e150, 3e150), "axes": AXES[3][1], "order": "i"},
                     ["LargeNorm", "ScipyOverflow"]))
    base = {"q": _q(0.5, 0.5, -0.5, 0.5), "axes": AXES[3][1], "order": "extrinsic"}
    out += _invalid_davenport("to_davenport", base)
    return out


def _invalid_davenport(op, base):
    import cases
    out = []
    for slug, axes in (("x-and-diag", [X, [1.0, 1.0, 0.0], Z]),
                       ("second-third", [X, Y, [0.0, 1.0, 1.0]]),
                       ("just-over-1e-7", [X, [2e-7, 1.0, 0.0], Z]),
                       ("parallel", [Z, Z, X])):
        inp = dict(base, axes=axes)
        out.append(_case(f"not-orthogonal-{slug}", f"adjacent axes not orthogonal ({slug})", inp,
                         ["NotOrthogonal"], "invalid_axis"))
    for slug, axes in (("zero-first", [[0.0, 0.0, 0.0], Y, Z]),
                       ("zero-third", [X, Y, [0.0, -0.0, 0.0]]),
                       ("subnormal", [X, [0.0, 5e-324, 0.0], Z])):
        inp = dict(base, axes=axes)
        out.append(_case(f"axis-{slug}", f"an axis with no direction ({slug})", inp,
                         ["InvalidAxis"], "invalid_axis"))
    for order in ("extrinsic ", "Intrinsic", "xyz", ""):
        inp = dict(base, order=order)
        out.append(_case(f"order-{order.strip().lower() or 'empty'}", f"order {order!r}", inp,
                         ["BadOrder"], "malformed_request"))
    out += cases.invalid_generic(op, base, ["q"] if op == "to_davenport" else [])
    return out


def c_magnitude():
    import cases
    out = []
    for slug, q, fl in cases.unary_pool("magnitude", cases.SCALES + [cases.SCALE_200], 26):
        if slug.startswith("norm-1e200"):
            fl = fl + ["ScipyOverflow"]
        out.append(_case(slug, f"the rotation angle of {slug}", {"q": q}, fl))
    out.append(_case("degrees-quarter", "a quarter turn in degrees",
                     {"q": cases.X90, "degrees": True}, ["Degrees"]))
    out.append(_case("negative-w", "w < 0: the angle of -q, in [0, pi]",
                     {"q": _q(-0.8, 0.6, 0, 0)}, ["Antipodal"]))
    out += cases.invalid_generic("magnitude", {"q": cases.QA}, ["q"])
    return out


def c_approx_equal():
    import cases
    out = []
    r = random.Random("versor/approx_equal")
    for k in range(12):
        a = _rand_unit(r)
        out.append(_case(f"same-{k}", "a rotation and itself", {"a": a, "b": a}, ["NearlyEqual"]))
        out.append(_case(f"negated-{k}", "q and -q: equal",
                         {"a": a, "b": {c: -v for c, v in a.items()}}, ["Antipodal"]))
        b = _rand_unit(r)
        out.append(_case(f"random-{k}", "two random rotations", {"a": a, "b": b}, ["Random"]))
    for slug, ang, atol, fl in (("1e-9-default", 1e-9, None, []), ("3e-8-default", 3e-8, None, []),
                                ("half-atol", 5e-4, 1e-3, ["NearThreshold"]),
                                ("twice-atol", 2e-3, 1e-3, ["NearThreshold"]),
                                ("1-rad-atol-0.9", 1.0, 0.9, []),
                                ("1-rad-atol-1.1", 1.0, 1.1, [])):
        b = cases.aa(cases.OBL, 0.7 + ang)
        inp = {"a": cases.aa(cases.OBL, 0.7), "b": b}
        if atol is not None:
            inp["atol"] = atol
        out.append(_case(f"step-{slug}", f"rotations {ang} rad apart, atol {atol}", inp, fl))
    out.append(_case("degrees", "atol and angle in degrees",
                     {"a": cases.aa(cases.OBL, 0.7), "b": cases.aa(cases.OBL, 0.71), "atol": 1.0,
                      "degrees": True}, ["Degrees"]))
    out.append(_case("atol-zero", "atol 0: nothing is equal, not even a rotation and itself",
                     {"a": cases.X90, "b": cases.X90, "atol": 0.0}, []))
    out.append(_case("non-unit", "norms 4 and 1e150 are normalised first",
                     {"a": cases.scale(cases.X90, 4.0), "b": cases.scale(cases.X90, 1e150)},
                     ["NonUnit", "LargeNorm", "ScipyOverflow"]))
    base = {"a": cases.QA, "b": cases.QB}
    for slug, atol in (("negative", -1e-9), ("nan", "NaN"), ("infinity", "Infinity"),
                       ("minus-infinity", "-Infinity")):
        out.append(_case(f"atol-{slug}", f"atol {atol}", dict(base, atol=atol), ["BadTolerance"],
                         "malformed_request"))
    out += cases.invalid_generic("approx_equal", base, ["a", "b"])
    return out


# ---------------------------------------------------------------- scipy
def _xyzw(q):
    return [q[1], q[2], q[3], q[0]]


def _qd(x):
    return {"w": float(x[3]), "x": float(x[0]), "y": float(x[1]), "z": float(x[2])}


def scipy_body(op, p, expected):
    from scipy.spatial.transform import Rotation as R
    if op in BATCH_WIRE:
        return _scipy_batch(op, p, expected)
    deg = p.get("degrees", False)
    if op == "identity":
        n = p.get("count", 1)
        if n == 0:
            return {"quaternions": []}
        q = R.identity(n).as_quat()  # xyzw rows
        rows = [list(map(float, r)) for r in q]
        if p.get("layout", "wxyz") == "wxyz":
            rows = [r[3:] + r[:3] for r in rows]
        return {"quaternions": [c for r in rows for c in r]}
    if op == "from_davenport":
        r = R.from_davenport(p["axes"], p["order"], p["angles"], degrees=deg)
        return {"quaternion": _qd(r.as_quat())}
    if op == "to_davenport":
        ang = R.from_quat(_xyzw(p["q"])).as_davenport(p["axes"], p["order"], degrees=deg)
        return {"angles": [float(a) for a in ang], "gimbal_lock": expected["gimbal_lock"]}
    if op == "magnitude":
        m = float(R.from_quat(_xyzw(p["q"])).magnitude())
        return {"angle": math.degrees(m) if deg else m}
    if op == "approx_equal":
        a, b = R.from_quat(_xyzw(p["a"])), R.from_quat(_xyzw(p["b"]))
        kw = {"atol": p["atol"], "degrees": deg} if "atol" in p else {}
        m = float((a.inv() * b).magnitude())
        return {"equal": bool(a.approx_equal(b, **kw)), "angle": math.degrees(m) if deg else m}
    return None


def rotation_of(inp, angles):
    """The quaternion (floats) of Davenport angles of a vector: the `davenport` rule's check."""
    deg = inp.get("degrees", False)
    axes = [[mpf(c) for c in a] for a in inp["axes"]]
    axes = [[c / mp.sqrt(sum(x * x for x in a)) for c in a] for a in axes]
    ang = [mpf(a) / DEG if deg else mpf(a) for a in angles]
    q = davenport_quat(axes, _intrinsic(inp["order"]), ang)
    return [float(c) for c in q]


# ---------------------------------------------------------------- batch forms
# Each item is the single operation's expected value (expect.e_*), from the exact f64 item.
BATCH_WIRE = ("inverse_batch", "relative_batch", "angular_distance_batch", "magnitude_batch",
              "power_batch", "slerp_batch", "approx_equal_batch", "mean_batch")
for _op in BATCH_WIRE:
    WIRE[_op] = ()


def _per_item_fields():
    import batch
    batch.PER_ITEM.update({"q0", "q1", "t"})


_per_item_fields()


def _items(p, field, w=4):
    import batch
    return batch.items(p[field], w, field)


def _count(*ns):
    """The broadcast item count: all equal, or 1."""
    big = {n for n in ns if n != 1}
    if len(big) > 1:
        raise Refused("shape_mismatch", f"counts {ns}")
    return big.pop() if big else 1


def _pick(xs, i):
    return xs[0] if len(xs) == 1 else xs[i]


def _q_alg(c, layout):
    q = (c[0], c[1], c[2], c[3]) if layout == "wxyz" else (c[3], c[0], c[1], c[2])
    if not all(math.isfinite(x) for x in q):
        raise Refused("non_finite_input", "non-finite")
    return q


def _q_rot(c, layout):
    q = _q_alg(c, layout) if all(math.isfinite(x) for x in c) else None
    if q is None or max(abs(x) for x in q) < 2.2250738585072014e-308:
        raise Refused("invalid_quaternion", "not a rotation")
    return q


def _qout(d, layout):
    q = [d["w"], d["x"], d["y"], d["z"]]
    return q if layout == "wxyz" else q[1:] + q[:1]


def _gather(op, outs, layout, field):
    """The batch body from the single bodies, rule and tol: `abs`, with each `rel` tolerance
    scaled by its item's size, so the bound is the single operation's, item by item."""
    vals, tol = [], 0.0
    for body, rule, t in outs:
        assert rule in ("abs", "rel", "rel_parts"), f"{op}: single rule {rule}: not a batch vector"
        nums = _qout(body["quaternion"], layout) if field == "quaternions" else [body["angle"]]
        # exactly the single `rel` rule's scale (rules.rel_scale): max |x|, or 1 when all are 0
        # (rel_parts, relative's rule, enters a batch normwise, as rel)
        scale = (max(abs(x) for x in nums) or 1.0) if rule in ("rel", "rel_parts") else 1.0
        vals += nums
        tol = max(tol, float(t) * scale)
    return {field: vals}, "abs", tol


def e_inverse_batch(p, flags):
    import expect
    lay = p.get("layout", "wxyz")
    outs = [expect.e_inverse({"q": _q_alg(c, lay)}, flags) for c in _items(p, "quaternions")]
    return _gather("inverse_batch", outs, lay, "quaternions")


def _pairs(p):
    lay = p.get("layout", "wxyz")
    a, b = _items(p, "a"), _items(p, "b")
    n = _count(len(a), len(b))
    return lay, [(_q_rot(_pick(a, i), lay), _q_rot(_pick(b, i), lay)) for i in range(n)]


def e_relative_batch(p, flags):
    import expect
    lay, prs = _pairs(p)
    outs = [expect.e_relative({"a": a, "b": b}, flags) for a, b in prs]
    return _gather("relative_batch", outs, lay, "quaternions")


def e_angular_distance_batch(p, flags):
    import expect
    lay, prs = _pairs(p)
    deg = p.get("degrees", False)
    outs = [expect.e_angular_distance({"a": a, "b": b, "degrees": deg}, flags) for a, b in prs]
    return _gather("angular_distance_batch", outs, lay, "angles")


def e_magnitude_batch(p, flags):
    lay = p.get("layout", "wxyz")
    deg = p.get("degrees", False)
    outs = [e_magnitude({"q": _q_rot(c, lay), "degrees": deg}, flags)
            for c in _items(p, "quaternions")]
    return _gather("magnitude_batch", outs, lay, "angles")


def _t(x):
    if not math.isfinite(x):
        raise Refused("non_finite_input", "t")
    return x


def e_power_batch(p, flags):
    import expect
    lay = p.get("layout", "wxyz")
    qs = _items(p, "quaternions")
    n = _count(len(qs), len(p["t"]))
    outs = []
    for i in range(n):
        q = _q_alg(_pick(qs, i), lay)
        outs.append(expect.e_power({"q": q, "t": _t(_pick(p["t"], i))}, flags))
    return _gather("power_batch", outs, lay, "quaternions")


def e_slerp_batch(p, flags):
    import expect
    lay = p.get("layout", "wxyz")
    q0, q1 = _items(p, "q0"), _items(p, "q1")
    n = _count(len(q0), len(q1), len(p["t"]))
    outs = []
    for i in range(n):
        a, b = _q_rot(_pick(q0, i), lay), _q_rot(_pick(q1, i), lay)
        sp = {"q0": a, "q1": b, "t": _t(_pick(p["t"], i)), "shortest": p.get("shortest", True)}
        outs.append(expect.e_slerp(sp, flags))
    return _gather("slerp_batch", outs, lay, "quaternions")


def e_approx_equal_batch(p, flags):
    lay, prs = _pairs(p)
    opt = {k: p[k] for k in ("atol", "degrees") if k in p}
    if "atol" in p and not (math.isfinite(p["atol"]) and p["atol"] >= 0):
        raise Refused("malformed_request", "atol")
    outs = [e_approx_equal(dict(opt, a=a, b=b), flags) for a, b in prs]
    body, rule, tol = _gather("approx_equal_batch", [({"angle": o[0]["angle"]}, o[1], o[2])
                                                     for o in outs], lay, "angles")
    return {"equal": [o[0]["equal"] for o in outs], "angles": body["angles"]}, rule, tol


def e_mean_batch(p, flags):
    import expect
    lay = p.get("layout", "wxyz")
    qs = _items(p, "quaternions")
    single = {"quaternions": [_q_rot(c, lay) for c in qs]}
    if "weights" in p:
        single["weights"] = p["weights"]
    return expect.e_mean(single, flags)


def _single_inputs(op, p):
    """The single op's inputs of a batch's items (broadcast as the service does)."""
    lay = p.get("layout", "wxyz")
    if op == "mean_batch":
        single = {"quaternions": [_q_rot(c, lay) for c in _items(p, "quaternions")]}
        return [dict(single, weights=p["weights"]) if "weights" in p else single]
    fields, opts = GATHER[op[:-len("_batch")]]
    cols = {k: (p["t"] if f == "t" else _items(p, f)) for k, f in fields.items()}
    n = _count(*(len(c) for c in cols.values()))
    out = []
    for i in range(n):
        item = {k: (_pick(c, i) if k == "t" else _q_alg(_pick(c, i), lay))
                for k, c in cols.items()}
        item.update({k: p[k] for k in opts if k in p})
        out.append(item)
    return out


def _scipy_batch(op, p, expected):
    """scipy's answer to a batch: the single op's scipy witness (scipy_check.scipy_body) item by
    item, each quaternion item given the expected item's sign (scipy keeps no particular sign;
    the single vectors compare it up to sign). None when scipy has no answer for some item."""
    import scipy_check
    single = op[:-len("_batch")]
    lay = p.get("layout", "wxyz")
    items = _single_inputs(op, p)
    if op == "mean_batch":
        got = scipy_check.scipy_body("mean", items[0], expected)
        if got is None:
            return None
        q = _qout(got["quaternion"], "wxyz")
        e = _qout(expected["quaternion"], "wxyz")
        if sum(a * b for a, b in zip(q, e)) < 0:
            got["quaternion"] = {k: -v for k, v in got["quaternion"].items()}
        return got
    field = "angles" if "angles" in expected else "quaternions"
    nums, equal = [], []
    for i, sp in enumerate(items):
        got = scipy_check.scipy_body(single, sp, {})
        if got is None:
            return None
        if field == "angles":
            nums.append(float(got["angle"]))
            equal.append(got.get("equal"))
            continue
        q = _qout(got["quaternion"], lay)
        e = expected["quaternions"][4 * i:4 * i + 4]
        if sum(a * b for a, b in zip(q, e)) < 0:
            q = [-c for c in q]
        nums += q
    body = {field: nums}
    if op == "approx_equal_batch":
        body["equal"] = equal
    return body


def _flat(qs, layout="wxyz"):
    out = []
    for q in qs:
        w, x, y, z = q["w"], q["x"], q["y"], q["z"]
        out += [w, x, y, z] if layout == "wxyz" else [x, y, z, w]
    return out


# ---- batches gathered from the single operation's vectors
# Every valid vector of the single op also appears as an item of several batches (seeded
# shuffles, batches of 1 to 16 items, both layouts), so each of its hard cases is tested at
# several positions. The truth is still computed per item from the exact input by the single
# evaluator (e_*_batch above). The batch rule is `abs` with the largest item tolerance, so items
# are only gathered with items whose own tolerance is within GATHER_TOL_RATIO of theirs: no item
# is checked more than that much more loosely than its single vector.
GATHER_TOL_RATIO = 8.0
GATHER_MIN = 40  # valid vectors per batch op, the issue's corpus rule
# single op: ({single key: batch field}, batch-wide options)
GATHER = {
    "inverse": ({"q": "quaternions"}, ()),
    "magnitude": ({"q": "quaternions"}, ("degrees",)),
    "relative": ({"a": "a", "b": "b"}, ()),
    "angular_distance": ({"a": "a", "b": "b"}, ("degrees",)),
    "approx_equal": ({"a": "a", "b": "b"}, ("atol", "degrees")),
    "power": ({"q": "quaternions", "t": "t"}, ()),
    "slerp": ({"q0": "q0", "q1": "q1", "t": "t"}, ("shortest",)),
}
FLAGS["Gathered"] = ("A batch of the single operation's vectors: its comment names them "
                     "({op}.json slugs), in item order. Each item's truth is that vector's.")


def _singles(op):
    """The single op's cases, each with its item tolerance (abs, or rel times the scale)."""
    import cases
    import expect
    import rules
    make = getattr(cases, "c_" + op, None) or globals()["c_" + op]
    out = []
    for c in make():
        if "error" in c:
            out.append((c, None))
            continue
        body, rule, tol, _ = expect.expect(op, c["input"])
        out.append((c, tol * (rules.rel_scale(body) if rule in ("rel", "rel_parts") else 1.0)))
    return out


def _item_fields(op, inp):
    """The batch-form fields of one single input, or None when it has no batch form."""
    fields, opts = GATHER[op]
    if not isinstance(inp, dict) or set(inp) - set(fields) - set(opts):
        return None
    out = {}
    for k, f in fields.items():
        v = inp.get(k)
        if f == "t":
            if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                return None
        elif not (isinstance(v, dict) and set(v) == set("wxyz")):
            return None
        out[f] = v
    return out


def _batch_input(op, items, opts, layout):
    fields, _ = GATHER[op]
    inp = {}
    for f in fields.values():
        col = [it[f] for it in items]
        inp[f] = col if f == "t" else _flat(col, layout)
    inp.update(opts)
    if layout != "wxyz":
        inp["layout"] = layout
    return inp


def _tol_buckets(items):
    """Items (sorted by tolerance) in runs whose tolerances are within GATHER_TOL_RATIO."""
    out = []
    for it in sorted(items, key=lambda it: it[1]):
        if out and it[1] <= out[-1][0][1] * GATHER_TOL_RATIO:
            out[-1].append(it)
        else:
            out.append([it])
    return out


def _gathered_case(op, slug, members, opts, layout, error=None, note=""):
    slugs = [c["slug"] for c in members]
    items = [_item_fields(op, c["input"]) for c in members]
    # the items' scipy hints stay: build_test keeps only those the batch's witness confirms
    flags = {f for c in members for f in c["flags"]} | {"Gathered"}
    if layout != "wxyz":
        flags.add("Layout")
    desc = ", ".join(f"{k} {v}" for k, v in opts.items())
    lay = f", layout {layout}" if layout != "wxyz" else ""
    comment = (f"{len(members)} item{'s' if len(members) > 1 else ''}"
               f"{' (' + desc + ')' if desc else ''}{lay}{note}: {op}.json {', '.join(slugs)}")
    return _case(slug, comment, _batch_input(op, items, opts, layout), sorted(flags), error)


def _gather_slug(rnd, chunk, opts, layout):
    tag = "".join(f"-{o}-{str(v).lower()}" for o, v in opts.items())
    return (f"gather-{rnd}-{chunk[0]['slug']}" + (f"-plus-{len(chunk) - 1}" if len(chunk) > 1
                                                   else "")
            + tag + ("-xyzw" if layout == "xyzw" else ""))


def _gathered(op):
    """The valid and invalid batch vectors gathered from the single op's vectors."""
    bop = op + "_batch"
    singles = _singles(op)
    valid = [(c, t) for c, t in singles if t is not None and _item_fields(op, c["input"])]
    groups = {}
    for c, t in valid:
        key = tuple((k, c["input"][k]) for k in GATHER[op][1] if k in c["input"])
        groups.setdefault(key, []).append((c, t))
    buckets = [(dict(key), b) for key, g in groups.items() for b in _tol_buckets(g)]
    out, seen = [], {}  # seen: slug -> the layouts it was gathered in
    rnd = 0
    while len(out) < GATHER_MIN or rnd < 2:
        for bi, (opts, bucket) in enumerate(buckets):
            if len(bucket) < 3 and rnd >= 2:
                continue  # two rounds are enough for a handful of items
            r = random.Random(f"versor/{bop}/gather/{rnd}/{bi}")
            members = [c for c, _ in bucket]
            r.shuffle(members)
            if len(bucket) < 3 and rnd == 1:
                # too few tolerance peers to move about: the second time, each item twice
                members = members + members[::-1]
            k = chunk_no = 0
            while k < len(members):
                n = len(members) if len(bucket) < 3 else min(r.randint(2, 16), len(members) - k)
                chunk = members[k:k + n]
                # the layouts in turn, starting with the other one each round
                layout = "xyzw" if (rnd + chunk_no) % 2 else "wxyz"
                chunk_no += 1
                out.append(_gathered_case(op, _gather_slug(rnd, chunk, opts, layout), chunk,
                                          opts, layout))
                for c in chunk:
                    seen.setdefault(c["slug"], set()).add(layout)
                k += n
        rnd += 1
    # whatever the shuffles left in one layout only, once more in the other
    for opts, bucket in buckets:
        for layout in ("wxyz", "xyzw"):
            left = [c for c, _ in bucket if layout not in seen[c["slug"]]]
            for k in range(0, len(left), 16):
                chunk = left[k:k + 16]
                out.append(_gathered_case(op, _gather_slug("layout", chunk, opts, layout), chunk,
                                          opts, layout))
    # one item alone, in each layout: the op's first vector and its first near-half-turn one
    plain = [c for c, _ in valid if not any(k in c["input"] for k in GATHER[op][1])]
    hard = [c for c in plain if {"NearHalfTurn", "HalfTurn"} & set(c["flags"])] or plain
    for c, layout in ((plain[0], "wxyz"), (hard[0], "xyzw")):
        out.append(_gathered_case(op, f"one-{c['slug']}" + ("-xyzw" if layout != "wxyz" else ""),
                                  [c], {}, layout))
    # each invalid single input with a batch form, between ordinary items: the same error
    ordinary = [c for c, _ in max(_tol_buckets([ct for ct in valid if ct[0] in plain]),
                                  key=len)]
    for j, (c, _) in enumerate(ct for ct in singles if ct[1] is None):
        if c["error"] == "malformed_request" or not _item_fields(op, c["input"]):
            continue
        opts = {k: c["input"][k] for k in GATHER[op][1] if k in c["input"]}
        r = random.Random(f"versor/{bop}/gather-invalid/{c['slug']}")
        members = r.sample(ordinary, min(len(ordinary), r.randint(1, 9)))
        pos = r.randint(0, len(members))
        members.insert(pos, c)
        layout = "xyzw" if j % 2 else "wxyz"
        out.append(_gathered_case(op, f"gather-invalid-{c['slug']}", members, opts, layout,
                                  error=c["error"], note=f", item {pos} invalid"))
    return out


def _batch_invalid(op, base, fields, rot):
    """Per-item errors, shapes and the generic malformed cases of a batch op."""
    import cases
    out = []
    for f in fields:
        inp = dict(base)
        inp[f] = base[f][:-1]
        out.append(_case(f"shape-{f}", f"{f} is not a whole number of items", inp,
                         ["ShapeMismatch"], "shape_mismatch"))
    f = fields[0]
    for slug, bad in (("nan", "NaN"), ("infinity", "Infinity"), ("minus-infinity", "-Infinity")):
        inp = dict(base)
        inp[f] = list(base[f])
        inp[f][5] = bad
        out.append(_case(f"nonfinite-{f}-{slug}", f"{f}[5] (item 1) is {bad}", inp, ["NonFinite"],
                         "invalid_quaternion" if rot else "non_finite_input"))
    if rot:
        for slug, z in (("zero", [0.0, 0.0, 0.0, 0.0]), ("subnormal", [5e-324, 0.0, 0.0, 0.0]),
                        ("minus-zero", [-0.0, 0.0, -0.0, 0.0])):
            inp = dict(base)
            inp[f] = list(base[f][:4]) + z + list(base[f][8:])
            out.append(_case(f"{f}-{slug}", f"item 1 of {f} is a {slug} quaternion", inp,
                             ["ZeroQuaternion"], "invalid_quaternion"))
    if len(fields) > 1:
        inp = dict(base)
        g = fields[1]
        inp[g] = list(base[g]) + list(base[g][:4]) * 2
        out.append(_case("counts-differ", f"{f} and {g} have different counts, neither 1", inp,
                         ["ShapeMismatch"], "shape_mismatch"))
    out.append(_case("layout-unknown", "layout \"zyxw\"", dict(base, layout="zyxw"),
                     ["Malformed"], "malformed_request"))
    out += cases.malformed(op, base)
    f = fields[0]
    # Last, so that the OpenAPI examples (the first vectors of each kind) stay as they were:
    # two more lengths that are not whole items (three numbers short, one too many), so that
    # each batch op has at least three vectors of shape_mismatch.
    for slug, numbers, text in (("less-3", base[f][:-3], "three numbers short"),
                                ("one-more", list(base[f]) + [0.5], "one number too many")):
        out.append(_case(f"shape-{f}-{slug}", f"{f} is {text} of whole items",
                         dict(base, **{f: numbers}), ["ShapeMismatch"], "shape_mismatch"))
    # A flat array sent as rows (numpy's (N, 4) as nested lists): the error names the array.
    rows = [list(base[f][i:i + 4]) for i in range(0, len(base[f]), 4)]
    out.append(_case(f"{f}-nested", f"{f} as rows [w, x, y, z], shape ({len(rows)}, 4), not "
                     f"{len(base[f])} flat numbers", dict(base, **{f: rows}), ["Malformed"],
                     "malformed_request"))
    return out


def _batch_qs(name, n):
    r = random.Random("versor/" + name)
    return [_rand_unit(r) for _ in range(n)]


def c_inverse_batch():
    qs = _batch_qs("inverse_batch", 5) + [_q(4, 0, 0, 0), _q(0, 2, -1, 0.5)]
    out = [_case("seven", "seven quaternions, two of them not unit", {"quaternions": _flat(qs)},
                 ["Random", "NonUnit"]),
           _case("xyzw", "layout xyzw in and out", {"quaternions": _flat(qs, "xyzw"),
                                                   "layout": "xyzw"}, ["Layout"]),
           _case("one", "one item", {"quaternions": _flat(qs[:1])}, []),
           _case("empty", "no items: an empty answer", {"quaternions": []}, [])]
    out += _batch_invalid("inverse_batch", {"quaternions": _flat(qs[:3])}, ["quaternions"], False)
    inp = {"quaternions": _flat(qs[:1]) + [0.0, 0.0, 0.0, 0.0]}
    out.append(_case("zero-item", "item 1 is zero: no inverse", inp, ["ZeroQuaternion"],
                     "invalid_quaternion"))
    return out + _gathered("inverse")


def c_relative_batch():
    a, b = _batch_qs("relative_batch/a", 6), _batch_qs("relative_batch/b", 6)
    out = [_case("six", "six pairs", {"a": _flat(a), "b": _flat(b)}, ["Random"]),
           _case("broadcast-a", "one a for six b", {"a": _flat(a[:1]), "b": _flat(b)},
                 ["Broadcast"]),
           _case("broadcast-b", "six a for one b", {"a": _flat(a), "b": _flat(b[:1])},
                 ["Broadcast"]),
           _case("xyzw", "layout xyzw", {"a": _flat(a, "xyzw"), "b": _flat(b, "xyzw"),
                                         "layout": "xyzw"}, ["Layout"]),
           _case("empty", "no items", {"a": [], "b": []}, [])]
    out += _batch_invalid("relative_batch", {"a": _flat(a[:3]), "b": _flat(b[:3])}, ["a", "b"],
                          True)
    return out + _gathered("relative")


def c_angular_distance_batch():
    a, b = _batch_qs("angular_distance_batch/a", 6), _batch_qs("angular_distance_batch/b", 6)
    a.append(a[0])
    b.append({k: -v for k, v in a[0].items()})
    out = [_case("seven", "seven pairs, the last q and -q", {"a": _flat(a), "b": _flat(b)},
                 ["Random", "Antipodal"]),
           _case("degrees", "in degrees", {"a": _flat(a), "b": _flat(b), "degrees": True},
                 ["Degrees"]),
           _case("broadcast", "one a for all b", {"a": _flat(a[:1]), "b": _flat(b)},
                 ["Broadcast"]),
           _case("xyzw", "layout xyzw", {"a": _flat(a, "xyzw"), "b": _flat(b, "xyzw"),
                                         "layout": "xyzw"}, ["Layout"]),
           _case("empty", "no items: an empty answer (the service allows N = 0)",
                 {"a": [], "b": []}, [])]
    out += _batch_invalid("angular_distance_batch", {"a": _flat(a[:3]), "b": _flat(b[:3])},
                          ["a", "b"], True)
    return out + _gathered("angular_distance")


def c_magnitude_batch():
    qs = _batch_qs("magnitude_batch", 6) + [_q(-0.8, 0.6, 0, 0), _q(1e150, 1e150, 0, 0)]
    out = [_case("eight", "eight rotations, one with w < 0 and one of norm 1e150",
                 {"quaternions": _flat(qs)}, ["Random", "LargeNorm"]),
           _case("degrees", "in degrees", {"quaternions": _flat(qs), "degrees": True},
                 ["Degrees"]),
           _case("xyzw", "layout xyzw", {"quaternions": _flat(qs, "xyzw"), "layout": "xyzw"},
                 ["Layout"]),
           _case("empty", "no items", {"quaternions": []}, [])]
    out += _batch_invalid("magnitude_batch", {"quaternions": _flat(qs[:3])}, ["quaternions"], True)
    return out + _gathered("magnitude")


def c_power_batch():
    qs = _batch_qs("power_batch", 6)
    ts = [0.5, -1.0, 2.0, 0.0, 3.25, -0.1]
    # ScipyShortArc: some random items have w < 0, where versor keeps the principal branch
    out = [_case("six", "six quaternions, six exponents", {"quaternions": _flat(qs), "t": ts},
                 ["Random", "PrincipalBranch", "ScipyShortArc"]),
           _case("one-t", "one exponent for all", {"quaternions": _flat(qs), "t": [0.5]},
                 ["Broadcast", "PrincipalBranch", "ScipyShortArc"]),
           _case("one-q", "one quaternion, six exponents", {"quaternions": _flat(qs[:1]),
                                                            "t": ts}, ["Broadcast"]),
           _case("non-unit", "a quaternion of norm 4", {"quaternions": [4.0, 0.0, 0.0, 0.0,
                                                                      0.0, 2.0, 0.0, 0.0],
                                                        "t": [0.5, 0.5]}, ["NonUnit"]),
           _case("xyzw", "layout xyzw", {"quaternions": _flat(qs, "xyzw"), "t": ts,
                                         "layout": "xyzw"}, ["Layout", "PrincipalBranch",
                                                             "ScipyShortArc"]),
           _case("empty", "no items: an empty answer", {"quaternions": [], "t": []}, [])]
    base = {"quaternions": _flat(qs[:3]), "t": ts[:3]}
    out += _batch_invalid("power_batch", base, ["quaternions", "t"], False)
    for slug, bad in (("nan", "NaN"), ("infinity", "Infinity"), ("minus-infinity", "-Infinity")):
        out.append(_case(f"nonfinite-t-{slug}", f"t[1] is {bad}",
                         dict(base, t=[0.5, bad, 1.0]), ["NonFinite"], "non_finite_input"))
    out.append(_case("zero-item", "item 2 is zero", dict(base, quaternions=_flat(qs[:2]) +
                                                        [0.0] * 4), ["ZeroQuaternion"],
                     "invalid_quaternion"))
    return [c for c in out if c["slug"] != "shape-t"] + _gathered("power")


def c_slerp_batch():
    a, b = _batch_qs("slerp_batch/a", 5), _batch_qs("slerp_batch/b", 5)
    ts = [0.0, 0.25, 0.5, 1.0, 1.5]
    out = [_case("five", "five pairs, a t each", {"q0": _flat(a), "q1": _flat(b), "t": ts},
                 ["Random", "Extrapolation"]),
           _case("one-arc", "one arc sampled at five t", {"q0": _flat(a[:1]), "q1": _flat(b[:1]),
                                                        "t": ts}, ["Broadcast"]),
           _case("one-t", "five pairs at one t", {"q0": _flat(a), "q1": _flat(b), "t": [0.3]},
                 ["Broadcast"]),
           _case("long-arc", "shortest: false", {"q0": _flat(a), "q1": _flat(b), "t": ts,
                                                 "shortest": False}, ["LongArc", "ScipyShortArc"]),
           _case("xyzw", "layout xyzw", {"q0": _flat(a, "xyzw"), "q1": _flat(b, "xyzw"), "t": ts,
                                         "layout": "xyzw"}, ["Layout"]),
           _case("same-ends", "q0 = q1 (no division by sin 0)",
                 {"q0": _flat(a[:1]), "q1": _flat(a[:1]), "t": [0.5, 2.0]}, ["NearlyEqual"]),
           _case("empty", "no items: an empty answer", {"q0": [], "q1": [], "t": []}, [])]
    base = {"q0": _flat(a[:3]), "q1": _flat(b[:3]), "t": ts[:3]}
    out += _batch_invalid("slerp_batch", base, ["q0", "q1"], True)
    for slug, bad in (("nan", "NaN"), ("infinity", "Infinity"), ("minus-infinity", "-Infinity")):
        out.append(_case(f"nonfinite-t-{slug}", f"t[2] is {bad}",
                         dict(base, t=[0.5, 1.0, bad]), ["NonFinite"], "non_finite_input"))
    out.append(_case("t-count", "two t for three pairs", dict(base, t=[0.5, 1.0]),
                     ["ShapeMismatch"], "shape_mismatch"))
    return out + _gathered("slerp")


def c_approx_equal_batch():
    a = _batch_qs("approx_equal_batch", 4)
    b = [a[0], {k: -v for k, v in a[1].items()}] + _batch_qs("approx_equal_batch/b", 2)
    out = [_case("four", "equal, negated, and two random pairs", {"a": _flat(a), "b": _flat(b)},
                 ["Random", "Antipodal"]),
           _case("atol", "atol 2 rad", {"a": _flat(a), "b": _flat(b), "atol": 2.0}, []),
           _case("degrees", "atol 90 degrees", {"a": _flat(a), "b": _flat(b), "atol": 90.0,
                                                 "degrees": True}, ["Degrees"]),
           _case("broadcast", "one a for all b", {"a": _flat(a[:1]), "b": _flat(b)},
                 ["Broadcast"]),
           _case("empty", "no items: empty answers", {"a": [], "b": []}, [])]
    base = {"a": _flat(a[:3]), "b": _flat(b[:3])}
    out += _batch_invalid("approx_equal_batch", base, ["a", "b"], True)
    for slug, atol in (("negative", -1.0), ("nan", "NaN"), ("infinity", "Infinity")):
        out.append(_case(f"atol-{slug}", f"atol {atol}", dict(base, atol=atol), ["BadTolerance"],
                         "malformed_request"))
    return out + _gathered("approx_equal")


def c_mean_batch():
    import cases
    r = random.Random("versor/mean_batch")
    center = cases.aa(cases.OBL, 0.7)
    qs = [center]
    for _ in range(9):
        qs.append(cases.aa([r.uniform(-1, 1) for _ in range(3)], r.uniform(0, 0.3)))
    signs = [q if k % 2 else {c: -v for c, v in q.items()} for k, q in enumerate(qs)]
    out = [_case("ten", "ten members near each other", {"quaternions": _flat(qs)}, ["Random"]),
           _case("signs", "the same with every other member negated",
                 {"quaternions": _flat(signs)}, ["SignFlip"]),
           _case("weighted", "uneven weights, one zero",
                 {"quaternions": _flat(qs), "weights": [1.0, 2, 0, 3, 1, 1, 5, 1, 0.5, 1]},
                 ["Weighted", "ZeroWeight"]),
           _case("xyzw", "layout xyzw", {"quaternions": _flat(qs, "xyzw"), "layout": "xyzw"},
                 ["Layout"]),
           _case("one", "one member: itself, canonical", {"quaternions": _flat(qs[:1])}, [])]
    base = {"quaternions": _flat(qs[:3])}
    out += _batch_invalid("mean_batch", base, ["quaternions"], True)
    out.append(_case("empty", "no members", {"quaternions": []}, ["ShapeMismatch"],
                     "shape_mismatch"))
    for slug, w, code in (("negative", [1.0, -1.0, 1.0], "invalid_weights"),
                          ("all-zero", [0.0, 0.0, 0.0], "invalid_weights"),
                          ("short", [1.0, 1.0], "shape_mismatch"),
                          ("nan", [1.0, "NaN", 1.0], "non_finite_input")):
        out.append(_case(f"weights-{slug}", f"weights {w}", dict(base, weights=w),
                         ["BadWeights"], code))
    return out + _gathered_mean()


# ---------------------------------------------------------------- identity
# N identity rotations as one flat array (scipy's Rotation.identity(num)). The truth needs no
# arithmetic: each item is exactly [1, 0, 0, 0] in wxyz order, [0, 0, 0, 1] in xyzw.
WIRE["identity"] = ()
IDENTITY_MAX = 10_000_000  # the service's default --max-items
# The default --max-response-bytes (64 MiB) over 32 bytes per rotation, less the 64-byte
# allowance the service adds: the most identities one answer may hold.
IDENTITY_RESPONSE_MAX = (64 * 1024 * 1024 - 64) // 32


def e_identity(p, flags):
    n = p.get("count", 1)
    if n > IDENTITY_MAX or n > IDENTITY_RESPONSE_MAX:
        raise Refused("batch_too_large", f"count {n}")
    one = [1.0, 0.0, 0.0, 0.0] if p.get("layout", "wxyz") == "wxyz" else [0.0, 0.0, 0.0, 1.0]
    # Second formula: the identity is the rotation of angle 0 about any axis.
    q = [mp.cos(0), mp.sin(0), 0, 0]
    assert [float(c) for c in q] == [1.0, 0.0, 0.0, 0.0]
    return {"quaternions": one * n}, "abs", 0.0


def c_identity():
    out = []
    # Around the powers of two, where a vectorised fill changes step.
    for n in (0, 1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 31, 32, 63, 64, 65, 255, 256, 1000):
        out.append(_case(f"count-{n}", f"{n} identity rotations", {"count": n}, ["Identity"]))
        out.append(_case(f"count-{n}-xyzw", f"{n} identity rotations, layout xyzw",
                         {"count": n, "layout": "xyzw"}, ["Identity", "Layout"]))
    out.append(_case("default", "count omitted: one identity", {}, ["Identity"]))
    out.append(_case("default-xyzw", "count omitted, layout xyzw", {"layout": "xyzw"},
                     ["Identity", "Layout"]))
    out.append(_case("explicit-wxyz", "layout wxyz given", {"count": 2, "layout": "wxyz"},
                     ["Identity", "Layout"]))
    for slug, n in (("above-items", IDENTITY_MAX + 1), ("above-response",
                                                        IDENTITY_RESPONSE_MAX + 1),
                    ("2-40", 2**40), ("u64-max", 2**64 - 1)):
        out.append(_case(f"count-{slug}", f"count {n}: above a limit (--max-items 10^7, or "
                         "--max-response-bytes 64 MiB at 32 bytes per rotation)", {"count": n},
                         ["BatchTooLarge"], "batch_too_large"))
    for slug, v in (("negative", -1), ("fraction", 2.5), ("2-64", 2**64), ("string", "3"),
                    ("bool", True), ("null", None), ("nan", "NaN")):
        out.append(_case(f"count-{slug}", f"count {v!r} is not an unsigned 64-bit integer",
                         {"count": v}, ["Malformed"], "malformed_request"))
    for slug, lay in (("zyxw", "zyxw"), ("upper", "WXYZ"), ("number", 1.0)):
        out.append(_case(f"layout-{slug}", f"layout {lay!r}", {"count": 1, "layout": lay},
                         ["Malformed"], "malformed_request"))
    out.append(_case("unknown-field", "unknown field 'num' (scipy's name)", {"num": 3},
                     ["Malformed"], "malformed_request"))
    out.append(_case("not-an-object", "the body is an array", [], ["Malformed"],
                     "malformed_request"))
    return out


# ---------------------------------------------------------------- align_vectors extensions
# scipy >= 1.11: a primary pair (scipy's infinite weight; versor's `primary` index) and
# `return_sensitivity`. The truth is written here from the definitions, at 50 digits:
# - primary k: R0 the shortest arc taking b^k to a^k, then the angle phi about n = a^k
#   maximising sum_i w_i a_i . R(n, phi) R0 b_i, which is
#   phi = atan2(sum w_i n . (c_i x a_i), sum w_i (c_i . a_i - (c_i . n)(a_i . n))), c_i = R0 b_i;
#   checked by R b^k = a^k and by the objective not growing at phi +- 1e-20.
# - sensitivity: scipy's mean(w) / zeta * (kappa I + B B^T), B = sum w_i a_i b_i^T, from the
#   singular values of B (mpmath's SVD) with the smallest negated when det B < 0.
WIRE["align_vectors"] = ()


def _mvec(v):
    return [mpf(c) for c in v]


def _vn(v):
    return mp.sqrt(sum(c * c for c in v))


def _arc(ah, bh):
    """The shortest-arc quaternion taking unit bh to unit ah (versor's axis when opposite)."""
    import mpq
    cr = _cross(bh, ah)
    cn = _vn(cr)
    d = _dot(ah, bh)
    if cn == 0:
        if d > 0:
            return (mpf(1), mpf(0), mpf(0), mpf(0)), True
        k = min(range(3), key=lambda i: (abs(ah[i]), i))
        e = [mpf(0)] * 3
        e[k] = mpf(1)
        ax = _cross(e, ah)
        return mpq.axis_angle_quat(ax, mp.pi), False
    return mpq.axis_angle_quat([c / cn for c in cr], mp.atan2(cn, d)), True


def _align_primary(p, flags):
    import expect
    import mpq
    A, B = [_mvec(v) for v in p["a"]], [_mvec(v) for v in p["b"]]
    n = len(A)
    if n == 0 or len(B) != n:
        raise Refused("shape_mismatch", "a, b")
    k = int(p["primary"])
    if k >= n:
        raise Refused("shape_mismatch", "primary out of range")
    if p.get("return_sensitivity"):
        raise Refused("malformed_request", "sensitivity with a primary pair")
    ws = [mpf(w) for w in p["weights"]] if p.get("weights") else [mpf(1)] * n
    if len(ws) != n:
        raise Refused("shape_mismatch", "weights")
    if any(w < 0 for w in ws):
        raise Refused("invalid_weights", "negative")
    na, nb = _vn(A[k]), _vn(B[k])
    if na == 0 or nb == 0:
        raise Refused("invalid_axis", "zero primary vector")
    ah, bh = [c / na for c in A[k]], [c / nb for c in B[k]]
    q0, unique = _arc(ah, bh)
    wmax = max(ws)
    wn = [w / wmax for w in ws] if wmax > 0 else ws
    if n > 1:
        s_sum = c_sum = size = mpf(0)
        for i in range(n):
            if i == k or wn[i] == 0:
                continue
            c = mpq.rotate(q0, B[i])
            s_sum += wn[i] * _dot(_cross(c, A[i]), ah)
            c_sum += wn[i] * (_dot(c, A[i]) - _dot(c, ah) * _dot(A[i], ah))
            size += wn[i] * _vn(c) * _vn(A[i])
        h = mp.sqrt(s_sum ** 2 + c_sum ** 2)
        unique = h > mpf(1e-12) * size
        if unique:
            assert h > mpf(1e-9) * size, "too near versor's degeneracy threshold"
        phi = mp.atan2(s_sum, c_sum) if unique else mpf(0)
        q = mpq.qmul(mpq.axis_angle_quat(ah, phi), q0)

        def objective(f):
            r = mpq.qmul(mpq.axis_angle_quat(ah, f), q0)
            return sum(w * _dot(a, mpq.rotate(r, b)) for i, (a, b, w) in
                       enumerate(zip(A, B, wn)) if i != k)
        if unique:
            o = objective(phi)
            assert o >= objective(phi + mpf(1e-20)) and o >= objective(phi - mpf(1e-20))
    else:
        q = q0
        h = size = mpf(1)
    q = mpq.canonical(q)
    assert mpq.maxdiff(mpq.rotate(q, bh), ah) < mpq.EPS_CHECK
    rs = sum(w * sum((x - y) ** 2 for x, y in zip(a, mpq.rotate(q, b)))
             for i, (a, b, w) in enumerate(zip(A, B, ws)) if i != k)
    rssd = mp.sqrt(rs)
    scale = mp.sqrt(sum(w * _vn(b) ** 2 for i, (b, w) in enumerate(zip(B, ws)) if i != k))
    # phi's error ~ eps * size / h (the fitted sums), R0's a few eps
    tol = 32 * U * (1 + (size / h if unique else 0)) * max(1, scale)
    flags.append("PrimaryPair")
    body = {"quaternion": expect.Qd(q), "rssd": f64(rssd)}
    if not unique:
        body["warnings"] = ["rotation_not_unique"]
        if n == 1:
            flags.append("NonUniqueAlignment")
            return body, "align_single", tol
        # not unique about the axis: phi = 0 by rule, compared exactly as stated
    return body, expect.canonical_rule(q, tol, flags), tol


def _sensitivity(p, base_body, base_tol):
    A, B = [_mvec(v) for v in p["a"]], [_mvec(v) for v in p["b"]]
    ws = [mpf(w) for w in p["weights"]] if "weights" in p else [mpf(1)] * len(A)
    Bm = mp.matrix(3, 3)
    for a, b, w in zip(A, B, ws):
        for i in range(3):
            for j in range(3):
                Bm[i, j] += w * a[i] * b[j]
    sv = mp.svd_r(Bm, compute_uv=False)
    s = sorted([sv[i] for i in range(3)], reverse=True)
    if mp.det(Bm) < 0:
        s[2] = -s[2]
    if not s[1] + s[2] > mpf(1e-12) * s[0]:
        raise Refused("overflow", "the sensitivity is unbounded (rotation not unique)")
    zeta = (s[0] + s[1]) * (s[1] + s[2]) * (s[2] + s[0])
    kappa = s[0] * s[1] + s[1] * s[2] + s[2] * s[0]
    mw = sum(ws) / len(ws)
    bbt = Bm * Bm.T
    S = [[mw / zeta * ((kappa if i == j else 0) + bbt[i, j]) for j in range(3)]
         for i in range(3)]
    # Second formula: the same matrix from B^T's SVD (the sensitivity of B B^T is symmetric).
    assert all(abs(S[i][j] - S[j][i]) <= mpf(10) ** -40 * (1 + abs(S[i][j]))
               for i in range(3) for j in range(3))
    for row in S:
        for x in row:
            mpq_check(x)
    smax = max(abs(x) for row in S for x in row)
    tol = max(base_tol, 64 * U * float(smax) * float(s[0] / (s[1] + s[2])))
    return [[f64(x) for x in row] for row in S], tol


def mpq_check(x):
    import mpq
    mpq.check_finite_f64(x)


def align_vectors_with_extensions(base):
    """expect's e_align_vectors, extended with `primary` and `return_sensitivity`."""
    def e_align_vectors(p, flags):
        if "primary" in p:
            return _align_primary(p, flags)
        if not p.get("return_sensitivity"):
            return base(p, flags)
        n = len(p["a"])
        if n == 0 or len(p["b"]) != n or n == 1:
            raise Refused("shape_mismatch", "a, b: two or more pairs for the sensitivity")
        ws = p.get("weights", [1.0] * n)
        if len(ws) != n:
            raise Refused("shape_mismatch", "weights")
        if any(w < 0 for w in ws) or all(w == 0 for w in ws):
            raise Refused("invalid_weights", "")
        _sensitivity(p, None, 0.0)  # refuses first where the rotation is not determined
        body, rule, tol = base(p, flags)
        S, tol = _sensitivity(p, body, tol)
        body["sensitivity"] = S
        flags.append("Sensitivity")
        return body, rule, tol
    return e_align_vectors


FLAGS["PrimaryPair"] = ("align_vectors with a primary pair (scipy's infinite weight): that "
                        "pair exact, the rest fitted about it.")
FLAGS["Sensitivity"] = "align_vectors with \"return_sensitivity\": true (scipy's matrix)."


def scipy_align(p, expected):
    """scipy's align_vectors with an infinite weight or return_sensitivity, versor's shape."""
    import numpy as np
    from scipy.spatial.transform import Rotation as R
    a = [[float(c) for c in v] for v in p["a"]]
    b = [[float(c) for c in v] for v in p["b"]]
    w = [float(x) for x in p["weights"]] if "weights" in p else [1.0] * len(a)
    if "primary" in p:
        w[int(p["primary"])] = np.inf
        r, rssd = R.align_vectors(a, b, weights=w)
        body = {"quaternion": _qd(r.as_quat()), "rssd": float(rssd)}
    else:
        r, rssd, sens = R.align_vectors(a, b, weights=w, return_sensitivity=True)
        body = {"quaternion": _qd(r.as_quat()), "rssd": float(rssd),
                "sensitivity": [[float(x) for x in row] for row in sens]}
    if "warnings" in expected:
        body["warnings"] = expected["warnings"]
    return body


def c_align_vectors_more():
    import cases
    aa, OBL = cases.aa, cases.OBL
    r = random.Random("versor/align_vectors/more")
    rot = aa([0.3, -0.2, 0.9], 1.1)
    import rules

    def rv(q, v):
        return rules.rotate([q["w"], q["x"], q["y"], q["z"]], v)

    def noisy(vs, e):
        return [[c + r.uniform(-e, e) for c in v] for v in vs]

    bs = [[r.uniform(-2, 2) for _ in range(3)] for _ in range(8)]
    exact = [rv(rot, v) for v in bs]
    noisy_a = noisy(exact, 0.05)
    out = []
    # ---- primary pair
    for k in (0, 3, 7):
        out.append(_case(f"primary-{k}-exact", f"eight exact pairs, primary {k}",
                         {"a": exact, "b": bs, "primary": k}, ["PrimaryPair"]))
        out.append(_case(f"primary-{k}-noisy", f"eight noisy pairs, primary {k}",
                         {"a": noisy_a, "b": bs, "primary": k}, ["PrimaryPair"]))
    out.append(_case("primary-weighted", "primary 2 with uneven weights (its own ignored)",
                     {"a": noisy_a, "b": bs, "primary": 2,
                      "weights": [1.0, 2.0, 1e9, 0.5, 3.0, 0.0, 1.0, 4.0]},
                     ["PrimaryPair", "Weighted", "ZeroWeight"]))
    out.append(_case("primary-weight-zero", "the primary's own weight 0 is ignored",
                     {"a": noisy_a[:4], "b": bs[:4], "primary": 1,
                      "weights": [1.0, 0.0, 2.0, 1.0]}, ["PrimaryPair", "ZeroWeight"]))
    out.append(_case("primary-two-pairs", "two pairs, primary 0: the second fixes the roll",
                     {"a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                      "b": [[0.0, 0.0, 2.0], [1.0, 1.0, 0.0]], "primary": 0}, ["PrimaryPair"]))
    out.append(_case("primary-index-1-of-2", "two pairs, primary 1",
                     {"a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                      "b": [[0.0, 0.0, 2.0], [1.0, 1.0, 0.0]], "primary": 1}, ["PrimaryPair"]))
    out.append(_case("primary-antiparallel", "the primary pair opposite: still one answer",
                     {"a": [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
                      "b": [[0.0, 0.0, -3.0], [0.0, 1.0, 0.5]], "primary": 0},
                     ["PrimaryPair", "Antipodal"]))
    out.append(_case("primary-near-antiparallel", "the primary pair 1e-6 from opposite",
                     {"a": [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
                      "b": [[1e-6, 0.0, -1.0], [0.0, 1.0, 0.5]], "primary": 0},
                     ["PrimaryPair", "NearHalfTurn"]))
    out.append(_case("primary-tiny-angle", "the primary pair 1e-9 apart",
                     {"a": [[1.0, 1e-9, 0.0], [0.0, 0.0, 1.0]],
                      "b": [[1.0, 0.0, 0.0], [0.0, 0.3, 1.0]], "primary": 0},
                     ["PrimaryPair", "SmallAngle"]))
    out.append(_case("primary-single", "one pair given as primary: the shortest arc, rssd 0",
                     {"a": [[0.0, 3.0, 0.0]], "b": [[1.0, 0.0, 0.0]], "primary": 0},
                     ["PrimaryPair", "SinglePair"]))
    out.append(_case("primary-single-oblique", "one oblique pair as primary",
                     {"a": [[1.0, 2.0, 3.0]], "b": [[-2.0, 0.5, 1.0]], "primary": 0},
                     ["PrimaryPair", "SinglePair"]))
    out.append(_case("primary-large-norm", "vectors of norm 1e200 and 1e-200",
                     {"a": [[c * 1e200 for c in v] for v in noisy_a[:4]],
                      "b": [[c * 1e-200 for c in v] for v in bs[:4]], "primary": 2},
                     ["PrimaryPair", "LargeNorm", "TinyNorm"]))
    out.append(_case("primary-others-along-axis", "every other pair along the primary axis: "
                     "the roll is not determined (0 by rule), warning rotation_not_unique",
                     {"a": [[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]],
                      "b": [[1.0, 0.0, 0.0], [3.0, 0.0, 0.0]], "primary": 0},
                     ["PrimaryPair"]))
    out.append(_case("primary-others-weight-zero", "the other weights all 0: roll 0, "
                     "warning rotation_not_unique", {"a": noisy_a[:3], "b": bs[:3],
                                                     "primary": 0, "weights": [1.0, 0.0, 0.0]},
                     ["PrimaryPair", "ZeroWeight"]))
    for i in range(6):
        n = 2 + r.randrange(6)
        q = cases.rand_unit(r)
        b = [[r.uniform(-1, 1) for _ in range(3)] for _ in range(n)]
        a = noisy([rv(q, v) for v in b], 0.1)
        out.append(_case(f"primary-random-{i}", f"{n} random noisy pairs",
                         {"a": a, "b": b, "primary": r.randrange(n)}, ["PrimaryPair", "Random"]))
    # ---- sensitivity
    out.append(_case("sensitivity-exact-8", "eight exact pairs",
                     {"a": exact, "b": bs, "return_sensitivity": True},
                     ["Sensitivity", "ScipyRssd"]))
    out.append(_case("sensitivity-noisy-8", "eight noisy pairs",
                     {"a": noisy_a, "b": bs, "return_sensitivity": True}, ["Sensitivity", "ScipyRssd"]))
    out.append(_case("sensitivity-weighted", "uneven weights",
                     {"a": noisy_a, "b": bs, "return_sensitivity": True,
                      "weights": [1.0, 2.0, 3.0, 0.5, 3.0, 0.0, 1.0, 4.0]},
                     ["Sensitivity", "ScipyRssd", "Weighted", "ZeroWeight"]))
    out.append(_case("sensitivity-triad", "an orthonormal triad rotated: 0.5 I",
                     {"a": [rv(rot, v) for v in ([1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0])],
                      "b": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                      "return_sensitivity": True}, ["Sensitivity", "ScipyRssd"]))
    out.append(_case("sensitivity-two-pairs", "two pairs (rank 2)",
                     {"a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                      "b": [[0.0, 0.0, 1.0], [1.0, 0.2, 0.0]], "return_sensitivity": True},
                     ["Sensitivity", "ScipyRssd"]))
    out.append(_case("sensitivity-false", "\"return_sensitivity\": false: no matrix",
                     {"a": noisy_a, "b": bs, "return_sensitivity": False}, []))
    out.append(_case("sensitivity-large-norm", "a of norm 1e100, b of 1e-100",
                     {"a": [[c * 1e100 for c in v] for v in noisy_a],
                      "b": [[c * 1e-100 for c in v] for v in bs], "return_sensitivity": True},
                     ["Sensitivity", "ScipyRssd", "LargeNorm", "TinyNorm"]))
    for i in range(5):
        n = 3 + r.randrange(6)
        q = cases.rand_unit(r)
        b = [[r.uniform(-1, 1) for _ in range(3)] for _ in range(n)]
        a = noisy([rv(q, v) for v in b], 0.1)
        out.append(_case(f"sensitivity-random-{i}", f"{n} random noisy pairs",
                         {"a": a, "b": b, "return_sensitivity": True},
                         ["Sensitivity", "ScipyRssd", "Random"]))
    # ---- invalid
    base = {"a": noisy_a[:3], "b": bs[:3]}
    for slug, k in (("3-of-3", 3), ("huge", 2**40), ("u64-max", 2**64 - 1)):
        out.append(_case(f"primary-out-of-range-{slug}", f"primary {k} for three pairs",
                         dict(base, primary=k), ["PrimaryPair", "ShapeMismatch"],
                         "shape_mismatch"))
    for slug, k in (("negative", -1), ("fraction", 0.5), ("string", "0"), ("null", None),
                    ("bool", True)):
        out.append(_case(f"primary-malformed-{slug}", f"primary {k!r} is not an index",
                         dict(base, primary=k), ["PrimaryPair", "Malformed"],
                         "malformed_request"))
    for slug, inp in (("a", {"a": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
                             "b": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]}),
                      ("b", {"a": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                             "b": [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]]}),
                      ("subnormal", {"a": [[5e-324, 0.0, 0.0]], "b": [[0.0, 0.0, 0.0]]})):
        out.append(_case(f"primary-zero-{slug}", "a zero primary vector has no direction",
                         dict(inp, primary=0), ["PrimaryPair", "InvalidAxis"], "invalid_axis"))
    out.append(_case("primary-negative-weight", "a negative weight with a primary",
                     dict(base, primary=0, weights=[1.0, -1.0, 1.0]),
                     ["PrimaryPair", "BadWeights"], "invalid_weights"))
    for slug, extra in (("primary", {"primary": 0}), ("primary-1", {"primary": 1}),
                        ("primary-single", {"primary": 0, "a": [[1.0, 0, 0]],
                                            "b": [[0, 1.0, 0]]})):
        out.append(_case(f"sensitivity-with-{slug}", "return_sensitivity with a primary pair "
                         "(scipy refuses too)", dict(base, return_sensitivity=True, **extra),
                         ["Sensitivity", "PrimaryPair", "Malformed"], "malformed_request"))
    for slug, a, b in (("x", [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]]),
                       ("same", [[1.0, 2.0, 3.0]], [[1.0, 2.0, 3.0]]),
                       ("opposite", [[0.0, 0.0, 1.0]], [[0.0, 0.0, -1.0]])):
        out.append(_case(f"sensitivity-single-{slug}", "return_sensitivity with a single pair "
                         "(scipy refuses too)", {"a": a, "b": b, "return_sensitivity": True},
                         ["Sensitivity", "SinglePair", "ShapeMismatch"], "shape_mismatch"))
    for slug, a, b in (("collinear", [[1.0, 0, 0], [2.0, 0, 0]], [[0, 1.0, 0], [0, 3.0, 0]]),
                       ("collinear-3", [[0, 0, 1.0], [0, 0, -1.0], [0, 0, 2.0]],
                        [[1.0, 1.0, 0], [-1.0, -1.0, 0], [2.0, 2.0, 0]]),
                       ("zero-weights-but-one", [[1.0, 0, 0], [0, 1.0, 0]],
                        [[0, 1.0, 0], [1.0, 0, 0]])):
        inp = {"a": a, "b": b, "return_sensitivity": True}
        if slug == "zero-weights-but-one":
            inp["weights"] = [1.0, 0.0]
        out.append(_case(f"sensitivity-unbounded-{slug}", "the pairs do not determine the "
                         "rotation: the sensitivity is unbounded", inp,
                         ["Sensitivity", "Overflow"], "overflow"))
    for slug, v in (("string", "yes"), ("number", 1.0), ("null", None)):
        out.append(_case(f"sensitivity-malformed-{slug}", f"return_sensitivity {v!r}",
                         dict(base, return_sensitivity=v), ["Sensitivity", "Malformed"],
                         "malformed_request"))
    return out


def c_align_vectors_with_extensions(base):
    """cases.c_align_vectors and the cases above."""
    def c_align_vectors():
        return base() + c_align_vectors_more()
    return c_align_vectors


def _gathered_mean():
    """Each valid and invalid mean vector (with a batch form) as one mean_batch vector: the
    members flat, the layouts in turn."""
    out = []
    for j, (c, _) in enumerate(_singles("mean")):
        inp = c["input"]
        if c.get("error") == "malformed_request" or set(inp) - {"quaternions", "weights"} or \
                not all(isinstance(q, dict) and set(q) == set("wxyz") for q in inp["quaternions"]):
            continue
        layout = "xyzw" if j % 2 else "wxyz"
        body = dict(inp, quaternions=_flat(inp["quaternions"], layout))
        if layout != "wxyz":
            body["layout"] = layout
        flags = set(c["flags"]) | {"Gathered"} | ({"Layout"} if j % 2 else set())
        n = len(inp["quaternions"])
        out.append(_case(f"gather-{c['slug']}" + ("-xyzw" if j % 2 else ""),
                         f"{n} member{'s' if n != 1 else ''}{', layout xyzw' if j % 2 else ''}: "
                         f"mean.json {c['slug']}", body, sorted(flags), c.get("error")))
    return out
