//! The gRPC front door: `versor.v1.VersorService` (proto/versor/v1/versor.proto) served by tonic
//! over the same core as the HTTP door, beside `grpc.health.v1.Health` and server reflection (v1
//! and v1alpha), so `grpcurl` and load balancers work without the proto.
//!
//! Layout:
//! - [`pb`]: the generated messages, server and client (build.rs: protox + tonic-prost-build).
//! - `service`: the thin adapters, one per RPC: convert the request, call `versor::ops`, convert
//!   the answer back. No math and no validation here.
//! - `convert`: the mechanical conversions between `pb` messages and the core's request and
//!   response types.
//! - [`status`]: `versor::Error` → `tonic::Status` with `google.rpc.ErrorInfo` / `BadRequest`.
//! - [`guard`]: identity, trace context, authentication and the byte counts of every call,
//!   reported to [`crate::observe`] (the twin of `http::guard`).
//! - [`table`]: each operation's protobuf messages ([`GrpcOp`]); [`packed`]: the bytes twins.
//!
//! [`serve`] is the one entry point; `versor serve` calls it beside the HTTP server with a
//! shutdown future of its own, and the tests call it on `127.0.0.1:0`.

pub(crate) mod convert;
mod error;
pub(crate) mod guard;
pub(crate) mod packed;
mod service;
pub(crate) mod table;

use std::future::Future;
use std::time::Duration;

use tokio::net::TcpListener;
use tonic::Code;
use tonic::body::Body;
use tonic::codegen::http;
use tonic::transport::server::TcpConnectInfo;
use tonic_health::ServingStatus;

pub mod client;
pub use error::{ERROR_DOMAIN, chunk_status, grpc_code, status};
pub use packed::Packed;
pub use service::Versor;
pub(crate) use service::answer;
pub use table::{EachGrpcOp, GrpcOp, WithGrpcOp, each_grpc_op, with_grpc_op};

use crate::error::{Error, ErrorCode};
use crate::ops::Limits;
use crate::serving::compute::Compute;
use crate::serving::listen::{ConnConfig, Endpoint, Registry, RequestGuard, Tracked};
use crate::tls::TlsSource;

/// The generated protobuf messages, the `VersorService` server and its client.
pub mod pb {
    #![allow(missing_docs, clippy::all, clippy::pedantic)]
    tonic::include_proto!("versor.v1");

    /// The encoded `FileDescriptorSet` of proto/, served by reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        include_bytes!(concat!(env!("OUT_DIR"), "/versor_descriptor.bin"));
}

/// The full name of the service, as health checks and reflection know it.
pub const SERVICE_NAME: &str = "versor.v1.VersorService";

/// Where `versor serve` listens for gRPC unless told otherwise (`--grpc-addr`,
/// `VERSOR_GRPC_ADDR`).
pub const DEFAULT_GRPC_ADDR: &str = "127.0.0.1:50051";

/// The largest HTTP/2 DATA frame a gRPC client may send (SETTINGS_MAX_FRAME_SIZE).
pub const GRPC_MAX_FRAME_BYTES: u32 = 1 << 20;

/// How the gRPC server runs. [`GrpcConfig::default`] gives the documented defaults.
#[derive(Debug, Clone)]
pub struct GrpcConfig {
    /// The core's request limits (items per request), shared with the HTTP door.
    pub limits: Limits,
    /// The largest encoded message accepted or sent, in bytes (default 64 MiB: 8 Mi doubles in
    /// a packed batch). A larger request is answered `RESOURCE_EXHAUSTED`, reason
    /// `batch_too_large`, before it is decoded.
    pub max_message_bytes: usize,
    /// The server-side deadline of each call (default 30 s); a shorter client `grpc-timeout`
    /// wins. Keeps a stuck or huge request from holding a worker forever.
    pub request_timeout: Duration,
    /// After shutdown is signalled, how long calls in flight (and open health `Watch` streams,
    /// which never end on their own) may keep the server up (default 10 s).
    pub drain_timeout: Duration,
    /// How long one client connection may live before the server sends GOAWAY (default 5 min;
    /// `None`: for ever). HTTP/2 multiplexes every call of a client over one connection, so
    /// without this a client stays on the instance it first reached and instances added later
    /// get no share of it; a client that reconnects is balanced afresh.
    pub max_connection_age: Option<Duration>,
    /// After GOAWAY, how long the calls still open on that connection may finish before it is
    /// closed (default 30 s). Only used with `max_connection_age`.
    pub max_connection_age_grace: Duration,
    /// Connection limits (timeouts, HTTP/2 settings, the connection cap) when [`serve`] runs
    /// the door alone; under [`crate::server::run`] the process-wide ones apply.
    pub conn: ConnConfig,
    /// TLS, when set (`--tls-cert`, `--tls-key`).
    pub tls: Option<TlsSource>,
    /// Bearer-token authentication (off by default; see [`crate::auth`]).
    pub auth: crate::auth::Auth,
    /// The compute pool and memory budget every call is admitted through; `versor serve` gives
    /// the HTTP door a clone of the same one.
    pub compute: Compute,
}

