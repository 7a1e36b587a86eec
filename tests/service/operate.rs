//! Operating versor, through real sockets: the metrics move for each outcome on both doors,
//! request ids, the access log line, bearer tokens on both doors, and the configuration file's
//! precedence (the real binary).

use std::collections::BTreeMap;
use std::io::Write as _;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use crate::common::Server;
use serde_json::{Value, json};
use tokio::net::TcpListener;
use tonic::Code;
use tonic_types::StatusExt as _;

use versor::auth::{Auth, Tokens};
use versor::grpc::{GrpcConfig, pb};
use versor::http::HttpConfig;
use versor::server::ServerConfig;

fn q(w: f64, x: f64, y: f64, z: f64) -> Option<pb::Quaternion> {
    Some(pb::Quaternion { w, x, y, z })
}

/// One sample of a Prometheus text exposition: the value of `name` with exactly these labels
/// among its own (others ignored), 0 when absent.
pub(crate) fn sample(text: &str, name: &str, labels: &[(&str, &str)]) -> f64 {
    for line in text.lines().filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let (series, value) = line.rsplit_once(' ').unwrap();
        let (n, rest) = series.split_once('{').unwrap_or((series, "}"));
        if n != name {
            continue;
        }
        let got: BTreeMap<&str, &str> = rest
            .trim_end_matches('}')
            .split(',')
            .filter(|kv| !kv.is_empty())
            .map(|kv| {
                let (k, v) = kv.split_once('=').unwrap();
                (k, v.trim_matches('"'))
            })
            .collect();
        if labels.iter().all(|(k, v)| got.get(k) == Some(v)) {
            return value.parse().unwrap();
        }
    }
    0.0
}

/// A sample line's series (its name and labels, without the value); a comment line whole.
fn series_of(line: &str) -> &str {
    if line.starts_with('#') { line } else { line.rsplit_once(' ').map_or(line, |(s, _)| s) }
}

pub(crate) async fn scrape(server: &Server) -> String {
    let resp = reqwest::get(server.url("/metrics")).await.unwrap();
    assert_eq!(resp.status(), 200);
    let ct = resp.headers()["content-type"].to_str().unwrap().to_owned();
    assert!(ct.starts_with("text/plain; version=0.0.4"), "{ct}");
    resp.text().await.unwrap()
}

