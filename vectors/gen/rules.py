"""Comparison rules of the versor corpus (vectors/README.md, "Rules", says the same in prose).

`check(test, got)` returns None when the response body `got` satisfies the test, else a string
saying why not. Pure Python, no third-party packages, except that the `davenport` rule builds
the two rotations it compares with mpmath (cases_more.rotation_of): a runner in another language
reimplements exactly this.
"""

import math

RULES = ("abs", "rel", "rotation", "euler", "axis_angle", "align_single", "haar_statistics",
         "rotation_items", "euler_items")
RULES = RULES + ("davenport", "rel_parts")
GIMBAL_THRESHOLD = 1e-7


class Mismatch(Exception):
    pass


def _num(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def numbers(body):
    """All numbers of a JSON value, in document order."""
    if isinstance(body, dict):
        return [n for k in body for n in numbers(body[k])]
    if isinstance(body, list):
        return [n for v in body for n in numbers(v)]
    return [body] if _num(body) else []


def same_structure(exp, got, path="$"):
    """Same keys, array lengths, strings and booleans; yields (path, expected, got) numbers."""
    if isinstance(exp, dict):
        if not isinstance(got, dict) or set(exp) != set(got):
            raise Mismatch(f"{path}: keys {sorted(got) if isinstance(got, dict) else got!r}, "
                           f"expected {sorted(exp)}")
        for k in exp:
            yield from same_structure(exp[k], got[k], f"{path}.{k}")
    elif isinstance(exp, list):
        if not isinstance(got, list) or len(got) != len(exp):
            raise Mismatch(f"{path}: expected a list of {len(exp)}, got {got!r}")
        for i, (e, g) in enumerate(zip(exp, got)):
            yield from same_structure(e, g, f"{path}[{i}]")
    elif _num(exp):
        if not _num(got) or not math.isfinite(got):
            raise Mismatch(f"{path}: expected a finite number, got {got!r}")
        yield path, exp, got
    else:  # string, bool, null
        if type(exp) is not type(got) or exp != got:
            raise Mismatch(f"{path}: expected {exp!r}, got {got!r}")


def cmp_abs(exp, got, tol, scale=1.0):
    for path, e, g in same_structure(exp, got):
        if not abs(g - e) <= tol * scale:
            raise Mismatch(f"{path}: got {g!r}, expected {e!r}, |diff| {abs(g - e):.3g} > "
                           f"{tol * scale:.3g}")


def rel_scale(exp):
    s = max((abs(n) for n in numbers(exp)), default=0.0)
    return s if s != 0 else 1.0


def quat_list(q):
    return [q["w"], q["x"], q["y"], q["z"]]


def up_to_sign(e, g):
    return min(max(abs(a - b) for a, b in zip(e, g)), max(abs(a + b) for a, b in zip(e, g)))


def cmp_quat_sign(exp_q, got_q, tol, path):
    list(same_structure(exp_q, got_q, path))  # structure
    d = up_to_sign(quat_list(exp_q), quat_list(got_q))
    if not d <= tol:
        raise Mismatch(f"{path}: got {got_q}, expected ±{exp_q}, diff {d:.3g} > {tol:.3g}")


def cmp_rest(exp, got, tol, skip):
    e = {k: v for k, v in exp.items() if k not in skip}
    g = {k: v for k, v in got.items() if k not in skip}
    cmp_abs(e, g, tol)


def _keys(exp, got):
    if not isinstance(got, dict) or set(exp) != set(got):
        raise Mismatch(f"$: keys {sorted(got) if isinstance(got, dict) else got!r}, "
                       f"expected {sorted(exp)}")


# ------------------------------------------------------------ the lint's tolerance check
# (used by lint.py and by the generator; a runner does not need it)
LINT_U = 2.0 ** -53
LINT_FACTOR = 8 * LINT_U  # 4 eps: the largest absolute tolerance per unit of the answer's size
TOL_MARK = "tolerance:"  # a vector whose comment contains it says why its tolerance is larger
ABSOLUTE_RULES = ("abs", "rotation", "rotation_items", "axis_angle")
# flat arrays of batch answers whose items are quaternions (groups of 4 numbers)
_QUAT_ARRAYS = ("quaternions",)


def _up2(x):
    """Round up to two significant digits (as the generator rounds every tolerance)."""
    if x <= 0:
        return 0.0
    if not 1e-300 < x < 1e300:
        return x * 1.1  # beyond the range where 10 ** e is a normal double
    e = math.floor(math.log10(x))
    m = math.ceil(x / 10 ** (e - 1) - 1e-9)
    return float(f"{m}e{e - 1}")


def _norm(xs):
    m = max((abs(c) for c in xs), default=0.0)
    return m * math.sqrt(sum((c / m) ** 2 for c in xs)) if m else 0.0


def _sizes(x, key, width):
    if isinstance(x, dict):
        if set(x) == set("wxyz") and all(_num(x[k]) for k in x):
            yield _norm([x[k] for k in "wxyz"])
            return
        for k, v in x.items():
            yield from _sizes(v, k, width)
    elif isinstance(x, list):
        if x and all(_num(v) for v in x):
            w = 4 if key in _QUAT_ARRAYS else width if key == "data" else (
                3 if len(x) == 3 else 1)
            for i in range(0, len(x), w):
                yield _norm(x[i:i + w])
        else:
            for v in x:
                yield from _sizes(v, key, width)
    elif _num(x):
        yield abs(x)


def answer_size(exp, inp):
    """The size an absolute tolerance is measured against: the largest |number| of `expected`,
    where a quaternion (an object w, x, y, z, or 4 numbers of a flat `quaternions` array, or of
    convert's `data` when `to` is quaternion) and a 3-vector (also a matrix row, and 3 numbers of
    convert's other `data`) count by their Euclidean norm; 1 when that is 0 (the `rel` rule's
    S). So a unit quaternion's size is 1, an angle's its value."""
    width = 4 if isinstance(inp, dict) and inp.get("to") == "quaternion" else 3
    return max(_sizes(exp, None, width), default=0.0) or 1.0


def lint_hit(rule, tol, exp, inp):
    """True when a vector's absolute tolerance exceeds 4 eps (8u) times its answer's size
    (rounded up to 2 digits, as every tolerance is). `rel` tolerances are relative already; in
    `axis_angle` the angle is relative and the unit axis has size 1."""
    if rule not in ABSOLUTE_RULES:
        return False
    size = 1.0 if rule == "axis_angle" else answer_size(exp, inp)
    return tol > _up2(LINT_FACTOR * size)


# ------------------------------------------------------------ f64 helpers for the runner
def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw]


