"""The adapter protocol's loop and the wire helpers every Python adapter shares.

An adapter module defines ABOUT (what it tests) and a dict HANDLERS mapping corpus ops to
functions of the wire input that return the response body; then calls serve(ABOUT, HANDLERS).
The protocol is in docs/conformance.md, section 3. The helpers here only translate between the
wire and Python numbers: they never check values the library would not check.
"""

import json
import math
import sys
import traceback
import warnings


class Unsupported(Exception):
    """The library has no such operation or option: reported as skipped, with the reason."""


class Code(Exception):
    """The library refused the input in a way that maps onto a contract error code."""

    def __init__(self, code, detail=""):
        super().__init__(detail or code)
        self.code = code


def no_form(what):
    # A request that is malformed on the wire (unknown field, wrong type, wrong length) has no
    # library call to make: the library never sees it, so it can neither pass nor fail it.
    return Unsupported(f"malformed wire input has no library form ({what})")


def fields(inp, required, optional=()):
    if not isinstance(inp, dict):
        raise no_form("input is not an object")
    for k in inp:
        if k not in required and k not in optional:
            raise no_form(f"unknown field {k!r}")
    for k in required:
        if k not in inp:
            raise no_form(f"missing field {k!r}")
    return inp


_NON_FINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def num(v, what="number"):
    """A wire number (the corpus spells non-finite ones as strings) as a float."""
    if isinstance(v, bool):
        raise no_form(f"{what} is a boolean")
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, str) and v in _NON_FINITE:
        return _NON_FINITE[v]
    raise no_form(f"{what} is not a number")


def quat(q, what="quaternion"):
    """A wire quaternion {w, x, y, z} as the tuple (w, x, y, z)."""
    if not isinstance(q, dict) or set(q) != {"w", "x", "y", "z"}:
        raise no_form(f"{what} is not {{w, x, y, z}}")
    return tuple(num(q[k], f"{what}.{k}") for k in "wxyz")


def vec(v, n=3, what="vector"):
    if not isinstance(v, list) or len(v) != n:
        raise no_form(f"{what} is not {n} numbers")
    return [num(x, what) for x in v]


def vecs(v, what="vectors"):
    if not isinstance(v, list):
        raise no_form(f"{what} is not a list")
    return [vec(x, 3, what) for x in v]


def mat(m):
    if not isinstance(m, list) or len(m) != 3:
        raise no_form("matrix is not 3 rows")
    return [vec(r, 3, "matrix row") for r in m]


def flag(inp, name):
    v = inp.get(name, False)
    if not isinstance(v, bool):
        raise no_form(f"{name} is not a boolean")
    return v


def only_default(inp, name, default, why):
    """An option the library lacks: fine at its default, unsupported otherwise."""
    if name in inp and inp[name] != default:
        raise Unsupported(why)


def q_out(q):
    w, x, y, z = (float(c) for c in q)
    return {"w": w, "x": x, "y": y, "z": z}


def _clean(v):
    # The library's numbers as it returned them: non-finite ones spelled as the corpus spells
    # them, so that a NaN answer reaches the runner (and fails) instead of breaking the JSON.
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isnan(f):
        return "NaN"
    if math.isinf(f):
        return "Infinity" if f > 0 else "-Infinity"
    if isinstance(v, int):
        return v
    return f


def serve(about, handlers, classify=None):
    """Answers requests on stdin until it closes. `classify(op, exc)` may map a library exception
    to a contract code (return None for `raised`)."""
    out = sys.stdout
    for line in sys.stdin:
        if not line.strip():
            continue
        try:
            req = json.loads(line)
            op = req.get("op")
            if op == "about":
                answer = about
            elif op not in handlers:
                answer = {"unsupported": True, "reason": f"{about['library']} has no {op}"}
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    answer = _clean(handlers[op](req.get("input")))
        except Unsupported as e:
            answer = {"unsupported": True, "reason": str(e)}
        except Code as e:
            answer = {"error": e.code}
        except Exception as e:  # noqa: BLE001 - every library exception becomes an answer
            code = classify(op, e) if classify else None
            if code:
                answer = {"error": code}
            else:
                detail = f"{type(e).__name__}: {e}".strip()
                answer = {"error": "raised", "detail": detail[:300]}
                if "--debug" in sys.argv:
                    traceback.print_exc()
        out.write(json.dumps(answer, allow_nan=False) + "\n")
        out.flush()


def canonical(q):
    """The contract's canonical sign (w > 0; where w = 0 the first non-zero of x, y, z > 0),
    applied only where the contract's op returns a rotation whose sign the input does not fix
    (from_matrix, from_euler, from_mrp, mean, align_vectors): q and -q are one rotation there,
    so choosing the sign converts the representation and changes no answer."""
    q = [float(c) for c in q]
    for c in q:
        if c != 0:
            return [-x for x in q] if c < 0 else q
    return q


def gimbal_flag(seq, angles, degrees=False):
    """For a library with no gimbal-lock flag: the contract's flag read off the library's own
    middle angle (within 1e-7 rad of +-pi/2 for Tait-Bryan, of 0 or pi for proper Euler).
    NaN angles give False, and fail on their own."""
    b = float(angles[1])
    if degrees:
        b = math.radians(b)
    proper = seq[0].lower() == seq[2].lower()
    singular = (0.0, math.pi) if proper else (math.pi / 2, -math.pi / 2)
    return any(abs(b - s) <= 1e-7 for s in singular)


def seq_of(inp, key="seq"):
    s = inp[key]
    if not isinstance(s, str):
        raise no_form(f"{key} is not a string")
    return s


def weights_of(inp):
    w = inp.get("weights")
    if w is None:
        return None
    if not isinstance(w, list):
        raise no_form("weights is not a list")
    return [num(x, "weights") for x in w]


def quats(qs, what="quaternions"):
    if not isinstance(qs, list):
        raise no_form(f"{what} is not a list")
    return [quat(q, what) for q in qs]
