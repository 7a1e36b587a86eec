"""Expected response bodies, rules and tolerances, computed with mpmath from the exact input.

`expect(op, body)` parses the request (wire.parse), computes the answer at 50 digits, checks it
by a second, independent formula (fails loudly otherwise), rounds once to f64 and returns
(expected_body, rule, tol, extra_flags), or raises mpq.Refused(code).

The tolerance of every operation is set in `TOL` below and restated in vectors/README.md.
"""

import math

import numpy as np
from mpmath import mp, mpf

import mpq
import rules
from mpq import Refused, f64
from wire import parse, mp_q, mp_v

PI = mp.pi
DEG = 180 / mp.pi
U = 2.0 ** -53  # unit roundoff


def up2(x):
    """Round a tolerance up to two significant digits."""
    x = float(x)
    if x == 0:
        return 0.0
    e = math.floor(math.log10(x))
    m = math.ceil(x / 10 ** (e - 1) - 1e-9)
    return float(f"{m}e{e - 1}")


def Qd(q):
    return {"w": f64(q[0]), "x": f64(q[1]), "y": f64(q[2]), "z": f64(q[3])}


def Vd(v):
    return [f64(c) for c in v]


def qbody(q):
    return {"quaternion": Qd(q)}


def canonical_rule(q, tol, flags):
    """Canonical outputs compare by abs, unless w is so close to 0 that its sign is rounding."""
    if abs(q[0]) <= 100 * tol:
        flags.append("SignAmbiguous")
        return "rotation"
    return "abs"


def vnorm(v):
    return mp.sqrt(sum(mpf(c) ** 2 for c in v))


# Why an operation's absolute tolerance may exceed 4 eps times the answer's size (the lint's
# limit, vectors/README.md "Tolerances"): appended to the comment of each vector it applies to.
_BATCH = "the largest item tolerance of the single operation, whose own reason is: "
TOL_WHY = {
    "dot": "absolute 5u |a||b|, since the dot product may cancel to 0 and its rounding error is "
           "relative to |a||b|, not to the dot",
    "log": "absolute 8u max(1, |ln|q||): the scalar part ln|q| of a near-unit q carries an "
           "absolute error ~u from the rounding of |q|, however small the answer",
    "power": "8u max(1, |t|) on a unit answer: the angle t theta carries |t| times theta's "
             "rounding",
    "slerp": "8u max(1, |t|) on a unit answer: t outside [0, 1] scales the rounding of the arc",
    "from_axis_angle": "8u max(1, |theta|) on a unit answer: the angle converted from degrees "
                       "carries its rounding times |theta|",
    "from_rotation_vector": "8u max(1, theta) on a unit answer: theta = |v| carries its rounding "
                            "into cos and sin of theta / 2",
    "from_euler": "8u max(1, max|angle|) on a unit answer: each angle's rounding enters the "
                  "half-angle sines and cosines",
    "from_davenport": "16u max(1, max|angle|) on a unit answer: three axis rotations, each "
                      "angle's rounding in its half-angle sine and cosine",
    "to_davenport": "32u / min(1, sin d) (d the distance from gimbal lock): the conditioning of "
                    "the angles",
    "align_vectors": "16u / g max(1, sqrt(sum w |b|^2)) (8u max(1, sqrt(w) (|a| + |b|)) for one "
                     "pair): the conditioning g of Horn's eigenvector and the vectors' scale",
    "mean": "8u / g, g = (l1 - l2) / l1 of sum w q q^T: the conditioning of its top eigenvector",
    "from_matrix": "8u + 2 delta, delta = max|M^T M - I|: expected is the nearest rotation of a "
                   "matrix delta from orthogonal (16u max(1, 1 / (1 - delta)) to orthonormalize)",
    "to_matrix": "16u on entries of size <= 1: each entry is 1 - 2(y^2 + z^2) or 2(xy +- wz) of "
                 "the normalised q, a rounding bound of a few products and sums",
    "random": "16u on a unit answer: the f64 product 2 pi u of docs/api.md's procedure carries "
              "1 ulp into cos and sin",
    "convert": "the single conversions' absolute tolerances, the largest over the items (a chain "
               "X -> Y: tol(to_Y) + 4 tol(from_X)); items are not checked relative to their own "
               "size",
    "integrate": "16u (1 + N + sum|w dt|) on unit answers: a few u per step, and each step angle "
                 "carries the rounding of w dt",
    "interpolate": "64u max(1, max|u|) on unit answers: the fraction u of its segment is "
                   "rounded in f64, and extrapolation scales it",
    "spline": "one absolute bound over the body, 512u max(1, |rates|, |accelerations|) max(1, "
              "|u|)^3: rounding in the keys' logarithms and the rate system (a few ulps of the "
              "rates), grown by the cubic beyond the keys; rates and accelerations are not "
              "checked relative to their own size",
}
for _op in ("power", "slerp", "mean"):
    TOL_WHY[_op + "_batch"] = _BATCH + TOL_WHY[_op]


