"""Exceptions by error code: every problem+json answer of versor becomes a `VersorError`.

Each code of the contract (docs/conventions.md, "Numbers and errors") and of the transport
(docs/api.md, "Errors") has a subclass, so that a program branches with `except`, not on
strings. A code this client does not know yet still raises `VersorError` with that `code`.
"""

from __future__ import annotations

from typing import Any


class VersorError(Exception):
    """An error answered by versor (or, for `VersorConnectionError`, no answer at all).

    Attributes: `code` (the contract's error code, `"invalid_quaternion"`, …), `field` (the
    request field it is about, or None), `item` (the 0-based index of the failing item of a
    batch, counted over the whole array the caller passed even when it was sent in chunks, or
    None), `detail` (the server's explanation), `status` (the HTTP status, 0 without an answer),
    `title` and `problem` (the whole problem+json body as parsed, {} when there was none).
    """

    code: str = "unknown"

    def __init__(
        self,
        detail: str,
        *,
        code: str | None = None,
        field: str | None = None,
        item: int | None = None,
        status: int = 0,
        title: str = "",
        problem: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(detail)
        if code is not None:
            self.code = code
        self.field = field
        self.item = item
        self.detail = detail
        self.status = status
        self.title = title
        self.problem: dict[str, Any] = dict(problem or {})

    def __str__(self) -> str:
        where = "".join(
            [f" (field {self.field})" if self.field else "",
             f" (item {self.item})" if self.item is not None else ""]
        )
        return f"{self.code}{where}: {self.detail}"

    def __repr__(self) -> str:
        return (f"{type(self).__name__}(code={self.code!r}, field={self.field!r}, "
                f"item={self.item!r}, status={self.status!r}, detail={self.detail!r})")


# --- the contract's codes (docs/conventions.md) ---------------------------------------------
class MalformedRequest(VersorError):
    """`malformed_request`: not the wire format (unknown, missing or mistyped field, …)."""

    code = "malformed_request"


class NonFiniteInput(VersorError):
    """`non_finite_input`: NaN or ±Infinity where a finite number is required."""

    code = "non_finite_input"


class InvalidQuaternion(VersorError):
    """`invalid_quaternion`: a zero, subnormal-only or non-finite quaternion used as a rotation."""

    code = "invalid_quaternion"


class NotARotation(VersorError):
    """`not_a_rotation`: a matrix that is not a rotation within the tolerance (or det ≤ 0)."""

    code = "not_a_rotation"


class InvalidEulerSequence(VersorError):
    """`invalid_euler_sequence`: not one of the 24 sequences."""

    code = "invalid_euler_sequence"


class InvalidAxis(VersorError):
    """`invalid_axis`: a zero axis with a non-zero angle, a bad Davenport axis, …"""

    code = "invalid_axis"


class InvalidWeights(VersorError):
    """`invalid_weights`: a negative weight, or all weights zero."""

    code = "invalid_weights"


class ShapeMismatch(VersorError):
    """`shape_mismatch`: empty lists, lists of different lengths, an array of the wrong shape."""

    code = "shape_mismatch"


class BatchTooLarge(VersorError):
    """`batch_too_large`: more items, body or answer bytes than the server's limits (HTTP 413)."""

    code = "batch_too_large"


class Overflow(VersorError):
    """`overflow`: the exact result is not a finite f64."""

    code = "overflow"


class InvalidTimes(VersorError):
    """`invalid_times`: key times not strictly increasing, or a time step ≤ 0."""

    code = "invalid_times"


class OutOfRange(VersorError):
    """`out_of_range`: a query time outside the key times without `extrapolate`."""

    code = "out_of_range"


class Internal(VersorError):
    """`internal`: a fault of the service itself, never of the input (report it as a bug)."""

    code = "internal"


class Unauthenticated(VersorError):
    """`unauthenticated`: no bearer token, or one the server does not accept (HTTP 401)."""

    code = "unauthenticated"


# --- the service's own refusals and the transport's codes (docs/api.md "Errors") ------------
class Overloaded(VersorError):
    """`overloaded`: the server shed the call (503); the client retried it and gave up."""

    code = "overloaded"


class Timeout(VersorError):
    """`timeout`: the body did not arrive in time (408), or the request took too long (503)."""

    code = "timeout"


class NotFound(VersorError):
    """`not_found`: no such route (an operation this server does not have)."""

    code = "not_found"


class MethodNotAllowed(VersorError):
    """`method_not_allowed`."""

    code = "method_not_allowed"


class UnsupportedMediaType(VersorError):
    """`unsupported_media_type`: a body type the server does not read (415)."""

    code = "unsupported_media_type"


class UriTooLong(VersorError):
    """`uri_too_long`: path and query too long (414)."""

    code = "uri_too_long"


class TooManyHeaders(VersorError):
    """`too_many_headers`: more than 100 header lines (431)."""

    code = "too_many_headers"


class VersorConnectionError(VersorError):
    """No answer: the connection failed (after the retries), or it timed out (`status` 0)."""

    code = "connection"


#: Every error code this client knows → its exception class.
ERRORS: dict[str, type[VersorError]] = {
    cls.code: cls
    for cls in (
        MalformedRequest, NonFiniteInput, InvalidQuaternion, NotARotation, InvalidEulerSequence,
        InvalidAxis, InvalidWeights, ShapeMismatch, BatchTooLarge, Overflow, InvalidTimes,
        OutOfRange, Internal, Unauthenticated, Overloaded, Timeout, NotFound, MethodNotAllowed,
        UnsupportedMediaType, UriTooLong, TooManyHeaders,
    )
}


def from_problem(status: int, body: bytes, content_type: str) -> VersorError:
    """The exception for an error answer: its problem+json `code`, else a bare `VersorError`."""
    import json

    problem: dict[str, Any] = {}
    if "json" in content_type:
        try:
            parsed = json.loads(body)
        except ValueError:
            parsed = None
        if isinstance(parsed, dict):
            problem = parsed
    code = problem.get("code")
    if not isinstance(code, str):
        text = body.decode("utf-8", "replace")[:512]
        return VersorError(text or f"HTTP {status}", code=f"http_{status}", status=status)
    cls = ERRORS.get(code, VersorError)
    field = problem.get("field")
    item = problem.get("item")
    return cls(
        str(problem.get("detail", "")),
        code=code,
        field=field if isinstance(field, str) else None,
        item=item if isinstance(item, int) and not isinstance(item, bool) else None,
        status=status,
        title=str(problem.get("title", "")),
        problem=problem,
    )
