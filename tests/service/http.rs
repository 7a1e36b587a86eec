//! The HTTP front door, through a real socket: the real server on a loopback port and a real
//! client (reqwest). Every corpus vector, then the inputs a hostile or careless client sends.

use crate::common::{self, Server};
use reqwest::StatusCode;
use serde_json::{Value, json};
use versor::http::HttpConfig;
use versor::ops::Limits;

fn status_for(code: &str) -> StatusCode {
    match code {
        "malformed_request" => StatusCode::BAD_REQUEST,
        "batch_too_large" => StatusCode::PAYLOAD_TOO_LARGE,
        _ => StatusCode::UNPROCESSABLE_ENTITY,
    }
}

/// Checks the problem+json shape and returns its `code`.
async fn problem(resp: reqwest::Response) -> (StatusCode, String, Value) {
    let status = resp.status();
    let ctype =
        resp.headers().get("content-type").and_then(|v| v.to_str().ok()).unwrap_or("").to_string();
    let body: Value = resp.json().await.expect("a JSON error body");
    assert_eq!(ctype, "application/problem+json", "error without problem+json: {body}");
    for field in ["type", "title", "status", "detail", "code"] {
        assert!(body.get(field).is_some(), "problem without {field}: {body}");
    }
    assert_eq!(body["status"].as_u64(), Some(u64::from(status.as_u16())), "{body}");
    (status, body["code"].as_str().unwrap_or("").to_string(), body)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_vector_over_http() {
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let cases = common::cases();
    let mut answers = Vec::with_capacity(cases.len());
    for case in &cases {
        let resp = client
            .post(server.url(&format!("/v1/{}", case.op)))
            .json(&case.test.input)
            .send()
            .await
            .unwrap_or_else(|e| panic!("{}: request failed: {e}", case.test.id));
        let answer = if resp.status() == StatusCode::OK {
            Ok(resp.json::<Value>().await.unwrap())
        } else {
            let (status, code, body) = problem(resp).await;
            assert_eq!(
                status,
                status_for(&code),
                "{}: status {status} for {code}: {body}",
                case.test.id
            );
            Err(code)
        };
        answers.push(answer);
    }
    let mut it = answers.into_iter();
    common::run_all(&cases, |_| it.next().unwrap());
    server.stop().await;
}

async fn post_raw(
    client: &reqwest::Client,
    url: &str,
    ctype: &str,
    body: Vec<u8>,
) -> reqwest::Response {
    client.post(url).header("content-type", ctype).body(body).send().await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_a_typed_4xx_and_the_server_stays_up() {
    let config = HttpConfig {
        max_body_bytes: 1 << 20,
        limits: Limits { max_items: 1000, ..Limits::default() },
        ..HttpConfig::default()
    };
    let server = Server::http(config).await;
    let client = reqwest::Client::new();
    let multiply = server.url("/v1/multiply");
    let q = json!({"w": 1, "x": 0, "y": 0, "z": 0});
    let deep = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
    let cases: Vec<(&str, String, Vec<u8>, StatusCode, &str)> = vec![
        (
            "truncated",
            multiply.clone(),
            br#"{"a": {"w": 1, "x": 0"#.to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        ("empty body", multiply.clone(), vec![], StatusCode::BAD_REQUEST, "malformed_request"),
        (
            "wrong type",
            multiply.clone(),
            br#"{"a": "one", "b": 2}"#.to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "missing field",
            multiply.clone(),
            serde_json::to_vec(&json!({"a": q})).unwrap(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "extra field",
            multiply.clone(),
            serde_json::to_vec(&json!({"a": q, "b": q, "c": q})).unwrap(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "extra field in a quaternion",
            multiply.clone(),
            br#"{"a": {"w":1,"x":0,"y":0,"z":0,"v":1}, "b": {"w":1,"x":0,"y":0,"z":0}}"#.to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "deeply nested",
            multiply.clone(),
            deep.into_bytes(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "1e999",
            multiply.clone(),
            br#"{"a": {"w": 1e999, "x": 0, "y": 0, "z": 0}, "b": {"w":1,"x":0,"y":0,"z":0}}"#
                .to_vec(),
            StatusCode::UNPROCESSABLE_ENTITY,
            "non_finite_input",
        ),
        (
            "trailing garbage",
            multiply.clone(),
            br#"{"a": {"w":1,"x":0,"y":0,"z":0}, "b": {"w":1,"x":0,"y":0,"z":0}} x"#.to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "just over the body limit",
            multiply.clone(),
            vec![b' '; (1 << 20) + 1],
            StatusCode::PAYLOAD_TOO_LARGE,
            "batch_too_large",
        ),
        (
            "too many items",
            server.url("/v1/random"),
            br#"{"seed": 1, "count": 1001}"#.to_vec(),
            StatusCode::PAYLOAD_TOO_LARGE,
            "batch_too_large",
        ),
        (
            "10^7 items",
            server.url("/v1/random"),
            br#"{"seed": 1, "count": 10000000}"#.to_vec(),
            StatusCode::PAYLOAD_TOO_LARGE,
            "batch_too_large",
        ),
        (
            "negative count",
            server.url("/v1/random"),
            br#"{"seed": 1, "count": -1}"#.to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
    ];
    for (what, url, body, want_status, want_code) in cases {
        let resp = post_raw(&client, &url, "application/json", body).await;
        let (status, code, body) = problem(resp).await;
        assert_eq!((status, code.as_str()), (want_status, want_code), "{what}: {body}");
    }

    // -0 is a number like any other.
    let resp = post_raw(
        &client,
        &multiply,
        "application/json",
        br#"{"a": {"w": -0, "x": 0, "y": 0, "z": 0}, "b": {"w": 1, "x": 0, "y": 0, "z": 0}}"#
            .to_vec(),
    )
    .await;
    assert_eq!(resp.status(), StatusCode::OK);

    let resp = post_raw(&client, &multiply, "text/plain", b"{}".to_vec()).await;
    let (status, code, _) = problem(resp).await;
    assert_eq!(
        (status, code.as_str()),
        (StatusCode::UNSUPPORTED_MEDIA_TYPE, "unsupported_media_type")
    );

    let (status, code, _) = problem(client.get(&multiply).send().await.unwrap()).await;
    assert_eq!((status, code.as_str()), (StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed"));

    let (status, code, _) =
        problem(client.post(server.url("/v1/nope")).send().await.unwrap()).await;
    assert_eq!((status, code.as_str()), (StatusCode::NOT_FOUND, "not_found"));

    // No field is nullable in openapi.yaml: null is refused, not read as "absent", and the
    // answer names where it was (found by schemathesis: `"atol": null` was taken as the default).
    for (url, body, field) in [
        ("/v1/approx_equal", json!({"a": q, "b": q, "atol": null}), "atol"),
        (
            "/v1/align_vectors",
            json!({"a": [[1, 0, 0]], "b": [[1, 0, 0]], "weights": null}),
            "weights",
        ),
        (
            "/v1/convert",
            json!({"from": "quaternion", "to": "matrix", "data": [1, 0, 0, 0], "to_layout": null}),
            "to_layout",
        ),
        ("/v1/align_vectors", json!({"a": [[1, 0, 0]], "b": [[1, 0, null]]}), "b[0][2]"),
    ] {
        let resp = client.post(server.url(url)).json(&body).send().await.unwrap();
        let (status, code, p) = problem(resp).await;
        assert_eq!((status, code.as_str()), (StatusCode::BAD_REQUEST, "malformed_request"), "{p}");
        assert_eq!(p["field"], field, "{p}");
    }
    // A string that holds "null" is not a null.
    let resp = client
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "euler", "to": "quaternion", "seq": "nullxyz", "data": [0, 0, 0]}))
        .send()
        .await
        .unwrap();
    let (_, code, _) = problem(resp).await;
    assert_eq!(code, "invalid_euler_sequence");

    let health = client.get(server.url("/healthz")).send().await.unwrap();
    assert_eq!(health.status(), StatusCode::OK, "the server went down");
    server.stop().await;
}

/// `GET /limits` reports the limits the server was started with, so a client can split its
/// batches under them; and a batch over `max_items` is refused as that says.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_route_reports_the_configured_limits() {
    let limits = versor::ops::Limits { max_items: 7, max_response_bytes: 123_456 };
    let config =
        HttpConfig { max_body_bytes: 98_765, max_concurrency: 5, limits, ..HttpConfig::default() };
    let server = Server::http(config).await;
    let client = reqwest::Client::new();
    let resp = client.get(server.url("/limits")).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let got: serde_json::Value = resp.json().await.unwrap();
    let want = json!({"max_items": 7, "max_body_bytes": 98_765, "max_response_bytes": 123_456,
                      "max_concurrency": 5});
    assert_eq!(got, want);
    let data = [1.0, 0.0, 0.0, 0.0].repeat(8);
    let eight = json!({"from": "quaternion", "to": "matrix", "data": data});
    let resp = client.post(server.url("/v1/convert")).json(&eight).send().await.unwrap();
    assert_eq!(problem(resp).await.1, "batch_too_large");
    server.stop().await;
}

/// Every `_batch` form sizes its answer before computing it, as `convert` does: over
/// `--max-response-bytes` it is `batch_too_large` naming the first operand, under it an answer.
/// (They used to check only the item count, and answered any size.)
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batch_forms_refuse_answers_over_the_response_limit() {
    let limits = versor::ops::Limits { max_items: 1_000_000, max_response_bytes: 4096 };
    let server = Server::http(HttpConfig { limits, ..HttpConfig::default() }).await;
    let client = reqwest::Client::new();
    let body = |op: &str, n: usize| {
        let q: Vec<f64> = [0.5, 0.5, 0.5, 0.5].repeat(n);
        let t = vec![0.25; n];
        match op {
            "relative_batch" | "angular_distance_batch" | "approx_equal_batch" => {
                json!({"a": q, "b": q})
            }
            "power_batch" => json!({"quaternions": q, "t": t}),
            "slerp_batch" => json!({"q0": q, "q1": q, "t": t}),
            _ => json!({"quaternions": q}),
        }
    };
    let first = |op: &str| match op {
        "relative_batch" | "angular_distance_batch" | "approx_equal_batch" => "a",
        "slerp_batch" => "q0",
        _ => "quaternions",
    };
    for op in [
        "inverse_batch",
        "relative_batch",
        "angular_distance_batch",
        "magnitude_batch",
        "approx_equal_batch",
        "power_batch",
        "slerp_batch",
    ] {
        let url = server.url(&format!("/v1/{op}"));
        let small = client.post(&url).json(&body(op, 10)).send().await.unwrap();
        assert_eq!(small.status(), StatusCode::OK, "{op} of 10 items");
        let resp = client.post(&url).json(&body(op, 1000)).send().await.unwrap();
        let (status, code, problem) = problem(resp).await;
        assert_eq!(
            (status, code.as_str()),
            (StatusCode::PAYLOAD_TOO_LARGE, "batch_too_large"),
            "{op}"
        );
        assert_eq!(problem["field"], first(op), "{op}: {problem}");
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lecture_multiply_and_service_routes() {
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let s3 = 3f64.sqrt();
    let body = json!({"a": {"w": 1, "x": 1, "y": 0, "z": 0}, "b": {"w": 2, "x": 0, "y": -2.0 * s3, "z": 0}});
    let resp = client.post(server.url("/v1/multiply")).json(&body).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let first = resp.headers().get("x-request-id").cloned().expect("no request id");
    // The answer says its length: sent chunked, it cost hyper more writes per request.
    assert!(resp.headers().get("transfer-encoding").is_none(), "{:?}", resp.headers());
    let length = resp.headers().get("content-length").map(|v| v.to_str().unwrap().to_owned());
    let bytes = resp.bytes().await.unwrap();
    assert_eq!(length, Some(bytes.len().to_string()));
    let got: Value = serde_json::from_slice(&bytes).unwrap();
    // (1 + i)(2 − 2√3 j) = 2 + 2i − 2√3 j − 2√3 k
    let want = [2.0, 2.0, -2.0 * s3, -2.0 * s3];
    for (k, w) in ["w", "x", "y", "z"].iter().zip(want) {
        let g = got["quaternion"][k].as_f64().unwrap();
        assert!((g - w).abs() <= 1e-15 * 4.0, "{k}: {g} vs {w}");
    }
    for path in ["/readyz", "/openapi.json", "/openapi.yaml", "/docs/"] {
        let resp = client.get(server.url(path)).send().await.unwrap();
        assert_eq!(resp.status(), StatusCode::OK, "{path}");
        let id = resp.headers().get("x-request-id").expect("no request id");
        assert_ne!(id, first, "{path}: request ids are not unique");
    }
    // A client's own request id is kept and echoed, on answers and on errors alike.
    for (path, want) in [("/v1/multiply", StatusCode::OK), ("/v1/nope", StatusCode::NOT_FOUND)] {
        let resp = client
            .post(server.url(path))
            .header("x-request-id", "trace-42")
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status(), want, "{path}");
        let id = resp.headers().get("x-request-id").and_then(|v| v.to_str().ok());
        assert_eq!(id, Some("trace-42"), "{path}");
    }
    server.stop().await;
}

#[test]
fn committed_openapi_yaml_is_what_the_code_generates() {
    let committed = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi.yaml"))
        .expect("openapi.yaml is committed");
    let generated = versor::http::openapi::openapi_yaml().expect("the spec generates");
    assert!(
        committed == generated,
        "openapi.yaml is stale: regenerate it with `cargo run --release -- openapi > openapi.yaml`"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_answers_are_gzipped_when_asked_for() {
    // Answers that grow with the request are gzipped only when the server is told to
    // (`--batch-compression`; off by default, binary.rs).
    let server = Server::http(HttpConfig {
        batch_compression: versor::http::BatchCompression::Fastest,
        ..HttpConfig::default()
    })
    .await;
    let client = reqwest::Client::new();
    let resp = client
        .post(server.url("/v1/random"))
        .header("accept-encoding", "gzip")
        .json(&json!({"seed": 7, "count": 200}))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    assert_eq!(resp.headers().get("content-encoding").and_then(|v| v.to_str().ok()), Some("gzip"));
    let resp = client
        .post(server.url("/v1/random"))
        .json(&json!({"seed": 7, "count": 200}))
        .send()
        .await
        .unwrap();
    assert!(resp.headers().get("content-encoding").is_none(), "gzip only when accepted");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn long_bodies_arrive_whole() {
    // ~200 KB: many frames, and past the size that is computed on the blocking pool.
    let server = Server::http(HttpConfig::default()).await;
    let q = json!({"w": 0.5, "x": 0.5, "y": 0.5, "z": 0.5});
    let body = json!({"quaternions": vec![q; 5000]});
    let resp =
        reqwest::Client::new().post(server.url("/v1/mean")).json(&body).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let got: Value = resp.json().await.unwrap();
    for k in ["w", "x", "y", "z"] {
        let v = got["quaternion"][k].as_f64().unwrap();
        assert!((v - 0.5).abs() < 1e-12, "{k}: {v}");
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_requests_time_out_and_excess_load_is_shed() {
    // A request timeout of 1 ms: a million random rotations cannot be produced and sent in it.
    let server = Server::http(HttpConfig {
        request_timeout: std::time::Duration::from_millis(1),
        ..HttpConfig::default()
    })
    .await;
    let client = reqwest::Client::new();
    let resp = client
        .post(server.url("/v1/random"))
        .json(&json!({"seed": 1, "count": 500_000}))
        .send()
        .await
        .unwrap();
    let (status, code, _) = problem(resp).await;
    assert_eq!((status, code.as_str()), (StatusCode::SERVICE_UNAVAILABLE, "timeout"));
    server.stop().await;

    // One request at a time: while a long one runs, the next is refused at once. On a busy
    // machine a probe may reach the server before the long request and take the slot, which
    // sheds the long one instead: then the round is tried again.
    let server = Server::http(HttpConfig { max_concurrency: 1, ..HttpConfig::default() }).await;
    let mut outcome = None;
    for _round in 0..5 {
        let slow = {
            let (client, url) = (client.clone(), server.url("/v1/random"));
            tokio::spawn(async move {
                client
                    .post(url)
                    .json(&json!({"seed": 1, "count": 500_000}))
                    .send()
                    .await
                    .unwrap()
                    .status()
            })
        };
        // Give the long request a head start so that it, not a probe, holds the one slot.
        tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        let mut shed = None;
        for _ in 0..200 {
            tokio::time::sleep(std::time::Duration::from_millis(5)).await;
            let resp = client
                .post(server.url("/v1/norm"))
                .json(&json!({"q": {"w": 1, "x": 0, "y": 0, "z": 0}}))
                .send()
                .await
                .unwrap();
            if resp.status() == StatusCode::SERVICE_UNAVAILABLE {
                let retry = resp
                    .headers()
                    .get("retry-after")
                    .and_then(|v| v.to_str().ok())
                    .map(String::from);
                let (_, code, _) = problem(resp).await;
                shed = Some((code, retry));
                break;
            }
            if slow.is_finished() {
                break;
            }
        }
        let slow_status = slow.await.unwrap();
        if slow_status == StatusCode::SERVICE_UNAVAILABLE {
            continue;
        }
        assert_eq!(slow_status, StatusCode::OK);
        outcome = Some(shed);
        break;
    }
    let shed = outcome.expect("the long request was shed in every round");
    let (code, retry) = shed.expect("a request beyond the concurrency limit was not shed");
    assert_eq!(code, "overloaded");
    assert_eq!(retry.as_deref(), Some("1"));
    server.stop().await;
}

/// (what, op, body, field, substrings of the detail).
type BodyCase = (&'static str, &'static str, Vec<u8>, Option<&'static str>, Vec<&'static str>);

/// Issue 35's errors: each names its code, its field (or none, for the body as a whole or a
/// route) and says what was expected.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn errors_say_what_was_expected() {
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let q = json!({"w": 1, "x": 0, "y": 0, "z": 0});
    let i3 = json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
    let json_body = |v: Value| serde_json::to_vec(&v).unwrap();
    let cases: Vec<BodyCase> = vec![
        (
            "empty body",
            "multiply",
            Vec::new(),
            None,
            vec![
                "the request body is empty",
                r#"{"a": quaternion, "b": quaternion}"#,
                "versor ops",
            ],
        ),
        (
            "blank body",
            "convert",
            b" \r\n".to_vec(),
            None,
            vec![
                "the request body is empty",
                r#""from": representation, "to": representation, "data": list<number>"#,
                "optional: layout",
            ],
        ),
        (
            "nested matrices",
            "convert",
            json_body(json!({"from": "matrix", "to": "quaternion", "data": [i3, i3]})),
            Some("data"),
            vec!["`data` is a flat array of numbers: 9 per item for from \"matrix\"", "N×9"],
        ),
        (
            "nested quaternions",
            "rotate_vectors",
            json_body(json!({"quaternions": [[1, 0, 0, 0]], "vectors": [1, 0, 0]})),
            Some("quaternions"),
            vec!["flat array of numbers: 4 per item", "quaternions[0] is an array"],
        ),
        (
            "quaternion objects in a flat array",
            "compose",
            json_body(json!({"a": [q], "b": [1, 0, 0, 0]})),
            Some("a"),
            vec!["flat array of numbers: 4 per item", "a[0] is an object"],
        ),
        (
            "missing field",
            "multiply",
            json_body(json!({"a": q})),
            Some("b"),
            vec!["missing field `b`", r#"the body is {"a": quaternion, "b": quaternion}"#],
        ),
        (
            "missing field of a quaternion",
            "multiply",
            json_body(json!({"a": {"w": 1, "x": 0, "y": 0}, "b": q})),
            Some("a.z"),
            vec!["missing field `z`"],
        ),
        (
            "unknown field",
            "multiply",
            json_body(json!({"a": q, "b": q, "c": 1})),
            Some("c"),
            vec!["unknown field `c`, expected `a` or `b`"],
        ),
        (
            "wrong type",
            "multiply",
            json_body(json!({"a": "one", "b": q})),
            Some("a"),
            vec!["expected a quaternion object"],
        ),
        (
            "wrong type, fast path's type",
            "from_matrix",
            json_body(json!({"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, "one"]]})),
            Some("matrix[2][2]"),
            vec!["expected a number"],
        ),
    ];
    for (what, op, body, field, details) in cases {
        let resp =
            post_raw(&client, &server.url(&format!("/v1/{op}")), "application/json", body).await;
        let (status, code, p) = problem(resp).await;
        assert_eq!(
            (status, code.as_str()),
            (StatusCode::BAD_REQUEST, "malformed_request"),
            "{what}: {p}"
        );
        assert_eq!(p.get("field").and_then(Value::as_str), field, "{what}: {p}");
        let detail = p["detail"].as_str().unwrap();
        for want in details {
            assert!(detail.contains(want), "{what}: {want:?} not in {detail:?}");
        }
    }

    // An unknown route: 404 with the nearest operations and where the list is.
    for (method, path, near) in [
        (reqwest::Method::POST, "/v1/multipy", Some("did you mean POST /v1/multiply?")),
        (reqwest::Method::POST, "/v1/euler", Some("POST /v1/from_euler or POST /v1/to_euler")),
        (reqwest::Method::POST, "/multiply", Some("did you mean POST /v1/multiply?")),
        (reqwest::Method::GET, "/nope", None),
    ] {
        let resp = client.request(method.clone(), server.url(path)).send().await.unwrap();
        let (status, code, p) = problem(resp).await;
        assert_eq!((status, code.as_str()), (StatusCode::NOT_FOUND, "not_found"), "{path}: {p}");
        assert!(p.get("field").is_none(), "{path}: {p}");
        let detail = p["detail"].as_str().unwrap();
        assert!(detail.contains(&format!("{method} {path} is not a versor route")), "{detail}");
        assert!(detail.contains("GET /docs") && detail.contains("`versor ops`"), "{detail}");
        match near {
            Some(near) => assert!(detail.contains(near), "{path}: {detail}"),
            None => assert!(!detail.contains("did you mean"), "{path}: {detail}"),
        }
    }

    // Every route answers every method with problem+json, and says what it takes.
    for (method, path, allow) in [
        (reqwest::Method::POST, "/healthz", "GET,HEAD"),
        (reqwest::Method::POST, "/readyz", "GET,HEAD"),
        (reqwest::Method::POST, "/metrics", "GET,HEAD"),
        (reqwest::Method::POST, "/openapi.json", "GET,HEAD"),
        (reqwest::Method::DELETE, "/docs/", "GET,HEAD"),
        (reqwest::Method::POST, "/", "GET,HEAD"),
        (reqwest::Method::GET, "/v1/add", "POST"),
        (reqwest::Method::PUT, "/v1/convert", "POST"),
    ] {
        let resp = client.request(method.clone(), server.url(path)).send().await.unwrap();
        let allowed = resp.headers().get("allow").and_then(|v| v.to_str().ok()).map(str::to_owned);
        let (status, code, p) = problem(resp).await;
        assert_eq!(
            (status, code.as_str()),
            (StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed"),
            "{method} {path}: {p}"
        );
        assert_eq!(allowed.as_deref(), Some(allow), "{method} {path}");
        assert!(p.get("field").is_none(), "{path}: {p}");
        let detail = p["detail"].as_str().unwrap();
        let takes = if allow == "POST" { "takes POST" } else { "takes GET or HEAD" };
        assert!(detail.contains(&format!("{method} {path} is not served")), "{detail}");
        assert!(detail.contains(takes), "{method} {path}: {detail}");
    }
    server.stop().await;
}

/// Every route the HTTP door serves, with the methods it takes (`Allow`): the operations of the
/// table, and every `GET` route read off the lists they are built from (the documentation
/// pages, the playground's files) beside the fixed ones.
fn every_route() -> Vec<(String, &'static str)> {
    let mut routes: Vec<(String, &'static str)> =
        versor::ops::OPS.iter().map(|op| (op.http_path.to_owned(), "POST")).collect();
    let fixed = ["/healthz", "/readyz", "/limits", "/metrics", "/openapi.json", "/openapi.yaml"];
    let swagger = ["/docs", "/docs/", "/docs/index.html", "/docs/swagger-ui.css"];
    for path in fixed.into_iter().chain(swagger).chain(["/conventions.md"]) {
        routes.push((path.to_owned(), "GET,HEAD"));
    }
    for (name, _) in versor::http::pages::PAGES {
        routes.push((versor::http::pages::path_of(name), "GET,HEAD"));
        routes.push((format!("/docs/{name}.md"), "GET,HEAD"));
    }
    for (path, _, _) in versor::http::playground::FILES {
        routes.push(((*path).to_owned(), "GET,HEAD"));
    }
    routes
}

/// Every route answers every method it does not take with 405 problem+json (code
/// `method_not_allowed`, the problem shape of every other error) and an `Allow` header naming
/// what it takes; a path that is no route stays 404 problem+json whatever the method.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_route_answers_every_other_method_with_problem_json() {
    use reqwest::Method;
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let routes = every_route();
    assert!(routes.len() > versor::ops::OPS.len() + 20, "{} routes", routes.len());
    for (path, allow) in &routes {
        let others: &[Method] = if *allow == "POST" {
            &[Method::GET, Method::PUT, Method::DELETE, Method::PATCH]
        } else {
            &[Method::POST, Method::PUT, Method::DELETE, Method::PATCH]
        };
        for method in others {
            let resp = client.request(method.clone(), server.url(path)).send().await.unwrap();
            let allowed =
                resp.headers().get("allow").and_then(|v| v.to_str().ok()).map(str::to_owned);
            let (status, code, p) = problem(resp).await;
            assert_eq!(
                (status, code.as_str()),
                (StatusCode::METHOD_NOT_ALLOWED, "method_not_allowed"),
                "{method} {path}: {p}"
            );
            assert_eq!(allowed.as_deref(), Some(*allow), "{method} {path}");
            assert_eq!(p["type"], "urn:versor:problem:method_not_allowed", "{method} {path}");
            assert_eq!(p["title"], "Method not allowed", "{method} {path}");
            let detail = p["detail"].as_str().unwrap();
            assert!(detail.starts_with(&format!("{method} {path} is not served")), "{detail}");
        }
        // And the method it takes is not refused as one it does not.
        let method = if *allow == "POST" { Method::POST } else { Method::GET };
        let resp = client.request(method.clone(), server.url(path)).send().await.unwrap();
        assert_ne!(resp.status(), StatusCode::METHOD_NOT_ALLOWED, "{method} {path}");
    }
    for method in [Method::GET, Method::POST, Method::PUT, Method::DELETE, Method::PATCH] {
        let resp = client.request(method.clone(), server.url("/no/such/route")).send().await;
        let (status, code, _) = problem(resp.unwrap()).await;
        assert_eq!((status, code.as_str()), (StatusCode::NOT_FOUND, "not_found"), "{method}");
    }
    server.stop().await;
}

/// One HTTP/1.1 request written by hand on a fresh connection (which it closes), and the
/// answer: its status, its head (lowercase) and its body.
async fn raw_http(addr: std::net::SocketAddr, request: String) -> (u16, String, String) {
    use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
    let mut stream = tokio::net::TcpStream::connect(addr).await.unwrap();
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut answer = Vec::new();
    tokio::time::timeout(std::time::Duration::from_secs(10), stream.read_to_end(&mut answer))
        .await
        .expect("the server closes the connection after its answer")
        .unwrap();
    let answer = String::from_utf8_lossy(&answer).into_owned();
    let (head, body) = answer.split_once("\r\n\r\n").unwrap_or((&answer, ""));
    let status = head.split(' ').nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    (status, head.to_ascii_lowercase(), body.to_owned())
}

/// A `GET path` with `lines` header lines in all (`host` and `connection: close` among them).
fn get_with_headers(path: &str, lines: usize) -> String {
    let mut request = format!("GET {path} HTTP/1.1\r\nhost: versor\r\nconnection: close\r\n");
    for i in 2..lines {
        request += &format!("x-filler-{i}: {i}\r\n");
    }
    request + "\r\n"
}

/// The header-count and URI-length limits are versor's own, answered problem+json (431
/// `too_many_headers`, 414 `uri_too_long`) up to hyper's own limits a little above them, which
/// still answer bare (docs/operations.md says so); exactly at the limits a request is served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn too_many_headers_and_too_long_uris_are_problem_json() {
    let server = Server::http(HttpConfig::default()).await;
    let addr = server.http_addr();
    let problem_of = |what: &str, (status, head, body): (u16, String, String)| {
        assert!(head.contains("content-type: application/problem+json"), "{what}: {head}");
        let p: Value =
            serde_json::from_str(&body).unwrap_or_else(|e| panic!("{what}: {e}: {body}"));
        assert_eq!(p["status"].as_u64(), Some(u64::from(status)), "{what}: {p}");
        (status, p)
    };

    let (status, _, body) = raw_http(addr, get_with_headers("/healthz", 100)).await;
    assert_eq!((status, body.as_str()), (200, "ok"), "100 header lines are served");
    let (status, p) =
        problem_of("101 lines", raw_http(addr, get_with_headers("/healthz", 101)).await);
    assert_eq!((status, p["code"].as_str()), (431, Some("too_many_headers")), "{p}");
    assert_eq!(p["type"], "urn:versor:problem:too_many_headers");
    assert!(p["detail"].as_str().unwrap().contains("101 header lines"), "{p}");
    // An operation is refused the same way, before its body is read.
    let mut post = get_with_headers("/v1/norm", 120).replacen("GET", "POST", 1);
    post.truncate(post.len() - 2);
    post += "content-type: application/json\r\ncontent-length: 2\r\n\r\n{}";
    let (status, p) = problem_of("POST, 122 lines", raw_http(addr, post).await);
    assert_eq!((status, p["code"].as_str()), (431, Some("too_many_headers")), "{p}");
    // Far over it, hyper answers first: a bare 431.
    let (status, _, body) = raw_http(addr, get_with_headers("/healthz", 200)).await;
    assert_eq!((status, body.as_str()), (431, ""), "hyper's own limit");

    let target = |len: usize| format!("/healthz?{}", "q".repeat(len - "/healthz?".len()));
    let request = |target: &str| {
        format!("GET {target} HTTP/1.1\r\nhost: versor\r\nconnection: close\r\n\r\n")
    };
    let (status, _, body) = raw_http(addr, request(&target(8192))).await;
    assert_eq!((status, body.as_str()), (200, "ok"), "an 8 KiB target is served");
    let (status, p) = problem_of("8193 bytes", raw_http(addr, request(&target(8193))).await);
    assert_eq!((status, p["code"].as_str()), (414, Some("uri_too_long")), "{p}");
    assert!(p["detail"].as_str().unwrap().contains("8193 bytes"), "{p}");
    let (status, _, body) = raw_http(addr, request(&target(70_000))).await;
    assert_eq!((status, body.as_str()), (414, ""), "hyper's own limit");

    // Both are counted under their own codes, as client errors.
    let metrics = reqwest::get(server.url("/metrics")).await.unwrap().text().await.unwrap();
    for code in ["too_many_headers", "uri_too_long"] {
        let counted = crate::operate::sample(&metrics, "versor_requests_total", &[("code", code)]);
        assert!(counted >= 1.0, "{code} not counted");
    }
    server.stop().await;
}
