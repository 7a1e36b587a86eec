"""transforms3d behind the versor adapter protocol.

Quaternions are [w, x, y, z] arrays (scalar first, as the contract); Euler angles use axes
strings, 's' + letters for static (extrinsic, the contract's lowercase) and 'r' + letters for
rotating (intrinsic, uppercase) frames, all 24 sequences.
"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "_shared"))

import numpy as np  # noqa: E402
import transforms3d  # noqa: E402
import transforms3d.euler as te  # noqa: E402
import transforms3d.quaternions as tq  # noqa: E402
from versor_adapter import (  # noqa: E402
    Unsupported, canonical, fields, flag, gimbal_flag, mat, no_form, num, only_default, q_out,
    quat, seq_of, serve, vec,
)

ABOUT = {"library": "transforms3d", "version": transforms3d.__version__, "language": "python",
         "adapter": "0.1"}


def out(q):
    return {"quaternion": q_out(q)}


def pair(inp):
    fields(inp, ["a", "b"])
    return np.array(quat(inp["a"], "a")), np.array(quat(inp["b"], "b"))


def one(inp, *optional):
    fields(inp, ["q"], optional)
    return np.array(quat(inp["q"], "q"))


def no_degrees(inp):
    only_default(inp, "degrees", False, "transforms3d has no degrees option")


def axes(seq):
    # transforms3d knows every valid sequence; anything else it rejects itself (KeyError).
    if seq.islower():
        return "s" + seq
    if seq.isupper():
        return "r" + seq.lower()
    return seq  # mixed case: let the library refuse it


def from_euler(inp):
    fields(inp, ["seq", "angles"], ["degrees"])
    no_degrees(inp)
    return {"quaternion": q_out(canonical(te.euler2quat(*vec(inp["angles"]), axes=axes(seq_of(inp)))))}


def to_euler(inp):
    fields(inp, ["q", "seq"], ["degrees"])
    no_degrees(inp)
    seq = seq_of(inp)
    angles = [float(a) for a in te.quat2euler(np.array(quat(inp["q"])), axes=axes(seq))]
    return {"angles": angles, "gimbal_lock": gimbal_flag(seq, angles)}


def from_axis_angle(inp):
    fields(inp, ["axis", "angle"], ["degrees"])
    no_degrees(inp)
    return out(tq.axangle2quat(vec(inp["axis"]), num(inp["angle"], "angle")))


def to_axis_angle(inp):
    q = one(inp, "degrees")
    no_degrees(inp)
    axis, angle = tq.quat2axangle(q)
    return {"axis": list(axis), "angle": float(angle)}


def from_matrix(inp):
    fields(inp, ["matrix"], ["orthonormalize", "tolerance"])
    if "tolerance" in inp:
        raise Unsupported("transforms3d has no orthogonality tolerance")
    return {"quaternion": q_out(canonical(tq.mat2quat(np.array(mat(inp["matrix"])))))}


def power(inp):
    fields(inp, ["q", "t"])
    q = np.array(quat(inp["q"]))
    return out(tq.qpow(q / tq.qnorm(q), num(inp["t"], "t")))


def rotate_vector(inp):
    fields(inp, ["q", "v"])
    # is_normalized=False: the library normalises q itself, as the contract asks.
    return {"vector": list(tq.rotate_vector(vec(inp["v"]), np.array(quat(inp["q"])), is_normalized=False))}


H = {
    "add": lambda i: out(np.add(*pair(i))),
    "subtract": lambda i: out(np.subtract(*pair(i))),
    "multiply": lambda i: out(tq.qmult(*pair(i))),
    "divide_left": lambda i: (lambda a, b: out(tq.qmult(tq.qinverse(a), b)))(*pair(i)),
    "divide_right": lambda i: (lambda a, b: out(tq.qmult(a, tq.qinverse(b))))(*pair(i)),
    "conjugate": lambda i: out(tq.qconjugate(one(i))),
    "norm": lambda i: {"norm": float(tq.qnorm(one(i)))},
    "inverse": lambda i: out(tq.qinverse(one(i))),
    "exp": lambda i: out(tq.qexp(one(i))),
    "log": lambda i: out(tq.qlog(one(i))),
    "to_matrix": lambda i: {"matrix": tq.quat2mat(one(i)).tolist()},
}
for f in [from_euler, to_euler, from_axis_angle, to_axis_angle, from_matrix, power, rotate_vector]:
    H[f.__name__] = f


def classify(op, e):
    if isinstance(e, KeyError) and op in ("from_euler", "to_euler"):
        return "invalid_euler_sequence"
    if isinstance(e, ZeroDivisionError):
        return "invalid_axis" if op == "from_axis_angle" else "invalid_quaternion"
    return None


if __name__ == "__main__":
    serve(ABOUT, H, classify)
