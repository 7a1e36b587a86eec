"""scipy.spatial.transform (Rotation, Slerp, RotationSpline) behind the versor adapter protocol.

scipy has rotations, not quaternion algebra: the algebra ops (add, norm, exp, inverse, ...) are
unsupported, and so is anything scipy has no form of (axis-angle, a matrix tolerance, a
non-shortest slerp, versor's seeded random stream, extrapolating keyframe slerp, angular
velocity between two orientations, gyro integration).
"""

import os
import sys
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.spatial.transform import Rotation as R, RotationSpline, Slerp  # noqa: E402
from versor_adapter import (  # noqa: E402
    Code, Unsupported, fields, flag, mat, no_form, num, only_default, q_out, quat, quats, serve,
    vec, vecs, weights_of,
)

ABOUT = {"library": "scipy", "version": scipy.__version__, "language": "python", "adapter": "0.1"}


def rot(q):
    return R.from_quat(q, scalar_first=True)


def canonical(r):
    # The contract's canonical sign is scipy's own `canonical=True` (w >= 0, ties as scipy).
    return q_out(r.as_quat(canonical=True, scalar_first=True))


def as_is(r):
    return q_out(r.as_quat(scalar_first=True))


def angle_out(m, degrees):
    # scipy's magnitude() is in radians only: versor's `degrees` asks for the same angle in
    # another unit, so the conversion is np.degrees of scipy's answer (no other change).
    m = np.asarray(m, dtype=float)
    out = np.degrees(m) if degrees else m
    return out.tolist() if out.ndim else float(out)


def seq_of(inp, key="seq"):
    s = inp[key]
    if not isinstance(s, str):
        raise no_form(f"{key} is not a string")
    return s


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    flag(inp, "orthonormalize")
    if "tolerance" in inp:
        raise Unsupported("scipy has no orthogonality tolerance (it orthonormalises every matrix)")
    return {"quaternion": canonical(R.from_matrix(mat(inp["matrix"])))}


def to_matrix(inp):
    fields(inp, ["q"])
    return {"matrix": rot(quat(inp["q"])).as_matrix().tolist()}


