"""Inputs of the search, per operation: random and adversarial, as request bodies of f64 numbers.

`cases(op, n, seed)` returns n pairs (group, body). Each op has a list of groups with weights; n is
split among them. Constructed inputs (b = a*Exp(delta), angles near pi, gimbal lock) are computed
in mpmath and then rounded to f64, and scaled by a random non-unit factor where the op normalises:
the exact answer is always that of the f64 numbers as given, not of the construction.
"""

import zlib

import numpy as np
from mpmath import mp, mpf

DELTAS = [1e-3, 1e-6, 1e-9, 1e-12, 1e-15]
SEQS = [a + b + c for a in "xyz" for b in "xyz" for c in "xyz" if a != b and b != c]
SEQS = SEQS + [s.upper() for s in SEQS]


def rng_for(op, seed):
    return np.random.default_rng([seed, zlib.crc32(op.encode())])


# ---------------------------------------------------------------- helpers
def unit(rng):
    q = rng.normal(size=4)
    return [mpf(float(c)) for c in q / np.linalg.norm(q)]


def mpnorm(q):
    return mp.sqrt(sum(c * c for c in q))


def mpunit(q):
    n = mpnorm(q)
    return [c / n for c in q]


def axis(rng):
    v = rng.normal(size=3)
    return [mpf(float(c)) for c in v / np.linalg.norm(v)]


def expq(n, angle):
    """The rotation of `angle` about the unit axis n, exactly (mpmath)."""
    s = mp.sin(mpf(angle) / 2)
    return [mp.cos(mpf(angle) / 2)] + [s * c for c in n]


def qmul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw]


def scale(rng):
    return mpf(float(10 ** rng.uniform(-3, 3)))


def Q(q, s=1):
    """A quaternion rounded to f64, times s (rounded once)."""
    return {k: float(s * c) for k, c in zip("wxyz", q)}


def Qs(rng, q):
    return Q(q, scale(rng) * (1 if rng.random() < 0.5 else -1))


def vec(rng):
    v = rng.normal(size=3) * 10 ** rng.uniform(-3, 3)
    return [float(c) for c in v]


def rot_of_angle(rng, angle):
    return expq(axis(rng), angle)


# ---------------------------------------------------------------- single quaternions
ANGLES = {"angle 0": 0, "angle 1e-8": 1e-8, "angle 1e-12": 1e-12,
          "angle pi-1e-8": mp.pi - mpf(1e-8), "angle pi": mp.pi, "angle 2pi-1e-8": 2 * mp.pi - mpf(1e-8)}


def q_groups(scaled=True):
    """Groups of one rotation quaternion: Haar, and rotations of chosen angles."""
    def haar(rng):
        q = unit(rng)
        return Qs(rng, q) if scaled else Q(q)
    out = [("random", haar, 6)]
    for name, ang in ANGLES.items():
        def g(rng, ang=ang):
            q = rot_of_angle(rng, ang)
            return Qs(rng, q) if scaled else Q(q)
        out.append((name, g, 1))
    return out


def with_q(field="q", extra=None):
    def make(gen):
        def f(rng):
            b = {field: gen(rng)}
            if extra:
                b.update(extra(rng))
            return b
        return f
    return [(name, make(gen), w) for name, gen, w in q_groups()]


# ---------------------------------------------------------------- pairs
def pair_groups():
    """(group, f(rng) -> (a, b) as exact unit quaternions) for the difference-forming ops."""
    def independent(rng):
        return unit(rng), unit(rng)

    def near(d, flip=False):
        def f(rng):
            a = unit(rng)
            b = qmul(a, expq(axis(rng), d))
            return a, ([-c for c in b] if flip else b)
        return f
    out = [("random", independent, 3), ("equal", near(0), 1)]
    out += [(f"delta {d:g}", near(d), 3) for d in DELTAS]
    out += [("delta 1e-9, b negated", near(1e-9, True), 1),
            ("delta pi-1e-8", near(mp.pi - mpf(1e-8)), 1)]
    return out


def pairs(fa, fb, extra=None):
    def make(gen):
        def f(rng):
            a, b = gen(rng)
            body = {fa: Qs(rng, a), fb: Qs(rng, b)}
            if extra:
                body.update(extra(rng))
            return body
        return f
    return [(name, make(gen), w) for name, gen, w in pair_groups()]


