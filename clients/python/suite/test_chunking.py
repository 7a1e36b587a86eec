"""Batches larger than the server's item limit are sent in chunks and reassembled.

`small_server` runs with `--max-items 7`. The client reads the limit at `GET /limits`; a server
without that route (404) is taken to have `versor serve`'s defaults (tested with a mock). The
binary under test has the route (test_limits_read_from_the_server fails otherwise); so that the
rest of the chunking tests still test chunking against an older binary, `Advertising` answers
`GET /limits` itself when the server does not, and passes everything else through to the real
server, counting the operation calls.
"""

from __future__ import annotations

import asyncio
import json
import math
from typing import Any

import httpx
import numpy as np
import pytest
from conftest import Server

import versor

MAX = 7
N = 50
RNG = np.random.default_rng(33)


class Advertising(httpx.HTTPTransport):
    """The real server, with `GET /limits` answered as `--max-items 7` where it has none."""

    def __init__(self) -> None:
        super().__init__()
        self.posts = 0
        self.native_limits = False

    def handle_request(self, request: httpx.Request) -> httpx.Response:
        if request.url.path.startswith("/v1/"):
            self.posts += 1
        resp = super().handle_request(request)
        if request.url.path == "/limits":
            if resp.status_code != 404:
                self.native_limits = True
                return resp
            resp.read()
            resp.close()
            body = {"max_items": MAX, "max_body_bytes": 64 << 20,
                    "max_response_bytes": 64 << 20, "max_concurrency": 512}
            return httpx.Response(200, json=body)
        return resp


def bits(a: Any) -> Any:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def test_without_chunks_the_server_refuses(small_server: Server) -> None:
    # the premise: one request of N > 7 items is batch_too_large on this server
    big = versor.Client(small_server.url, limits=versor.Limits(max_items=10**7))
    with pytest.raises(versor.BatchTooLarge) as info:
        big.inverse_batch(quaternions=RNG.normal(size=(N, 4)))
    assert info.value.status == 413


def test_limits_read_from_the_server(small_server: Server) -> None:
    t = Advertising()
    with versor.Client(small_server.url, transport=t) as c:
        assert c.limits() == versor.Limits(MAX, 64 << 20, 64 << 20, 512)
    assert t.native_limits, "GET /limits answered 404: a binary older than the route"


def test_limits_fall_back_to_the_documented_defaults_on_404() -> None:
    def handler(request: httpx.Request) -> httpx.Response:
        return httpx.Response(404, json={"code": "not_found", "detail": "no such route"},
                              headers={"content-type": "application/problem+json"})
    with versor.Client("http://versor.test", transport=httpx.MockTransport(handler)) as c:
        lim = c.limits()
    # versor serve --help: --max-items 10000000, --max-body-bytes and --max-response-bytes
    # 67108864, --max-concurrency 512
    assert lim == versor.Limits(10_000_000, 67_108_864, 67_108_864, 512)


def _chunked(small_server: Server, server: Server, op: str, **kwargs: Any) -> tuple[Any, Any, int]:
    t = Advertising()
    with versor.Client(small_server.url, transport=t) as small, versor.Client(server.url) as one:
        got = getattr(small, op)(**kwargs)
        posts = t.posts
        ref = getattr(one, op)(**kwargs)
    return got, ref, posts


@pytest.mark.parametrize("op", ["inverse_batch", "magnitude_batch"])
def test_one_array_ops(small_server: Server, server: Server, op: str) -> None:
    got, ref, posts = _chunked(small_server, server, op, quaternions=RNG.normal(size=(N, 4)))
    assert posts == math.ceil(N / MAX)
    assert got.shape == ref.shape and (bits(got) == bits(ref)).all()


def test_two_and_three_array_ops(small_server: Server, server: Server) -> None:
    a, b = RNG.normal(size=(N, 4)), RNG.normal(size=(N, 4))
    for op, kw in [("compose", {"a": a, "b": b}), ("relative_batch", {"a": a, "b": b}),
                   ("slerp_batch", {"q0": a, "q1": b, "t": RNG.uniform(0, 1, N)}),
                   ("power_batch", {"quaternions": a, "t": RNG.uniform(0, 1, N)}),
                   ("angular_distance_batch", {"a": a, "b": b})]:
        got, ref, posts = _chunked(small_server, server, op, **kw)
        assert posts == math.ceil(N / MAX), op
        assert got.shape == ref.shape and (bits(got) == bits(ref)).all(), op
    got, ref, posts = _chunked(small_server, server, "approx_equal_batch", a=a,
                               b=np.where(np.arange(N)[:, None] % 3 == 0, a, b))
    assert posts == math.ceil(N / MAX)
    assert got.equal.tolist() == ref.equal.tolist() and (bits(got.angles) == bits(ref.angles)).all()
    assert got.equal.sum() == len(range(0, N, 3))


