"""Cross-check of each vector against scipy.spatial.transform.Rotation (scalar-last xyzw).

`compare(op, input, expected, rule, tol, flags)` returns the vector's `scipy` field. scipy is a
witness, never the reference: where it differs, the vector carries a flag naming the reason
(REASONS), and a difference without such a flag stops the generator.
"""

import math
import warnings

import numpy as np
from scipy.spatial.transform import Rotation as R

import rules
from wire import parse

REASONS = {
    "ScipyShortArc": "scipy acts on rotations (short arc, sign-free); versor keeps the principal "
                     "branch of the quaternion (log, power) or the long arc (slerp shortest: false)",
    "ScipyGimbalZeroing": "scipy zeroes the third angle anywhere within its gimbal threshold, "
                          "losing up to ~1e-7 rad of the rotation",
    "ScipyOverflow": "scipy squares the components: a quaternion of norm 1e200 or 1e-200 "
                     "overflows or underflows to a zero or NaN rotation",
    "ScipyNeverRejects": "scipy's from_matrix orthonormalises any matrix with det > 0 instead of "
                         "rejecting it",
    "ScipyRssd": "scipy's rssd comes from a cancelling formula (error ~sqrt(eps) when the fit is "
                 "exact); versor evaluates sqrt(sum w |a - R b|^2) directly",
    "ScipyCancellation": "scipy forms the relative rotation from the normalised f64 "
                         "quaternions, so a part of it that cancels (the angle, rate or vector "
                         "part between nearly equal rotations, the scalar part between rotations "
                         "nearly a half turn apart) keeps only the absolute accuracy of the "
                         "inputs (~1e-16), not the relative one the tolerance asks",
    "ScipyHalfTurnAxis": "scipy picks another axis for a half turn that is not unique",
    "ScipySpline": "scipy's RotationSpline stops solving for the key rates after 10 iterations "
                   "or at a relative change of 1e-9, and below 1e-4 rad uses two-term series "
                   "(one with a mistyped coefficient, 1/12604 for 1/1260); versor iterates to "
                   "f64 precision and sums the series in full",
}

CANONICAL_OPS = {"from_matrix", "from_euler", "mean", "align_vectors", "from_mrp"}
CANONICAL_OPS |= {"from_davenport"}


def xyzw(q):
    return [q[1], q[2], q[3], q[0]]


def qd(x):
    return {"w": float(x[3]), "x": float(x[0]), "y": float(x[1]), "z": float(x[2])}


def is_unit(q):
    return abs(math.sqrt(sum(c * c for c in q)) - 1) < 1e-15


def rot(q):
    return R.from_quat(xyzw(q))


def scipy_body(op, p, expected):
    """scipy's answer in versor's response shape, or None if scipy has no such operation."""
    import cases_spline
    if op in cases_spline.WIRE:
        return cases_spline.scipy_body(op, p, expected)
    import cases_motion
    if op in cases_motion.WIRE:
        return cases_motion.scipy_body(op, p, expected)
    if op in ("convert", "rotate_vectors", "compose"):
        import batch
        return batch.scipy_body(op, p, expected)
    import cases_more
    if op in cases_more.WIRE and op != "align_vectors":  # align_vectors: below
        return cases_more.scipy_body(op, p, expected)
    if op == "normalize":
        return {"quaternion": qd(rot(p["q"]).as_quat())}
    if op == "inverse" and is_unit(p["q"]):
        return {"quaternion": qd(rot(p["q"]).inv().as_quat())}
    if op in ("multiply", "divide_left", "divide_right", "relative") and (
            op == "relative" or (is_unit(p["a"]) and is_unit(p["b"]))):
        a, b = rot(p["a"]), rot(p["b"])
        r = {"multiply": lambda: a * b, "divide_left": lambda: a.inv() * b,
             "divide_right": lambda: a * b.inv(), "relative": lambda: a.inv() * b}[op]()
        return {"quaternion": qd(r.as_quat())}
    if op == "exp" and p["q"][0] == 0:
        v = np.array(p["q"][1:])
        return {"quaternion": qd(R.from_rotvec(2 * v).as_quat())}
    if op == "log" and is_unit(p["q"]):
        rv = rot(p["q"]).as_rotvec() / 2
        return {"quaternion": {"w": 0.0, "x": rv[0], "y": rv[1], "z": rv[2]}}
    if op == "power" and is_unit(p["q"]):
        return {"quaternion": qd((rot(p["q"]) ** p["t"]).as_quat())}
    if op == "rotate_vector":
        return {"vector": list(rot(p["q"]).apply(p["v"], inverse=p.get("inverse", False)))}
    if op == "angular_distance":
        m = (rot(p["a"]).inv() * rot(p["b"])).magnitude()
        return {"angle": math.degrees(m) if p.get("degrees") else float(m)}
    if op == "slerp":
        a, b = rot(p["q0"]), rot(p["q1"])
        return {"quaternion": qd((a * (a.inv() * b) ** p["t"]).as_quat())}
    if op == "mean":
        rs = R.from_quat([xyzw(q) for q in p["quaternions"]])
        body = {"quaternion": qd(rs.mean(weights=p.get("weights") or None).as_quat())}
        if "warnings" in expected:
            body["warnings"] = expected["warnings"]
        return body
    if op == "align_vectors" and ("primary" in p or p.get("return_sensitivity")):
        return cases_more.scipy_align(p, expected)  # the extensions' cases (cases_more.py)
    if op == "align_vectors":
        r, rssd = R.align_vectors(p["a"], p["b"], weights=p.get("weights") or None)
        body = {"quaternion": qd(r.as_quat()), "rssd": float(rssd)}
        if "warnings" in expected:
            body["warnings"] = expected["warnings"]
        return body
    if op == "from_axis_angle":
        ax = np.array(p["axis"])
        n = np.linalg.norm(ax)
        if n == 0:
            return {"quaternion": qd(R.identity().as_quat())}
        return {"quaternion": qd(R.from_rotvec(ax / n * p["angle"],
                                               degrees=p.get("degrees", False)).as_quat())}
    if op == "to_axis_angle":
        rv = rot(p["q"]).as_rotvec(degrees=p.get("degrees", False))
        a = float(np.linalg.norm(rv))
        return {"axis": list(rv / a) if a else [1.0, 0.0, 0.0], "angle": a}
    if op == "from_rotation_vector":
        return {"quaternion": qd(R.from_rotvec(p["rotation_vector"],
                                               degrees=p.get("degrees", False)).as_quat())}
    if op == "to_rotation_vector":
        return {"rotation_vector": list(rot(p["q"]).as_rotvec(degrees=p.get("degrees", False)))}
    if op == "from_matrix":
        return {"quaternion": qd(R.from_matrix(p["matrix"]).as_quat())}
    if op == "to_matrix":
        return {"matrix": rot(p["q"]).as_matrix().tolist()}
    if op == "from_euler":
        return {"quaternion": qd(R.from_euler(p["seq"], p["angles"],
                                              degrees=p.get("degrees", False)).as_quat())}
    if op == "to_euler":
        ang = rot(p["q"]).as_euler(p["seq"], degrees=p.get("degrees", False))
        return {"angles": [float(a) for a in ang], "gimbal_lock": expected["gimbal_lock"]}
    if op == "from_mrp":
        return {"quaternion": qd(R.from_mrp(p["mrp"]).as_quat())}
    if op == "to_mrp":
        return {"mrp": list(rot(p["q"]).as_mrp())}
    return None


