//! The HTTP JSON front door: `POST /v1/{op}` for every operation of [`crate::ops`], plus health,
//! readiness, the OpenAPI document and its Swagger UI. Handlers are thin: read the body, parse
//! it with the core's parser, call the core's function, write JSON. No math, no checks.

pub(crate) mod binary;
pub(crate) mod dispatch;
pub(crate) mod guard;
pub mod npy;
pub mod openapi;
pub mod playground;
pub(crate) mod problem;

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use axum::Router;
use axum::body::HttpBody as _;
use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use http_body_util::BodyExt as _;
use tower::Layer as _;
use tower_http::CompressionLevel;
use tower_http::compression::CompressionLayer;
use tower_http::compression::predicate::SizeAbove;

use crate::error::{Error, ErrorCode, Result};
use crate::ops::{self, EachOp, Limits, Operation, Output};
use crate::serving::compute;
use crate::serving::listen::{ConnConfig, ConnState, Endpoint, Registry, Tracked};
use binary::Kind;
pub use dispatch::Dispatch;
use problem::Problem;

/// Whether the answers that grow with the request (batches, `random`) are compressed for a
/// client that accepts it. Off by default: on a fast link, gzip of float data costs more
/// time than the bytes it saves (docs/batch.md has the figures).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum BatchCompression {
    /// Never compressed: the right choice on loopback, a LAN or a data centre.
    #[default]
    Off,
    /// gzip, zstd or brotli, as the client prefers, each at its fastest level: for slow links.
    Fastest,
    /// The same at their default levels: the fewest bytes, at several times the time.
    Default,
    /// zstd at its fastest level, for clients that offer it; the others get identity.
    Zstd,
    /// brotli at its fastest level, for clients that offer it; the others get identity.
    Br,
}

/// Settings of the HTTP server; every one is a documented, configurable limit.
#[derive(Debug, Clone)]
pub struct HttpConfig {
    /// Largest accepted request body, in bytes (default 64 MiB). Larger → 413 `batch_too_large`.
    pub max_body_bytes: usize,
    /// Time one request may take before it is answered 503 `timeout` (default 30 s).
    pub request_timeout: Duration,
    /// Requests served at once; beyond this, load is shed with 503 `overloaded` and
    /// `Retry-After` instead of queueing without bound (default 512).
    pub max_concurrency: usize,
    /// The core's limits (items per request, bytes per answer).
    pub limits: Limits,
    /// Bearer-token authentication (off by default; see [`crate::auth`]).
    pub auth: crate::auth::Auth,
    /// Origins a browser page may call the API from (CORS); empty: none (the default).
    pub cors_allow_origins: Vec<String>,
    /// Time the whole request body may take to arrive (default 10 s, `--body-timeout-secs`).
    /// A body that stalls is answered 408 `timeout` and the connection closed, rather than
    /// holding a slot until the request timeout.
    pub body_timeout: Duration,
    /// The compute pool and memory budget every operation is admitted through, shared with
    /// the gRPC door by `versor serve`.
    pub compute: compute::Compute,
    /// Compression of batch answers (default off).
    pub batch_compression: BatchCompression,
}

impl Default for HttpConfig {
    fn default() -> Self {
        HttpConfig {
            max_body_bytes: 64 * 1024 * 1024,
            request_timeout: Duration::from_secs(30),
            max_concurrency: 512,
            limits: Limits::default(),
            auth: crate::auth::Auth::default(),
            cors_allow_origins: Vec::new(),
            body_timeout: Duration::from_secs(10),
            compute: compute::Compute::default(),
            batch_compression: BatchCompression::Off,
        }
    }
}

/// What every handler can see.
#[derive(Clone)]
pub struct AppState {
    config: Arc<HttpConfig>,
    /// Set when shutdown begins, so `/readyz` tells load balancers to stop sending traffic
    /// while the requests in flight finish.
    draining: Arc<AtomicBool>,
}

impl AppState {
    #[must_use]
    pub fn new(config: HttpConfig, draining: Arc<AtomicBool>) -> Self {
        AppState { config: Arc::new(config), draining }
    }
}