pub(crate) fn requests(text: &str, door: &str, op: &str, code: &str) -> f64 {
    sample(text, "versor_requests_total", &[("door", door), ("op", op), ("code", code)])
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn counters_move_for_each_outcome_on_both_doors() {
    let server = Server::both(ServerConfig::default()).await;
    let http = reqwest::Client::new();
    let mut grpc = server.client().await;
    let before = scrape(&server).await;

    // ok, and a 4xx with its code, on HTTP
    for _ in 0..3 {
        let r = http
            .post(server.url("/v1/multiply"))
            .json(&json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200);
    }
    let r = http
        .post(server.url("/v1/to_matrix"))
        .json(&json!({"q": {"w": 0, "x": 0, "y": 0, "z": 0}}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    // ok and INVALID_ARGUMENT on gRPC
    grpc.multiply(pb::MultiplyRequest { a: q(1.0, 0.0, 0.0, 0.0), b: q(0.0, 1.0, 0.0, 0.0) })
        .await
        .unwrap();
    grpc.multiply(pb::MultiplyRequest { a: q(1.0, 0.0, 0.0, 0.0), b: q(0.0, 1.0, 0.0, 0.0) })
        .await
        .unwrap();
    let st = grpc.to_matrix(pb::ToMatrixRequest { q: q(0.0, 0.0, 0.0, 0.0) }).await.unwrap_err();
    assert_eq!(st.code(), Code::InvalidArgument);
    // A batch of 3 on HTTP and of 2 on gRPC, seen in the items histogram.
    let r = http
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "quaternion", "to": "matrix", "data": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    grpc.convert(pb::ConvertRequest {
        from: pb::Representation::Quaternion.into(),
        to: pb::Representation::Matrix.into(),
        data: vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        ..Default::default()
    })
    .await
    .unwrap();

    let after = scrape(&server).await;
    let items = |t: &str, door: &str, what: &str| {
        sample(t, &format!("versor_batch_items_{what}"), &[("door", door), ("op", "convert")])
    };
    assert!(items(&after, "http", "count") - items(&before, "http", "count") >= 1.0, "{after}");
    assert!(items(&after, "http", "sum") - items(&before, "http", "sum") >= 3.0, "{after}");
    assert!(items(&after, "grpc", "sum") - items(&before, "grpc", "sum") >= 2.0, "{after}");
    let moved = |door: &str, op: &str, code: &str| {
        requests(&after, door, op, code) - requests(&before, door, op, code)
    };
    // Other tests of this binary may run at once, so "at least".
    assert!(moved("http", "multiply", "ok") >= 3.0, "{after}");
    assert!(moved("http", "to_matrix", "invalid_quaternion") >= 1.0, "{after}");
    assert!(moved("grpc", "multiply", "ok") >= 2.0, "{after}");
    assert!(moved("grpc", "to_matrix", "invalid_quaternion") >= 1.0, "{after}");
    let count = |t: &str, door: &str| {
        sample(t, "versor_request_duration_seconds_count", &[("door", door), ("op", "multiply")])
    };
    assert!(count(&after, "http") - count(&before, "http") >= 3.0);
    assert!(count(&after, "grpc") - count(&before, "grpc") >= 2.0);
    // The build is described, and a bucketed histogram (not a summary) is exported.
    assert_eq!(sample(&after, "versor_build_info", &[("version", env!("CARGO_PKG_VERSION"))]), 1.0);
    assert!(after.contains("versor_request_duration_seconds_bucket{"), "{after}");
    assert!(after.contains("# TYPE versor_requests_total counter"));
    server.stop_unchecked().await;

    // Shed: a server that admits no operation at all.
    let shedding = Server::both(ServerConfig {
        http: HttpConfig { max_concurrency: 0, ..HttpConfig::default() },
        ..ServerConfig::default()
    })
    .await;
    let before = scrape(&shedding).await;
    let r = http
        .post(shedding.url("/v1/multiply"))
        .json(
            &json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}}),
        )
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 503);
    let after = scrape(&shedding).await;
    assert!(
        requests(&after, "http", "multiply", "overloaded")
            - requests(&before, "http", "multiply", "overloaded")
            >= 1.0
    );
    let shed = |t: &str| sample(t, "versor_shed_requests_total", &[("door", "http")]);
    assert!(shed(&after) - shed(&before) >= 1.0, "{after}");
    // Client-chosen paths do not make series of their own. Only the series are searched, not
    // their values: the registry is the process's, and its sums of every test's bytes and
    // seconds may hold these digits.
    let _ = http.get(shedding.url("/no/such/path/4711")).send().await.unwrap();
    let text = scrape(&shedding).await;
    assert!(!text.lines().any(|l| series_of(l).contains("4711")), "{text}");
    shedding.stop_unchecked().await;
}

fn is_uuid_v7(id: &str) -> bool {
    id.len() == 36 && id.as_bytes()[14] == b'7' && uuid_like(id)
}