impl Default for GrpcConfig {
    fn default() -> Self {
        GrpcConfig {
            limits: Limits::default(),
            max_message_bytes: 64 * 1024 * 1024,
            request_timeout: Duration::from_secs(30),
            drain_timeout: Duration::from_secs(10),
            max_connection_age: Some(Duration::from_secs(300)),
            max_connection_age_grace: Duration::from_secs(30),
            conn: ConnConfig::default(),
            tls: None,
            auth: crate::auth::Auth::default(),
            compute: Compute::default(),
        }
    }
}

/// Serves `versor.v1.VersorService`, `grpc.health.v1.Health` and reflection on `listener` until
/// `shutdown` resolves. Health answers SERVING (for `""` and [`SERVICE_NAME`]) from the start and
/// NOT_SERVING once `shutdown` has resolved, while calls in flight drain; after
/// [`GrpcConfig::drain_timeout`] the server stops regardless.
///
/// # Errors
/// When the reflection service cannot be built or the server fails (not when a call fails).
pub async fn serve(
    listener: TcpListener,
    config: GrpcConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let conn = ConnConfig { drain_timeout: config.drain_timeout, ..config.conn.clone() };
    let registry = Registry::new(conn);
    {
        let registry = registry.clone();
        tokio::spawn(async move {
            shutdown.await;
            registry.start_drain();
        });
    }
    let door = Endpoint { registry, tls: config.tls.clone(), alpn: crate::tls::ALPN_GRPC };
    serve_door(listener, config, door).await
}

