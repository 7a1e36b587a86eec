//! Everything every request goes through before routing, in one tower layer with one future:
//! the request id, load shedding, the time limit and the per-request log span.
//!
//! One layer rather than a stack of tower wrappers (request id, trace, error handling, load
//! shedding, concurrency limit, timeout), each of which would move the nested futures again
//! and box and clone its service per request (the measurements are in docs/performance.md).
//! What it does:
//!
//! - `x-request-id`: kept when the client sends a sane one ([`crate::observe::sane_request_id`]),
//!   otherwise a fresh UUID v7; echoed on the response and recorded in the request's span.
//! - Limits hyper would otherwise answer with a bare status: a request target over
//!   [`MAX_URI_BYTES`] is 414 `uri_too_long`, more than [`MAX_HEADERS`] header lines 431
//!   `too_many_headers`, both problem+json.
//! - Authentication, when it is on ([`crate::auth`]): a request without an accepted bearer
//!   token is answered 401 `unauthenticated` before it reaches the routes.
//! - Operations (`/v1/…`) beyond `max_concurrency` at once are refused at once with 503
//!   `overloaded` and `Retry-After: 1`, instead of queueing without bound. The count is global:
//!   one counter for all routes.
//! - An operation still running after `request_timeout` is dropped and answered 503 `timeout`.
//!   As tower's `Timeout`, the request is polled before the clock is looked at, so an answer that
//!   is ready is never thrown away.
//! - Logging: a DEBUG span per request (method, path, request id) with DEBUG events when it
//!   starts and finishes, and an ERROR event for every 5xx answer, as tower-http's `TraceLayer`
//!   logged them. When DEBUG is off no span is built. Every answer is reported to
//!   [`crate::observe::finish`]: the metrics and the INFO access log line.

use std::convert::Infallible;
use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::task::{Context, Poll, ready};
use std::time::Duration;

use axum::body::{Body, HttpBody};
use axum::http::{HeaderName, HeaderValue, Request, Response, StatusCode, header};
use axum::response::IntoResponse;
use http_body_util::BodyExt as _;
use prost::bytes::Buf as _;
use tokio::time::{Instant, Sleep};
use tower::{Layer, Service};
use tracing::Span;

use super::problem::Problem;
use crate::auth::{Auth, UNAUTHENTICATED_DETAIL};
use crate::observe::{self, Door, InFlight, TraceParent};

pub(crate) static X_REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

struct Shared {
    in_flight: AtomicUsize,
    max_concurrency: usize,
    timeout: Duration,
    auth: Auth,
}

/// The layer; clones share one in-flight count and one id counter.
#[derive(Clone)]
pub(crate) struct GuardLayer {
    shared: Arc<Shared>,
}

impl GuardLayer {
    pub(crate) fn new(max_concurrency: usize, timeout: Duration) -> Self {
        GuardLayer {
            shared: Arc::new(Shared {
                in_flight: AtomicUsize::new(0),
                max_concurrency,
                timeout,
                auth: Auth::default(),
            }),
        }
    }

    /// With bearer-token authentication ([`crate::auth`]); off unless called.
    #[must_use]
    pub(crate) fn with_auth(self, auth: Auth) -> Self {
        let Shared { max_concurrency, timeout, .. } = *self.shared;
        GuardLayer {
            shared: Arc::new(Shared {
                in_flight: AtomicUsize::new(0),
                max_concurrency,
                timeout,
                auth,
            }),
        }
    }
}

impl<S> Layer<S> for GuardLayer {
    type Service = Guard<S>;
    fn layer(&self, inner: S) -> Self::Service {
        Guard { inner, shared: self.shared.clone() }
    }
}

#[derive(Clone)]
pub struct Guard<S> {
    inner: S,
    shared: Arc<Shared>,
}

/// One request's place in the in-flight count, given back when its future ends or is dropped
/// (a client that goes away frees its slot).
struct Slot(Arc<Shared>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.in_flight.fetch_sub(1, Ordering::Release);
    }
}

/// Only the operations are limited; health, readiness and the API documents always answer,
/// as they did when the limits were layered on the operation routes alone.
fn limited(path: &str) -> bool {
    path.starts_with("/v1/")
}

/// Whether a request may pass authentication: health and readiness always (probes carry no
/// secret), `/metrics` when it is public, a CORS preflight (a browser never sends credentials
/// with one; the real request that follows is checked), else with an accepted token.
fn authorized<B>(auth: &Auth, req: &Request<B>) -> bool {
    if !auth.enabled() {
        return true;
    }
    let path = req.uri().path();
    if path == "/healthz" || path == "/readyz" || (path == "/metrics" && auth.metrics_public) {
        return true;
    }
    if req.method() == axum::http::Method::OPTIONS
        && req.headers().contains_key(axum::http::header::ORIGIN)
        && req.headers().contains_key(axum::http::header::ACCESS_CONTROL_REQUEST_METHOD)
    {
        return true;
    }
    auth.allows(req.headers().get(axum::http::header::AUTHORIZATION).map(HeaderValue::as_bytes))
}

