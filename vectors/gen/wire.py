"""The wire format of every operation (docs/api.md), and a strict request parser.

`parse(op, body)` turns a request body into exact values (mpf for numbers) or raises
mpq.Refused with the error code the service must answer. The generator uses it to confirm that
every invalid vector fails with its stated code and for no other reason; the lint uses OPS to
check that inputs and expected bodies have the right shape.
"""

import math

from mpmath import mpf

from mpq import Refused

# field types: Q quaternion object, V 3-vector, M 3x3 matrix, num, bool, seq (string),
# u64 (integer 0..2^64-1), listQ, listV, listnum
ALGEBRA2 = {"a": "Q", "b": "Q"}
ALGEBRA1 = {"q": "Q"}

OPS = {
    # op: (family, required fields, optional fields, rotation-quaternion fields, response fields)
    "add": ("algebra", ALGEBRA2, {}, (), {"quaternion": "Q"}),
    "subtract": ("algebra", ALGEBRA2, {}, (), {"quaternion": "Q"}),
    "multiply": ("algebra", ALGEBRA2, {}, (), {"quaternion": "Q"}),
    "conjugate": ("algebra", ALGEBRA1, {}, (), {"quaternion": "Q"}),
    "norm": ("algebra", ALGEBRA1, {}, (), {"norm": "num"}),
    "normalize": ("algebra", ALGEBRA1, {}, (), {"quaternion": "Q"}),
    "inverse": ("algebra", ALGEBRA1, {}, (), {"quaternion": "Q"}),
    "divide_left": ("algebra", ALGEBRA2, {}, (), {"quaternion": "Q"}),
    "divide_right": ("algebra", ALGEBRA2, {}, (), {"quaternion": "Q"}),
    "dot": ("algebra", ALGEBRA2, {}, (), {"dot": "num"}),
    "exp": ("algebra", ALGEBRA1, {}, (), {"quaternion": "Q"}),
    "log": ("algebra", ALGEBRA1, {}, (), {"quaternion": "Q"}),
    "power": ("algebra", {"q": "Q", "t": "num"}, {}, (), {"quaternion": "Q"}),
    "rotate_vector": ("rotation", {"q": "Q", "v": "V"}, {"inverse": "bool"}, ("q",),
                      {"vector": "V"}),
    "relative": ("rotation", ALGEBRA2, {}, ("a", "b"), {"quaternion": "Q"}),
    "angular_distance": ("rotation", ALGEBRA2, {"degrees": "bool"}, ("a", "b"), {"angle": "num"}),
    "slerp": ("rotation", {"q0": "Q", "q1": "Q", "t": "num"}, {"shortest": "bool"},
              ("q0", "q1"), {"quaternion": "Q"}),
    "mean": ("rotation", {"quaternions": "listQ"}, {"weights": "listnum"}, ("quaternions",),
             {"quaternion": "Q", "warnings?": "liststr"}),
    "align_vectors": ("rotation", {"a": "listV", "b": "listV"}, {"weights": "listnum"}, (),
                      {"quaternion": "Q", "rssd": "num", "warnings?": "liststr"}),
    "random": ("rotation", {"seed": "u64"}, {"count": "u64"}, (), {"quaternions": "listQ"}),
    "from_axis_angle": ("conversion", {"axis": "V", "angle": "num"}, {"degrees": "bool"}, (),
                        {"quaternion": "Q"}),
    "to_axis_angle": ("conversion", ALGEBRA1, {"degrees": "bool"}, ("q",),
                      {"axis": "V", "angle": "num"}),
    "from_rotation_vector": ("conversion", {"rotation_vector": "V"}, {"degrees": "bool"}, (),
                             {"quaternion": "Q"}),
    "to_rotation_vector": ("conversion", ALGEBRA1, {"degrees": "bool"}, ("q",),
                           {"rotation_vector": "V"}),
    "from_matrix": ("conversion", {"matrix": "M"}, {"orthonormalize": "bool", "tolerance": "num"},
                    (), {"quaternion": "Q"}),
    "to_matrix": ("conversion", ALGEBRA1, {}, ("q",), {"matrix": "M"}),
    "from_euler": ("conversion", {"seq": "seq", "angles": "V"}, {"degrees": "bool"}, (),
                   {"quaternion": "Q"}),
    "to_euler": ("conversion", {"q": "Q", "seq": "seq"}, {"degrees": "bool"}, ("q",),
                 {"angles": "V", "gimbal_lock": "bool"}),
    "from_mrp": ("conversion", {"mrp": "V"}, {}, (), {"quaternion": "Q"}),
    "to_mrp": ("conversion", ALGEBRA1, {}, ("q",), {"mrp": "V"}),
}