fn uuid_like(id: &str) -> bool {
    id.chars()
        .enumerate()
        .all(|(i, c)| if [8, 13, 18, 23].contains(&i) { c == '-' } else { c.is_ascii_hexdigit() })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn request_ids_are_uuid_v7_or_the_clients_own_when_sane() {
    let server = Server::both(ServerConfig::default()).await;
    let http = reqwest::Client::new();
    let get = |id: Option<String>| {
        let mut r = http.get(server.url("/healthz"));
        if let Some(id) = id {
            r = r.header("x-request-id", id);
        }
        r.send()
    };
    let a = get(None).await.unwrap().headers()["x-request-id"].to_str().unwrap().to_owned();
    let b = get(None).await.unwrap().headers()["x-request-id"].to_str().unwrap().to_owned();
    assert!(is_uuid_v7(&a) && is_uuid_v7(&b) && a != b, "{a} {b}");
    let own = "order-42.retry:1";
    let r = get(Some(own.into())).await.unwrap();
    assert_eq!(r.headers()["x-request-id"], own);
    // An 8 KB id, or one with a space, is replaced, not echoed.
    for bad in ["x".repeat(8192), "two words".to_owned()] {
        let r = get(Some(bad.clone())).await.unwrap();
        let id = r.headers()["x-request-id"].to_str().unwrap();
        assert!(is_uuid_v7(id), "{id}");
    }

    // gRPC: sent back as metadata, the client's own when sane.
    let mut grpc = server.client().await;
    let call = |id: Option<&str>| {
        let mut req = tonic::Request::new(pb::NormRequest { q: q(1.0, 2.0, 2.0, 4.0) });
        if let Some(id) = id {
            req.metadata_mut().insert("x-request-id", id.parse().unwrap());
        }
        req
    };
    let r = grpc.norm(call(None)).await.unwrap();
    let id = r.metadata().get("x-request-id").unwrap().to_str().unwrap();
    assert!(is_uuid_v7(id), "{id}");
    let r = grpc.norm(call(Some(own))).await.unwrap();
    assert_eq!(r.metadata().get("x-request-id").unwrap(), own);
    let long = "y".repeat(4000);
    let r = grpc.norm(call(Some(&long))).await.unwrap();
    assert!(is_uuid_v7(r.metadata().get("x-request-id").unwrap().to_str().unwrap()));
    // An error answer carries it too.
    let st = grpc.norm(call(Some(own)).map(|_| pb::NormRequest { q: None })).await.unwrap_err();
    assert_eq!(st.metadata().get("x-request-id").unwrap(), own);
    server.stop_unchecked().await;
}

/// Everything the process logs, as JSON lines, for the access-log test.
#[derive(Clone, Default)]
struct Captured(Arc<Mutex<Vec<u8>>>);

impl std::io::Write for Captured {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn captured_log() -> &'static Captured {
    static LOG: OnceLock<Captured> = OnceLock::new();
    LOG.get_or_init(|| {
        let log = Captured::default();
        let writer = log.clone();
        tracing_subscriber::fmt()
            .json()
            .with_env_filter("versor::access=info")
            .with_writer(move || writer.clone())
            .init();
        log
    })
}

/// Whether a line with this request id has been logged (a cheap test before [`access_lines`]).
fn logged(request_id: &str) -> bool {
    let log = captured_log().0.lock().unwrap();
    let needle = format!("\"request_id\":\"{request_id}\"");
    String::from_utf8_lossy(&log).contains(&needle)
}

fn access_lines(request_id: &str) -> Vec<Value> {
    let bytes = captured_log().0.lock().unwrap().clone();
    String::from_utf8(bytes)
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .filter(|v| v["fields"]["request_id"] == request_id)
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_access_line_per_request_on_both_doors() {
    captured_log();
    let server = Server::both(ServerConfig::default()).await;
    let trace = "4bf92f3577b34da6a3ce929d0e0e4736";
    let traceparent = format!("00-{trace}-00f067aa0ba902b7-01");
    let r = reqwest::Client::new()
        .post(server.url("/v1/to_matrix"))
        .header("x-request-id", "access-http-1")
        .header("traceparent", &traceparent)
        .json(&json!({"q": {"w": 0, "x": 0, "y": 0, "z": 0}}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 422);
    // A successful answer is counted too, to the byte.
    let r = reqwest::Client::new()
        .post(server.url("/v1/norm"))
        .header("x-request-id", "access-http-2")
        .json(&json!({"q": {"w": 1, "x": 2, "y": 2, "z": 4}}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let answer_length = r.bytes().await.unwrap().len() as u64;
    let mut grpc = server.client().await;
    let mut req = tonic::Request::new(pb::NormRequest { q: q(1.0, 2.0, 2.0, 4.0) });
    req.metadata_mut().insert("x-request-id", "access-grpc-1".parse().unwrap());
    req.metadata_mut().insert("traceparent", traceparent.parse().unwrap());
    grpc.norm(req).await.unwrap();
    // The gRPC line is written when the answer's body ends, just after the client has it: wait
    // for each request's line (10 s at most; the log holds every test's requests).
    let deadline = Instant::now() + Duration::from_secs(10);
    while !["access-http-1", "access-http-2", "access-grpc-1"].iter().all(|id| logged(id))
        && Instant::now() < deadline
    {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }

    let lines = access_lines("access-http-1");
    assert_eq!(lines.len(), 1, "{lines:?}");
    let f = &lines[0]["fields"];
    assert_eq!(lines[0]["level"], "INFO");
    assert_eq!(lines[0]["target"], "versor::access");
    assert!(lines[0]["timestamp"].is_string());
    assert_eq!((f["door"].as_str(), f["method"].as_str()), (Some("http"), Some("POST")));
    assert_eq!(f["path"], "/v1/to_matrix");
    assert_eq!(f["status"], 422);
    assert_eq!(f["code"], "invalid_quaternion");
    assert_eq!(f["trace_id"], trace);
    assert!(f["bytes_in"].as_u64().unwrap() > 0 && f["bytes_out"].as_u64().unwrap() > 0);
    assert!(f["duration_ms"].as_f64().unwrap() >= 0.0);
    assert!(f["peer"].as_str().unwrap().starts_with("127.0.0.1:"), "{f}");

    let lines = access_lines("access-http-2");
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert_eq!(lines[0]["fields"]["status"], 200);
    assert_eq!(lines[0]["fields"]["bytes_out"].as_u64(), Some(answer_length), "{}", lines[0]);

    let lines = access_lines("access-grpc-1");
    assert_eq!(lines.len(), 1, "{lines:?}");
    let f = &lines[0]["fields"];
    assert_eq!(f["door"], "grpc");
    assert_eq!(f["path"], "/versor.v1.VersorService/Norm");
    assert_eq!((f["status"].as_u64(), f["code"].as_str()), (Some(0), Some("ok")));
    assert_eq!(f["trace_id"], trace);
    assert!(f["peer"].as_str().unwrap().starts_with("127.0.0.1:"), "{f}");
    assert!(f["bytes_in"].as_u64().unwrap() > 0 && f["bytes_out"].as_u64().unwrap() > 0);
    server.stop_unchecked().await;
}

fn auth(tokens: &str, metrics_public: bool) -> Auth {
    Auth { tokens: Some(Arc::new(Tokens::parse(tokens).unwrap())), metrics_public }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bearer_tokens_on_both_doors() {
    // The second token is kept hashed: the file holds only sha256("hashed-token").
    let digest = {
        use std::fmt::Write as _;
        let mut s = String::new();
        for b in sha256(b"hashed-token") {
            let _ = write!(s, "{b:02x}");
        }
        s
    };
    let tokens = format!("plain-token\nsha256:{digest}\n");
    let config = ServerConfig {
        http: HttpConfig { auth: auth(&tokens, false), ..HttpConfig::default() },
        grpc: GrpcConfig { auth: auth(&tokens, false), ..GrpcConfig::default() },
        ..ServerConfig::default()
    };
    let server = Server::both(config).await;
    let http = reqwest::Client::new();
    let body =
        json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}});
    let post = |token: Option<&str>| {
        let mut r = http.post(server.url("/v1/multiply")).json(&body);
        if let Some(t) = token {
            r = r.header("authorization", t);
        }
        r.send()
    };
    for bad in [None, Some("Bearer wrong"), Some("Bearer plain-toke"), Some("Basic plain-token")] {
        let r = post(bad).await.unwrap();
        assert_eq!(r.status(), 401, "{bad:?}");
        assert_eq!(r.headers()["www-authenticate"], "Bearer");
        assert_eq!(r.headers()["content-type"], "application/problem+json");
        let p: Value = r.json().await.unwrap();
        assert_eq!(p["code"], "unauthenticated");
    }
    assert_eq!(post(Some("Bearer plain-token")).await.unwrap().status(), 200);
    assert_eq!(post(Some("Bearer hashed-token")).await.unwrap().status(), 200);
    // Probes need no token; /metrics does unless made public.
    assert_eq!(http.get(server.url("/healthz")).send().await.unwrap().status(), 200);
    assert_eq!(http.get(server.url("/readyz")).send().await.unwrap().status(), 200);
    assert_eq!(http.get(server.url("/metrics")).send().await.unwrap().status(), 401);

    let mut grpc = server.client().await;
    let call = |token: Option<&str>| {
        let mut req = tonic::Request::new(pb::NormRequest { q: q(1.0, 2.0, 2.0, 4.0) });
        if let Some(t) = token {
            req.metadata_mut().insert("authorization", t.parse().unwrap());
        }
        req
    };
    for bad in [None, Some("Bearer wrong")] {
        let st = grpc.norm(call(bad)).await.unwrap_err();
        assert_eq!(st.code(), Code::Unauthenticated, "{bad:?}");
        assert_eq!(st.get_details_error_info().unwrap().reason, "unauthenticated");
    }
    let ok = grpc.norm(call(Some("Bearer hashed-token"))).await.unwrap().into_inner();
    assert_eq!(ok.norm, 5.0);
    // gRPC health is exempt.
    let channel = server.channel().await;
    let health = tonic_health::pb::health_client::HealthClient::new(channel)
        .check(tonic_health::pb::HealthCheckRequest { service: String::new() })
        .await
        .unwrap();
    assert_eq!(health.into_inner().status, 1);
    server.stop_unchecked().await;

    let public = Server::both(ServerConfig {
        http: HttpConfig { auth: auth("t", true), ..HttpConfig::default() },
        ..ServerConfig::default()
    })
    .await;
    assert_eq!(http.get(public.url("/metrics")).send().await.unwrap().status(), 200);
    let r = http.post(public.url("/v1/multiply")).json(&body).send().await.unwrap();
    assert_eq!(r.status(), 401);
    public.stop_unchecked().await;
}

/// A browser's preflight carries no token, and a page must be able to read a 401: with both
/// CORS and tokens on, the preflight is answered without one and the 401 has CORS headers.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cors_preflight_needs_no_token_and_a_401_is_readable_cross_origin() {
    let origin = "http://127.0.0.1:9";
    let server = Server::both(ServerConfig {
        http: HttpConfig {
            auth: auth("t0ken", false),
            cors_allow_origins: vec![origin.to_owned()],
            ..HttpConfig::default()
        },
        ..ServerConfig::default()
    })
    .await;
    let http = reqwest::Client::new();
    let pre = http
        .request(reqwest::Method::OPTIONS, server.url("/v1/multiply"))
        .header("origin", origin)
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "authorization,content-type")
        .send()
        .await
        .unwrap();
    assert!(pre.status().is_success(), "{}", pre.status());
    assert_eq!(pre.headers()["access-control-allow-origin"], origin);
    let body =
        json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}});
    let r = http
        .post(server.url("/v1/multiply"))
        .header("origin", origin)
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    assert_eq!(r.headers()["access-control-allow-origin"], origin);
    let r = http
        .post(server.url("/v1/multiply"))
        .header("origin", "http://127.0.0.1:10")
        .header("authorization", "Bearer t0ken")
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(r.headers().get("access-control-allow-origin").is_none());
    server.stop_unchecked().await;
}

