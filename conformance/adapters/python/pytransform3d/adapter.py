"""pytransform3d.rotations behind the versor adapter protocol.

Quaternions are [w, x, y, z] arrays (scalar first, as the contract). The library has rotation
conversions, Euler angles for all 24 sequences (axis indices plus an extrinsic flag), slerp and
a quaternion distance; of the quaternion algebra only the conjugate.
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import pytransform3d  # noqa: E402
import pytransform3d.rotations as pr  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, canonical, fields, flag, gimbal_flag, mat, num, only_default, q_out, quat,
    seq_of, serve, vec,
)

ABOUT = {"library": "pytransform3d", "version": pytransform3d.__version__, "language": "python",
         "adapter": "0.1"}


def out(q):
    return {"quaternion": q_out(q)}


def one(inp, *optional):
    fields(inp, ["q"], optional)
    return np.array(quat(inp["q"], "q"))


def no_degrees(inp):
    only_default(inp, "degrees", False, "pytransform3d's quaternion functions take radians only")


def euler_args(seq):
    # The library takes three axis indices and a flag: it cannot receive a malformed sequence,
    # so those are the adapter's to refuse, as the closest honest answer.
    if len(seq) != 3 or not (seq.islower() or seq.isupper()) or any(c not in "xyz" for c in seq.lower()):
        raise Unsupported("pytransform3d takes axis indices: a malformed sequence has no form")
    i, j, k = ("xyz".index(c) for c in seq.lower())
    return i, j, k, seq.islower()


def from_euler(inp):
    fields(inp, ["seq", "angles"], ["degrees"])
    no_degrees(inp)
    q = pr.quaternion_from_euler(np.array(vec(inp["angles"])), *euler_args(seq_of(inp)))
    return {"quaternion": q_out(canonical(q))}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    no_degrees(inp)
    seq = seq_of(inp)
    angles = [float(a) for a in pr.euler_from_quaternion(np.array(quat(inp["q"])), *euler_args(seq))]
    return {"angles": angles, "gimbal_lock": gimbal_flag(seq, angles)}


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    if "tolerance" in inp or flag(inp, "orthonormalize"):
        raise Unsupported("pytransform3d has neither a tolerance nor an orthonormalise option here")
    return {"quaternion": q_out(canonical(pr.quaternion_from_matrix(np.array(mat(inp["matrix"])))))}


def from_axis_angle(inp):
    fields(inp, ["axis", "angle"], ["degrees"])
    no_degrees(inp)
    return out(pr.quaternion_from_axis_angle(np.array(vec(inp["axis"]) + [num(inp["angle"])])))


def to_axis_angle(inp):
    a = pr.axis_angle_from_quaternion(one(inp, "degrees"))
    no_degrees(inp)
    return {"axis": [float(x) for x in a[:3]], "angle": float(a[3])}


def angular_distance(inp):
    fields(inp, ["a", "b"], ["degrees"])
    no_degrees(inp)
    return {"angle": float(pr.quaternion_dist(np.array(quat(inp["a"])), np.array(quat(inp["b"]))))}


def slerp(inp):
    fields(inp, ["q0", "q1", "t"], ["shortest"])
    shortest = flag(inp, "shortest") if "shortest" in inp else True
    q = pr.quaternion_slerp(np.array(quat(inp["q0"])), np.array(quat(inp["q1"])),
                            num(inp["t"], "t"), shortest_path=shortest)
    return out(q)


def rotate_vector(inp):
    fields(inp, ["q", "v"])
    return {"vector": pr.q_prod_vector(np.array(quat(inp["q"])), np.array(vec(inp["v"]))).tolist()}


def from_rotation_vector(inp):
    fields(inp, ["rotation_vector"], ["degrees"])
    no_degrees(inp)
    return out(pr.quaternion_from_compact_axis_angle(np.array(vec(inp["rotation_vector"]))))


def to_rotation_vector(inp):
    q = one(inp, "degrees")
    no_degrees(inp)
    return {"rotation_vector": pr.compact_axis_angle_from_quaternion(q).tolist()}


H = {
    "conjugate": lambda i: out(pr.q_conj(one(i))),
    "to_matrix": lambda i: {"matrix": pr.matrix_from_quaternion(one(i)).tolist()},
    "to_mrp": lambda i: {"mrp": pr.mrp_from_quaternion(one(i)).tolist()},
    "from_mrp": lambda i: (fields(i, ["mrp"]), {"quaternion": q_out(canonical(
        pr.quaternion_from_mrp(np.array(vec(i["mrp"])))))})[1],
}
for f in [from_euler, to_euler, from_matrix, from_axis_angle, to_axis_angle, angular_distance,
          slerp, rotate_vector, from_rotation_vector, to_rotation_vector]:
    H[f.__name__] = f


def classify(op, e):
    if not isinstance(e, ValueError):
        return None
    m = str(e).lower()
    if op == "from_matrix" and ("orthonormal" in m or "determinant" in m or "rotation matrix" in m):
        return "not_a_rotation"
    if "axis" in m and op == "from_axis_angle":
        return "invalid_axis"
    if "quaternion" in m or "norm" in m:
        return "invalid_quaternion"
    return None


if __name__ == "__main__":
    serve(ABOUT, H, classify)
