//! Connection hygiene and the drain, through real sockets (issue 14, items 3 and 4): idle and
//! slow-header connections are closed on both doors, idle sockets cannot starve `/healthz`
//! under a low `ulimit -n`, a half-sent request does not hold up exit, and keep-alive clients
//! lose no request in a drain under load. Each test would fail with `axum::serve` and tonic's
//! own listener, which had none of these limits.
//!
//! The in-process tests run `server::run` on loopback ports with short limits; the tests of
//! process behaviour (file-descriptor limit, SIGTERM) run the real binary under `sh -c 'ulimit
//! -n N; exec versor serve …'`. The long forms, with the issue's numbers, are
//! `scripts/soak/connections.py` (docs/operations.md).

use std::io::{BufRead as _, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::common::Server;
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::TcpStream;
use versor::server::ServerConfig;
use versor::serving::listen::ConnConfig;

/// Both doors with these header-read and idle timeouts (ms) and a drain of 2 s.
fn short(header: u64, idle: u64) -> ServerConfig {
    let conn = ConnConfig {
        header_read_timeout: Duration::from_millis(header),
        idle_timeout: Duration::from_millis(idle),
        drain_timeout: Duration::from_secs(2),
        ..ConnConfig::default()
    };
    ServerConfig { conn, ..ServerConfig::default() }
}

/// Reads (and discards) until the peer closes; the time that took, or `None` if it was still
/// open after `limit`.
async fn closed_within(stream: &mut TcpStream, limit: Duration) -> Option<Duration> {
    let start = Instant::now();
    let mut buf = [0u8; 4096];
    loop {
        let left = limit.checked_sub(start.elapsed())?;
        match tokio::time::timeout(left, stream.read(&mut buf)).await {
            Err(_) => return None,
            Ok(Ok(0) | Err(_)) => return Some(start.elapsed()),
            Ok(Ok(_)) => {}
        }
    }
}

/// One HTTP/1.1 keep-alive request on `stream`; the response head and body as text.
async fn get(stream: &mut TcpStream, path: &str) -> String {
    let req = format!("GET {path} HTTP/1.1\r\nHost: x\r\n\r\n");
    stream.write_all(req.as_bytes()).await.unwrap();
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    // The answers used here are small and carry Content-Length; read until the body is in.
    loop {
        let n = tokio::time::timeout(Duration::from_secs(5), stream.read(&mut buf))
            .await
            .expect("an answer within 5 s")
            .unwrap();
        assert!(n > 0, "closed before answering");
        got.extend_from_slice(&buf[..n]);
        let text = String::from_utf8_lossy(&got).to_string();
        if let Some(end) = text.find("\r\n\r\n") {
            let len = text[..end]
                .lines()
                .find_map(|l| {
                    l.to_ascii_lowercase()
                        .strip_prefix("content-length:")
                        .map(|v| v.trim().parse::<usize>().unwrap())
                })
                .unwrap_or(0);
            if got.len() >= end + 4 + len {
                return text;
            }
        }
    }
}

#[tokio::test]
async fn an_idle_keep_alive_connection_is_closed_after_the_idle_timeout() {
    let server = Server::both(short(5_000, 800)).await;
    let mut s = TcpStream::connect(server.http_addr()).await.unwrap();
    assert!(get(&mut s, "/healthz").await.starts_with("HTTP/1.1 200"));
    let took = closed_within(&mut s, Duration::from_secs(5)).await;
    let took = took.expect("an idle connection must be closed after the idle timeout");
    assert!(took >= Duration::from_millis(600), "closed before the idle timeout: {took:?}");
    server.stop().await;
}

#[tokio::test]
async fn a_connection_in_use_is_not_idle() {
    let server = Server::both(short(5_000, 800)).await;
    let mut s = TcpStream::connect(server.http_addr()).await.unwrap();
    // Requests every 300 ms for 2.4 s: three idle timeouts long, never 800 ms quiet.
    for _ in 0..8 {
        assert!(get(&mut s, "/healthz").await.starts_with("HTTP/1.1 200"));
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
    server.stop().await;
}

#[tokio::test]
async fn a_header_sent_byte_by_byte_is_cut_off_at_the_header_timeout() {
    let server = Server::both(short(1_000, 30_000)).await;
    let mut s = TcpStream::connect(server.http_addr()).await.unwrap();
    s.write_all(b"POST /v1/multiply HTTP/1.1\r\n").await.unwrap();
    let start = Instant::now();
    // A byte every 150 ms keeps the socket busy, so only a header deadline closes it.
    let mut closed = None;
    while start.elapsed() < Duration::from_secs(4) {
        if s.write_all(b"X").await.is_err() {
            closed = Some(start.elapsed());
            break;
        }
        let mut buf = [0u8; 512];
        if let Ok(Ok(0) | Err(_)) =
            tokio::time::timeout(Duration::from_millis(150), s.read(&mut buf)).await
        {
            closed = Some(start.elapsed());
            break;
        }
    }
    let took = closed.expect("a slow header must be cut off at the header-read timeout");
    assert!(took < Duration::from_millis(2_500), "cut off late: {took:?}");
    server.stop().await;
}

#[tokio::test]
async fn a_connection_that_sends_nothing_is_closed_on_both_doors() {
    let server = Server::both(short(700, 30_000)).await;
    for addr in [server.http_addr(), server.grpc_addr()] {
        let mut s = TcpStream::connect(addr).await.unwrap();
        let took = closed_within(&mut s, Duration::from_secs(4)).await;
        assert!(took.is_some(), "a silent connection to {addr} stayed open");
    }
    server.stop().await;
}

#[tokio::test]
async fn an_idle_http2_connection_is_closed_on_the_grpc_door() {
    let server = Server::both(short(700, 1_200)).await;
    let mut s = TcpStream::connect(server.grpc_addr()).await.unwrap();
    // The HTTP/2 preface and an empty SETTINGS frame: a client that connected and made no call.
    s.write_all(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n\x00\x00\x00\x04\x00\x00\x00\x00\x00")
        .await
        .unwrap();
    let took = closed_within(&mut s, Duration::from_secs(5)).await;
    let took = took.expect("an idle HTTP/2 connection must be closed after the idle timeout");
    // Past the header timeout: a connection that has sent its preface is held to the idle rule.
    assert!(took >= Duration::from_millis(1_000), "closed at {took:?}, before the idle timeout");
    server.stop().await;
}

#[tokio::test]
async fn a_grpc_call_keeps_its_connection_and_answers() {
    use tonic_health::pb::HealthCheckRequest;
    use tonic_health::pb::health_client::HealthClient;
    let server = Server::both(short(700, 1_000)).await;
    let mut health = HealthClient::new(server.channel().await);
    // An open Watch stream is a call in flight: its connection is not idle, however quiet.
    let mut watch =
        health.watch(HealthCheckRequest { service: String::new() }).await.unwrap().into_inner();
    assert!(watch.message().await.unwrap().is_some());
    tokio::time::sleep(Duration::from_millis(2_500)).await;
    let reply = health.check(HealthCheckRequest { service: String::new() }).await;
    assert!(reply.is_ok(), "the connection with a stream open was closed: {reply:?}");
    drop(watch);
    server.stop().await;
}

// --- The real binary ---------------------------------------------------------------------

struct Proc {
    child: Child,
    http: SocketAddr,
    log: Arc<Mutex<Vec<String>>>,
}

impl Proc {
    /// `versor serve` on free loopback ports, under `ulimit -n` when given.
    fn spawn(ulimit: Option<u32>, args: &[&str]) -> Proc {
        let script = match ulimit {
            Some(n) => format!("ulimit -n {n} || exit 97; exec \"$0\" \"$@\""),
            None => "exec \"$0\" \"$@\"".to_string(),
        };
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(script)
            .arg(env!("CARGO_BIN_EXE_versor"))
            .args(["serve", "--http-addr", "127.0.0.1:0", "--grpc-addr", "127.0.0.1:0"])
            .arg("--log-json")
            .args(args)
            .env("RUST_LOG", "info")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("sh runs");
        let log = Arc::new(Mutex::new(Vec::new()));
        let (tx, rx) = std::sync::mpsc::channel();
        {
            let log = log.clone();
            let stderr = child.stderr.take().unwrap();
            std::thread::spawn(move || {
                for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
                        let msg = v["fields"]["message"].as_str().unwrap_or("");
                        if msg.ends_with("listening")
                            && msg.starts_with("HTTP")
                            && let Some(a) = v["fields"]["addr"].as_str()
                        {
                            let _ = tx.send(a.parse::<SocketAddr>().unwrap());
                        }
                    }
                    log.lock().unwrap().push(line);
                }
            });
        }
        let http = rx.recv_timeout(Duration::from_secs(30)).unwrap_or_else(|_| {
            let _ = child.kill();
            panic!("versor did not start: {:?}", log.lock().unwrap());
        });
        Proc { child, http, log }
    }

    #[allow(unsafe_code, reason = "a signal to our own child: the one thing std cannot send")]
    fn term(&self) {
        let pid = i32::try_from(self.child.id()).unwrap();
        // SAFETY: kill(2) with the pid of our own child and a valid signal number.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGTERM) }, 0);
    }

    /// Waits up to `limit` for the exit; the time it took and whether it was a success.
    fn wait_exit(&mut self, limit: Duration) -> Option<(Duration, bool)> {
        let start = Instant::now();
        while start.elapsed() < limit {
            if let Some(status) = self.child.try_wait().unwrap() {
                return Some((start.elapsed(), status.success()));
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    fn log_has(&self, text: &str) -> bool {
        self.log.lock().unwrap().iter().any(|l| l.contains(text))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn healthz_answers_with_more_idle_sockets_than_the_fd_limit() {
    // 128 descriptors: the cap is lowered to 64 connections, and 200 idle sockets would
    // exhaust the descriptors of a server that accepted them all and never closed one.
    let server = Proc::spawn(Some(128), &["--max-connections", "10000"]);
    assert!(
        server.log_has("max-connections lowered from 10000 to 64"),
        "no log line about the lowered cap: {:?}",
        server.log.lock().unwrap()
    );
    let mut idle = Vec::new();
    for _ in 0..200 {
        let mut s = TcpStream::connect(server.http).await.unwrap();
        // A completed request makes each one a kept-alive, idle connection.
        let _ = s.write_all(b"GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n").await;
        idle.push(s);
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let client = reqwest::Client::builder().timeout(Duration::from_secs(3)).build().unwrap();
    for _ in 0..5 {
        let start = Instant::now();
        let resp = client.get(format!("http://{}/healthz", server.http)).send().await;
        let resp =
            resp.unwrap_or_else(|e| panic!("/healthz not answered with 200 idle sockets: {e}"));
        assert_eq!(resp.status(), 200);
        assert!(start.elapsed() < Duration::from_secs(2));
    }
    drop(idle);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_half_sent_request_does_not_hold_up_exit_past_the_drain_timeout() {
    // The header timeout is longer than the drain: only the drain deadline can end it.
    let mut server =
        Proc::spawn(None, &["--drain-timeout-secs", "2", "--header-read-timeout-secs", "60"]);
    let mut s = TcpStream::connect(server.http).await.unwrap();
    s.write_all(b"POST /v1/multiply HTTP/1.1\r\nHost: x\r\n").await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    server.term();
    let (took, ok) = server.wait_exit(Duration::from_secs(10)).expect("versor must exit");
    assert!(ok, "exit status not success");
    assert!(took <= Duration::from_secs(3), "exit took {took:?}, beyond drain timeout + 1 s");
    drop(s);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keep_alive_clients_lose_no_request_in_a_drain_under_load() {
    let mut server = Proc::spawn(None, &["--drain-timeout-secs", "5"]);
    let url = format!("http://{}/v1/multiply", server.http);
    let body = r#"{"a":{"w":1,"x":0,"y":0,"z":0},"b":{"w":0,"x":1,"y":0,"z":0}}"#;
    let mut tasks = Vec::new();
    for _ in 0..8 {
        let url = url.clone();
        tasks.push(tokio::spawn(async move {
            let client = reqwest::Client::builder()
                .http1_only()
                .pool_max_idle_per_host(1)
                .timeout(Duration::from_secs(10))
                .build()
                .unwrap();
            let (mut sent, mut answered, mut closes, mut lost) = (0u64, 0u64, 0u64, Vec::new());
            let start = Instant::now();
            while start.elapsed() < Duration::from_secs(15) {
                let r = client
                    .post(&url)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .await;
                match r {
                    // The listener is closed: nothing was sent, the client would go elsewhere.
                    Err(e) if e.is_connect() => break,
                    Err(e) => {
                        sent += 1;
                        lost.push(e.to_string());
                        break;
                    }
                    Ok(resp) => {
                        sent += 1;
                        let close = resp.headers().get("connection").is_some_and(|v| v == "close");
                        if resp.status() == 200 && resp.bytes().await.is_ok() {
                            answered += 1;
                        } else {
                            lost.push("no complete 200".into());
                        }
                        closes += u64::from(close);
                    }
                }
            }
            (sent, answered, closes, lost)
        }));
    }
    tokio::time::sleep(Duration::from_millis(800)).await;
    server.term();
    let (mut sent, mut answered, mut closes, mut lost) = (0, 0, 0, Vec::new());
    for t in tasks {
        let (s, a, c, l) = t.await.unwrap();
        sent += s;
        answered += a;
        closes += c;
        lost.extend(l);
    }
    let (took, ok) = server.wait_exit(Duration::from_secs(10)).expect("versor must exit");
    assert!(ok);
    assert!(answered >= 100, "too little load to judge: {answered} answers");
    assert!(lost.is_empty(), "{} of {sent} requests lost in the drain: {lost:?}", lost.len());
    assert_eq!(sent, answered);
    assert!(closes >= 1, "no answer carried Connection: close during the drain");
    assert!(took < Duration::from_secs(5), "the drain waited for idle clients: {took:?}");
    // Every answer has its JSON access line, none lost at the exit (the binary formats them
    // itself: src/observe/access.rs). The log reader may still be catching up.
    let access_200 = || {
        let log = server.log.lock().unwrap();
        let mut n = 0u64;
        for line in log.iter() {
            let v: serde_json::Value = serde_json::from_str(line)
                .unwrap_or_else(|e| panic!("a log line that is not JSON ({e}): {line}"));
            if v["target"] == "versor::access" {
                let f = &v["fields"];
                assert_eq!(f["door"], "http", "{line}");
                assert!(f["request_id"].as_str().is_some_and(|id| id.len() == 36), "{line}");
                assert!(f["duration_ms"].as_f64().is_some_and(|d| d >= 0.0), "{line}");
                if f["path"] == "/v1/multiply" && f["status"] == 200 && f["code"] == "ok" {
                    n += 1;
                }
            }
        }
        n
    };
    let start = Instant::now();
    while access_200() < answered && start.elapsed() < Duration::from_secs(5) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(access_200(), answered, "access lines of 200s");
}