def test_rotate_vectors_one_quaternion_goes_with_every_chunk(small_server: Server,
                                                            server: Server) -> None:
    got, ref, posts = _chunked(small_server, server, "rotate_vectors",
                               quaternions=RNG.normal(size=(1, 4)), vectors=RNG.normal(size=(N, 3)))
    assert posts == math.ceil(N / MAX)
    assert got.shape == (N, 3) and (bits(got) == bits(ref)).all()


def test_convert_reassembles_gimbal_lock_indices(small_server: Server, server: Server) -> None:
    angles = RNG.uniform(-1, 1, size=(N, 3))
    locked = [3, 9, 20, 49]  # in the first, second, third and last chunk
    angles[locked, 1] = np.pi / 2
    q = versor.Client(server.url).convert(from_="euler", to="quaternion", seq="ZYX",
                                          data=angles).data
    got, ref, posts = _chunked(small_server, server, "convert", from_="quaternion", to="euler",
                               seq="ZYX", data=q)
    assert posts == math.ceil(N / MAX)
    assert ref.gimbal_lock.tolist() == locked
    assert got.gimbal_lock.tolist() == locked
    assert (bits(got.data) == bits(ref.data)).all()


def test_identity_count_is_chunked(small_server: Server, server: Server) -> None:
    got, ref, posts = _chunked(small_server, server, "identity", count=N)
    assert posts == math.ceil(N / MAX)
    assert got.shape == (N, 4) and (bits(got) == bits(ref)).all()


def test_an_error_names_the_item_of_the_whole_array(small_server: Server) -> None:
    q = RNG.normal(size=(N, 4))
    q[23] = 0.0  # in the fourth chunk (items 21..27): its index there is 2
    with versor.Client(small_server.url, transport=Advertising()) as c:
        with pytest.raises(versor.InvalidQuaternion) as info:
            c.inverse_batch(quaternions=q)
    assert info.value.item == 23
    assert info.value.field == "quaternions"


def test_async_chunks_in_parallel(small_server: Server, server: Server) -> None:
    q = RNG.normal(size=(N, 4))
    ref = versor.Client(server.url).inverse_batch(quaternions=q)

    class AsyncAdvertising(httpx.AsyncHTTPTransport):
        async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
            resp = await super().handle_async_request(request)
            if request.url.path == "/limits" and resp.status_code == 404:
                await resp.aread()
                await resp.aclose()
                return httpx.Response(200, content=json.dumps({"max_items": MAX}).encode())
            return resp

    async def run() -> Any:
        async with versor.AsyncClient(small_server.url, transport=AsyncAdvertising(),
                                      chunk_concurrency=3) as c:
            assert (await c.limits()).max_items == MAX
            return await c.inverse_batch(quaternions=q)

    got = asyncio.run(run())
    assert (bits(got) == bits(ref)).all()


@pytest.fixture(scope="module")
def small_answers_server() -> Any:
    from conftest import start_server
    s = start_server("--max-response-bytes", "40000")
    yield s
    s.stop()


def test_chunks_also_fit_the_answer_limit(small_answers_server: Server, server: Server) -> None:
    # 1000 matrices are ~73 kB of answer as the server estimates a binary one (8 bytes per
    # number and 1 KiB) against a limit of 40 kB: refused whole, answered in chunks
    q = RNG.normal(size=(1000, 4))
    lim = versor.Limits(max_response_bytes=40000)
    with pytest.raises(versor.BatchTooLarge):  # sent whole (the client told 64 MiB)
        versor.Client(small_answers_server.url, limits=versor.Limits()).convert(
            from_="quaternion", to="matrix", data=q)
    ref = versor.Client(server.url).convert(from_="quaternion", to="matrix", data=q).data
    for given in (lim, None):  # the limit given to the client, and read from GET /limits
        t = Advertising()
        with versor.Client(small_answers_server.url, transport=t, limits=given) as c:
            got = c.convert(from_="quaternion", to="matrix", data=q).data
            assert c.limits().max_response_bytes == 40000
        assert got.shape == (1000, 3, 3) and (bits(got) == bits(ref)).all()
        assert 2 <= t.posts <= 3  # 73 kB over 40 kB: at least two, a margin for the headers
