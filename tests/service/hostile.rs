//! Hostile and heavy traffic on the request side (issue 14), against the real servers on
//! loopback ports: answers that would be huge (amplification), error answers that would echo
//! a huge input, the memory budget and concurrency limit shedding on both doors, refused large
//! bodies answered without a reset, a stalled body, `Expect: 100-continue` over the limit.
//! Every test is bounded in time and size and fails without the limit it checks.

use std::net::SocketAddr;
use std::time::Duration;

use crate::common::Server;
use reqwest::StatusCode;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;
use tonic::Code;
use tonic_types::StatusExt;

use versor::grpc::{GrpcConfig, pb};
use versor::http::HttpConfig;
use versor::ops::Limits;
use versor::server::ServerConfig;
use versor::serving::compute::{Compute, ComputeConfig};

/// Both doors of one `server::run`, sharing one compute pool and budget as `versor serve` does.
async fn start(http: HttpConfig) -> Server {
    let grpc =
        GrpcConfig { limits: http.limits, compute: http.compute.clone(), ..GrpcConfig::default() };
    Server::both(ServerConfig { http, grpc, ..ServerConfig::default() }).await
}

fn limits(max_response_bytes: usize) -> Limits {
    Limits { max_response_bytes, ..Limits::default() }
}

/// The status, headers and problem+json body of an error answer.
async fn problem(resp: reqwest::Response) -> (StatusCode, reqwest::header::HeaderMap, Value) {
    let status = resp.status();
    let headers = resp.headers().clone();
    assert_eq!(
        headers.get("content-type").and_then(|v| v.to_str().ok()),
        Some("application/problem+json")
    );
    (status, headers, resp.json().await.unwrap())
}

fn info(st: &tonic::Status) -> tonic_types::ErrorInfo {
    st.get_details_error_info().unwrap_or_else(|| panic!("no ErrorInfo in {st:?}"))
}

/// The bytes of the headers (trailers) a status travels in, as a client receives them.
fn trailer_bytes(st: &tonic::Status) -> usize {
    let resp = st.clone().into_http::<tonic::body::Body>();
    resp.headers().iter().map(|(k, v)| k.as_str().len() + v.len()).sum()
}

fn quaternions(n: usize) -> Vec<f64> {
    (0..n).flat_map(|_| [1.0, 0.0, 0.0, 0.0]).collect()
}

