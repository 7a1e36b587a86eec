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


def _by_file(cases: list[tuple[str, str, dict[str, Any]]]) -> dict[str, list[Any]]:
    """The cases grouped by corpus file (one pytest item each: 4,000 items cost more in
    pytest's bookkeeping than in HTTP calls); a failure lists every failing test id."""
    out: dict[str, list[Any]] = {}
    for c in cases:
        out.setdefault(c[0].split("/")[0], []).append(c)
    return out


def _call_failure(client: versor.Client, op: str, test: dict[str, Any]) -> str | None:
    if test["result"] == "valid":
        return rules.check(test, client.call(op, test["input"]))
    try:
        client.call(op, test["input"])
    except versor.VersorError as e:
        if e.code != test["error"]:
            return f"expected {test['error']}, got {e!r}"
        if type(e) is not versor.ERRORS[test["error"]]:
            return f"raised {type(e).__name__}, not versor.ERRORS[{test['error']!r}]"
        if not 400 <= e.status < 500:
            return f"status {e.status}"
        return None
    return f"expected {test['error']}, got an answer"


CALL = _by_file(CORPUS)


@pytest.mark.parametrize("name", sorted(CALL))
def test_vectors_through_call(client: versor.Client, name: str) -> None:
    failures = [f"{vid}: {why}" for vid, op, test in CALL[name]
                if (why := _call_failure(client, op, test))]
    assert not failures, "\n".join(failures)


def test_every_vector_is_run() -> None:
    assert sum(len(v) for v in CALL.values()) == len(CORPUS) > 4000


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


# The typed methods take every valid vector of the single operations, except (a named gap,
# not a silent one) the two `haar_statistics` vectors of `random`: 10^5 quaternions each, judged
# through `call` above; the typed `random` is checked by its other 42 vectors.
TYPED_EXCLUDED = {"haar_statistics"}
TYPED = [c for c in CORPUS if c[2]["result"] == "valid" and isinstance(c[2]["input"], dict)
         and not versor.OPS[c[1]].binary and c[2]["rule"] not in TYPED_EXCLUDED]


TYPED_BY_FILE = _by_file(TYPED)


@pytest.mark.parametrize("name", sorted(TYPED_BY_FILE))
def test_valid_vectors_through_typed_methods(client: versor.Client, ops_table: dict[str, Any],
                                             name: str) -> None:
    failures = []
    for vid, op, test in TYPED_BY_FILE[name]:
        kwargs = {_pyname(k): v for k, v in test["input"].items()}
        result = getattr(client, op)(**kwargs)
        why = rules.check(test, _typed_body(ops_table[op], result))
        if why:
            failures.append(f"{vid}: {why}")
    assert not failures, "\n".join(failures)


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