def expect(op, body):
    p = parse(op, body)
    flags = []
    fn = globals()["e_" + op]
    out = fn(p, flags)
    body_, rule, tol = out
    tol = up2(tol) if tol else 0.0
    if rules.lint_hit(rule, tol, body_, body):
        # an absolute tolerance above 4 eps times the answer's size: only with a stated reason,
        # which build_test appends to the vector's comment (vectors/README.md, "Tolerances")
        assert op in TOL_WHY, (f"{op}: absolute tolerance {tol} > 4 eps x the answer's size "
                               f"{rules.answer_size(body_, body)} and no reason in TOL_WHY")
        flags.append(rules.TOL_MARK + " " + TOL_WHY[op])
    return body_, rule, tol, flags


# ------------------------------------------------------------------ algebra
def e_add(p, flags):
    r = mpq.qadd(mp_q(p["a"]), mp_q(p["b"]))
    return qbody(r), "rel", 2 * U


def e_subtract(p, flags):
    r = mpq.qsub(mp_q(p["a"]), mp_q(p["b"]))
    return qbody(r), "rel", 2 * U


def e_multiply(p, flags):
    a, b = mp_q(p["a"]), mp_q(p["b"])
    r = mpq.qmul(a, b)
    # second formula: matrix form of the left multiplication
    aw, ax, ay, az = a
    L = [[aw, -ax, -ay, -az], [ax, aw, -az, ay], [ay, az, aw, -ax], [az, -ay, ax, aw]]
    r2 = [sum(L[i][k] * b[k] for k in range(4)) for i in range(4)]
    assert mpq.maxdiff(r, r2) <= mpq.EPS_CHECK * (1 + mpq.qnorm(a) * mpq.qnorm(b))
    return qbody(r), "rel", 9 * U


def e_conjugate(p, flags):
    return qbody(mpq.qconj(mp_q(p["q"]))), "rel", 0.0


def e_norm(p, flags):
    q = mp_q(p["q"])
    n = mpq.qnorm(q)
    return {"norm": f64(n)}, "rel", 4 * U


def e_normalize(p, flags):
    q = mp_q(p["q"])
    u = mpq.qunit(q)
    return qbody(u), "abs", 4 * U


def e_inverse(p, flags):
    q = mp_q(p["q"])
    r = mpq.qinv(q)
    assert mpq.maxdiff(mpq.qmul(q, r), (1, 0, 0, 0)) < mpq.EPS_CHECK
    return qbody(r), "rel", 8 * U


def _divide(a, b, left):
    if left:
        if all(c == 0 for c in a):
            raise Refused("invalid_quaternion", "a = 0")
        r = mpq.qmul(mpq.qinv(a), b)
        assert mpq.maxdiff(mpq.qmul(a, r), b) <= mpq.EPS_CHECK * (1 + mpq.qnorm(b))
    else:
        if all(c == 0 for c in b):
            raise Refused("invalid_quaternion", "b = 0")
        r = mpq.qmul(a, mpq.qinv(b))
        assert mpq.maxdiff(mpq.qmul(r, b), a) <= mpq.EPS_CHECK * (1 + mpq.qnorm(a))
    return r


def e_divide_left(p, flags):
    return qbody(_divide(mp_q(p["a"]), mp_q(p["b"]), True)), "rel", 16 * U


def e_divide_right(p, flags):
    return qbody(_divide(mp_q(p["a"]), mp_q(p["b"]), False)), "rel", 16 * U


def e_dot(p, flags):
    a, b = mp_q(p["a"]), mp_q(p["b"])
    d = mpq.qdot(a, b)
    # abs with a tolerance scaled by |a||b|: the dot may cancel to ~0
    return {"dot": f64(d)}, "abs", 5 * U * mpq.qnorm(a) * mpq.qnorm(b) or U