def euler_to_quat(seq, angles, degrees):
    """f64: intrinsic 'XYZ' -> qX(a1) qY(a2) qZ(a3); extrinsic 'xyz' -> qz(a3) qy(a2) qx(a1)."""
    qs = []
    for ch, a in zip(seq, angles):
        if degrees:
            a = math.radians(a)
        q = [math.cos(a / 2), 0.0, 0.0, 0.0]
        q[1 + "xyz".index(ch.lower())] = math.sin(a / 2)
        qs.append(q)
    if seq.isupper():
        return qmul(qmul(qs[0], qs[1]), qs[2])
    return qmul(qmul(qs[2], qs[1]), qs[0])


def rotate(q, v):
    n = math.sqrt(sum(c * c for c in q))
    w, x, y, z = (c / n for c in q)
    return [(1 - 2 * (y * y + z * z)) * v[0] + 2 * (x * y - w * z) * v[1] + 2 * (x * z + w * y) * v[2],
            2 * (x * y + w * z) * v[0] + (1 - 2 * (x * x + z * z)) * v[1] + 2 * (y * z - w * x) * v[2],
            2 * (x * z - w * y) * v[0] + 2 * (y * z + w * x) * v[1] + (1 - 2 * (x * x + y * y)) * v[2]]


def unit(v):
    m = max(abs(c) for c in v)
    s = [c / m for c in v]
    n = math.sqrt(sum(c * c for c in s))
    return [c / n for c in s]


def euler_seq(inp):
    """The output sequence of a convert request: to_seq, else seq."""
    return inp.get("to_seq", inp.get("seq"))


def groups(xs, w):
    return [xs[i:i + w] for i in range(0, len(xs), w)]


def items_max_diff(rule, exp, got, inp):
    """The largest per-item difference under a batch rule (quaternions up to sign)."""
    if rule == "rotation_items":
        pairs = zip(groups(exp["data"], 4), groups(got["data"], 4))
    else:
        deg = bool(inp.get("degrees", False))
        seq = euler_seq(inp)
        pairs = ((euler_to_quat(seq, e, deg), euler_to_quat(seq, g, deg))
                 for e, g in zip(groups(exp["data"], 3), groups(got["data"], 3)))
    return max((up_to_sign(e, g) for e, g in pairs), default=0.0)


def check_euler_range(seq, angles, deg, tol, path):
    unit_ = 180 / math.pi if deg else 1.0
    pi = math.pi * unit_
    slack = tol * unit_
    a1, a2, a3 = angles
    proper = seq[0].lower() == seq[2].lower()
    lo, hi = (0.0, pi) if proper else (-pi / 2, pi / 2)
    for name, a, l, h in (("first", a1, -pi, pi), ("second", a2, lo, hi), ("third", a3, -pi, pi)):
        if not (l - slack <= a <= h + slack):
            raise Mismatch(f"{path}: {name} angle {a!r} outside [{l}, {h}]")


