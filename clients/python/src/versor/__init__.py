"""versor-client: a typed Python client of versor, the quaternion and 3-D rotation service.

    >>> import versor
    >>> with versor.Client() as c:              # VERSOR_URL, default http://127.0.0.1:8080
    ...     c.from_axis_angle(axis=[1, 0, 0], angle=90, degrees=True)
    array([0.70710678, 0.70710678, 0.        , 0.        ])

One method per operation (`versor ops` lists them), keyword arguments with the wire names of
docs/api.md (`from` is `from_`), generated from the server's operation table (`_ops.py`).
Batch operations take and return NumPy arrays and travel as `.npy` / `.npz`, chunked under the
server's limits. Errors are exceptions by the contract's code (`versor.InvalidQuaternion`, …),
all `versor.VersorError`. See docs/python.md.
"""

from __future__ import annotations

from ._base import DEFAULT_LIMITS, VERSION, Limits
from ._errors import (
    ERRORS,
    BatchTooLarge,
    Internal,
    InvalidAxis,
    InvalidEulerSequence,
    InvalidQuaternion,
    InvalidTimes,
    InvalidWeights,
    MalformedRequest,
    MethodNotAllowed,
    NonFiniteInput,
    NotARotation,
    NotFound,
    OutOfRange,
    Overflow,
    Overloaded,
    ShapeMismatch,
    Timeout,
    TooManyHeaders,
    Unauthenticated,
    UnsupportedMediaType,
    UriTooLong,
    VersorConnectionError,
    VersorError,
)
from ._ops import *  # noqa: F403  (the result classes)
from ._ops import OPS, _AsyncOps, _SyncOps

__version__ = VERSION


class Client(_SyncOps):
    """A blocking client of one versor server.

    `Client(base_url=None, *, token=None, timeout=60.0, retries=3, backoff=0.1,
    backoff_max=2.0, max_connections=16, transport=None, limits=None)`: `base_url` defaults to
    `$VERSOR_URL`, else http://127.0.0.1:8080; `token` to `$VERSOR_TOKEN` (sent as
    `Authorization: Bearer`). A connection failure, a connection closed before the answer, and
    a 503 (`overloaded`, or one not from versor) are retried up to `retries` times with exponential backoff
    and jitter (at least the server's `Retry-After`, at most `backoff_max` seconds a wait): the
    operations are pure functions, so sending one again is safe. `timeout` is httpx's (seconds,
    or an `httpx.Timeout`). `limits` overrides what the server advertises at `GET /limits`
    (read once, on the first batch call; `versor serve`'s defaults when the server has no such
    route). `transport` is httpx's (a proxy, a mock, TLS settings through
    `httpx.HTTPTransport(verify=…)`). Use it as a context manager, or call `close()`.
    """


class AsyncClient(_AsyncOps):
    """The same client for asyncio: every operation is a coroutine.

    Takes the arguments of `Client`, plus `chunk_concurrency` (default 4): how many chunks of
    one large batch are in flight at once (never more than the server's `max_concurrency`).
    Use `async with`, or `await aclose()`.
    """


__all__ = [
    "AsyncClient", "Client", "DEFAULT_LIMITS", "ERRORS", "Limits", "OPS", "__version__",
    "BatchTooLarge", "Internal", "InvalidAxis", "InvalidEulerSequence", "InvalidQuaternion",
    "InvalidTimes", "InvalidWeights", "MalformedRequest", "MethodNotAllowed", "NonFiniteInput",
    "NotARotation", "NotFound", "OutOfRange", "Overflow", "Overloaded", "ShapeMismatch",
    "Timeout", "TooManyHeaders", "Unauthenticated", "UnsupportedMediaType", "UriTooLong",
    "VersorConnectionError", "VersorError",
]
