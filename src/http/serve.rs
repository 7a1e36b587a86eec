//! Serving the HTTP application on connections: [`serve`] and [`serve_door`], and
//! `ConnService`, the application as hyper sees it on one connection.

use std::future::Future;
use std::sync::Arc;

use axum::body::Body;
use axum::extract::Request;
use axum::http::{HeaderValue, header};
use axum::response::Response;

use super::{AppState, app};
use crate::serving::listen::{ConnConfig, ConnState, Endpoint, Registry, Tracked};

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
    // Header lines are counted by the guard (problem+json 431); hyper's own bare 431 is a little
    // above that, for requests far over it.
    builder
        .http1()
        .timer(TokioTimer::new())
        .header_read_timeout(None)
        .keep_alive(true)
        .max_headers(super::guard::HYPER_MAX_HEADERS);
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
