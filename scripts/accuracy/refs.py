"""Unrounded mpmath references: the corpus generator's `expect`, without its rounding to f64.

vectors/gen/expect.py computes every operation's answer at 50 digits from the exact f64 inputs and
rounds it once, through `mpq.f64`. Here that function (and every module's copy of it) is replaced
by one that returns the mpf unchanged, so `exact(op, body)` is the 50-digit answer itself. Nothing
in vectors/gen is edited; only this process's imported copies are patched.
"""

import os
import sys

from mpmath import mp, mpf

GEN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "vectors", "gen")
sys.path.insert(0, os.path.normpath(GEN))

import mpq  # noqa: E402
import expect  # noqa: E402  (imports cases_more, batch, ... which import f64 by name)
import wire  # noqa: E402

import batch  # noqa: E402
import cases_more  # noqa: E402
import cases_motion  # noqa: E402
import cases_spline  # noqa: E402

Refused = mpq.Refused


def _no_round(x):
    """`f64` without the rounding: the exact value, still refusing what overflows f64."""
    x = mpf(x)
    mpq.check_finite_f64(x)
    return x


def _patch():
    """Every generator module's f64 (they import it by name) becomes _no_round."""
    gen = os.path.normpath(GEN)
    for m in list(sys.modules.values()):
        f = getattr(m, "__file__", None) or ""
        if os.path.dirname(os.path.abspath(f)) == gen and hasattr(m, "f64"):
            m.f64 = _no_round


_patch()

import cases  # noqa: E402

cases_motion.install(cases, expect, {})
cases_spline.install(cases, expect, {})
_patch()  # modules imported by the installs

assert mp.dps >= 40, mp.dps


def exact(op, body):
    """(exact body with mpf numbers, corpus rule) or raises Refused.

    As expect.expect, without what only the corpus needs (its tolerance and the tolerance lint):
    parse the request, then the op's evaluator with its own second-formula checks."""
    p = wire.parse(op, body)
    out, rule, _tol = getattr(expect, "e_" + op)(p, [])
    return out, rule


def to_json(x):
    """An exact body as JSON-able data: mpf as a string of 45 significant digits."""
    if isinstance(x, dict):
        return {k: to_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [to_json(v) for v in x]
    if isinstance(x, bool) or isinstance(x, str) or x is None:
        return x
    return "m" + mp.nstr(mpf(x), 45, strip_zeros=False, min_fixed=1, max_fixed=0)


def from_json(x):
    if isinstance(x, dict):
        return {k: from_json(v) for k, v in x.items()}
    if isinstance(x, list):
        return [from_json(v) for v in x]
    if isinstance(x, str) and x.startswith("m"):
        return mpf(x[1:])
    return x