import batch  # noqa: E402

OPS.update(batch.WIRE)

import cases_more  # noqa: E402

OPS.update(cases_more.WIRE)

import cases_motion  # noqa: E402

OPS.update(cases_motion.WIRE)

import cases_spline  # noqa: E402

OPS.update(cases_spline.WIRE)

SPECIAL = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}
U64_MAX = 2**64 - 1


def bad(why):
    raise Refused("malformed_request", why)


def is_number(x):
    return (isinstance(x, (int, float)) and not isinstance(x, bool)) or x in SPECIAL


def num(x, where):
    if isinstance(x, str) and x in SPECIAL:
        return SPECIAL[x]
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        bad(f"{where}: not a number")
    return float(x)


def parse_value(t, x, where):
    if t == "num":
        return num(x, where)
    if t == "bool":
        if not isinstance(x, bool):
            bad(f"{where}: not a boolean")
        return x
    if t == "repr":
        if x not in batch.REPRS:
            bad(f"{where}: not a representation")
        return x
    if t == "layout":
        if x not in batch.LAYOUTS:
            bad(f"{where}: not a layout")
        return x
    if t == "seq":
        if not isinstance(x, str):
            bad(f"{where}: not a string")
        return x
    if t == "u64":
        if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= U64_MAX:
            bad(f"{where}: not an unsigned 64-bit integer")
        return x
    if t == "Q":
        if not isinstance(x, dict) or set(x) != {"w", "x", "y", "z"}:
            bad(f"{where}: a quaternion is an object with exactly w, x, y, z")
        return tuple(num(x[k], f"{where}.{k}") for k in "wxyz")
    if t == "V":
        if not isinstance(x, list) or len(x) != 3:
            bad(f"{where}: not a list of 3 numbers")
        return [num(c, f"{where}[{i}]") for i, c in enumerate(x)]
    if t == "M":
        if not isinstance(x, list) or len(x) != 3:
            bad(f"{where}: not 3 rows")
        return [parse_value("V", r, f"{where}[{i}]") for i, r in enumerate(x)]
    if t.startswith("list"):
        if not isinstance(x, list):
            bad(f"{where}: not a list")
        return [parse_value(t[4:] if t != "listnum" else "num", c, f"{where}[{i}]")
                for i, c in enumerate(x)]
    raise AssertionError(t)


def nonfinite(v):
    if isinstance(v, float):
        return not math.isfinite(v)
    if isinstance(v, (list, tuple)):
        return any(nonfinite(c) for c in v)
    return False


def parse(op, body):
    """Exact parsed request (floats, ints, bools, strings) or Refused."""
    _, req, opt, rotq, _ = OPS[op]
    if not isinstance(body, dict):
        bad("body is not an object")
    for k in body:
        if k not in req and k not in opt:
            bad(f"unknown field {k!r}")
    for k in req:
        if k not in body:
            bad(f"missing field {k!r}")
    p = {k: parse_value(t, body[k], k) for k, t in {**req, **opt}.items() if k in body}
    for k in list(req) + list(opt):
        if k in p and nonfinite(p[k]) and not (OPS[op][0] == "batch" and k in batch.PER_ITEM):
            if k in rotq:
                raise Refused("invalid_quaternion", f"{k}: non-finite")
            if k in ("tolerance", "atol"):
                bad("tolerance must be a finite number > 0")
            raise Refused("non_finite_input", f"{k}: non-finite")
    if "tolerance" in p and not p["tolerance"] > 0:
        bad("tolerance must be a finite number > 0")
    return p


def mp_q(q):
    return tuple(mpf(c) for c in q)


def mp_v(v):
    return [mpf(c) for c in v]