fn q1() -> serde_json::Value {
    json!({"w": 1, "x": 0, "y": 0, "z": 0})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn answers_are_bounded_before_they_are_computed_on_both_doors() {
    // 64 MiB (the default) for random; 10 kB for the batches, so the batches stay small.
    let server = start(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    // 30 bytes asking for a gigabyte.
    let resp = client
        .post(server.url("/v1/random"))
        .json(&json!({"seed": 7, "count": 10_000_000}))
        .send()
        .await
        .unwrap();
    let (status, _, body) = problem(resp).await;
    assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE, "{body}");
    assert_eq!(
        (body["code"].as_str(), body["field"].as_str()),
        (Some("batch_too_large"), Some("count"))
    );
    let mut grpc = server.client().await;
    let st = grpc.random(pb::RandomRequest { seed: 7, count: Some(3_000_000) }).await.unwrap_err();
    assert_eq!(st.code(), Code::ResourceExhausted, "{st:?}");
    assert_eq!(info(&st).reason, "batch_too_large");
    // A count under the bound is served, on both doors.
    let ok = grpc.random(pb::RandomRequest { seed: 7, count: Some(1000) }).await.unwrap();
    assert_eq!(ok.into_inner().quaternions.len(), 1000);
    server.stop_unchecked().await;

    let server = start(HttpConfig { limits: limits(10_000), ..HttpConfig::default() }).await;
    // 100 quaternions to 100 matrices: 900 numbers, over 10 kB of JSON.
    let data = quaternions(100);
    let resp = client
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "quaternion", "to": "matrix", "data": data}))
        .send()
        .await
        .unwrap();
    let (status, _, body) = problem(resp).await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::PAYLOAD_TOO_LARGE, Some("batch_too_large"))
    );
    for (op, body) in [
        ("compose", json!({"a": quaternions(100), "b": quaternions(1)})),
        ("rotate_vectors", json!({"quaternions": quaternions(1), "vectors": vec![1.0; 600]})),
        // 100 query times or steps of a few bytes each, 100 quaternion objects out.
        (
            "interpolate",
            json!({"times": [0, 1], "quaternions": [q1(), q1()], "query_times": vec![0.5; 100]}),
        ),
        (
            "spline",
            json!({"times": [0, 1], "quaternions": [q1(), q1()], "query_times": vec![0.5; 100]}),
        ),
        (
            "integrate",
            json!({"q0": q1(), "angular_velocities": vec![[0, 0, 1]; 100], "dt": vec![0.01; 100]}),
        ),
    ] {
        let resp = client.post(server.url(&format!("/v1/{op}"))).json(&body).send().await.unwrap();
        assert_eq!(resp.status(), StatusCode::PAYLOAD_TOO_LARGE, "{op}");
    }
    // Over gRPC a matrix is 72 bytes of packed doubles, not up to 225 of JSON: 150 of them
    // (10,800 bytes) are over the bound.
    let mut grpc = server.client().await;
    let st = grpc
        .convert(pb::ConvertRequest {
            from: pb::Representation::Quaternion.into(),
            to: pb::Representation::Matrix.into(),
            data: quaternions(150),
            ..Default::default()
        })
        .await
        .unwrap_err();
    assert_eq!(
        (st.code(), info(&st).reason.as_str()),
        (Code::ResourceExhausted, "batch_too_large")
    );
    // Ten items are well under it.
    let resp = client
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "quaternion", "to": "matrix", "data": quaternions(10)}))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    server.stop_unchecked().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn error_answers_do_not_echo_huge_inputs() {
    let server = start(HttpConfig::default()).await;
    let key = "k".repeat(1_000_000);
    let body = format!(r#"{{"q": {{"w": 1, "x": 0, "y": 0, "z": 0}}, "{key}": 1}}"#);
    let resp = reqwest::Client::new()
        .post(server.url("/v1/norm"))
        .header("content-type", "application/json")
        .body(body)
        .send()
        .await
        .unwrap();
    let status = resp.status();
    let text = resp.text().await.unwrap();
    assert_eq!(status, StatusCode::BAD_REQUEST, "{}", &text[..200.min(text.len())]);
    assert!(text.len() < 2048, "a {}-byte error answer", text.len());
    let body: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(body["code"], "malformed_request");

    // A 5,000-character Euler sequence over gRPC: a typed error whose trailers fit in the
    // 16 KiB a grpc-core client accepts.
    let mut grpc = server.client().await;
    let seq = "xyz".repeat(5000 / 3 + 1);
    let st = grpc
        .to_euler(pb::ToEulerRequest {
            q: Some(pb::Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }),
            seq: seq.clone(),
            degrees: Some(false),
        })
        .await
        .unwrap_err();
    assert_eq!(st.code(), Code::InvalidArgument, "{:?}", st.code());
    assert_eq!(info(&st).reason, "invalid_euler_sequence");
    let bytes = trailer_bytes(&st);
    assert!(bytes < 4096, "{bytes} bytes of trailers");
    // And over HTTP.
    let resp = reqwest::Client::new()
        .post(server.url("/v1/from_euler"))
        .json(&json!({"seq": seq, "angles": [0, 0, 0]}))
        .send()
        .await
        .unwrap();
    let (status, _, body) = problem(resp).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(body.to_string().len() < 2048, "{}", body.to_string().len());
    server.stop_unchecked().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_memory_budget_and_the_concurrency_limit_shed_on_both_doors() {
    let compute = Compute::new(ComputeConfig {
        max_inflight_bytes: 1 << 20,
        max_concurrency: 4,
        ..ComputeConfig::default()
    });
    let server = start(HttpConfig { compute: compute.clone(), ..HttpConfig::default() }).await;
    let client = reqwest::Client::new();
    let norm = json!({"q": q1()});
    let mut grpc = server.client().await;
    let norm_pb = || pb::NormRequest { q: Some(pb::Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }) };

    // Other calls hold all of the budget but a few bytes.
    let held = compute.admit((1 << 20) - 8).unwrap();
    let resp = client.post(server.url("/v1/norm")).json(&norm).send().await.unwrap();
    let (status, headers, body) = problem(resp).await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::SERVICE_UNAVAILABLE, Some("overloaded"))
    );
    assert_eq!(headers.get("retry-after").and_then(|v| v.to_str().ok()), Some("1"));
    let st = grpc.norm(norm_pb()).await.unwrap_err();
    assert_eq!((st.code(), info(&st).reason.as_str()), (Code::Unavailable, "overloaded"));
    assert!(st.get_details_retry_info().is_some(), "{st:?}");
    // The request alone fits, but its answer does not: shed before computing.
    drop(held);
    let held = compute.admit((1 << 20) - 20_000).unwrap();
    let st = grpc.random(pb::RandomRequest { seed: 1, count: Some(1000) }).await.unwrap_err();
    assert_eq!(info(&st).reason, "overloaded");
    drop(held);
    settled(&compute).await;
    assert_eq!(
        grpc.random(pb::RandomRequest { seed: 1, count: Some(1000) })
            .await
            .unwrap()
            .into_inner()
            .quaternions
            .len(),
        1000
    );

    // Other calls hold every slot.
    let slots: Vec<_> = (0..4).map(|_| compute.admit(0).unwrap()).collect();
    let st = grpc.norm(norm_pb()).await.unwrap_err();
    assert_eq!((st.code(), info(&st).reason.as_str()), (Code::Unavailable, "overloaded"));
    let resp = client.post(server.url("/v1/norm")).json(&norm).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::SERVICE_UNAVAILABLE);
    drop(slots);
    assert!(grpc.norm(norm_pb()).await.is_ok());
    let resp = client.post(server.url("/v1/norm")).json(&norm).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    settled(&compute).await;
    server.stop_unchecked().await;
}

