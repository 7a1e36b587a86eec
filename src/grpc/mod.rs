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
//!
//! [`serve`] is the one entry point; `versor serve` calls it beside the HTTP server with a
//! shutdown future of its own, and the tests call it on `127.0.0.1:0`.

mod convert;
mod error;
mod packed;
mod service;

use std::future::Future;
use std::time::Duration;

use tokio::net::TcpListener;
use tonic::Code;
use tonic::body::Body;
use tonic::codegen::http;
use tonic::transport::server::TcpIncoming;
use tonic_health::ServingStatus;

pub mod client;
pub use error::{ERROR_DOMAIN, chunk_status, grpc_code, status};
pub use service::Versor;

use crate::error::{Error, ErrorCode};
use crate::ops::Limits;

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

    let versor = pb::versor_service_server::VersorServiceServer::new(Versor::new(config.limits))
        .max_decoding_message_size(config.max_message_bytes)
        .max_encoding_message_size(config.max_message_bytes);

    let (drain_tx, drain_rx) = tokio::sync::oneshot::channel::<()>();
    let signal = async move {
        shutdown.await;
        health.set_service_status("", ServingStatus::NotServing).await;
        health.set_service_status(SERVICE_NAME, ServingStatus::NotServing).await;
        tracing::info!("gRPC server draining");
        let _ = drain_tx.send(());
    };

    let limit = config.max_message_bytes;
    let incoming = TcpIncoming::from(listener).with_nodelay(Some(true));
    let mut builder = tonic::transport::Server::builder().timeout(config.request_timeout);
    if let Some(age) = config.max_connection_age {
        builder = builder
            .max_connection_age(age)
            .max_connection_age_grace(config.max_connection_age_grace);
    }
    let server = builder
        .layer(tower::util::MapResponseLayer::new(move |resp| too_large_is_exhausted(resp, limit)))
        .add_service(versor)
        .add_service(health_service)
        .add_service(reflection_v1)
        .add_service(reflection_v1alpha)
        .serve_with_incoming_shutdown(incoming, signal);

    let drain_timeout = config.drain_timeout;
    let deadline = async move {
        if drain_rx.await.is_err() {
            // The server ended without a shutdown: nothing to time out.
            std::future::pending::<()>().await;
        }
        tokio::time::sleep(drain_timeout).await;
    };
    tokio::select! {
        result = server => result?,
        () = deadline => tracing::warn!(?drain_timeout, "gRPC calls still open after the drain timeout; stopping"),
    }
    Ok(())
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
