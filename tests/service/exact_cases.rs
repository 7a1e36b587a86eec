//! The hardest inputs the accuracy search found before issue 28's exact paths (each group's
//! worst, `tests/data/exact_cases.json`, made by scripts/accuracy/exact_cases.py with mpmath's
//! answers from the exact f64 inputs), through the operation table: every part of every answer
//! within 1 ε (2⁻⁵²) of the exact one, normwise. Before, these were up to 256 ε (power at
//! t ≈ 100), 9557 ε (align_vectors' rssd), 6 ε (rotate_vector near a half turn).

use serde_json::Value;
use versor::ops::{self, Limits};

const EPS: f64 = f64::EPSILON;

/// (got, exact hi, exact lo) of one part of an answer: a quaternion, a vector, a matrix, an
/// angle, or one item of a batch.
type Part = Vec<(f64, f64, f64)>;

fn pair(e: &Value) -> (f64, f64) {
    let p = e.as_array().expect("an exact number is [hi, lo]");
    (p[0].as_f64().unwrap(), p[1].as_f64().unwrap())
}

fn numbers(got: &[Value], exact: &[Value]) -> Option<Part> {
    got.iter()
        .zip(exact)
        .map(|(g, e)| {
            let (hi, lo) = pair(e);
            Some((g.as_f64()?, hi, lo))
        })
        .collect()
}

fn parts(got: &Value, exact: &Value, batch: bool, out: &mut Vec<Part>) {
    match got {
        Value::Number(g) => {
            let (hi, lo) = pair(exact);
            out.push(vec![(g.as_f64().unwrap(), hi, lo)]);
        }
        Value::Object(fields) => {
            let ex = exact.as_object().expect("the exact answer has the same fields");
            if fields.values().all(Value::is_number) {
                let got: Vec<Value> = ex.keys().map(|k| fields[k].clone()).collect();
                let exs: Vec<Value> = ex.values().cloned().collect();
                out.push(numbers(&got, &exs).unwrap());
            } else {
                for (k, e) in ex {
                    parts(&fields[k], e, batch, out);
                }
            }
        }
        Value::Array(items) => {
            let ex = exact.as_array().unwrap();
            assert_eq!(items.len(), ex.len());
            if items.iter().all(Value::is_number) {
                let all = numbers(items, ex).unwrap();
                let size = if batch { 4 } else { all.len() };
                out.extend(all.chunks(size).map(<[_]>::to_vec));
            } else if items.iter().all(Value::is_array) {
                // A matrix: one part.
                let mut part = Part::new();
                for (row, erow) in items.iter().zip(ex) {
                    part.extend(
                        numbers(row.as_array().unwrap(), erow.as_array().unwrap()).unwrap(),
                    );
                }
                out.push(part);
            } else {
                for (g, e) in items.iter().zip(ex) {
                    parts(g, e, batch, out);
                }
            }
        }
        _ => {}
    }
}

/// max|got − exact| / max|exact| in ε (absolute where the exact part is 0); got − hi is exact
/// wherever the error is small (Sterbenz), so the low part counts.
fn error(part: &Part) -> f64 {
    let scale = part.iter().fold(0.0_f64, |m, p| m.max(p.1.abs()));
    let d = part.iter().fold(0.0_f64, |m, &(g, hi, lo)| m.max(((g - hi) - lo).abs()));
    if scale == 0.0 { d / EPS } else { d / scale / EPS }
}

#[test]
fn the_old_worst_inputs_are_within_an_ulp() {
    let text = include_str!("../data/exact_cases.json");
    let data: Value = serde_json::from_str(text).unwrap();
    let cases = data["cases"].as_array().unwrap();
    assert!(cases.len() >= 90, "{} cases", cases.len());
    let limits = Limits::default();
    let mut failures = vec![];
    for case in cases {
        let op = case["op"].as_str().unwrap();
        let got = ops::call_json(op, &case["input"], &limits)
            .unwrap_or_else(|e| panic!("{op} ({}): {}", case["group"], e.code.as_str()));
        let mut ps = vec![];
        parts(&got, &case["exact"], op.ends_with("_batch"), &mut ps);
        assert!(!ps.is_empty(), "{op}: no numbers compared");
        let worst = ps.iter().map(error).fold(0.0, f64::max);
        if worst > 1.0 {
            failures.push(format!("{op} ({}): {worst:.2} ε", case["group"]));
        }
    }
    assert!(failures.is_empty(), "above 1 ε:\n{}", failures.join("\n"));
}
