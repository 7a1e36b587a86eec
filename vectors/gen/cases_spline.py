"""spline: scipy's RotationSpline, a C2 cubic through key rotations (docs/api.md).

The truth is an mpmath implementation of the definition, at 50 digits, written from the
definition rather than from versor: on segment k the rotation is R_k exp(theta(t)), theta a cubic
rotation vector with theta(0) = 0, theta(dt_k) = r_k = log(R_k^-1 R_k+1) (shorter arc),
theta'(0) = w_k and theta'(dt_k) = A(r_k) w_k+1, where A(theta) = J_r(theta)^-1; the end rates are
w_0 = r_0/dt_0 and w_n-1 = r_n-2/dt_n-2 (as scipy); the inner rates make the body angular
acceleration J_r(theta) theta'' + N(theta, theta') continuous at every inner key. That condition
is solved here by fixed-point iteration on the quadratic term with the whole linear system
solved densely (mpmath's LU) at each step, until the rates move by less than 1e-40; the
continuity is then checked directly, as a second formula, by evaluating the acceleration on
both sides of every inner key. Small angles: the closed forms are evaluated at a working
precision raised by the digits their cancellation loses.

Hooked into the generator by `install` (generate.py) and into the wire table by WIRE (wire.py).
"""

import math

from mpmath import mp, mpf

# op: its rotation-quaternion fields (merged into wire.ROTATION_FIELDS; the wire names and kinds
# come from registry.json).
WIRE = {"spline": ("quaternions",)}

FLAGS = {
    "SplineOrder1": "spline with \"order\": 1: rotations and angular rates.",
    "SplineOrder2": "spline with \"order\": 2: rotations, angular rates and accelerations.",
    "BadOrder": "An order other than 0, 1, 2.",
}

F64_MAX = mpf(1.7976931348623157e308)


def install(cases, expect, flags):
    setattr(cases, "c_spline", c_spline)
    setattr(expect, "e_spline", e_spline)
    flags.update(FLAGS)


def _h():
    import cases
    import cases_motion
    import expect
    import mpq
    return cases, cases_motion, expect, mpq


# ---------------------------------------------------------------- exact math (mpmath)
def _norm(v):
    return mp.sqrt(sum(c * c for c in v))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _add(*vs):
    return [sum(c) for c in zip(*vs)]


def _sc(s, v):
    return [s * c for c in v]


def _coeffs(t):
    """(1-cos)/t^2, (t-sin)/t^3, (1-(t/2)cot(t/2))/t^2, (2(1-cos)-t sin)/t^4,
    (3 sin - t cos - 2t)/t^5: closed forms at a precision that covers their cancellation."""
    extra = 0 if t == 0 or t > 1 else int(-6 * mp.log10(t)) + 5
    if t == 0:
        return (mpf(1) / 2, mpf(1) / 6, mpf(1) / 12, mpf(1) / 12, mpf(-1) / 60)
    with mp.extradps(extra):
        t = +t
        s, c = mp.sin(t), mp.cos(t)
        return (+((1 - c) / t ** 2), +((t - s) / t ** 3), +((1 - (t / 2) / mp.tan(t / 2)) / t ** 2),
                +((2 * (1 - c) - t * s) / t ** 4), +((3 * s - t * c - 2 * t) / t ** 5))


def jr(th, v):
    k1, k2, _, _, _ = _coeffs(_norm(th))
    c = _cross(th, v)
    return _add(v, _sc(-k1, c), _sc(k2, _cross(th, c)))


def jr_inv(th, v):
    _, _, k, _, _ = _coeffs(_norm(th))
    c = _cross(th, v)
    return _add(v, _sc(mpf(1) / 2, c), _sc(k, _cross(th, c)))


def quadratic(th, d):
    _, k3, _, k1, k2 = _coeffs(_norm(th))
    cp = _cross(th, d)
    dp = _dot(th, d)
    return _add(_sc(dp * k1, cp), _sc(dp * k2, _cross(th, cp)), _sc(k3, _cross(d, cp)))


