"""The JSON wire forms of docs/api.md, to and from NumPy.

Single operations take arrays or sequences and return arrays. A quaternion given as four
numbers is in the order `scalar_first` says (True: w, x, y, z, versor's own; False: x, y, z, w,
scipy's default); a mapping `{"w": .., "x": .., "y": .., "z": ..}` needs no order. Non-finite
numbers are sent as the strings "NaN", "Infinity", "-Infinity" (the proto3 JSON mapping), so
that the server can answer `non_finite_input` instead of a JSON parse error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Union

import numpy as np
import numpy.typing as npt

#: A float64 array, the type of every array this client returns.
Array = npt.NDArray[np.float64]
#: What a quaternion argument accepts: 4 numbers (order by `scalar_first`) or a w/x/y/z mapping.
QuatLike = Union[Sequence[float], npt.NDArray[Any], Mapping[str, float]]
#: Several quaternions: an (N, 4) array, a sequence of 4-sequences or of mappings.
QuatsLike = Union[Sequence[QuatLike], npt.NDArray[Any]]
#: A 3-vector, a 3×3 matrix, a list of numbers, a list of 3-vectors, an array of a batch.
VecLike = Union[Sequence[float], npt.NDArray[Any]]
MatLike = Union[Sequence[Sequence[float]], npt.NDArray[Any]]
NumsLike = Union[Sequence[float], npt.NDArray[Any]]
VecsLike = Union[Sequence[Sequence[float]], npt.NDArray[Any]]
ArrayLike = npt.ArrayLike

WXYZ = "wxyz"


def num(x: Any) -> Any:
    """A number for JSON: non-finite floats as the proto3 JSON strings."""
    if isinstance(x, bool) or isinstance(x, int):
        return x
    f = float(x)
    if math.isfinite(f):
        return f
    return "NaN" if math.isnan(f) else ("Infinity" if f > 0 else "-Infinity")


def nums(xs: Any) -> list[Any]:
    return [num(x) for x in np.asarray(xs, dtype=np.float64).ravel().tolist()]


def enc_quat(q: QuatLike, scalar_first: bool) -> dict[str, Any]:
    if isinstance(q, Mapping):
        return {k: num(q[k]) for k in WXYZ}
    v = np.asarray(q, dtype=np.float64).ravel().tolist()
    if len(v) != 4:
        raise ValueError(f"a quaternion has 4 numbers, got {len(v)}")
    w, x, y, z = v if scalar_first else (v[3], v[0], v[1], v[2])
    return {"w": num(w), "x": num(x), "y": num(y), "z": num(z)}


def enc_quats(qs: QuatsLike, scalar_first: bool) -> list[dict[str, Any]]:
    if isinstance(qs, np.ndarray):
        return [enc_quat(row, scalar_first) for row in qs.reshape(-1, 4)]
    return [enc_quat(q, scalar_first) for q in qs]


def enc_vec(v: VecLike) -> list[Any]:
    return nums(v)


def enc_mat(m: MatLike) -> list[list[Any]]:
    a = np.asarray(m, dtype=np.float64)
    return [[num(x) for x in row] for row in a.reshape(3, 3).tolist()]


def enc_vecs(vs: VecsLike) -> list[list[Any]]:
    a = np.asarray(vs, dtype=np.float64)
    return [[num(x) for x in row] for row in a.reshape(-1, 3).tolist()]


def dec_quat(q: Mapping[str, float], scalar_first: bool) -> Array:
    order = WXYZ if scalar_first else "xyzw"
    return np.array([q[k] for k in order], dtype=np.float64)


def dec_quats(qs: Sequence[Mapping[str, float]], scalar_first: bool) -> Array:
    order = WXYZ if scalar_first else "xyzw"
    return np.array([[q[k] for k in order] for q in qs], dtype=np.float64).reshape(-1, 4)


def dec_vec(v: Sequence[float]) -> Array:
    return np.array(v, dtype=np.float64)


def dec_mat(m: Sequence[Sequence[float]]) -> Array:
    return np.array(m, dtype=np.float64).reshape(3, 3)


def dec_vecs(vs: Sequence[Sequence[float]]) -> Array:
    return np.array(vs, dtype=np.float64).reshape(-1, 3)


def dec_nums(xs: Sequence[float]) -> Array:
    return np.array(xs, dtype=np.float64)