/// `POST /v1/{op}` for operation `O`: read the body, parse it with the core's parser, run the
/// operation where [`compute`] says, write the answer. Batch operations also take and give the
/// binary bodies of [`binary`]; the answer's type follows `Accept`, else the request's.
async fn handle<O: Operation>(State(state): State<AppState>, request: Request) -> Response {
    let batch = O::INFO.is_batch();
    let kind = match content_kind(&request) {
        Some(Kind::Json) => Kind::Json,
        Some(kind) if batch => kind,
        _ => return guard::refuse_unread(request, unsupported_media_type(batch)).await,
    };
    let answer_kind = if batch {
        let accept = request.headers().get(header::ACCEPT).and_then(|v| v.to_str().ok());
        Kind::answer(accept, kind)
    } else {
        Kind::Json
    };
    let query = request.uri().query().map(str::to_owned);
    let limit = state.config.max_body_bytes;
    let declared = declared_length(&request);
    // Before the body is polled: hyper sends `100 Continue` only when it is, so a client that
    // asked first learns the answer without sending the body (`refuse_unread` reads none then).
    if let Some(len) = declared.filter(|len| *len > limit) {
        let e = Error::new(
            ErrorCode::BatchTooLarge,
            format!("the request body of {len} bytes exceeds the limit of {limit} bytes"),
        );
        let drain = (limit as u64).saturating_add(guard::DRAIN_BYTES);
        return guard::refuse_unread_up_to(request, Problem::from(e).into_response(), drain).await;
    }
    let compute = &state.config.compute;
    let ticket = match compute.admit(declared.unwrap_or(0)) {
        Ok(t) => t,
        Err(e) => {
            return guard::refuse_unread(request, Problem::from(e).into_response()).await;
        }
    };
    // A lone `.npy` or raw body is decoded as it arrives, into the vector the operation takes.
    let sink = match kind {
        Kind::Npy | Kind::Raw => binary::lone_array(&O::INFO).map(|field| {
            if kind == Kind::Npy {
                npy::Sink::npy(field, declared)
            } else {
                npy::Sink::raw(field, declared)
            }
        }),
        Kind::Json | Kind::Npz => None,
    };
    let read = async {
        match sink {
            Some(sink) => read_array(request.into_body(), limit, sink).await.map(Received::Array),
            None => read_body(request.into_body(), limit).await.map(Received::Bytes),
        }
    };
    // A small body is complete with its headers: read at once, it needs no timer.
    let mut read = std::pin::pin!(read);
    let first = std::future::poll_fn(|cx| std::task::Poll::Ready(read.as_mut().poll(cx))).await;
    let read = match first {
        std::task::Poll::Ready(r) => Ok(r),
        std::task::Poll::Pending => tokio::time::timeout(state.config.body_timeout, read).await,
    };
    let body = match read {
        Ok(Ok(b)) => b,
        Ok(Err(p)) => return closing(p.into_response()),
        Err(_) => return closing(guard::body_timed_out()),
    };
    let mut ticket = ticket;
    // A chunked body declared nothing: it is charged now that its size is known.
    if let Err(e) = ticket.grow(body.len().saturating_sub(declared.unwrap_or(0))) {
        return Problem::from(e).into_response();
    }
    let limits = state.config.limits;
    let size = body.len();
    let work =
        move |ticket: &mut compute::Ticket| -> Result<(Vec<Bytes>, Vec<&'static str>, usize)> {
            let (req, options): (O::Request, binary::Options) = match body {
                Received::Bytes(body) if kind == Kind::Json => {
                    let req = ops::parse_json(&body)?;
                    // Only a binary answer needs the options (its shape may depend on `to`).
                    let options = if answer_kind == Kind::Json {
                        Vec::new()
                    } else {
                        binary::json_options(&body)
                    };
                    (req, options)
                }
                Received::Bytes(body) => {
                    let options = binary::query_options(query.as_deref())?;
                    (binary::request(&O::INFO, kind, &options, &body)?, options)
                }
                Received::Array(sink) => {
                    let options = binary::query_options(query.as_deref())?;
                    let field = sink.name().to_owned();
                    let given = vec![(field, sink.finish()?)];
                    (binary::request_of(&O::INFO, kind, &options, given)?, options)
                }
            };
            let mut call = ops::Call::charged(&limits, ticket);
            let resp = O::run(req, &mut call)?;
            let items = call.items();
            if answer_kind == Kind::Json {
                return Ok((vec![Bytes::from(ops::to_json(&resp)?)], Vec::new(), items));
            }
            let a = binary::answer(&O::INFO, answer_kind, &options, &resp)?;
            Ok((a.body, a.omitted, items))
        };
    match compute.run(ticket, &O::INFO, size, work).await {
        Ok(((bytes, omitted, items), ticket)) => {
            if items > 0 {
                crate::observe::batch_items(crate::observe::Door::Http, O::INFO.name, items);
            }
            let mut resp = held_response(bytes, answer_kind.media(), Some(ticket));
            if !omitted.is_empty()
                && let Ok(v) = HeaderValue::from_str(&omitted.join(", "))
            {
                resp.headers_mut().insert("versor-omitted-arrays", v);
            }
            resp
        }
        Err(e) => Problem::from(e).into_response(),
    }
}

