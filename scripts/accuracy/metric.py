"""The error of an answer against the exact one, in units of eps = 2**-52.

An answer body is split into *groups* of numbers, each measured normwise:

    err(group) = max_i |got_i - exact_i| / max_i |exact_i| / eps

(absolute, |got - exact| / eps, when the exact group is all zero). A group is one field of the
response (a quaternion, a vector, a matrix, the three Euler angles, one angle), or, in a batch
answer and in lists of quaternions or vectors, one item. The error of the answer is the largest of
its groups'. Quaternions are compared up to sign (min over +got and -got) where the corpus rule
of the vector says the sign is not part of the answer (`rotation`, `rotation_items`), and always
for scipy's answers (scipy does not fix the sign as versor's contract does).

Euler angles (`to_euler`): the angles are compared directly when got and exact are on the same
branch (error below 1e6 eps, i.e. 2e-10 relative); otherwise (a different but equivalent split
near gimbal lock, or +pi against -pi) the error is that of the quaternion of got's angles against
the quaternion of the exact angles, and the answer is counted as `via_quaternion`.
"""

from mpmath import mp, mpf

EPS = mpf(2) ** -52
BATCH_OPS = {"inverse_batch", "relative_batch", "angular_distance_batch", "magnitude_batch",
             "power_batch", "slerp_batch", "approx_equal_batch"}
SIGN_FREE_RULES = {"rotation", "rotation_items", "align_single"}
BRANCH_LIMIT = 1e6
# The reference works at 50 digits on normalised quaternions, so an answer that is exactly 0 (the
# angle between a and 2a) comes out as noise of ~1e-52. A part of the answer whose exact values
# are all below NOISE is taken as 0 (its error is then absolute), except for the algebra, which
# does not normalise and is exact to 50 digits relative even at 1e-300.
NOISE = mpf(10) ** -40
ALGEBRA = {"add", "subtract", "multiply", "conjugate", "norm", "normalize", "inverse",
           "divide_left", "divide_right", "dot", "exp", "log"}


def normwise(got, ex, sign_free=False, snap=False):
    """max |got - exact| / max |exact| in eps (absolute when exact is 0); got floats, ex mpf."""
    scale = max(abs(e) for e in ex)
    if snap and scale < NOISE:
        ex, scale = [mpf(0)] * len(ex), 0
    best = None
    for s in ((1, -1) if sign_free else (1,)):
        d = max(abs(mpf(s * g) - e) for g, e in zip(got, ex))
        best = d if best is None else min(best, d)
    if scale == 0:
        return float(best / EPS)
    return float(best / scale / EPS)


def _numeric(x):
    """Whether a field holds numbers (not a flag like `equal`, `gimbal_lock`, warnings)."""
    if isinstance(x, (bool, str)) or x is None:
        return False
    if isinstance(x, (list, tuple)):
        return bool(x) and _numeric(x[0])
    return True


def _is_q(x):
    return isinstance(x, dict) and set(x) == {"w", "x", "y", "z"}


def _qlist(x):
    return [x["w"], x["x"], x["y"], x["z"]]


def groups(op, field, got, ex):
    """Pairs (got numbers, exact numbers, is_quaternion) of one response field."""
    if isinstance(ex, bool) or isinstance(ex, str) or ex is None:
        return []
    if _is_q(ex):
        return [(_qlist(got), _qlist(ex), True)]
    if not isinstance(ex, (list, tuple)):
        return [([got], [ex], False)]
    if len(ex) != len(got):
        raise ValueError(f"{field}: {len(got)} numbers, expected {len(ex)}")
    if not ex:
        return []
    if all(_is_q(e) for e in ex):
        return [(_qlist(g), _qlist(e), True) for g, e in zip(got, ex)]
    if all(isinstance(e, (list, tuple)) for e in ex):
        if field == "matrix":
            return [([c for r in got for c in r], [c for r in ex for c in r], False)]
        return [(list(g), list(e), False) for g, e in zip(got, ex)]
    if op in BATCH_OPS:
        k = 4 if field == "quaternions" else 1
        return [(got[i:i + k], ex[i:i + k], k == 4) for i in range(0, len(ex), k)]
    return [(list(got), list(ex), False)]


def error(op, got, ex, rule, body=None, sign_free=False):
    """(error in eps, note) of a response body `got` against the exact body `ex`."""
    sign_free = sign_free or rule in SIGN_FREE_RULES
    worst, note = 0.0, ""
    for field, e in ex.items():
        if field == "warnings" or not _numeric(e):
            continue
        if field not in got:
            raise ValueError(f"missing field {field}")
        snap = op not in ALGEBRA
        for g, x, isq in groups(op, field, got[field], e):
            err = normwise(g, x, sign_free and isq, snap)
            if field == "axis" and "angle" in ex and ex["angle"] > 3:  # half turn: axis sign free
                err = normwise(g, x, True)
            if op in ("to_euler", "to_davenport") and field == "angles" and err > BRANCH_LIMIT \
                    and body:
                err, note = angles_via_quaternion(op, g, x, body), "via_quaternion"
            worst = max(worst, err)
    return worst, note


def angles_via_quaternion(op, got, ex, body):
    """The error of the rotation of got's angles against the rotation of the exact angles."""
    import refs
    k = mp.pi / 180 if body.get("degrees", False) else 1
    g = [mpf(a) * k for a in got]
    e = [a * k for a in ex]
    if op == "to_euler":
        qg, qe = refs.mpq.from_euler(body["seq"], g), refs.mpq.from_euler(body["seq"], e)
    else:
        cm = refs.cases_more
        axes, intrinsic = cm._unit_axes(body["axes"]), cm._intrinsic(body["order"])
        qg, qe = cm.davenport_quat(axes, intrinsic, g), cm.davenport_quat(axes, intrinsic, e)
    return _qerr(qg, qe)


def _qerr(qg, qe):
    scale = max(abs(e) for e in qe)
    d = min(max(abs(s * g - e) for g, e in zip(qg, qe)) for s in (1, -1))
    return float(d / scale / EPS)