# ------------------------------------------------------------ the rules
def check(test, got):
    """None if `got` (a response body) passes `test` (a valid vector), else the reason."""
    try:
        _check(test, got)
        return None
    except Mismatch as e:
        return str(e)


def _check(test, got):
    rule, tol, exp, inp = test["rule"], test["tol"], test["expected"], test["input"]
    if rule == "abs":
        cmp_abs(exp, got, tol)
    elif rule == "rel":
        cmp_abs(exp, got, tol, rel_scale(exp))
    elif rule == "rel_parts":
        # as rel, with S taken separately for the scalar part w and the vector part x, y, z of
        # `quaternion` (each 1 when 0): a small vector part must keep its own digits
        _keys(exp, got)
        list(same_structure(exp, got))
        e, g = exp["quaternion"], got["quaternion"]
        sw = abs(e["w"]) or 1.0
        sv = max(abs(e[k]) for k in "xyz") or 1.0
        for k, s in (("w", sw), ("x", sv), ("y", sv), ("z", sv)):
            if not abs(g[k] - e[k]) <= tol * s:
                raise Mismatch(f"$.quaternion.{k}: got {g[k]!r}, expected {e[k]!r}, |diff| "
                               f"{abs(g[k] - e[k]):.3g} > {tol * s:.3g}")
        cmp_rest(exp, got, tol, {"quaternion"})
    elif rule == "rotation":
        _keys(exp, got)
        cmp_quat_sign(exp["quaternion"], got["quaternion"], tol, "$.quaternion")
        cmp_rest(exp, got, tol, {"quaternion"})
    elif rule == "euler":
        _keys(exp, got)
        list(same_structure(exp["angles"], got["angles"], "$.angles"))
        deg = bool(inp.get("degrees", False))
        seq = inp["seq"]
        ge = euler_to_quat(seq, exp["angles"], deg)
        gg = euler_to_quat(seq, got["angles"], deg)
        d = up_to_sign(ge, gg)
        if not d <= tol:
            raise Mismatch(f"$.angles: {got['angles']} is not the rotation of {exp['angles']} "
                           f"(quaternion diff {d:.3g} > {tol:.3g})")
        unit_ = 180 / math.pi if deg else 1.0
        pi = math.pi * unit_
        slack = tol * unit_
        a1, a2, a3 = got["angles"]
        proper = seq[0].lower() == seq[2].lower()
        lo, hi = (0.0, pi) if proper else (-pi / 2, pi / 2)
        for name, a, l, h in (("first", a1, -pi, pi), ("second", a2, lo, hi), ("third", a3, -pi, pi)):
            if not (l - slack <= a <= h + slack):
                raise Mismatch(f"$.angles: {name} angle {a!r} outside [{l}, {h}]")
        if "GimbalThreshold" not in test["flags"]:
            if got["gimbal_lock"] is not exp["gimbal_lock"]:
                raise Mismatch(f"$.gimbal_lock: got {got['gimbal_lock']!r}, expected "
                               f"{exp['gimbal_lock']!r}")
        elif not isinstance(got["gimbal_lock"], bool):
            raise Mismatch("$.gimbal_lock: not a boolean")
        cmp_rest(exp, got, tol, {"angles", "gimbal_lock"})
    elif rule == "axis_angle":
        _keys(exp, got)
        # the angle relative to its size (S = |angle|, or 1 when it is 0), the unit axis absolute
        cmp_abs(exp["angle"], got["angle"], tol, abs(exp["angle"]) or 1.0)
        list(same_structure(exp["axis"], got["axis"], "$.axis"))
        half_turn = 180.0 if inp.get("degrees", False) else math.pi
        ga = got["axis"]
        if abs(exp["angle"]) <= tol:
            n = math.sqrt(sum(c * c for c in ga))
            if not abs(n - 1) <= tol:
                raise Mismatch(f"$.axis: {ga} is not a unit vector")
        elif abs(exp["angle"] - half_turn) <= tol:
            d = up_to_sign(exp["axis"], ga)
            if not d <= tol:
                raise Mismatch(f"$.axis: got {ga}, expected ±{exp['axis']}, diff {d:.3g}")
        else:
            cmp_abs(exp["axis"], ga, tol)
        cmp_rest(exp, got, tol, {"axis", "angle"})
    elif rule == "align_single":
        _keys(exp, got)
        list(same_structure(exp["quaternion"], got["quaternion"], "$.quaternion"))
        q = quat_list(got["quaternion"])
        if not abs(math.sqrt(sum(c * c for c in q)) - 1) <= tol:
            raise Mismatch(f"$.quaternion: {q} is not unit")
        weights = inp.get("weights") or [1.0] * len(inp["a"])
        for i, (a, b, w) in enumerate(zip(inp["a"], inp["b"], weights)):
            if w == 0:
                continue
            rb = rotate(q, unit(b))
            ah = unit(a)
            d = max(abs(x - y) for x, y in zip(rb, ah))
            if not d <= tol:
                raise Mismatch(f"$.quaternion: R(q) b[{i}] = {rb} is not a[{i}]/|a| = {ah} "
                               f"(diff {d:.3g} > {tol:.3g})")
        cmp_rest(exp, got, tol, {"quaternion"})
    elif rule == "rotation_items":
        _keys(exp, got)
        list(same_structure(exp["data"], got["data"], "$.data"))
        for i, (e, g) in enumerate(zip(groups(exp["data"], 4), groups(got["data"], 4))):
            d = up_to_sign(e, g)
            if not d <= tol:
                raise Mismatch(f"$.data item {i}: got {g}, expected ±{e}, diff {d:.3g} > {tol:.3g}")
        cmp_rest(exp, got, tol, {"data"})
    elif rule == "euler_items":
        _keys(exp, got)
        list(same_structure(exp["data"], got["data"], "$.data"))
        deg = bool(inp.get("degrees", False))
        seq = euler_seq(inp)
        for i, (e, g) in enumerate(zip(groups(exp["data"], 3), groups(got["data"], 3))):
            d = up_to_sign(euler_to_quat(seq, e, deg), euler_to_quat(seq, g, deg))
            if not d <= tol:
                raise Mismatch(f"$.data item {i}: {g} is not the rotation of {e} "
                               f"(quaternion diff {d:.3g} > {tol:.3g})")
            check_euler_range(seq, g, deg, tol, f"$.data item {i}")
        if exp.get("gimbal_lock", []) != got.get("gimbal_lock", []):
            raise Mismatch(f"$.gimbal_lock: got {got.get('gimbal_lock')!r}, expected "
                           f"{exp.get('gimbal_lock')!r}")
        cmp_rest(exp, got, tol, {"data", "gimbal_lock"})
    elif rule == "haar_statistics":
        _keys({"quaternions": 0}, got)
        qs = got["quaternions"]
        if not isinstance(qs, list) or len(qs) != exp["count"]:
            raise Mismatch(f"$.quaternions: expected {exp['count']} quaternions")
        acc = [[0.0] * 4 for _ in range(4)]
        for i, qd in enumerate(qs):
            list(same_structure({"w": 0.0, "x": 0.0, "y": 0.0, "z": 0.0}, qd,
                                f"$.quaternions[{i}]"))
            q = quat_list(qd)
            n = math.sqrt(sum(c * c for c in q))
            if not abs(n - 1) <= exp["unit_tol"]:
                raise Mismatch(f"$.quaternions[{i}]: norm {n!r} is not 1 within {exp['unit_tol']}")
            for r in range(4):
                for c in range(4):
                    acc[r][c] += q[r] * q[c]
        for r in range(4):
            for c in range(4):
                m = acc[r][c] / len(qs)
                e = exp["mean_outer"][r][c]
                if not abs(m - e) <= tol:
                    raise Mismatch(f"mean of q q^T [{r}][{c}] = {m:.6g}, expected {e} ± {tol}")
    elif rule == "davenport":
        _keys(exp, got)
        list(same_structure(exp["angles"], got["angles"], "$.angles"))
        d = davenport_diff(inp, exp["angles"], got["angles"])
        if not d <= tol:
            raise Mismatch(f"$.angles: {got['angles']} is not the rotation of {exp['angles']} "
                           f"(quaternion diff {d:.3g} > {tol:.3g})")
        lim = math.pi * (180 / math.pi if inp.get("degrees", False) else 1.0)
        for i, a in enumerate(got["angles"]):
            if not abs(a) <= lim * (1 + tol):
                raise Mismatch(f"$.angles[{i}] = {a!r} is outside [-pi, pi]")
        if got["gimbal_lock"] is not exp["gimbal_lock"]:
            raise Mismatch(f"$.gimbal_lock: got {got['gimbal_lock']!r}, expected "
                           f"{exp['gimbal_lock']!r}")
        cmp_rest(exp, got, tol, {"angles", "gimbal_lock"})
    else:
        raise Mismatch(f"unknown rule {rule!r}")


def davenport_diff(inp, exp_angles, got_angles):
    """The quaternion difference (up to sign) of two sets of Davenport angles of a vector."""
    from cases_more import rotation_of
    return up_to_sign(rotation_of(inp, exp_angles), rotation_of(inp, got_angles))
