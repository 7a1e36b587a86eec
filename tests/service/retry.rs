//! The conformance runner's clients survive the connection limits of proxies (issue 32): a relay
//! of our own sits between the runner and a real server and ends every client connection after
//! `N` requests, the way nginx does after `keepalive_requests`, but at the worst moment, so that
//! each connection it ends takes a request with it. The whole corpus must still pass with
//! nothing errored, and the runner must say how many requests it sent again.
//!
//! - gRPC: the relay forwards HTTP/2 frames untouched until the client opens stream `N + 1`.
//!   It drops that stream's frames and sends the client a GOAWAY (NO_ERROR) whose last stream id
//!   is stream `N`: the server never saw stream `N + 1`, and says so, so the client may (and
//!   must) send it again elsewhere. The streams up to `N` finish through the relay.
//! - HTTP/1.1: the relay forwards `N` requests on a keep-alive connection; it reads request
//!   `N + 1` and closes the connection without answering, as a server closing an idle
//!   keep-alive connection does when the client's next request crosses the close.
//!
//! Both are deterministic: the trigger is the client's own next request, not a timer.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use crate::common::{self, Server};
use tokio::io::{AsyncRead, AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::mpsc;
use versor::conformance::{self, Options, Report};
use versor::server::ServerConfig;

const PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";
const HEADERS: u8 = 0x1;

/// One HTTP/2 frame as read: its 9-byte header and payload, undecoded.
struct Frame {
    bytes: Vec<u8>,
}

impl Frame {
    fn kind(&self) -> u8 {
        self.bytes[3]
    }
    fn stream(&self) -> u32 {
        u32::from_be_bytes([self.bytes[5], self.bytes[6], self.bytes[7], self.bytes[8]])
            & 0x7fff_ffff
    }
}

/// The next frame, or `None` at the end of the stream.
async fn read_frame(r: &mut (impl AsyncRead + Unpin)) -> Option<Frame> {
    let mut head = [0u8; 9];
    r.read_exact(&mut head).await.ok()?;
    let len = (usize::from(head[0]) << 16) | (usize::from(head[1]) << 8) | usize::from(head[2]);
    let mut bytes = head.to_vec();
    bytes.resize(9 + len, 0);
    r.read_exact(&mut bytes[9..]).await.ok()?;
    Some(Frame { bytes })
}

/// A GOAWAY frame (type 7, on stream 0) with error code NO_ERROR.
fn goaway(last_stream: u32) -> Vec<u8> {
    let mut f = vec![0, 0, 8, 7, 0, 0, 0, 0, 0];
    f.extend_from_slice(&last_stream.to_be_bytes());
    f.extend_from_slice(&0u32.to_be_bytes());
    f
}

/// Listens on a loopback port and relays each connection to `upstream`, ending it after `n`
/// requests in the way the module describes; counts the connections it ended so.
async fn relay(upstream: SocketAddr, n: usize, grpc: bool) -> (SocketAddr, Arc<AtomicUsize>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let ended = Arc::new(AtomicUsize::new(0));
    let count = ended.clone();
    tokio::spawn(async move {
        while let Ok((client, _)) = listener.accept().await {
            let Ok(server) = TcpStream::connect(upstream).await else { continue };
            // Frames go one write each: without this, Nagle holds the small ones back.
            let _ = (client.set_nodelay(true), server.set_nodelay(true));
            let ended = count.clone();
            if grpc {
                tokio::spawn(h2_connection(client, server, n, ended));
            } else {
                tokio::spawn(h1_connection(client, server, n, ended));
            }
        }
    });
    (addr, ended)
}

async fn h2_connection(client: TcpStream, server: TcpStream, n: usize, ended: Arc<AtomicUsize>) {
    let (mut from_client, mut to_client) = client.into_split();
    let (mut from_server, mut to_server) = server.into_split();
    let (inject, mut injected) = mpsc::channel::<Vec<u8>>(1);
    // Server to client, whole frames, so that the GOAWAY lands between two of them.
    let down = tokio::spawn(async move {
        loop {
            let bytes = tokio::select! {
                f = read_frame(&mut from_server) => match f { Some(f) => f.bytes, None => break },
                Some(g) = injected.recv() => g,
            };
            if to_client.write_all(&bytes).await.is_err() {
                break;
            }
        }
    });
    let mut preface = [0u8; PREFACE.len()];
    if from_client.read_exact(&mut preface).await.is_err()
        || to_server.write_all(&preface).await.is_err()
    {
        return;
    }
    let (mut opened, mut last_kept, mut refused_from) = (0usize, 0u32, None::<u32>);
    while let Some(f) = read_frame(&mut from_client).await {
        let id = f.stream();
        if refused_from.is_some_and(|r| id >= r) {
            // A refused stream (its HEADERS, CONTINUATION and DATA frames), or one the client
            // opened before it read the GOAWAY.
            continue;
        }
        if f.kind() == HEADERS && id > last_kept && refused_from.is_none() {
            opened += 1;
            if opened > n {
                refused_from = Some(id);
                ended.fetch_add(1, Ordering::Relaxed);
                if inject.send(goaway(last_kept)).await.is_err() {
                    break;
                }
                continue;
            }
            last_kept = id;
        }
        if to_server.write_all(&f.bytes).await.is_err() {
            break;
        }
    }
    // The client closes once its remaining streams are answered; then so does the server side.
    drop(to_server);
    let _ = down.await;
}

/// One HTTP/1.1 request head and body (by Content-Length), or `None` at the end of the stream.
async fn read_request(r: &mut (impl AsyncRead + Unpin), buf: &mut Vec<u8>) -> Option<Vec<u8>> {
    loop {
        if let Some(end) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            let head = String::from_utf8_lossy(&buf[..end]).to_ascii_lowercase();
            let len = head
                .lines()
                .find_map(|l| l.strip_prefix("content-length:").map(|v| v.trim().parse().ok()))
                .flatten()
                .unwrap_or(0usize);
            let total = end + 4 + len;
            if buf.len() >= total {
                return Some(buf.drain(..total).collect());
            }
        }
        let mut chunk = [0u8; 16384];
        match r.read(&mut chunk).await {
            Ok(0) | Err(_) => return None,
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
        }
    }
}

