"""Rotations over time: angular_velocity, quaternion_derivative, integrate, interpolate.

The cases (inputs), their expected values (mpmath at 50 digits from the exact f64 inputs, each
checked by a second formula) and scipy's answer where scipy has the operation (interpolate:
scipy.spatial.transform.Slerp). Hooked into the generator by `install` (generate.py) and into
the wire table by `WIRE` (wire.py); cases.py, expect.py and mpq.py are imported lazily because
wire.py imports this module while it is itself being imported.

Frames (docs/conventions.md, "Rotations over time"): body, q' = q w / 2; world, q' = w q / 2.
"""

import bisect
import math

# op: its rotation-quaternion fields (merged into wire.ROTATION_FIELDS; the wire names and kinds,
# `frame` a string checked here as "body" or "world", come from registry.json).
WIRE = {"angular_velocity": ("q0", "q1"), "quaternion_derivative": ("q",), "integrate": ("q0",),
        "interpolate": ("quaternions",)}

FLAGS = {
    "BodyFrame": "Angular velocity in the body (rotating) frame: q' = q w / 2 (the default).",
    "WorldFrame": "Angular velocity in the world (fixed) frame: q' = w q / 2.",
    "ShortArc": "The second orientation is given with the opposite sign (q1 . q0 < 0): the "
                "shorter arc between the rotations is still the one taken.",
    "TinyStep": "A step of 1e-12 to 1e-6 rad between orientations or keys.",
    "NearHalfTurnStep": "A step within 1e-3 rad of pi between orientations or keys.",
    "LargeDt": "A time step of 1e3 or more (small rates), or 1e-6 or less (large rates).",
    "GyroWrap": "An integrated sequence whose total angle passes pi (and 2 pi): the "
                "quaternion keeps its path, no wrapping.",
    "BackwardStep": "Zero or negative time steps (integrate accepts any finite step).",
    "BroadcastDt": "integrate with one time step for every sample.",
    "OnKey": "Query times exactly on key times: the key itself (the last key may come back "
             "negated, as the end of the shorter arc).",
    "RepeatedKey": "Consecutive keys of the same rotation (equal, or q and -q).",
    "Extrapolate": "interpolate with \"extrapolate\": true and query times beyond the keys.",
    "NonIncreasing": "Key times not strictly increasing, or a time step <= 0.",
    "OutOfRange": "A query time outside the key times without \"extrapolate\".",
    "BadFrame": "A frame that is not \"body\" or \"world\".",
}


# ---------------------------------------------------------------- hooks
def install(cases, expect, flags):
    """Makes the generator see these operations: c_<op> in cases, e_<op> in expect, flags."""
    g = globals()
    for op in WIRE:
        setattr(cases, "c_" + op, g["c_" + op])
        setattr(expect, "e_" + op, g["e_" + op])
    flags.update(FLAGS)


def _h():
    """The generator's helpers (imported late: see the module docstring)."""
    import cases
    import expect
    import mpq
    return cases, expect, mpq


def frame_of(p):
    f = p.get("frame", "body")
    if f not in ("body", "world"):
        from mpq import Refused
        raise Refused("malformed_request", f"frame {f!r} is neither body nor world")
    return f


def frame_flag(f):
    return "WorldFrame" if f == "world" else "BodyFrame"


# ---------------------------------------------------------------- exact math (mpmath)
def rotvec_of(q):
    """The rotation vector of a unit quaternion along the shorter arc (angle in [0, pi])."""
    from mpmath import mp
    _, _, mpq = _h()
    q = mpq.canonical(q) if q[0] == 0 else (q if q[0] > 0 else mpq.qscale(q, -1))
    vn = mp.sqrt(q[1] ** 2 + q[2] ** 2 + q[3] ** 2)
    if vn == 0:
        return [q[1] * 0, q[2] * 0, q[3] * 0]
    th = 2 * mp.atan2(vn, q[0])
    return [th * c / vn for c in q[1:]]


