//! The one test server of the integration tests: the real service on loopback ports, with the
//! test's own configuration, started in the test's runtime and stopped through its shutdown
//! future, as `versor serve` is stopped by a signal.
//!
//! - [`Server::http`]: the HTTP door alone (`server::run` without a gRPC listener).
//! - [`Server::grpc`]: the gRPC door alone (`versor::grpc::serve`).
//! - [`Server::both`]: both doors of one `server::run`, as `versor serve` runs them (one
//!   connection registry and drain, TLS when the configuration has it).
//!
//! A server dropped without a stop is asked to stop as well (its stop channel closes), but
//! nothing waits for it.

use std::net::SocketAddr;
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tonic::transport::Channel;
use versor::grpc::GrpcConfig;
use versor::grpc::pb::versor_service_client::VersorServiceClient;
use versor::http::HttpConfig;
use versor::server::{self, ServerConfig};

/// How a server task ended: `server::run`'s I/O error or `grpc::serve`'s boxed one (or the
/// task's panic).
pub(crate) type ServeResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

/// How long [`Server::stop`] waits for the server to end.
pub(crate) const STOP_LIMIT: Duration = Duration::from_secs(10);

/// How long [`Server::stop_unchecked`] waits for it.
pub(crate) const UNCHECKED_STOP_LIMIT: Duration = Duration::from_secs(15);

/// A running server: its addresses, and what stops it.
pub(crate) struct Server {
    http: Option<SocketAddr>,
    grpc: Option<SocketAddr>,
    stop: Option<oneshot::Sender<()>>,
    task: JoinHandle<ServeResult>,
}

async fn loopback() -> (TcpListener, SocketAddr) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    (listener, addr)
}

impl Server {
    /// The HTTP door alone with `http`, every other setting at its default.
    pub(crate) async fn http(http: HttpConfig) -> Server {
        let (listener, addr) = loopback().await;
        let config = ServerConfig { http, ..ServerConfig::default() };
        Server::spawn(Some(addr), None, |stopped| async move {
            Ok(server::run(listener, None, config, stopped).await?)
        })
    }

    /// The gRPC door alone (`versor::grpc::serve`) with `config`.
    pub(crate) async fn grpc(config: GrpcConfig) -> Server {
        let (listener, addr) = loopback().await;
        Server::spawn(None, Some(addr), |stopped| versor::grpc::serve(listener, config, stopped))
    }

    /// Both doors of one `server::run` with `config` (its `grpc` settings for the gRPC door).
    pub(crate) async fn both(config: ServerConfig) -> Server {
        let (http, http_addr) = loopback().await;
        let (grpc, grpc_addr) = loopback().await;
        Server::spawn(Some(http_addr), Some(grpc_addr), |stopped| async move {
            Ok(server::run(http, Some(grpc), config, stopped).await?)
        })
    }

    fn spawn<F, Fut>(http: Option<SocketAddr>, grpc: Option<SocketAddr>, serve: F) -> Server
    where
        F: FnOnce(std::pin::Pin<Box<dyn Future<Output = ()> + Send>>) -> Fut,
        Fut: Future<Output = ServeResult> + Send + 'static,
    {
        let (stop, stopped) = oneshot::channel::<()>();
        let task = tokio::spawn(serve(Box::pin(async {
            let _ = stopped.await;
        })));
        Server { http, grpc, stop: Some(stop), task }
    }

    /// The HTTP door's address.
    pub(crate) fn http_addr(&self) -> SocketAddr {
        self.http.expect("this server has no HTTP door")
    }

    /// The gRPC door's address.
    pub(crate) fn grpc_addr(&self) -> SocketAddr {
        self.grpc.expect("this server has no gRPC door")
    }

    /// `http://ADDR{path}` on the HTTP door.
    pub(crate) fn url(&self, path: &str) -> String {
        format!("http://{}{path}", self.http_addr())
    }

    /// `http://ADDR` of the gRPC door.
    pub(crate) fn grpc_url(&self) -> String {
        format!("http://{}", self.grpc_addr())
    }

    /// A connected channel to the gRPC door.
    pub(crate) async fn channel(&self) -> Channel {
        Channel::from_shared(self.grpc_url()).unwrap().connect().await.unwrap()
    }

    /// The generated client on a fresh channel to the gRPC door.
    pub(crate) async fn client(&self) -> VersorServiceClient<Channel> {
        VersorServiceClient::new(self.channel().await)
    }

    /// Asks the server to stop (its shutdown future resolves) and returns at once: true when the
    /// server was still there to be asked (the first call while it runs), false otherwise.
    pub(crate) fn signal_stop(&mut self) -> bool {
        self.stop.take().is_some_and(|stop| stop.send(()).is_ok())
    }

    /// Asks the server to stop and waits up to `limit` for it to end: how it ended, or `None`
    /// when it was still running at the limit. For a test that does not judge the stop.
    pub(crate) async fn shutdown(mut self, limit: Duration) -> Option<ServeResult> {
        self.signal_stop();
        match tokio::time::timeout(limit, &mut self.task).await {
            Err(_) => None,
            Ok(Err(panicked)) => Some(Err(panicked.into())),
            Ok(Ok(result)) => Some(result),
        }
    }

    /// Stops the server and fails unless it ends cleanly within `limit`.
    pub(crate) async fn stop_within(self, limit: Duration) {
        match self.shutdown(limit).await {
            None => panic!("the server did not stop within {limit:?}"),
            Some(Err(e)) => panic!("the server ended with an error: {e}"),
            Some(Ok(())) => {}
        }
    }

    /// Stops the server and fails unless it ends cleanly within [`STOP_LIMIT`].
    pub(crate) async fn stop(self) {
        self.stop_within(STOP_LIMIT).await;
    }

    /// Stops the server, waiting up to [`UNCHECKED_STOP_LIMIT`], without judging how or whether
    /// it ended (for the tests that check something else and never judged their stop).
    pub(crate) async fn stop_unchecked(self) {
        let _ = self.shutdown(UNCHECKED_STOP_LIMIT).await;
    }
}