def key_rates(dt, r):
    """The rates at every key: the ends fixed, the inner ones by the fixed-point iteration."""
    n = len(r) + 1
    w = [_sc(1 / dt[0], r[0])] + [_sc(1 / dt[k - 1], r[k - 1]) for k in range(1, n - 1)]
    w.append(_sc(1 / dt[-1], r[-1]))
    if n == 2:
        return w, 0
    m = n - 2
    M = mp.matrix(3 * m, 3 * m)

    def put(i, j, f):
        for c in range(3):
            e = [mpf(0)] * 3
            e[c] = mpf(1)
            col = f(e)
            for rr in range(3):
                M[3 * i + rr, 3 * j + c] += col[rr]
    for j in range(m):
        k = j + 1
        put(j, j, lambda e: _sc(4 * (1 / dt[k - 1] + 1 / dt[k]), e))
        if j > 0:
            put(j, j - 1, lambda e: _sc(2 / dt[k - 1], jr(r[k - 1], e)))
        if j < m - 1:
            put(j, j + 1, lambda e: _sc(2 / dt[k], jr_inv(r[k], e)))
    scale = max(max(abs(c) for c in v) for v in w) or mpf(1)
    for it in range(1, 2000):
        b = mp.matrix(3 * m, 1)
        for j in range(m):
            k = j + 1
            rhs = _add(_sc(6 / dt[k - 1] ** 2, r[k - 1]), _sc(6 / dt[k] ** 2, r[k]),
                       _sc(-1, quadratic(r[k - 1], jr_inv(r[k - 1], w[k]))))
            if j == 0:
                rhs = _add(rhs, _sc(-2 / dt[0], jr(r[0], w[0])))
            if j == m - 1:
                rhs = _add(rhs, _sc(-2 / dt[k], jr_inv(r[k], w[n - 1])))
            for c in range(3):
                b[3 * j + c] = rhs[c]
        x = mp.lu_solve(M, b)
        moved = max(abs(x[3 * j + c] - w[j + 1][c]) for j in range(m) for c in range(3))
        for j in range(m):
            w[j + 1] = [x[3 * j + c] for c in range(3)]
        if moved < mpf(10) ** -40 * scale:
            return w, it
    raise AssertionError("the mpmath iteration did not converge")


class Spline:
    def __init__(self, times, units):
        _, cm, _, mpq = _h()
        self.times = times
        self.units = units
        self.dt = [mpf(b) - mpf(a) for a, b in zip(times, times[1:])]
        self.r = [cm.rotvec_of(mpq.qmul(mpq.qconj(a), b)) for a, b in zip(units, units[1:])]
        self.w, self.iterations = key_rates(self.dt, self.r)
        self.seg = []
        for k, h in enumerate(self.dt):
            a1 = _sc(h, self.w[k])
            end = _sc(h, jr_inv(self.r[k], self.w[k + 1]))
            a3 = _add(_sc(-2, self.r[k]), a1, end)
            a2 = _add(_sc(3, self.r[k]), _sc(-2, a1), _sc(-1, end))
            self.seg.append((a1, a2, a3, h))

    def local(self, k, u):
        a1, a2, a3, h = self.seg[k]
        th = [((c3 * u + c2) * u + c1) * u for c1, c2, c3 in zip(a1, a2, a3)]
        d = [((3 * c3 * u + 2 * c2) * u + c1) / h for c1, c2, c3 in zip(a1, a2, a3)]
        dd = [(6 * c3 * u + 2 * c2) / h ** 2 for c2, c3 in zip(a2, a3)]
        return th, d, dd

    def at(self, k, u, frame):
        _, cm, _, mpq = _h()
        th, d, dd = self.local(k, u)
        q = mpq.qmul(self.units[k], cm.exp_rotvec(th))
        w = jr(th, d)
        al = _add(jr(th, dd), quadratic(th, d))
        if frame == "world":
            w, al = mpq.rotate(q, w), mpq.rotate(q, al)
        return q, w, al


