//! The gRPC door's guard, the twin of `http::guard`: one tower layer around the whole tonic
//! server (every service: versor, health, reflection). Per call it settles the request id (the client's when sane,
//! else a UUID v7) and sends it back as `x-request-id` metadata, reads the caller's
//! `traceparent`, checks the bearer token when authentication is on, counts the bytes each
//! way, turns tonic's `INTERNAL` for request bytes it cannot read into `malformed_request`
//! ([`UNREADABLE`]), and when the response body ends (or is dropped) reports the call to
//! [`crate::observe::finish`] with the gRPC code and the error code of `google.rpc.ErrorInfo`.

use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::task::{Context, Poll, ready};
use std::time::Instant;

use axum::http::{HeaderMap, HeaderValue, Request, Response};
use bytes::Bytes;
use http_body::{Frame, SizeHint};
use tonic::Code;
use tonic::body::Body;
use tonic::transport::server::TcpConnectInfo;
use tonic_types::StatusExt as _;
use tower::{Layer, Service};

use crate::auth::{Auth, UNAUTHENTICATED_DETAIL};
use crate::error::{Error, ErrorCode};
use crate::observe::{self, Door, InFlight, Record, TraceParent};

static X_REQUEST_ID: axum::http::HeaderName = axum::http::HeaderName::from_static("x-request-id");

/// The layer; see the module's documentation.
#[derive(Clone, Default)]
pub(crate) struct GuardLayer {
    auth: Auth,
}

impl GuardLayer {
    #[must_use]
    pub(crate) fn new(auth: Auth) -> Self {
        GuardLayer { auth }
    }
}

impl<S> Layer<S> for GuardLayer {
    type Service = Guard<S>;
    fn layer(&self, inner: S) -> Self::Service {
        Guard { inner, auth: self.auth.clone() }
    }
}

#[derive(Clone)]
pub(crate) struct Guard<S> {
    inner: S,
    auth: Auth,
}

/// What is known of a call before its answer: reported once, when the answer's body ends.
struct Pending {
    op: &'static str,
    path: String,
    start: Instant,
    request_id: HeaderValue,
    peer: Option<SocketAddr>,
    trace: Option<TraceParent>,
    bytes_in: Arc<AtomicU64>,
    bytes_out: u64,
    /// From the response headers (a trailers-only answer) or, later, its trailers.
    code: Option<(Code, &'static str)>,
    _in_flight: InFlight,
}

impl Pending {
    fn finish(self) {
        // No status at all: the client went away before the answer was complete.
        let (code, label) = self.code.unwrap_or((Code::Cancelled, "cancelled"));
        observe::finish(&Record {
            door: Door::Grpc,
            op: self.op,
            method: "POST",
            path: &self.path,
            status: u16::try_from(code as i32).unwrap_or(u16::MAX),
            code: label,
            duration: self.start.elapsed(),
            bytes_in: Some(self.bytes_in.load(Ordering::Relaxed)),
            bytes_out: Some(self.bytes_out),
            request_id: self.request_id.to_str().unwrap_or("-"),
            peer: self.peer,
            trace: self.trace.as_ref(),
        });
    }
}

/// The outcome of a gRPC status in headers or trailers: the code and the `code` label (`ok`,
/// the ErrorInfo reason, or the gRPC code's own name when there is no ErrorInfo).
fn outcome(headers: &HeaderMap) -> Option<(Code, &'static str)> {
    let raw = headers.get("grpc-status")?;
    let code = Code::from_bytes(raw.as_bytes());
    if code == Code::Ok {
        return Some((code, "ok"));
    }
    let reason = tonic::Status::from_header_map(headers)
        .and_then(|st| st.get_details_error_info())
        .map(|info| observe::code_label(&info.reason));
    Some((code, reason.unwrap_or_else(|| code_name(code))))
}

fn code_name(code: Code) -> &'static str {
    match code {
        Code::Ok => "ok",
        Code::Cancelled => "cancelled",
        Code::Unknown => "unknown",
        Code::InvalidArgument => "invalid_argument",
        Code::DeadlineExceeded => "deadline_exceeded",
        Code::NotFound => "not_found",
        Code::AlreadyExists => "already_exists",
        Code::PermissionDenied => "permission_denied",
        Code::ResourceExhausted => "resource_exhausted",
        Code::FailedPrecondition => "failed_precondition",
        Code::Aborted => "aborted",
        Code::OutOfRange => "out_of_range",
        Code::Unimplemented => "unimplemented",
        Code::Internal => "internal",
        Code::Unavailable => "unavailable",
        Code::DataLoss => "data_loss",
        Code::Unauthenticated => "unauthenticated",
    }
}

