//! `versor conformance --exec`: the adapter protocol, end to end through the real binary.
//! Tiny adapters written here as POSIX shell scripts (sh is on every machine that runs these
//! tests) answer wrong, hang, crash, print garbage or say unsupported; versor's own built-in
//! adapter (`versor conformance --adapter`) answers right. Each must come out as its outcome
//! says, and every run is bounded in time.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use serde_json::Value;

const VERSOR: &str = env!("CARGO_BIN_EXE_versor");

/// Writes `body` as a shell adapter in a fresh directory; returns the directory.
fn script(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("versor-exec-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("adapter.sh"), body).unwrap();
    dir
}

/// The about answer every shell adapter gives first.
const ABOUT: &str = r#"case "$line" in *'"op":"about"'*) printf '%s\n' '{"library":"sh-double","version":"1","language":"sh","adapter":"0.1"}'; continue;; esac"#;

/// Runs the runner with `args`, returns (exit code, JSON report, elapsed).
fn run(args: &[&str]) -> (Option<i32>, Value, Duration) {
    let t0 = Instant::now();
    let out = std::process::Command::new(VERSOR)
        .arg("conformance")
        .args(args)
        .args(["--format", "json"])
        .output()
        .unwrap();
    let report = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "not a JSON report ({e}): {}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (out.status.code(), report, t0.elapsed())
}

fn results(report: &Value) -> &Vec<Value> {
    report["results"].as_array().unwrap()
}

fn outcomes(report: &Value, op: &str) -> Vec<String> {
    results(report)
        .iter()
        .filter(|r| r["op"] == op)
        .map(|r| r["outcome"].as_str().unwrap().to_string())
        .collect()
}

fn count_vectors(op: &str) -> usize {
    versor::corpus::load_embedded().unwrap().iter().filter(|c| c.op == op).count()
}

#[test]
fn the_builtin_adapter_passes_the_whole_corpus() {
    let cmd = format!("'{VERSOR}' conformance --adapter");
    let (code, report, _) = run(&["--exec", &cmd, "--exec-timeout-secs", "30"]);
    let s = &report["summary"];
    assert_eq!(code, Some(0), "{s}");
    assert_eq!(s["passed"], s["total"], "{s}");
    assert_eq!(
        s["total"].as_u64().unwrap() as usize,
        versor::corpus::load_embedded().unwrap().len()
    );
    assert_eq!(report["about"]["library"], "versor-core");
    assert!(report["by_op"]["to_euler"]["passed"].as_u64().unwrap() > 100);
}

#[test]
fn a_wrong_adapter_fails_every_vector_and_the_report_shows_what_it_said() {
    let dir = script(
        "wrong",
        &format!(
            "while IFS= read -r line; do\n{ABOUT}\nprintf '%s\\n' '{{\"quaternion\":{{\"w\":9,\"x\":9,\"y\":9,\"z\":9}}}}'\ndone\n"
        ),
    );
    let cmd = format!("sh {}/adapter.sh", dir.display());
    let (code, report, _) = run(&["--exec", &cmd, "--op", "conjugate", "--op", "inverse"]);
    assert_eq!(code, Some(1));
    for op in ["conjugate", "inverse"] {
        let o = outcomes(&report, op);
        assert_eq!(o.len(), count_vectors(op));
        assert!(o.iter().all(|o| o == "failed"), "{op}: {o:?}");
    }
    let first = &results(&report)[0];
    assert_eq!(first["received"]["quaternion"]["w"], 9);
    assert!(first["expected"].is_object() || first["expected"].is_string());
    assert_eq!(report["about"]["library"], "sh-double");
}

#[test]
fn a_hanging_adapter_is_killed_restarted_and_then_given_up_per_op() {
    let dir = script(
        "hang",
        &format!(
            "echo start >> \"$(dirname \"$0\")/starts\"\nwhile IFS= read -r line; do\n{ABOUT}\nexec sleep 60\ndone\n"
        ),
    );
    let cmd = format!("sh {}/adapter.sh", dir.display());
    let (code, report, elapsed) =
        run(&["--exec", &cmd, "--op", "norm", "--op", "dot", "--exec-timeout-secs", "0.5"]);
    assert_eq!(code, Some(1));
    // Four tries per op (the first start and three restarts) of half a second each.
    assert!(elapsed < Duration::from_secs(30), "took {elapsed:?}");
    for op in ["norm", "dot"] {
        let rs: Vec<&Value> = results(&report).iter().filter(|r| r["op"] == op).collect();
        assert_eq!(rs.len(), count_vectors(op));
        assert!(rs.iter().all(|r| r["outcome"] == "errored"), "{op}");
        let timed_out = rs
            .iter()
            .filter(|r| r["reason"].as_str().unwrap().contains("no answer within"))
            .count();
        assert_eq!(timed_out, 4, "{op}: the first start and three restarts each time out once");
        assert!(rs[4]["reason"].as_str().unwrap().starts_with("not sent"), "{}", rs[4]);
    }
    let starts = std::fs::read_to_string(dir.join("starts")).unwrap().lines().count();
    assert_eq!(starts, 8, "4 starts per op");
}

#[test]
fn a_crashing_adapter_is_errored_with_its_exit_status() {
    let dir = script("crash", &format!("while IFS= read -r line; do\n{ABOUT}\nexit 3\ndone\n"));
    let cmd = format!("sh {}/adapter.sh", dir.display());
    let (code, report, elapsed) = run(&["--exec", &cmd, "--op", "log", "--exec-timeout-secs", "5"]);
    assert_eq!(code, Some(1));
    assert!(elapsed < Duration::from_secs(30), "took {elapsed:?}");
    let rs = results(&report);
    assert!(rs.iter().all(|r| r["outcome"] == "errored"));
    assert!(rs[0]["reason"].as_str().unwrap().contains("exit status: 3"), "{}", rs[0]);
}

#[test]
fn an_adapter_that_answers_garbage_is_errored_and_one_that_recovers_is_judged() {
    // Garbage on the first request of each life, then right answers from the built-in adapter:
    // one errored vector, then the rest judged normally (the restart counter resets).
    let dir = script(
        "garbage",
        &format!(
            "read -r line\nprintf '%s\\n' '{{\"library\":\"flaky\"}}'\nread -r line\n\
             if [ ! -e \"$(dirname \"$0\")/once\" ]; then touch \"$(dirname \"$0\")/once\"; echo 'not json'; exit 0; fi\n\
             {{ printf '%s\\n' \"$line\"; cat; }} | exec '{VERSOR}' conformance --adapter\n"
        ),
    );
    let cmd = format!("sh {}/adapter.sh", dir.display());
    let (code, report, _) = run(&["--exec", &cmd, "--op", "conjugate"]);
    assert_eq!(code, Some(1));
    let rs = results(&report);
    assert_eq!(rs[0]["outcome"], "errored");
    assert!(rs[0]["reason"].as_str().unwrap().contains("not JSON"), "{}", rs[0]);
    assert!(rs[1..].iter().all(|r| r["outcome"] == "passed"), "{report}");
}

#[test]
fn unsupported_is_skipped_with_the_reason_and_an_error_code_is_judged() {
    let dir = script(
        "unsupported",
        &format!(
            "while IFS= read -r line; do\n{ABOUT}\n\
             case \"$line\" in *'\"op\":\"norm\"'*) printf '%s\\n' '{{\"unsupported\":true,\"reason\":\"no norm here\"}}';;\n\
             *) printf '%s\\n' '{{\"error\":\"invalid_quaternion\"}}';; esac\ndone\n"
        ),
    );
    let cmd = format!("sh {}/adapter.sh", dir.display());
    let (_, report, _) = run(&["--exec", &cmd, "--op", "norm", "--op", "normalize"]);
    let norm: Vec<&Value> = results(&report).iter().filter(|r| r["op"] == "norm").collect();
    assert!(
        norm.iter()
            .all(|r| r["outcome"] == "skipped" && r["reason"] == "unsupported: no norm here")
    );
    // normalize: exactly the vectors that expect invalid_quaternion pass.
    for r in results(&report).iter().filter(|r| r["op"] == "normalize") {
        let want = if r["expected"] == "invalid_quaternion" { "passed" } else { "failed" };
        assert_eq!(r["outcome"], want, "{r}");
    }
    assert_eq!(
        report["by_op"]["norm"]["skipped"].as_u64().unwrap() as usize,
        count_vectors("norm")
    );
}

#[test]
fn the_text_report_prints_the_about_line_and_a_missing_command_is_an_error() {
    let cmd = format!("'{VERSOR}' conformance --adapter");
    let out = std::process::Command::new(VERSOR)
        .args(["conformance", "--exec", &cmd, "--op", "dot"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("library: versor-core"), "{text}");
    let out = std::process::Command::new(VERSOR)
        .args(["conformance", "--exec", "/nonexistent/adapter", "--op", "dot"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did not start"));
}

fn python3() -> Option<&'static str> {
    let ok = std::process::Command::new("python3")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("skipped: no python3 on this machine (CI installs it)");
    }
    ok.then_some("python3")
}

#[test]
fn the_documented_example_adapter_is_the_committed_one_and_it_works() {
    let root = env!("CARGO_MANIFEST_DIR");
    let path = format!("{root}/conformance/adapters/python/_example/adapter.py");
    let code = std::fs::read_to_string(&path).unwrap();
    let doc = std::fs::read_to_string(format!("{root}/docs/conformance.md")).unwrap();
    assert!(
        doc.contains(&format!("```python\n{code}```")),
        "docs/conformance.md must show {path} verbatim"
    );
    let Some(python) = python3() else { return };
    let cmd = format!("{python} '{path}'");
    let (_, report, _) = run(&["--exec", &cmd, "--op", "conjugate", "--op", "norm"]);
    assert_eq!(report["about"]["library"], "example");
    assert_eq!(report["summary"]["errored"], 0, "{}", report["summary"]);
    for r in results(&report) {
        let want = match (r["op"].as_str().unwrap(), r["rule"].as_str().unwrap()) {
            ("norm", _) => "skipped",
            // The stand-in library never refuses anything, so the invalid vectors fail.
            (_, "error") => "failed",
            _ => "passed",
        };
        assert_eq!(r["outcome"], want, "{r}");
    }
}