def exp_rotvec(v):
    """exp([0, v/2]) as cos(t/2) + sin(t/2) v/|v|, t = |v|."""
    from mpmath import mp, mpf
    t = mp.sqrt(sum(c * c for c in v))
    if t == 0:
        return (mpf(1), mpf(0), mpf(0), mpf(0))
    s = mp.sin(t / 2) / t
    return (mp.cos(t / 2), v[0] * s, v[1] * s, v[2] * s)


def e_angular_velocity(p, flags):
    from mpmath import mpf
    _, ex, mpq = _h()
    f = frame_of(p)
    dt = mpf(p["dt"])
    if not dt > 0:
        raise mpq.Refused("invalid_times", "dt must be > 0")
    a, b = mpq.qunit(p["q0"]), mpq.qunit(p["q1"])
    # the relative rotation from the exact product, divided by the exact norms once: a zero
    # step (q1 a multiple of q0) stays exactly 0
    A, B = tuple(mpf(c) for c in p["q0"]), tuple(mpf(c) for c in p["q1"])
    r = mpq.qmul(mpq.qconj(A), B) if f == "body" else mpq.qmul(B, mpq.qconj(A))
    r = mpq.qscale(r, 1 / (mpq.qnorm(A) * mpq.qnorm(B)))
    rv = rotvec_of(r)
    w = [c / dt for c in rv]
    for c in w:
        mpq.check_finite_f64(c)
    # Second formula: stepping q0 by exp(w dt / 2) on the proper side gives q1 (up to sign).
    step = exp_rotvec([c * dt for c in w])
    back = mpq.qmul(a, step) if f == "body" else mpq.qmul(step, a)
    assert mpq.qclose_up_to_sign(back, b) < mpq.EPS_CHECK, p
    flags.append(frame_flag(f))
    # normwise relative (issue 28): the rate of a small step is small; rotvec_of(r) is
    # relatively accurate when r's vector part is, and dividing by the exact dt adds 0.5u
    return {"angular_velocity": ex.Vd(w)}, "rel", 8 * ex.U


def e_quaternion_derivative(p, flags):
    from mpmath import mpf
    _, ex, mpq = _h()
    f = frame_of(p)
    q = mpq.qunit(p["q"])
    w = (mpf(0),) + tuple(mpf(c) / 2 for c in p["angular_velocity"])
    d = mpq.qmul(q, w) if f == "body" else mpq.qmul(w, q)
    # Second formula: the same derivative from the other frame, w_world = R(q) w_body.
    if f == "body":
        ww = (mpf(0),) + tuple(mpq.rotate(q, w[1:]))
        d2 = mpq.qmul(ww, q)
    else:
        wb = (mpf(0),) + tuple(mpq.rotate(mpq.qconj(q), w[1:]))
        d2 = mpq.qmul(q, wb)
    assert mpq.maxdiff(d, d2) <= mpq.EPS_CHECK * (1 + max(abs(c) for c in w)), p
    flags.append(frame_flag(f))
    return ex.qbody(d), "rel", 16 * ex.U


def e_integrate(p, flags):
    from mpmath import mpf
    _, ex, mpq = _h()
    f = frame_of(p)
    ws, dts = p["angular_velocities"], p["dt"]
    if len(dts) != len(ws) and len(dts) != 1:
        raise mpq.Refused("shape_mismatch", "dt: N or 1")
    for k, w in enumerate(ws):
        h = mpf(dts[0] if len(dts) == 1 else dts[k])
        for c in w:
            mpq.check_finite_f64(mpf(c) * h)
    q = mpq.qunit(p["q0"])
    out, steps, total = [], [], 0.0
    for k, w in enumerate(ws):
        h = mpf(dts[0] if len(dts) == 1 else dts[k])
        v = [mpf(c) * h for c in w]
        s = exp_rotvec(v)
        # Second formula for the step: the quaternion exponential of [0, v/2].
        assert mpq.maxdiff(s, mpq.qexp((mpf(0),) + tuple(c / 2 for c in v))) < mpq.EPS_CHECK
        steps.append(s)
        total += float(sum(c * c for c in v) ** 0.5)
        q = mpq.qmul(q, s) if f == "body" else mpq.qmul(s, q)
        out.append(q)
    # Second formula for the product: the last orientation grouped the other way round.
    if steps:
        acc = steps[-1]
        for s in reversed(steps[:-1]):
            acc = mpq.qmul(s, acc) if f == "body" else mpq.qmul(acc, s)
        q0 = mpq.qunit(p["q0"])
        last = mpq.qmul(q0, acc) if f == "body" else mpq.qmul(acc, q0)
        assert mpq.maxdiff(last, out[-1]) < mpq.EPS_CHECK, p
    flags.append(frame_flag(f))
    tol = 16 * ex.U * (1 + len(ws) + total)
    return {"quaternions": [ex.Qd(q) for q in out]}, "abs", tol