/// tonic's own answers to a request whose bytes it cannot read as the method's messages, by the
/// start of tonic's (or prost's) text, with what versor tells the client instead. tonic answers
/// each INTERNAL with no details; for versor they are the client's malformed request, and
/// INTERNAL is kept for versor's own faults (the error-rate alert of docs/operations.md counts
/// it). Left INTERNAL, as the gRPC compression spec requires: a frame flagged compressed without
/// a `grpc-encoding`.
///
/// Rewritten here, in the one layer around every service of the port, rather than in a codec of
/// versor's (tonic-prost-build's `codec_path`): a codec sees only prost's decode error, while
/// the frame errors (a body that ends inside a frame, a unary call with no message, a bad
/// compressed flag) come from tonic's framing before any codec runs, and Health and both
/// reflection services are tonic-health's and tonic-reflection's, generated with tonic's codec.
/// A codec would cover one cause on one service of four; this covers them all. The test
/// (tests/service/grpc.rs, every RPC of every service) fails if tonic or prost reword one.
const UNREADABLE: &[(&str, &str)] = &[
    ("failed to decode Protobuf message", "the request is not a valid protobuf message"),
    ("Unexpected EOF decoding stream", "the request ends inside a gRPC message frame"),
    ("Missing request message", "the request has no gRPC message"),
    (
        "protocol error: received message with invalid compression flag",
        "the request's gRPC frame has a compressed flag other than 0 or 1",
    ),
];

/// The `malformed_request` error that stands for `st` when `st` is tonic's INTERNAL for
/// unreadable request bytes ([`UNREADABLE`]); `None` for every other status. `ConvertStream`
/// asks it of each chunk, so its answer also names the chunk (`chunk_status`).
pub(crate) fn unreadable(st: &tonic::Status) -> Option<Error> {
    if st.code() != Code::Internal || st.get_details_error_info().is_some() {
        return None;
    }
    let (_, ours) = UNREADABLE.iter().find(|(theirs, _)| st.message().starts_with(theirs))?;
    Some(Error::new(ErrorCode::MalformedRequest, format!("{ours}: {}", st.message())))
}

/// Rewrites tonic's INTERNAL for unreadable request bytes ([`unreadable`]) in place as every
/// other bad request is answered: INVALID_ARGUMENT with ErrorInfo `malformed_request`, before
/// the call is counted.
fn refuse_undecodable(headers: &mut HeaderMap) {
    // Every answer passes here: only an INTERNAL one is parsed any further.
    if headers.get("grpc-status").is_none_or(|v| v.as_bytes() != b"13") {
        return;
    }
    let Some(err) = tonic::Status::from_header_map(headers).as_ref().and_then(unreadable) else {
        return;
    };
    for name in ["grpc-status", "grpc-message", "grpc-status-details-bin"] {
        headers.remove(name);
    }
    let _ = crate::grpc::status(err).add_header(headers);
}

/// Health checks answer without a token, so that probes need no secret.
fn exempt(path: &str) -> bool {
    path.starts_with("/grpc.health.v1.Health/")
}