fn unauthenticated() -> Response<Body> {
    let mut resp = Problem::new(
        StatusCode::UNAUTHORIZED,
        "unauthenticated",
        "Authentication required",
        UNAUTHENTICATED_DETAIL,
    )
    .into_response();
    resp.headers_mut()
        .insert(axum::http::header::WWW_AUTHENTICATE, HeaderValue::from_static("Bearer"));
    resp
}

/// What the access log and the metrics need of a request, taken before it is handed on.
struct Seen {
    method: axum::http::Method,
    path: std::borrow::Cow<'static, str>,
    op: &'static str,
    bytes_in: Option<u64>,
    peer: Option<std::net::SocketAddr>,
    trace: Option<TraceParent>,
    _in_flight: InFlight,
}

impl Seen {
    fn of<B>(req: &Request<B>) -> Seen {
        let path = req.uri().path();
        let (op, known) = observe::http_route(path);
        Seen {
            method: req.method().clone(),
            op,
            path: known.map_or_else(|| path.to_owned().into(), Into::into),
            bytes_in: req
                .headers()
                .get(axum::http::header::CONTENT_LENGTH)
                .and_then(|v| v.to_str().ok())
                .and_then(|v| v.parse().ok()),
            peer: req
                .extensions()
                .get::<axum::extract::ConnectInfo<std::net::SocketAddr>>()
                .map(|c| c.0),
            trace: observe::trace_parent(req.headers()),
            _in_flight: InFlight::start(Door::Http),
        }
    }

    fn finish(&self, resp: &Response<Body>, id: &HeaderValue, start: Instant) {
        let status = resp.status();
        let code = match resp.extensions().get::<observe::ErrorTag>() {
            Some(tag) => tag.0,
            None if status.is_client_error() || status.is_server_error() => "other",
            None => "ok",
        };
        observe::finish(&observe::Record {
            door: Door::Http,
            op: self.op,
            method: self.method.as_str(),
            path: &self.path,
            status: status.as_u16(),
            code,
            duration: start.elapsed(),
            bytes_in: self.bytes_in,
            bytes_out: axum::body::HttpBody::size_hint(resp.body()).exact(),
            request_id: id.to_str().unwrap_or("-"),
            peer: self.peer,
            trace: self.trace.as_ref(),
        });
    }
}

impl<S, B> Service<Request<B>> for Guard<S>
where
    S: Service<Request<B>, Response = Response<Body>, Error = Infallible>,
    B: HttpBody + Send + 'static,
    B::Data: Send,
{
    type Response = Response<Body>;
    type Error = Infallible;
    type Future = GuardFuture<S::Future>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: Request<B>) -> Self::Future {
        let id = observe::request_id(req.headers().get(&X_REQUEST_ID));
        let seen = Seen::of(&req);
        let span = tracing::debug_span!(
            "http",
            method = %req.method(),
            path = %req.uri().path(),
            request_id = %id.to_str().unwrap_or("-"),
        );
        if !span.is_disabled() {
            tracing::debug!(parent: &span, "started processing request");
        }
        let start = Instant::now();
        // A draining instance's 503 is what load balancers are meant to see, not a failure.
        let quiet = req.uri().path() == "/readyz";
        if let Some(refused) = over_limits(&req) {
            let shed = Box::pin(refuse_unread(req, refused));
            return GuardFuture::refused(Refusal::AfterBody(shed), quiet, start, id, seen, span);
        }
        if !authorized(&self.shared.auth, &req) {
            let answer = Refusal::Now(unauthenticated());
            return GuardFuture::refused(answer, quiet, start, id, seen, span);
        }
        let (slot, deadline) = if limited(req.uri().path()) {
            let before = self.shared.in_flight.fetch_add(1, Ordering::Acquire);
            let slot = Slot(self.shared.clone());
            if before >= self.shared.max_concurrency {
                // Refused: the slot is given back as the future is built, and the inner service
                // never sees the request.
                drop(slot);
                let shed = Box::pin(refuse_unread(req, overloaded()));
                return GuardFuture::refused(
                    Refusal::AfterBody(shed),
                    quiet,
                    start,
                    id,
                    seen,
                    span,
                );
            }
            (Some(slot), start.checked_add(self.shared.timeout))
        } else {
            (None, None)
        };
        let inner = {
            let _entered = span.enter();
            self.inner.call(req)
        };
        GuardFuture {
            inner: Some(inner),
            early: None,
            shed: None,
            quiet,
            sleep: None,
            deadline,
            start,
            slot,
            id: Some(id),
            seen: Some(seen),
            span,
        }
    }
}