def e_spline(p, flags):
    c, cm, ex, mpq = _h()
    times = p["times"]
    units = cm.check_keys(p, mpq)
    order = p.get("order", 0)
    if order not in (0, 1, 2):
        raise mpq.Refused("malformed_request", f"order {order}")
    frame = cm.frame_of(p)
    extrapolate = p.get("extrapolate", False)
    dt = [mpf(b) - mpf(a) for a, b in zip(times, times[1:])]
    if any(h > F64_MAX for h in dt):
        raise mpq.Refused("overflow", "a time step beyond the f64 range")
    if len(times) > 2 and any(6 / h ** 2 > F64_MAX for h in dt):
        raise mpq.Refused("overflow", "the system's coefficients")
    s = Spline(times, units)
    for v in s.w:
        for x in v:
            mpq.check_finite_f64(x)
    # Second formula: the acceleration is continuous at each inner key, and the rotation and
    # rate match the keys' (both ends of each segment).
    for k in range(1, len(times) - 1):
        _, w_end, a_end = s.at(k - 1, mpf(1), "body")
        q0, w_start, a_start = s.at(k, mpf(0), "body")
        sc = 1 + max(abs(x) for x in a_start)
        assert max(abs(x - y) for x, y in zip(a_end, a_start)) < mpf(10) ** -35 * sc, "C2"
        assert max(abs(x - y) for x, y in zip(w_end, w_start)) < mpf(10) ** -35 * sc, "C1"
        assert mpq.qclose_up_to_sign(q0, units[k]) < mpf(10) ** -40
    for k in range(len(times) - 1):
        qe, _, _ = s.at(k, mpf(1), "body")
        assert mpq.qclose_up_to_sign(qe, units[k + 1]) < mpf(10) ** -35
    qs, ws, als, umax = [], [], [], 1.0
    for t in p["query_times"]:
        if not extrapolate and not times[0] <= t <= times[-1]:
            raise mpq.Refused("out_of_range", f"query time {t}")
        k = cm.segment(times, t)
        u = (mpf(t) - mpf(times[k])) / dt[k]
        umax = max(umax, abs(float(u)))
        q, w, al = s.at(k, u, frame)
        qs.append(q)
        ws.append(w)
        als.append(al)
    body = {"quaternions": [ex.Qd(q) for q in qs]}
    big = 1.0
    if order >= 1:
        for v in ws:
            for x in v:
                mpq.check_finite_f64(x)
        body["angular_rates"] = [ex.Vd(v) for v in ws]
        big = max([big] + [abs(float(x)) for v in ws for x in v])
        flags.append("SplineOrder1" if order == 1 else "SplineOrder2")
    if order >= 2:
        for v in als:
            for x in v:
                mpq.check_finite_f64(x)
        body["angular_accelerations"] = [ex.Vd(v) for v in als]
        big = max([big] + [abs(float(x)) for v in als for x in v])
    flags.append(cm.frame_flag(frame))
    # f64 error: rounding in the keys' logarithms and the system (a few ulps of the rates),
    # grown by the cubic in u beyond the keys; one absolute bound over the body.
    return body, "abs", 512 * ex.U * big * umax ** 3


# ---------------------------------------------------------------- scipy
def scipy_body(op, p, expected):
    """scipy's RotationSpline in versor's shape (its rates in the world frame: R(t) w)."""
    import numpy as np
    from scipy.spatial.transform import Rotation as R, RotationSpline
    times, qt = [float(t) for t in p["times"]], [float(t) for t in p["query_times"]]
    if not qt:
        return None
    keys = R.from_quat([[float(q[1]), float(q[2]), float(q[3]), float(q[0])]
                        for q in p["quaternions"]])
    sp = RotationSpline(times, keys)
    rot = sp(qt)
    got = np.atleast_2d(rot.as_quat())
    out = []
    for e, g in zip(expected["quaternions"], got):
        g = [float(g[3]), float(g[0]), float(g[1]), float(g[2])]
        if sum(a * b for a, b in zip([e["w"], e["x"], e["y"], e["z"]], g)) < 0:
            g = [-x for x in g]
        out.append({"w": g[0], "x": g[1], "y": g[2], "z": g[3]})
    body = {"quaternions": out}
    order = int(p.get("order", 0))
    world = p.get("frame", "body") == "world"
    for o, key in ((1, "angular_rates"), (2, "angular_accelerations")):
        if order >= o:
            v = np.atleast_2d(sp(qt, o))
            if world:
                v = rot.apply(v)
            body[key] = [[float(x) for x in row] for row in np.atleast_2d(v)]
    return body


