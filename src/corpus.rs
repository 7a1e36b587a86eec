//! The test-vector corpus (`vectors/`): loading it and judging a response by a vector's rule.
//!
//! One implementation of the rules serves the core's tests, the HTTP and gRPC contract tests and
//! `versor conformance`, so they cannot drift apart. The rules are specified in
//! `vectors/README.md`; a runner in another language reimplements that text. The checks here
//! deliberately use none of the core's conversions (the Euler rule rebuilds rotations from
//! elementary axis rotations), so a bug in the core cannot vouch for itself.

use std::collections::BTreeMap;
use std::path::Path;

use include_dir::{Dir, include_dir};
use serde::Deserialize;
use serde_json::Value;

/// The corpus as it was when this binary was built, so the conformance tool works anywhere.
static EMBEDDED: Dir<'_> = include_dir!("$CARGO_MANIFEST_DIR/vectors");

/// One file of the corpus.
#[derive(Debug, Clone, Deserialize)]
pub struct VectorFile {
    /// The operation of every test in the file; absent where each test names its own.
    #[serde(default)]
    pub op: Option<String>,
    #[serde(rename = "numberOfTests")]
    pub number_of_tests: usize,
    pub tests: Vec<TestVector>,
}

/// One test vector.
#[derive(Debug, Clone, Deserialize)]
pub struct TestVector {
    pub id: String,
    /// Set in files that mix operations (the lecture's examples).
    #[serde(default)]
    pub op: Option<String>,
    #[serde(default)]
    pub comment: String,
    #[serde(default)]
    pub flags: Vec<String>,
    /// Exactly the request body of `POST /v1/{op}`.
    pub input: Value,
    /// `"valid"` or `"invalid"`.
    pub result: String,
    #[serde(default)]
    pub expected: Option<Value>,
    #[serde(default)]
    pub rule: Option<String>,
    #[serde(default)]
    pub tol: Option<f64>,
    /// The error code an invalid vector must produce.
    #[serde(default)]
    pub error: Option<String>,
}

/// A test with the operation it exercises resolved.
#[derive(Debug, Clone)]
pub struct Case {
    pub op: String,
    pub test: TestVector,
}

/// What an implementation answered: a response body, or an error code.
pub type Answer = std::result::Result<Value, String>;

/// Parses every `*.json` file of a corpus directory's top level, in name order.
pub fn load_dir(dir: &Path) -> Result<Vec<Case>, String> {
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    names.sort();
    let mut files = Vec::new();
    for path in names {
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push((path.display().to_string(), text));
    }
    cases(files.iter().map(|(n, t)| (n.as_str(), t.as_str())))
}

/// The corpus compiled into this binary.
pub fn load_embedded() -> Result<Vec<Case>, String> {
    let mut files: Vec<_> = EMBEDDED
        .files()
        .filter(|f| f.path().extension().is_some_and(|x| x == "json"))
        .filter_map(|f| Some((f.path().display().to_string(), f.contents_utf8()?)))
        .collect();
    files.sort();
    cases(files.iter().map(|(n, t)| (n.as_str(), *t)))
}

fn cases<'a>(files: impl Iterator<Item = (&'a str, &'a str)>) -> Result<Vec<Case>, String> {
    let mut out = Vec::new();
    for (name, text) in files {
        let file: VectorFile = serde_json::from_str(text).map_err(|e| format!("{name}: {e}"))?;
        if file.number_of_tests != file.tests.len() {
            return Err(format!(
                "{name}: numberOfTests is {} but there are {} tests",
                file.number_of_tests,
                file.tests.len()
            ));
        }
        for test in file.tests {
            let op = test
                .op
                .clone()
                .or_else(|| file.op.clone().filter(|o| o != "mixed"))
                .ok_or_else(|| format!("{name}: test {} names no op", test.id))?;
            out.push(Case { op, test });
        }
    }
    Ok(out)
}

/// Judges one answer: `Ok(())` when it satisfies the vector, else why not.
pub fn check(case: &Case, answer: &Answer) -> Result<(), String> {
    let t = &case.test;
    match (t.result.as_str(), answer) {
        ("invalid", Err(code)) => {
            let want = t.error.as_deref().unwrap_or("");
            if code == want { Ok(()) } else { Err(format!("expected error {want}, got {code}")) }
        }
        ("invalid", Ok(body)) => Err(format!(
            "expected error {}, got a result: {body}",
            t.error.as_deref().unwrap_or("?")
        )),
        ("valid", Err(code)) => Err(format!("expected a result, got error {code}")),
        ("valid", Ok(body)) => {
            let expected = t.expected.as_ref().ok_or("valid vector without expected")?;
            let tol = t.tol.unwrap_or(0.0);
            let rule = t.rule.as_deref().unwrap_or("abs");
            judge(rule, tol, case, expected, body, &mut Judging::default()).map_err(|why| {
                format!("rule {rule} (tol {tol:e}): {why}; expected {expected}, got {body}")
            })
        }
        (other, _) => Err(format!("unknown result kind {other:?}")),
    }
}

