//! The `versor` command line as a user types it: every flag that names a server takes
//! `host:port` and its URL and refuses anything else before it runs; the top-level help fits on a
//! screen; `versor serve` prints where to go once it listens.

use std::io::{BufRead as _, BufReader};
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

use versor::server::ServerConfig;

use crate::common::server::Server;

const VERSOR: &str = env!("CARGO_BIN_EXE_versor");

/// Runs `versor ARGS` to its end (at most a minute).
async fn versor(args: &[&str]) -> Output {
    let run = tokio::process::Command::new(VERSOR).args(args).kill_on_drop(true).output();
    tokio::time::timeout(Duration::from_secs(60), run)
        .await
        .unwrap_or_else(|_| panic!("versor {args:?} did not end within a minute"))
        .unwrap()
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Exit code 0, or the panic shows what was printed.
fn assert_success(out: &Output, what: &str) {
    assert_eq!(
        out.status.code(),
        Some(0),
        "{what}\nstdout: {}\nstderr: {}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

/// `127.0.0.1:P`, `http://127.0.0.1:P` and `http://127.0.0.1:P/` (and `grpc://` for gRPC).
fn forms(addr: std::net::SocketAddr, grpc: bool) -> Vec<String> {
    let mut forms = vec![addr.to_string(), format!("http://{addr}"), format!("http://{addr}/")];
    if grpc {
        forms.push(format!("grpc://{addr}"));
    }
    forms
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_takes_host_port_and_urls() {
    let server = Server::both(ServerConfig::default()).await;
    let (h, g) = (server.http_addr(), server.grpc_addr());
    for form in forms(h, false) {
        let out = versor(&["health", "--http", &form]).await;
        assert_success(&out, &form);
        assert_eq!(text(&out.stdout), format!("http://{h}/healthz: healthy\n"), "{form}");
    }
    for form in forms(g, true) {
        let out = versor(&["health", "--grpc", &form]).await;
        assert_success(&out, &form);
        assert_eq!(text(&out.stdout), format!("grpc://{g}: SERVING\n"), "{form}");
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn conformance_takes_host_port_and_urls() {
    let server = Server::both(ServerConfig::default()).await;
    let (h, g) = (server.http_addr(), server.grpc_addr());
    for form in forms(h, false) {
        let out = versor(&["conformance", "--http", &form, "--op", "conjugate"]).await;
        assert_success(&out, &form);
        let stdout = text(&out.stdout);
        assert!(
            stdout.starts_with(&format!("versor conformance against http://{h}\n")),
            "{stdout}"
        );
        assert!(stdout.contains(" 0 failed, 0 errored, 0 skipped"), "{form}: {stdout}");
    }
    for form in forms(g, true) {
        let out = versor(&["conformance", "--grpc", &form, "--op", "conjugate"]).await;
        assert_success(&out, &form);
        let stdout = text(&out.stdout);
        assert!(
            stdout.starts_with(&format!("versor conformance against grpc://{g}\n")),
            "{stdout}"
        );
        assert!(stdout.contains(" 0 failed, 0 errored, "), "{form}: {stdout}");
    }
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_bad_address_is_refused_before_anything_runs() {
    let http = "expected host:port or http://host:port[/], got ";
    let grpc = "expected host:port, http://host:port[/] or grpc://host:port[/], got ";
    let listen = "expected IP:port or http://IP:port[/]";
    let cases: &[(&[&str], &str)] = &[
        (&["health", "--http", "http://http://127.0.0.1:8080"], http),
        (&["health", "--http", "127.0.0.1"], http),
        (&["health", "--grpc", "grpc://http://127.0.0.1:50051"], grpc),
        (&["health", "--grpc", "https://127.0.0.1:50051"], grpc),
        (&["conformance", "--http", "https://127.0.0.1:8080"], http),
        (&["conformance", "--http", "127.0.0.1:8080/v1"], http),
        (&["conformance", "--grpc", "ftp://127.0.0.1:50051"], grpc),
        (&["conformance", "--grpc", "::1:50051"], grpc),
        (&["serve", "--otlp-endpoint", "collector"], grpc),
        (&["serve", "--http-addr", "localhost:8080"], listen),
        (&["--grpc-addr", "127.0.0.1"], listen),
        (&["serve", "--metrics-addr", "https://127.0.0.1:9090"], listen),
    ];
    for (args, message) in cases {
        let start = Instant::now();
        let out = versor(args).await;
        let stderr = text(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?} printed {}", text(&out.stdout));
        // Refused by the parser: nothing is connected to or bound.
        assert!(start.elapsed() < Duration::from_secs(10), "{args:?} took {:?}", start.elapsed());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_top_level_help_fits_a_screen() {
    let out = versor(&["--help"]).await;
    assert_success(&out, "--help");
    let help = text(&out.stdout);
    assert!(help.lines().count() < 40, "{} lines:\n{help}", help.lines().count());
    for command in ["serve", "openapi", "ops", "conformance", "health"] {
        assert!(help.contains(&format!("\n  {command} ")), "{command} missing:\n{help}");
    }
    assert!(help.contains("`versor serve --help`"), "{help}");
    assert!(!help.contains("--max-connections"), "{help}");

    let out = versor(&["serve", "--help"]).await;
    assert_success(&out, "serve --help");
    let help = text(&out.stdout);
    for flag in ["--http-addr", "--grpc-addr", "--max-connections", "--tls-cert"] {
        assert!(help.contains(flag), "{flag} missing:\n{help}");
    }
}

/// `versor` with no command, its serve flags at the top level (one of them hidden from the
/// help), an `http://` listen address: it serves, and its banner names the ports it got.
#[test]
fn the_banner_names_the_bound_urls() {
    let mut child = std::process::Command::new(VERSOR)
        .args(["--http-addr", "http://127.0.0.1:0", "--grpc-addr", "127.0.0.1:0"])
        .args(["--max-concurrency", "64"])
        .env_remove("RUST_LOG")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let mut log = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    while !log.iter().any(|l: &String| l.starts_with("  gRPC ")) {
        match rx.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
            Ok(line) => log.push(line),
            Err(_) => break,
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    let all = log.join("\n");
    let addr = |message: &str| -> String {
        let line = log.iter().find(|l| l.contains(message)).unwrap_or_else(|| panic!("{all}"));
        line.rsplit_once("addr=").unwrap().1.split_whitespace().next().unwrap().to_owned()
    };
    let (http, grpc) = (addr("HTTP listening"), addr("gRPC listening"));
    assert!(!http.ends_with(":0") && !grpc.ends_with(":0"), "{all}");
    for want in [
        format!("  playground  http://{http}/"),
        format!("  API docs    http://{http}/docs"),
        format!("  gRPC        {grpc}  (grpcurl -plaintext {grpc} list)"),
    ] {
        assert!(log.contains(&want), "{want:?} missing:\n{all}");
    }
    assert!(log.iter().any(|l| l.ends_with(" is serving") && l.contains("versor ")), "{all}");
}