/// The `Content-Length` of a request, when it sends a valid one.
fn declared_length(request: &Request) -> Option<usize> {
    request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse().ok())
}

/// An answer given before the request body was read to its end: the connection cannot be
/// reused (the rest of the body would be read as the next request), so say so.
fn closing(mut resp: Response) -> Response {
    resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    resp
}

/// An answer whose bytes stay charged to the memory budget (the call's [`compute::Ticket`])
/// until the body has been sent or dropped.
fn held_response(
    mut pieces: Vec<Bytes>,
    media: &'static str,
    ticket: Option<compute::Ticket>,
) -> Response {
    let body = match (ticket, pieces.len()) {
        (None, 0 | 1) => Body::from(pieces.pop().unwrap_or_default()),
        (ticket, _) => {
            let left = pieces.iter().map(|b| b.len() as u64).sum();
            pieces.reverse();
            Body::new(HeldBody { pieces, left, _ticket: ticket })
        }
    };
    let mut resp = Response::new(body);
    resp.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(media));
    resp
}

/// The pieces of an answer (last first) and the ticket that charges them. Its own type rather
/// than `Full::map_frame`: a mapped body cannot say its length, so hyper sent every such answer
/// chunked (and the access log had no `bytes_out` for it).
struct HeldBody {
    pieces: Vec<Bytes>,
    left: u64,
    _ticket: Option<compute::Ticket>,
}

impl http_body::Body for HeldBody {
    type Data = Bytes;
    type Error = std::convert::Infallible;

