"""numpy-quaternion (`import quaternion`) behind the versor adapter protocol.

A quaternion dtype with the full algebra, rotation conversions, slerp and a chordal mean; its
only Euler convention is intrinsic z-y-z, so other sequences are unsupported.
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import quaternion  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, canonical, fields, flag, gimbal_flag, mat, num, only_default, q_out, quat, quats,
    seq_of, serve, vec, weights_of,
)

ABOUT = {"library": "numpy-quaternion", "version": quaternion.__version__, "language": "python",
         "adapter": "0.1"}


def Q(q):
    return np.quaternion(*q)


def out(q):
    return {"quaternion": q_out([q.w, q.x, q.y, q.z])}


def pair(inp):
    fields(inp, ["a", "b"])
    return Q(quat(inp["a"], "a")), Q(quat(inp["b"], "b"))


def one(inp, *optional):
    fields(inp, ["q"], optional)
    return Q(quat(inp["q"], "q"))


def no_degrees(inp, lib="numpy-quaternion"):
    only_default(inp, "degrees", False, f"{lib} has no degrees option")


H = {
    "add": lambda i: out(np.add(*pair(i))),
    "subtract": lambda i: out(np.subtract(*pair(i))),
    "multiply": lambda i: out(np.multiply(*pair(i))),
    "divide_right": lambda i: out(np.divide(*pair(i))),
    "conjugate": lambda i: out(one(i).conjugate()),
    # `norm()` is numpy-quaternion's squared (Cayley) norm; the magnitude is `abs`.
    "norm": lambda i: {"norm": float(one(i).abs())},
    "normalize": lambda i: out(one(i).normalized()),
    "inverse": lambda i: out(one(i).inverse()),
    "exp": lambda i: out(np.exp(one(i))),
    "log": lambda i: out(np.log(one(i))),
    "to_matrix": lambda i: {"matrix": quaternion.as_rotation_matrix(one(i)).tolist()},
}


def divide_left(inp):
    a, b = pair(inp)
    return out(a.inverse() * b)


def power(inp):
    fields(inp, ["q", "t"])
    # The contract's power is of the rotation q/|q|.
    return out(Q(quat(inp["q"])).normalized() ** num(inp["t"], "t"))


def rotate_vector(inp):
    fields(inp, ["q", "v"])
    return {"vector": quaternion.rotate_vectors(Q(quat(inp["q"])), vec(inp["v"])).tolist()}


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    if "tolerance" in inp:
        raise Unsupported("numpy-quaternion has no orthogonality tolerance")
    q = quaternion.from_rotation_matrix(np.array(mat(inp["matrix"])), nonorthogonal=True)
    return {"quaternion": q_out(canonical([q.w, q.x, q.y, q.z]))}


def from_rotation_vector(inp):
    fields(inp, ["rotation_vector"], ["degrees"])
    no_degrees(inp)
    return out(quaternion.from_rotation_vector(vec(inp["rotation_vector"])))


def to_rotation_vector(inp):
    q = one(inp, "degrees")
    no_degrees(inp)
    return {"rotation_vector": quaternion.as_rotation_vector(q).tolist()}


def zyz_only(seq):
    if seq != "ZYZ":
        raise Unsupported("numpy-quaternion's only Euler convention is intrinsic ZYZ")


def from_euler(inp):
    fields(inp, ["seq", "angles"], ["degrees"])
    no_degrees(inp)
    zyz_only(seq_of(inp))
    q = quaternion.from_euler_angles(*vec(inp["angles"]))
    return {"quaternion": q_out(canonical([q.w, q.x, q.y, q.z]))}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    no_degrees(inp)
    zyz_only(seq_of(inp))
    angles = quaternion.as_euler_angles(Q(quat(inp["q"]))).tolist()
    return {"angles": angles, "gimbal_lock": gimbal_flag("ZYZ", angles)}


def slerp(inp):
    fields(inp, ["q0", "q1", "t"], ["shortest"])
    q0, q1 = Q(quat(inp["q0"], "q0")), Q(quat(inp["q1"], "q1"))
    shortest = flag(inp, "shortest") if "shortest" in inp else True
    if shortest and (q0.w * q1.w + q0.x * q1.x + q0.y * q1.y + q0.z * q1.z) < 0:
        raise Unsupported("numpy-quaternion's slerp has no shortest-path option")
    return out(quaternion.slerp_evaluate(q0, q1, num(inp["t"], "t")))


def angular_distance(inp):
    fields(inp, ["a", "b"], ["degrees"])
    no_degrees(inp)
    a, b = Q(quat(inp["a"], "a")), Q(quat(inp["b"], "b"))
    return {"angle": float(quaternion.rotation_intrinsic_distance(a, b))}


def mean(inp):
    fields(inp, ["quaternions"], ["weights"])
    if weights_of(inp) is not None:
        raise Unsupported("numpy-quaternion's mean rotor takes no weights")
    qs = quaternion.as_quat_array(np.array(quats(inp["quaternions"]), dtype=float))
    q = quaternion.mean_rotor_in_chordal_metric(qs)
    return {"quaternion": q_out(canonical([q.w, q.x, q.y, q.z]))}


for f in [divide_left, power, rotate_vector, from_matrix, from_rotation_vector,
          to_rotation_vector, from_euler, to_euler, slerp, angular_distance, mean]:
    H[f.__name__] = f


def classify(op, e):
    if isinstance(e, ZeroDivisionError):
        return "invalid_quaternion"
    return None


if __name__ == "__main__":
    serve(ABOUT, H, classify)