/// ε, the gap between 1 and the next f64: the unit of [`error_eps`].
pub const EPS: f64 = f64::EPSILON;

/// How far a valid vector's answer is from the expected one, in units of ε = 2⁻⁵², whether or
/// not it is within the vector's tolerance: normwise relative,
/// `max_i |got_i − exp_i| / max_i |exp_i| / ε`, over exactly the pairs of numbers the vector's
/// rule compares (the rule's own code records them as it judges, with its tolerance set aside):
/// a quaternion with the sign that matches best, Euler and Davenport angles as the quaternions
/// the rule rebuilds from them, `align_single` as R(q)·b̂ against â. Where every expected
/// number is 0 the divisor is 1 (the `rel` rule's yardstick), so the error is absolute there.
/// Booleans and strings count for nothing.
///
/// `None` when there is nothing to measure: an invalid vector, a rule that compares no pair
/// (`haar_statistics`), or an answer without the expected shape (a missing field, a string
/// such as `"NaN"` where a number goes). Capped at `f64::MAX`.
#[must_use]
pub fn error_eps(case: &Case, body: &Value) -> Option<f64> {
    let t = &case.test;
    if t.result != "valid" {
        return None;
    }
    let expected = t.expected.as_ref()?;
    let rule = t.rule.as_deref().unwrap_or("abs");
    let mut j = Judging { measuring: true, tol: t.tol.unwrap_or(0.0), pairs: Vec::new() };
    judge(rule, f64::INFINITY, case, expected, body, &mut j).ok()?;
    normwise_eps(&j.pairs)
}

/// `max |g − e| / max |e| / ε` over `(e, g)` pairs (divisor 1 where every `e` is 0); `None`
/// for no pairs or a non-finite number.
#[must_use]
pub fn normwise_eps(pairs: &[(f64, f64)]) -> Option<f64> {
    if pairs.is_empty() || pairs.iter().any(|(e, g)| !e.is_finite() || !g.is_finite()) {
        return None;
    }
    let size = pairs.iter().fold(0.0_f64, |m, (e, _)| m.max(e.abs()));
    let diff = pairs.iter().fold(0.0_f64, |m, (e, g)| m.max((g - e).abs()));
    let size = if size == 0.0 { 1.0 } else { size };
    Some((diff / size / EPS).min(f64::MAX))
}

/// A rule's working state. Judging, every number comparison is recorded in `pairs`; when
/// `measuring` (for [`error_eps`], with an infinite tolerance) the checks that are not about
/// numbers (flags, strings, ranges) are skipped, so that every pair is reached.
#[derive(Default)]
struct Judging {
    measuring: bool,
    /// Measuring, the vector's own tolerance, for where it picks a branch rather than a verdict
    /// (whether an axis-angle answer is a half turn, whose axis sign is free).
    tol: f64,
    pairs: Vec<(f64, f64)>,
}

fn judge(
    rule: &str,
    tol: f64,
    case: &Case,
    exp: &Value,
    got: &Value,
    j: &mut Judging,
) -> Result<(), String> {
    match rule {
        "abs" => compare(exp, got, tol, "$", j),
        "rel" => compare(exp, got, tol * scale(exp), "$", j),
        "rotation" => rotation_rule(exp, got, tol, j),
        "rel_parts" => rel_parts_rule(exp, got, tol, j),
        "euler" => euler_rule(case, exp, got, tol, j),
        "axis_angle" => axis_angle_rule(exp, got, tol, j),
        "align_single" => align_single_rule(case, exp, got, tol, j),
        "haar_statistics" => haar_rule(exp, got, tol),
        "rotation_items" => rotation_items_rule(exp, got, tol, j),
        "euler_items" => euler_items_rule(case, exp, got, tol, j),
        "davenport" => davenport_rule(case, exp, got, tol, j),
        _ => Err(format!("unknown rule {rule:?}")),
    }
}

