#!/usr/bin/env python3
"""scipy.spatial.transform.Rotation on the same conversions as benches/batch.rs, in ns per
rotation (best of a few runs). Prints `scipy <name> <N> <ns>` lines for bench/compare.sh.

    python bench/scipy_bench.py [N ...]
"""

import sys
import time

import numpy as np
from scipy.spatial.transform import Rotation as R


def best(f, n, repeats):
    t = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        t = min(t, time.perf_counter() - t0)
    return t / n * 1e9


def main():
    sizes = [int(float(a)) for a in sys.argv[1:]] or [1000, 100000, 1000000, 10000000]
    for n in sizes:
        rep = 5 if n <= 100000 else (3 if n <= 1000000 else 1)
        r = R.random(n, random_state=42)
        m = r.as_matrix()
        q = r.as_quat()
        e = r.as_euler("ZYX")
        v = np.random.default_rng(1).uniform(-1, 1, (n, 3))
        cases = {
            "matrix_to_quaternion": lambda: R.from_matrix(m).as_quat(),
            "matrix_to_quaternion_assume_valid": lambda: R.from_matrix(m, assume_valid=True).as_quat(),
            "quaternion_to_matrix": lambda: R.from_quat(q).as_matrix(),
            "euler_zyx_to_quaternion": lambda: R.from_euler("ZYX", e).as_quat(),
            "quaternion_to_euler_zyx": lambda: R.from_quat(q).as_euler("ZYX"),
            "rotate_vectors": lambda: R.from_quat(q).apply(v),
        }
        for name, f in cases.items():
            try:
                ns = best(f, n, rep)
            except TypeError:  # an older scipy without assume_valid
                continue
            print(f"scipy {name} {n} {ns:.2f}", flush=True)


if __name__ == "__main__":
    main()
