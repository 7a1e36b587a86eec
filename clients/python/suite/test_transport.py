"""Configuration, retries and concurrency: environment, tokens, backoff on connection failures
and 503, a server restarted mid-run, the async client under concurrent load."""

from __future__ import annotations

import asyncio
import threading
from typing import Any

import httpx
import numpy as np
import pytest
from conftest import TOKEN, Server, start_server

import versor


def test_url_and_token_from_the_environment(auth_server: Server,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("VERSOR_URL", auth_server.url)
    monkeypatch.setenv("VERSOR_TOKEN", TOKEN)
    with versor.Client() as c:
        assert c.base_url == auth_server.url
        assert c.dot(a=[1, 2, 3, 4], b=[1, 1, 1, 1]) == 10.0
    monkeypatch.delenv("VERSOR_TOKEN")
    with versor.Client() as c, pytest.raises(versor.Unauthenticated):
        c.dot(a=[1, 2, 3, 4], b=[1, 1, 1, 1])


def test_default_url(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("VERSOR_URL", raising=False)
    assert versor.Client().base_url == "http://127.0.0.1:8080"


def _flaky(failures: list[Any]) -> httpx.MockTransport:
    """Fails with each of `failures` in turn (an exception, or a status), then answers."""
    def handler(request: httpx.Request) -> httpx.Response:
        handler.calls += 1  # type: ignore[attr-defined]
        if failures:
            f = failures.pop(0)
            if isinstance(f, Exception):
                raise f
            return httpx.Response(f, json={"code": "overloaded", "detail": "shed"})
        return httpx.Response(200, json={"norm": 1.0})
    handler.calls = 0  # type: ignore[attr-defined]
    return httpx.MockTransport(handler)


@pytest.mark.parametrize("failure", [httpx.ConnectError("refused"),
                                     httpx.RemoteProtocolError("closed before the answer"),
                                     503])
def test_retried(failure: Any) -> None:
    t = _flaky([failure, failure])
    with versor.Client("http://versor.test", transport=t, backoff=0.001) as c:
        assert c.norm(q=[1, 0, 0, 0]) == 1.0
    assert t.handler.calls == 3  # type: ignore[attr-defined]


def test_retries_are_bounded() -> None:
    t = _flaky([httpx.ConnectError("refused")] * 10)
    with versor.Client("http://versor.test", transport=t, retries=2, backoff=0.001) as c:
        with pytest.raises(versor.VersorConnectionError) as info:
            c.norm(q=[1, 0, 0, 0])
    assert t.handler.calls == 3 and info.value.status == 0  # type: ignore[attr-defined]


def test_a_request_timeout_is_not_retried() -> None:
    def handler(request: httpx.Request) -> httpx.Response:
        handler.calls += 1  # type: ignore[attr-defined]
        return httpx.Response(503, headers={"retry-after": "1"},
                              json={"code": "timeout", "detail": "took longer than 30 s"})
    handler.calls = 0  # type: ignore[attr-defined]
    with versor.Client("http://versor.test", transport=httpx.MockTransport(handler),
                       backoff=0.001) as c, pytest.raises(versor.Timeout):
        c.norm(q=[1, 0, 0, 0])
    assert handler.calls == 1  # type: ignore[attr-defined]


def test_errors_of_the_request_are_not_retried() -> None:
    t = _flaky([422])
    with versor.Client("http://versor.test", transport=t, backoff=0.001) as c:
        with pytest.raises(versor.Overloaded):  # the mock's body says overloaded, with 422
            c.norm(q=[1, 0, 0, 0])
    assert t.handler.calls == 1  # type: ignore[attr-defined]


def test_a_read_timeout_is_not_retried() -> None:
    t = _flaky([httpx.ReadTimeout("slow")])
    with versor.Client("http://versor.test", transport=t) as c:
        with pytest.raises(versor.VersorConnectionError, match="timed out"):
            c.norm(q=[1, 0, 0, 0])
    assert t.handler.calls == 1  # type: ignore[attr-defined]


def test_a_closed_port_fails_after_the_retries() -> None:
    from conftest import free_port
    with versor.Client(f"http://127.0.0.1:{free_port()}", retries=1, backoff=0.001) as c:
        with pytest.raises(versor.VersorConnectionError):
            c.norm(q=[1, 0, 0, 0])


def test_a_server_restarted_mid_run() -> None:
    first = start_server("--drain-timeout-secs", "2")
    second: list[Server] = []
    restarted = threading.Event()

    def restart() -> None:
        first.stop()
        second.append(start_server("--drain-timeout-secs", "2", http_port=first.http_port))
        restarted.set()

    q = np.random.default_rng(5).normal(size=(100, 4))
    try:
        with versor.Client(first.url, retries=12, backoff=0.02, backoff_max=0.5) as c:
            ref = c.to_matrix(q=[1, 2, 3, 4]), c.inverse_batch(quaternions=q)
            thread = threading.Thread(target=restart)
            thread.start()
            during = after = 0  # calls begun before the new server was ready, and after
            while after < 20:
                begun_during = not restarted.is_set()
                m, inv = c.to_matrix(q=[1, 2, 3, 4]), c.inverse_batch(quaternions=q)
                assert (m == ref[0]).all() and (inv == ref[1]).all()
                if begun_during:
                    during += 1
                else:
                    after += 1
            thread.join()
        assert first.proc.returncode == 0 and during > 0
    finally:
        first.stop()
        for s in second:
            s.stop()


def test_async_client_under_concurrency(server: Server, client: versor.Client) -> None:
    rng = np.random.default_rng(9)
    qs = rng.normal(size=(200, 4))
    want_m = [client.to_matrix(q=q) for q in qs]
    want_batch = client.inverse_batch(quaternions=qs)

    async def run() -> tuple[list[Any], list[Any]]:
        async with versor.AsyncClient(server.url, max_connections=8) as c:
            singles = await asyncio.gather(*(c.to_matrix(q=q) for q in qs))
            batches = await asyncio.gather(*(c.inverse_batch(quaternions=qs) for _ in range(20)))
            return list(singles), list(batches)

    singles, batches = asyncio.run(run())
    assert all((a == b).all() for a, b in zip(singles, want_m))
    assert all((b == want_batch).all() for b in batches)


def test_load_shed_with_503_is_retried() -> None:
    shed = start_server("--max-concurrency", "1")
    statuses: list[int] = []

    class Counting(httpx.AsyncHTTPTransport):
        async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
            resp = await super().handle_async_request(request)
            statuses.append(resp.status_code)
            return resp

    # small calls: a large body is mostly upload, and uploads from one asyncio thread seldom
    # overlap; 100 small calls at once always meet the limit of 1
    async def run() -> list[Any]:
        async with versor.AsyncClient(shed.url, transport=Counting(), max_connections=16,
                                      retries=200, backoff=0.005, backoff_max=0.02) as c:
            return list(await asyncio.gather(*(c.to_matrix(q=[1, 2, 3, 4])
                                               for _ in range(100))))

    try:
        got = asyncio.run(run())
        with versor.Client(shed.url) as c:
            want = c.to_matrix(q=[1, 2, 3, 4])
    finally:
        shed.stop()
    assert all((g == want).all() for g in got)
    assert 503 in statuses, "no call was shed: the test did not test the retry"
    assert statuses.count(200) == 100
