//! `versor conformance` must fail a wrong server, and name exactly the vectors that break.
//! The test double answers correctly except that it flips a sign in `conjugate`, answers 500 in
//! `norm` and never answers `dot`.

mod common;

use std::collections::BTreeSet;
use std::time::Duration;

use axum::Router;
use axum::extract::Path;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use serde_json::{Value, json};
use versor::conformance::{self, Options, Outcome};
use versor::ops::{self, Limits};

async fn wrong(Path(op): Path<String>, body: axum::Json<Value>) -> Response {
    match op.as_str() {
        "norm" => (StatusCode::INTERNAL_SERVER_ERROR, "boom").into_response(),
        "dot" => std::future::pending().await,
        // The core runs off the async workers, as in the real server, so a large `random`
        // cannot stall the other requests past their timeout.
        _ => match tokio::task::spawn_blocking({
            let op = op.clone();
            move || ops::call_json(&op, &body, &Limits::default())
        })
        .await
        .unwrap()
        {
            Ok(mut v) => {
                if let Some(w) = v.pointer_mut("/quaternion/w").filter(|_| op == "conjugate") {
                    *w = json!(-w.as_f64().unwrap_or(0.0));
                }
                axum::Json(v).into_response()
            }
            Err(e) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                axum::Json(json!({"code": e.code.as_str(), "status": 422})),
            )
                .into_response(),
        },
    }
}

async fn start_wrong_server() -> String {
    let app = Router::new().route("/v1/{op}", post(wrong));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(async move { axum::serve(listener, app).await });
    format!("http://{addr}")
}

/// The vectors the double must fail: every conjugate result whose w is not zero (−0 = 0, so a
/// flipped zero still passes), and every norm and dot vector.
fn should_not_pass(cases: &[versor::corpus::Case]) -> BTreeSet<String> {
    cases
        .iter()
        .filter(|c| match c.op.as_str() {
            "norm" | "dot" => true,
            "conjugate" => c
                .test
                .expected
                .as_ref()
                .and_then(|e| e.pointer("/quaternion/w"))
                .and_then(Value::as_f64)
                .is_some_and(|w| w != 0.0),
            _ => false,
        })
        .map(|c| c.test.id.clone())
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_wrong_server_fails_exactly_the_right_vectors() {
    let url = start_wrong_server().await;
    let cases = common::cases();
    let want = should_not_pass(&cases);
    assert!(want.len() > 50, "the double must break enough vectors to mean something");
    let opts = Options { timeout: Duration::from_secs(2), concurrency: 32, ..Options::default() };
    let report = tokio::time::timeout(
        Duration::from_secs(120),
        conformance::run(&url, cases, &opts, conformance::http_transport(&url)),
    )
    .await
    .expect("the conformance run must finish within its timeouts");
    assert!(!report.passed());
    let got: BTreeSet<String> = report.not_passed().into_iter().map(String::from).collect();
    let missing: Vec<_> = want.difference(&got).collect();
    let extra: Vec<_> = got.difference(&want).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "not flagged: {missing:?}; wrongly flagged: {extra:?}"
    );
    for r in &report.results {
        match r.op.as_str() {
            "conjugate" if want.contains(&r.id) => {
                assert_eq!(r.outcome, Outcome::Failed, "{}", r.id)
            }
            "norm" | "dot" => assert_eq!(r.outcome, Outcome::Errored, "{}", r.id),
            _ => assert_eq!(r.outcome, Outcome::Passed, "{}", r.id),
        }
    }
    let counts = report.by_op();
    assert_eq!(counts["dot"][2], cases_of(&report, "dot"));
}

fn cases_of(report: &conformance::Report, op: &str) -> usize {
    report.results.iter().filter(|r| r.op == op).count()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_command_exits_non_zero_and_names_the_failures() {
    let url = start_wrong_server().await;
    let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["conformance", "--http", &url, "--op", "conjugate", "--op", "norm", "--op", "add"])
        .args(["--timeout", "0.5", "--format", "text"])
        .output()
        .await
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Failed conjugate/"), "{text}");
    assert!(text.contains("Errored norm/"), "{text}");
    assert!(!text.contains("Failed add/") && !text.contains("Errored add/"), "{text}");

    let junit = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args([
            "conformance",
            "--http",
            &url,
            "--op",
            "norm",
            "--format",
            "junit",
            "--timeout",
            "0.5",
        ])
        .output()
        .await
        .unwrap();
    let xml = String::from_utf8_lossy(&junit.stdout);
    assert!(xml.contains("<testsuite name=\"norm\"") && xml.contains("<error "), "{xml}");
}