/// Same structure, every number within `tol`.
fn compare(exp: &Value, got: &Value, tol: f64, at: &str, j: &mut Judging) -> Result<(), String> {
    match (exp, got) {
        (Value::Number(e), Value::Number(g)) => {
            let (e, g) = (e.as_f64().unwrap_or(f64::NAN), g.as_f64().unwrap_or(f64::NAN));
            j.pairs.push((e, g));
            let d = (g - e).abs();
            if d <= tol { Ok(()) } else { Err(format!("{at}: |{g} − {e}| = {d:e}")) }
        }
        (Value::Array(e), Value::Array(g)) => {
            if e.len() != g.len() {
                return Err(format!("{at}: length {} instead of {}", g.len(), e.len()));
            }
            e.iter()
                .zip(g)
                .enumerate()
                .try_for_each(|(i, (e, g))| compare(e, g, tol, &format!("{at}[{i}]"), j))
        }
        (Value::Object(e), Value::Object(g)) => {
            for k in g.keys() {
                if !e.contains_key(k) {
                    return Err(format!("{at}: unexpected field {k:?}"));
                }
            }
            e.iter().try_for_each(|(k, ev)| match g.get(k) {
                Some(gv) => compare(ev, gv, tol, &format!("{at}.{k}"), j),
                None => Err(format!("{at}: missing field {k:?}")),
            })
        }
        (e, g) if e == g => Ok(()),
        // Measuring: a boolean or a string answered differently weighs nothing.
        (Value::Bool(_) | Value::String(_), Value::Bool(_) | Value::String(_)) if j.measuring => {
            Ok(())
        }
        (e, g) => Err(format!("{at}: {g} instead of {e}")),
    }
}

/// The largest magnitude in the expected body, the yardstick of the `rel` rule.
fn scale(v: &Value) -> f64 {
    fn walk(v: &Value, m: &mut f64) {
        match v {
            Value::Number(n) => *m = m.max(n.as_f64().unwrap_or(0.0).abs()),
            Value::Array(a) => a.iter().for_each(|x| walk(x, m)),
            Value::Object(o) => o.values().for_each(|x| walk(x, m)),
            _ => {}
        }
    }
    let mut m = 0.0;
    walk(v, &mut m);
    if m == 0.0 { 1.0 } else { m }
}

type Q = [f64; 4];

fn quat(v: &Value) -> Result<Q, String> {
    let c = |k: &str| v.get(k).and_then(Value::as_f64).ok_or(format!("no number {k} in {v}"));
    Ok([c("w")?, c("x")?, c("y")?, c("z")?])
}

