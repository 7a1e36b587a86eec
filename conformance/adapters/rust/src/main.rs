//! versor conformance adapters for Rust libraries: `versor-rust-adapters nalgebra|glam|cgmath`
//! speaks the `versor conformance --exec` protocol (docs/conformance.md, section 3): one JSON
//! request per line on stdin, one JSON answer per line on stdout, strictly in turn.
//!
//! This file is the protocol and the wire shapes; each library's mapping is its own module.

mod cgmath_adapter;
mod glam_adapter;
mod nalgebra_adapter;
mod wire;

use std::io::{BufRead, Write};
use std::panic::{AssertUnwindSafe, catch_unwind};

use serde_json::{Value, json};

pub use wire::{Answer, Args, Outcome};

type Call = fn(&str, &Args) -> Outcome;

fn main() {
    let lib = std::env::args().nth(1).unwrap_or_default();
    let (call, version): (Call, &str) = match lib.as_str() {
        "nalgebra" => (nalgebra_adapter::call, env!("VERSION_NALGEBRA")),
        "glam" => (glam_adapter::call, env!("VERSION_GLAM")),
        "cgmath" => (cgmath_adapter::call, env!("VERSION_CGMATH")),
        _ => {
            eprintln!("usage: versor-rust-adapters nalgebra|glam|cgmath");
            std::process::exit(2);
        }
    };
    let about = json!({"library": lib, "version": version, "language": "rust", "adapter": "0.1"});
    // A panic is an answer ({"error": "raised"}), not a crash: say it in one line on stderr.
    std::panic::set_hook(Box::new(|info| eprintln!("versor-rust-adapters: {info}")));

    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        if line.trim().is_empty() {
            continue;
        }
        let answer = answer(&lib, &about, call, &line);
        let _ = writeln!(out, "{answer}");
        let _ = out.flush();
    }
}

fn answer(lib: &str, about: &Value, call: Call, line: &str) -> Value {
    let req: Value = match serde_json::from_str(line) {
        Ok(v) => v,
        Err(e) => return json!({"error": "malformed_request", "detail": format!("not JSON: {e}")}),
    };
    let op = req.get("op").and_then(Value::as_str).unwrap_or("");
    if op == "about" {
        return about.clone();
    }
    let Some(schema) = wire::schema(op) else {
        return wire::unsupported(format!("{lib} adapter: no operation {op}"));
    };
    let args = match wire::parse(schema, req.get("input").unwrap_or(&Value::Null)) {
        Ok(a) => a,
        Err(why) => {
            return wire::unsupported(format!(
                "malformed request ({why}): the library takes typed arguments, so there is nothing to call"
            ));
        }
    };
    match catch_unwind(AssertUnwindSafe(|| call(op, &args))) {
        Ok(Ok(body)) => body,
        Ok(Err(Answer::Unsupported(reason))) => wire::unsupported(reason),
        Ok(Err(Answer::Error(code, detail))) => json!({"error": code, "detail": detail}),
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic".into());
            json!({"error": "raised", "detail": format!("panicked: {msg}")})
        }
    }
}
