//! The operation table over stdin and stdout, for the accuracy search (scripts/accuracy/):
//! each input line is `{"op": "...", "input": {...}}`, each output line is `{"output": ...}`
//! or `{"error": "<code>"}`, in the same order. Numbers are printed as the shortest decimal
//! that reads back as the same f64 (serde_json with `float_roundtrip`), so nothing is lost.
//!
//!     cargo build --release --locked --example probe
//!     target/release/examples/probe < requests.jsonl > answers.jsonl

use std::io::{BufRead, BufWriter, Write};

use serde_json::{Value, json};
use versor::ops::{self, Limits};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let limits = Limits::default();
    let stdin = std::io::stdin().lock();
    let mut out = BufWriter::with_capacity(1 << 20, std::io::stdout().lock());
    for line in stdin.lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match serde_json::from_str::<Value>(&line) {
            Ok(Value::Object(mut request)) => {
                match (request.remove("op"), request.remove("input")) {
                    (Some(Value::String(op)), Some(input)) => {
                        match ops::call_json(&op, &input, &limits) {
                            Ok(output) => json!({ "output": output }),
                            Err(e) => json!({ "error": e.code.as_str() }),
                        }
                    }
                    _ => json!({ "error": "probe: a line needs \"op\" and \"input\"" }),
                }
            }
            _ => json!({ "error": "probe: a line must be a JSON object" }),
        };
        serde_json::to_writer(&mut out, &answer)?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(())
}