pin_project_lite::pin_project! {
    pub struct GuardFuture<F> {
        // None: shed before it reached the inner service.
        #[pin]
        inner: Option<F>,
        // The answer when the request was refused before routing (authentication).
        early: Option<Response<Body>>,
        // The answer to a shed request, given once its body is read (see `refuse_unread`).
        shed: Option<Pin<Box<dyn Future<Output = Response<Body>> + Send>>>,
        // Its 5xx is not logged as an error (`/readyz` while draining).
        quiet: bool,
        // Made the first time the request has to wait: most small requests are answered in
        // their first poll and never touch the timer.
        #[pin]
        sleep: Option<Sleep>,
        deadline: Option<Instant>,
        start: Instant,
        slot: Option<Slot>,
        id: Option<HeaderValue>,
        seen: Option<Seen>,
        span: Span,
    }
}

/// Why a request never reaches the inner service: answered at once, or answered once its body
/// has been read (`refuse_unread`).
enum Refusal {
    Now(Response<Body>),
    AfterBody(Pin<Box<dyn Future<Output = Response<Body>> + Send>>),
}

impl<F> GuardFuture<F> {
    /// The future of a request refused before the inner service: no slot, no deadline.
    fn refused(
        refusal: Refusal,
        quiet: bool,
        start: Instant,
        id: HeaderValue,
        seen: Seen,
        span: Span,
    ) -> Self {
        let (early, shed) = match refusal {
            Refusal::Now(answer) => (Some(answer), None),
            Refusal::AfterBody(shed) => (None, Some(shed)),
        };
        GuardFuture {
            inner: None,
            early,
            shed,
            quiet,
            sleep: None,
            deadline: None,
            start,
            slot: None,
            id: Some(id),
            seen: Some(seen),
            span,
        }
    }
}

impl<F> Future for GuardFuture<F>
where
    F: Future<Output = Result<Response<Body>, Infallible>>,
{
    type Output = Result<Response<Body>, Infallible>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        let mut this = self.project();
        let mut resp = match this.inner.as_mut().as_pin_mut() {
            None => match this.shed.as_mut() {
                Some(shed) => ready!(shed.as_mut().poll(cx)),
                None => this.early.take().unwrap_or_else(overloaded),
            },
            Some(inner) => {
                let polled = {
                    let _entered = this.span.enter();
                    inner.poll(cx)
                };
                match polled {
                    Poll::Ready(Ok(resp)) => resp,
                    Poll::Pending => {
                        let Some(deadline) = *this.deadline else {
                            return Poll::Pending;
                        };
                        if this.sleep.is_none() {
                            this.sleep.set(Some(tokio::time::sleep_until(deadline)));
                        }
                        let sleep = this.sleep.as_mut().as_pin_mut().expect("set above");
                        ready!(sleep.poll(cx));
                        // Cancel the work now, not when the whole future is dropped.
                        this.inner.set(None);
                        timed_out()
                    }
                }
            }
        };
        *this.slot = None;
        if let Some(id) = this.id.take() {
            if let Some(seen) = this.seen.take() {
                seen.finish(&resp, &id, *this.start);
            }
            resp.headers_mut().insert(X_REQUEST_ID.clone(), id);
        }
        let status = resp.status();
        if status.is_server_error() && *this.quiet {
            tracing::info!(parent: &*this.span, status = status.as_u16(), "not ready");
        } else if status.is_server_error() {
            let latency = this.start.elapsed();
            tracing::error!(
                parent: &*this.span,
                classification = %format_args!("Status code: {status}"),
                latency = %format_args!("{} ms", latency.as_millis()),
                "response failed"
            );
        } else if !this.span.is_disabled() {
            let latency = this.start.elapsed();
            tracing::debug!(
                parent: &*this.span,
                latency = %format_args!("{} ms", latency.as_millis()),
                status = status.as_u16(),
                "finished processing request"
            );
        }
        Poll::Ready(Ok(resp))
    }
}

/// The most header lines a request may have (docs/operations.md): one more is 431
/// `too_many_headers`, problem+json. hyper's own count ([`HYPER_MAX_HEADERS`]) is set a little
/// higher, so that versor, not hyper, answers a request just over this one.
pub(crate) const MAX_HEADERS: usize = 100;

/// hyper's HTTP/1 header-line limit: above it hyper answers a bare 431 (no body) before any
/// versor code runs. Any value set here makes hyper allocate its header index per request
/// instead of using its inline 100 (a few KiB, well under a microsecond).
pub(crate) const HYPER_MAX_HEADERS: usize = MAX_HEADERS + 28;

