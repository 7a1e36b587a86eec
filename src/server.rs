//! Running the service: both front doors on their listeners, one shutdown for all.
//!
//! `main` parses the configuration, sets up logging, binds, and calls [`run`]; the tests bind
//! `127.0.0.1:0` and call the same [`run`], so what they test is what ships.

use std::future::Future;
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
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
    let http_addr = http_listener.local_addr()?;
    tracing::info!(addr = %http_addr, "{scheme} listening");
    let grpc_addr = grpc_listener.as_ref().map(TcpListener::local_addr).transpose()?;
    if let Some(addr) = grpc_addr {
        tracing::info!(addr = %addr, tls = tls.is_some(), "gRPC listening");
    }
    tracing::info!("{}", banner(http_addr, grpc_addr, tls.is_some()));
    let http_door = Endpoint { registry: registry.clone(), tls: tls.clone(), alpn: ALPN_HTTP };
    let http = http::serve_door(http_listener, state, http_door);
    let Some(grpc_listener) = grpc_listener else {
        return http.await;
    };
    let grpc_door = Endpoint { registry, tls, alpn: ALPN_GRPC };
    let grpc = async {
        grpc::serve_door(grpc_listener, config.grpc, grpc_door).await.map_err(std::io::Error::other)
    };
    tokio::try_join!(http, grpc).map(|_| ())
}

/// The start-up lines a newcomer needs, from the addresses actually bound (port 0 resolved):
/// where the playground, the API docs, the HTTP API and the gRPC door are. An address bound to
/// every interface (`0.0.0.0`, `[::]`) is shown as loopback, which a browser on the same machine
/// can open, with the bound address beside it.
#[must_use]
pub fn banner(http: SocketAddr, grpc: Option<SocketAddr>, tls: bool) -> String {
    let reachable = |addr: SocketAddr| match addr.ip() {
        IpAddr::V4(ip) if ip.is_unspecified() => {
            SocketAddr::from((Ipv4Addr::LOCALHOST, addr.port()))
        }
        IpAddr::V6(ip) if ip.is_unspecified() => {
            SocketAddr::from((Ipv6Addr::LOCALHOST, addr.port()))
        }
        _ => addr,
    };
    let scheme = if tls { "https" } else { "http" };
    let base = format!("{scheme}://{}", reachable(http));
    let mut out = format!(
        "versor {} is serving\n  playground  {base}/\n  API docs    {base}/docs\n  \
         HTTP API    {base}/v1/{{operation}}  (`versor ops` lists them)\n",
        env!("CARGO_PKG_VERSION")
    );
    if let Some(grpc) = grpc {
        let shown = reachable(grpc);
        let how = if tls { "TLS".to_owned() } else { format!("grpcurl -plaintext {shown} list") };
        out += &format!("  gRPC        {shown}  ({how})\n");
    }
    let everywhere: Vec<String> = [Some(http), grpc]
        .into_iter()
        .flatten()
        .filter(|a| a.ip().is_unspecified())
        .map(|a| a.to_string())
        .collect();
    if !everywhere.is_empty() {
        out += &format!("  bound to every interface: {}\n", everywhere.join(", "));
    }
    out.pop();
    out
}

#[cfg(test)]
mod tests {
    use super::banner;

    #[test]
    fn the_banner_names_the_bound_urls() {
        let http = "127.0.0.1:43210".parse().unwrap();
        let grpc = "127.0.0.1:43211".parse().unwrap();
        let text = banner(http, Some(grpc), false);
        assert!(text.contains("  playground  http://127.0.0.1:43210/\n"), "{text}");
        assert!(text.contains("  API docs    http://127.0.0.1:43210/docs\n"), "{text}");
        assert!(
            text.contains(
                "  gRPC        127.0.0.1:43211  (grpcurl -plaintext 127.0.0.1:43211 list)"
            ),
            "{text}"
        );
        assert!(!text.contains("every interface") && !text.ends_with('\n'), "{text}");

        let text =
            banner("0.0.0.0:8443".parse().unwrap(), Some("[::]:50051".parse().unwrap()), true);
        assert!(text.contains("  playground  https://127.0.0.1:8443/\n"), "{text}");
        assert!(text.contains("  gRPC        [::1]:50051  (TLS)"), "{text}");
        assert!(text.ends_with("bound to every interface: 0.0.0.0:8443, [::]:50051"), "{text}");

        let text = banner(http, None, false);
        assert!(!text.contains("gRPC"), "{text}");
    }
}