def check_keys(p, mpq):
    times, keys = p["times"], p["quaternions"]
    units = [mpq.qunit(q) for q in keys]
    if len(times) != len(keys):
        raise mpq.Refused("shape_mismatch", "times and quaternions differ in length")
    if len(keys) < 2:
        raise mpq.Refused("shape_mismatch", "at least two keys")
    for a, b in zip(times, times[1:]):
        if not a < b:
            raise mpq.Refused("invalid_times", "times not strictly increasing")
    return units


def segment(times, t):
    """scipy's Slerp: searchsorted(times, t, 'right') - 1, clipped to the segments."""
    return min(max(bisect.bisect_right(times, t) - 1, 0), len(times) - 2)


def e_interpolate(p, flags):
    from mpmath import mpf
    _, ex, mpq = _h()
    times = p["times"]
    units = check_keys(p, mpq)
    extrapolate = p.get("extrapolate", False)
    out, umax = [], 1.0
    for t in p["query_times"]:
        if not extrapolate and not times[0] <= t <= times[-1]:
            raise mpq.Refused("out_of_range", f"query time {t}")
        i = segment(times, t)
        u = (mpf(t) - mpf(times[i])) / (mpf(times[i + 1]) - mpf(times[i]))
        umax = max(umax, abs(float(u)))
        out.append(mpq.slerp(units[i], units[i + 1], u, True))  # checked by a second formula
    return {"quaternions": [ex.Qd(q) for q in out]}, "abs", 64 * ex.U * umax


# ---------------------------------------------------------------- scipy
def scipy_body(op, p, expected):
    """scipy's answer in versor's shape, or None where scipy has no such operation."""
    if op != "interpolate":
        return None
    import numpy as np
    from scipy.spatial.transform import Rotation as R, Slerp
    times, qt = p["times"], p["query_times"]
    if not qt or not all(times[0] <= t <= times[-1] for t in qt):
        return None  # scipy refuses to extrapolate; versor's extension
    keys = R.from_quat([[q[1], q[2], q[3], q[0]] for q in p["quaternions"]])
    got = Slerp(times, keys)(qt).as_quat()
    out = []
    for e, g in zip(expected["quaternions"], np.atleast_2d(got)):
        g = [float(g[3]), float(g[0]), float(g[1]), float(g[2])]
        ev = [e["w"], e["x"], e["y"], e["z"]]
        # scipy keeps no particular sign: take the one nearer versor's, a rotation either way.
        if sum(a * b for a, b in zip(ev, g)) < 0:
            g = [-c for c in g]
        out.append({"w": g[0], "x": g[1], "y": g[2], "z": g[3]})
    return {"quaternions": out}


