"""The transport under the generated methods: configuration, retries, limits, JSON and
binary (`.npy` / `.npz`) calls, and the chunking of batches under the server's limits.

`_SyncBase` and `_AsyncBase` differ only where one blocks and the other awaits; everything that
plans a batch (shapes, chunks, bodies, reassembly) is plain functions shared by both.
"""

from __future__ import annotations

import asyncio
import json
import os
import random
import time
from collections.abc import AsyncIterator, Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import httpx
import numpy as np
import numpy.typing as npt

from . import _npy
from ._errors import VersorConnectionError, VersorError, from_problem

__all__ = ["ArraySpec", "Limits", "OpSpec", "DEFAULT_LIMITS"]

T = TypeVar("T")

DEFAULT_URL = "http://127.0.0.1:8080"
VERSION = "0.1.0"

NPY = "application/x-npy"
NPZ = "application/x-npz"


@dataclass(frozen=True)
class Limits:
    """The server's limits (`GET /limits`; `versor serve --help` gives the defaults)."""

    max_items: int = 10_000_000
    max_body_bytes: int = 64 * 1024 * 1024
    max_response_bytes: int = 64 * 1024 * 1024
    max_concurrency: int = 512


#: What a server without `GET /limits` (404) is taken to have: `versor serve`'s defaults.
DEFAULT_LIMITS = Limits()


@dataclass(frozen=True)
class ArraySpec:
    """One array of a batch operation: its field and the width of one item.

    `width` is 1, 3 or 4 numbers, `"from"` / `"to"` (convert: the width of the representation
    that field names) or `"single4"` (mean_batch's one quaternion, not one per item).
    """

    field: str
    width: int | str


@dataclass(frozen=True)
class OpSpec:
    """What the transport needs to know of one operation (generated from `versor ops --json`)."""

    name: str
    path: str
    output: str
    fields: tuple[str, ...]
    request_arrays: tuple[ArraySpec, ...] = ()
    answer_arrays: tuple[ArraySpec, ...] = ()

    @property
    def binary(self) -> bool:
        return bool(self.answer_arrays)


# --- batch planning (shared by the sync and async clients) ----------------------------------
_REPR_SHAPE: dict[str, tuple[int, ...]] = {
    "quaternion": (4,), "matrix": (3, 3), "axis_angle": (4,), "rotation_vector": (3,),
    "euler": (3,), "mrp": (3,),
}

#: Bytes per answer number, as the server estimates a binary answer before computing it against
#: --max-response-bytes ("about N bytes as packed doubles": 8 per number and 1024 for the
#: headers; a JSON answer is estimated at 25 per number, docs/conventions.md). This client
#: always asks for a binary answer.
_RESPONSE_BYTES_PER_NUMBER = 8
_BODY_MARGIN = 4 * 1024


def _item_shape(spec: ArraySpec, params: Mapping[str, Any]) -> tuple[int, ...]:
    w = spec.width
    if w in ("from", "to"):
        return _REPR_SHAPE.get(str(params.get(str(w))), (3,))
    if w == "single4":
        return (4,)
    assert isinstance(w, int)
    return () if w == 1 else (w,)


@dataclass
class _Plan:
    spec: OpSpec
    arrays: dict[str, npt.NDArray[np.float64]]
    params: dict[str, Any]
    n: int | None  # items along axis 0 (None: not chunkable)
    single: bool  # every array was one item alone: answer without the leading axis
    scalar_first: bool
    broadcast: set[str] = field(default_factory=set)  # arrays of 1 item sent whole each chunk


