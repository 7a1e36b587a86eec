"""Close rotations (issue 28): every operation that forms a difference of two rotations, at
angle differences 1e-3, 1e-6, 1e-9, 1e-12 and 1e-15.

Each pair is built at 50 digits: a seeded random unit quaternion a, a seeded random unit axis n,
and b = a Exp(d n / 2), i.e. b is a turned by the angle d about n in a's body frame. Both are then
scaled (0.3, 7.0, and a negated end) and rounded to f64, so neither is a unit quaternion and the
service's normalisation rounding is part of the answer. The expected value is computed, as
everywhere in the corpus, from the exact f64 numbers of the input: the true angle between the
two f64 quaternions is close to d but not d.

Appended to the single operations' case lists by `install` (generate.py). The batch forms
(relative_batch, angular_distance_batch, approx_equal_batch, slerp_batch) gather these vectors
with the others (cases_more._gathered), so they are tested there as items too.
"""

import random

from mpmath import mp, mpf

import mpq

SIZES = (("1e-3", "1e-3"), ("1e-6", "1e-6"), ("1e-9", "1e-9"), ("1e-12", "1e-12"),
         ("1e-15", "1e-15"))

FLAGS = {
    "CloseRotations": "Two rotations a small angle d apart (d = 1e-3, 1e-6, 1e-9, 1e-12 or "
                      "1e-15 rad): b = a Exp(d n / 2) built at 50 digits, then both scaled "
                      "(0.3, 7.0 or -0.3, so not unit) and rounded to f64. The answer is a "
                      "difference of nearly equal numbers; its tolerance is relative to its "
                      "size, so an answer that keeps only the absolute accuracy of the inputs "
                      "fails (cases_close.py, issue 28).",
}


def _unit(r, n):
    while True:
        v = [mpf(r.gauss(0, 1)) for _ in range(n)]
        s = mp.sqrt(sum(c * c for c in v))
        if s > mpf("1e-3"):
            return [c / s for c in v]


def _turn(q, n, d):
    """q Exp(d n / 2): q turned by the angle d about the unit axis n (body frame)."""
    h = mpf(d) / 2
    return list(mpq.qmul(q, [mp.cos(h)] + [mp.sin(h) * c for c in n]))


def _wire(q, s):
    return {k: mpq.f64(mpf(s) * c) for k, c in zip("wxyz", q)}


def chain(name, d, n_keys=2, scales=(0.3, 7.0)):
    """n_keys f64 quaternions, each d (a string) from the previous one, seeded by `name`."""
    with mp.workdps(60):
        r = random.Random(f"versor/close/{name}")
        q = _unit(r, 4)
        out = [q]
        for _ in range(n_keys - 1):
            q = _turn(q, _unit(r, 3), mpf(d))
            out.append(q)
        return [_wire(k, scales[i % len(scales)]) for i, k in enumerate(out)]


def _pair_cases(op, case, extra=lambda slug, a, b: {}):
    """Per size: close-{d}-0 (scales 0.3, 7.0) and close-{d}-1 (7.0, -0.3: b negated)."""
    out = []
    for tag, d in SIZES:
        for k, sc in ((0, (0.3, 7.0)), (1, (7.0, -0.3))):
            a, b = chain(f"{op}/{tag}/{k}", d, 2, sc)
            neg = " (b negated)" if sc[1] < 0 else ""
            inp = {"a": a, "b": b}
            inp.update(extra(tag, a, b))
            out.append(case(f"close-{tag}-{k}", f"b = a turned by {d} rad, scaled by {sc[0]} and "
                            f"{sc[1]}{neg}", inp, ["CloseRotations", "NearlyEqual"]))
    return out


def c_relative_close(case):
    return _pair_cases("relative", case)


def c_angular_distance_close(case):
    out = _pair_cases("angular_distance", case)
    for tag, d in SIZES:
        a, b = chain(f"angular_distance/{tag}/deg", d, 2, (0.3, 7.0))
        out.append(case(f"close-{tag}-degrees", f"b = a turned by {d} rad, in degrees",
                        {"a": a, "b": b, "degrees": True},
                        ["CloseRotations", "NearlyEqual", "Degrees"]))
    return out


def c_approx_equal_close(case):
    # the default atol 1e-8: 1e-9 and below are equal, 1e-6 and 1e-3 are not
    return _pair_cases("approx_equal", case)


def c_angular_velocity_close(case):
    out = []
    for tag, d in SIZES:
        for frame, sc in (("body", (0.3, 7.0)), ("world", (7.0, -0.3))):
            q0, q1 = chain(f"angular_velocity/{tag}/{frame}", d, 2, sc)
            out.append(case(f"close-{tag}-{frame}", f"orientations {d} rad apart over dt = 1e-3 "
                            f"(a 1 kHz sample), {frame} frame, scaled by {sc[0]} and {sc[1]}",
                            {"q0": q0, "q1": q1, "dt": 1e-3, "frame": frame},
                            ["CloseRotations"]))
    return out


def c_slerp_close(case):
    out = []
    for tag, d in SIZES:
        for t, sc in ((0.3, (0.3, 7.0)), (1.7, (7.0, -0.3))):
            q0, q1 = chain(f"slerp/{tag}/{t}", d, 2, sc)
            fl = ["CloseRotations", "NearlyEqual"] + (["Extrapolation"] if t > 1 else [])
            out.append(case(f"close-{tag}-t-{t:g}", f"ends {d} rad apart, scaled by {sc[0]} and "
                            f"{sc[1]}, t = {t}", {"q0": q0, "q1": q1, "t": t}, fl))
    return out


def c_interpolate_close(case):
    out = []
    for tag, d in SIZES:
        keys = chain(f"interpolate/{tag}", d, 3, (0.3, 7.0, -0.3))
        out.append(case(f"close-{tag}", f"three keys {d} rad apart (scaled 0.3, 7.0, -0.3), "
                        "queries in both segments",
                        {"times": [0.0, 1.0, 2.0], "quaternions": keys,
                         "query_times": [0.3, 1.0, 1.75]}, ["CloseRotations"]))
    return out


def c_spline_close(case):
    out = []
    for tag, d in SIZES:
        keys = chain(f"spline/{tag}", d, 4, (0.3, 7.0, -0.3))
        out.append(case(f"close-{tag}", f"four keys {d} rad apart (scaled 0.3, 7.0, -0.3), order "
                        "2: rates of ~d rad/s", {"times": [0.0, 1.0, 2.0, 3.0], "quaternions": keys,
                                                 "query_times": [0.3, 1.5, 3.0], "order": 2},
                        ["CloseRotations", "ScipySpline"]))
    return out


def install(cases, cases_more, flags):
    """Append the close-rotation cases to each operation's list, where the generator (and the
    batch gathering) reads it."""
    for op in ("relative", "angular_distance", "slerp", "angular_velocity", "interpolate",
               "spline", "approx_equal"):
        mod = cases if hasattr(cases, "c_" + op) else cases_more
        base = getattr(mod, "c_" + op)
        more = globals()[f"c_{op}_close"]

        def combined(base=base, more=more):
            return base() + more(cases.case)
        setattr(mod, "c_" + op, combined)
    flags.update(FLAGS)
