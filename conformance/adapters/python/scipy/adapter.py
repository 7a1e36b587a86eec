"""scipy.spatial.transform.Rotation behind the versor adapter protocol.

scipy has rotations, not quaternion algebra: the algebra ops (add, norm, exp, ...) are
unsupported, and so is anything scipy has no form of (axis-angle, a matrix tolerance, a
non-shortest slerp, versor's seeded random stream).
"""

import os
import sys
import warnings

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.spatial.transform import Rotation as R, Slerp  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, fields, flag, mat, no_form, num, only_default, q_out, quat, serve, vec, vecs,
)

ABOUT = {"library": "scipy", "version": scipy.__version__, "language": "python", "adapter": "0.1"}


def rot(q):
    return R.from_quat(q, scalar_first=True)


def canonical(r):
    # The contract's canonical sign is scipy's own `canonical=True` (w >= 0, ties as scipy).
    return q_out(r.as_quat(canonical=True, scalar_first=True))


def as_is(r):
    return q_out(r.as_quat(scalar_first=True))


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
    fields(inp, ["q", "v"])
    return {"vector": rot(quat(inp["q"])).apply(vec(inp["v"], what="v")).tolist()}


def relative(inp):
    fields(inp, ["a", "b"])
    return {"quaternion": as_is(rot(quat(inp["a"])).inv() * rot(quat(inp["b"])))}


def angular_distance(inp):
    fields(inp, ["a", "b"], ["degrees"])
    only_default(inp, "degrees", False, "scipy's magnitude() has no degrees option")
    return {"angle": float((rot(quat(inp["a"])).inv() * rot(quat(inp["b"]))).magnitude())}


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
    fields(inp, ["a", "b"], ["weights"])
    w = inp.get("weights")
    if w is not None and not isinstance(w, list):
        raise no_form("weights is not a list")
    weights = None if w is None else [num(x, "weights") for x in w]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r, rssd = R.align_vectors(vecs(inp["a"], "a"), vecs(inp["b"], "b"), weights=weights)
    out = {"quaternion": canonical(r), "rssd": float(rssd)}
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


HANDLERS = {
    f.__name__: f
    for f in [
        from_matrix, to_matrix, from_euler, to_euler, from_rotation_vector, to_rotation_vector,
        from_mrp, to_mrp, rotate_vector, relative, angular_distance, slerp, power, mean,
        align_vectors, rotate_vectors,
    ]
}

def classify(op, e):
    """scipy raises ValueError for everything; its message says which contract code is closest."""
    if not isinstance(e, ValueError):
        return None
    m = str(e).lower()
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
