//! The wire shapes of versor's operations (as vectors/gen/wire.py), read into plain f64 values,
//! and the answer helpers. Nothing here knows a library.

use std::collections::HashMap;

use serde_json::{Map, Value, json};

/// What a library mapping returns instead of a body.
pub enum Answer {
    /// The library has no such operation, option or sequence.
    Unsupported(String),
    /// A contract error code the library itself signalled (or "raised").
    Error(&'static str, String),
}

pub type Outcome = Result<Value, Answer>;

pub fn unsupported(reason: String) -> Value {
    json!({"unsupported": true, "reason": reason})
}

pub fn no(reason: impl Into<String>) -> Outcome {
    Err(Answer::Unsupported(reason.into()))
}

#[derive(Clone, Copy)]
enum T {
    Q,
    V,
    M,
    Num,
    Bool,
    Seq,
    U64,
    ListQ,
    ListV,
    ListNum,
    Layout,
}

enum Val {
    Q([f64; 4]),
    V([f64; 3]),
    M([[f64; 3]; 3]),
    Num(f64),
    Bool(bool),
    Seq(String),
    ListV(Vec<[f64; 3]>),
    ListNum(Vec<f64>),
    Other,
}

pub struct Schema {
    req: &'static [(&'static str, T)],
    opt: &'static [(&'static str, T)],
}

const fn s(req: &'static [(&'static str, T)], opt: &'static [(&'static str, T)]) -> Schema {
    Schema { req, opt }
}

const A2: &[(&str, T)] = &[("a", T::Q), ("b", T::Q)];
const A1: &[(&str, T)] = &[("q", T::Q)];
const DEG: &[(&str, T)] = &[("degrees", T::Bool)];
const LAYOUT: &[(&str, T)] = &[("layout", T::Layout)];

pub fn schema(op: &str) -> Option<Schema> {
    Some(match op {
        "add" | "subtract" | "multiply" | "divide_left" | "divide_right" | "dot" | "relative" => {
            s(A2, &[])
        }
        "conjugate" | "norm" | "normalize" | "inverse" | "exp" | "log" | "to_matrix" | "to_mrp" => {
            s(A1, &[])
        }
        "power" => s(&[("q", T::Q), ("t", T::Num)], &[]),
        "rotate_vector" => s(&[("q", T::Q), ("v", T::V)], &[]),
        "angular_distance" => s(A2, DEG),
        "slerp" => s(&[("q0", T::Q), ("q1", T::Q), ("t", T::Num)], &[("shortest", T::Bool)]),
        "mean" => s(&[("quaternions", T::ListQ)], &[("weights", T::ListNum)]),
        "align_vectors" => s(&[("a", T::ListV), ("b", T::ListV)], &[("weights", T::ListNum)]),
        "random" => s(&[("seed", T::U64)], &[("count", T::U64)]),
        "from_axis_angle" => s(&[("axis", T::V), ("angle", T::Num)], DEG),
        "to_axis_angle" | "to_rotation_vector" => s(A1, DEG),
        "from_rotation_vector" => s(&[("rotation_vector", T::V)], DEG),
        "from_matrix" => {
            s(&[("matrix", T::M)], &[("orthonormalize", T::Bool), ("tolerance", T::Num)])
        }
        "from_euler" => s(&[("seq", T::Seq), ("angles", T::V)], DEG),
        "to_euler" => s(&[("q", T::Q), ("seq", T::Seq)], DEG),
        "from_mrp" => s(&[("mrp", T::V)], &[]),
        "compose" => s(&[("a", T::ListNum), ("b", T::ListNum)], LAYOUT),
        "rotate_vectors" => s(&[("quaternions", T::ListNum), ("vectors", T::ListNum)], LAYOUT),
        _ => return None,
    })
}

