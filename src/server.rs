//! Running the service: both front doors on their listeners, one shutdown for all.
//!
//! `main` parses the configuration, sets up logging, binds, and calls [`run`]; the tests bind
//! `127.0.0.1:0` and call the same [`run`], so what they test is what ships.

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use tokio::net::TcpListener;
use tokio::sync::watch;

use crate::grpc::{self, GrpcConfig};
use crate::http::{self, AppState, HttpConfig};

/// Everything `run` needs besides the listeners.
#[derive(Debug, Clone, Default)]
pub struct ServerConfig {
    pub http: HttpConfig,
    /// The gRPC front door's settings (used when `run` is given a gRPC listener).
    pub grpc: GrpcConfig,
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
/// resolves, then stops accepting, marks the service not ready (HTTP readiness and gRPC health
/// NOT_SERVING), and finishes the requests in flight.
pub async fn run(
    http_listener: TcpListener,
    grpc_listener: Option<TcpListener>,
    config: ServerConfig,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    // One shutdown, watched by every part: each front door drains on the same signal.
    let (tx, rx) = watch::channel(false);
    let draining = Arc::new(AtomicBool::new(false));
    {
        let draining = draining.clone();
        tokio::spawn(async move {
            shutdown.await;
            draining.store(true, Ordering::SeqCst);
            tracing::info!("shutdown requested: draining");
            let _ = tx.send(true);
        });
    }
    let stopped = move || {
        let mut rx = rx.clone();
        async move {
            let _ = rx.wait_for(|stop| *stop).await;
        }
    };
    let state = AppState::new(config.http.clone(), draining);
    tracing::info!(addr = %http_listener.local_addr()?, "HTTP listening");
    let http = http::serve(http_listener, state, stopped());
    let Some(grpc_listener) = grpc_listener else {
        return http.await;
    };
    tracing::info!(addr = %grpc_listener.local_addr()?, "gRPC listening");
    let grpc = async {
        grpc::serve(grpc_listener, config.grpc, stopped()).await.map_err(std::io::Error::other)
    };
    tokio::try_join!(http, grpc).map(|_| ())
}