def e_exp(p, flags):
    q = mp_q(p["q"])
    r = mpq.qexp(q)
    lg = mpq.qlog(r) if any(r) else None
    vn = vnorm(q[1:])
    if lg is not None and vn < PI:
        assert mpq.maxdiff(lg, q) < mpq.EPS_CHECK * (1 + abs(q[0]))
    return qbody(r), "rel", 8 * U * max(1, vn)


def e_log(p, flags):
    q = mp_q(p["q"])
    r = mpq.qlog(q)
    back = mpq.qexp(r)
    assert mpq.maxdiff(back, q) <= mpq.EPS_CHECK * mpq.qnorm(q)
    return qbody(r), "abs", 8 * U * max(1, abs(r[0]))


def e_power(p, flags):
    q = mp_q(p["q"])
    t = mpf(p["t"])
    if all(c == 0 for c in q):
        raise Refused("invalid_quaternion", "q = 0")
    u = mpq.qscale(q, 1 / mpq.qnorm(q))
    r = mpq.qexp(mpq.qscale(mpq.qlog(u), t))
    # second formula: closed form [cos(t th), sin(t th) n] with th = atan2(|v|, w)
    vn = vnorm(u[1:])
    if vn == 0:
        n = [mpf(1), mpf(0), mpf(0)] if u[0] < 0 else [mpf(0)] * 3
        th = PI if u[0] < 0 else mpf(0)
    else:
        n = [c / vn for c in u[1:]]
        th = mp.atan2(vn, u[0])
    r2 = (mp.cos(t * th),) + tuple(mp.sin(t * th) * c for c in n)
    assert mpq.maxdiff(r, r2) < mpq.EPS_CHECK * (1 + abs(t))
    return qbody(r), "abs", 8 * U * max(1, abs(t))


# ------------------------------------------------------------------ rotations
def e_rotate_vector(p, flags):
    q = mp_q(p["q"])
    if p.get("inverse", False):
        q = mpq.qconj(q)  # the inverse rotation
    v = mp_v(p["v"])
    r = mpq.rotate(q, v)
    M = mpq.rot_matrix(q)
    r2 = [sum(M[i][k] * v[k] for k in range(3)) for i in range(3)]
    assert mpq.maxdiff(r, r2) <= mpq.EPS_CHECK * (1 + vnorm(v))
    return {"vector": Vd(r)}, "rel", 16 * U


def e_relative(p, flags):
    # a* b from the exact (unnormalised) product, divided by the exact norms once: a part that
    # is exactly 0 stays 0, as rel_parts needs
    A, B = mp_q(p["a"]), mp_q(p["b"])
    a, b = mpq.qunit(A), mpq.qunit(B)  # refuses a zero
    r = mpq.qscale(mpq.qmul(mpq.qconj(A), B), 1 / (mpq.qnorm(A) * mpq.qnorm(B)))
    assert mpq.maxdiff(mpq.qmul(a, r), b) < mpq.EPS_CHECK
    # rel_parts (issue 28): the scalar part and the small vector part of a relative rotation
    # between close rotations each relative to their own size
    return qbody(r), "rel_parts", 8 * U


def e_angular_distance(p, flags):
    # the angle of a* b from the exact (unnormalised) product: atan2 is scale-free, and an exact
    # 0 (b a multiple of a) stays 0, as a relative tolerance needs
    r = mpq.qmul(mpq.qconj(mp_q(p["a"])), mp_q(p["b"]))
    ang = 2 * mp.atan2(vnorm(r[1:]), abs(r[0]))
    a, b = mpq.qunit(mp_q(p["a"])), mpq.qunit(mp_q(p["b"]))
    ang2 = 2 * mp.acos(min(1, abs(mpq.qdot(a, b))))
    assert abs(ang - ang2) < mpf(10) ** -20  # acos is ill-conditioned near 0: loose on purpose
    deg = p.get("degrees", False)
    if deg:
        ang *= DEG
    # relative to the angle (issue 28): a small angle of nearly equal rotations must keep its
    # digits; the degree conversion adds at most 1u
    return {"angle": f64(ang)}, "rel", 8 * U


def e_slerp(p, flags):
    t = mpf(p["t"])
    r = mpq.slerp(mp_q(p["q0"]), mp_q(p["q1"]), t, p.get("shortest", True))
    return qbody(r), "abs", 8 * U * max(1, abs(t))