def batch_pairs(fa, fb, extra=None, items=8):
    """A batch request of `items` pairs from one group (flat wxyz lists)."""
    def make(gen):
        def f(rng):
            A, B, T = [], [], []
            for _ in range(items):
                a, b = gen(rng)
                qa, qb = Qs(rng, a), Qs(rng, b)
                A += [qa[k] for k in "wxyz"]
                B += [qb[k] for k in "wxyz"]
            body = {fa: A, fb: B}
            if extra:
                body.update(extra(rng, items))
            return body
        return f
    return [(name, make(gen), w) for name, gen, w in pair_groups()]


# ---------------------------------------------------------------- op table
def t_unit(rng):
    return {"t": float(rng.uniform(0, 1))}


def dt(rng):
    return {"dt": float(10 ** rng.uniform(-4, 0)), "frame": "body" if rng.random() < 0.5 else "world"}


def euler_groups():
    def haar(rng):
        return {"q": Qs(rng, unit(rng)), "seq": SEQS[rng.integers(24)]}

    def gimbal(off):
        def f(rng):
            seq = SEQS[rng.integers(24)]
            proper = seq[0].lower() == seq[2].lower()
            mid = (0 if rng.random() < 0.5 else mp.pi) if proper else \
                (mp.pi / 2 if rng.random() < 0.5 else -mp.pi / 2)
            mid = mid + (off if (proper and mid == 0) or (not proper and mid < 0) else -off)
            ang = [mpf(float(rng.uniform(-3, 3))), mid, mpf(float(rng.uniform(-3, 3)))]
            import refs
            q = refs.mpq.from_euler(seq, ang)
            return {"q": Qs(rng, q), "seq": seq}
        return f
    out = [("random", haar, 6)]
    for off in (0, 1e-12, 1e-8, 1e-7, 1e-6, 1e-4):
        out.append((f"gimbal {off:g}", gimbal(mpf(off)), 1))
    return out


def from_euler_groups():
    def rand(rng):
        seq = SEQS[rng.integers(24)]
        proper = seq[0].lower() == seq[2].lower()
        mid = rng.uniform(0, np.pi) if proper else rng.uniform(-np.pi / 2, np.pi / 2)
        return {"seq": seq, "angles": [float(rng.uniform(-np.pi, np.pi)), float(mid),
                                       float(rng.uniform(-np.pi, np.pi))]}

    def gimbal(rng):
        b = rand(rng)
        proper = b["seq"][0].lower() == b["seq"][2].lower()
        b["angles"][1] = float(mpf(float(np.pi if proper else np.pi / 2)) + mpf(float(rng.normal() * 1e-9)))
        return b
    return [("random", rand, 4), ("gimbal", gimbal, 1)]


def matrix_groups():
    def m_of(q):
        import refs
        return {"matrix": [[float(c) for c in row] for row in refs.mpq.rot_matrix(mpunit(q))]}
    return [(name, (lambda rng, gen=gen: m_of(list(gen(rng).values()))), w)
            for name, gen, w in q_groups(scaled=False)]


def rotvec_groups():
    def g(lo, hi):
        def f(rng):
            n = axis(rng)
            th = mpf(float(10 ** rng.uniform(lo, hi))) if hi > lo else mpf(lo)
            return {"rotation_vector": [float(c * th) for c in n]}
        return f
    return [("random |v| 1e-3..3", g(-3, 0.5), 4), ("|v| 1e-12..1e-6", g(-12, -6), 1),
            ("|v| near pi", lambda rng: {"rotation_vector": [float(c * (mp.pi - mpf(1e-9)))
                                                             for c in axis(rng)]}, 1),
            ("|v| 2..20", g(0.3, 1.3), 1)]


def axis_angle_groups():
    def f(rng):
        return {"axis": vec(rng), "angle": float(rng.uniform(-7, 7))}

    def small(rng):
        return {"axis": vec(rng), "angle": float(10 ** rng.uniform(-15, -5))}
    return [("random", f, 3), ("angle 1e-15..1e-5", small, 1)]


