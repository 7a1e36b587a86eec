"""Every corpus vector (vectors/*.json) through the client, judged by the corpus's own rules.

`Client.call` (the generic path: the vector's `input` as it is) for all of them; the typed
methods for the valid vectors of the single operations (the input's fields as keyword
arguments, the answer turned back into the wire's JSON shape) and for the lecture's worked
examples. Expected values are the corpus's (vectors/gen/rules.py compares), never the client's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import rules  # vectors/gen/rules.py, the reference implementation of the comparison rules
from conftest import corpus

import versor

CORPUS = corpus()


def _ids(cases: list[tuple[str, str, dict[str, Any]]]) -> list[str]:
    return [c[0] for c in cases]


@pytest.mark.parametrize(("vid", "op", "test"), CORPUS, ids=_ids(CORPUS))
def test_vector_through_call(client: versor.Client, vid: str, op: str,
                             test: dict[str, Any]) -> None:
    if test["result"] == "valid":
        got = client.call(op, test["input"])
        why = rules.check(test, got)
        assert why is None, f"{vid}: {why}"
    else:
        with pytest.raises(versor.VersorError) as info:
            client.call(op, test["input"])
        e = info.value
        assert e.code == test["error"], f"{vid}: {e!r}"
        assert type(e) is versor.ERRORS[test["error"]], f"{vid}: {type(e).__name__}"
        assert 400 <= e.status < 500


def _pyname(name: str) -> str:
    return "from_" if name == "from" else name


def _to_wire(kind: str, value: Any) -> Any:
    """A typed answer's field back in the JSON form of docs/api.md."""
    if kind == "quaternion":
        return dict(zip("wxyz", np.asarray(value).tolist()))
    if kind == "list<quaternion>":
        return [dict(zip("wxyz", row)) for row in np.asarray(value).tolist()]
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def _typed_body(op: dict[str, Any], result: Any) -> dict[str, Any]:
    fields = op["response"]
    if len(fields) == 1:
        values = {fields[0]["name"]: result}
    else:
        values = {f["name"]: getattr(result, f["name"]) for f in fields}
    body = {}
    for f in fields:
        v = values[f["name"]]
        if v is None or (f["name"] == "warnings" and not v):
            continue  # absent on the wire: optional fields, warnings only when there are any
        body[f["name"]] = _to_wire(f["kind"], v)
    return body


TYPED = [c for c in CORPUS if c[2]["result"] == "valid" and isinstance(c[2]["input"], dict)
         and not versor.OPS[c[1]].binary]


@pytest.mark.parametrize(("vid", "op", "test"), TYPED, ids=_ids(TYPED))
def test_valid_vector_through_typed_method(client: versor.Client, ops_table: dict[str, Any],
                                           vid: str, op: str, test: dict[str, Any]) -> None:
    kwargs = {_pyname(k): v for k, v in test["input"].items()}
    result = getattr(client, op)(**kwargs)
    why = rules.check(test, _typed_body(ops_table[op], result))
    assert why is None, f"{vid}: {why}"


LECTURE = [c for c in CORPUS if c[0].startswith("lecture/")]


def test_the_lecture_is_in_the_corpus() -> None:
    assert len(LECTURE) >= 20  # vectors/lecture.json's numberOfTests is 22


@pytest.mark.parametrize(("vid", "op", "test"), LECTURE, ids=_ids(LECTURE))
def test_lecture_example_through_async_typed_method(server: Any, ops_table: dict[str, Any],
                                                     vid: str, op: str,
                                                     test: dict[str, Any]) -> None:
    import asyncio

    async def run() -> Any:
        async with versor.AsyncClient(server.url) as c:
            kwargs = {_pyname(k): v for k, v in test["input"].items()}
            return await getattr(c, op)(**kwargs)

    assert test["result"] == "valid"
    why = rules.check(test, _typed_body(ops_table[op], asyncio.run(run())))
    assert why is None, f"{vid}: {why}"