# ---------------------------------------------------------------- cases
def c_spline():
    c, cm, _, _ = _h()
    PI = math.pi
    aa, Q, OBL = c.aa, c.Q, c.OBL
    z = lambda a: aa([0, 0, 1], a)  # noqa: E731
    r = c.rng("spline")
    out = []

    def add(slug, comment, times, keys, qt, fl=(), **opt):
        inp = {"times": times, "quaternions": keys, "query_times": qt}
        inp.update(opt)
        out.append(c.case(slug, comment, inp, list(fl) + ["ScipySpline"]))

    steady = [z(0.5 * k) for k in range(5)]
    add("steady-turn", "keys of a steady turn about z: the turn itself", [0.0, 1, 2, 3, 4],
        steady, [0.3, 1.5, 2.0, 3.7], order=2)
    add("steady-turn-world", "the same, world frame", [0.0, 1, 2, 3, 4], steady,
        [0.3, 1.5, 3.7], order=2, frame="world")
    add("two-keys", "two keys: the slerp at constant rate", [0.0, 2.0], [c.ID, aa(OBL, 1.2)],
        [0.0, 0.4, 1.0, 1.7, 2.0], order=2)
    b = aa([0.2, -0.5, 0.9], 0.8)
    k4 = [c.ID, aa(OBL, 0.7), cm._compose(aa(OBL, 0.7), aa([1, -1, 0], 0.9)),
          aa([0, 1, 1], -0.6)]
    for o in (0, 1, 2):
        for frame in ("body", "world"):
            add(f"four-keys-order-{o}-{frame}", f"four keys, order {o}, {frame} frame",
                [0.0, 1.0, 2.5, 3.0], k4, [0.1, 0.9, 1.0, 1.6, 2.5, 2.9, 3.0], order=o,
                frame=frame)
    add("on-keys", "every key time: the keys, and the key rates", [0.0, 1.0, 2.5, 3.0], k4,
        [0.0, 1.0, 2.5, 3.0], ["OnKey"], order=2)
    add("default-order", "order omitted: rotations only", [0.0, 1.0, 2.5, 3.0], k4, [0.5, 2.0])
    add("scipy-example", "scipy's docstring keys (Euler XYZ in degrees, times 0, 10, 20, 40)",
        [0.0, 10.0, 20.0, 40.0],
        [cm._compose(cm._compose(aa([1, 0, 0], math.radians(a)), aa([0, 1, 0], math.radians(bb))),
                     aa([0, 0, 1], math.radians(cc)))
         for a, bb, cc in ([-10, 20, 30], [0, 15, 40], [-30, 45, 30], [20, 45, 90])],
        [0.0, 5.0, 10.0, 17.5, 33.0, 40.0], order=2)
    for eps in (1e-3, 1e-6):
        keys = [c.ID, aa(OBL, PI - eps), cm._compose(aa(OBL, PI - eps), aa([1, -1, 0], PI - eps))]
        add(f"near-half-turn-{eps:g}", f"steps of pi - {eps:g}", [0.0, 1.0, 2.0], keys,
            [0.1, 0.5, 1.0, 1.5, 1.999], ["NearHalfTurnStep"], order=2)
    for eps in (1e-6, 1e-9, 1e-12):
        keys = [b, cm._compose(b, aa(OBL, eps)), cm._compose(b, aa([1, 0, 0], 2 * eps)),
                cm._compose(b, aa([0, 1, 0], eps))]
        add(f"tiny-steps-{eps:g}", f"keys {eps:g} rad apart (the series)", [0.0, 1.0, 2.0, 3.0],
            keys, [0.3, 1.0, 1.7, 2.2], ["TinyStep"], order=2)
    add("mixed-steps", "a tiny step between two large ones", [0.0, 1.0, 2.0, 3.0],
        [c.ID, z(1.0), cm._compose(z(1.0), aa(OBL, 1e-7)), aa(OBL, 2.0)], [0.5, 1.5, 2.5],
        ["TinyStep"], order=2)
    add("repeated-key", "two equal keys: rest between them, yet C2", [0.0, 1.0, 2.0, 3.0],
        [z(0.0), z(0.5), z(0.5), z(1.5)], [0.5, 1.5, 2.5], ["RepeatedKey"], order=2)
    add("repeated-key-negated", "q then -q: the same rotation", [0.0, 1.0, 2.0],
        [z(0.5), c.scale(z(0.5), -1.0), z(1.5)], [0.5, 1.0, 1.5], ["RepeatedKey", "Antipodal"],
        order=1)
    add("short-arc-keys", "a key given as -q: the shorter arc", [0.0, 1.0, 2.0],
        [z(0.2), c.scale(z(2.0), -1.0), z(2.5)], [0.25, 1.5], ["ShortArc"], order=1)
    add("all-equal", "every key the same rotation: no motion", [0.0, 1.0, 3.0],
        [b, b, b], [0.5, 2.0, 3.0], ["RepeatedKey"], order=2)
    add("uneven-times", "uneven, negative key times", [-3.5, -1.0, 0.25, 10.0],
        [z(0.0), aa(OBL, 1.0), aa([1, 0, 0], -2.0), aa([0, 1, 1], 0.3)],
        [-3.0, -1.0, 0.0, 5.0, 9.99], order=2)
    add("large-times", "key times near 1e9 s", [1e9, 1e9 + 1.0, 1e9 + 2.5],
        [z(0.0), z(1.0), aa(OBL, -2.0)], [1e9 + 0.5, 1e9 + 2.0], ["LargeDt"])
    add("tiny-times", "key times microseconds apart (rotations only)", [0.0, 1e-6, 3e-6],
        [z(0.0), z(1.0), aa(OBL, -2.0)], [5e-7, 2e-6], ["LargeDt"])
    add("slow-keys", "steps of 1000 s (small rates)", [0.0, 1e3, 3e3], k4[:3], [500.0, 2500.0],
        ["LargeDt"], order=2)
    for unit in (1e-153, 1e150):
        add(f"unit-of-time-{unit:g}".replace("+", ""), f"the four keys with every time x {unit:g}: the same "
            f"motion, rates / {unit:g} (order 1: one absolute tolerance over rotations "
            f"and rates)", [t * unit for t in (0.0, 1.0, 2.5, 3.0)], k4,
            [t * unit for t in (0.1, 1.0, 1.6, 2.9)], ["LargeDt"], order=1)
    add("non-unit-keys", "keys of norm 4, 1e-150 and 1e150", [0.0, 1.0, 2.0],
        [c.scale(z(0.0), 4.0), c.scale(aa(OBL, 1.0), 1e-150), c.scale(z(-2.0), 1e150)],
        [0.5, 1.5], ["NonUnit", "TinyNorm", "LargeNorm"], order=1)
    add("empty-query", "no query times", [0.0, 1.0, 2.0], k4[:3], [])
    add("extrapolate-before", "before the first key: the first cubic continued",
        [0.0, 1.0, 2.5, 3.0], k4, [-0.5, -1.0], ["Extrapolate"], extrapolate=True, order=2)
    add("extrapolate-after", "after the last key: the last cubic continued",
        [0.0, 1.0, 2.5, 3.0], k4, [3.2, 4.0], ["Extrapolate"], extrapolate=True, order=2)
    add("extrapolate-inside", "\"extrapolate\": true, queries inside", [0.0, 1.0, 2.5, 3.0],
        k4, [0.5, 2.0], ["Extrapolate"], extrapolate=True)
    for i in range(16):
        n = 3 + r.randrange(6)
        times = sorted(r.uniform(-10, 10) for _ in range(n))
        keys = [b]
        for _ in range(n - 1):
            keys.append(cm._compose(keys[-1], aa([r.uniform(-1, 1) for _ in range(3)],
                                                 r.uniform(0.1, 1.5))))
        qt = [r.uniform(times[0], times[-1]) for _ in range(1 + r.randrange(6))]
        add(f"random-{i}", f"{n} keys, random steps up to 1.5 rad, {len(qt)} queries", times,
            keys, qt, ["Random"], order=i % 3, frame=("body", "world")[i % 2])
    for i in range(4):
        n = 3 + r.randrange(4)
        times = [float(k) for k in range(n)]
        keys = [c.rand_unit(r) for _ in range(n)]
        add(f"random-keys-{i}", f"{n} random keys (large steps), unit times", times, keys,
            [r.uniform(0, n - 1) for _ in range(4)], ["Random"], order=2)

    # ---- invalid
    base = {"times": [0.0, 1.0, 2.5, 3.0], "quaternions": k4, "query_times": [0.5, 2.0]}
    out += c.malformed("spline", base)
    for slug, times in (("nan", [0.0, 1.0, 2.5, "NaN"]), ("infinity", [0.0, 1.0, 2.5, "Infinity"]),
                        ("infinity-neg", ["-Infinity", 1.0, 2.5, 3.0])):
        out.append(c.case(f"nonfinite-times-{slug}", f"times {times}", dict(base, times=times),
                          ["NonFinite"], "non_finite_input"))
    for slug, qt in (("nan", ["NaN"]), ("infinity", [0.5, "Infinity"]),
                     ("infinity-extrapolate", ["-Infinity"])):
        inp = dict(base, query_times=qt)
        if slug.endswith("extrapolate"):
            inp["extrapolate"] = True
        out.append(c.case(f"nonfinite-query_times-{slug}", f"query_times {qt}", inp,
                          ["NonFinite"], "non_finite_input"))
    for slug, q in (("zero", Q(0, 0, 0, 0)), ("subnormal", Q(5e-324, 0, 0, 0))):
        keys = list(k4)
        keys[1] = q
        out.append(c.case(f"key-{slug}", f"key 1 is a {slug} quaternion",
                          dict(base, quaternions=keys), ["ZeroQuaternion"], "invalid_quaternion"))
    keys = [dict(q) for q in k4]
    keys[2]["y"] = "NaN"
    out.append(c.case("key-nan", "key 2 has a NaN component", dict(base, quaternions=keys),
                      ["NonFinite"], "invalid_quaternion"))
    for slug, times in (("equal", [0.0, 1.0, 1.0, 3.0]), ("decreasing", [0.0, 2.0, 1.0, 3.0]),
                        ("reversed", [3.0, 2.5, 1.0, 0.0]), ("minus-zero-zero", [-0.0, 0.0, 1.0, 2.0])):
        out.append(c.case(f"times-{slug}", f"key times {times}: not strictly increasing",
                          dict(base, times=times, query_times=[]), ["NonIncreasing"],
                          "invalid_times"))
    for slug, qt in (("before", [-0.5]), ("after", [3.5]), ("just-after", [3.0000000000000004]),
                     ("one-of-many", [0.5, 1.0, 4.0])):
        out.append(c.case(f"out-of-range-{slug}", f"query {qt} outside [0, 3] without extrapolate",
                          dict(base, query_times=qt), ["OutOfRange"], "out_of_range"))
    for slug, inp in (("one-key", {"times": [0.0], "quaternions": [k4[0]], "query_times": [0.0]}),
                      ("no-keys", {"times": [], "quaternions": [], "query_times": []}),
                      ("more-times", dict(base, times=[0.0, 1.0, 2.5, 3.0, 4.0])),
                      ("fewer-times", dict(base, times=[0.0, 1.0, 2.5]))):
        out.append(c.case(f"shape-{slug}", "times and quaternions: as many, at least two", inp,
                          ["ShapeMismatch"], "shape_mismatch"))
    for slug, o in (("3", 3), ("255", 255), ("256", 256), ("negative", -1), ("fraction", 1.5),
                    ("string", "1")):
        out.append(c.case(f"order-{slug}", f"order {o!r}: 0, 1 or 2", dict(base, order=o),
                          ["BadOrder", "Malformed"], "malformed_request"))
    out += cm._bad_frames(base)
    for slug, times in (("subnormal-step", [0.0, 1e-310]), ("tiny-step-3", [0.0, 5e-324, 1.0]),
                        ("span", [-1.7e308, 1.7e308]), ("system", [0.0, 1e-160, 1.0])):
        out.append(c.case(f"overflow-{slug}", f"key times {times}: a rate, a step or the "
                          "system's coefficients beyond the f64 range",
                          {"times": times, "quaternions": [z(0.1 * (k + 1)) for k in
                                                           range(len(times))],
                           "query_times": []}, ["Overflow"], "overflow"))
    return out