def e_mean(p, flags):
    qs = [mp_q(q) for q in p["quaternions"]]
    ws = [mpf(w) for w in p["weights"]] if p.get("weights") else [mpf(1)] * len(qs)
    if not qs:
        raise Refused("shape_mismatch", "empty")
    if len(ws) != len(qs):
        raise Refused("shape_mismatch", "weights length")
    if any(w < 0 for w in ws) or all(w == 0 for w in ws):
        raise Refused("invalid_weights", "")
    q, ev = mpq.mean(qs, ws)
    gap = (ev[0] - ev[1]) / ev[0]
    assert gap > mpf("1e-6"), "top eigenvalue (nearly) repeated: no vector for that yet"
    tol = 8 * U / gap
    # f64 check: numpy's eigh reaches the tolerance
    us = [np.array([float(c) for c in mpq.qunit(x)]) for x in qs]
    M = sum(float(w) * np.outer(u, u) for u, w in zip(us, ws))
    vals, vecs = np.linalg.eigh(M)
    v = vecs[:, -1]
    d = min(np.max(np.abs(v - np.array([float(c) for c in q]))),
            np.max(np.abs(v + np.array([float(c) for c in q]))))
    assert d <= up2(tol), (d, tol)
    rule = canonical_rule(q, tol, flags)
    return qbody(q), rule, tol


def e_align_vectors(p, flags):
    A = [mp_v(v) for v in p["a"]]
    B = [mp_v(v) for v in p["b"]]
    if not A or len(A) != len(B):
        raise Refused("shape_mismatch", "a, b")
    ws = [mpf(w) for w in p["weights"]] if p.get("weights") else [mpf(1)] * len(A)
    if len(ws) != len(A):
        raise Refused("shape_mismatch", "weights")
    if any(w < 0 for w in ws) or all(w == 0 for w in ws):
        raise Refused("invalid_weights", "")
    if len(A) == 1:
        return _align_single(A[0], B[0], ws[0], flags)
    q, R, ev, sv = mpq.davenport(A, B, ws)
    rm = mpq.rot_matrix(q)
    # rank-deficient B (collinear pairs): not unique
    if sv[1] < mpf("1e-30") * sv[0]:
        raise AssertionError("collinear multi-pair: use align_collinear")
    assert mpq.maxdiff(rm, R) < mpf(10) ** -30, mpq.maxdiff(rm, R)
    rssd = _rssd(A, B, ws, q)
    gap = (ev[0] - ev[1]) / (ev[0] - ev[3])
    # rotation error ~ eps / relative eigengap of Horn's matrix; rssd error ~ that times the
    # vectors' scale sqrt(sum w |b|^2)
    scale = mp.sqrt(sum(w * vnorm(b) ** 2 for b, w in zip(B, ws)))
    tol = 16 * U / gap * max(1, scale)
    _check_align_f64(A, B, ws, q, rssd, tol)
    body = {"quaternion": Qd(q), "rssd": f64(rssd)}
    return body, canonical_rule(q, tol, flags), tol


def _rssd(A, B, ws, q):
    s = 0
    for a, b, w in zip(A, B, ws):
        rb = mpq.rotate(q, b)
        s += w * sum((x - y) ** 2 for x, y in zip(a, rb))
    return mp.sqrt(s)


def _check_align_f64(A, B, ws, q, rssd, tol):
    a = np.array([[float(c) for c in v] for v in A])
    b = np.array([[float(c) for c in v] for v in B])
    w = np.array([float(x) for x in ws])
    H = (w[:, None] * a).T @ b
    U_, S, Vt = np.linalg.svd(H)
    D = np.diag([1, 1, np.sign(np.linalg.det(U_) * np.linalg.det(Vt))])
    R = U_ @ D @ Vt
    Re = np.array([[float(c) for c in row] for row in mpq.rot_matrix(q)])
    assert np.max(np.abs(R - Re)) <= 2 * up2(tol), (np.max(np.abs(R - Re)), tol)
    r = math.sqrt(float(np.sum(w * np.sum((a - b @ R.T) ** 2, axis=1))))
    assert abs(r - float(rssd)) <= up2(tol), (r, rssd, tol)


