"""Each error code of the contract is an exception class, raised from the problem+json body.

The list of codes comes from the docs (docs/conventions.md's tables, docs/api.md's transport
codes), not from the client; each is then provoked on the real server where it can be.
"""

from __future__ import annotations

import re
from typing import Any

import httpx
import numpy as np
import pytest
from conftest import REPO, TOKEN, Server

import versor


def documented_codes() -> set[str]:
    conv = (REPO / "docs" / "conventions.md").read_text()
    codes = set(re.findall(r"^\| `([a-z_]+)` \|", conv, re.M))
    api = (REPO / "docs" / "api.md").read_text()
    line = next(ln for ln in api.splitlines() if ln.startswith("| `code` |"))
    codes |= set(re.findall(r"`([a-z_]+)`", line.split("transport's own:")[1]))
    return codes


def test_every_documented_code_has_its_class() -> None:
    codes = documented_codes()
    assert {"invalid_quaternion", "not_a_rotation", "overloaded", "not_found"} <= codes
    for code in codes:
        cls = versor.ERRORS.get(code)
        assert cls is not None, f"no exception class for {code}"
        assert cls.code == code and issubclass(cls, versor.VersorError)
        assert cls.__name__ == "".join(p.capitalize() for p in code.split("_"))
        assert getattr(versor, cls.__name__) is cls


CASES: list[tuple[str, int, str, dict[str, Any]]] = [
    ("malformed_request", 400, "call", {"op": "normalize", "body": {"q": {"w": 1.0}}}),
    ("non_finite_input", 422, "from_axis_angle", {"axis": [float("nan"), 0, 0], "angle": 1.0}),
    ("invalid_quaternion", 422, "normalize", {"q": [0, 0, 0, 0]}),
    ("not_a_rotation", 422, "from_matrix", {"matrix": np.diag([1.0, 1.0, -1.0])}),
    ("invalid_euler_sequence", 422, "from_euler", {"seq": "XYZX", "angles": [0, 0, 0]}),
    ("invalid_axis", 422, "from_axis_angle", {"axis": [0, 0, 0], "angle": 1.0}),
    ("invalid_weights", 422, "mean", {"quaternions": [[1, 0, 0, 0]] * 2, "weights": [-1, 1]}),
    ("shape_mismatch", 422, "mean", {"quaternions": []}),
    ("overflow", 422, "add", {"a": [1e308, 0, 0, 0], "b": [1e308, 0, 0, 0]}),
    ("invalid_times", 422, "interpolate", {"times": [0, 0], "quaternions": [[1, 0, 0, 0]] * 2,
                                          "query_times": [0]}),
    ("out_of_range", 422, "interpolate", {"times": [0, 1], "quaternions": [[1, 0, 0, 0]] * 2,
                                         "query_times": [2]}),
    ("not_found", 404, "call", {"op": "no_such_operation", "body": {}}),
]


@pytest.mark.parametrize(("code", "status", "method", "kwargs"), CASES, ids=[c[0] for c in CASES])
def test_code_raises_its_class(client: versor.Client, code: str, status: int, method: str,
                               kwargs: dict[str, Any]) -> None:
    cls = versor.ERRORS[code]
    with pytest.raises(cls) as info:
        if method == "call":
            client.call(kwargs["op"], kwargs["body"])
        else:
            getattr(client, method)(**kwargs)
    e = info.value
    assert type(e) is cls and isinstance(e, versor.VersorError)
    assert e.code == code and e.status == status
    assert e.detail and e.problem["code"] == code
    assert code in str(e)


def test_field_and_item(client: versor.Client) -> None:
    with pytest.raises(versor.InvalidQuaternion) as info:
        client.normalize(q=[0, 0, 0, 0])
    assert info.value.field == "q" and info.value.item is None
    q = np.ones((5, 4))
    q[3] = np.nan
    with pytest.raises(versor.VersorError) as batch:
        client.inverse_batch(quaternions=q)
    assert batch.value.item == 3 and batch.value.field == "quaternions"


def test_batch_too_large(small_server: Server) -> None:
    with versor.Client(small_server.url) as c, pytest.raises(versor.BatchTooLarge) as info:
        c.random(seed=1, count=8)  # --max-items 7
    assert info.value.status == 413


def test_unauthenticated(auth_server: Server) -> None:
    with versor.Client(auth_server.url, token="wrong") as c:
        with pytest.raises(versor.Unauthenticated) as info:
            c.norm(q=[1, 0, 0, 0])
    assert info.value.status == 401
    with versor.Client(auth_server.url, token=TOKEN) as c:
        assert c.norm(q=[3, 0, 4, 0]) == 5.0


def test_overloaded_after_the_retries() -> None:
    calls = []

    def handler(request: httpx.Request) -> httpx.Response:
        calls.append(request)
        return httpx.Response(503, headers={"content-type": "application/problem+json",
                                            "retry-after": "1"},
                              json={"code": "overloaded", "detail": "no room", "status": 503})

    with versor.Client("http://versor.test", transport=httpx.MockTransport(handler), retries=2,
                       backoff=0.001, backoff_max=0.001) as c:
        with pytest.raises(versor.Overloaded) as info:
            c.norm(q=[1, 0, 0, 0])
    assert info.value.status == 503 and len(calls) == 3


def test_an_answer_that_is_not_problem_json() -> None:
    def handler(request: httpx.Request) -> httpx.Response:
        return httpx.Response(400, content=b"")  # hyper's bare 400 (docs/api.md)

    with versor.Client("http://versor.test", transport=httpx.MockTransport(handler)) as c:
        with pytest.raises(versor.VersorError) as info:
            c.norm(q=[1, 0, 0, 0])
    assert type(info.value) is versor.VersorError
    assert info.value.status == 400 and info.value.code == "http_400"
