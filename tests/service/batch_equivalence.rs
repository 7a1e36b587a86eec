//! Every single-item vector of the conversions, `rotate_vector` and `multiply` also goes through
//! the batch path: `convert` / `rotate_vectors` / `compose` with N = 1, and all the valid ones
//! of an op (with the same options) in one batch of many, repeated past the parallel threshold.
//! The answers must be bit-identical to the single operation's, and an invalid input must fail
//! with the same code. Exceptions would be named in `EXPLAINED`; there are none.

use crate::common;
use serde_json::{Value, json};
use versor::batch::PAR_MIN_ITEMS;
use versor::ops::{self, Limits};

/// Vector ids whose batch answer may differ from the single operation, each with the reason
/// (docs/performance.md). Empty: every item is bit-identical.
const EXPLAINED: &[(&str, &str)] = &[];

/// The data fields of a batch request, by name.
type Fields = Vec<(&'static str, Vec<Value>)>;

/// A valid vector in a group: id, request without data, data, the single answer, its lock.
type Member = (String, Value, Fields, Vec<f64>, bool);

const OPS: &[&str] = &[
    "from_matrix",
    "to_matrix",
    "from_euler",
    "to_euler",
    "from_axis_angle",
    "to_axis_angle",
    "from_rotation_vector",
    "to_rotation_vector",
    "from_mrp",
    "to_mrp",
    "rotate_vector",
    "multiply",
];

fn wxyz(q: &Value) -> Option<Vec<Value>> {
    if q.as_object()?.len() != 4 {
        return None;
    }
    ["w", "x", "y", "z"].iter().map(|k| q.get(k).cloned()).collect()
}

fn list(v: &Value, n: usize) -> Option<Vec<Value>> {
    v.as_array().filter(|a| a.len() == n).cloned()
}

fn flat_matrix(m: &Value) -> Option<Vec<Value>> {
    let rows = list(m, 3)?;
    let mut out = Vec::new();
    for r in rows {
        out.extend(list(&r, 3)?);
    }
    Some(out)
}

/// The batch request of one single-op input as (batch op, request without the data, the data
/// fields), or None when the input cannot be expressed (a malformed single request).
fn batch_of(op: &str, input: &Value) -> Option<(&'static str, Value, Fields)> {
    let o = input.as_object()?;
    let opt = |k: &str| o.get(k).cloned();
    let allowed: &[&str] = match op {
        "from_matrix" => &["matrix", "orthonormalize", "tolerance"],
        "from_euler" => &["seq", "angles", "degrees"],
        "to_euler" => &["q", "seq", "degrees"],
        "from_axis_angle" => &["axis", "angle", "degrees"],
        "from_rotation_vector" => &["rotation_vector", "degrees"],
        "to_axis_angle" | "to_rotation_vector" => &["q", "degrees"],
        "from_mrp" => &["mrp"],
        "to_matrix" | "to_mrp" => &["q"],
        "rotate_vector" => &["q", "v"],
        "multiply" => &["a", "b"],
        _ => return None,
    };
    if o.keys().any(|k| !allowed.contains(&k.as_str())) {
        return None;
    }
    let to_of = |to: &str| {
        let mut r = json!({"from": "quaternion", "to": to});
        for k in ["seq", "degrees"] {
            if let Some(v) = opt(k) {
                r[k] = v;
            }
        }
        r
    };
    let from_of = |from: &str| {
        let mut r = json!({"from": from, "to": "quaternion"});
        for k in ["seq", "degrees", "orthonormalize", "tolerance"] {
            if let Some(v) = opt(k) {
                r[k] = v;
            }
        }
        r
    };
    Some(match op {
        "from_matrix" => {
            ("convert", from_of("matrix"), vec![("data", flat_matrix(o.get("matrix")?)?)])
        }
        "from_euler" => ("convert", from_of("euler"), vec![("data", list(o.get("angles")?, 3)?)]),
        "from_axis_angle" => {
            let mut d = list(o.get("axis")?, 3)?;
            d.push(o.get("angle")?.clone());
            ("convert", from_of("axis_angle"), vec![("data", d)])
        }
        "from_rotation_vector" => (
            "convert",
            from_of("rotation_vector"),
            vec![("data", list(o.get("rotation_vector")?, 3)?)],
        ),
        "from_mrp" => ("convert", from_of("mrp"), vec![("data", list(o.get("mrp")?, 3)?)]),
        "to_matrix" => ("convert", to_of("matrix"), vec![("data", wxyz(o.get("q")?)?)]),
        "to_euler" => ("convert", to_of("euler"), vec![("data", wxyz(o.get("q")?)?)]),
        "to_axis_angle" => ("convert", to_of("axis_angle"), vec![("data", wxyz(o.get("q")?)?)]),
        "to_rotation_vector" => {
            ("convert", to_of("rotation_vector"), vec![("data", wxyz(o.get("q")?)?)])
        }
        "to_mrp" => ("convert", to_of("mrp"), vec![("data", wxyz(o.get("q")?)?)]),
        "rotate_vector" => (
            "rotate_vectors",
            json!({}),
            vec![("quaternions", wxyz(o.get("q")?)?), ("vectors", list(o.get("v")?, 3)?)],
        ),
        "multiply" => {
            ("compose", json!({}), vec![("a", wxyz(o.get("a")?)?), ("b", wxyz(o.get("b")?)?)])
        }
        _ => return None,
    })
}

fn num(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

/// The single response as the flat numbers a batch item gives, plus its gimbal flag.
fn single_as_item(op: &str, resp: &Value) -> (Vec<f64>, bool) {
    let q = |v: &Value| ["w", "x", "y", "z"].iter().map(|k| num(&v[*k])).collect::<Vec<_>>();
    let v3 = |v: &Value| v.as_array().expect("a list").iter().map(num).collect::<Vec<_>>();
    match op {
        "to_matrix" => (resp["matrix"].as_array().unwrap().iter().flat_map(&v3).collect(), false),
        "to_euler" => (v3(&resp["angles"]), resp["gimbal_lock"].as_bool().unwrap()),
        "to_axis_angle" => {
            let mut a = v3(&resp["axis"]);
            a.push(num(&resp["angle"]));
            (a, false)
        }
        "to_rotation_vector" => (v3(&resp["rotation_vector"]), false),
        "to_mrp" => (v3(&resp["mrp"]), false),
        "rotate_vector" => (v3(&resp["vector"]), false),
        _ => (q(&resp["quaternion"]), false),
    }
}

fn output_field(batch_op: &str) -> &'static str {
    match batch_op {
        "convert" => "data",
        "rotate_vectors" => "vectors",
        _ => "quaternions",
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn request(base: &Value, fields: &[(&str, Vec<Value>)]) -> Value {
    let mut r = base.clone();
    for (k, v) in fields {
        r[*k] = Value::Array(v.clone());
    }
    r
}

#[test]
fn every_single_vector_gives_the_same_bits_through_the_batch_path() {
    let cases = common::cases();
    let limits = Limits::default();
    let mut failures = Vec::new();
    let (mut compared, mut skipped) = (0, 0);
    // valid inputs grouped by batch op and options, for the batches of many
    let mut groups: std::collections::BTreeMap<String, Vec<Member>> = Default::default();
    for case in cases.iter().filter(|c| OPS.contains(&c.op.as_str())) {
        let id = case.test.id.clone();
        let Some((bop, base, fields)) = batch_of(&case.op, &case.test.input) else {
            skipped += 1;
            continue;
        };
        let single = ops::call_json(&case.op, &case.test.input, &limits);
        let batch = ops::call_json(bop, &request(&base, &fields), &limits);
        let explained = EXPLAINED.iter().any(|(e, _)| *e == id);
        compared += 1;
        match (single, batch) {
            (Ok(s), Ok(b)) => {
                let (want, lock) = single_as_item(&case.op, &s);
                let got: Vec<f64> =
                    b[output_field(bop)].as_array().unwrap().iter().map(num).collect();
                let got_lock = b.get("gimbal_lock").is_some_and(|l| l == &json!([0]));
                if (bits(&want) != bits(&got) || lock != got_lock) && !explained {
                    failures.push(format!(
                        "{id}: single {want:?} (lock {lock}), batch {got:?} (lock {got_lock})"
                    ));
                }
                let key = format!("{bop} {base}");
                groups.entry(key).or_default().push((id, base, fields, want, lock));
            }
            (Err(s), Err(b)) if s.code == b.code => {}
            (s, b) => failures.push(format!(
                "{id}: single {:?}, batch {:?}",
                s.map_err(|e| e.code),
                b.map_err(|e| e.code)
            )),
        }
    }
    // Batches of many: all the valid inputs of a group, repeated past the parallel threshold.
    let mut batched = 0;
    for (key, members) in &groups {
        let bop = key.split(' ').next().unwrap();
        let base = &members[0].1;
        let reps = if bop == "convert" { PAR_MIN_ITEMS / members.len() + 1 } else { 3 };
        let mut fields: Vec<(&str, Vec<Value>)> =
            members[0].2.iter().map(|(k, _)| (*k, vec![])).collect();
        for _ in 0..reps {
            for m in members {
                for (slot, (_, v)) in fields.iter_mut().zip(&m.2) {
                    slot.1.extend(v.iter().cloned());
                }
            }
        }
        let resp = ops::call_json(bop, &request(base, &fields), &limits)
            .unwrap_or_else(|e| panic!("{key}: the batch of many fails: {e}"));
        let out: Vec<f64> = resp[output_field(bop)].as_array().unwrap().iter().map(num).collect();
        let locks: Vec<usize> = resp
            .get("gimbal_lock")
            .map(|l| l.as_array().unwrap().iter().map(|x| x.as_u64().unwrap() as usize).collect())
            .unwrap_or_default();
        let w = out.len() / (reps * members.len());
        for r in 0..reps {
            for (k, m) in members.iter().enumerate() {
                let i = r * members.len() + k;
                let explained = EXPLAINED.iter().any(|(e, _)| *e == m.0);
                if bits(&out[i * w..(i + 1) * w]) != bits(&m.3) && !explained {
                    failures.push(format!(
                        "{} (item {i} of a batch): {:?} vs {:?}",
                        m.0,
                        &out[i * w..(i + 1) * w],
                        m.3
                    ));
                }
                if locks.binary_search(&i).is_ok() != m.4 {
                    failures.push(format!("{} (item {i} of a batch): gimbal_lock differs", m.0));
                }
                batched += 1;
            }
        }
    }
    assert!(compared > 500, "only {compared} vectors compared ({skipped} malformed ones skipped)");
    assert!(failures.is_empty(), "{} differences:\n{}", failures.len(), failures.join("\n"));
    println!(
        "{compared} vectors bit-identical one by one, {batched} items in batches; {skipped} malformed skipped"
    );
}

#[test]
fn batch_limits_and_shapes() {
    let limits = Limits { max_items: 2, ..Limits::default() };
    let r = json!({"from": "quaternion", "to": "matrix", "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0]});
    let e = ops::call_json("convert", &r, &limits).unwrap_err();
    assert_eq!((e.code.as_str(), e.field.as_deref()), ("batch_too_large", Some("data")));
    let r =
        json!({"quaternions": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0], "vectors": [1.0, 0, 0]});
    assert_eq!(
        ops::call_json("rotate_vectors", &r, &limits).unwrap_err().code.as_str(),
        "batch_too_large"
    );
    let r = json!({"a": [1.0, 0, 0, 0], "b": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0]});
    assert_eq!(
        ops::call_json("compose", &r, &limits).unwrap_err().code.as_str(),
        "batch_too_large"
    );
    let r = json!({"from": "matrix", "to": "quaternion", "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 2.0]});
    let e = ops::call_json("convert", &r, &Limits::default()).unwrap_err();
    assert_eq!(e.code.as_str(), "shape_mismatch");
    assert!(e.message.contains("item 2"), "{}", e.message);
    let r = json!({"from": "matrix", "to": "quaternion", "data": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0, 1.0, 0, 0, 0, 1.0, 0, 0, 0, 2.0]});
    let e = ops::call_json("convert", &r, &Limits::default()).unwrap_err();
    assert_eq!((e.code.as_str(), e.field.as_deref()), ("not_a_rotation", Some("data")));
    assert!(e.message.starts_with("item 1: "), "{}", e.message);
}

/// The batch forms of issue 18 (`{op}_batch`), the same way: each single vector of the op as a
/// batch of one, and all the valid ones with the same options in one batch of many, repeated
/// past the parallel threshold. Every item must carry the single answer's bits, and every
/// invalid single input must fail with the same code through the batch.
mod batch_forms {
    use super::*;

    const SINGLE: &[&str] = &[
        "inverse",
        "relative",
        "angular_distance",
        "magnitude",
        "power",
        "slerp",
        "approx_equal",
        "mean",
    ];

    /// A valid vector in a group: id, data fields, the single answer's numbers and flags.
    type Item = (String, Fields, Vec<f64>, Vec<bool>);

    /// The batch request of a single input: (batch op, options, data fields).
    fn batch_form(op: &str, input: &Value) -> Option<(String, Value, Fields)> {
        let o = input.as_object()?;
        let (allowed, data): (&[&str], &[(&'static str, &str)]) = match op {
            "inverse" => (&["q"], &[("quaternions", "q")]),
            "magnitude" => (&["q", "degrees"], &[("quaternions", "q")]),
            "relative" => (&["a", "b"], &[("a", "a"), ("b", "b")]),
            "angular_distance" => (&["a", "b", "degrees"], &[("a", "a"), ("b", "b")]),
            "approx_equal" => (&["a", "b", "atol", "degrees"], &[("a", "a"), ("b", "b")]),
            "power" => (&["q", "t"], &[("quaternions", "q"), ("t", "t")]),
            "slerp" => (&["q0", "q1", "t", "shortest"], &[("q0", "q0"), ("q1", "q1"), ("t", "t")]),
            "mean" => (&["quaternions", "weights"], &[("quaternions", "quaternions")]),
            _ => return None,
        };
        if o.keys().any(|k| !allowed.contains(&k.as_str())) {
            return None;
        }
        let mut opts = json!({});
        for k in allowed {
            if let Some(v) = o.get(*k).filter(|_| data.iter().all(|(_, s)| s != k)) {
                opts[*k] = v.clone();
            }
        }
        let mut fields = Vec::new();
        for (name, src) in data {
            let v = o.get(*src)?;
            let flat = match (*src, v) {
                ("t", t) if !t.is_array() => vec![t.clone()],
                ("quaternions", Value::Array(qs)) => {
                    let mut f = Vec::new();
                    for q in qs {
                        f.extend(wxyz(q)?);
                    }
                    f
                }
                ("quaternions", _) => return None,
                (_, q) => wxyz(q)?,
            };
            fields.push((*name, flat));
        }
        Some((format!("{op}_batch"), opts, fields))
    }

    /// The single answer as the numbers (and flags) a batch item carries.
    fn single_item(op: &str, resp: &Value) -> (Vec<f64>, Vec<bool>) {
        let q = |v: &Value| ["w", "x", "y", "z"].iter().map(|k| num(&v[*k])).collect::<Vec<_>>();
        match op {
            "angular_distance" | "magnitude" => (vec![num(&resp["angle"])], vec![]),
            "approx_equal" => (vec![num(&resp["angle"])], vec![resp["equal"].as_bool().unwrap()]),
            "mean" => (q(&resp["quaternion"]), vec![resp.get("warnings").is_some()]),
            _ => (q(&resp["quaternion"]), vec![]),
        }
    }

    fn batch_items(op: &str, resp: &Value) -> (Vec<f64>, Vec<bool>) {
        let nums = |k: &str| resp[k].as_array().unwrap().iter().map(num).collect::<Vec<_>>();
        match op {
            "angular_distance" | "magnitude" => (nums("angles"), vec![]),
            "approx_equal" => (
                nums("angles"),
                resp["equal"].as_array().unwrap().iter().map(|b| b.as_bool().unwrap()).collect(),
            ),
            "mean" => single_item(op, resp),
            _ => (nums("quaternions"), vec![]),
        }
    }

    #[test]
    fn every_single_vector_gives_the_same_bits_through_its_batch_form() {
        let cases = common::cases();
        let limits = Limits::default();
        let mut failures = Vec::new();
        let mut groups: std::collections::BTreeMap<String, Vec<Item>> = Default::default();
        let mut compared = 0;
        for case in cases.iter().filter(|c| SINGLE.contains(&c.op.as_str())) {
            let Some((bop, opts, fields)) = batch_form(&case.op, &case.test.input) else {
                continue;
            };
            let id = &case.test.id;
            let single = ops::call_json(&case.op, &case.test.input, &limits);
            let batch = ops::call_json(&bop, &request(&opts, &fields), &limits);
            compared += 1;
            match (single, batch) {
                (Ok(s), Ok(b)) => {
                    let want = single_item(&case.op, &s);
                    let got = batch_items(&case.op, &b);
                    if bits(&want.0) != bits(&got.0) || want.1 != got.1 {
                        failures.push(format!("{id}: single {want:?}, batch {got:?}"));
                    }
                    if case.op != "mean" {
                        groups.entry(format!("{bop} {opts}")).or_default().push((
                            id.clone(),
                            fields,
                            want.0,
                            want.1,
                        ));
                    }
                }
                (Err(s), Err(b)) if s.code == b.code => {}
                (s, b) => failures.push(format!(
                    "{id}: single {:?}, batch {:?}",
                    s.map_err(|e| e.code),
                    b.map_err(|e| e.code)
                )),
            }
        }
        let mut batched = 0;
        for (key, members) in &groups {
            let (bop, opts) = key.split_once(' ').unwrap();
            let opts: Value = serde_json::from_str(opts).unwrap();
            let op = bop.trim_end_matches("_batch");
            let reps = PAR_MIN_ITEMS / members.len() + 1;
            let mut fields: Fields = members[0].1.iter().map(|(k, _)| (*k, vec![])).collect();
            for _ in 0..reps {
                for m in members {
                    for (slot, (_, v)) in fields.iter_mut().zip(&m.1) {
                        slot.1.extend(v.iter().cloned());
                    }
                }
            }
            let resp = ops::call_json(bop, &request(&opts, &fields), &limits)
                .unwrap_or_else(|e| panic!("{key}: the batch of many fails: {e}"));
            let (out, flags) = batch_items(op, &resp);
            let w = out.len() / (reps * members.len());
            for r in 0..reps {
                for (k, m) in members.iter().enumerate() {
                    let i = r * members.len() + k;
                    let flag = flags.get(i).map(|f| vec![*f]).unwrap_or_default();
                    if bits(&out[i * w..(i + 1) * w]) != bits(&m.2) || flag != m.3 {
                        failures.push(format!("{} (item {i} of a batch of many) differs", m.0));
                    }
                    batched += 1;
                }
            }
        }
        assert!(compared > 300, "only {compared} vectors compared");
        assert!(failures.is_empty(), "{} differences:\n{}", failures.len(), failures.join("\n"));
        println!(
            "{compared} vectors bit-identical through their batch form, {batched} items in batches"
        );
    }

    #[test]
    fn batch_forms_enforce_the_item_limit_on_every_operand() {
        let limits = Limits { max_items: 2, ..Limits::default() };
        let q3: Vec<f64> = [1.0, 0.0, 0.0, 0.0].repeat(3);
        let q1 = vec![1.0, 0.0, 0.0, 0.0];
        for (op, body, field) in [
            ("inverse_batch", json!({"quaternions": q3}), "quaternions"),
            ("magnitude_batch", json!({"quaternions": q3}), "quaternions"),
            ("relative_batch", json!({"a": q1, "b": q3}), "b"),
            ("angular_distance_batch", json!({"a": q3, "b": q1}), "a"),
            ("approx_equal_batch", json!({"a": q3, "b": q3}), "a"),
            ("power_batch", json!({"quaternions": q1, "t": [0.1, 0.2, 0.3]}), "t"),
            ("slerp_batch", json!({"q0": q1, "q1": q1, "t": [0.1, 0.2, 0.3]}), "t"),
            ("mean_batch", json!({"quaternions": q3}), "quaternions"),
        ] {
            let e = ops::call_json(op, &body, &limits).unwrap_err();
            assert_eq!(
                (e.code.as_str(), e.field.as_deref()),
                ("batch_too_large", Some(field)),
                "{op}"
            );
        }
        // An item error names its index, as convert's do.
        let body = json!({"quaternions": [1.0, 0, 0, 0, 0.0, 0, 0, 0]});
        let e = ops::call_json("magnitude_batch", &body, &Limits::default()).unwrap_err();
        assert_eq!((e.code.as_str(), e.item), ("invalid_quaternion", Some(1)));
    }
}