    fn poll_frame(
        mut self: std::pin::Pin<&mut Self>,
        _cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Option<std::result::Result<http_body::Frame<Bytes>, Self::Error>>> {
        let piece = self.pieces.pop();
        self.left -= piece.as_ref().map_or(0, |b| b.len() as u64);
        std::task::Poll::Ready(piece.map(|b| Ok(http_body::Frame::data(b))))
    }

    fn is_end_stream(&self) -> bool {
        self.pieces.is_empty()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        http_body::SizeHint::with_exact(self.left)
    }
}

fn unsupported_media_type(batch: bool) -> Response {
    let detail = if batch {
        "send Content-Type: application/json, application/x-npy, application/x-npz or \
         application/octet-stream"
    } else {
        "send Content-Type: application/json"
    };
    Problem::new(
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
        "The request body must be JSON, or for a batch operation NumPy or raw f64",
        detail,
    )
    .into_response()
}

/// The body's type: JSON, or one of the binary kinds; anything else is 415, so a form post is
/// not mistaken for a request.
fn content_kind(request: &Request) -> Option<Kind> {
    request
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(Kind::of_media)
}

/// A request body as read: its bytes, or the array a [`npy::Sink`] decoded as it came.
enum Received {
    Bytes(Bytes),
    Array(npy::Sink),
}

impl Received {
    fn len(&self) -> usize {
        match self {
            Received::Bytes(b) => b.len(),
            Received::Array(sink) => sink.received(),
        }
    }
}

fn unreadable_body(e: impl std::fmt::Display) -> Problem {
    Problem::from(Error::new(
        ErrorCode::MalformedRequest,
        format!("the request body could not be read: {e}"),
    ))
}

fn body_too_large(limit: usize) -> Problem {
    Problem::from(Error::new(
        ErrorCode::BatchTooLarge,
        format!("the request body exceeds the limit of {limit} bytes"),
    ))
}

/// A lone `.npy` or raw body, into `sink` as it arrives; past `limit` bytes, 413
/// `batch_too_large`, as [`read_body`].
async fn read_array(
    mut body: Body,
    limit: usize,
    mut sink: npy::Sink,
) -> std::result::Result<npy::Sink, Problem> {
    while let Some(frame) = body.frame().await {
        let Ok(data) = frame.map_err(unreadable_body)?.into_data() else { continue };
        if sink.received() + data.len() > limit {
            return Err(body_too_large(limit));
        }
        sink.push(&data);
    }
    Ok(sink)
}

/// The whole request body; past `limit` bytes, 413 `batch_too_large`. A body that arrives in
/// one piece, as a small request's does, is passed on as it came: `axum::body::to_bytes` would
/// queue the frame and copy it out again, a measurable share of a small request.
async fn read_body(mut body: Body, limit: usize) -> std::result::Result<Bytes, Problem> {
    let mut first: Option<Bytes> = None;
    let mut more = Vec::new();
    while let Some(frame) = body.frame().await {
        let Ok(data) = frame.map_err(unreadable_body)?.into_data() else { continue };
        if first.as_ref().map_or(0, Bytes::len) + more.len() + data.len() > limit {
            return Err(body_too_large(limit));
        }
        if first.is_none() && more.is_empty() {
            first = Some(data);
        } else {
            if let Some(f) = first.take() {
                // What is still to come (hyper knows it from Content-Length), so that a long
                // body is gathered without reallocating as it grows.
                let rest = usize::try_from(body.size_hint().lower()).unwrap_or(usize::MAX);
                more.reserve((f.len() + data.len()).saturating_add(rest).min(limit));
                more.extend_from_slice(&f);
            }
            more.extend_from_slice(&data);
        }
    }
    Ok(first.unwrap_or_else(|| Bytes::from(more)))
}

/// One route per operation of the table; only the operations whose answers grow with the
/// request pay for the compression layer, which costs a measurable share of a small request's
/// time even when it compresses nothing. The operations without a layer of their own are also
/// given as [`dispatch::Direct`] handlers, for [`Dispatch`] to call without the router.
fn op_routes(
    policy: BatchCompression,
) -> (Router<AppState>, Vec<(&'static str, dispatch::Direct)>) {
    struct Routes(
        Option<Router<AppState>>,
        BatchCompression,
        Vec<(&'static str, dispatch::Direct)>,
    );
    impl EachOp for Routes {
        fn visit<O: Operation>(&mut self) {
            let route = post(handle::<O>);
            let route =
                match (O::INFO.output, self.1) {
                    (Output::Fixed, _) | (Output::Items, BatchCompression::Off) => {
                        self.2.push((O::INFO.http_path, direct::<O>));
                        route
                    }
                    (Output::Items, BatchCompression::Fastest) => {
                        route.layer(compression_at(CompressionLevel::Fastest))
                    }
                    (Output::Items, BatchCompression::Default) => route.layer(compression()),
                    (Output::Items, BatchCompression::Zstd) => route
                        .layer(only(CompressionLayer::new().no_br(), CompressionLevel::Fastest)),
                    (Output::Items, BatchCompression::Br) => route
                        .layer(only(CompressionLayer::new().no_zstd(), CompressionLevel::Fastest)),
                };
            self.0 = self.0.take().map(|r| r.route(O::INFO.http_path, route));
        }
    }
    let mut routes = Routes(Some(Router::new()), policy, Vec::new());
    ops::each_op(&mut routes);
    (routes.0.unwrap_or_default(), routes.2)
}

/// [`handle`] for operation `O`, as a [`dispatch::Direct`] handler.
fn direct<O: Operation>(state: AppState, request: Request) -> dispatch::DirectFuture {
    Box::pin(async move { Ok(handle::<O>(State(state), request).await) })
}

/// The whole HTTP application, ready for `axum::serve` or `tower::ServiceExt::oneshot`: the
/// routes behind the one guard layer (request id, load shedding, time limit, logging; see
/// [`guard`]), and CORS, when configured, outside it all: a browser's preflight carries no
/// token, so it is answered before the guard asks for one, and the guard's own refusals (401,
/// 503) carry the CORS headers a page needs to read them.
pub fn app(
    state: AppState,
) -> tower::util::Either<tower_http::cors::Cors<guard::Guard<Dispatch>>, guard::Guard<Dispatch>> {
    let guard = guard::GuardLayer::new(state.config.max_concurrency, state.config.request_timeout)
        .with_auth(state.config.auth.clone());
    let cors = crate::cors::layer(&state.config.cors_allow_origins);
    let (ops, direct) = op_routes(state.config.batch_compression);
    let router = Router::new()
        .merge(ops.method_not_allowed_fallback(method_not_allowed))
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .merge(openapi::routes().layer(compression()))
        .merge(playground::routes().layer(compression()))
        .fallback(not_found)
        .with_state(state.clone());
    // Around the router rather than `Router::layer`, which would wrap, box and clone every
    // route separately.
    let guarded = guard.layer(Dispatch::new(direct, state, router));
    match cors {
        Some(cors) => tower::util::Either::Left(cors.layer(guarded)),
        None => tower::util::Either::Right(guarded),
    }
}

/// gzip, zstd or brotli (the one the client accepts, by its preference) for responses over
/// 1 KiB.
fn compression() -> CompressionLayer<SizeAbove> {
    compression_at(CompressionLevel::Default)
}

fn compression_at(level: CompressionLevel) -> CompressionLayer<SizeAbove> {
    CompressionLayer::new().quality(level).compress_when(SizeAbove::new(1024))
}

/// `layer` without gzip and deflate (what every default client offers), at `level`.
fn only(layer: CompressionLayer, level: CompressionLevel) -> CompressionLayer<SizeAbove> {
    layer.no_gzip().no_deflate().quality(level).compress_when(SizeAbove::new(1024))
}

async fn not_found(request: Request) -> Problem {
    Problem::new(
        StatusCode::NOT_FOUND,
        "not_found",
        "No such route",
        format!("{} is not a versor route; operations are POST /v1/{{op}}", request.uri().path()),
    )
}

async fn method_not_allowed(request: Request) -> Problem {
    Problem::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
        "Method not allowed",
        format!(
            "{} {} is not served; operations take POST",
            request.method(),
            request.uri().path()
        ),
    )
}

/// Only `GET /metrics`, for `--metrics-addr`: a listener that serves nothing else (so no token
/// is asked there; keep it on a network only the scraper reaches).
pub fn metrics_only() -> Router {
    Router::new().route("/metrics", get(metrics))
}

/// `GET /metrics`: the Prometheus text exposition ([`crate::observe`]).
async fn metrics() -> Response {
    let mut resp = Response::new(Body::from(crate::observe::render()));
    resp.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(crate::observe::METRICS_CONTENT_TYPE),
    );
    resp
}

async fn healthz() -> &'static str {
    "ok"
}