def _align_single(a, b, w, flags):
    na, nb = vnorm(a), vnorm(b)
    if na == 0 or nb == 0:
        raise Refused("invalid_axis", "zero vector in a single pair")
    ah = [c / na for c in a]
    bh = [c / nb for c in b]
    d = sum(x * y for x, y in zip(ah, bh))
    cr = [bh[1] * ah[2] - bh[2] * ah[1], bh[2] * ah[0] - bh[0] * ah[2], bh[0] * ah[1] - bh[1] * ah[0]]
    rssd = mp.sqrt(w) * abs(na - nb)
    tol = 8 * U * max(1, mp.sqrt(w) * (na + nb))
    if d + 1 < mpf(10) ** -30:  # anti-parallel: any half turn about an axis normal to b
        flags.append("NonUniqueAlignment")
        # representative: half turn about the axis normal to b closest to x (or y)
        e = [mpf(1), mpf(0), mpf(0)] if abs(bh[0]) < mpf("0.9") else [mpf(0), mpf(1), mpf(0)]
        ax = [bh[1] * e[2] - bh[2] * e[1], bh[2] * e[0] - bh[0] * e[2], bh[0] * e[1] - bh[1] * e[0]]
        q = mpq.canonical(mpq.axis_angle_quat(ax, PI))
        body = {"quaternion": Qd(q), "rssd": f64(rssd), "warnings": ["rotation_not_unique"]}
        return body, "align_single", tol
    # shortest arc taking b^ to a^: q = [1 + d, b^ x a^] normalised
    q = (1 + d,) + tuple(cr)
    q = mpq.canonical(mpq.qscale(q, 1 / mpq.qnorm(q)))
    assert mpq.maxdiff(mpq.rotate(q, bh), ah) < mpq.EPS_CHECK
    flags.append("SinglePair")
    return {"quaternion": Qd(q), "rssd": f64(rssd)}, canonical_rule(q, tol, flags), tol


# random: SplitMix64 + Shoemake, exactly as docs/api.md
MASK = 2**64 - 1


def splitmix(seed):
    state = seed
    while True:
        state = (state + 0x9E3779B97F4A7C15) & MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        yield z ^ (z >> 31)


def random_uniforms(seed, count):
    g = splitmix(seed)
    out = []
    for _ in range(count):
        out.append(tuple((next(g) >> 11) * 2.0 ** -53 for _ in range(3)))
    return out


def shoemake_mp(u1, u2, u3):
    r1 = mp.sqrt(1 - mpf(u1))
    r2 = mp.sqrt(mpf(u1))
    t1 = 2 * PI * mpf(u2)
    t2 = 2 * PI * mpf(u3)
    q = (r2 * mp.cos(t2), r1 * mp.sin(t1), r1 * mp.cos(t1), r2 * mp.sin(t2))
    # second formula: unit norm, and the same point through the complex-pair form
    z1 = r1 * mp.expj(t1)
    z2 = r2 * mp.expj(t2)
    q2 = (z2.real, z1.imag, z1.real, z2.imag)
    assert mpq.maxdiff(q, q2) < mpq.EPS_CHECK and abs(mpq.qnorm(q) - 1) < mpq.EPS_CHECK
    assert abs(q[0]) > mpf("1e-12"), "w within rounding of 0: canonical sign fragile"
    return mpq.canonical(q)


def shoemake_f64(u1, u2, u3):
    r1, r2 = math.sqrt(1 - u1), math.sqrt(u1)
    t1, t2 = 2 * math.pi * u2, 2 * math.pi * u3
    q = [r2 * math.cos(t2), r1 * math.sin(t1), r1 * math.cos(t1), r2 * math.sin(t2)]
    return [-c for c in q] if q[0] < 0 else q


HAAR_COUNT_MIN = 100000


def e_random(p, flags):
    count = p.get("count", 1)
    if count == 0:
        raise Refused("shape_mismatch", "count 0")
    if count > 10_000_000:
        raise Refused("batch_too_large", "count")
    us = random_uniforms(p["seed"], count)
    if count >= HAAR_COUNT_MIN:
        # the mean of q q^T over Haar is I/4; per entry sigma <= 1/(4 sqrt(N)); tol = 6 sigma
        tol = 6 / (4 * math.sqrt(count))
        qs = np.array([shoemake_f64(*u) for u in us])
        m = qs.T @ qs / count
        assert np.max(np.abs(m - np.eye(4) / 4)) <= tol / 2, "seed unluckily far from I/4"
        body = {"count": count, "unit_tol": 1e-15,
                "mean_outer": [[0.25 if i == j else 0.0 for j in range(4)] for i in range(4)]}
        flags.append("HaarStatistics")
        return body, "haar_statistics", tol
    qs = [Qd(shoemake_mp(*u)) for u in us]
    return {"quaternions": qs}, "abs", 16 * U


