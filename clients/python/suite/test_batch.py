"""Batch operations as arrays: the typed methods (binary `.npy` / `.npz` bodies) answer the same
bits as the JSON request of the same numbers, in the natural shapes of docs/batch.md.

Every operation that `versor ops` marks as having binary bodies is covered (the list comes from
the generated table, and test_every_binary_op_is_covered fails when one is missing here).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import versor

N = 6
RNG = np.random.default_rng(20261225)
REPRS = ["quaternion", "matrix", "axis_angle", "rotation_vector", "euler", "mrp"]
#: docs/batch.md: "(N, 4) quaternions and axis-angles, (N, 3) vectors, rotation vectors, Euler
#: angles and MRPs, (N, 3, 3) matrices"
SHAPE = {"quaternion": (4,), "matrix": (3, 3), "axis_angle": (4,), "rotation_vector": (3,),
         "euler": (3,), "mrp": (3,)}
#: the answer arrays' item shapes (docs/batch.md's table), beside convert's `data`
ANSWER_SHAPE = {"quaternions": (4,), "vectors": (3,), "angles": (), "equal": (),
                "quaternion": (4,)}


def bits(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def quats(n: int = N) -> npt.NDArray[np.float64]:
    return RNG.normal(size=(n, 4))


def json_answer(client: versor.Client, op: str, arrays: dict[str, Any], params: dict[str, Any],
                scalar_first: bool) -> dict[str, Any]:
    body: dict[str, Any] = {k: np.asarray(v, dtype=np.float64).ravel().tolist()
                            for k, v in arrays.items()}
    body.update({k: v for k, v in params.items() if v is not None})
    if not scalar_first:
        fields = versor.OPS[op].fields
        for k in ("layout", "to_layout"):
            if k in fields:
                body[k] = "xyzw"
    got = client.call(op, body)
    assert isinstance(got, dict)
    return got


def typed(client: versor.Client, op: str, arrays: dict[str, Any], params: dict[str, Any],
          scalar_first: bool) -> Any:
    kwargs = {("from_" if k == "from" else k): v for k, v in {**arrays, **params}.items()}
    if any(f in versor.OPS[op].fields for f in ("layout", "to_layout")):
        kwargs["scalar_first"] = scalar_first
    return getattr(client, op)(**kwargs)


def fields_of(op: str, result: Any) -> dict[str, Any]:
    answers = versor.OPS[op].answer_arrays
    if len(answers) == 1:
        return {answers[0].field: result}
    return {a.field: getattr(result, a.field) for a in answers}


def assert_same(op: str, result: Any, js: dict[str, Any], n: int, item_shape: dict[str, Any],
                scalar_first: bool) -> None:
    for name, got in fields_of(op, result).items():
        exp = js.get(name)
        if name == "warnings":
            assert got == (exp or [])
        elif name == "gimbal_lock":
            assert got.dtype == np.int64
            assert got.tolist() == (exp or [])
        elif name == "equal":
            assert got.dtype == np.bool_ and got.shape == (n,)
            assert got.tolist() == exp
        elif name == "quaternion":  # mean_batch: the JSON object, in the order asked for
            order = "wxyz" if scalar_first else "xyzw"
            assert got.shape == (4,)
            assert (bits(got) == bits(np.array([exp[k] for k in order]))).all()
        else:
            shape = (n,) + item_shape[name]
            assert got.dtype == np.float64 and got.shape == shape, (name, got.shape, shape)
            assert (bits(got).ravel() == bits(np.array(exp))).all(), name


def cases(client: versor.Client) -> list[tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]]:
    """(op, arrays, params, answer item shapes) of every binary operation."""
    out: list[tuple[str, dict[str, Any], dict[str, Any], dict[str, Any]]] = []
    q = quats()
    for src, dst in itertools.product(REPRS, REPRS):
        params: dict[str, Any] = {"from": src, "to": dst}
        if "euler" in (src, dst):
            params["seq"] = "ZYX"
        data = q if src == "quaternion" else np.asarray(client.convert(
            from_="quaternion", to=src, data=q, seq=params.get("seq")).data)
        out.append(("convert", {"data": data}, params, {"data": SHAPE[dst]}))
    out += [
        ("rotate_vectors", {"quaternions": q, "vectors": RNG.normal(size=(N, 3))}, {}, ANSWER_SHAPE),
        ("compose", {"a": q, "b": quats()}, {}, ANSWER_SHAPE),
        ("inverse_batch", {"quaternions": q}, {}, ANSWER_SHAPE),
        ("relative_batch", {"a": q, "b": quats()}, {}, ANSWER_SHAPE),
        ("angular_distance_batch", {"a": q, "b": quats()}, {"degrees": True}, ANSWER_SHAPE),
        ("magnitude_batch", {"quaternions": q}, {}, ANSWER_SHAPE),
        ("power_batch", {"quaternions": q, "t": RNG.uniform(-2, 2, N)}, {}, ANSWER_SHAPE),
        ("slerp_batch", {"q0": q, "q1": quats(), "t": RNG.uniform(0, 1, N)}, {}, ANSWER_SHAPE),
        ("approx_equal_batch", {"a": q, "b": np.concatenate([q[:3], quats(N - 3)])},
         {"atol": 1e-9}, ANSWER_SHAPE),
        ("mean_batch", {"quaternions": q}, {}, ANSWER_SHAPE),
        ("mean_batch", {"quaternions": q, "weights": RNG.uniform(0, 1, N)}, {}, ANSWER_SHAPE),
    ]
    return out


@pytest.mark.parametrize("scalar_first", [True, False])
def test_arrays_are_bit_identical_to_json(client: versor.Client, scalar_first: bool) -> None:
    for op, arrays, params, shapes in cases(client):
        result = typed(client, op, arrays, params, scalar_first)
        js = json_answer(client, op, arrays, params, scalar_first)
        assert_same(op, result, js, N, shapes, scalar_first)


@pytest.mark.parametrize("scalar_first", [True, False])
def test_identity(client: versor.Client, scalar_first: bool) -> None:
    got = client.identity(count=5, scalar_first=scalar_first)
    one = [1.0, 0.0, 0.0, 0.0] if scalar_first else [0.0, 0.0, 0.0, 1.0]
    assert got.shape == (5, 4) and got.tolist() == [one] * 5
    js = json_answer(client, "identity", {}, {"count": 5}, scalar_first)
    assert (bits(got).ravel() == bits(np.array(js["quaternions"]))).all()


def test_every_binary_op_is_covered(client: versor.Client) -> None:
    covered = {c[0] for c in cases(client)} | {"identity"}
    assert covered == {name for name, spec in versor.OPS.items() if spec.binary}


def test_scalar_first_false_is_scipys_order(client: versor.Client) -> None:
    # 90° about x: w, x, y, z = c, s, 0, 0 (docs/batch.md's second matrix)
    m = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    wxyz = client.convert(from_="matrix", to="quaternion", data=m[None]).data
    xyzw = client.convert(from_="matrix", to="quaternion", data=m[None], scalar_first=False).data
    c = np.sqrt(0.5)
    assert np.allclose(wxyz, [[c, c, 0, 0]], atol=1e-16)
    assert np.allclose(xyzw, [[c, 0, 0, c]], atol=1e-16)
    back = client.convert(from_="quaternion", to="matrix", data=xyzw, scalar_first=False).data
    assert np.allclose(back, m[None], atol=1e-15)


def test_a_single_item_answers_a_single_item(client: versor.Client) -> None:
    got = client.convert(from_="matrix", to="quaternion", data=np.eye(3)).data
    assert got.shape == (4,) and got.tolist() == [1.0, 0.0, 0.0, 0.0]
    inv = client.inverse_batch(quaternions=[2.0, 0.0, 0.0, 0.0])
    assert inv.shape == (4,) and inv.tolist() == [0.5, 0.0, 0.0, 0.0]


def test_float32_and_fortran_order_inputs_are_sent_as_f8(client: versor.Client) -> None:
    q = quats()
    f32 = client.inverse_batch(quaternions=q.astype(np.float32))
    ref = client.inverse_batch(quaternions=q.astype(np.float32).astype(np.float64))
    assert (bits(f32) == bits(ref)).all()
    fortran = np.asfortranarray(q)
    assert (bits(client.inverse_batch(quaternions=fortran))
            == bits(client.inverse_batch(quaternions=q))).all()


def test_rotate_vectors_all_by_one(client: versor.Client) -> None:
    v = RNG.normal(size=(N, 3))
    q = np.array([0.5, 0.5, 0.5, 0.5])  # 120° about (1, 1, 1): x → y → z → x
    got = client.rotate_vectors(quaternions=q[None], vectors=v)
    assert got.shape == (N, 3)
    assert np.allclose(got, v[:, [2, 0, 1]], atol=1e-15)


def test_gimbal_lock_indices(client: versor.Client) -> None:
    # ZYX with the middle angle at ±90° is in gimbal lock (docs/conventions.md)
    angles = np.array([[0.1, 0.2, 0.3], [0.3, np.pi / 2, 0.1], [0.0, 0.0, 0.0],
                       [0.2, -np.pi / 2, 0.0]])
    q = client.convert(from_="euler", to="quaternion", seq="ZYX", data=angles).data
    back = client.convert(from_="quaternion", to="euler", seq="ZYX", data=q)
    assert back.gimbal_lock.tolist() == [1, 3]
    assert back.data.shape == (4, 3)


def test_omitted_arrays_are_fetched_again_as_npz() -> None:
    # an .npy answer that names arrays it left out (Versor-Omitted-Arrays) is asked again as
    # .npz, so no answer array is lost; here a stand-in server answers convert to a quaternion
    # with a gimbal_lock the client did not expect
    import io

    import httpx

    accepts: list[str] = []

    def handler(request: httpx.Request) -> httpx.Response:
        accepts.append(request.headers["accept"])
        data = np.array([[1.0, 0.0, 0.0, 0.0]])
        buf = io.BytesIO()
        if request.headers["accept"] == "application/x-npy":
            np.save(buf, data)
            return httpx.Response(200, content=buf.getvalue(), headers={
                "content-type": "application/x-npy", "versor-omitted-arrays": "gimbal_lock"})
        np.savez(buf, data=data, gimbal_lock=np.array([0], dtype="<i8"))
        return httpx.Response(200, content=buf.getvalue(),
                              headers={"content-type": "application/x-npz"})

    with versor.Client("http://versor.test", transport=httpx.MockTransport(handler),
                       limits=versor.DEFAULT_LIMITS) as c:
        got = c.convert(from_="matrix", to="quaternion", data=np.eye(3)[None])
    assert accepts == ["application/x-npy", "application/x-npz"]
    assert got.data.tolist() == [[1.0, 0.0, 0.0, 0.0]] and got.gimbal_lock.tolist() == [0]


def test_compressed_answers(server: Any) -> None:
    # a server started with --batch-compression fastest gzips batch answers for a client that
    # offers gzip (httpx does by default): the arrays are the same bits
    from conftest import start_server
    gz = start_server("--batch-compression", "fastest")
    q = quats(5000)
    try:
        with versor.Client(gz.url) as c, versor.Client(server.url) as plain:
            for op, kw in [("inverse_batch", {"quaternions": q}),
                           ("approx_equal_batch", {"a": q, "b": q})]:
                got, ref = getattr(c, op)(**kw), getattr(plain, op)(**kw)
                if op == "inverse_batch":
                    assert (bits(got) == bits(ref)).all()
                else:
                    assert (bits(got.angles) == bits(ref.angles)).all()
            r = httpx_post_encoding(gz.url, q)
            assert r == "gzip"  # the premise: this server did compress
    finally:
        gz.stop()


def httpx_post_encoding(url: str, q: npt.NDArray[np.float64]) -> str | None:
    import io

    import httpx
    buf = io.BytesIO()
    np.save(buf, q)
    r = httpx.post(f"{url}/v1/inverse_batch", content=buf.getvalue(),
                   headers={"content-type": "application/x-npy", "accept-encoding": "gzip"})
    return r.headers.get("content-encoding")
