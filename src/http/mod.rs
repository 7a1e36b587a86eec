//! The HTTP JSON front door: `POST /v1/{op}` for every operation of [`crate::ops`], plus health,
//! readiness, the OpenAPI document and its Swagger UI. Handlers are thin: read the body, parse
//! it with the core's parser, call the core's function, write JSON. No math, no checks.

pub(crate) mod binary;
pub(crate) mod dispatch;
pub(crate) mod guard;
mod handler;
pub mod npy;
pub mod openapi;
pub mod pages;
pub mod playground;
pub(crate) mod problem;
mod serve;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use axum::Router;
use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use tower::Layer as _;
use tower_http::CompressionLevel;
use tower_http::compression::CompressionLayer;
use tower_http::compression::predicate::SizeAbove;

use crate::ops::{self, EachOp, Limits, Operation, Output};
use crate::serving::compute;
pub use dispatch::Dispatch;
use handler::handle;
use problem::Problem;
pub use serve::{serve, serve_door};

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
        .merge(ops)
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/limits", get(limits))
        .route("/metrics", get(metrics))
        .merge(openapi::routes().layer(compression()))
        .merge(playground::routes().layer(compression()))
        .merge(pages::routes().layer(compression()))
        .fallback(not_found)
        // After every route: it is given to each one registered before it (with axum's `Allow`).
        .method_not_allowed_fallback(method_not_allowed)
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

/// Any path without a route: 404 `not_found`, with the operations nearest to what was asked
/// (`/v1/multipy`: `multiply`) and where the list of them is.
async fn not_found(request: Request) -> Problem {
    let path = request.uri().path();
    let mut detail = format!("{} {path} is not a versor route", request.method());
    let asked = path.trim_matches('/');
    let asked = asked.strip_prefix("v1/").unwrap_or(asked);
    let near = crate::registry::nearest(asked, crate::ops::OPS.iter().map(|op| op.name));
    if !near.is_empty() {
        let near: Vec<String> = near.iter().map(|op| format!("POST /v1/{op}")).collect();
        detail += &format!("; did you mean {}?", near.join(" or "));
    } else {
        detail.push('.');
    }
    detail += " Operations are POST /v1/{op}: the list is at GET /docs (and /openapi.json), or \
               run `versor ops`";
    Problem::new(StatusCode::NOT_FOUND, "not_found", "No such route", detail)
}

/// A route asked with a method it does not take: 405 `method_not_allowed`, on every route
/// (axum adds the `Allow` header). The detail names the methods the route takes: POST for an
/// operation, GET (and HEAD) for every other route.
async fn method_not_allowed(request: Request) -> Problem {
    let path = request.uri().path();
    let allowed =
        if ops::OPS.iter().any(|op| op.http_path == path) { "POST" } else { "GET or HEAD" };
    Problem::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method_not_allowed",
        "Method not allowed",
        format!("{} {path} is not served: {path} takes {allowed} (see Allow)", request.method()),
    )
}

/// Only `GET /metrics`, for `--metrics-addr`: a listener that serves nothing else (so no token
/// is asked there; keep it on a network only the scraper reaches).
pub fn metrics_only() -> Router {
    Router::new()
        .route("/metrics", get(metrics))
        .method_not_allowed_fallback(method_not_allowed)
        .fallback(|request: Request| async move {
            let detail =
                format!("this listener serves only GET /metrics, not {}", request.uri().path());
            Problem::new(StatusCode::NOT_FOUND, "not_found", "No such route", detail)
        })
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

/// `GET /limits`: the limits this server refuses requests over, for a client to split its
/// batches under them instead of guessing (or hard-coding the defaults). Asks for the token
/// when the API does: it describes the API, not the process.
async fn limits(State(state): State<AppState>) -> Response {
    let c = &state.config;
    let body = serde_json::json!({
        "max_items": c.limits.max_items,
        "max_body_bytes": c.max_body_bytes,
        "max_response_bytes": c.limits.max_response_bytes,
        "max_concurrency": c.max_concurrency,
    });
    axum::Json(body).into_response()
}

async fn readyz(State(state): State<AppState>) -> Response {
    if state.draining.load(Ordering::Relaxed) {
        (StatusCode::SERVICE_UNAVAILABLE, "draining").into_response()
    } else {
        "ready".into_response()
    }
}