# ---------------------------------------------------------------- cases
def _pairs():
    """(slug, q0, q1, flags) for angular_velocity."""
    c, _, _ = _h()
    Q, aa, OBL, PI = c.Q, c.aa, c.OBL, math.pi
    base = aa([0.2, -0.5, 0.9], 0.8)
    out = [
        ("identity", c.ID, c.ID, ["Identity"]),
        ("x90", c.ID, c.X90, []),
        ("oblique-1", base, aa(OBL, 1.0), []),
        ("half-turn-i", c.ID, Q(0, 1, 0, 0), ["HalfTurn"]),
        ("half-turn-i-to-j", Q(0, 1, 0, 0), Q(0, 0, 1, 0), ["HalfTurn", "Basis"]),
        ("near-half-turn-1e-3", c.ID, aa(OBL, PI - 1e-3), ["NearHalfTurnStep"]),
        ("near-half-turn-1e-6", base, _compose(base, aa(OBL, PI - 1e-6)), ["NearHalfTurnStep"]),
        ("near-half-turn-1e-9", c.ID, aa([0, 0, 1], PI - 1e-9), ["NearHalfTurnStep"]),
        ("tiny-1e-6", base, _compose(base, aa(OBL, 1e-6)), ["TinyStep"]),
        ("tiny-1e-9", base, _compose(base, aa(OBL, 1e-9)), ["TinyStep"]),
        ("tiny-1e-12", c.ID, aa(OBL, 1e-12), ["TinyStep"]),
        ("short-arc-sign", base, c.scale(_compose(base, aa(OBL, 0.4)), -1.0), ["ShortArc"]),
        ("short-arc-2", c.ID, c.scale(aa([1, 0, 0], 3.0), -1.0), ["ShortArc"]),
        ("long-way-given", c.ID, aa([0, 1, 0], 4.0), []),  # 4 rad one way is 2.28 the other
        ("non-unit", c.scale(base, 4.0), c.scale(aa(OBL, 1.0), 1e-150), ["NonUnit", "TinyNorm"]),
        ("large-norm", c.scale(base, 1e150), aa(OBL, 1.0), ["LargeNorm"]),
    ]
    r = c.rng("angular_velocity")
    for i in range(6):
        out.append((f"random-{i}", c.rand_unit(r), c.rand_unit(r), ["Random"]))
    return out


def _compose(a, b):
    """f64 Hamilton product of two case quaternions (inputs only; the truth is mpmath's)."""
    import rules
    c, _, _ = _h()
    return c.Q(*rules.qmul(c.T(a), c.T(b)))


def c_angular_velocity():
    c, _, _ = _h()
    out = []
    for slug, q0, q1, fl in _pairs():
        for frame in ("body", "world"):
            out.append(c.case(f"{slug}-{frame}", f"angular velocity from {slug}, {frame} frame, "
                              "dt 0.5", {"q0": q0, "q1": q1, "dt": 0.5, "frame": frame}, fl))
    q0, q1 = c.aa([0.2, -0.5, 0.9], 0.8), c.aa(c.OBL, 1.0)
    for dt, slug in ((1e-9, "1e-9"), (1e-6, "1e-6"), (1e3, "1e3"), (1e12, "1e12"), (3.0, "3")):
        out.append(c.case(f"dt-{slug}", f"a step over dt = {dt!r}", {"q0": q0, "q1": q1, "dt": dt},
                          ["LargeDt"] if slug != "3" else []))
    out.append(c.case("default-frame", "frame omitted: body", {"q0": q0, "q1": q1, "dt": 1.0}))
    base = {"q0": q0, "q1": q1, "dt": 0.5}
    out += c.malformed("angular_velocity", base)
    out += c.nonfinite("angular_velocity", base)
    out += c.zero_rotation("angular_velocity", base, ["q0", "q1"])
    out += _bad_frames(base)
    for dt, slug in ((0.0, "zero"), (-0.0, "minus-zero"), (-0.5, "negative"),
                     (-5e-324, "negative-subnormal")):
        out.append(c.case(f"dt-{slug}", f"dt = {dt!r}: a step must be positive",
                          dict(base, dt=dt), ["NonIncreasing"], "invalid_times"))
    for dt in (1e-310, 5e-324, 1e-320):
        out.append(c.case(f"overflow-dt-{dt:g}", f"1 rad over dt = {dt!r} is beyond the f64 range",
                          dict(base, dt=dt), ["Overflow"], "overflow"))
    return out


