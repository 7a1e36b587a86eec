//! `versor conformance` must fail a wrong server, and name exactly the vectors that break.
//! The test double answers correctly except that it flips a sign in `conjugate`, answers 500 in
//! `norm` and never answers `dot`. Its bookkeeping must lose no vector (a panicking transport's
//! vectors are errored), count skipped vectors apart from passed ones, and honour `--op`.

use crate::common;
use std::collections::BTreeSet;
use std::time::Duration;

use axum::Router;
use axum::extract::Path;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use serde_json::{Value, json};
use versor::conformance::{self, BoxReply, Options, Outcome, Reply, Summary};
use versor::corpus::Case;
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
    // The timeout must outlast the slowest honest answer (a `random` of 10⁵ rotations in a
    // debug build on a loaded 2-core machine), while the hanging `dot` vectors use it up.
    let opts = Options { timeout: Duration::from_secs(5), concurrency: 32, ..Options::default() };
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

/// The core's own answer to a case, as a correct server would give it.
fn correct(case: &Case) -> Reply {
    Reply::Answer(
        ops::call_json(&case.op, &case.test.input, &Limits::default())
            .map_err(|e| e.code.as_str().to_owned()),
    )
}

fn ids_of<'a>(cases: impl IntoIterator<Item = &'a Case>, ops: &[&str]) -> BTreeSet<String> {
    cases.into_iter().filter(|c| ops.contains(&c.op.as_str())).map(|c| c.test.id.clone()).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panicking_transport_errors_its_vectors_and_loses_none() {
    let cases = common::cases();
    let ops = ["add", "norm", "dot", "conjugate"];
    let want = ids_of(&cases, &ops);
    // `norm` panics while the request is made, `dot` while it is awaited.
    let transport = |case: Case| -> BoxReply {
        assert!(case.op != "norm", "the transport broke on {}", case.test.id);
        Box::pin(async move {
            assert!(case.op != "dot", "the transport broke on {}", case.test.id);
            correct(&case)
        })
    };
    let opts = Options { ops: ops.map(String::from).to_vec(), ..Options::default() };
    let report = conformance::run("double", cases.clone(), &opts, transport).await;
    let got: BTreeSet<String> = report.results.iter().map(|r| r.id.clone()).collect();
    assert_eq!(report.results.len(), want.len(), "each vector once");
    assert_eq!(got, want);
    for r in &report.results {
        if r.op == "norm" || r.op == "dot" {
            assert_eq!(r.outcome, Outcome::Errored, "{}", r.id);
            assert!(r.reason.contains("panicked") && r.reason.contains(&r.id), "{}", r.reason);
        } else {
            assert_eq!(r.outcome, Outcome::Passed, "{}: {}", r.id, r.reason);
        }
    }
    let errored = ids_of(&cases, &["norm", "dot"]).len();
    assert_eq!(report.summary().errored, errored);
    assert!(!report.passed());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn skipped_vectors_are_counted_apart_from_passes() {
    let cases = common::cases();
    let skip = |case: Case| -> BoxReply {
        Box::pin(async move {
            if case.op == "conjugate" {
                Reply::Skipped("not on this wire".into())
            } else {
                correct(&case)
            }
        })
    };
    let opts = Options { ops: vec!["add".into(), "conjugate".into()], ..Options::default() };
    let report = conformance::run("double", cases.clone(), &opts, skip).await;
    let (added, skipped) = (ids_of(&cases, &["add"]).len(), ids_of(&cases, &["conjugate"]).len());
    assert!(added > 0 && skipped > 0);
    let want = Summary {
        total: added + skipped,
        passed: added,
        failed: 0,
        errored: 0,
        skipped,
        retries: 0,
    };
    assert_eq!(report.summary(), want);
    assert!(report.passed(), "nothing failed or errored");

    let text = conformance::format_text(&report, false);
    let last = format!(
        "{} vectors: {added} passed, 0 failed, 0 errored, {skipped} skipped",
        added + skipped
    );
    assert!(text.trim_end().ends_with(&last), "{text}");
    // Counted by reason, not listed; --verbose lists them.
    let by_reason = format!(
        "\n{skipped} skipped, by reason (--verbose lists each):\n{skipped:>7}  not on this wire\n"
    );
    assert!(text.contains(&by_reason), "{text}");
    assert_eq!(text.matches("Skipped conjugate/").count(), 0, "{text}");
    let verbose = conformance::format_text(&report, true);
    assert!(verbose.trim_end().ends_with(&last), "{verbose}");
    assert!(verbose.contains(&format!("\n{skipped} skipped, by reason:\n")), "{verbose}");
    assert_eq!(verbose.matches("\nSkipped conjugate/").count(), skipped, "{verbose}");
    let json: Value = serde_json::from_str(&conformance::format_json(&report)).unwrap();
    assert_eq!(json["summary"]["passed"], added);
    assert_eq!(json["summary"]["skipped"], skipped);
    assert_eq!(json["results"].as_array().map(Vec::len), Some(added + skipped));
    let xml = conformance::format_junit(&report);
    assert!(
        xml.contains(&format!(
            "tests=\"{}\" failures=\"0\" errors=\"0\" skipped=\"{skipped}\"",
            added + skipped
        )),
        "{xml}"
    );

    // With everything skipped, nothing has passed, and the summary says so.
    let opts = Options { ops: vec!["conjugate".into()], ..Options::default() };
    let report = conformance::run("double", cases, &opts, skip).await;
    assert_eq!((report.summary().passed, report.summary().skipped), (0, skipped));
    assert!(conformance::format_text(&report, false).contains(" 0 passed, "));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn op_limits_the_run() {
    // The library: the cases of other operations are not sent (the transport would break) and
    // not reported.
    let cases = common::cases();
    let only = |case: Case| -> BoxReply {
        Box::pin(async move {
            if case.op == "slerp" { correct(&case) } else { Reply::Errored("not selected".into()) }
        })
    };
    let opts = Options { ops: vec!["slerp".into()], ..Options::default() };
    let report = conformance::run("double", cases.clone(), &opts, only).await;
    let got: BTreeSet<String> = report.results.iter().map(|r| r.id.clone()).collect();
    assert_eq!(got, ids_of(&cases, &["slerp"]));
    assert!(report.passed() && report.summary().passed == got.len());

    // The command, against the wrong server: only `add`, which it answers right.
    let url = start_wrong_server().await;
    let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["conformance", "--http", &url, "--op", "add", "--format", "json"])
        .output()
        .await
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let json: Value = serde_json::from_slice(&out.stdout).unwrap();
    let results = json["results"].as_array().unwrap();
    assert!(results.iter().all(|r| r["op"] == "add"), "{json}");
    assert_eq!(results.len(), ids_of(&cases, &["add"]).len());
    assert_eq!(json["summary"]["passed"], results.len());

    // A mistyped operation is a usage error, not an empty pass.
    let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["conformance", "--http", &url, "--op", "ad"])
        .output()
        .await
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("--op ad") && stderr.contains("did you mean add?"), "{stderr}");
    assert!(stderr.contains("`versor ops`") && out.stdout.is_empty(), "{stderr}");

    // Nothing near: every name is listed.
    let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["conformance", "--http", &url, "--op", "slerp", "--op", "nonsense"])
        .output()
        .await
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("no vectors for --op nonsense: no such operation\n"), "{stderr}");
    let listed = stderr.split_once("the operations:\n").map(|(_, l)| l).unwrap_or_default();
    let names: BTreeSet<&str> = listed.split_whitespace().collect();
    for case in &cases {
        assert!(names.contains(case.op.as_str()), "{} not listed: {stderr}", case.op);
    }
}