# ------------------------------------------------------------------ conversions
def _angle_in(p, x):
    return mpf(x) / DEG if p.get("degrees", False) else mpf(x)


def e_from_axis_angle(p, flags):
    th = _angle_in(p, p["angle"])
    axis = mp_v(p["axis"])
    q = mpq.axis_angle_quat(axis, th)
    if vnorm(axis) != 0:
        back = mpq.rot_matrix(q)
        n = vnorm(axis)
        k = [c / n for c in axis]
        # Rodrigues: R = I + sin th K + (1 - cos th) K^2
        K = [[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]]
        K2 = mpq.matmul(K, K)
        Rr = [[(1 if i == j else 0) + mp.sin(th) * K[i][j] + (1 - mp.cos(th)) * K2[i][j]
               for j in range(3)] for i in range(3)]
        assert mpq.maxdiff(back, Rr) < mpq.EPS_CHECK
    tol = 8 * U * max(1, abs(th)) if p.get("degrees", False) else 8 * U
    return qbody(q), "abs", tol


def e_to_axis_angle(p, flags):
    axis, ang = mpq.to_axis_angle(mp_q(p["q"]))
    u = mpq.qunit(mp_q(p["q"]))
    back = mpq.axis_angle_quat(axis, ang)
    assert mpq.qclose_up_to_sign(back, u) < mpq.EPS_CHECK
    if p.get("degrees", False):
        ang *= DEG
    # rule axis_angle: the angle relative to its size, the (unit) axis absolute
    return {"axis": Vd(axis), "angle": f64(ang)}, "axis_angle", 8 * U


def e_from_rotation_vector(p, flags):
    v = [_angle_in(p, c) for c in p["rotation_vector"]]
    th = vnorm(v)
    if th == 0:
        q = (mpf(1), mpf(0), mpf(0), mpf(0))
    else:
        q = mpq.axis_angle_quat(v, th)
    back = mpq.qexp((0,) + tuple(c / 2 for c in v))
    assert mpq.maxdiff(q, back) < mpq.EPS_CHECK
    return qbody(q), "abs", 8 * U * max(1, th)


def e_to_rotation_vector(p, flags):
    axis, ang = mpq.to_axis_angle(mp_q(p["q"]))
    rv = [c * ang for c in axis]
    u = mpq.qunit(mp_q(p["q"]))
    back = mpq.qexp((0,) + tuple(c / 2 for c in rv))
    assert mpq.qclose_up_to_sign(back, u) < mpq.EPS_CHECK
    if p.get("degrees", False):
        rv = [c * DEG for c in rv]
    # normwise relative: a rotation vector of a small angle is small
    return {"rotation_vector": Vd(rv)}, "rel", 8 * U


def _shepperd_f64(m):
    tr = m[0][0] + m[1][1] + m[2][2]
    d = [tr, m[0][0], m[1][1], m[2][2]]
    k = max(range(4), key=lambda i: d[i])
    if k == 0:
        w = math.sqrt(1 + tr) / 2
        q = [w, (m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
             (m[1][0] - m[0][1]) / (4 * w)]
    else:
        i = k - 1
        j, kk = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1 + 2 * m[i][i] - tr) / 2
        v = [0.0] * 3
        v[i] = s
        v[j] = (m[j][i] + m[i][j]) / (4 * s)
        v[kk] = (m[kk][i] + m[i][kk]) / (4 * s)
        q = [(m[kk][j] - m[j][kk]) / (4 * s)] + v
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def e_from_matrix(p, flags):
    m = [[mpf(c) for c in row] for row in p["matrix"]]
    tolerance = mpf(p.get("tolerance", 1e-6))
    orth = p.get("orthonormalize", False)
    q, err = mpq.from_matrix(m, orth, tolerance)
    if orth:
        tol = 16 * U * max(1, 1 / (1 - min(err, mpf("0.5"))))
        # the SVD polar factor in f64 reaches it
        Um, _, Vt = np.linalg.svd(np.array([[float(c) for c in r] for r in p["matrix"]]))
        P = Um @ Vt
        got = _shepperd_f64(P.tolist())
    else:
        # accepted as it is: any Shepperd-type formula lands within ~err of the polar factor
        tol = 8 * U + 2 * err
        got = _shepperd_f64(p["matrix"])
    d = min(max(abs(a - float(b)) for a, b in zip(got, q)),
            max(abs(a + float(b)) for a, b in zip(got, q)))
    assert d <= up2(tol), (d, tol, p)
    if err > 1e-12 and not orth:
        flags.append("NonOrthogonal")
    return qbody(q), canonical_rule(q, tol, flags), tol