fn num(x: &Value, at: &str) -> Result<f64, String> {
    match x {
        Value::Number(n) => n.as_f64().ok_or_else(|| format!("{at}: not a number")),
        Value::String(s) if s == "NaN" => Ok(f64::NAN),
        Value::String(s) if s == "Infinity" => Ok(f64::INFINITY),
        Value::String(s) if s == "-Infinity" => Ok(f64::NEG_INFINITY),
        _ => Err(format!("{at}: not a number")),
    }
}

fn vec3(x: &Value, at: &str) -> Result<[f64; 3], String> {
    match x.as_array() {
        Some(a) if a.len() == 3 => Ok([
            num(&a[0], &format!("{at}[0]"))?,
            num(&a[1], &format!("{at}[1]"))?,
            num(&a[2], &format!("{at}[2]"))?,
        ]),
        _ => Err(format!("{at}: not 3 numbers")),
    }
}

fn quat(x: &Value, at: &str) -> Result<[f64; 4], String> {
    let o = x.as_object().filter(|o| o.len() == 4);
    let get = |k: &str| {
        o.and_then(|o| o.get(k))
            .ok_or_else(|| format!("{at}: a quaternion is an object with exactly w, x, y, z"))
            .and_then(|v| num(v, &format!("{at}.{k}")))
    };
    Ok([get("w")?, get("x")?, get("y")?, get("z")?])
}

fn list<I>(
    x: &Value,
    at: &str,
    f: impl Fn(&Value, &str) -> Result<I, String>,
) -> Result<Vec<I>, String> {
    let a = x.as_array().ok_or_else(|| format!("{at}: not a list"))?;
    a.iter().enumerate().map(|(i, c)| f(c, &format!("{at}[{i}]"))).collect()
}

fn value(t: T, x: &Value, at: &str) -> Result<Val, String> {
    Ok(match t {
        T::Num => Val::Num(num(x, at)?),
        T::Bool => Val::Bool(x.as_bool().ok_or_else(|| format!("{at}: not a boolean"))?),
        T::Seq => Val::Seq(x.as_str().ok_or_else(|| format!("{at}: not a string"))?.to_string()),
        T::U64 => {
            x.as_u64().ok_or_else(|| format!("{at}: not an unsigned 64-bit integer"))?;
            Val::Other
        }
        T::Q => Val::Q(quat(x, at)?),
        T::V => Val::V(vec3(x, at)?),
        T::M => {
            let rows = list(x, at, vec3)?;
            if rows.len() != 3 {
                return Err(format!("{at}: not 3 rows"));
            }
            Val::M([rows[0], rows[1], rows[2]])
        }
        T::ListV => Val::ListV(list(x, at, vec3)?),
        T::ListQ => {
            list(x, at, quat)?;
            Val::Other
        }
        T::ListNum => Val::ListNum(list(x, at, num)?),
        T::Layout => match x.as_str() {
            Some(l @ ("wxyz" | "xyzw")) => Val::Seq(l.to_string()),
            _ => return Err(format!("{at}: not a layout")),
        },
    })
}