/// Both doors at once: each report under its own heading, the expected gRPC skips counted by
/// reason (by id with --verbose), and a summary line per door at the end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn both_doors_are_reported_apart() {
    let server = common::server::Server::both(versor::server::ServerConfig::default()).await;
    let (h, g) = (server.http_addr(), server.grpc_addr());
    let run = |extra: &'static [&'static str]| {
        let (h, g) = (h.to_string(), g.to_string());
        async move {
            let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
                .args(["conformance", "--http", &h, "--grpc", &g, "--op", "from_mrp"])
                .args(extra)
                .output()
                .await
                .unwrap();
            assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
            String::from_utf8(out.stdout).unwrap()
        }
    };
    let cases = common::cases();
    let total = ids_of(&cases, &["from_mrp"]).len();
    let text = run(&[]).await;
    let heading = |target: String| {
        format!("versor conformance against {target}\n{}\n", "=".repeat(27 + target.len()))
    };
    let (http, grpc) = text.split_once("\n\n\n").expect("two reports, two blank lines apart");
    assert!(http.starts_with(&heading(format!("http://{h}"))), "{text}");
    assert!(grpc.starts_with(&heading(format!("grpc://{g}"))), "{text}");
    let skipped =
        grpc.lines().find_map(|l| l.strip_suffix(" skipped, by reason (--verbose lists each):"));
    let skipped: usize = skipped.and_then(|n| n.parse().ok()).unwrap_or_else(|| panic!("{text}"));
    assert!(skipped > 0 && skipped < total, "{text}");
    assert!(
        grpc.contains(&format!(
            "\n{skipped:>7}  no protobuf form: the JSON reader refuses it (malformed_request)\n"
        )),
        "{text}"
    );
    assert!(!text.contains("Skipped "), "{text}");
    let (ht, gt) = (format!("http://{h}"), format!("grpc://{g}"));
    let w = ht.len().max(gt.len());
    let summary = format!(
        "\n\nSummary:\n  {ht:<w$}  {total} vectors: {total} passed, 0 failed, 0 errored, 0 skipped\n  \
         {gt:<w$}  {total} vectors: {} passed, 0 failed, 0 errored, {skipped} skipped\n",
        total - skipped
    );
    assert!(text.ends_with(&summary), "{text}");

    let verbose = run(&["--verbose"]).await;
    assert_eq!(verbose.matches("\nSkipped from_mrp/").count(), skipped, "{verbose}");

    // JSON stays one document per door, in order, each as a single door's report.
    let json = run(&["--format", "json"]).await;
    let docs: Vec<Value> =
        serde_json::Deserializer::from_str(&json).into_iter().map(Result::unwrap).collect();
    assert_eq!(docs.len(), 2, "{json}");
    assert_eq!(docs[0]["target"], format!("http://{h}"));
    assert_eq!(docs[1]["target"], format!("grpc://{g}"));
    assert_eq!(docs[1]["summary"]["skipped"], skipped);
    server.stop().await;
}