/// Waits (a second at most) for the budget to be all given back: an HTTP answer's bytes are
/// released when the server drops its body, just after the client has read it.
async fn settled(compute: &Compute) {
    for _ in 0..100 {
        if compute.bytes_in_flight() == 0 {
            return;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    panic!("{} bytes still held by calls that have ended", compute.bytes_in_flight());
}

/// Opens a connection and sends the head of a POST of `len` bytes of JSON to `path`.
async fn post_head(addr: SocketAddr, path: &str, len: usize, extra: &str) -> TcpStream {
    let mut s = TcpStream::connect(addr).await.unwrap();
    let head = format!(
        "POST {path} HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n\
         Content-Length: {len}\r\n{extra}\r\n"
    );
    s.write_all(head.as_bytes()).await.unwrap();
    s
}

/// Reads until the end of a response's head (and whatever came with it).
async fn read_head(s: &mut TcpStream) -> String {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    while !buf.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = tokio::time::timeout(Duration::from_secs(10), s.read(&mut chunk))
            .await
            .expect("an answer within 10 s")
            .unwrap();
        if n == 0 {
            break;
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    String::from_utf8_lossy(&buf).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_body_is_408_and_an_expected_body_over_the_limit_is_413_at_once() {
    let server = start(HttpConfig {
        body_timeout: Duration::from_millis(300),
        request_timeout: Duration::from_secs(5),
        max_body_bytes: 1000,
        ..HttpConfig::default()
    })
    .await;
    // Content-Length 100, five bytes sent, then nothing.
    let mut s = post_head(server.http_addr(), "/v1/norm", 100, "").await;
    s.write_all(b"{\"q\":").await.unwrap();
    let head = read_head(&mut s).await;
    assert!(head.starts_with("HTTP/1.1 408"), "{head}");
    assert!(head.to_ascii_lowercase().contains("application/problem+json"), "{head}");
    assert!(head.to_ascii_lowercase().contains("connection: close"), "{head}");

    // Asks before sending 2,000 bytes over a 1,000-byte limit: no `100 Continue`, a 413.
    let mut s = post_head(server.http_addr(), "/v1/norm", 2000, "Expect: 100-continue\r\n").await;
    let head = read_head(&mut s).await;
    assert!(head.starts_with("HTTP/1.1 413"), "{head}");
    server.stop_unchecked().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shed_requests_with_bodies_get_their_503_not_a_reset() {
    // A slot for one request, held by a body that never comes: every other request is shed.
    let server = start(HttpConfig {
        max_concurrency: 1,
        body_timeout: Duration::from_secs(60),
        ..HttpConfig::default()
    })
    .await;
    // On a busy machine (CI runs the test binaries while others build) the holder may reach
    // the server late, after a probe has taken the slot; then the holder itself is shed and its
    // connection closed. So this goes in rounds: a fresh holder, a pause that grows each round,
    // then probes until one is shed (the holder has the slot) or the round is given up.
    let norm = json!({"q": q1()});
    let mut held = None;
    for round in 1..=10u64 {
        let mut holder = post_head(server.http_addr(), "/v1/convert", 1000, "").await;
        holder.write_all(b"{").await.unwrap();
        tokio::time::sleep(Duration::from_millis(100 * round)).await;
        for _ in 0..20 {
            let r = reqwest::Client::new().post(server.url("/v1/norm")).json(&norm).send().await;
            if r.is_ok_and(|r| r.status() == StatusCode::SERVICE_UNAVAILABLE) {
                held = Some(holder);
                break;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        if held.is_some() {
            break;
        }
    }
    let holder = held;
    assert!(holder.is_some(), "the stalled request never held the one slot");

    // A 187 kB convert body, as in the issue.
    let data: Vec<f64> = (0..20_000).map(|i| f64::from(i % 7) * 0.125).collect();
    let body = json!({"from": "quaternion", "to": "matrix", "data": data}).to_string();
    assert!(body.len() > 100_000);
    let client = reqwest::Client::new();
    let mut tasks = Vec::new();
    for _ in 0..16 {
        let (client, url, body) = (client.clone(), server.url("/v1/convert"), body.clone());
        tasks.push(tokio::spawn(async move {
            let mut outcomes = Vec::new();
            for _ in 0..8 {
                let sent = client
                    .post(&url)
                    .header("content-type", "application/json")
                    .body(body.clone())
                    .send()
                    .await;
                outcomes.push(match sent {
                    Ok(r) => Ok((r.status(), r.headers().contains_key("connection"))),
                    Err(e) => Err(e.to_string()),
                });
            }
            outcomes
        }));
    }
    let mut errors = Vec::new();
    let mut statuses = Vec::new();
    let mut closed = 0;
    for t in tasks {
        for outcome in t.await.unwrap() {
            match outcome {
                Ok((status, close)) => {
                    statuses.push(status.as_u16());
                    closed += usize::from(close);
                }
                Err(e) => errors.push(e),
            }
        }
    }
    assert!(
        errors.is_empty(),
        "{} socket errors: {:?}",
        errors.len(),
        &errors[..errors.len().min(3)]
    );
    assert!(statuses.iter().all(|s| *s == 503), "{statuses:?}");
    // The bodies were read, so the connections were kept for the next request.
    assert_eq!(closed, 0, "shed answers closed their connections");

    // On one connection: the shed answer, then the same connection serves the next request.
    let mut s = post_head(server.http_addr(), "/v1/convert", body.len(), "").await;
    s.write_all(body.as_bytes()).await.unwrap();
    let head = read_head(&mut s).await;
    assert!(head.starts_with("HTTP/1.1 503"), "{head}");
    assert!(head.to_ascii_lowercase().contains("retry-after: 1"), "{head}");
    drop(holder);
    server.stop_unchecked().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn convert_refuses_a_bad_sequence_it_does_not_use() {
    let server = start(HttpConfig::default()).await;
    let resp = reqwest::Client::new()
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "mrp", "to": "axis_angle", "seq": "bogus", "data": [0.1, 0.2, 0.3]}))
        .send()
        .await
        .unwrap();
    let (status, _, body) = problem(resp).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert_eq!(
        (body["code"].as_str(), body["field"].as_str()),
        (Some("invalid_euler_sequence"), Some("seq"))
    );
    server.stop_unchecked().await;
}

/// The answer bound counts the bytes of the encoding that will be sent (issue 34): 1,000
/// quaternions are 32,000 bytes as raw f64 or protobuf but up to 100,000 as JSON, so under a
/// 40 kB bound the binary and gRPC answers are served and the JSON one is refused; and the
/// packed forms are still bounded (1,300 quaternions are 41,600 bytes).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_answer_is_bounded_in_its_own_encoding() {
    let server = start(HttpConfig { limits: limits(40_000), ..HttpConfig::default() }).await;
    let client = reqwest::Client::new();
    let angles = |n: usize| vec![0.25; 3 * n];
    let raw: Vec<u8> = angles(1000).iter().flat_map(|x: &f64| x.to_le_bytes()).collect();
    let resp = client
        .post(server.url("/v1/convert?from=euler&to=quaternion&seq=xyz"))
        .header("content-type", "application/octet-stream")
        .body(raw)
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    assert_eq!(resp.bytes().await.unwrap().len(), 32_000);

    let resp = client
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "euler", "to": "quaternion", "seq": "xyz", "data": angles(1000)}))
        .send()
        .await
        .unwrap();
    let (status, _, body) = problem(resp).await;
    assert_eq!(
        (status, body["code"].as_str()),
        (StatusCode::PAYLOAD_TOO_LARGE, Some("batch_too_large"))
    );
    assert!(body["detail"].as_str().unwrap().contains("as JSON"), "{body}");

    let mut grpc = server.client().await;
    let convert = |n: usize| pb::ConvertRequest {
        from: pb::Representation::Euler.into(),
        to: pb::Representation::Quaternion.into(),
        seq: Some("xyz".into()),
        data: angles(n),
        ..Default::default()
    };
    let ok = grpc.convert(convert(1000)).await.unwrap().into_inner();
    assert_eq!(ok.data.len(), 4000);
    let st = grpc.convert(convert(1300)).await.unwrap_err();
    assert_eq!(
        (st.code(), info(&st).reason.as_str()),
        (Code::ResourceExhausted, "batch_too_large")
    );
    assert!(st.message().contains("as packed doubles"), "{st:?}");
    server.stop_unchecked().await;
}