async fn readyz(State(state): State<AppState>) -> Response {
    if state.draining.load(Ordering::Relaxed) {
        (StatusCode::SERVICE_UNAVAILABLE, "draining").into_response()
    } else {
        "ready".into_response()
    }
}

/// Serves until `shutdown` resolves, then drains (see [`serve_door`]), with the connection
/// limits of [`ConnConfig::default`] and no TLS.
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let registry = Registry::new(ConnConfig::default());
    {
        let registry = registry.clone();
        tokio::spawn(async move {
            shutdown.await;
            registry.start_drain();
        });
    }
    serve_door(listener, state, Endpoint { registry, tls: None, alpn: crate::tls::ALPN_HTTP }).await
}

/// Serves HTTP/1.1 and HTTP/2 (over TLS when the door has it, cleartext otherwise) on
/// `listener` with the connection limits of `door` ([`crate::serving::listen`]), until its registry
/// drains: then it stops accepting, answers every HTTP/1 request still to come with
/// `Connection: close`, sends GOAWAY on HTTP/2, and returns once every connection has ended,
/// which the registry's drain deadline guarantees.
pub async fn serve_door(
    listener: tokio::net::TcpListener,
    state: AppState,
    door: Endpoint,
) -> std::io::Result<()> {
    use hyper_util::rt::{TokioExecutor, TokioIo, TokioTimer};
    let app = app(state);
    let cfg = door.registry.config().clone();
    let mut builder = hyper_util::server::conn::auto::Builder::new(TokioExecutor::new());
    // hyper's own header timeout would also be its idle timeout (it starts when the next
    // request is awaited); the registry keeps the two apart, so it is off here.
    builder.http1().timer(TokioTimer::new()).header_read_timeout(None).keep_alive(true);
    builder
        .http2()
        .timer(TokioTimer::new())
        .max_concurrent_streams(cfg.http2_max_concurrent_streams)
        .max_header_list_size(cfg.http2_max_header_list_size)
        .keep_alive_interval(cfg.http2_keepalive_interval)
        .keep_alive_timeout(cfg.http2_keepalive_timeout);
    let builder = Arc::new(builder);
    let mut incoming = door.accept(listener);
    // Every connection task holds a sender; `recv` answers `None` once all have ended.
    let (alive_tx, mut alive_rx) = tokio::sync::mpsc::channel::<()>(1);
    while let Some(conn) = incoming.recv().await {
        let Ok(conn) = conn else { continue };
        // The task below waits for the kill itself.
        let conn = conn.killed_by_its_task();
        let state = conn.state().clone();
        let registry = door.registry.clone();
        let svc = ConnService {
            inner: app.clone(),
            conn: state.clone(),
            registry: registry.clone(),
            peer: conn.remote_addr(),
        };
        let builder = builder.clone();
        let alive = alive_tx.clone();
        tokio::spawn(async move {
            let _alive = alive;
            let conn = builder.serve_connection(TokioIo::new(conn), svc);
            tokio::pin!(conn);
            let mut told = false;
            loop {
                tokio::select! {
                    _ = conn.as_mut() => break,
                    () = state.killed() => break,
                    () = registry.wait_accepting_stopped(), if !told => {
                        told = true;
                        // HTTP/2 is told by GOAWAY; HTTP/1 by `Connection: close` on its next
                        // answer (ConnService), or closed by the sweeper when it stays quiet.
                        if state.is_http2() {
                            conn.as_mut().graceful_shutdown();
                        }
                    }
                }
            }
        });
    }
    drop(alive_tx);
    let _ = alive_rx.recv().await;
    Ok(())
}

