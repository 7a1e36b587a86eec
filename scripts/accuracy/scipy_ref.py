"""scipy's answer to the same request, as a response body, where scipy has the operation.

`answer(op, body)` returns the body or None (no scipy counterpart for this op or these options).
Quaternions come back in w, x, y, z; their sign is scipy's own, so they are compared up to sign.
"""

import numpy as np
from scipy.spatial.transform import Rotation as R
from scipy.spatial.transform import RotationSpline, Slerp


def _xyzw(q):
    return [q["x"], q["y"], q["z"], q["w"]]


def _r(q):
    return R.from_quat(_xyzw(q))


def _q(r):
    x, y, z, w = r.as_quat()
    return {"w": float(w), "x": float(x), "y": float(y), "z": float(z)}


def _flat_r(flat):
    a = np.array(flat, dtype=float).reshape(-1, 4)
    return R.from_quat(a[:, [1, 2, 3, 0]])


def _flat_q(r):
    a = r.as_quat()[:, [3, 0, 1, 2]]
    return [float(c) for c in a.ravel()]


def _rel(a, b, frame="body"):
    return a.inv() * b if frame == "body" else b * a.inv()


def answer(op, b):
    deg = b.get("degrees", False)
    if deg:
        return None
    f = FUNCS.get(op)
    return f(b) if f else None


def _slerp(b):
    if not 0 <= b["t"] <= 1 or not b.get("shortest", True):
        return None
    s = Slerp([0, 1], R.concatenate([_r(b["q0"]), _r(b["q1"])]))
    return {"quaternion": _q(s([b["t"]])[0])}


def _interpolate(b):
    s = Slerp(b["times"], R.concatenate([_r(q) for q in b["quaternions"]]))
    return {"quaternions": [_q(r) for r in s(b["query_times"])]}


def _spline(b):
    s = RotationSpline(b["times"], R.concatenate([_r(q) for q in b["quaternions"]]))
    out = {"quaternions": [_q(r) for r in s(b["query_times"])]}
    return out


def _to_euler(b):
    seq = b["seq"]
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {"angles": [float(c) for c in _r(b["q"]).as_euler(seq)]}


def _to_axis_angle(b):
    rv = _r(b["q"]).as_rotvec()
    n = float(np.linalg.norm(rv))
    return {"axis": [float(c / n) for c in rv] if n > 0 else [1.0, 0.0, 0.0], "angle": n}


def _power(b):
    q = b["q"]
    if q["w"] < 0:  # scipy takes the short arc, versor the principal branch: they differ
        return None
    return {"quaternion": _q(_r(q) ** b["t"])}


def _align(b):
    r, rssd = R.align_vectors(np.array(b["a"]), np.array(b["b"]), weights=b.get("weights"))
    return {"quaternion": _q(r), "rssd": float(rssd)}


def _mean(b):
    r = R.concatenate([_r(q) for q in b["quaternions"]])
    return {"quaternion": _q(r.mean(weights=b.get("weights")))}


def _ad_batch(b):
    return {"angles": [float(c) for c in _rel(_flat_r(b["a"]), _flat_r(b["b"])).magnitude()]}


def _slerp_batch(b):
    t = b["t"]
    if not all(0 <= x <= 1 for x in t):
        return None
    out = []
    for a, c, x in zip(_flat_r(b["q0"]), _flat_r(b["q1"]), t):
        out.append(Slerp([0, 1], R.concatenate([a, c]))([x])[0])
    return {"quaternions": _flat_q(R.concatenate(out))}


FUNCS = {
    "angular_distance": lambda b: {"angle": float(_rel(_r(b["a"]), _r(b["b"])).magnitude())},
    "approx_equal": lambda b: {"angle": float(_rel(_r(b["a"]), _r(b["b"])).magnitude())},
    "relative": lambda b: {"quaternion": _q(_rel(_r(b["a"]), _r(b["b"])))},
    "angular_velocity": lambda b: {"angular_velocity": [
        float(c) / b["dt"] for c in _rel(_r(b["q0"]), _r(b["q1"]), b.get("frame", "body")).as_rotvec()]},
    "slerp": _slerp,
    "interpolate": _interpolate,
    "spline": _spline,
    "relative_batch": lambda b: {"quaternions": _flat_q(_rel(_flat_r(b["a"]), _flat_r(b["b"])))},
    "angular_distance_batch": _ad_batch,
    "approx_equal_batch": _ad_batch,
    "slerp_batch": _slerp_batch,
    "rotate_vector": lambda b: {"vector": [float(c) for c in _r(b["q"]).apply(
        b["v"], inverse=b.get("inverse", False))]},
    "to_euler": _to_euler,
    "power": _power,
    "mean": _mean,
    "to_matrix": lambda b: {"matrix": _r(b["q"]).as_matrix().tolist()},
    "magnitude": lambda b: {"angle": float(_r(b["q"]).magnitude())},
    "magnitude_batch": lambda b: {"angles": [float(c) for c in _flat_r(b["quaternions"]).magnitude()]},
    "to_rotation_vector": lambda b: {"rotation_vector": [float(c) for c in _r(b["q"]).as_rotvec()]},
    "to_axis_angle": _to_axis_angle,
    "to_mrp": lambda b: {"mrp": [float(c) for c in _r(b["q"]).as_mrp()]},
    "from_matrix": lambda b: {"quaternion": _q(R.from_matrix(b["matrix"]))},
    "from_euler": lambda b: {"quaternion": _q(R.from_euler(b["seq"], b["angles"]))},
    "from_rotation_vector": lambda b: {"quaternion": _q(R.from_rotvec(b["rotation_vector"]))},
    "from_mrp": lambda b: {"quaternion": _q(R.from_mrp(b["mrp"]))},
    "align_vectors": _align,
}