async fn h1_connection(client: TcpStream, server: TcpStream, n: usize, ended: Arc<AtomicUsize>) {
    let (mut from_client, mut to_client) = client.into_split();
    let (mut from_server, mut to_server) = server.into_split();
    let down = tokio::spawn(async move {
        let _ = tokio::io::copy(&mut from_server, &mut to_client).await;
    });
    let mut buf = Vec::new();
    let mut served = 0;
    while let Some(req) = read_request(&mut from_client, &mut buf).await {
        if served == n {
            // Request n + 1 was written in full; close without a byte of answer.
            ended.fetch_add(1, Ordering::Relaxed);
            break;
        }
        served += 1;
        if to_server.write_all(&req).await.is_err() {
            break;
        }
    }
    // The client's requests are not pipelined: answer n is through before request n + 1 came.
    down.abort();
    let _ = down.await;
}

fn opts() -> Options {
    Options { timeout: Duration::from_secs(30), concurrency: 8, ..Options::default() }
}

fn assert_survived(report: &Report, ended: usize, door: &str) {
    let s = report.summary();
    assert!(
        report.passed(),
        "{door} through the relay: {s:?}; not passed: {:?}",
        &report.not_passed()[..report.not_passed().len().min(20)]
    );
    assert!(ended > 1, "{door}: the relay ended only {ended} connections");
    // Each ended connection took at least the request that triggered it.
    assert!(
        s.retries >= ended as u64,
        "{door}: {ended} connections ended under a request, but only {} retries",
        s.retries
    );
    println!("{door}: {s:?}, {ended} connections ended by the relay");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn grpc_calls_refused_by_goaway_are_sent_again() {
    let server = Server::both(ServerConfig::default()).await;
    let (relay_addr, ended) = relay(server.grpc_addr(), 100, true).await;
    let transport = conformance::grpc_transport(&relay_addr.to_string()).await.unwrap();
    let report = conformance::run("relay", common::cases(), &opts(), transport).await;
    assert_survived(&report, ended.load(Ordering::Relaxed), "gRPC");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn http_requests_cut_by_a_keep_alive_close_are_sent_again() {
    let server = Server::both(ServerConfig::default()).await;
    let (relay_addr, ended) = relay(server.http_addr(), 100, false).await;
    let url = format!("http://{relay_addr}");
    let report =
        conformance::run(&url, common::cases(), &opts(), conformance::http_transport(&url)).await;
    assert_survived(&report, ended.load(Ordering::Relaxed), "HTTP");
    server.stop().await;
}