/// The application as hyper sees it on one connection: counts the connection's requests in
/// flight (until the response body is sent) and, while draining, closes HTTP/1 keep-alive.
#[derive(Clone)]
struct ConnService<S> {
    inner: S,
    conn: Arc<ConnState>,
    registry: Arc<Registry>,
    /// Given to each request as axum's `ConnectInfo`, for the access log.
    peer: std::net::SocketAddr,
}

impl<S> hyper::service::Service<Request<hyper::body::Incoming>> for ConnService<S>
where
    S: tower::Service<Request, Response = Response, Error = std::convert::Infallible>
        + Clone
        + Send
        + 'static,
    S::Future: Send,
{
    type Response = axum::http::Response<Tracked<Body>>;
    type Error = std::convert::Infallible;
    type Future = std::pin::Pin<
        Box<dyn Future<Output = std::result::Result<Self::Response, Self::Error>> + Send>,
    >;

    fn call(&self, mut req: Request<hyper::body::Incoming>) -> Self::Future {
        req.extensions_mut().insert(axum::extract::ConnectInfo(self.peer));
        let http1 = req.version() < axum::http::Version::HTTP_2;
        let guard = self.conn.begin(!http1);
        let inner = self.inner.clone();
        let registry = self.registry.clone();
        Box::pin(async move {
            let mut resp = tower::ServiceExt::oneshot(inner, req.map(Body::new)).await?;
            if http1 && registry.accepting_stopped() {
                resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
            }
            Ok(resp.map(|b| Tracked::new(b, Some(guard))))
        })
    }
}
