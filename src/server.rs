//! Running the service: both front doors on their listeners, one shutdown for all.
//!
//! `main` parses the configuration, sets up logging, binds, and calls [`run`]; the tests bind
//! `127.0.0.1:0` and call the same [`run`], so what they test is what ships.

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use tokio::net::TcpListener;

use crate::grpc::{self, GrpcConfig};
use crate::http::{self, AppState, HttpConfig};
use crate::serving::listen::{ConnConfig, Endpoint, Registry};
use crate::tls::{ALPN_GRPC, ALPN_HTTP, TlsConfig, TlsSource};

/// Everything `run` needs besides the listeners.
#[derive(Debug, Clone, Default)]
pub struct ServerConfig {
    pub http: HttpConfig,
    /// The gRPC front door's settings (used when `run` is given a gRPC listener).
    pub grpc: GrpcConfig,
    /// Connection limits and the drain, for both doors together ([`crate::serving::listen`]).
    pub conn: ConnConfig,
    /// TLS for both doors; `None`: cleartext.
    pub tls: Option<TlsConfig>,
}

/// A future that resolves when the process is asked to stop: Ctrl-C or SIGTERM.
pub async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => {},
        () = term => {},
    }
}

/// Serves HTTP on `http_listener` (and gRPC on `grpc_listener`, when given) until `shutdown`
/// resolves, then drains: stops accepting, marks the service not ready (HTTP readiness and gRPC
/// health NOT_SERVING), tells clients to go (`Connection: close`, GOAWAY), lets the requests in
/// flight finish for up to `conn.drain_timeout`, closes what is left, and returns.
///
/// # Errors
/// When TLS is configured and its files cannot be loaded, or a door fails.
pub async fn run(
    http_listener: TcpListener,
    grpc_listener: Option<TcpListener>,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let tls = config.tls.clone().map(TlsSource::start).transpose()?;
    // One registry for both doors: one connection cap, one drain deadline.
    let registry = Registry::new(config.conn.clone());
    let draining = Arc::new(AtomicBool::new(false));
    {
        let draining = draining.clone();
        let registry = registry.clone();
        tokio::spawn(async move {
            shutdown.await;
            draining.store(true, Ordering::SeqCst);
            tracing::info!(drain_timeout = ?registry.config().drain_timeout, "shutdown requested: draining");
            registry.start_drain();
        });
    }
    let state = AppState::new(config.http.clone(), draining);
    let scheme = if tls.is_some() { "HTTPS" } else { "HTTP" };
    tracing::info!(addr = %http_listener.local_addr()?, "{scheme} listening");
    let http_door = Endpoint { registry: registry.clone(), tls: tls.clone(), alpn: ALPN_HTTP };
    let http = http::serve_door(http_listener, state, http_door);
    let Some(grpc_listener) = grpc_listener else {
        return http.await;
    };
    tracing::info!(addr = %grpc_listener.local_addr()?, tls = tls.is_some(), "gRPC listening");
    let grpc_door = Endpoint { registry, tls, alpn: ALPN_GRPC };
    let grpc = async {
        grpc::serve_door(grpc_listener, config.grpc, grpc_door).await.map_err(std::io::Error::other)
    };
    tokio::try_join!(http, grpc).map(|_| ())
}