/// A request's fields, parsed; absent optional fields are absent.
pub struct Args(HashMap<&'static str, Val>);

pub fn parse(schema: Schema, input: &Value) -> Result<Args, String> {
    let obj: &Map<String, Value> = input.as_object().ok_or("the input is not an object")?;
    for k in obj.keys() {
        if !schema.req.iter().chain(schema.opt).any(|(n, _)| n == k) {
            return Err(format!("unknown field {k}"));
        }
    }
    let mut out = HashMap::new();
    for &(k, t) in schema.req {
        let x = obj.get(k).ok_or_else(|| format!("missing field {k}"))?;
        out.insert(k, value(t, x, k)?);
    }
    for &(k, t) in schema.opt {
        if let Some(x) = obj.get(k) {
            out.insert(k, value(t, x, k)?);
        }
    }
    Ok(Args(out))
}

// The getters are only called for fields the schema of the op has, so a wrong name is a bug of
// the adapter (it panics, and the answer says "raised").
impl Args {
    /// A quaternion as (w, x, y, z).
    pub fn q(&self, k: &str) -> [f64; 4] {
        match self.0.get(k) {
            Some(Val::Q(q)) => *q,
            _ => panic!("no quaternion {k}"),
        }
    }
    pub fn v(&self, k: &str) -> [f64; 3] {
        match self.0.get(k) {
            Some(Val::V(v)) => *v,
            _ => panic!("no vector {k}"),
        }
    }
    /// Row-major.
    pub fn m(&self, k: &str) -> [[f64; 3]; 3] {
        match self.0.get(k) {
            Some(Val::M(m)) => *m,
            _ => panic!("no matrix {k}"),
        }
    }
    pub fn num(&self, k: &str) -> f64 {
        match self.0.get(k) {
            Some(Val::Num(x)) => *x,
            _ => panic!("no number {k}"),
        }
    }
    pub fn seq(&self, k: &str) -> &str {
        match self.0.get(k) {
            Some(Val::Seq(s)) => s,
            _ => panic!("no sequence {k}"),
        }
    }
    pub fn vectors(&self, k: &str) -> &[[f64; 3]] {
        match self.0.get(k) {
            Some(Val::ListV(v)) => v,
            _ => panic!("no vectors {k}"),
        }
    }
    pub fn numbers(&self, k: &str) -> &[f64] {
        match self.0.get(k) {
            Some(Val::ListNum(v)) => v,
            _ => panic!("no numbers {k}"),
        }
    }
    /// A boolean option: None when absent.
    pub fn flag(&self, k: &str) -> Option<bool> {
        match self.0.get(k) {
            Some(Val::Bool(b)) => Some(*b),
            _ => None,
        }
    }
    pub fn degrees(&self) -> bool {
        self.flag("degrees").unwrap_or(false)
    }
    pub fn has(&self, k: &str) -> bool {
        self.0.contains_key(k)
    }
}

// ---------------------------------------------------------------- answers
/// JSON has no NaN or infinity: they go out as the corpus writes them, as strings, so that a
/// library's non-finite answer reaches the judge as what it is (serde_json would write null).
pub fn n(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else if x.is_nan() {
        json!("NaN")
    } else if x > 0.0 {
        json!("Infinity")
    } else {
        json!("-Infinity")
    }
}

pub fn quat_value([w, x, y, z]: [f64; 4]) -> Value {
    json!({"w": n(w), "x": n(x), "y": n(y), "z": n(z)})
}

pub fn quaternion(q: [f64; 4]) -> Outcome {
    Ok(json!({ "quaternion": quat_value(q) }))
}

pub fn vec_value(v: [f64; 3]) -> Value {
    Value::Array(v.iter().map(|&x| n(x)).collect())
}

pub fn matrix_value(m: [[f64; 3]; 3]) -> Value {
    Value::Array(m.iter().map(|&r| vec_value(r)).collect())
}

// ---------------------------------------------------------------- Euler sequences
/// A versor Euler sequence (docs/conventions.md): three letters x, y, z, no two adjacent equal,
/// UPPER = intrinsic, lower = extrinsic. `axes` are 0, 1, 2 for x, y, z, in sequence order.
pub struct Seq {
    pub axes: [usize; 3],
    pub intrinsic: bool,
}

impl Seq {
    pub fn parse(s: &str) -> Option<Seq> {
        let b = s.as_bytes();
        if b.len() != 3 {
            return None;
        }
        let upper = b.iter().all(|c| b"XYZ".contains(c));
        let lower = b.iter().all(|c| b"xyz".contains(c));
        if !(upper || lower) || b[0] == b[1] || b[1] == b[2] {
            return None;
        }
        let axis = |c: u8| (c.to_ascii_lowercase() - b'x') as usize;
        Some(Seq { axes: [axis(b[0]), axis(b[1]), axis(b[2])], intrinsic: upper })
    }
    pub fn proper(&self) -> bool {
        self.axes[0] == self.axes[2]
    }
}

/// Within 1e-7 rad of the singular middle angle: the contract's threshold, applied to a
/// library's own angles when the library says nothing about gimbal lock itself.
pub fn gimbal_from_middle(seq: &Seq, middle: f64) -> bool {
    let singular: &[f64] = if seq.proper() {
        &[0.0, std::f64::consts::PI]
    } else {
        &[std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2]
    };
    singular.iter().any(|s| (middle - s).abs() <= 1e-7)
}

pub fn euler_body(angles: [f64; 3], gimbal_lock: bool, degrees: bool) -> Outcome {
    let a = if degrees { angles.map(f64::to_degrees) } else { angles };
    Ok(json!({"angles": vec_value(a), "gimbal_lock": gimbal_lock}))
}

pub fn radians(x: f64, degrees: bool) -> f64 {
    if degrees { x.to_radians() } else { x }
}

// ---------------------------------------------------------------- batches, item by item
// The libraries have no batch API: a batch is the single operation in a loop, which is what a
// user of the library writes. Splitting the flat arrays into items is wire work; a length that
// is no whole number of items, or counts that neither match nor broadcast, have no library
// form (skipped, as a malformed request).

fn quats(xs: &[f64], xyzw: bool, field: &str) -> Result<Vec<[f64; 4]>, Answer> {
    if !xs.len().is_multiple_of(4) {
        return Err(Answer::Unsupported(format!(
            "{field}: {} numbers are no whole number of quaternions: no library form",
            xs.len()
        )));
    }
    Ok(xs
        .chunks(4)
        .map(|c| if xyzw { [c[3], c[0], c[1], c[2]] } else { [c[0], c[1], c[2], c[3]] })
        .collect())
}

fn pairs(n: usize, m: usize) -> Result<usize, Answer> {
    match (n, m) {
        _ if n == m => Ok(n),
        (1, m) => Ok(m),
        (n, 1) => Ok(n),
        _ => Err(Answer::Unsupported(format!(
            "{n} items against {m}: no broadcast, so no library form"
        ))),
    }
}

fn xyzw(a: &Args) -> bool {
    matches!(a.0.get("layout"), Some(Val::Seq(l)) if l == "xyzw")
}

/// compose: the library's product per item, in the request's layout.
pub fn compose(a: &Args, mul: impl Fn([f64; 4], [f64; 4]) -> [f64; 4]) -> Outcome {
    let l = xyzw(a);
    let (qa, qb) = (quats(a.numbers("a"), l, "a")?, quats(a.numbers("b"), l, "b")?);
    let count = pairs(qa.len(), qb.len())?;
    let mut out = Vec::with_capacity(count * 4);
    for i in 0..count {
        let [w, x, y, z] = mul(qa[i.min(qa.len() - 1)], qb[i.min(qb.len() - 1)]);
        out.extend(if l { [x, y, z, w] } else { [w, x, y, z] });
    }
    Ok(json!({"quaternions": Value::Array(out.into_iter().map(n).collect())}))
}

/// rotate_vectors: the library's rotate_vector per item.
pub fn rotate_vectors(a: &Args, rotate: impl Fn([f64; 4], [f64; 3]) -> [f64; 3]) -> Outcome {
    let q = quats(a.numbers("quaternions"), xyzw(a), "quaternions")?;
    let vs = a.numbers("vectors");
    if !vs.len().is_multiple_of(3) {
        return no(format!(
            "vectors: {} numbers are no whole number of vectors: no library form",
            vs.len()
        ));
    }
    let v: Vec<[f64; 3]> = vs.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
    let count = pairs(q.len(), v.len())?;
    let mut out = Vec::with_capacity(count * 3);
    for i in 0..count {
        out.extend(rotate(q[i.min(q.len() - 1)], v[i.min(v.len() - 1)]));
    }
    Ok(json!({"vectors": Value::Array(out.into_iter().map(n).collect())}))
}