def plan_batch(spec: OpSpec, arrays: Mapping[str, Any], params: Mapping[str, Any],
               scalar_first: bool) -> _Plan:
    p = {k: v for k, v in params.items() if v is not None}
    if not scalar_first:
        if "layout" in spec.fields:
            p["layout"] = "xyzw"
        if "to_layout" in spec.fields:
            p["to_layout"] = "xyzw"
    out: dict[str, npt.NDArray[np.float64]] = {}
    counts: dict[str, int] = {}
    fits = True
    singles = []
    for a in spec.request_arrays:
        x = arrays.get(a.field)
        if x is None:
            continue
        arr = np.ascontiguousarray(x, dtype="<f8")
        shape = _item_shape(a, p)
        out[a.field] = arr
        if arr.shape == shape:
            singles.append(True)
            out[a.field] = arr.reshape((1,) + shape)
            counts[a.field] = 1
        elif arr.ndim == len(shape) + 1 and arr.shape[1:] == shape:
            singles.append(False)
            counts[a.field] = arr.shape[0]
        elif shape == (3, 3) and arr.ndim == 2 and arr.shape[1] == 9:
            singles.append(False)
            counts[a.field] = arr.shape[0]
        else:
            fits = False  # the server names the shape error (shape_mismatch)
    plan = _Plan(spec, out, p, None, bool(singles) and all(singles), scalar_first)
    if spec.output != "items" or not fits:
        return plan
    if not spec.request_arrays:
        count = p.get("count")
        plan.n = int(count) if isinstance(count, int) else None
        return plan
    n = max(counts.values(), default=0)
    if any(c not in (1, n) for c in counts.values()):
        return plan  # lengths differ: one request, the server's shape_mismatch
    plan.n = n
    plan.broadcast = {k for k, c in counts.items() if c == 1 and n > 1}
    return plan