/// The longest request target (path and query) a request may have, in bytes
/// (docs/operations.md): longer is 414 `uri_too_long`, problem+json. hyper's own limit, a fixed
/// 65,534 bytes, answers a bare 414 before versor sees the request.
pub(crate) const MAX_URI_BYTES: usize = 8 * 1024;

/// The refusal of a request over [`MAX_URI_BYTES`] or [`MAX_HEADERS`], where it is.
fn over_limits<B>(req: &Request<B>) -> Option<Response<Body>> {
    let uri = req.uri().path_and_query().map_or(0, |pq| pq.as_str().len());
    if uri > MAX_URI_BYTES {
        let detail = format!(
            "the request target (path and query) is {uri} bytes; the server's limit is \
             {MAX_URI_BYTES}"
        );
        let p = Problem::new(StatusCode::URI_TOO_LONG, "uri_too_long", "URI too long", detail);
        return Some(p.into_response());
    }
    let headers = req.headers().len();
    if headers > MAX_HEADERS {
        let detail =
            format!("the request has {headers} header lines; the server's limit is {MAX_HEADERS}");
        let p = Problem::new(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            "too_many_headers",
            "Too many header fields",
            detail,
        );
        return Some(p.into_response());
    }
    None
}

fn overloaded() -> Response<Body> {
    let mut p = Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "overloaded",
        "The server is busy",
        "too many requests in flight; retry shortly",
    );
    p.retry_after = Some(1);
    p.into_response()
}

fn timed_out() -> Response<Body> {
    let mut p = Problem::new(
        StatusCode::SERVICE_UNAVAILABLE,
        "timeout",
        "The request took too long",
        "the request exceeded the server's time limit",
    );
    p.retry_after = Some(crate::serving::compute::RETRY_AFTER_SECS);
    p.into_response()
}

/// 408 `timeout`: the request body did not arrive within the body timeout. The client was
/// slow, not the server, so it is a 4xx; the connection is closed with it (what is left of the
/// body cannot be told from a next request).
pub(crate) fn body_timed_out() -> Response<Body> {
    let mut resp = Problem::new(
        StatusCode::REQUEST_TIMEOUT,
        "timeout",
        "The request body took too long",
        "the request body did not arrive within the server's body timeout",
    )
    .into_response();
    resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    resp
}

/// The most bytes of a refused request's body that are read and thrown away before the
/// refusal is sent (1 MiB), and the most time spent on it (2 s).
pub(crate) const DRAIN_BYTES: u64 = 1 << 20;
pub(crate) const DRAIN_TIME: Duration = Duration::from_secs(2);

/// Answers `resp` to a request whose body was not read. Closing a socket that still has unread
/// bytes makes the kernel send a reset, which can destroy the answer before the client reads
/// it; so a body of up to [`DRAIN_BYTES`] is read and discarded first and the connection kept.
/// A longer body, one that does not arrive in [`DRAIN_TIME`], or one the client is waiting to
/// be invited to send (`Expect: 100-continue`: reading it would invite it) is not read: the
/// answer then says `Connection: close`, and the client learns the status without sending more.
pub(crate) async fn refuse_unread<B>(req: Request<B>, resp: Response<Body>) -> Response<Body>
where
    B: HttpBody + Send,
    B::Data: Send,
{
    refuse_unread_up_to(req, resp, DRAIN_BYTES).await
}

/// [`refuse_unread`], reading and discarding up to `max` bytes of the body (a body refused for
/// being over the limit is drained up to the limit and [`DRAIN_BYTES`] more, so one just over
/// it does not end in a reset either).
pub(crate) async fn refuse_unread_up_to<B>(
    req: Request<B>,
    mut resp: Response<Body>,
    max: u64,
) -> Response<Body>
where
    B: HttpBody + Send,
    B::Data: Send,
{
    let declared = req
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    let expects = req.headers().contains_key(header::EXPECT);
    let drained = !expects
        && declared.is_none_or(|len| len <= max)
        && tokio::time::timeout(DRAIN_TIME, drain(req.into_body(), max)).await.unwrap_or(false);
    if !drained {
        resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    }
    resp
}

/// Reads `body` to its end and throws it away; false past `max` bytes or on an error.
async fn drain<B: HttpBody>(body: B, max: u64) -> bool {
    let mut body = std::pin::pin!(body);
    let mut seen = 0u64;
    while let Some(frame) = body.as_mut().frame().await {
        let Ok(frame) = frame else { return false };
        if let Some(data) = frame.data_ref() {
            seen += data.remaining() as u64;
            if seen > max {
                return false;
            }
        }
    }
    true
}