/// The docs' conformance samples are real runs (README.md's of both doors, docs/conformance.md's
/// of HTTP): every line a sample shows (its `...` elisions aside) is a line of the same
/// `versor conformance` command against a real server, in order, with the addresses, and the
/// underlines and padding that depend on their length, evened out.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_docs_samples_are_real_runs() {
    let server = common::server::Server::both(versor::server::ServerConfig::default()).await;
    let (h, g) = (server.http_addr().to_string(), server.grpc_addr().to_string());
    let even = |line: &str, http: &str, grpc: &str| -> String {
        let line = line.replace(http, "HTTP").replace(grpc, "GRPC");
        if !line.is_empty() && line.chars().all(|c| c == '=') {
            return "=".to_owned();
        }
        line.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    for doc in ["README.md", "docs/conformance.md"] {
        let text =
            std::fs::read_to_string(format!("{}/{doc}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let start = text.find("\n$ versor conformance --http").expect("a conformance run is shown");
        let block = &text[start + 1..];
        let block = &block[..block.find("\n```").unwrap()];
        let (command, shown) = block.split_once('\n').unwrap();
        let args: Vec<String> = command
            .split_whitespace()
            .skip(2)
            .map(|a| a.replace("127.0.0.1:8080", &h).replace("127.0.0.1:50051", &g))
            .collect();
        let out = tokio::process::Command::new(env!("CARGO_BIN_EXE_versor"))
            .args(&args)
            .output()
            .await
            .unwrap();
        let real = String::from_utf8(out.stdout).unwrap();
        assert_eq!(out.status.code(), Some(0), "{doc}: {command}\n{real}");
        let real: Vec<String> = real.lines().map(|l| even(l, &h, &g)).collect();
        let mut at = 0;
        for line in shown.lines().filter(|l| l.trim() != "...") {
            let want = even(line, "127.0.0.1:8080", "127.0.0.1:50051");
            match real[at..].iter().position(|l| *l == want) {
                Some(i) => at += i + 1,
                None => panic!(
                    "{doc} shows {line:?}, which `{command}` does not print (after line {at}):\n{}",
                    real.join("\n")
                ),
            }
        }
    }
    server.stop().await;
}
