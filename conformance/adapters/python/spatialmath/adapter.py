"""spatialmath-python (Peter Corke's Spatial Maths) behind the versor adapter protocol.

Its quaternion functions (spatialmath.base: qqmul, qconj, qnorm, qunit, q2r, r2q, qslerp, qvmul,
qangle, qinner, qpow) take [s, vx, vy, vz] arrays, scalar first as the contract. Euler angles are
roll-pitch-yaw in three orders plus ZYZ (rpy2r/tr2rpy, eul2r/tr2eul): eight of the 24 sequences.
"""

import os
import sys
from importlib.metadata import version

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import spatialmath.base as sb  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, canonical, fields, flag, gimbal_flag, mat, num, only_default, q_out, quat,
    seq_of, serve, vec,
)

ABOUT = {"library": "spatialmath-python", "version": version("spatialmath-python"),
         "language": "python", "adapter": "0.1"}

# Contract sequence -> (library function family, rpy order, whether the angles are reversed).
# rpy2r(roll, pitch, yaw, order="zyx") is Rz(yaw) Ry(pitch) Rx(roll): extrinsic "xyz" in
# order, intrinsic "ZYX" reversed; likewise for the other two orders. eul2r is Rz Ry Rz.
EULER = {
    "xyz": ("rpy", "zyx", False), "ZYX": ("rpy", "zyx", True),
    "zyx": ("rpy", "xyz", False), "XYZ": ("rpy", "xyz", True),
    "zxy": ("rpy", "yxz", False), "YXZ": ("rpy", "yxz", True),
    "ZYZ": ("eul", None, False), "zyz": ("eul", None, True),
}


def out(q):
    return {"quaternion": q_out(q)}


def pair(inp):
    fields(inp, ["a", "b"])
    return np.array(quat(inp["a"], "a")), np.array(quat(inp["b"], "b"))


def one(inp, *optional):
    fields(inp, ["q"], optional)
    return np.array(quat(inp["q"], "q"))


def unit(inp):
    return "deg" if flag(inp, "degrees") else "rad"


def euler_form(seq):
    if seq not in EULER:
        raise Unsupported(f"spatialmath has no Euler sequence {seq!r} (it has {', '.join(EULER)})")
    return EULER[seq]


def from_euler(inp):
    fields(inp, ["seq", "angles"], ["degrees"])
    kind, order, rev = euler_form(seq_of(inp))
    a = vec(inp["angles"])
    a = a[::-1] if rev else a
    R = sb.rpy2r(a, unit=unit(inp), order=order) if kind == "rpy" else sb.eul2r(a, unit=unit(inp))
    return {"quaternion": q_out(canonical(sb.r2q(R)))}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    seq = seq_of(inp)
    kind, order, rev = euler_form(seq)
    R = sb.q2r(np.array(quat(inp["q"])))
    a = sb.tr2rpy(R, unit=unit(inp), order=order) if kind == "rpy" else sb.tr2eul(R, unit=unit(inp))
    a = [float(x) for x in (a[::-1] if rev else a)]
    return {"angles": a, "gimbal_lock": gimbal_flag(seq, a, flag(inp, "degrees"))}


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    if "tolerance" in inp or flag(inp, "orthonormalize"):
        raise Unsupported("r2q's check has a fixed tolerance and no orthonormalise option")
    # check=True is the library's own validation of a rotation matrix.
    return {"quaternion": q_out(canonical(sb.r2q(np.array(mat(inp["matrix"])), check=True)))}


def from_axis_angle(inp):
    fields(inp, ["axis", "angle"], ["degrees"])
    R = sb.angvec2r(num(inp["angle"], "angle"), vec(inp["axis"]), unit=unit(inp))
    return out(sb.r2q(R))


def to_axis_angle(inp):
    q = one(inp, "degrees")
    theta, v = sb.tr2angvec(sb.q2r(q), unit=unit(inp))
    return {"axis": [float(x) for x in v], "angle": float(theta)}


def slerp(inp):
    fields(inp, ["q0", "q1", "t"], ["shortest"])
    shortest = flag(inp, "shortest") if "shortest" in inp else True
    return out(sb.qslerp(np.array(quat(inp["q0"])), np.array(quat(inp["q1"])), num(inp["t"], "t"),
                         shortest=shortest))


def power(inp):
    fields(inp, ["q", "t"])
    t = num(inp["t"], "t")
    if t != int(t) if np.isfinite(t) else True:
        raise Unsupported("spatialmath's qpow takes integer powers only")
    return out(sb.qpow(sb.qunit(np.array(quat(inp["q"]))), int(t)))


def angular_distance(inp):
    fields(inp, ["a", "b"], ["degrees"])
    only_default(inp, "degrees", False, "qangle answers radians")
    return {"angle": float(sb.qangle(*pair({"a": inp["a"], "b": inp["b"]})))}


H = {
    "multiply": lambda i: out(sb.qqmul(*pair(i))),
    "conjugate": lambda i: out(sb.qconj(one(i))),
    "norm": lambda i: {"norm": float(sb.qnorm(one(i)))},
    "normalize": lambda i: out(sb.qunit(one(i))),
    "dot": lambda i: {"dot": float(sb.qinner(*pair(i)))},
    "to_matrix": lambda i: {"matrix": sb.q2r(one(i)).tolist()},
    "rotate_vector": lambda i: (fields(i, ["q", "v"]), {"vector": sb.qvmul(
        np.array(quat(i["q"])), np.array(vec(i["v"]))).tolist()})[1],
}
for f in [from_euler, to_euler, from_matrix, from_axis_angle, to_axis_angle, slerp, power,
          angular_distance]:
    H[f.__name__] = f


def classify(op, e):
    if not isinstance(e, ValueError):
        return None
    m = str(e).lower()
    if op == "from_matrix":
        return "not_a_rotation"
    if "zero" in m or "norm" in m:
        return "invalid_axis" if op == "from_axis_angle" else "invalid_quaternion"
    return None


if __name__ == "__main__":
    serve(ABOUT, H, classify)