def _bad_frames(base):
    c, _, _ = _h()
    out = []
    for slug, f in (("inertial", "inertial"), ("capital", "Body"), ("empty", "")):
        out.append(c.case(f"frame-{slug}", f"frame {f!r} is neither body nor world",
                          dict(base, frame=f), ["BadFrame", "Malformed"], "malformed_request"))
    out.append(c.case("frame-number", "frame is a number", dict(base, frame=1.0),
                      ["BadFrame", "Malformed"], "malformed_request"))
    return out


def c_quaternion_derivative():
    c, _, _ = _h()
    out = []
    rates = [("x", [1.0, 0.0, 0.0]), ("oblique", [0.3, -1.1, 0.4]),
             ("fast", [250.0, -40.0, 12.5]), ("zero", [0.0, 0.0, 0.0])]
    pool = c.unary_pool("quaternion_derivative", n_random=6)
    for i, (slug, q, fl) in enumerate(pool):
        for frame in ("body", "world"):
            rs, w = rates[i % len(rates)]
            out.append(c.case(f"{slug}-{rs}-{frame}", f"q' of {slug} turning at {w} ({frame})",
                              {"q": q, "angular_velocity": w, "frame": frame}, fl))
    out.append(c.case("huge-rate", "|w| near the f64 limit: q' = q w / 2 stays finite",
                      {"q": c.aa(c.OBL, 0.7), "angular_velocity": [1.7e308, -1.7e308, 1.7e308]},
                      ["LargeNorm"]))
    out.append(c.case("tiny-rate", "a rate of 1e-300 rad/s",
                      {"q": c.aa(c.OBL, 0.7), "angular_velocity": [1e-300, 0.0, -3e-301]},
                      ["TinyNorm"]))
    base = {"q": c.aa(c.OBL, 0.7), "angular_velocity": [0.3, -1.1, 0.4]}
    out += c.malformed("quaternion_derivative", base)
    out += c.nonfinite("quaternion_derivative", base)
    out += c.zero_rotation("quaternion_derivative", base, ["q"])
    out += _bad_frames(base)
    return out


