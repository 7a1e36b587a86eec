"""pyquaternion behind the versor adapter protocol.

Quaternion algebra, axis-angle, matrices, slerp, and a (yaw, pitch, roll) reading that is the
intrinsic Z-Y-X Euler sequence; no other Euler sequences, no rotation vectors, no mean.
"""

import os
import sys
from importlib.metadata import version

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
from pyquaternion import Quaternion  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, canonical, fields, flag, gimbal_flag, mat, num, only_default, q_out, quat,
    seq_of, serve, vec,
)

ABOUT = {"library": "pyquaternion", "version": version("pyquaternion"), "language": "python",
         "adapter": "0.1"}


def Q(q):
    return Quaternion(*q)


def out(q):
    return {"quaternion": q_out(q.elements)}


def pair(inp):
    fields(inp, ["a", "b"])
    return Q(quat(inp["a"], "a")), Q(quat(inp["b"], "b"))


def one(inp, *optional):
    fields(inp, ["q"], optional)
    return Q(quat(inp["q"], "q"))


def no_degrees(inp):
    only_default(inp, "degrees", False, "pyquaternion has no degrees option")


def power(inp):
    fields(inp, ["q", "t"])
    return out(Q(quat(inp["q"])).normalised ** num(inp["t"], "t"))


def from_axis_angle(inp):
    fields(inp, ["axis", "angle"], ["degrees"])
    if flag(inp, "degrees"):
        return out(Quaternion(axis=vec(inp["axis"]), degrees=num(inp["angle"], "angle")))
    return out(Quaternion(axis=vec(inp["axis"]), angle=num(inp["angle"], "angle")))


def to_axis_angle(inp):
    q = one(inp, "degrees")
    angle = q.degrees if flag(inp, "degrees") else q.angle
    return {"axis": list(q.axis), "angle": float(angle)}


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    if flag(inp, "orthonormalize"):
        raise Unsupported("pyquaternion cannot orthonormalise a matrix")
    kw = {"matrix": np.array(mat(inp["matrix"]))}
    if "tolerance" in inp:
        kw["atol"] = num(inp["tolerance"], "tolerance")
    return {"quaternion": q_out(canonical(Quaternion(**kw).elements))}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    no_degrees(inp)
    if seq_of(inp) != "ZYX":
        raise Unsupported("pyquaternion's only Euler reading is yaw_pitch_roll (intrinsic ZYX)")
    angles = [float(a) for a in one({"q": inp["q"]}).yaw_pitch_roll]
    return {"angles": angles, "gimbal_lock": gimbal_flag("ZYX", angles)}


def slerp(inp):
    fields(inp, ["q0", "q1", "t"], ["shortest"])
    only_default(inp, "shortest", True, "pyquaternion's slerp always takes the shortest path")
    return out(Quaternion.slerp(Q(quat(inp["q0"])), Q(quat(inp["q1"])), num(inp["t"], "t")))


H = {
    "add": lambda i: out(pair(i)[0] + pair(i)[1]),
    "subtract": lambda i: out(pair(i)[0] - pair(i)[1]),
    "multiply": lambda i: out(pair(i)[0] * pair(i)[1]),
    "divide_right": lambda i: out(pair(i)[0] / pair(i)[1]),
    "divide_left": lambda i: out(pair(i)[0].inverse * pair(i)[1]),
    "conjugate": lambda i: out(one(i).conjugate),
    "norm": lambda i: {"norm": float(one(i).norm)},
    "normalize": lambda i: out(one(i).normalised),
    "inverse": lambda i: out(one(i).inverse),
    "exp": lambda i: out(Quaternion.exp(one(i))),
    "log": lambda i: out(Quaternion.log(one(i))),
    "rotate_vector": lambda i: (fields(i, ["q", "v"]),
                                {"vector": list(Q(quat(i["q"])).rotate(vec(i["v"])))})[1],
    "to_matrix": lambda i: {"matrix": one(i).rotation_matrix.tolist()},
}
for f in [power, from_axis_angle, to_axis_angle, from_matrix, to_euler, slerp]:
    H[f.__name__] = f


def classify(op, e):
    if isinstance(e, ZeroDivisionError):
        return "invalid_axis" if op == "from_axis_angle" else "invalid_quaternion"
    if isinstance(e, ValueError) and "orthogonal" in str(e).lower():
        return "not_a_rotation"
    return None


if __name__ == "__main__":
    serve(ABOUT, H, classify)