def chunk_bounds(plan: _Plan, limits: Limits) -> list[tuple[int, int]]:
    """[start, stop) of each request: under max_items, the body and the answer limits."""
    if plan.n is None or plan.n == 0:
        return [(0, plan.n or 0)]
    per_item_body = sum(
        a.itemsize * (a.size // max(a.shape[0], 1))
        for k, a in plan.arrays.items() if k not in plan.broadcast)
    fixed_body = sum(a.nbytes for k, a in plan.arrays.items() if k in plan.broadcast)
    per_item_answer = sum(
        int(np.prod(_item_shape(a, plan.params))) for a in plan.spec.answer_arrays
        if a.width != "single4" and a.field != "gimbal_lock")  # indices of a few items
    size = limits.max_items
    if per_item_body:
        size = min(size, max(1, (limits.max_body_bytes - _BODY_MARGIN - fixed_body)
                             // per_item_body))
    if per_item_answer:
        size = min(size, max(1, (limits.max_response_bytes - _BODY_MARGIN)
                             // (per_item_answer * _RESPONSE_BYTES_PER_NUMBER)))
    return [(s, min(s + size, plan.n)) for s in range(0, plan.n, size)]


@dataclass
class _Request:
    params: dict[str, str]
    headers: dict[str, str]
    parts: _npy.Parts | None
    json_body: dict[str, Any] | None


def _query_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _accept(plan: _Plan) -> str:
    if plan.spec.name == "convert":
        # gimbal_lock (the second answer array) is only ever non-empty for Euler targets
        return NPZ if plan.params.get("to") == "euler" else NPY
    return NPZ if len(plan.spec.answer_arrays) > 1 else NPY


def chunk_request(plan: _Plan, start: int, stop: int, accept: str) -> _Request:
    headers = {"Accept": accept}
    if not plan.spec.request_arrays:
        body = dict(plan.params)
        if plan.n is not None:
            body["count"] = stop - start
        return _Request({}, headers, None, body)
    params = {k: _query_value(v) for k, v in plan.params.items()}
    whole = plan.n is None
    arrays = {k: (a if whole or k in plan.broadcast else a[start:stop])
              for k, a in plan.arrays.items()}
    if len(arrays) == 1:
        (a,) = arrays.values()
        parts = _npy.npy_parts(np.ascontiguousarray(a))
        headers["Content-Type"] = NPY
    else:
        parts = _npy.npz_parts({k: np.ascontiguousarray(a) for k, a in arrays.items()})
        headers["Content-Type"] = NPZ
    headers["Content-Length"] = str(sum(len(p) for p in parts))
    return _Request(params, headers, parts, None)


def omitted(resp: httpx.Response) -> bool:
    return bool(resp.headers.get("versor-omitted-arrays", "").strip())


def _defaults(plan: _Plan, got: dict[str, Any]) -> dict[str, Any]:
    for a in plan.spec.answer_arrays:
        if a.field not in got:
            got[a.field] = (np.zeros(0, dtype=np.int64) if a.field == "gimbal_lock"
                            else [] if a.field == "warnings" else None)
    return got


def decode_answer(plan: _Plan, content_type: str, body: npt.NDArray[Any] | bytes) -> dict[str, Any]:
    if isinstance(body, np.ndarray):
        first = plan.spec.answer_arrays[0].field
        got: dict[str, Any] = {first: body}
    else:
        got = dict(_npy.read_npz(body))
    if "warnings" in got and isinstance(got["warnings"], np.ndarray):
        got["warnings"] = [str(w) for w in got["warnings"].ravel()]
    return _defaults(plan, got)


def merge(plan: _Plan, bounds: list[tuple[int, int]], answers: list[dict[str, Any]]) -> dict[str, Any]:
    if len(answers) == 1:
        out = answers[0]
    else:
        out = {}
        for a in plan.spec.answer_arrays:
            vals = [ans[a.field] for ans in answers]
            if a.field == "gimbal_lock":
                out[a.field] = np.concatenate(
                    [np.asarray(v, dtype=np.int64) + s for v, (s, _) in zip(vals, bounds)])
            elif a.field == "warnings":
                out[a.field] = [w for v in vals for w in v]
            else:
                out[a.field] = np.concatenate(vals, axis=0)
    for a in plan.spec.answer_arrays:
        v = out.get(a.field)
        if a.width == "single4" and isinstance(v, np.ndarray) and not plan.scalar_first:
            out[a.field] = v[[1, 2, 3, 0]]  # mean_batch answers w, x, y, z whatever the layout
        elif plan.single and isinstance(v, np.ndarray) and a.field != "gimbal_lock" \
                and a.width != "single4" and v.ndim >= 1 and v.shape[0] == 1:
            out[a.field] = v[0]
    return out


def _offset_item(e: VersorError, start: int) -> VersorError:
    if e.item is not None and start:
        e.item += start
    return e


# --- the two clients' common configuration ----------------------------------------------------
_RETRYABLE = (httpx.ConnectError, httpx.ConnectTimeout, httpx.RemoteProtocolError,
              httpx.ReadError, httpx.WriteError)


class _Config:
    def __init__(self, base_url: str | None, token: str | None, retries: int,
                 backoff: float, backoff_max: float) -> None:
        self.base_url = (base_url or os.environ.get("VERSOR_URL") or DEFAULT_URL).rstrip("/")
        tok = token if token is not None else os.environ.get("VERSOR_TOKEN")
        self.headers = {"User-Agent": f"versor-client/{VERSION}"}
        if tok:
            self.headers["Authorization"] = f"Bearer {tok}"
        if retries < 0:
            raise ValueError("retries must be >= 0")
        self.retries = retries
        self.backoff = backoff
        self.backoff_max = backoff_max

    def delay(self, attempt: int, resp: httpx.Response | None) -> float:
        d = min(self.backoff_max, self.backoff * (2 ** attempt)) * (0.5 + random.random() / 2)
        if resp is not None:
            try:
                d = max(d, min(float(resp.headers.get("retry-after", "0")), self.backoff_max))
            except ValueError:
                pass
        return d


def _http_limits(max_connections: int) -> httpx.Limits:
    return httpx.Limits(max_connections=max_connections,
                        max_keepalive_connections=max_connections)


def _limits_from(resp: httpx.Response, body: bytes) -> Limits:
    if resp.status_code == 404:
        return DEFAULT_LIMITS
    if resp.status_code >= 400:
        raise from_problem(resp.status_code, body, resp.headers.get("content-type", ""))
    d = json.loads(body)
    base = DEFAULT_LIMITS
    return Limits(**{k: int(d.get(k, getattr(base, k))) for k in
                     ("max_items", "max_body_bytes", "max_response_bytes", "max_concurrency")})


def _retryable_503(resp: httpx.Response, body: bytes) -> bool:
    """A 503 worth sending again: `overloaded` (load shed), or one not from versor (a proxy with
    no instance ready). Not versor's `timeout`: that request took longer than
    --request-timeout-secs, and sending it again would most likely take as long."""
    return from_problem(503, body, resp.headers.get("content-type", "")).code != "timeout"


class _SyncBase:
    """Blocking transport of `versor.Client`."""

    def __init__(self, base_url: str | None = None, *, token: str | None = None,
                 timeout: float | httpx.Timeout = 60.0, retries: int = 3,
                 backoff: float = 0.1, backoff_max: float = 2.0, max_connections: int = 16,
                 transport: httpx.BaseTransport | None = None,
                 limits: Limits | None = None) -> None:
        self._cfg = _Config(base_url, token, retries, backoff, backoff_max)
        self._http = httpx.Client(base_url=self._cfg.base_url, headers=self._cfg.headers,
                                  timeout=timeout, limits=_http_limits(max_connections),
                                  transport=transport)
        self._limits: Limits | None = limits

    @property
    def base_url(self) -> str:
        return self._cfg.base_url

    def close(self) -> None:
        self._http.close()

    def __enter__(self: T) -> T:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _send(self, method: str, path: str, reader: Callable[[httpx.Response], T], *,
              params: Mapping[str, str] | None = None, headers: Mapping[str, str] | None = None,
              json_body: Any = None, parts: _npy.Parts | None = None,
              ok_404: bool = False) -> T:
        attempt = 0
        while True:
            resp: httpx.Response | None = None
            try:
                content: Any = None
                h = dict(headers or {})
                if parts is not None:
                    content = iter(parts)
                elif json_body is not None:
                    content = json.dumps(json_body, allow_nan=False).encode()
                    h["Content-Type"] = "application/json"
                req = self._http.build_request(method, path, params=params, headers=h,
                                               content=content)
                resp = self._http.send(req, stream=True)
                try:
                    if resp.status_code == 503 and attempt < self._cfg.retries \
                            and _retryable_503(resp, resp.read()):
                        pass
                    elif resp.status_code >= 400 and not (ok_404 and resp.status_code == 404):
                        body = resp.read()
                        raise from_problem(resp.status_code, body,
                                           resp.headers.get("content-type", ""))
                    else:
                        return reader(resp)
                finally:
                    resp.close()
            except _RETRYABLE as e:
                if attempt >= self._cfg.retries:
                    raise VersorConnectionError(f"{type(e).__name__}: {e}") from e
                resp = None
            except httpx.TimeoutException as e:
                raise VersorConnectionError(f"timed out: {type(e).__name__}: {e}") from e
            time.sleep(self._cfg.delay(attempt, resp))
            attempt += 1

    def call(self, op: str, body: Any) -> Any:
        """POST `body` (any JSON value) to /v1/{op} and return the parsed JSON answer."""
        return self._send("POST", f"/v1/{op}", lambda r: json.loads(r.read()), json_body=body)

    def limits(self) -> Limits:
        """The server's limits (`GET /limits`, once per client; the defaults if it has none)."""
        if self._limits is None:
            self._limits = self._send("GET", "/limits", lambda r: _limits_from(r, r.read()),
                                      ok_404=True)
        return self._limits

    def server_operations(self) -> list[str]:
        """The operations the server has, from its OpenAPI document (`GET /openapi.json`)."""
        doc = self._send("GET", "/openapi.json", lambda r: json.loads(r.read()))
        return sorted(p.removeprefix("/v1/") for p in doc["paths"] if p.startswith("/v1/"))

    def _json(self, op: str, body: dict[str, Any]) -> dict[str, Any]:
        got = self.call(op, body)
        assert isinstance(got, dict)
        return got

    def _read_one(self, plan: _Plan, req: _Request) -> tuple[str, Any, bool]:
        def reader(r: httpx.Response) -> tuple[str, Any, bool]:
            ct = r.headers.get("content-type", "")
            if ct.startswith(NPY):
                npy = _npy.NpyReader()
                for chunk in r.iter_bytes():  # decoded, if the server compressed it
                    npy.feed(chunk)
                return ct, npy.result(), omitted(r)
            return ct, r.read(), False
        return self._send("POST", plan.spec.path, reader, params=req.params,
                          headers=req.headers, json_body=req.json_body, parts=req.parts)

    def _batch(self, op: OpSpec, arrays: Mapping[str, Any], params: Mapping[str, Any],
               scalar_first: bool) -> dict[str, Any]:
        plan = plan_batch(op, arrays, params, scalar_first)
        bounds = chunk_bounds(plan, self.limits()) if plan.n is not None else [(0, 0)]
        answers = []
        for start, stop in bounds:
            try:
                ct, body, more = self._read_one(plan, chunk_request(plan, start, stop,
                                                                    _accept(plan)))
                if more:  # arrays we did not expect: ask again for all of them
                    ct, body, _ = self._read_one(plan, chunk_request(plan, start, stop, NPZ))
            except VersorError as e:
                raise _offset_item(e, start) from None
            answers.append(decode_answer(plan, ct, body))
        return merge(plan, bounds, answers)


class _AsyncBase:
    """Awaiting transport of `versor.AsyncClient` (the same behaviour as `_SyncBase`)."""

    def __init__(self, base_url: str | None = None, *, token: str | None = None,
                 timeout: float | httpx.Timeout = 60.0, retries: int = 3,
                 backoff: float = 0.1, backoff_max: float = 2.0, max_connections: int = 16,
                 transport: httpx.AsyncBaseTransport | None = None,
                 chunk_concurrency: int = 4, limits: Limits | None = None) -> None:
        self._cfg = _Config(base_url, token, retries, backoff, backoff_max)
        self._http = httpx.AsyncClient(base_url=self._cfg.base_url, headers=self._cfg.headers,
                                       timeout=timeout, limits=_http_limits(max_connections),
                                       transport=transport)
        self._limits: Limits | None = limits
        self._limits_lock: asyncio.Lock | None = None  # one GET /limits for concurrent calls
        self._chunk_concurrency = max(1, chunk_concurrency)

    @property
    def base_url(self) -> str:
        return self._cfg.base_url

    async def aclose(self) -> None:
        await self._http.aclose()

    async def __aenter__(self: T) -> T:
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    async def _send(self, method: str, path: str, reader: Callable[[httpx.Response], Any], *,
                    params: Mapping[str, str] | None = None,
                    headers: Mapping[str, str] | None = None, json_body: Any = None,
                    parts: _npy.Parts | None = None, ok_404: bool = False) -> Any:
        attempt = 0
        while True:
            resp: httpx.Response | None = None
            try:
                content: Any = None
                h = dict(headers or {})
                if parts is not None:
                    content = _aiter(parts)
                elif json_body is not None:
                    content = json.dumps(json_body, allow_nan=False).encode()
                    h["Content-Type"] = "application/json"
                req = self._http.build_request(method, path, params=params, headers=h,
                                               content=content)
                resp = await self._http.send(req, stream=True)
                try:
                    if resp.status_code == 503 and attempt < self._cfg.retries \
                            and _retryable_503(resp, await resp.aread()):
                        pass
                    elif resp.status_code >= 400 and not (ok_404 and resp.status_code == 404):
                        body = await resp.aread()
                        raise from_problem(resp.status_code, body,
                                           resp.headers.get("content-type", ""))
                    else:
                        return await reader(resp)
                finally:
                    await resp.aclose()
            except _RETRYABLE as e:
                if attempt >= self._cfg.retries:
                    raise VersorConnectionError(f"{type(e).__name__}: {e}") from e
                resp = None
            except httpx.TimeoutException as e:
                raise VersorConnectionError(f"timed out: {type(e).__name__}: {e}") from e
            await asyncio.sleep(self._cfg.delay(attempt, resp))
            attempt += 1

    async def call(self, op: str, body: Any) -> Any:
        """POST `body` (any JSON value) to /v1/{op} and return the parsed JSON answer."""
        async def reader(r: httpx.Response) -> Any:
            return json.loads(await r.aread())
        return await self._send("POST", f"/v1/{op}", reader, json_body=body)

    async def limits(self) -> Limits:
        """The server's limits (`GET /limits`, once per client; the defaults if it has none)."""
        if self._limits is None:
            if self._limits_lock is None:
                self._limits_lock = asyncio.Lock()
            async with self._limits_lock:
                if self._limits is None:
                    async def reader(r: httpx.Response) -> Limits:
                        return _limits_from(r, await r.aread())
                    self._limits = await self._send("GET", "/limits", reader, ok_404=True)
        assert self._limits is not None
        return self._limits

    async def server_operations(self) -> list[str]:
        """The operations the server has, from its OpenAPI document (`GET /openapi.json`)."""
        async def reader(r: httpx.Response) -> Any:
            return json.loads(await r.aread())
        doc = await self._send("GET", "/openapi.json", reader)
        return sorted(p.removeprefix("/v1/") for p in doc["paths"] if p.startswith("/v1/"))

    async def _json(self, op: str, body: dict[str, Any]) -> dict[str, Any]:
        got = await self.call(op, body)
        assert isinstance(got, dict)
        return got

    async def _read_one(self, plan: _Plan, req: _Request) -> tuple[str, Any, bool]:
        async def reader(r: httpx.Response) -> tuple[str, Any, bool]:
            ct = r.headers.get("content-type", "")
            if ct.startswith(NPY):
                npy = _npy.NpyReader()
                async for chunk in r.aiter_bytes():
                    npy.feed(chunk)
                return ct, npy.result(), omitted(r)
            return ct, await r.aread(), False
        result: tuple[str, Any, bool] = await self._send(
            "POST", plan.spec.path, reader, params=req.params, headers=req.headers,
            json_body=req.json_body, parts=req.parts)
        return result

    async def _batch(self, op: OpSpec, arrays: Mapping[str, Any], params: Mapping[str, Any],
                     scalar_first: bool) -> dict[str, Any]:
        plan = plan_batch(op, arrays, params, scalar_first)
        limits = await self.limits() if plan.n is not None else DEFAULT_LIMITS
        bounds = chunk_bounds(plan, limits) if plan.n is not None else [(0, 0)]
        gate = asyncio.Semaphore(min(self._chunk_concurrency, limits.max_concurrency))

        async def one(start: int, stop: int) -> dict[str, Any]:
            async with gate:
                try:
                    ct, body, more = await self._read_one(
                        plan, chunk_request(plan, start, stop, _accept(plan)))
                    if more:
                        ct, body, _ = await self._read_one(
                            plan, chunk_request(plan, start, stop, NPZ))
                except VersorError as e:
                    raise _offset_item(e, start) from None
                return decode_answer(plan, ct, body)

        answers = list(await asyncio.gather(*(one(s, e) for s, e in bounds)))
        return merge(plan, bounds, answers)


async def _aiter(parts: _npy.Parts) -> AsyncIterator[bytes | memoryview]:
    for p in parts:
        yield p