/// As [`serve`], on the connections of `door` ([`crate::serving::listen`]): its registry's limits and
/// drain apply (the drain deadline is the registry's `drain_timeout`).
///
/// # Errors
/// As [`serve`].
pub async fn serve_door(
    listener: TcpListener,
    config: GrpcConfig,
    door: Endpoint,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let registry = door.registry.clone();
    let conn = registry.config().clone();
    let (health, health_service) = tonic_health::server::health_reporter();
    health.set_service_status(SERVICE_NAME, ServingStatus::Serving).await;

    let reflection_v1 = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    let reflection_v1alpha = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(pb::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1alpha()?;

    let versor = pb::versor_service_server::VersorServiceServer::new(Versor::with_compute(
        config.limits,
        config.compute.clone(),
    ))
    .max_decoding_message_size(config.max_message_bytes)
    // Answers are bounded before they are computed (`max_response_bytes`, estimated as
    // JSON, which is never smaller than protobuf), so the encoder never refuses one.
    .max_encoding_message_size(config.max_message_bytes.max(config.limits.max_response_bytes));

    // Health goes NOT_SERVING in a task of its own, not in the shutdown signal tonic polls:
    // when the drain also ends the accept loop, tonic may see the connections' stream end first
    // and never poll the signal again, and open Watch streams then never heard NOT_SERVING.
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let signal_registry = registry.clone();
    let not_serving = tokio::spawn(async move {
        signal_registry.drain_started().await;
        health.set_service_status("", ServingStatus::NotServing).await;
        health.set_service_status(SERVICE_NAME, ServingStatus::NotServing).await;
        tracing::info!("gRPC server draining");
        // GOAWAY only once the listeners are closed, so reconnects are refused, not reset.
        signal_registry.wait_accepting_stopped().await;
        let _ = stop_tx.send(());
    });
    // Aborted when serve returns, which a server that ends without a drain would otherwise
    // leave waiting for one.
    let _not_serving = AbortOnDrop(not_serving);
    let signal = async move {
        let _ = stop_rx.await;
    };

    let limit = config.max_message_bytes;
    let incoming = Incoming(door.accept(listener));
    let mut builder = tonic::transport::Server::builder()
        .timeout(config.request_timeout)
        .max_concurrent_streams(conn.http2_max_concurrent_streams)
        .http2_max_header_list_size(conn.http2_max_header_list_size)
        .http2_keepalive_interval(conn.http2_keepalive_interval)
        .http2_keepalive_timeout(Some(conn.http2_keepalive_timeout))
        // Clients may send DATA frames of up to 1 MiB instead of HTTP/2's default 16 KiB: a
        // 72 MB batch from grpcio is then 70 frames, not 4,400 (449 ms instead of 663).
        .max_frame_size(Some(GRPC_MAX_FRAME_BYTES));
    if let Some(age) = config.max_connection_age {
        builder = builder
            .max_connection_age(age)
            .max_connection_age_grace(config.max_connection_age_grace);
    }
    let server = builder
        // Outermost the connection tracking (it only counts calls), then request id, token,
        // metrics and the access log, which see every call's final answer.
        .layer(TrackLayer { registry: registry.clone() })
        .layer(guard::GuardLayer::new(config.auth.clone()))
        .layer(tower::util::MapResponseLayer::new(move |resp| too_large_is_exhausted(resp, limit)))
        .add_service(versor)
        .add_service(health_service)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .serve_with_incoming_shutdown(incoming, signal);

    // The registry closes every connection at the drain deadline, which ends the server; this
    // is the backstop should a connection task outlive its socket.
    // A server that ends without a drain ends the select first: nothing to time out then.
    let drain_timeout = conn.drain_timeout;
    let deadline = async move {
        registry.drain_started().await;
        tokio::time::sleep(drain_timeout + Duration::from_millis(500)).await;
    };
    tokio::select! {
        result = server => result?,
        () = deadline => tracing::warn!(?drain_timeout, "gRPC calls still open after the drain timeout; stopping"),
    }
    Ok(())
}

/// Aborts its task when dropped.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// tonic refuses a message above the decoding limit with `OUT_OF_RANGE` and no details; the
/// contract says a request too large is `RESOURCE_EXHAUSTED`, reason `batch_too_large`. No
/// versor RPC answers `OUT_OF_RANGE` itself, so every trailers-only `OUT_OF_RANGE` is tonic's.
fn too_large_is_exhausted(resp: http::Response<Body>, limit: usize) -> http::Response<Body> {
    match tonic::Status::from_header_map(resp.headers()) {
        Some(st) if st.code() == Code::OutOfRange => status(Error::new(
            ErrorCode::BatchTooLarge,
            format!("the message is larger than the service's limit of {limit} bytes"),
        ))
        .into_http(),
        _ => resp,
    }
}

/// The door's connections as the stream tonic serves.
struct Incoming(tokio::sync::mpsc::Receiver<std::io::Result<crate::serving::listen::Conn>>);

impl tokio_stream::Stream for Incoming {
    type Item = std::io::Result<crate::serving::listen::Conn>;

    fn poll_next(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Option<Self::Item>> {
        self.get_mut().0.poll_recv(cx)
    }
}

/// Counts each call in flight on its connection (found by the addresses tonic records), until
/// its response body ends, so the registry neither takes a long call or an open stream for an
/// idle connection nor closes it mid-answer.
#[derive(Clone)]
struct TrackLayer {
    registry: std::sync::Arc<Registry>,
}

impl<S> tower::Layer<S> for TrackLayer {
    type Service = Track<S>;
    fn layer(&self, inner: S) -> Track<S> {
        Track { inner, registry: self.registry.clone() }
    }
}

#[derive(Clone)]
struct Track<S> {
    inner: S,
    registry: std::sync::Arc<Registry>,
}

impl<S, B, RB> tower::Service<http::Request<B>> for Track<S>
where
    S: tower::Service<http::Request<B>, Response = http::Response<RB>>,
{
    type Response = http::Response<Tracked<RB>>;
    type Error = S::Error;
    type Future = TrackFuture<S::Future>;

    fn poll_ready(
        &mut self,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: http::Request<B>) -> Self::Future {
        let guard = req
            .extensions()
            .get::<TcpConnectInfo>()
            .and_then(|i| self.registry.find(i.local_addr?, i.remote_addr?))
            .map(|c| c.begin(true));
        TrackFuture { inner: self.inner.call(req), guard }
    }
}

pin_project_lite::pin_project! {
    struct TrackFuture<F> {
        #[pin]
        inner: F,
        guard: Option<RequestGuard>,
    }
}

impl<F, RB, E> Future for TrackFuture<F>
where
    F: Future<Output = Result<http::Response<RB>, E>>,
{
    type Output = Result<http::Response<Tracked<RB>>, E>;

    fn poll(
        self: std::pin::Pin<&mut Self>,
        cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Self::Output> {
        let this = self.project();
        let resp = std::task::ready!(this.inner.poll(cx))?;
        let guard = this.guard.take();
        std::task::Poll::Ready(Ok(resp.map(|b| Tracked::new(b, guard))))
    }
}

/// tonic learns each connection's addresses from this (its `TcpConnectInfo`, read by the guard
/// for the access log).
impl tonic::transport::server::Connected for crate::serving::listen::Conn {
    type ConnectInfo = TcpConnectInfo;

    fn connect_info(&self) -> Self::ConnectInfo {
        TcpConnectInfo {
            local_addr: Some(self.local_addr()),
            remote_addr: Some(self.remote_addr()),
        }
    }
}