def max_diff(exp, got, sign_free):
    if sign_free and "quaternion" in exp:
        e = rules.quat_list(exp["quaternion"])
        g = rules.quat_list(got["quaternion"])
        d = rules.up_to_sign(e, g)
        rest = [abs(a - b) for a, b in zip(rules.numbers({k: v for k, v in exp.items()
                                                          if k != "quaternion"}),
                                           rules.numbers({k: v for k, v in got.items()
                                                          if k != "quaternion"}))]
        return max([d] + rest)
    en, gn = rules.numbers(exp), rules.numbers(got)
    if len(en) != len(gn):
        return math.inf
    return max((abs(a - b) for a, b in zip(en, gn)), default=0.0)


def compare(op, body, expected, rule, tol, flags):
    """The `scipy` field of a valid vector."""
    p = parse(op, body)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            try:
                got = scipy_body(op, p, expected)
                bad = None
            except Exception as e:  # scipy refuses (zero norm after overflow, ...)
                got, bad = None, f"{type(e).__name__}: {e}"
    if got is None and bad is None:
        return {"status": "not_applicable"}, None
    reason = [f for f in flags if f in REASONS and f != "ScipyCancellation"]
    if not reason and extreme(body):
        reason = ["ScipyOverflow"]
    if "ScipyCancellation" in flags:  # the generator's hint, named only when nothing else is
        reason.append("ScipyCancellation")
    if bad is None and all(math.isfinite(x) for x in rules.numbers(got)):
        crule = rule
        if rule == "abs" and (op in CANONICAL_OPS or op in ("multiply", "divide_left",
                                                           "divide_right", "conjugate",
                                                           "inverse", "power", "slerp",
                                                           "relative")):
            crule = "rotation"  # scipy's composition keeps no particular sign
        if op == "align_vectors" and "NonUniqueAlignment" in flags:
            crule = "align_single"
        if op == "convert" and rule == "abs" and body["to"] == "quaternion":
            crule = "rotation_items"  # scipy keeps no particular sign
        test = {"rule": crule, "tol": tol, "expected": expected, "input": body, "flags": flags}
        why = rules.check(test, got)
        md = max_diff(expected, got, crule in ("rotation", "align_single") or rule == "euler")
        if rule == "davenport":
            md = rules.davenport_diff(body, expected["angles"], got["angles"])
        if rule == "euler":
            ge = rules.euler_to_quat(body["seq"], expected["angles"], body.get("degrees", False))
            gg = rules.euler_to_quat(body["seq"], got["angles"], body.get("degrees", False))
            md = rules.up_to_sign(ge, gg)
        if crule in ("rotation_items", "euler_items"):
            md = rules.items_max_diff(crule, expected, got, body)
        if rule == "axis_angle" or crule == "align_single":
            md = md if why is None else md
        if why is None:
            return {"status": "agree", "max_diff": float(md)}, None
    else:
        why, md = bad or "non-finite result", math.inf
    if not reason:
        raise AssertionError(f"scipy differs without a reason flag: {op} {body} -> {got} ({why})")
    out = {"status": "differ"}
    if math.isfinite(md):
        out["max_diff"] = float(md)
    out["reason"] = REASONS[reason[0]]
    return out, reason[0]


def extreme(x):
    """Numbers whose squares overflow or underflow."""
    return any(abs(n) >= 1e154 or 0 < abs(n) <= 1e-154 for n in rules.numbers(x))


def compare_invalid(op, body, code, flags):
    """scipy on an input versor refuses: only from_matrix has a meaningful comparison."""
    if op != "from_matrix" or code != "not_a_rotation":
        return {"status": "not_applicable"}, None
    p = parse(op, body)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            R.from_matrix(p["matrix"])
    except ValueError:
        return {"status": "agree"}, None
    if "ScipyNeverRejects" not in flags:
        raise AssertionError(f"scipy accepts {body} without flag")
    return {"status": "differ", "reason": REASONS["ScipyNeverRejects"]}, "ScipyNeverRejects"
