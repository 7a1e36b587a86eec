"""Ground truth for the versor corpus: every operation at high precision with mpmath.

Inputs are the exact f64 values parsed from a vector's `input`; every function here works on
`mpf` numbers (mp.dps = 50) and the generator rounds the results to the nearest f64 once, at the
end (`f64`). Quaternions are tuples (w, x, y, z). Nothing here uses numpy, scipy or versor.
"""

from mpmath import mp, mpf, libmp

mp.dps = 50

EPS_CHECK = mpf(10) ** -40  # two independent formulas must agree to this


class Refused(Exception):
    """The operation must be refused with the error code `code`."""

    def __init__(self, code, why=""):
        super().__init__(f"{code}: {why}")
        self.code = code


def f64(x):
    """Round an mpf to the nearest f64 (ties to even), refusing non-finite results."""
    v = libmp.to_float(mpf(x)._mpf_, rnd="n")
    if v != v or v in (float("inf"), float("-inf")):
        raise Refused("overflow", "result not a finite f64")
    return v


MAX_F64 = mpf(1.7976931348623157e308)
MIN_NORMAL = mpf(2.2250738585072014e-308)


def check_finite_f64(x):
    if abs(x) > MAX_F64 * (1 + mpf(2) ** -54):  # rounds to infinity
        raise Refused("overflow", "result not a finite f64")
    return x


# ---------------------------------------------------------------- quaternion algebra
def qm(q):
    return tuple(mpf(c) for c in q)


def qadd(a, b):
    return tuple(x + y for x, y in zip(a, b))


def qsub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def qscale(a, s):
    return tuple(x * s for x in a)


def qmul(a, b):
    aw, ax, ay, az = qm(a)
    bw, bx, by, bz = qm(b)
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def qconj(a):
    return (a[0], -a[1], -a[2], -a[3])


def qdot(a, b):
    return sum(mpf(x) * mpf(y) for x, y in zip(a, b))


def qnorm(a):
    return mp.sqrt(qdot(a, a))


def qinv(a):
    n2 = qdot(a, a)
    if n2 == 0:
        raise Refused("invalid_quaternion", "zero quaternion")
    return qscale(qconj(a), 1 / n2)


def is_subnormal_only(q):
    return all(abs(c) < MIN_NORMAL for c in q)


def qunit(q):
    """A quaternion used as a rotation: zero or subnormal-only is invalid."""
    q = qm(q)
    if is_subnormal_only(q):
        raise Refused("invalid_quaternion", "zero or subnormal-only")
    return qscale(q, 1 / qnorm(q))


def qexp(q):
    w, x, y, z = q
    vn = mp.sqrt(x * x + y * y + z * z)
    e = mp.exp(w)
    s = mp.sin(vn) / vn if vn != 0 else mpf(1)
    return (e * mp.cos(vn), e * s * x, e * s * y, e * s * z)


def qlog(q):
    w, x, y, z = q
    n = qnorm(q)
    if n == 0:
        raise Refused("invalid_quaternion", "log of zero")
    vn = mp.sqrt(x * x + y * y + z * z)
    if vn == 0:
        if w > 0:
            return (mp.log(n), mpf(0), mpf(0), mpf(0))
        return (mp.log(n), +mp.pi, mpf(0), mpf(0))  # docs/api.md: the i axis
    th = mp.atan2(vn, w)
    return (mp.log(n), th * x / vn, th * y / vn, th * z / vn)


def canonical(q):
    w, x, y, z = q
    for c in (w, x, y, z):
        if c != 0:
            return q if c > 0 else qscale(q, -1)
    return q


# ---------------------------------------------------------------- rotations
def rot_matrix(q):
    w, x, y, z = qunit(q)
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def rotate(q, v):
    u = qunit(q)
    p = qmul(qmul(u, (mpf(0),) + tuple(v)), qconj(u))
    return list(p[1:])