def from_euler(inp):
    fields(inp, ["seq", "angles"], ["degrees"])
    r = R.from_euler(seq_of(inp), vec(inp["angles"]), degrees=flag(inp, "degrees"))
    return {"quaternion": canonical(r)}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    r = rot(quat(inp["q"]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        angles = r.as_euler(seq_of(inp), degrees=flag(inp, "degrees"))
    # scipy signals gimbal lock by a warning: that is its flag.
    lock = any("gimbal lock" in str(w.message).lower() for w in caught)
    return {"angles": angles.tolist(), "gimbal_lock": lock}


def from_rotation_vector(inp):
    fields(inp, ["rotation_vector"], ["degrees"])
    return {"quaternion": as_is(R.from_rotvec(vec(inp["rotation_vector"]), degrees=flag(inp, "degrees")))}


def to_rotation_vector(inp):
    fields(inp, ["q"], ["degrees"])
    return {"rotation_vector": rot(quat(inp["q"])).as_rotvec(degrees=flag(inp, "degrees")).tolist()}


def from_mrp(inp):
    fields(inp, ["mrp"])
    return {"quaternion": canonical(R.from_mrp(vec(inp["mrp"])))}


def to_mrp(inp):
    fields(inp, ["q"])
    return {"mrp": rot(quat(inp["q"])).as_mrp().tolist()}


def rotate_vector(inp):
    fields(inp, ["q", "v"], ["inverse"])
    r = rot(quat(inp["q"]))
    return {"vector": r.apply(vec(inp["v"], what="v"), inverse=flag(inp, "inverse")).tolist()}


def relative(inp):
    fields(inp, ["a", "b"])
    return {"quaternion": as_is(rot(quat(inp["a"])).inv() * rot(quat(inp["b"])))}


def angular_distance(inp):
    fields(inp, ["a", "b"], ["degrees"])
    m = (rot(quat(inp["a"])).inv() * rot(quat(inp["b"]))).magnitude()
    return {"angle": angle_out(m, flag(inp, "degrees"))}


def slerp(inp):
    fields(inp, ["q0", "q1", "t"], ["shortest"])
    only_default(inp, "shortest", True, "scipy's Slerp always takes the shortest path")
    rs = R.from_quat([quat(inp["q0"]), quat(inp["q1"])], scalar_first=True)
    return {"quaternion": as_is(Slerp([0.0, 1.0], rs)(num(inp["t"], "t")))}


def power(inp):
    fields(inp, ["q", "t"])
    return {"quaternion": as_is(rot(quat(inp["q"])) ** num(inp["t"], "t"))}


def mean(inp):
    fields(inp, ["quaternions"], ["weights"])
    qs = inp["quaternions"]
    if not isinstance(qs, list):
        raise no_form("quaternions is not a list")
    w = inp.get("weights")
    weights = None if w is None else [num(x, "weights") for x in w] if isinstance(w, list) else None
    if w is not None and weights is None:
        raise no_form("weights is not a list")
    r = R.from_quat([quat(q) for q in qs], scalar_first=True)
    return {"quaternion": canonical(r.mean(weights=weights))}


def align_vectors(inp):
    fields(inp, ["a", "b"], ["weights", "primary", "return_sensitivity"])
    a, b = vecs(inp["a"], "a"), vecs(inp["b"], "b")
    weights = weights_of(inp)
    sens = flag(inp, "return_sensitivity")
    if "primary" in inp:
        k = inp["primary"]
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise no_form("primary is not an unsigned integer")
        if k >= len(a) or k >= len(b):
            raise Unsupported("a primary index beyond the pairs has no scipy form (scipy's "
                              "primary pair is an infinite entry in weights)")
        # versor names the primary pair by its index; scipy's form is an infinite weight there
        # (scipy >= 1.11), which is what versor's `primary` is defined as.
        weights = list(weights) if weights is not None else [1.0] * len(a)
        if k < len(weights):  # weights shorter than the pairs: scipy refuses their length
            weights[k] = np.inf
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            got = R.align_vectors(a, b, weights=weights, return_sensitivity=sens)
        except ValueError as e:
            # scipy's one message covers two refusals ("with an infinite weight or one vector
            # pair"); the input says which of the two it was, and so which contract code.
            if sens and "sensitivity" in str(e):
                raise Code("malformed_request" if "primary" in inp else "shape_mismatch") from e
            raise
    r, rssd = got[0], got[1]
    out = {"quaternion": canonical(r), "rssd": float(rssd)}
    if sens:
        out["sensitivity"] = np.asarray(got[2]).tolist()
    # scipy warns when the rotation is not determined: the contract's rotation_not_unique.
    if any("uniquely" in str(c.message) for c in caught):
        out["warnings"] = ["rotation_not_unique"]
    return out


def rotate_vectors(inp):
    fields(inp, ["quaternions", "vectors"], ["layout"])
    layout = inp.get("layout", "wxyz")
    if layout not in ("wxyz", "xyzw"):
        raise no_form("layout")
    qs, vs = inp["quaternions"], inp["vectors"]
    if not isinstance(qs, list) or not isinstance(vs, list) or len(qs) % 4 or len(vs) % 3:
        raise no_form("flat arrays of whole items")
    q = np.array([num(x) for x in qs], dtype=float).reshape(-1, 4)
    v = np.array([num(x) for x in vs], dtype=float).reshape(-1, 3)
    r = R.from_quat(q, scalar_first=(layout == "wxyz"))
    return {"vectors": r.apply(v).reshape(-1).tolist()}


# ---- issue 18: the rest of scipy's Rotation, Slerp over keyframes, RotationSpline, batches


def magnitude(inp):
    fields(inp, ["q"], ["degrees"])
    return {"angle": angle_out(rot(quat(inp["q"])).magnitude(), flag(inp, "degrees"))}


def approx_equal(inp):
    fields(inp, ["a", "b"], ["atol", "degrees"])
    a, b = rot(quat(inp["a"], "a")), rot(quat(inp["b"], "b"))
    body = approx_body(a, b, inp)
    # scipy 1.17 answers a one-element array for two single rotations (its docstring says a
    # bool): the one verdict it holds is the answer, in the contract's shape.
    (body["equal"],) = np.atleast_1d(body["equal"]).tolist()
    return body


def approx_body(a, b, inp):
    atol = num(inp["atol"], "atol") if "atol" in inp else None
    deg = flag(inp, "degrees")
    # scipy's own verdict, and the angle it measures for it (the magnitude of b * a^-1).
    equal = a.approx_equal(b, atol=atol, degrees=deg)
    angle = angle_out((b * a.inv()).magnitude(), deg)
    return {"equal": np.asarray(equal).tolist(), "angle": angle}


# The protocol's answer line is at most 16 MiB, and an identity rotation is 20 bytes of JSON
# ("1.0, 0.0, 0.0, 0.0, "): more than this many would not fit. scipy itself has no item limit;
# versor's batch_too_large is a limit of the service, so those vectors are skipped.
MAX_ANSWER_ITEMS = 800_000


def identity(inp):
    fields(inp, [], ["count", "layout"])
    n = inp.get("count", 1)
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n < 2**64:
        raise no_form("count is not an unsigned 64-bit integer")
    layout = layout_of(inp)
    if n > MAX_ANSWER_ITEMS:
        raise Unsupported(f"scipy has no item limit, and {n} rotations would not fit the "
                          "protocol's 16 MiB answer line")
    return {"quaternions": flat(R.identity(n), layout)}


def axes_of(inp):
    return mat(inp["axes"])


def from_davenport(inp):
    fields(inp, ["axes", "order", "angles"], ["degrees"])
    r = R.from_davenport(axes_of(inp), seq_of(inp, "order"), vec(inp["angles"], what="angles"),
                         degrees=flag(inp, "degrees"))
    return {"quaternion": canonical(r)}


def to_davenport(inp):
    fields(inp, ["q", "axes", "order"], ["degrees"])
    r = rot(quat(inp["q"]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        angles = r.as_davenport(axes_of(inp), seq_of(inp, "order"), degrees=flag(inp, "degrees"))
    # As for to_euler: scipy's gimbal-lock warning is its flag.
    lock = any("gimbal lock" in str(w.message).lower() for w in caught)
    return {"angles": np.asarray(angles).tolist(), "gimbal_lock": lock}


def numbers(v, what):
    if not isinstance(v, list):
        raise no_form(f"{what} is not a list")
    return [num(x, what) for x in v]


def keys_of(inp):
    times = numbers(inp["times"], "times")
    # An (n, 4) stack even when n is 0, so that scipy itself judges too few keys.
    qs = np.array(quats(inp["quaternions"]), dtype=float).reshape(-1, 4)
    return times, R.from_quat(qs, scalar_first=True), numbers(inp["query_times"], "query_times")


def q_list(r):
    return [q_out(q) for q in np.atleast_2d(r.as_quat(scalar_first=True))]


def interpolate(inp):
    fields(inp, ["times", "quaternions", "query_times"], ["extrapolate"])
    flag(inp, "extrapolate")
    only_default(inp, "extrapolate", False, "scipy's Slerp cannot extrapolate (it refuses)")
    times, keys, qt = keys_of(inp)
    # scipy's sign as it comes: versor's follows the keys, a rule the corpus checks.
    return {"quaternions": q_list(Slerp(times, keys)(qt))}


def spline(inp):
    fields(inp, ["times", "quaternions", "query_times"], ["order", "frame", "extrapolate"])
    order = inp.get("order", 0)
    if isinstance(order, bool) or not isinstance(order, int):
        raise no_form("order is not an integer")
    frame = inp.get("frame", "body")
    if frame not in ("body", "world"):
        raise no_form("frame")
    # scipy always extrapolates (the end cubics continue): that is versor's extrapolate: true;
    # without it versor refuses query times outside the keys, and scipy's answer is judged.
    flag(inp, "extrapolate")
    times, keys, qt = keys_of(inp)
    sp = RotationSpline(times, keys)
    if order not in (0, 1, 2):
        sp(qt, order)  # scipy's own refusal of the order
    rs = sp(qt)
    out = {"quaternions": q_list(rs)}
    for o, key in ((1, "angular_rates"), (2, "angular_accelerations")):
        if order >= o:
            v = np.atleast_2d(sp(qt, o)).reshape(-1, 3)
            if frame == "world":
                # scipy's rates are in the body frame (J(theta) theta-dot of R_k exp(theta));
                # versor's "world" is the documented change of frame R(t) w, done with scipy's
                # own R(t).
                v = rs.apply(v).reshape(-1, 3)
            out[key] = v.tolist()
    return out


def layout_of(inp):
    layout = inp.get("layout", "wxyz")
    if layout not in ("wxyz", "xyzw"):
        raise no_form("layout")
    return layout


def stacked(inp, key):
    """A flat array of whole quaternions in the request's layout, as one stacked Rotation."""
    v = inp[key]
    if not isinstance(v, list) or len(v) % 4:
        raise no_form(f"{key} is not a flat array of whole items")
    q = np.array([num(x, key) for x in v], dtype=float).reshape(-1, 4)
    return R.from_quat(q, scalar_first=(layout_of(inp) == "wxyz"))


def flat(r, layout):
    q = np.asarray(r.as_quat(scalar_first=(layout == "wxyz")), dtype=float)
    return q.reshape(-1).tolist()


def pair(inp):
    # Operands of N items each, or 1 for all: scipy broadcasts a single rotation the same way.
    a, b = stacked(inp, "a"), stacked(inp, "b")
    if len(a) != len(b) and 1 not in (len(a), len(b)):
        raise no_form("operands of different lengths, neither 1")
    return a, b


def magnitude_batch(inp):
    fields(inp, ["quaternions"], ["layout", "degrees"])
    return {"angles": angle_out(stacked(inp, "quaternions").magnitude(), flag(inp, "degrees"))}


def relative_batch(inp):
    fields(inp, ["a", "b"], ["layout"])
    a, b = pair(inp)
    return {"quaternions": flat(a.inv() * b, layout_of(inp))}


def angular_distance_batch(inp):
    fields(inp, ["a", "b"], ["layout", "degrees"])
    a, b = pair(inp)
    return {"angles": angle_out((a.inv() * b).magnitude(), flag(inp, "degrees"))}


def approx_equal_batch(inp):
    fields(inp, ["a", "b"], ["layout", "atol", "degrees"])
    a, b = pair(inp)
    body = approx_body(a, b, inp)
    return {"equal": body["equal"], "angles": body["angle"]}


def power_batch(inp):
    fields(inp, ["quaternions", "t"], ["layout"])
    r = stacked(inp, "quaternions")
    t = numbers(inp["t"], "t")
    if len(t) != 1:
        raise Unsupported("scipy's Rotation ** takes one exponent, not one per item")
    return {"quaternions": flat(r ** t[0], layout_of(inp))}


def mean_batch(inp):
    fields(inp, ["quaternions"], ["layout", "weights"])
    r = stacked(inp, "quaternions")
    return {"quaternion": canonical(r.mean(weights=weights_of(inp)))}


HANDLERS = {
    f.__name__: f
    for f in [
        from_matrix, to_matrix, from_euler, to_euler, from_rotation_vector, to_rotation_vector,
        from_mrp, to_mrp, rotate_vector, relative, angular_distance, slerp, power, mean,
        align_vectors, rotate_vectors, magnitude, approx_equal, identity, from_davenport,
        to_davenport, interpolate, spline, magnitude_batch, relative_batch,
        angular_distance_batch, approx_equal_batch, power_batch, mean_batch,
    ]
}

def classify(op, e):
    """scipy raises ValueError for everything; its message says which contract code is closest."""
    if not isinstance(e, ValueError):
        return None
    m = str(e).lower()
    # The messages of Slerp, RotationSpline and the Davenport constructors, before the general
    # rules below (which would read their "times" or "axes" otherwise).
    if "must be within the range" in m:
        return "out_of_range"
    if "increasing order" in m:
        return "invalid_times"
    # A count that differs from the rotations' (Slerp's timestamps, mean's weights) is a shape.
    if "at least 2 rotations" in m or "number of timestamps" in m or "number of rotations" in m:
        return "shape_mismatch"
    if "`order` must be" in m or "order should be" in m:
        return "malformed_request"
    if op in ("from_davenport", "to_davenport") and ("orthogonal" in m or "axes" in m):
        return "invalid_axis"
    if "zero length primary" in m:
        return "invalid_axis"
    if "zero norm" in m or ("norm" in m and "quaternion" in m):
        return "invalid_quaternion"
    if "seq" in m or "axes" in m or "axis" in m and op in ("from_euler", "to_euler"):
        return "invalid_euler_sequence"
    if "weight" in m:
        return "invalid_weights"
    if "shape" in m or "same number" in m or "at least" in m or "empty" in m:
        return "shape_mismatch"
    if "finite" in m or "nan" in m or "inf" in m:
        return "non_finite_input"
    if "determinant" in m or "orthogonal" in m:
        return "not_a_rotation"
    return None


if __name__ == "__main__":
    serve(ABOUT, HANDLERS, classify)
