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
# u64 (integer 0..2^64-1), listQ, listV, listnum, liststr, listbool, listint, layout, repr.
# The fields of every operation and their kinds are read from registry.json, which
# `versor ops --json` writes from the service's operation table (a Rust test fails when the copy
# here drifts from it); this module only maps the registry's kinds to the parser's.
KINDS = {
    "quaternion": "Q", "vector3": "V", "matrix3": "M", "number": "num", "bool": "bool",
    "string": "seq", "euler_sequence": "seq", "frame": "seq", "layout": "layout",
    "representation": "repr", "u64": "u64", "integer": "u64",
    "list<number>": "listnum", "list<quaternion>": "listQ", "list<vector3>": "listV",
    "list<string>": "liststr", "list<bool>": "listbool", "list<integer>": "listint",
}
# Where the parser reads a field more loosely than its kind, on purpose: spline's `order` is
# read as any number, so that the service (not this parser) refuses a fraction or a 3.
KIND_OVERRIDES = {("spline", "order"): "num"}

# The fields of each operation that are quaternions used as rotations (normalised, so a zero or
# non-finite one is invalid_quaternion): semantics the wire names cannot tell. The modules of
# later operations add theirs (their WIRE: op -> fields).
ROTATION_FIELDS = {
    "rotate_vector": ("q",), "relative": ("a", "b"), "angular_distance": ("a", "b"),
    "slerp": ("q0", "q1"), "mean": ("quaternions",), "to_axis_angle": ("q",),
    "to_rotation_vector": ("q",), "to_matrix": ("q",), "to_euler": ("q",), "to_mrp": ("q",),
}


def _registry():
    import json
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "registry.json")
    with open(path, encoding="utf-8") as f:
        return json.load(f)["operations"]


def _kind(op, field):
    return KIND_OVERRIDES.get((op, field["name"]), KINDS[field["kind"]])


import cases_more  # noqa: E402
import cases_motion  # noqa: E402
import cases_spline  # noqa: E402

for _module in (cases_more, cases_motion, cases_spline):
    ROTATION_FIELDS.update(_module.WIRE)

# op: (family, required fields, optional fields, rotation-quaternion fields, response fields;
# an optional response field is named with a trailing "?").
OPS = {
    o["name"]: (
        o["family"],
        {f["name"]: _kind(o["name"], f) for f in o["request"] if f["required"]},
        {f["name"]: _kind(o["name"], f) for f in o["request"] if not f["required"]},
        ROTATION_FIELDS.get(o["name"], ()),
        {f["name"] + ("" if f["required"] else "?"): _kind(o["name"], f) for f in o["response"]},
    )
    for o in _registry()
}

import batch  # noqa: E402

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