def rot_matrix_by_sandwich(q):
    cols = [rotate(q, e) for e in ([1, 0, 0], [0, 1, 0], [0, 0, 1])]
    return [[cols[j][i] for j in range(3)] for i in range(3)]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def transpose(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def det3(m):
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


def maxdiff(a, b):
    return max(abs(x - y) for x, y in zip(flat(a), flat(b)))


def flat(a):
    if isinstance(a, (list, tuple)):
        out = []
        for x in a:
            out.extend(flat(x))
        return out
    return [a]


def qclose_up_to_sign(a, b):
    return min(maxdiff(a, b), maxdiff(a, qscale(b, -1)))


def axis_angle_quat(axis, angle):
    ax = [mpf(c) for c in axis]
    n = mp.sqrt(sum(c * c for c in ax))
    if n == 0:
        if angle == 0:
            return (mpf(1), mpf(0), mpf(0), mpf(0))
        raise Refused("invalid_axis", "zero axis")
    s = mp.sin(angle / 2)
    return (mp.cos(angle / 2),) + tuple(s * c / n for c in ax)


def to_axis_angle(q):
    u = qunit(q)
    if u[0] < 0:
        u = qscale(u, -1)
    vn = mp.sqrt(u[1] ** 2 + u[2] ** 2 + u[3] ** 2)
    if vn == 0:
        return [mpf(1), mpf(0), mpf(0)], mpf(0)
    ang = 2 * mp.atan2(vn, u[0])
    return [c / vn for c in u[1:]], ang


def shepperd(m):
    """Matrix -> quaternion, Shepperd 1978 (sqrt of the largest of 1+tr, 1+2r_ii-tr)."""
    tr = m[0][0] + m[1][1] + m[2][2]
    d = [tr, m[0][0], m[1][1], m[2][2]]
    k = max(range(4), key=lambda i: d[i])
    if k == 0:
        w = mp.sqrt(1 + tr) / 2
        q = (w, (m[2][1] - m[1][2]) / (4 * w), (m[0][2] - m[2][0]) / (4 * w),
             (m[1][0] - m[0][1]) / (4 * w))
    else:
        i = k - 1
        j, kk = (i + 1) % 3, (i + 2) % 3
        s = mp.sqrt(1 + 2 * m[i][i] - tr) / 2
        v = [mpf(0)] * 3
        v[i] = s
        v[j] = (m[j][i] + m[i][j]) / (4 * s)
        v[kk] = (m[kk][i] + m[i][kk]) / (4 * s)
        w = (m[kk][j] - m[j][kk]) / (4 * s)
        q = (w, v[0], v[1], v[2])
    return canonical(qscale(q, 1 / qnorm(q)))


def bar_itzhack(m):
    """Matrix -> quaternion: eigenvector of the largest eigenvalue of Bar-Itzhack's K."""
    (a, b, c), (d, e, f), (g, h, i) = m
    K = mp.matrix([
        [a - e - i, d + b, g + c, h - f],
        [d + b, e - a - i, h + f, c - g],
        [g + c, h + f, i - a - e, d - b],
        [h - f, c - g, d - b, a + e + i],
    ]) / 3
    ev, vecs = mp.eigsy(K)
    k = max(range(4), key=lambda j: ev[j])
    x, y, z, w = (vecs[r, k] for r in range(4))
    return canonical(qscale((w, x, y, z), 1 / qnorm((w, x, y, z))))


def orth_error(m):
    mtm = matmul(transpose(m), m)
    return max(abs(mtm[i][j] - (1 if i == j else 0)) for i in range(3) for j in range(3))


def polar(m):
    """Nearest rotation (Frobenius) to m with det > 0: U V^T of the SVD."""
    A = mp.matrix(m)
    U, S, V = mp.svd_r(A)
    R = U * V
    return [[R[i, j] for j in range(3)] for i in range(3)]


def from_matrix(m, orthonormalize=False, tolerance=mpf(1e-6)):
    m = [[mpf(c) for c in row] for row in m]
    err = orth_error(m)
    d = det3(m)
    if d <= 0:
        raise Refused("not_a_rotation", f"det {d}")
    if not orthonormalize and err > tolerance:
        raise Refused("not_a_rotation", f"orthogonality error {err}")
    p = polar(m)
    q1 = shepperd(p)
    q2 = bar_itzhack(m)
    assert qclose_up_to_sign(q1, q2) < EPS_CHECK, (m, q1, q2)
    return q1, err


# ---------------------------------------------------------------- Euler
AX = {"x": 0, "y": 1, "z": 2}


def elem(axis, ang):
    v = [mpf(0)] * 3
    v[axis] = mpf(1)
    return axis_angle_quat(v, ang)


def from_euler(seq, angles):
    """Angles in radians (mpf). Intrinsic XYZ: q = qX(a) qY(b) qZ(c); extrinsic xyz: q = qz(c) qy(b) qx(a)."""
    qs = [elem(AX[s.lower()], a) for s, a in zip(seq, angles)]
    if seq.isupper():
        q = qmul(qmul(qs[0], qs[1]), qs[2])
    else:
        q = qmul(qmul(qs[2], qs[1]), qs[0])
    return q


def wrap(a):
    while a > mp.pi:
        a -= 2 * mp.pi
    while a < -mp.pi:
        a += 2 * mp.pi
    return a


def to_euler(q, seq):
    """Bernardes & Viollet 2022 at high precision. Returns (angles, middle_distance_to_singular)."""
    u = qunit(q)
    extrinsic = seq.islower()
    s = seq.lower()
    if not extrinsic:
        s = s[::-1]
    i, j, k = AX[s[0]], AX[s[1]], AX[s[2]]
    symmetric = i == k
    if symmetric:
        k = 3 - i - j
    sign = mpf((i - j) * (j - k) * (k - i)) / 2
    qv = [u[1], u[2], u[3]]
    w = u[0]
    if symmetric:
        a, b, c, d = w, qv[i], qv[j], qv[k] * sign
    else:
        a, b, c, d = w - qv[j], qv[i] + qv[k] * sign, qv[j] + w, qv[k] * sign - qv[i]
    mid = 2 * mp.atan2(mp.hypot(c, d), mp.hypot(a, b))
    hs = mp.atan2(b, a)
    hd = mp.atan2(d, c)
    singular = mp.hypot(c, d) == 0 or mp.hypot(a, b) == 0
    first, third = hs - hd, hs + hd
    if not symmetric:
        third *= sign
        mid -= mp.pi / 2
    ang = [first, mid, third]
    if not extrinsic:
        ang = ang[::-1]
    if singular:
        # only at an exact singularity: the third angle is 0 and the first absorbs it
        for cand in (ang[0] + ang[2], ang[0] - ang[2]):
            trial = [cand, ang[1], mpf(0)]
            if qclose_up_to_sign(from_euler(seq, trial), u) < EPS_CHECK:
                ang = trial
                break
        else:
            raise AssertionError("singular split")
    ang = [wrap(ang[0]), ang[1], wrap(ang[2])]
    if symmetric:
        dist = min(abs(ang[1]), abs(ang[1] - mp.pi))
    else:
        dist = min(abs(ang[1] - mp.pi / 2), abs(ang[1] + mp.pi / 2))
    back = from_euler(seq, ang)
    assert qclose_up_to_sign(back, u) < EPS_CHECK, (seq, q, ang)
    return ang, dist


# ---------------------------------------------------------------- statistics
def slerp(q0, q1, t, shortest=True):
    a = qunit(q0)
    b = qunit(q1)
    d = qdot(a, b)
    if shortest and d < 0:
        b = qscale(b, -1)
        d = -d
    # angle between them, stable: theta = 2 atan2(|a-b|, |a+b|)
    th = 2 * mp.atan2(qnorm(qsub(a, b)), qnorm(qadd(a, b)))
    if th == 0:
        return a
    s = mp.sin(th)
    wa = mp.sin((1 - t) * th) / s
    wb = mp.sin(t * th) / s
    r = qadd(qscale(a, wa), qscale(b, wb))
    # second formula: a (a^-1 b)^t via exp/log
    rel = qmul(qconj(a), b)
    r2 = qmul(a, qexp(qscale(qlog(rel), t)))
    assert maxdiff(r, r2) < EPS_CHECK, (q0, q1, t)
    return r


def mean(quats, weights):
    us = [qunit(q) for q in quats]
    M = mp.matrix(4, 4)
    for u, wt in zip(us, weights):
        for r in range(4):
            for c in range(4):
                M[r, c] += wt * u[r] * u[c]
    ev, vecs = mp.eigsy(M)
    order = sorted(range(4), key=lambda j: ev[j], reverse=True)
    k = order[0]
    v = tuple(vecs[r, k] for r in range(4))
    # second check: residual and maximality of v^T M v
    Mv = M * mp.matrix(v)
    lam = ev[k]
    assert max(abs(Mv[r] - lam * v[r]) for r in range(4)) < EPS_CHECK
    return canonical(qscale(v, 1 / qnorm(v))), [ev[j] for j in order]


def davenport(a_list, b_list, weights):
    """Wahba: R minimising sum w |a - R b|^2. Horn 1987 quaternion method, checked by SVD."""
    S = [[sum(w * b[i] * a[j] for a, b, w in zip(a_list, b_list, weights)) for j in range(3)]
         for i in range(3)]
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = S
    N = mp.matrix([
        [xx + yy + zz, yz - zy, zx - xz, xy - yx],
        [yz - zy, xx - yy - zz, xy + yx, zx + xz],
        [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
        [xy - yx, zx + xz, yz + zy, -xx - yy + zz],
    ])
    ev, vecs = mp.eigsy(N)
    order = sorted(range(4), key=lambda j: ev[j], reverse=True)
    k = order[0]
    q = tuple(vecs[r, k] for r in range(4))
    q = canonical(qscale(q, 1 / qnorm(q)))
    # second formula: SVD of B = sum w a b^T (Markley 1988): R = U diag(1, 1, det U det V) V^T
    B = [[S[j][i] for j in range(3)] for i in range(3)]
    U, Sv, V = mp.svd_r(mp.matrix(B))
    dU = det3([[U[i, j] for j in range(3)] for i in range(3)])
    dV = det3([[V[i, j] for j in range(3)] for i in range(3)])
    R = U * mp.diag([1, 1, dU * dV]) * V
    Rl = [[R[i, j] for j in range(3)] for i in range(3)]
    return q, Rl, [ev[j] for j in order], list(Sv)