fn vec3(v: &Value) -> Result<[f64; 3], String> {
    let a = v.as_array().filter(|a| a.len() == 3).ok_or(format!("not a 3-vector: {v}"))?;
    let n = |i: usize| a[i].as_f64().ok_or(format!("not a number: {}", a[i]));
    Ok([n(0)?, n(1)?, n(2)?])
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Quaternions equal up to overall sign (q and −q are one rotation); the pairs recorded are
/// those of the sign that matches best.
fn same_rotation(e: Q, g: Q, tol: f64, j: &mut Judging) -> Result<(), String> {
    let neg = g.map(|x| -x);
    let (dp, dn) = (max_diff(&e, &g), max_diff(&e, &neg));
    let d = dp.min(dn);
    let g = if dn < dp { neg } else { g };
    j.pairs.extend(e.into_iter().zip(g));
    if d <= tol { Ok(()) } else { Err(format!("quaternions differ (up to sign) by {d:e}")) }
}

/// Every field other than `quaternion` by `abs`; the quaternion up to sign.
fn rotation_rule(exp: &Value, got: &Value, tol: f64, j: &mut Judging) -> Result<(), String> {
    let strip = |v: &Value| {
        let mut v = v.clone();
        if let Some(o) = v.as_object_mut() {
            o.insert("quaternion".into(), Value::Null);
        }
        v
    };
    compare(&strip(exp), &strip(got), tol, "$", j)?;
    let e = exp.get("quaternion").ok_or("expected has no quaternion")?;
    let g = got.get("quaternion").ok_or("response has no quaternion")?;
    same_rotation(quat(e)?, quat(g)?, tol, j)
}

/// `rel` with S taken separately for the scalar part w and the vector part x, y, z of
/// `quaternion` (each 1 when 0); every other field by `abs`.
fn rel_parts_rule(exp: &Value, got: &Value, tol: f64, j: &mut Judging) -> Result<(), String> {
    // The structure, every number finite; this records every pair for the error figure.
    compare(exp, got, f64::INFINITY, "$", j)?;
    let e = quat(exp.get("quaternion").ok_or("expected has no quaternion")?)?;
    let g = quat(got.get("quaternion").ok_or("response has no quaternion")?)?;
    let or_one = |s: f64| if s == 0.0 { 1.0 } else { s };
    let sw = or_one(e[0].abs());
    let sv = or_one(e[1].abs().max(e[2].abs()).max(e[3].abs()));
    for (i, (k, s)) in [("w", sw), ("x", sv), ("y", sv), ("z", sv)].into_iter().enumerate() {
        let d = (g[i] - e[i]).abs();
        if d > tol * s {
            let (g, e, t) = (g[i], e[i], tol * s);
            return Err(format!("$.quaternion.{k}: |{g} − {e}| = {d:e} > {t:e}"));
        }
    }
    let strip = |v: &Value| {
        let mut v = v.clone();
        if let Some(o) = v.as_object_mut() {
            o.insert("quaternion".into(), Value::Null);
        }
        v
    };
    // The other fields by `abs` (recording their pairs twice changes no error figure: it is
    // a maximum).
    compare(&strip(exp), &strip(got), tol, "$", j)
}

fn hamilton(a: Q, b: Q) -> Q {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// Intrinsic "XYZ" (a, b, c) is qX(a)·qY(b)·qZ(c); extrinsic "xyz" is qz(c)·qy(b)·qx(a).
fn euler_to_quaternion(seq: &str, angles: [f64; 3]) -> Result<Q, String> {
    let intrinsic = seq.chars().all(|c| c.is_ascii_uppercase());
    let mut q = [1.0, 0.0, 0.0, 0.0];
    for (c, a) in seq.to_ascii_lowercase().chars().zip(angles) {
        let axis = match c {
            'x' => 1,
            'y' => 2,
            'z' => 3,
            _ => return Err(format!("bad sequence {seq:?}")),
        };
        let mut e = [(a / 2.0).cos(), 0.0, 0.0, 0.0];
        e[axis] = (a / 2.0).sin();
        q = if intrinsic { hamilton(q, e) } else { hamilton(e, q) };
    }
    Ok(q)
}

fn euler_rule(
    case: &Case,
    exp: &Value,
    got: &Value,
    tol: f64,
    j: &mut Judging,
) -> Result<(), String> {
    let input = &case.test.input;
    let seq = input.get("seq").and_then(Value::as_str).ok_or("input has no seq")?;
    let degrees = input.get("degrees").and_then(Value::as_bool).unwrap_or(false);
    let unit = if degrees { 180.0 / std::f64::consts::PI } else { 1.0 };
    let e = vec3(exp.get("angles").ok_or("expected has no angles")?)?;
    let g = vec3(got.get("angles").ok_or("response has no angles")?)?;
    let (pi, half) = (std::f64::consts::PI * unit, std::f64::consts::FRAC_PI_2 * unit);
    let slack = tol * unit;
    let proper = {
        let b = seq.as_bytes();
        b.len() == 3 && b[0].eq_ignore_ascii_case(&b[2])
    };
    let (lo, hi) = if proper { (0.0, pi) } else { (-half, half) };
    for (i, (a, (lo, hi))) in g.iter().zip([(-pi, pi), (lo, hi), (-pi, pi)]).enumerate() {
        if *a < lo - slack || *a > hi + slack {
            return Err(format!("angle {i} = {a} is outside [{lo}, {hi}]"));
        }
    }
    let to_rad = |v: [f64; 3]| v.map(|x| x / unit);
    let (qe, qg) = (euler_to_quaternion(seq, to_rad(e))?, euler_to_quaternion(seq, to_rad(g))?);
    same_rotation(qe, qg, tol, j)?;
    if !j.measuring {
        let flag = got.get("gimbal_lock").and_then(Value::as_bool).ok_or("no gimbal_lock flag")?;
        let want = exp.get("gimbal_lock").and_then(Value::as_bool).unwrap_or(false);
        if flag != want && !case.test.flags.iter().any(|f| f == "GimbalThreshold") {
            return Err(format!("gimbal_lock is {flag}, expected {want}"));
        }
    }
    let mut rest_e = exp.clone();
    let mut rest_g = got.clone();
    for v in [&mut rest_e, &mut rest_g] {
        if let Some(o) = v.as_object_mut() {
            o.remove("angles");
            o.remove("gimbal_lock");
        }
    }
    compare(&rest_e, &rest_g, tol, "$", j)
}

/// The numbers of a batch response's `field`, checked finite, in groups of `w`.
fn flat_items(v: &Value, field: &str, w: usize) -> Result<Vec<Vec<f64>>, String> {
    let a = v.get(field).and_then(Value::as_array).ok_or(format!("no list {field} in {v}"))?;
    let nums: Vec<f64> = a
        .iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()).ok_or(format!("not a finite number: {x}")))
        .collect::<Result<_, _>>()?;
    if !nums.len().is_multiple_of(w) {
        return Err(format!("{field}: {} numbers are not items of {w}", nums.len()));
    }
    Ok(nums.chunks(w).map(<[f64]>::to_vec).collect())
}

