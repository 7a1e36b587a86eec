//! What the deployment relies on: `versor health` (the container healthcheck) tells a healthy
//! server from an absent one, and the gRPC `max_connection_age` makes a long-lived client
//! reconnect, so that it is balanced afresh when instances are added.

use std::net::SocketAddr;
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crate::common::Server;
use tokio::net::{TcpListener, TcpStream};
use tonic::transport::Channel;
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_client::HealthClient;

use versor::grpc::GrpcConfig;
use versor::server::ServerConfig;

/// Runs `versor health ARGS` and returns its exit code.
async fn health(args: Vec<String>) -> i32 {
    tokio::task::spawn_blocking(move || {
        let out = Command::new(env!("CARGO_BIN_EXE_versor"))
            .arg("health")
            .args(&args)
            .output()
            .expect("versor runs");
        out.status.code().expect("versor exits with a code")
    })
    .await
    .unwrap()
}

/// An address nothing listens on: bound, then released.
async fn closed_port() -> SocketAddr {
    let l = TcpListener::bind("127.0.0.1:0").await.unwrap();
    l.local_addr().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_command_tells_up_from_down() {
    let server = Server::both(ServerConfig::default()).await;
    let (h, g) = (server.http_addr(), server.grpc_addr());

    let up = |a: &[&str]| a.iter().map(ToString::to_string).collect::<Vec<_>>();
    assert_eq!(health(up(&["--http", &h.to_string()])).await, 0, "HTTP /healthz");
    assert_eq!(health(up(&["--http", &h.to_string(), "--ready"])).await, 0, "HTTP /readyz");
    assert_eq!(health(up(&["--grpc", &g.to_string()])).await, 0, "gRPC health");
    assert_eq!(health(up(&["--http", &h.to_string(), "--grpc", &g.to_string()])).await, 0);

    let down = closed_port().await.to_string();
    assert_eq!(health(up(&["--http", &down, "--timeout", "2"])).await, 1, "no HTTP server");
    assert_eq!(health(up(&["--grpc", &down, "--timeout", "2"])).await, 1, "no gRPC server");
    // One healthy door does not hide the other's failure.
    assert_eq!(health(up(&["--http", &h.to_string(), "--grpc", &down])).await, 1);
    // Neither door named is a usage error (clap's exit code 2), not a health verdict.
    assert_eq!(health(vec![]).await, 2);

    server.stop_within(Duration::from_secs(15)).await;
}

/// A TCP relay to `upstream` that counts the connections clients open through it.
async fn counting_relay(upstream: SocketAddr) -> (SocketAddr, Arc<AtomicUsize>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let count = Arc::new(AtomicUsize::new(0));
    let counter = count.clone();
    tokio::spawn(async move {
        while let Ok((mut client, _)) = listener.accept().await {
            counter.fetch_add(1, Ordering::SeqCst);
            tokio::spawn(async move {
                if let Ok(mut server) = TcpStream::connect(upstream).await {
                    let _ = tokio::io::copy_bidirectional(&mut client, &mut server).await;
                }
            });
        }
    });
    (addr, count)
}

/// Connections opened by one client channel calling health Check every 50 ms for 1.5 s against
/// a gRPC server with the given maximum connection age.
async fn connections_over_time(max_age: Option<Duration>) -> usize {
    let config = GrpcConfig {
        max_connection_age: max_age,
        max_connection_age_grace: Duration::from_millis(200),
        ..GrpcConfig::default()
    };
    let server = Server::grpc(config).await;
    let (relay, count) = counting_relay(server.grpc_addr()).await;
    let channel = Channel::from_shared(format!("http://{relay}")).unwrap().connect().await.unwrap();
    let mut client = HealthClient::new(channel);
    let mut ok = 0;
    for _ in 0..30 {
        // A call that lands just as the server says GOAWAY may fail; the next reconnects.
        if client.check(HealthCheckRequest { service: String::new() }).await.is_ok() {
            ok += 1;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(ok >= 25, "only {ok} of 30 health checks answered");
    server.stop_unchecked().await;
    count.load(Ordering::SeqCst)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn max_connection_age_makes_clients_reconnect() {
    // 1.5 s of calls: one connection for ever without an age limit; with 300 ms, one every
    // 300 ms or so (at least 3, allowing for slow scheduling).
    assert_eq!(connections_over_time(None).await, 1);
    let aged = connections_over_time(Some(Duration::from_millis(300))).await;
    assert!(aged >= 3, "{aged} connections in 1.5 s with a 300 ms maximum age");
}