def c_integrate():
    c, _, _ = _h()
    PI = math.pi
    out = []
    q0 = c.aa([0.2, -0.5, 0.9], 0.8)
    r = c.rng("integrate")
    gyro = [[r.uniform(-2, 2) for _ in range(3)] for _ in range(40)]
    seqs = [
        ("one-step", c.ID, [[0.0, 0.0, 1.0]], [0.5], []),
        ("quarter-turn-x", c.ID, [[PI / 2, 0.0, 0.0]] * 10, [0.1], ["BroadcastDt"]),
        ("constant-oblique", q0, [[0.3, -0.2, 0.9]] * 25, [0.04], ["BroadcastDt"]),
        ("gyro-random", q0, gyro, [0.01 * (1 + (k % 5)) for k in range(40)], ["Random"]),
        ("gyro-wrap", c.ID, [[0.0, 0.0, 5.0]] * 30, [0.1], ["GyroWrap", "BroadcastDt"]),
        ("gyro-wrap-oblique", q0, [[2.0, 1.0, -3.0]] * 20, [0.2], ["GyroWrap", "BroadcastDt"]),
        ("one-big-step", q0, [[1.0, 2.0, 2.0]], [3.0], ["GyroWrap"]),
        ("half-turn-step", c.ID, [[PI, 0.0, 0.0]], [1.0], ["HalfTurn"]),
        ("tiny-steps", q0, [[1e-9, 2e-9, -1e-9]] * 5, [1e-3], ["TinyStep", "BroadcastDt"]),
        ("large-dt", q0, [[1e-6, 0.0, 2e-6]] * 3, [1e5], ["LargeDt", "BroadcastDt"]),
        ("small-dt-fast", q0, [[1e6, -2e6, 5e5]] * 3, [1e-7], ["LargeDt", "BroadcastDt"]),
        ("zero-and-negative-dt", q0, [[0.5, 0.5, 0.0]] * 4, [0.1, 0.0, -0.1, -0.2],
         ["BackwardStep"]),
        ("zero-rate", q0, [[0.0, 0.0, 0.0]] * 3, [1.0], ["BroadcastDt"]),
        ("non-unit-start", c.scale(q0, 4.0), gyro[:8], [0.05], ["NonUnit", "BroadcastDt"]),
        ("tiny-norm-start", c.scale(q0, 1e-150), gyro[:5], [0.05], ["TinyNorm", "BroadcastDt"]),
        ("negative-w-start", c.Q(-0.8, 0.36, -0.48, 0.0), gyro[8:14], [0.1], ["BroadcastDt"]),
        ("empty", q0, [], [], []),
        ("empty-one-dt", q0, [], [1.0], []),
    ]
    for slug, q, ws, dts, fl in seqs:
        for frame in ("body", "world"):
            out.append(c.case(f"{slug}-{frame}", f"integrate {slug} ({len(ws)} steps, {frame})",
                              {"q0": q, "angular_velocities": ws, "dt": dts, "frame": frame}, fl))
    out.append(c.case("default-frame", "frame omitted: body",
                      {"q0": q0, "angular_velocities": gyro[:3], "dt": [0.1]}))
    for i in range(4):
        n = 1 + r.randrange(12)
        ws = [[r.uniform(-5, 5) for _ in range(3)] for _ in range(n)]
        out.append(c.case(f"random-{i}", f"{n} random samples", {
            "q0": c.rand_unit(r), "angular_velocities": ws,
            "dt": [r.uniform(0.001, 0.3) for _ in range(n)]}, ["Random"]))
    base = {"q0": q0, "angular_velocities": gyro[:3], "dt": [0.1]}
    out += c.malformed("integrate", base)
    out += c.nonfinite("integrate", base)
    out += c.zero_rotation("integrate", base, ["q0"])
    out += _bad_frames(base)
    for i, s in enumerate(["NaN", "Infinity", "-Infinity"]):
        dts = [0.1, 0.1, 0.1]
        dts[i] = s
        out.append(c.case(f"nonfinite-dt-{i}", f"dt[{i}] is {s}", dict(base, dt=dts),
                          ["NonFinite"], "non_finite_input"))
    for slug, dts in (("two-for-three", [0.1, 0.1]), ("none-for-three", []),
                      ("four-for-three", [0.1] * 4)):
        out.append(c.case(f"dt-{slug}", "dt must have one step per sample or one for all",
                          dict(base, dt=dts), ["ShapeMismatch"], "shape_mismatch"))
    for slug, w, dt in (("1e200-by-1e200", [1e200, 0.0, 0.0], 1e200),
                        ("1e300-by-1e10", [0.0, -1e300, 0.0], 1e10),
                        ("max-by-2", [0.0, 0.0, 1.7e308], 2.0)):
        out.append(c.case(f"overflow-{slug}", "the step's angle w dt is beyond the f64 range",
                          dict(base, angular_velocities=[w], dt=[dt]), ["Overflow"], "overflow"))
    return out


