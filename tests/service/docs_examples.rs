//! The docs cannot drift: every `$ curl …` example in README.md and docs/*.md is run, with the
//! real `curl` binary, against the real server on a loopback port, and what it prints must be
//! exactly the output the docs show under it.
//!
//! An example is a line starting with `$ curl` inside a fenced block, its continuation lines
//! (ending in `\`), and the lines after it up to a blank line, the next `$ ` line or the end of
//! the block: that is the expected output. `localhost:8080` is replaced by the test server's
//! address; nothing else is changed.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::Server;
use versor::http::HttpConfig;

struct Example {
    /// `file:line` of the `$ curl` line, for the failure message.
    place: String,
    command: String,
    expected: String,
}

fn examples_in(path: &Path) -> Vec<Example> {
    let text = std::fs::read_to_string(path).expect("a readable doc");
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut in_block = false;
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            i += 1;
            continue;
        }
        let Some(first) = line.strip_prefix("$ curl").filter(|_| in_block) else {
            i += 1;
            continue;
        };
        let place = format!("{name}:{}", i + 1);
        let mut command = format!("curl{first}");
        while command.ends_with('\\') && i + 1 < lines.len() {
            command.pop();
            i += 1;
            command.push(' ');
            command.push_str(lines[i].trim_start());
        }
        i += 1;
        let mut expected = Vec::new();
        while i < lines.len() {
            let l = lines[i];
            if l.is_empty() || l.starts_with("$ ") || l.trim_start().starts_with("```") {
                break;
            }
            expected.push(l);
            i += 1;
        }
        out.push(Example { place, command, expected: expected.join("\n") });
    }
    out
}

fn docs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    let mut in_docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    in_docs.sort();
    files.extend(in_docs);
    files
}

#[test]
fn every_curl_example_in_the_docs_prints_what_the_docs_show() {
    let examples: Vec<Example> = docs().iter().flat_map(|p| examples_in(p)).collect();
    assert!(examples.len() >= 10, "only {} curl examples found", examples.len());
    assert!(
        Command::new("curl").arg("--version").output().is_ok_and(|o| o.status.success()),
        "this test runs the docs' examples with the real `curl`: install it"
    );

    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let server = rt.block_on(Server::http(HttpConfig::default()));
    let addr = server.http_addr();

    let mut failures = Vec::new();
    for ex in &examples {
        let command = ex.command.replace("localhost:8080", &addr.to_string());
        assert_ne!(command, ex.command, "{}: the example does not call localhost:8080", ex.place);
        let out = Command::new("sh")
            .args(["-c", &format!("{command} --max-time 10")])
            .output()
            .expect("sh runs");
        let got = String::from_utf8_lossy(&out.stdout);
        let got = got.strip_suffix('\n').unwrap_or(&got);
        if !out.status.success() || got != ex.expected {
            failures.push(format!(
                "{}: $ {}\n  the docs show: {}\n  the server printed: {} (exit {:?}{})",
                ex.place,
                ex.command,
                ex.expected,
                got,
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            ));
        }
    }
    rt.block_on(server.stop());
    assert!(
        failures.is_empty(),
        "{} of {} examples drifted:\n{}",
        failures.len(),
        examples.len(),
        failures.join("\n")
    );
    println!("{} curl examples from the docs printed what the docs show", examples.len());
}