fn sha256(data: &[u8]) -> [u8; 32] {
    use sha2::Digest as _;
    sha2::Sha256::digest(data).into()
}

/// A loopback port that was free a moment ago.
fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The binary, started with these arguments and environment, and killed when dropped.
struct Binary(std::process::Child);

impl Drop for Binary {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn start_binary(args: &[&str], env: &[(&str, &str)]) -> Binary {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_versor"));
    cmd.args(args).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null());
    for var in ["VERSOR_HTTP_ADDR", "VERSOR_GRPC_ADDR", "VERSOR_MAX_CONCURRENCY", "VERSOR_CONFIG"] {
        cmd.env_remove(var);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    Binary(cmd.spawn().unwrap())
}

async fn wait_healthy(port: u16) -> bool {
    for _ in 0..200 {
        if let Ok(r) = reqwest::get(format!("http://127.0.0.1:{port}/healthz")).await {
            return r.status() == 200;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    false
}

async fn multiply_status(port: u16) -> u16 {
    reqwest::Client::new()
        .post(format!("http://127.0.0.1:{port}/v1/multiply"))
        .json(
            &json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}}),
        )
        .send()
        .await
        .unwrap()
        .status()
        .as_u16()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn config_file_precedence_is_flags_then_env_then_file() {
    let (file_port, env_port, flag_port) = (free_port(), free_port(), free_port());
    let dir = std::env::temp_dir().join(format!("versor-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("versor.toml");
    let mut f = std::fs::File::create(&path).unwrap();
    // Underscores and dashes both name a flag.
    writeln!(f, "http_addr = \"127.0.0.1:{file_port}\"").unwrap();
    writeln!(f, "grpc-addr = \"127.0.0.1:{}\"", free_port()).unwrap();
    writeln!(f, "max_concurrency = 0").unwrap();
    drop(f);
    let config = path.to_str().unwrap();

    // The file alone: its address, and its max_concurrency of 0 sheds every operation.
    {
        let _server = start_binary(&["serve", "--config", config], &[]);
        assert!(wait_healthy(file_port).await, "the file's http_addr is used");
        assert_eq!(multiply_status(file_port).await, 503);
    }
    // The environment beats the file; the file still fills the rest.
    {
        let env_addr = format!("127.0.0.1:{env_port}");
        let _server = start_binary(&["--config", config], &[("VERSOR_HTTP_ADDR", &env_addr)]);
        assert!(wait_healthy(env_port).await, "the environment's http_addr is used");
        assert!(reqwest::get(format!("http://127.0.0.1:{file_port}/healthz")).await.is_err());
        assert_eq!(multiply_status(env_port).await, 503);
    }
    // A flag beats both.
    {
        let env_addr = format!("127.0.0.1:{env_port}");
        let flag_addr = format!("127.0.0.1:{flag_port}");
        let _server = start_binary(
            &["serve", "--config", config, "--http-addr", &flag_addr, "--max-concurrency", "8"],
            &[("VERSOR_HTTP_ADDR", &env_addr), ("VERSOR_CONFIG", "/nonexistent")],
        );
        assert!(wait_healthy(flag_port).await, "the flag's http_addr is used");
        assert_eq!(multiply_status(flag_port).await, 200);
    }
    // An unknown key is refused, as an unknown flag is.
    std::fs::write(&path, "no_such_setting = 1\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["serve", "--config", config])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no_such_setting"));
    let _ = std::fs::remove_dir_all(&dir);
}

mod otlp_receiver {
    use opentelemetry_proto::tonic::collector::trace::v1::trace_service_server::{
        TraceService, TraceServiceServer,
    };
    use opentelemetry_proto::tonic::collector::trace::v1::{
        ExportTraceServiceRequest, ExportTraceServiceResponse,
    };
    use opentelemetry_proto::tonic::trace::v1::Span;
    use tokio::sync::mpsc;

    /// The collector's TraceService, as an OpenTelemetry collector serves it: every span
    /// received is passed on to the test.
    pub(super) struct Receiver(pub mpsc::UnboundedSender<Span>);

    #[tonic::async_trait]
    impl TraceService for Receiver {
        async fn export(
            &self,
            request: tonic::Request<ExportTraceServiceRequest>,
        ) -> Result<tonic::Response<ExportTraceServiceResponse>, tonic::Status> {
            for rs in request.into_inner().resource_spans {
                let service = rs.resource.iter().flat_map(|r| &r.attributes).any(|kv| {
                    kv.key == "service.name" && format!("{:?}", kv.value).contains("versor")
                });
                assert!(service, "the resource names the service");
                for ss in rs.scope_spans {
                    for span in ss.spans {
                        let _ = self.0.send(span);
                    }
                }
            }
            Ok(tonic::Response::new(ExportTraceServiceResponse { partial_success: None }))
        }
    }

    pub(super) fn server(tx: mpsc::UnboundedSender<Span>) -> TraceServiceServer<Receiver> {
        TraceServiceServer::new(Receiver(tx))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn spans_reach_an_otlp_receiver_with_the_callers_trace() {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (tx, mut spans) = tokio::sync::mpsc::unbounded_channel();
    tokio::spawn(
        tonic::transport::Server::builder()
            .add_service(otlp_receiver::server(tx))
            .serve_with_incoming(tonic::transport::server::TcpIncoming::from(listener)),
    );
    versor::observe::otlp::install(&format!("http://{addr}")).unwrap();

    let server = Server::both(ServerConfig::default()).await;
    let trace_hex = "0af7651916cd43dd8448eb211c80319c";
    let parent_hex = "b7ad6b7169203331";
    let traceparent = format!("00-{trace_hex}-{parent_hex}-01");
    let r = reqwest::Client::new()
        .post(server.url("/v1/multiply"))
        .header("traceparent", &traceparent)
        .json(
            &json!({"a": {"w": 1, "x": 0, "y": 0, "z": 0}, "b": {"w": 0, "x": 1, "y": 0, "z": 0}}),
        )
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let mut grpc = server.client().await;
    let mut req = tonic::Request::new(pb::NormRequest { q: q(1.0, 2.0, 2.0, 4.0) });
    req.metadata_mut().insert("traceparent", traceparent.parse().unwrap());
    grpc.norm(req).await.unwrap();
    // Not sampled by the caller: no span.
    let mut req = tonic::Request::new(pb::NormRequest { q: q(1.0, 2.0, 2.0, 4.0) });
    let unsampled = "00-1af7651916cd43dd8448eb211c80319c-b7ad6b7169203331-00";
    req.metadata_mut().insert("traceparent", unsampled.parse().unwrap());
    grpc.norm(req).await.unwrap();

    let hex = |b: &[u8]| b.iter().map(|x| format!("{x:02x}")).collect::<String>();
    let mut names = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    while names.len() < 2 {
        let span = tokio::time::timeout_at(deadline, spans.recv())
            .await
            .expect("the spans arrive within 10 s")
            .unwrap();
        assert_ne!(hex(&span.trace_id), "1af7651916cd43dd8448eb211c80319c", "unsampled");
        if hex(&span.trace_id) != trace_hex {
            continue; // another test's request
        }
        assert_eq!(hex(&span.parent_span_id), parent_hex);
        assert_eq!(span.span_id.len(), 8);
        assert!(span.end_time_unix_nano >= span.start_time_unix_nano);
        assert_eq!(span.kind, 2, "SPAN_KIND_SERVER");
        names.push(span.name);
    }
    names.sort();
    assert_eq!(names, ["POST /v1/multiply", "versor.v1.VersorService/Norm"]);
    server.stop_unchecked().await;
}