def c_interpolate():
    c, _, _ = _h()
    PI = math.pi
    aa, Q, OBL = c.aa, c.Q, c.OBL
    z = lambda a: aa([0, 0, 1], a)  # noqa: E731
    r = c.rng("interpolate")
    out = []

    def add(slug, comment, times, keys, qt, fl=(), extrapolate=None):
        inp = {"times": times, "quaternions": keys, "query_times": qt}
        if extrapolate is not None:
            inp["extrapolate"] = extrapolate
        out.append(c.case(slug, comment, inp, list(fl)))

    k3 = [z(0.0), z(1.0), z(-2.0)]
    add("two-keys-mid", "halfway between two keys", [0.0, 1.0], k3[:2], [0.5])
    add("two-keys-many", "eleven queries across one segment", [0.0, 2.0], [c.ID, aa(OBL, 2.5)],
        [0.2 * i for i in range(11)])
    add("three-keys", "queries in both segments", [0.0, 1.0, 3.0], k3, [0.25, 0.75, 1.5, 2.9])
    add("on-keys", "every key time", [0.0, 1.0, 3.0], k3, [0.0, 1.0, 3.0], ["OnKey"])
    add("on-keys-unordered", "key times in any order, and repeated", [0.0, 1.0, 3.0], k3,
        [3.0, 0.0, 1.0, 1.0], ["OnKey"])
    add("empty-query", "no query times", [0.0, 1.0], k3[:2], [])
    for eps, fl in ((1e-3, "NearHalfTurnStep"), (1e-6, "NearHalfTurnStep"),
                    (1e-9, "NearHalfTurnStep")):
        keys = [c.ID, aa(OBL, PI - eps), _compose(aa(OBL, PI - eps), aa([1, -1, 0], PI - eps))]
        add(f"near-half-turn-{eps:g}", f"steps of pi - {eps:g}", [0.0, 1.0, 2.0], keys,
            [0.1, 0.5, 0.9, 1.3, 1.999], [fl])
    add("half-turn-basis", "steps of exactly pi between basis quaternions (dot 0)",
        [0.0, 1.0, 2.0], [c.ID, Q(0, 1, 0, 0), Q(0, 0, 1, 0)], [0.25, 0.5, 1.5, 2.0],
        ["HalfTurn", "Basis", "ScipyHalfTurnAxis"])
    for eps in (1e-6, 1e-9, 1e-12):
        b = aa([0.2, -0.5, 0.9], 0.8)
        keys = [b, _compose(b, aa(OBL, eps)), _compose(b, aa(OBL, 2 * eps))]
        add(f"tiny-step-{eps:g}", f"keys {eps:g} rad apart", [0.0, 1.0, 2.0], keys,
            [0.3, 1.0, 1.7], ["TinyStep"])
    add("repeated-key", "two equal keys: constant between them", [0.0, 1.0, 2.0],
        [z(0.5), z(0.5), z(1.5)], [0.5, 1.5], ["RepeatedKey"])
    add("repeated-key-negated", "q then -q: the same rotation, no motion between them",
        [0.0, 1.0, 2.0], [z(0.5), c.scale(z(0.5), -1.0), z(1.5)], [0.5, 1.0, 1.5],
        ["RepeatedKey", "Antipodal"])
    add("short-arc-keys", "the second key given as -q: the shorter arc is taken",
        [0.0, 1.0], [z(0.2), c.scale(z(2.0), -1.0)], [0.25, 0.5, 1.0], ["ShortArc"])
    add("uneven-times", "uneven, negative key times", [-3.5, -1.0, 0.25, 10.0],
        [z(0.0), aa(OBL, 1.0), aa([1, 0, 0], -2.0), aa([0, 1, 1], 0.3)],
        [-3.0, -1.0, 0.0, 0.25, 5.0, 9.99])
    add("large-times", "key times near 1e9 s (a timestamp clock)", [1e9, 1e9 + 1.0, 1e9 + 2.5],
        k3, [1e9 + 0.5, 1e9 + 2.0], ["LargeDt"])
    add("tiny-times", "key times microseconds apart", [0.0, 1e-6, 3e-6], k3,
        [5e-7, 2e-6], ["LargeDt"])
    add("non-unit-keys", "keys of norm 4, 1e-150 and 1e150", [0.0, 1.0, 2.0],
        [c.scale(z(0.0), 4.0), c.scale(aa(OBL, 1.0), 1e-150), c.scale(z(-2.0), 1e150)],
        [0.5, 1.5], ["NonUnit", "TinyNorm", "LargeNorm"])
    for i in range(16):
        n = 2 + r.randrange(8)
        times = sorted(r.uniform(-10, 10) for _ in range(n))
        keys = [c.rand_unit(r) for _ in range(n)]
        qt = [r.uniform(times[0], times[-1]) for _ in range(1 + r.randrange(6))]
        add(f"random-{i}", f"{n} random keys, {len(qt)} queries", times, keys, qt, ["Random"])
    add("extrapolate-false-inside", "\"extrapolate\": false, queries inside",
        [0.0, 1.0, 3.0], k3, [0.5, 2.0], [], False)
    add("extrapolate-inside", "\"extrapolate\": true, queries inside (as without)",
        [0.0, 1.0, 3.0], k3, [0.5, 2.0], ["Extrapolate"], True)
    add("extrapolate-before", "before the first key: the first segment continued",
        [0.0, 1.0, 3.0], k3, [-0.5, -2.0], ["Extrapolate"], True)
    add("extrapolate-after", "after the last key: the last segment continued",
        [0.0, 1.0, 3.0], k3, [3.5, 5.0, 10.0], ["Extrapolate"], True)
    add("extrapolate-far", "100 segment lengths beyond the keys", [0.0, 1.0],
        [c.ID, aa(OBL, 0.01)], [101.0, -100.0], ["Extrapolate"], True)

    base = {"times": [0.0, 1.0, 3.0], "quaternions": k3, "query_times": [0.5, 2.0]}
    out += c.malformed("interpolate", base)
    bad_times = (("nan", [0.0, 1.0, "NaN"]), ("infinity", [0.0, 1.0, "Infinity"]),
                 ("infinity-neg", ["-Infinity", 1.0, 3.0]))
    for slug, times in bad_times:
        out.append(c.case(f"nonfinite-times-{slug}", f"times {times}", dict(base, times=times),
                          ["NonFinite"], "non_finite_input"))
    for slug, qt in (("nan", ["NaN"]), ("infinity", [0.5, "Infinity"]),
                     ("infinity-neg", ["-Infinity", 0.5])):
        out.append(c.case(f"nonfinite-query_times-{slug}", f"query_times {qt}",
                          dict(base, query_times=qt), ["NonFinite"], "non_finite_input"))
    out.append(c.case("nonfinite-query-extrapolate", "Infinity is no time even with extrapolate",
                      dict(base, query_times=["Infinity"], extrapolate=True), ["NonFinite"],
                      "non_finite_input"))
    for slug, q in (("zero", Q(0, 0, 0, 0)), ("subnormal", Q(5e-324, 0, 0, 0))):
        keys = list(k3)
        keys[1] = q
        out.append(c.case(f"key-{slug}", f"key 1 is a {slug} quaternion",
                          dict(base, quaternions=keys), ["ZeroQuaternion"], "invalid_quaternion"))
    keys = [dict(q) for q in k3]
    keys[2]["x"] = "NaN"
    out.append(c.case("key-nan", "key 2 has a NaN component", dict(base, quaternions=keys),
                      ["NonFinite"], "invalid_quaternion"))
    for slug, times in (("equal", [0.0, 1.0, 1.0]), ("decreasing", [0.0, 2.0, 1.0]),
                        ("reversed", [3.0, 1.0, 0.0]), ("minus-zero-zero", [-0.0, 0.0, 1.0])):
        out.append(c.case(f"times-{slug}", f"key times {times}: not strictly increasing",
                          dict(base, times=times, query_times=[]), ["NonIncreasing"],
                          "invalid_times"))
    for slug, qt in (("before", [-0.5]), ("after", [3.5]), ("just-after", [3.0000000000000004]),
                     ("just-before", [-5e-324]), ("one-of-many", [0.5, 1.0, 4.0])):
        out.append(c.case(f"out-of-range-{slug}", f"query {qt} outside [0, 3] without extrapolate",
                          dict(base, query_times=qt), ["OutOfRange"], "out_of_range"))
    out.append(c.case("out-of-range-explicit-false", "\"extrapolate\": false refuses as the default",
                      dict(base, query_times=[-1.0], extrapolate=False), ["OutOfRange"],
                      "out_of_range"))
    for slug, inp in (("one-key", {"times": [0.0], "quaternions": [k3[0]], "query_times": [0.0]}),
                      ("no-keys", {"times": [], "quaternions": [], "query_times": []}),
                      ("more-times", dict(base, times=[0.0, 1.0, 3.0, 4.0])),
                      ("fewer-times", dict(base, times=[0.0, 1.0]))):
        out.append(c.case(f"shape-{slug}", "times and quaternions: as many, at least two", inp,
                          ["ShapeMismatch"], "shape_mismatch"))
    return out