def algebra2(fa="a", fb="b"):
    def f(rng):
        return {fa: Qs(rng, unit(rng)), fb: Qs(rng, unit(rng))}

    def close(rng):
        a = unit(rng)
        b = qmul(a, expq(axis(rng), 1e-9))
        return {fa: Q(a), fb: Q(b)}
    return [("random", f, 4), ("nearly equal unit", close, 1)]


def algebra1(field="q"):
    def f(rng):
        return {field: Qs(rng, unit(rng))}

    def raw(rng):
        return {field: {k: float(rng.normal() * 10 ** rng.uniform(-3, 3)) for k in "wxyz"}}
    return [("random", f, 3), ("independent components", raw, 1)] + \
        [(n, (lambda rng, g=g: {field: g(rng)}), w) for n, g, w in q_groups()[1:]]


def exp_groups():
    def f(rng):
        return {"q": {k: float(rng.normal() * (3 if k == "w" else 1)) for k in "wxyz"}}

    def small(rng):
        v = axis(rng)
        s = mpf(float(10 ** rng.uniform(-15, -3)))
        return {"q": {"w": float(rng.normal()), "x": float(v[0] * s), "y": float(v[1] * s),
                      "z": float(v[2] * s)}}
    return [("random", f, 3), ("|v| 1e-15..1e-3", small, 1)]


def power_groups():
    def tt(rng):
        return {"t": float(rng.uniform(-3, 3))}
    gs = with_q("q", tt)

    def big_t(rng):
        return {"q": Qs(rng, unit(rng)), "t": float(rng.uniform(-100, 100))}
    return gs + [("t in -100..100", big_t, 1)]


def mean_groups():
    def cluster(spread):
        def f(rng):
            c = unit(rng)
            k = int(rng.integers(2, 9))
            qs = [Qs(rng, qmul(c, expq(axis(rng), mpf(float(abs(rng.normal()) * spread)))))
                  for _ in range(k)]
            body = {"quaternions": qs}
            if rng.random() < 0.5:
                body["weights"] = [float(rng.uniform(0.1, 2)) for _ in qs]
            return body
        return f
    return [("cluster spread 0.3", cluster(0.3), 3), ("cluster spread 1e-6", cluster(1e-6), 1),
            ("cluster spread 1e-12", cluster(1e-12), 1)]


def rotate_vector_groups():
    def inv(rng):
        return {"v": vec(rng), **({"inverse": True} if rng.random() < 0.25 else {})}
    return with_q("q", inv)


def align_groups():
    def f(rng):
        import refs
        q = mpunit(unit(rng))
        k = int(rng.integers(2, 6))
        size = 10 ** rng.uniform(-3, 3)  # one scale for all: else the problem is ill-posed
        B = [[float(c) for c in rng.normal(size=3) * size] for _ in range(k)]
        A = [[float(c) + float(rng.normal() * 1e-3 * abs(c)) for c in refs.mpq.rotate(q, [mpf(x) for x in b])]
             for b in B]
        return {"a": A, "b": B}
    return [("noisy pairs", f, 1)]


def interpolate_groups():
    def make(gen):
        def f(rng):
            a, b = gen(rng)
            return {"times": [0.0, 1.0], "quaternions": [Qs(rng, a), Qs(rng, b)],
                    "query_times": [float(rng.uniform(0, 1)) for _ in range(3)]}
        return f
    return [(name, make(gen), w) for name, gen, w in pair_groups()]


def spline_groups():
    def make(d):
        def f(rng):
            q = unit(rng)
            keys = [q]
            for _ in range(3):
                q = qmul(q, expq(axis(rng), mpf(d)))
                keys.append(q)
            return {"times": [0.0, 1.0, 2.0, 3.0], "quaternions": [Qs(rng, k) for k in keys],
                    "query_times": [float(rng.uniform(0, 3)) for _ in range(2)]}
        return f
    return [(f"key steps {d:g}", make(d), 1) for d in [0.5] + DELTAS]


def qd_groups():
    def f(rng):
        return {"q": Qs(rng, unit(rng)), "angular_velocity": vec(rng)}
    return [("random", f, 1)]