fn same_keys(exp: &Value, got: &Value) -> Result<(), String> {
    let keys = |v: &Value| v.as_object().map(|o| o.keys().cloned().collect::<Vec<_>>());
    if keys(exp) == keys(got) { Ok(()) } else { Err(format!("keys differ: {got}")) }
}

/// Batch quaternions (`data`, 4 numbers per item) each equal to expected up to its sign.
fn rotation_items_rule(exp: &Value, got: &Value, tol: f64, j: &mut Judging) -> Result<(), String> {
    same_keys(exp, got)?;
    let (e, g) = (flat_items(exp, "data", 4)?, flat_items(got, "data", 4)?);
    if e.len() != g.len() {
        return Err(format!("{} items instead of {}", g.len(), e.len()));
    }
    for (i, (e, g)) in e.iter().zip(&g).enumerate() {
        let q = |v: &[f64]| [v[0], v[1], v[2], v[3]];
        same_rotation(q(e), q(g), tol, j).map_err(|why| format!("item {i}: {why}"))?;
    }
    Ok(())
}

/// Batch Euler angles (`data`, 3 per item, sequence `to_seq` or `seq`): each item the same
/// rotation as expected and in range; `gimbal_lock` (absent = empty) equal.
fn euler_items_rule(
    case: &Case,
    exp: &Value,
    got: &Value,
    tol: f64,
    j: &mut Judging,
) -> Result<(), String> {
    same_keys(exp, got)?;
    let input = &case.test.input;
    let seq = input
        .get("to_seq")
        .or_else(|| input.get("seq"))
        .and_then(Value::as_str)
        .ok_or("input has no seq")?;
    let degrees = input.get("degrees").and_then(Value::as_bool).unwrap_or(false);
    let unit = if degrees { 180.0 / std::f64::consts::PI } else { 1.0 };
    let (e, g) = (flat_items(exp, "data", 3)?, flat_items(got, "data", 3)?);
    if e.len() != g.len() {
        return Err(format!("{} items instead of {}", g.len(), e.len()));
    }
    let b = seq.as_bytes();
    let proper = b.len() == 3 && b[0].eq_ignore_ascii_case(&b[2]);
    let (pi, half) = (std::f64::consts::PI * unit, std::f64::consts::FRAC_PI_2 * unit);
    let (lo, hi) = if proper { (0.0, pi) } else { (-half, half) };
    let slack = tol * unit;
    for (i, (e, g)) in e.iter().zip(&g).enumerate() {
        for (k, (a, (lo, hi))) in g.iter().zip([(-pi, pi), (lo, hi), (-pi, pi)]).enumerate() {
            if *a < lo - slack || *a > hi + slack {
                return Err(format!("item {i}: angle {k} = {a} is outside [{lo}, {hi}]"));
            }
        }
        let rad = |v: &[f64]| [v[0] / unit, v[1] / unit, v[2] / unit];
        let (qe, qg) = (euler_to_quaternion(seq, rad(e))?, euler_to_quaternion(seq, rad(g))?);
        same_rotation(qe, qg, tol, j).map_err(|why| format!("item {i}: {why}"))?;
    }
    let locks = |v: &Value| v.get("gimbal_lock").cloned().unwrap_or(Value::Array(vec![]));
    if !j.measuring && locks(exp) != locks(got) {
        return Err(format!("gimbal_lock {} instead of {}", locks(got), locks(exp)));
    }
    Ok(())
}

