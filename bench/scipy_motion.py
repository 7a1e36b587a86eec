#!/usr/bin/env python3
"""scipy on the work of core/benches/motion.rs, in ns per item (best and median of a few
runs): Slerp and RotationSpline (order 0, and order 2) at N query times over 100 keys, and N
steps of gyro integration. scipy has no
integrator, so the scipy figure is the straightforward loop r = r * Rotation.from_rotvec(w dt)
over precomputed steps. Prints `scipy <name> <N> <min> <median>` lines for bench/motion.sh.

    python bench/scipy_motion.py [N]
"""

import statistics
import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation as R, RotationSpline, Slerp


def timed(f, n, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t0) / n * 1e9)
    return min(ts), statistics.median(ts)


def integrate(steps):
    r = R.identity()
    out = []
    for k in range(len(steps)):
        r = r * steps[k]
        out.append(r)
    return out


def main():
    n = int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000
    keys = R.random(100, random_state=42)
    times = np.arange(100.0)
    query = 99.0 * np.arange(n) / n
    s = Slerp(times, keys)
    lo, med = timed(lambda: s(query).as_quat(), n, 5)
    print(f"scipy interpolate {n} {lo:.2f} {med:.2f}", flush=True)
    # The smooth tumble of core/benches/motion.rs, by the same formula.
    k = np.arange(100.0)
    smooth = R.from_rotvec(np.column_stack([0.7 * np.sin(0.3 * k), 0.5 * np.cos(0.2 * k),
                                            0.04 * k * np.sin(0.1 * k)]))

    def spline(order):
        # Built inside the timing, as versor's `spline` builds it per call.
        sp = RotationSpline(times, smooth)
        out = sp(query)
        return out.as_quat() if order == 0 else (out.as_quat(), sp(query, 1), sp(query, 2))
    lo, med = timed(lambda: spline(0), n, 5)
    print(f"scipy spline {n} {lo:.2f} {med:.2f}", flush=True)
    lo, med = timed(lambda: spline(2), n, 3)
    print(f"scipy spline_order2 {n} {lo:.2f} {med:.2f}", flush=True)
    omega = np.column_stack([np.full(n, 0.3), -0.2 + 1e-7 * np.arange(n), np.full(n, 0.9)])
    steps = R.from_rotvec(omega * 1e-3)
    lo, med = timed(lambda: integrate(steps), n, 1)
    print(f"scipy integrate {n} {lo:.2f} {med:.2f}", flush=True)


if __name__ == "__main__":
    main()