def integrate_groups():
    def f(rng):
        k = int(rng.integers(1, 5))
        # steps |w| dt up to 1 rad: beyond, the answer's condition grows with the angle
        ws = [[float(c) for c in rng.normal(size=3) * 10 ** rng.uniform(-3, 1)] for _ in range(k)]
        return {"q0": Qs(rng, unit(rng)), "angular_velocities": ws,
                "dt": [float(10 ** rng.uniform(-3, -1))]}
    return [("random", f, 1)]


def mrp_groups():
    def f(rng):
        return {"mrp": [float(c * (10 ** rng.uniform(-3, 0))) for c in axis(rng)]}

    def big(rng):
        return {"mrp": [float(c * (10 ** rng.uniform(0, 3))) for c in axis(rng)]}
    return [("|p| <= 1", f, 3), ("|p| 1..1e3", big, 1)]


def batch_one(field, extra=None, items=8):
    def make(gen):
        def f(rng):
            flat = []
            for _ in range(items):
                q = gen(rng)
                flat += [q[k] for k in "wxyz"]
            body = {field: flat}
            if extra:
                body.update(extra(rng, items))
            return body
        return f
    return [(name, make(gen), w) for name, gen, w in q_groups()]


OPS = {
    "angular_distance": lambda: pairs("a", "b"),
    "relative": lambda: pairs("a", "b"),
    "angular_velocity": lambda: pairs("q0", "q1", dt),
    "approx_equal": lambda: pairs("a", "b"),
    "slerp": lambda: pairs("q0", "q1", t_unit),
    "interpolate": interpolate_groups,
    "spline": spline_groups,
    "relative_batch": lambda: batch_pairs("a", "b"),
    "angular_distance_batch": lambda: batch_pairs("a", "b"),
    "approx_equal_batch": lambda: batch_pairs("a", "b"),
    "slerp_batch": lambda: batch_pairs("q0", "q1", lambda rng, n: {
        "t": [float(rng.uniform(0, 1)) for _ in range(n)]}),
    "rotate_vector": rotate_vector_groups,
    "to_euler": euler_groups,
    "power": power_groups,
    "mean": mean_groups,
    "to_matrix": lambda: with_q("q"),
    "magnitude": lambda: with_q("q"),
    "to_rotation_vector": lambda: with_q("q"),
    "to_axis_angle": lambda: with_q("q"),
    "to_mrp": lambda: with_q("q"),
    "from_matrix": matrix_groups,
    "from_euler": from_euler_groups,
    "from_rotation_vector": rotvec_groups,
    "from_axis_angle": axis_angle_groups,
    "from_mrp": mrp_groups,
    "exp": exp_groups,
    "log": lambda: algebra1("q"),
    "normalize": lambda: algebra1("q"),
    "norm": lambda: algebra1("q"),
    "inverse": lambda: algebra1("q"),
    "multiply": algebra2,
    "divide_left": algebra2,
    "divide_right": algebra2,
    "add": algebra2,
    "subtract": algebra2,
    "dot": algebra2,
    "align_vectors": align_groups,
    "quaternion_derivative": qd_groups,
    "integrate": integrate_groups,
    "magnitude_batch": lambda: batch_one("quaternions"),
    "inverse_batch": lambda: batch_one("quaternions"),
    "power_batch": lambda: batch_one("quaternions", lambda rng, n: {
        "t": [float(rng.uniform(-3, 3)) for _ in range(n)]}),
}
# Not searched: random (no input to be accurate about: its bits are specified, and the corpus
# checks them), identity (constant), conjugate (exact: sign flips), convert, compose,
# rotate_vectors, mean_batch, from_davenport, to_davenport (the same code as their single or Euler
# forms; their corpus vectors are measured).

DIFFERENCE_OPS = ["angular_distance", "relative", "angular_velocity", "approx_equal", "slerp",
                  "interpolate", "spline", "relative_batch", "angular_distance_batch",
                  "approx_equal_batch", "slerp_batch"]


def cases(op, n, seed):
    rng = rng_for(op, seed)
    gs = OPS[op]()
    total = sum(w for _, _, w in gs)
    counts = [max(1, round(n * w / total)) for _, _, w in gs]
    out = []
    for (name, f, _), k in zip(gs, counts):
        out += [(name, f(rng)) for _ in range(k)]
    return out