fn axis_angle_rule(exp: &Value, got: &Value, tol: f64, j: &mut Judging) -> Result<(), String> {
    let ea = exp.get("angle").and_then(Value::as_f64).ok_or("expected has no angle")?;
    let ga = got.get("angle").and_then(Value::as_f64).ok_or("response has no angle")?;
    j.pairs.push((ea, ga));
    // The angle relative to its size (1 when it is 0), the unit axis absolute.
    let angle_tol = tol * if ea == 0.0 { 1.0 } else { ea.abs() };
    if (ea - ga).abs() > angle_tol {
        return Err(format!("angle {ga} instead of {ea} (|diff| > {angle_tol:e})"));
    }
    let e = vec3(exp.get("axis").ok_or("expected has no axis")?)?;
    let g = vec3(got.get("axis").ok_or("response has no axis")?)?;
    let len = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    if (len - 1.0).abs() > tol.max(4.0 * f64::EPSILON) {
        return Err(format!("axis is not unit (|axis| = {len})"));
    }
    if ea == 0.0 {
        return Ok(());
    }
    let near = if j.measuring { j.tol } else { tol };
    let half_turn = (ea - std::f64::consts::PI).abs() <= near || (ea - 180.0).abs() <= near;
    let neg = g.map(|x| -x);
    let g = if half_turn && max_diff(&e, &neg) < max_diff(&e, &g) { neg } else { g };
    j.pairs.extend(e.into_iter().zip(g));
    let d = max_diff(&e, &g);
    if d <= tol { Ok(()) } else { Err(format!("axis differs by {d:e}")) }
}

fn rotate(q: Q, v: [f64; 3]) -> [f64; 3] {
    let p = hamilton(hamilton(q, [0.0, v[0], v[1], v[2]]), [q[0], -q[1], -q[2], -q[3]]);
    [p[1], p[2], p[3]]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    v.map(|x| x / n)
}

fn align_single_rule(
    case: &Case,
    exp: &Value,
    got: &Value,
    tol: f64,
    j: &mut Judging,
) -> Result<(), String> {
    let input = &case.test.input;
    let a = vec3(input.pointer("/a/0").ok_or("input has no a[0]")?)?;
    let b = vec3(input.pointer("/b/0").ok_or("input has no b[0]")?)?;
    let q = quat(got.get("quaternion").ok_or("response has no quaternion")?)?;
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    let rb = rotate(q.map(|x| x / n), unit(b));
    j.pairs.extend(unit(a).into_iter().zip(rb));
    let d = max_diff(&rb, &unit(a));
    if d > tol {
        return Err(format!("R(q)·b̂ misses â by {d:e}"));
    }
    let strip = |v: &Value| {
        let mut v = v.clone();
        if let Some(o) = v.as_object_mut() {
            o.remove("quaternion");
        }
        v
    };
    compare(&strip(exp), &strip(got), tol, "$", j)
}

/// Uniformity of `random`: unit quaternions whose second moment is I/4 (see vectors/README.md).
fn haar_rule(exp: &Value, got: &Value, tol: f64) -> Result<(), String> {
    let qs = got.get("quaternions").and_then(Value::as_array).ok_or("no quaternions")?;
    let want = exp.get("count").and_then(Value::as_u64).map(|c| c as usize);
    if let Some(n) = want.filter(|n| *n != qs.len()) {
        return Err(format!("{} quaternions instead of {n}", qs.len()));
    }
    let mut m = [[0.0f64; 4]; 4];
    for v in qs {
        let q = quat(v)?;
        let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (n - 1.0).abs() > 1e-15 {
            return Err(format!("|q| = {n} is not 1"));
        }
        for (i, row) in m.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x += q[i] * q[j];
            }
        }
    }
    let count = qs.len().max(1) as f64;
    let mut worst: BTreeMap<String, f64> = BTreeMap::new();
    for (i, row) in m.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            let target = if i == j { 0.25 } else { 0.0 };
            let d = (x / count - target).abs();
            if d > tol {
                worst.insert(format!("m[{i}][{j}]"), d);
            }
        }
    }
    if worst.is_empty() { Ok(()) } else { Err(format!("second moment off I/4: {worst:?}")) }
}

/// The Davenport angles of a vector's input as one quaternion: each axis normalised (scaled
/// first, so 1e-200 axes are fine), extrinsic R(n3, c) R(n2, b) R(n1, a) or intrinsic
/// R(n1, a) R(n2, b) R(n3, c).
fn davenport_quaternion(input: &Value, angles: [f64; 3]) -> Result<Q, String> {
    let axes = input.get("axes").and_then(Value::as_array).ok_or("input has no axes")?;
    let intrinsic = match input.get("order").and_then(Value::as_str) {
        Some("i" | "intrinsic") => true,
        Some("e" | "extrinsic") => false,
        other => return Err(format!("bad order {other:?}")),
    };
    let unit = if input.get("degrees").and_then(Value::as_bool).unwrap_or(false) {
        std::f64::consts::PI / 180.0
    } else {
        1.0
    };
    let mut q = [1.0, 0.0, 0.0, 0.0];
    for (axis, a) in axes.iter().zip(angles) {
        let v = vec3(axis)?;
        let m = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        let v = v.map(|x| x / m);
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (s, c) = (0.5 * a * unit).sin_cos();
        let e = [c, s * v[0] / n, s * v[1] / n, s * v[2] / n];
        q = if intrinsic { hamilton(q, e) } else { hamilton(e, q) };
    }
    Ok(q)
}

