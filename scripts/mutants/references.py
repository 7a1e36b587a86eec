"""Expected values of the core tests written against cargo-mutants' survivors (docs/testing.md,
"Mutation testing"), each from a reference independent of versor: mpmath at 50 digits, or scipy.

Run with the project's venv (mpmath, numpy, scipy): .venv/bin/python scripts/mutants/references.py
Each section names the test that pastes its numbers.
"""

import warnings

import numpy as np
from mpmath import cos, mp, mpf, sin, sqrt
from scipy.spatial.transform import Rotation, RotationSpline

mp.dps = 50

print("== quaternion.rs sinc_and_exp_on_both_sides_of_the_series_switch: sin(x)/x")
for x in [1e-5, 5e-5, 9.9e-5, -3e-5, 2e-4, 0.5]:
    print(x, repr(float(sin(mpf(x)) / mpf(x))))
v = [mpf(3e-5), mpf(-4e-5), mpf(1.2e-5)]
n = sqrt(sum(c * c for c in v))
print("e^[0, v]:", repr(float(cos(n))), [repr(float(sin(n) * c / n)) for c in v])

print("\n== stats.rs align_takes_the_reflection_out_of_a_mirror_image (scipy)")
b = np.eye(3)
r, rssd, sens = Rotation.align_vectors(np.diag([3.0, 2.0, -1.0]), b, return_sensitivity=True)
print("diag(3, 2, -1): quaternion xyzw", r.as_quat(), "rssd", rssd, "sensitivity", sens.tolist())
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    r, rssd = Rotation.align_vectors(np.diag([3.0, 1.0, -1.0]), b)
print("diag(3, 1, -1): quaternion xyzw", r.as_quat(), "rssd", repr(rssd), [str(x.message) for x in w])
a2, b4 = np.vstack([np.diag([3.0, 2.0, -1.0])] * 2), np.vstack([0.25 * np.eye(3)] * 2)
r, rssd, sens = Rotation.align_vectors(a2, b4, return_sensitivity=True)
print("twice, b / 4: quaternion xyzw", r.as_quat(), "rssd", repr(rssd), "sensitivity", sens.tolist())
print("\n== stats.rs align_without_correlation_is_not_unique (scipy: no warning when s1 = 0)")
with warnings.catch_warnings(record=True) as w:
    warnings.simplefilter("always")
    r, rssd = Rotation.align_vectors([[1.0, 0, 0], [-1.0, 0, 0]], [[0, 1.0, 0], [0, 1.0, 0]])
print("quaternion xyzw", r.as_quat(), "rssd", rssd, [str(x.message) for x in w])


print("\n== spline.rs matches_scipy_iterated_to_convergence")


class Converged(RotationSpline):
    """scipy's RotationSpline with its fixed-point iteration run to f64 precision (scipy stops
    after 10 iterations at 1e-9, which moves the accelerations by 2e-10 here)."""

    MAX_ITER = 200
    TOL = 1e-16


def about(axis, angle):
    axis = np.array(axis, float)
    return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle)


# The keys() fixture of core/src/spline.rs's tests.
k1 = about([1, 2, 3], 0.7)
k2 = k1 * about([1, -1, 0], 0.9)
keys = Rotation.concatenate([Rotation.identity(), k1, k2, about([0, 1, 1], -0.6), k1])
times = [0.0, 1.0, 2.5, 3.0, 4.2]
s = Converged(times, keys)
for t in [0.4, 1.7, 2.75, 3.9]:
    rate, acc = s(t, 1), s(t, 2)
    print(t, "rate", [repr(float(x)) for x in rate], "acceleration", [repr(float(x)) for x in acc])
    # The world frame is the body frame's vectors rotated by R(t).
    world = s(t).apply(acc)
    print("   world acceleration", [repr(float(x)) for x in world])
print("scipy's default iteration differs by", np.max(np.abs(RotationSpline(times, keys)([0.4, 1.7, 2.75, 3.9], 2) - s([0.4, 1.7, 2.75, 3.9], 2))))