def e_to_matrix(p, flags):
    q = mp_q(p["q"])
    M = mpq.rot_matrix(q)
    M2 = mpq.rot_matrix_by_sandwich(q)
    assert mpq.maxdiff(M, M2) < mpq.EPS_CHECK
    return {"matrix": [Vd(r) for r in M]}, "abs", 16 * U


SEQS = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
SEQS = SEQS + [s.upper() for s in SEQS]


def check_seq(seq):
    if len(seq) != 3 or not (seq.islower() or seq.isupper()) or seq.lower() not in SEQS:
        raise Refused("invalid_euler_sequence", seq)


def e_from_euler(p, flags):
    check_seq(p["seq"])
    ang = [_angle_in(p, a) for a in p["angles"]]
    q = mpq.canonical(mpq.from_euler(p["seq"], ang))
    # second formula: the matrix product of the elementary rotations
    mats = [mpq.rot_matrix(mpq.elem(mpq.AX[s.lower()], a)) for s, a in zip(p["seq"], ang)]
    if p["seq"].isupper():
        R = mpq.matmul(mpq.matmul(mats[0], mats[1]), mats[2])
    else:
        R = mpq.matmul(mpq.matmul(mats[2], mats[1]), mats[0])
    assert mpq.maxdiff(R, mpq.rot_matrix(q)) < mpq.EPS_CHECK
    tol = 8 * U * max(1, max(abs(a) for a in ang))
    return qbody(q), canonical_rule(q, tol, flags), tol


def e_to_euler(p, flags):
    check_seq(p["seq"])
    ang, dist = mpq.to_euler(mp_q(p["q"]), p["seq"])  # checked there by building it back
    lock = bool(dist <= mpf(1e-7))
    if abs(dist - mpf(1e-7)) < mpf("1e-9"):
        flags.append("GimbalThreshold")
    if dist <= mpf("1e-6"):
        flags.append("NearGimbalLock")
    if p.get("degrees", False):
        ang = [a * DEG for a in ang]
    return {"angles": Vd(ang), "gimbal_lock": lock}, "euler", 16 * U


def e_from_mrp(p, flags):
    pv = mp_v(p["mrp"])
    n2 = sum(c * c for c in pv)
    q = ((1 - n2) / (1 + n2),) + tuple(2 * c / (1 + n2) for c in pv)
    q = mpq.canonical(q)
    # second formula: the rotation angle is 4 atan |p| about p/|p|
    if n2 != 0:
        with mp.workdps(500):  # 4 atan(1e200) = 2 pi - 4e-200 needs the digits
            n = mp.sqrt(n2)
            q2 = mpq.canonical(mpq.axis_angle_quat(pv, 4 * mp.atan(n)))
            assert min(max(abs(a - s * b) / (abs(a) + mpf(10) ** -400) for a, b in zip(q, q2))
                       for s in (1, -1)) < mpq.EPS_CHECK
    tol = 8 * U
    return qbody(q), canonical_rule(q, tol, flags), tol


def e_to_mrp(p, flags):
    u = mpq.qunit(mp_q(p["q"]))
    if u[0] < 0:
        u = mpq.qscale(u, -1)
    mrp = [c / (1 + u[0]) for c in u[1:]]
    axis, ang = mpq.to_axis_angle(u)
    m2 = [c * mp.tan(ang / 4) for c in axis]
    assert mpq.maxdiff(mrp, m2) < mpq.EPS_CHECK
    # normwise relative: the MRP of a small angle is small (|p| = tan(angle / 4))
    return {"mrp": Vd(mrp)}, "rel", 8 * U


# ------------------------------------------------------------------ batch (batch.py)
def e_convert(p, flags):
    import batch
    return batch.e_convert(p, flags)


def e_rotate_vectors(p, flags):
    import batch
    return batch.e_rotate_vectors(p, flags)


def e_compose(p, flags):
    import batch
    return batch.e_compose(p, flags)


# ------------------------------------------------------------------ the rest of scipy (cases_more.py)
import cases_more  # noqa: E402

globals().update({k: v for k, v in vars(cases_more).items() if k.startswith("e_")})
