"""The harness's own test, in a second: the metric on hand-made cases, and the references unrounded.

    .venv/bin/python scripts/accuracy/test_metric.py
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from mpmath import mpf  # noqa: E402

import metric  # noqa: E402
import refs  # noqa: E402

EPS = 2.0 ** -52


def close(a, b, tol=1e-9):
    assert abs(a - b) <= tol * max(1, abs(b)), (a, b)


def test_normwise():
    # one component off by 3 eps of the largest component (which is 2): 3/2 eps... relative
    ex = [mpf(2), mpf(1), mpf(0)]
    got = [2.0, 1.0 + 3 * EPS, 0.0]
    close(metric.normwise(got, ex), 1.5)
    # an exact zero answer: absolute error in eps
    close(metric.normwise([2 * EPS], [mpf(0)]), 2.0)
    # an exact answer that is not an f64: its rounding error is at most 0.5 eps relative
    third = mpf(1) / 3
    e = metric.normwise([1 / 3], [third])
    assert 0 < e <= 0.5, e


def test_sign():
    ex = {"quaternion": {"w": mpf(0.5), "x": mpf(0.5), "y": mpf(0.5), "z": mpf(0.5)}}
    got = {"quaternion": {"w": -0.5, "x": -0.5, "y": -0.5, "z": -0.5}}
    assert metric.error("relative", got, ex, "abs")[0] > 1e15  # sign is part of the answer
    assert metric.error("relative", got, ex, "rotation")[0] == 0  # not part of it


def test_batch_items():
    # a batch of two angles of very different sizes: each item is measured on its own scale
    ex = {"angles": [mpf(1), mpf("1e-12")]}
    got = {"angles": [1.0, 1e-12 * (1 + 2 ** -40)]}
    e, _ = metric.error("angular_distance_batch", got, ex, "abs")
    close(e, 2 ** 12, 1e-3)


def test_unrounded_reference():
    # the reference keeps its digits: angle of [1, 1e-12, 0, 0] is 2 atan(1e-12), not the f64
    ex, rule = refs.exact("magnitude", {"q": {"w": 1.0, "x": 1e-12, "y": 0.0, "z": 0.0}})
    x = mpf(1e-12)
    assert abs(ex["angle"] - 2 * (x - x ** 3 / 3)) < mpf(10) ** -45
    assert ex["angle"] != mpf(float(ex["angle"]))


def test_euler_branch():
    # +pi and -pi as the first angle are the same rotation: measured via the quaternion
    body = {"q": {"w": 0.0, "x": 0.0, "y": 0.0, "z": 1.0}, "seq": "ZYX"}
    ex, rule = refs.exact("to_euler", body)
    got = {"angles": [-float(ex["angles"][0]), float(ex["angles"][1]), float(ex["angles"][2])],
           "gimbal_lock": False}
    e, note = metric.error("to_euler", got, ex, rule, body)
    assert e < 1, e


if __name__ == "__main__":
    for name, f in list(globals().items()):
        if name.startswith("test_"):
            f()
            print("ok", name)