impl<S> Service<Request<Body>> for Guard<S>
where
    S: Service<Request<Body>, Response = Response<Body>>,
{
    type Response = Response<GuardedBody>;
    type Error = S::Error;
    type Future = GuardFuture<S::Future>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: Request<Body>) -> Self::Future {
        let start = Instant::now();
        let path = req.uri().path().to_owned();
        let request_id = observe::request_id(req.headers().get(&X_REQUEST_ID));
        let peer = req.extensions().get::<TcpConnectInfo>().and_then(TcpConnectInfo::remote_addr);
        let trace = observe::trace_parent(req.headers());
        let bytes_in = Arc::new(AtomicU64::new(0));
        let pending = Pending {
            op: observe::grpc_op(&path),
            path,
            start,
            request_id,
            peer,
            trace,
            bytes_in: bytes_in.clone(),
            bytes_out: 0,
            code: None,
            _in_flight: InFlight::start(Door::Grpc),
        };
        if self.auth.enabled()
            && !exempt(&pending.path)
            && !self.auth.allows(req.headers().get("authorization").map(HeaderValue::as_bytes))
        {
            let refused =
                crate::grpc::status(Error::new(ErrorCode::Unauthenticated, UNAUTHENTICATED_DETAIL))
                    .into_http::<Body>();
            return GuardFuture { inner: None, refused: Some(refused), pending: Some(pending) };
        }
        let req = req.map(|body| Body::new(CountIn { inner: body, count: bytes_in }));
        GuardFuture { inner: Some(self.inner.call(req)), refused: None, pending: Some(pending) }
    }
}

pin_project_lite::pin_project! {
    pub struct GuardFuture<F> {
        #[pin]
        inner: Option<F>,
        refused: Option<Response<Body>>,
        pending: Option<Pending>,
    }
}

impl<F, E> Future for GuardFuture<F>
where
    F: Future<Output = Result<Response<Body>, E>>,
{
    type Output = Result<Response<GuardedBody>, E>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let this = self.project();
        let mut resp = match this.inner.as_pin_mut() {
            Some(inner) => ready!(inner.poll(cx))?,
            None => this.refused.take().expect("polled after completion"),
        };
        let mut pending = this.pending.take().expect("polled after completion");
        refuse_undecodable(resp.headers_mut());
        pending.code = outcome(resp.headers());
        resp.headers_mut().insert(X_REQUEST_ID.clone(), pending.request_id.clone());
        Poll::Ready(Ok(resp.map(|inner| GuardedBody { inner, pending: Some(Box::new(pending)) })))
    }
}

pin_project_lite::pin_project! {
    /// The response body, counted, reporting the call when it ends.
    pub struct GuardedBody {
        #[pin]
        inner: Body,
        pending: Option<Box<Pending>>,
    }

    impl PinnedDrop for GuardedBody {
        fn drop(this: Pin<&mut Self>) {
            if let Some(pending) = this.project().pending.take() {
                pending.finish();
            }
        }
    }
}

impl http_body::Body for GuardedBody {
    type Data = Bytes;
    type Error = tonic::Status;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Self::Data>, Self::Error>>> {
        let this = self.project();
        let mut frame = ready!(this.inner.poll_frame(cx));
        match &mut frame {
            Some(Ok(f)) => {
                if let (Some(data), Some(p)) = (f.data_ref(), this.pending.as_mut()) {
                    p.bytes_out += data.len() as u64;
                }
                if let Some(trailers) = f.trailers_mut() {
                    refuse_undecodable(trailers);
                }
                if let (Some(trailers), Some(p)) = (f.trailers_ref(), this.pending.as_mut())
                    && let Some(code) = outcome(trailers)
                {
                    p.code = Some(code);
                }
            }
            Some(Err(_)) | None => {
                if let Some(p) = this.pending.take() {
                    p.finish();
                }
            }
        }
        Poll::Ready(frame)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}

pin_project_lite::pin_project! {
    /// The request body, its data bytes counted.
    struct CountIn {
        #[pin]
        inner: Body,
        count: Arc<AtomicU64>,
    }
}

impl http_body::Body for CountIn {
    type Data = Bytes;
    type Error = tonic::Status;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<Frame<Self::Data>, Self::Error>>> {
        let this = self.project();
        let frame = ready!(this.inner.poll_frame(cx));
        if let Some(Ok(f)) = &frame
            && let Some(data) = f.data_ref()
        {
            this.count.fetch_add(data.len() as u64, Ordering::Relaxed);
        }
        Poll::Ready(frame)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> SizeHint {
        self.inner.size_hint()
    }
}