/// to_davenport where the angles are not unique or ill-conditioned: the angles give the
/// rotation, each within [−π, π], and the gimbal-lock flag is right.
fn davenport_rule(
    case: &Case,
    exp: &Value,
    got: &Value,
    tol: f64,
    j: &mut Judging,
) -> Result<(), String> {
    let input = &case.test.input;
    let e = vec3(exp.get("angles").ok_or("expected has no angles")?)?;
    let g = vec3(got.get("angles").ok_or("response has no angles")?)?;
    same_rotation(davenport_quaternion(input, e)?, davenport_quaternion(input, g)?, tol, j)?;
    let degrees = input.get("degrees").and_then(Value::as_bool).unwrap_or(false);
    let pi = if degrees { 180.0 } else { std::f64::consts::PI };
    if let Some(a) = g.iter().find(|a| a.abs() > pi * (1.0 + tol)) {
        return Err(format!("angle {a} is outside [-pi, pi]"));
    }
    if j.measuring {
        return Ok(());
    }
    let flag = got.get("gimbal_lock").and_then(Value::as_bool).ok_or("no gimbal_lock flag")?;
    let want = exp.get("gimbal_lock").and_then(Value::as_bool).unwrap_or(false);
    if flag != want {
        return Err(format!("gimbal_lock is {flag}, expected {want}"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    /// A valid vector of `op` with this rule, tolerance, input and expected body.
    fn case(op: &str, rule: &str, tol: f64, input: Value, expected: Value) -> Case {
        let test = serde_json::from_value(json!({
            "id": "t", "input": input, "result": "valid", "expected": expected,
            "rule": rule, "tol": tol,
        }))
        .unwrap();
        Case { op: op.into(), test }
    }

    #[test]
    fn normwise_divides_the_largest_difference_by_the_largest_expected_number() {
        assert_eq!(normwise_eps(&[(1.0, 1.0 + EPS)]), Some(1.0));
        // The small component's error is measured against the large one: 2ε of 0.5 against 2.
        assert_eq!(normwise_eps(&[(2.0, 2.0), (0.5, 0.5 + 2.0 * EPS)]), Some(1.0));
        assert_eq!(normwise_eps(&[(-4.0, -4.0 - 8.0 * EPS), (1e-3, 1e-3)]), Some(2.0));
        // Where everything expected is 0, the error is absolute.
        assert_eq!(normwise_eps(&[(0.0, 0.0), (0.0, -3.0 * EPS)]), Some(3.0));
        assert_eq!(normwise_eps(&[(0.0, 0.0)]), Some(0.0));
        assert_eq!(normwise_eps(&[]), None);
        assert_eq!(normwise_eps(&[(1.0, f64::NAN)]), None);
        assert_eq!(normwise_eps(&[(1.0, f64::INFINITY)]), None);
        // A huge relative error stays a number.
        assert_eq!(normwise_eps(&[(f64::MIN_POSITIVE, 1e300)]), Some(f64::MAX));
    }

    #[test]
    fn a_quaternion_is_measured_with_the_sign_that_matches_best() {
        let q = |w: f64, x: f64, y: f64, z: f64| json!({"quaternion": {"w": w, "x": x, "y": y, "z": z}});
        let c = case("from_matrix", "rotation", 1e-12, json!({}), q(1.0, 0.0, 0.0, 0.0));
        assert_eq!(error_eps(&c, &q(-1.0, -3.0 * EPS, 0.0, 0.0)), Some(3.0));
        assert_eq!(error_eps(&c, &q(1.0, 3.0 * EPS, 0.0, 0.0)), Some(3.0));
        // A different rotation is far off whichever sign.
        let off = error_eps(&c, &q(0.0, 1.0, 0.0, 0.0)).unwrap();
        assert_eq!(off, 1.0 / EPS);
    }

    #[test]
    fn failed_vectors_are_measured_and_flags_weigh_nothing() {
        let c = case("x", "abs", 0.0, json!({}), json!({"angle": 1.0, "gimbal_lock": true}));
        let got = json!({"angle": 1.0 + 2.0 * EPS, "gimbal_lock": false});
        assert!(check(&c, &Ok(got.clone())).is_err());
        assert_eq!(error_eps(&c, &got), Some(2.0));
        // No number where one goes, or a missing field: nothing to measure.
        assert_eq!(error_eps(&c, &json!({"angle": "NaN", "gimbal_lock": true})), None);
        assert_eq!(error_eps(&c, &json!({"gimbal_lock": true})), None);
        // The `rel` rule compares the same numbers: the metric does not depend on the rule's
        // tolerance.
        let r = case("x", "rel", 1e-15, json!({}), json!({"data": [0.25, -8.0]}));
        assert_eq!(error_eps(&r, &json!({"data": [0.25 + 4.0 * EPS, -8.0]})), Some(0.5));
        let invalid: TestVector = serde_json::from_value(
            json!({"id": "i", "input": {}, "result": "invalid", "error": "invalid_quaternion"}),
        )
        .unwrap();
        assert_eq!(error_eps(&Case { op: "x".into(), test: invalid }, &json!({})), None);
    }

    #[test]
    fn euler_angles_are_measured_as_the_rotations_they_make() {
        let input = json!({"quaternion": {"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}, "seq": "XYZ"});
        let exp = json!({"angles": [0.3, 0.2, 0.1], "gimbal_lock": false});
        let c = case("to_euler", "euler", 1e-12, input.clone(), exp);
        assert_eq!(
            error_eps(&c, &json!({"angles": [0.3, 0.2, 0.1], "gimbal_lock": true})),
            Some(0.0)
        );
        // 1e-9 more of the first angle turns the quaternion by about 5e-10 (half the angle).
        let e = error_eps(&c, &json!({"angles": [0.3 + 1e-9, 0.2, 0.1], "gimbal_lock": false}));
        let e = e.unwrap() * EPS;
        assert!((4e-10..6e-10).contains(&e), "{e}");
        // (π, π, π) about XYZ is the identity, as (0, 0, 0) is: the same rotation, no error
        // beyond the rounding of the rebuild, though every angle differs (and is out of range).
        let id = case("to_euler", "euler", 1e-12, input, json!({"angles": [0.0, 0.0, 0.0]}));
        let pi = std::f64::consts::PI;
        let e = error_eps(&id, &json!({"angles": [pi, pi, pi], "gimbal_lock": false})).unwrap();
        assert!(e < 4.0, "{e}");
    }

    #[test]
    fn the_axis_sign_is_free_only_at_a_half_turn() {
        let aa = |angle: f64, x: f64| json!({"angle": angle, "axis": [x, 0.0, 0.0]});
        let pi = std::f64::consts::PI;
        let c = case("to_axis_angle", "axis_angle", 1e-12, json!({}), aa(pi, 1.0));
        assert_eq!(error_eps(&c, &aa(pi, -1.0)), Some(0.0));
        let c = case("to_axis_angle", "axis_angle", 1e-12, json!({}), aa(1.5, 1.0));
        // |−1 − 1| = 2 against the largest number, the angle 1.5.
        assert_eq!(error_eps(&c, &aa(1.5, -1.0)), Some(2.0 / 1.5 / EPS));
    }

    /// Every valid vector of the corpus answered with its own expected body measures 0 (up to
    /// the rounding of `align_single`'s rotation of b̂), except where nothing numeric is
    /// compared: `random`'s statistics, and answers without a number (a boolean, an empty
    /// batch).
    #[test]
    fn the_expected_answers_measure_zero() {
        fn has_number(v: &Value) -> bool {
            match v {
                Value::Number(_) => true,
                Value::Array(a) => a.iter().any(has_number),
                Value::Object(o) => o.values().any(has_number),
                _ => false,
            }
        }
        let cases = load_embedded().unwrap();
        let mut measured = 0;
        for c in cases.iter().filter(|c| c.test.result == "valid") {
            let Some(exp) = &c.test.expected else { continue };
            let rule = c.test.rule.as_deref().unwrap_or("abs");
            let e = error_eps(c, exp);
            match rule {
                "haar_statistics" => assert_eq!(e, None, "{}", c.test.id),
                "align_single" => assert!(e.is_some_and(|e| e < 8.0), "{}: {e:?}", c.test.id),
                _ if !has_number(exp) => assert_eq!(e, None, "{}", c.test.id),
                _ => assert_eq!(e, Some(0.0), "{}", c.test.id),
            }
            measured += usize::from(e.is_some());
        }
        assert!(measured > 0);
    }
}
