//! Binary batch bodies (`.npy`, `.npz`, raw f64) on the HTTP door, through a real socket: the
//! corpus's batch vectors sent as NumPy arrays, the binary answers against the JSON ones bit for
//! bit, and every malformed body a 4xx problem with the contract's codes.

use crate::common::{self, Server};
use reqwest::StatusCode;
use serde_json::{Value, json};
use versor::http::HttpConfig;
use versor::http::npy::{self, read_npy, write_npy, write_npz};
use versor::ops::Limits;
use versor::ops::{RepresentationName, Width};

/// One array of one operation, as the table declares it (`OpInfo::arrays`).
struct Row {
    op: &'static str,
    field: &'static str,
    request: Option<Width>,
    answer: Option<Width>,
    optional: bool,
}

/// Every operation's arrays, read off the table: what the door takes binary bodies for.
static ARRAYS: std::sync::LazyLock<Vec<Row>> = std::sync::LazyLock::new(|| {
    versor::ops::OPS
        .iter()
        .flat_map(|op| {
            op.arrays.iter().map(move |a| Row {
                op: op.name,
                field: a.field,
                request: a.request,
                answer: a.answer,
                optional: a.optional,
            })
        })
        .collect()
});

const NPY: &str = "application/x-npy";
const NPZ: &str = "application/x-npz";
const RAW: &str = "application/octet-stream";

async fn post(url: &str, ctype: &str, accept: Option<&str>, body: Vec<u8>) -> reqwest::Response {
    let mut req = reqwest::Client::new().post(url).header("content-type", ctype).body(body);
    if let Some(a) = accept {
        req = req.header("accept", a);
    }
    req.send().await.unwrap()
}

/// The problem+json of an error answer: its status and `code`.
async fn problem(resp: reqwest::Response) -> (StatusCode, String, Value) {
    let status = resp.status();
    let ctype = resp.headers()["content-type"].to_str().unwrap().to_owned();
    let body: Value = resp.json().await.unwrap();
    assert_eq!(ctype, "application/problem+json", "{body}");
    (status, body["code"].as_str().unwrap_or("").to_owned(), body)
}

/// A JSON list of numbers (or the proto3 strings for non-finite ones) as f64s.
fn numbers(v: &Value) -> Option<Vec<f64>> {
    v.as_array()?
        .iter()
        .map(|x| match x {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => match s.as_str() {
                "NaN" => Some(f64::NAN),
                "Infinity" => Some(f64::INFINITY),
                "-Infinity" => Some(f64::NEG_INFINITY),
                _ => None,
            },
            _ => None,
        })
        .collect()
}

fn width_of(w: Width, input: &Value) -> Option<usize> {
    match w {
        Width::Fixed(n) | Width::Single(n) => Some(n),
        Width::Of(opt) => serde_json::from_value::<RepresentationName>(input.get(opt)?.clone())
            .ok()
            .map(|r| r.width()),
    }
}

/// A corpus input as an `.npz` and a query string: its arrays shaped `(N, width)` where they
/// divide evenly (flat otherwise, which the server must refuse as the JSON door does), its
/// other fields as the query. `None` for an input that has no binary form (a field of the
/// wrong JSON type).
fn binary_form(op: &str, input: &Value) -> Option<(Vec<u8>, String)> {
    let obj = input.as_object()?;
    let mut members = Vec::new();
    let mut query = Vec::new();
    for (k, v) in obj {
        let array = ARRAYS.iter().find(|a| a.op == op && a.field == k && a.request.is_some());
        match array {
            Some(a) => {
                let data = numbers(v)?;
                let shape = match a.request.and_then(|w| width_of(w, input)) {
                    Some(w) if w > 1 && !data.is_empty() && data.len() % w == 0 => {
                        vec![data.len() / w, w]
                    }
                    _ => vec![data.len()],
                };
                members.push((k.clone(), write_npy(&shape, &data)));
            }
            None => {
                let text = match v {
                    Value::String(s) => s.clone(),
                    Value::Bool(_) | Value::Number(_) => v.to_string(),
                    _ => return None,
                };
                query.push((k.clone(), text));
            }
        }
    }
    Some((write_npz(&members), serde_urlencoded::to_string(&query).unwrap()))
}

/// A binary answer's `.npz` back as the JSON answer would be: booleans as booleans, words as
/// words, item indices as integers, and a single-item answer (`mean_batch`'s quaternion) as
/// the JSON door's `{w, x, y, z}` object.
fn npz_as_json(op: &str, body: &[u8]) -> serde_json::Map<String, Value> {
    let mut out = serde_json::Map::new();
    for (name, bytes) in npy::npz_members(body).unwrap() {
        out.insert(name.clone(), npy_as_json(op, &name, bytes));
    }
    out
}

fn npy_as_json(op: &str, name: &str, bytes: &[u8]) -> Value {
    let header = String::from_utf8_lossy(&bytes[..bytes.len().min(128)]).into_owned();
    if header.contains("'<U") {
        return json!(npy::read_npy_text(bytes, name).unwrap());
    }
    let a = npy::read_npy_or_indices(bytes, name).unwrap();
    let single = ARRAYS
        .iter()
        .any(|r| r.op == op && r.field == name && matches!(r.answer, Some(Width::Single(_))));
    if header.contains("'|b1'") {
        json!(a.data.iter().map(|x| *x != 0.0).collect::<Vec<_>>())
    } else if header.contains("'<i8'") {
        json!(a.data.iter().map(|x| *x as u64).collect::<Vec<_>>())
    } else if single && a.data.len() == 4 {
        json!({"w": a.data[0], "x": a.data[1], "y": a.data[2], "z": a.data[3]})
    } else {
        json!(a.data)
    }
}

/// Every vector of the batch operations, sent as an `.npz` and answered as one: each answer
/// array back into JSON, judged by the corpus as the JSON door's answers are.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_batch_vector_as_npz() {
    let server = Server::http(HttpConfig::default()).await;
    // Ops with an array in; `identity` (none) is covered by the table test below.
    let cases: Vec<_> = common::cases()
        .into_iter()
        .filter(|c| ARRAYS.iter().any(|a| a.op == c.op && a.request.is_some()))
        .collect();
    let mut failures = Vec::new();
    let mut sent = 0;
    for case in &cases {
        let Some((body, query)) = binary_form(&case.op, &case.test.input) else { continue };
        sent += 1;
        let url = server.url(&format!("/v1/{}?{query}", case.op));
        let resp = post(&url, NPZ, None, body).await;
        let answer = if resp.status() == StatusCode::OK {
            assert_eq!(resp.headers()["content-type"], NPZ);
            let mut out = npz_as_json(&case.op, &resp.bytes().await.unwrap());
            // JSON leaves an empty gimbal_lock (and empty warnings) out.
            out.retain(|k, v| {
                !(matches!(k.as_str(), "gimbal_lock" | "warnings") && v == &json!([]))
            });
            Ok(Value::Object(out))
        } else {
            Err(problem(resp).await.1)
        };
        if let Err(why) = versor::corpus::check(case, &answer) {
            failures.push(format!("{}: {why}", case.test.id));
        }
    }
    assert!(sent > 100, "only {sent} of {} batch vectors had a binary form", cases.len());
    assert!(failures.is_empty(), "{} failed:\n{}", failures.len(), failures.join("\n"));
    server.stop().await;
}

/// 1000 items through each binary form give the JSON answer's numbers, bit for bit.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn binary_answers_are_the_json_answers_bit_for_bit() {
    let server = Server::http(HttpConfig::default()).await;
    let quats: Vec<f64> = (0..4000).map(|i| ((i * 7919) % 1000) as f64 / 250.0 - 2.0).collect();
    let url = server.url("/v1/convert?from=quaternion&to=matrix");
    let json_resp: Value = reqwest::Client::new()
        .post(server.url("/v1/convert"))
        .json(&json!({"from": "quaternion", "to": "matrix", "data": quats}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let want: Vec<u64> = numbers(&json_resp["data"]).unwrap().iter().map(|x| x.to_bits()).collect();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();

    let resp = post(&url, NPY, None, write_npy(&[1000, 4], &quats)).await;
    assert_eq!(resp.headers()["content-type"], NPY);
    let a = read_npy(&resp.bytes().await.unwrap(), "data").unwrap();
    assert_eq!(a.shape, vec![1000, 3, 3]);
    assert_eq!(bits(&a.data), want);

    let resp = post(&url, RAW, None, npy::write_raw(&quats)).await;
    assert_eq!(resp.headers()["content-type"], RAW);
    assert_eq!(bits(&npy::read_raw(&resp.bytes().await.unwrap(), "data").unwrap()), want);

    // A JSON request answered in the type its Accept asks for, shaped by its own `to`.
    let resp = reqwest::Client::new()
        .post(server.url("/v1/convert"))
        .header("accept", NPY)
        .json(&json!({"from": "quaternion", "to": "matrix", "data": quats}))
        .send()
        .await
        .unwrap();
    assert_eq!(resp.headers()["content-type"], NPY);
    let a = read_npy(&resp.bytes().await.unwrap(), "data").unwrap();
    assert_eq!((a.shape.clone(), bits(&a.data)), (vec![1000, 3, 3], want.clone()));

    // And a binary request answered as JSON when asked.
    let resp = post(&url, NPY, Some("application/json"), write_npy(&[1000, 4], &quats)).await;
    let v: Value = resp.json().await.unwrap();
    assert_eq!(bits(&numbers(&v["data"]).unwrap()), want);

    // f32 input is widened exactly: the answer is that of the widened numbers.
    let q32: Vec<f32> = quats.iter().map(|x| *x as f32).collect();
    let header = "{'descr': '<f4', 'fortran_order': False, 'shape': (1000, 4), }\n";
    let mut f = b"\x93NUMPY\x01\x00".to_vec();
    f.extend_from_slice(&(header.len() as u16).to_le_bytes());
    f.extend_from_slice(header.as_bytes());
    f.extend(q32.iter().flat_map(|x| x.to_le_bytes()));
    let widened: Vec<f64> = q32.iter().map(|x| f64::from(*x)).collect();
    let from32 = read_npy(&post(&url, NPY, None, f).await.bytes().await.unwrap(), "data").unwrap();
    let from64 = read_npy(
        &post(&url, NPY, None, write_npy(&[1000, 4], &widened)).await.bytes().await.unwrap(),
        "data",
    )
    .unwrap();
    assert_eq!(bits(&from32.data), bits(&from64.data));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_operands_as_npz_and_the_answer_as_npy() {
    let server = Server::http(HttpConfig::default()).await;
    let a: Vec<f64> = (0..400).map(|i| f64::from(i % 13) - 6.0).collect();
    let b: Vec<f64> = (0..400).map(|i| f64::from(i % 7) - 3.0).collect();
    let want: Value = reqwest::Client::new()
        .post(server.url("/v1/compose"))
        .json(&json!({"a": a, "b": b, "layout": "xyzw"}))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let z = write_npz(&[
        ("a".into(), write_npy(&[100, 4], &a)),
        ("b".into(), write_npy(&[100, 4], &b)),
    ]);
    let resp = post(&server.url("/v1/compose?layout=xyzw"), NPZ, Some(NPY), z).await;
    assert_eq!(resp.status(), StatusCode::OK);
    let got = read_npy(&resp.bytes().await.unwrap(), "quaternions").unwrap();
    assert_eq!(got.shape, vec![100, 4]);
    assert_eq!(got.data, numbers(&want["quaternions"]).unwrap());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn malformed_binary_bodies_are_problems_with_the_contract_codes() {
    let server = Server::http(HttpConfig {
        max_body_bytes: 64 * 1024,
        limits: Limits { max_items: 100, ..Limits::default() },
        ..HttpConfig::default()
    })
    .await;
    let m2q = server.url("/v1/convert?from=matrix&to=quaternion");
    let eye = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let good = write_npy(&[1, 3, 3], &eye);
    let replace = |from: &[u8], to: &[u8]| {
        let mut f = good.clone();
        let at = f.windows(from.len()).position(|w| w == from).unwrap();
        f[at..at + to.len()].copy_from_slice(to);
        f
    };
    // (case, query, content type, body, status, error code)
    type Case<'a> = (&'a str, String, &'a str, Vec<u8>, StatusCode, &'a str);
    let cases: Vec<Case> = vec![
        (
            "big-endian",
            m2q.clone(),
            NPY,
            replace(b"<f8", b">f8"),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "integers",
            m2q.clone(),
            NPY,
            replace(b"<f8", b"<i8"),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "fortran",
            m2q.clone(),
            NPY,
            replace(b"False", b"True "),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "truncated",
            m2q.clone(),
            NPY,
            good[..good.len() - 3].to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "not npy",
            m2q.clone(),
            NPY,
            b"[1, 2, 3]".to_vec(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "quaternions for matrices",
            m2q.clone(),
            NPY,
            write_npy(&[9, 4], &[0.5; 36]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "shape_mismatch",
        ),
        ("raw ragged", m2q.clone(), RAW, vec![0; 20], StatusCode::BAD_REQUEST, "malformed_request"),
        (
            "raw not whole items",
            m2q.clone(),
            RAW,
            npy::write_raw(&[1.0; 10]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "shape_mismatch",
        ),
        (
            "non-finite",
            m2q.clone(),
            NPY,
            write_npy(&[1, 9], &[f64::NAN; 9]),
            StatusCode::UNPROCESSABLE_ENTITY,
            "non_finite_input",
        ),
        (
            "unknown option",
            server.url("/v1/convert?from=matrix&to=quaternion&colour=red"),
            NPY,
            good.clone(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "missing option",
            server.url("/v1/convert?from=matrix"),
            NPY,
            good.clone(),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "two arrays as npy",
            server.url("/v1/compose"),
            NPY,
            write_npy(&[1, 4], &[1.0, 0.0, 0.0, 0.0]),
            StatusCode::BAD_REQUEST,
            "malformed_request",
        ),
        (
            "too many items",
            m2q.clone(),
            NPY,
            write_npy(&[101, 9], &[0.0; 909]),
            StatusCode::PAYLOAD_TOO_LARGE,
            "batch_too_large",
        ),
        (
            "too many bytes",
            m2q.clone(),
            RAW,
            vec![0; 64 * 1024 + 8],
            StatusCode::PAYLOAD_TOO_LARGE,
            "batch_too_large",
        ),
    ];
    for (what, url, ctype, body, status, code) in cases {
        let (got_status, got_code, body) = problem(post(&url, ctype, None, body).await).await;
        assert_eq!((got_status, got_code.as_str()), (status, code), "{what}: {body}");
    }
    // A binary body for an operation that is not a batch one, or of a type no one speaks.
    let resp = post(&server.url("/v1/multiply"), NPY, None, good.clone()).await;
    assert_eq!(problem(resp).await.0, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    let resp = post(&m2q, "application/vnd.apache.arrow.stream", None, good).await;
    assert_eq!(problem(resp).await.0, StatusCode::UNSUPPORTED_MEDIA_TYPE);
    server.stop().await;
}

/// Batch answers are not compressed by default even for a client that asks (the measured
/// policy, docs/batch.md), and are with `--batch-compression`; `zstd` and `br` compress only
/// for a client that offers that codec.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn batch_answers_are_compressed_only_when_configured() {
    use versor::http::BatchCompression;
    let body = json!({"from": "quaternion", "to": "matrix", "data": vec![0.5; 4000]});
    let cases = [
        (BatchCompression::Off, "gzip, deflate, br, zstd", None),
        (BatchCompression::Fastest, "gzip", Some("gzip")),
        (BatchCompression::Fastest, "zstd", Some("zstd")),
        (BatchCompression::Zstd, "gzip, deflate, br", None),
        (BatchCompression::Zstd, "gzip, zstd", Some("zstd")),
        (BatchCompression::Br, "gzip, zstd", None),
        (BatchCompression::Br, "br", Some("br")),
    ];
    for (policy, accept, want) in cases {
        let server =
            Server::http(HttpConfig { batch_compression: policy, ..HttpConfig::default() }).await;
        let resp = reqwest::Client::new()
            .post(server.url("/v1/convert"))
            .header("accept-encoding", accept)
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(resp.status(), StatusCode::OK);
        let encoding =
            resp.headers().get("content-encoding").map(|v| v.to_str().unwrap().to_owned());
        assert_eq!(encoding.as_deref(), want, "{policy:?} for {accept:?}");
        server.stop().await;
    }
}

/// The batch operations of the op table (family `batch`), by name.
fn batch_ops() -> Vec<&'static str> {
    struct Names(Vec<&'static str>);
    impl versor::ops::EachOp for Names {
        fn visit<O: versor::ops::Operation>(&mut self) {
            if O::INFO.family == versor::ops::Family::Batch {
                self.0.push(O::INFO.name);
            }
        }
    }
    let mut names = Names(Vec::new());
    versor::ops::each_op(&mut names);
    names.0
}

/// The numbers of a JSON answer field as bits, booleans as 0/1, a `{w, x, y, z}` object in
/// that order: what its binary column must hold exactly.
fn json_bits(v: &Value) -> Vec<u64> {
    match v {
        Value::Array(items) => items.iter().flat_map(json_bits).collect(),
        Value::Bool(b) => vec![f64::from(u8::from(*b)).to_bits()],
        Value::Object(o) => ["w", "x", "y", "z"].iter().flat_map(|k| json_bits(&o[*k])).collect(),
        other => numbers(&json!([other])).unwrap().iter().map(|x| x.to_bits()).collect(),
    }
}

fn array_bits(op: &str, name: &str, bytes: &[u8]) -> Vec<u64> {
    json_bits(&npy_as_json(op, name, bytes))
}

/// Every batch operation of the op table takes binary bodies and answers them with the JSON
/// answer's numbers bit for bit: its largest valid corpus vector sent as JSON, then as `.npy`
/// (its one array) or `.npz` (several), answered as `.npz` (all arrays) and `.npy` (the first,
/// the others named in `Versor-Omitted-Arrays`), and as raw f64 where the request is one array.
/// A batch operation added to the table without its arrays fails here.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_batch_op_of_the_table_answers_binary_as_json() {
    let server = Server::http(HttpConfig::default()).await;
    let cases = common::cases();
    let client = reqwest::Client::new();
    let ops = batch_ops();
    assert!(ops.len() >= 11, "the op table has only {} batch operations: {ops:?}", ops.len());
    let mut failures = Vec::new();
    for op in &ops {
        let required: Vec<_> = ARRAYS
            .iter()
            .filter(|a| a.op == *op && a.request.is_some() && !a.optional)
            .map(|a| a.field)
            .collect();
        if required.is_empty() {
            // No array in (`identity`): its answer arrays still come as .npy for a JSON request
            // that asks for one, bit for bit the JSON answer's.
            if let Err(why) = answers_only(&server, &cases, op).await {
                failures.push(why);
            }
            continue;
        }
        let size = |c: &&versor::corpus::Case| c.test.input.to_string().len();
        let Some(case) = cases
            .iter()
            .filter(|c| c.op == *op && c.test.result == "valid")
            .filter(|c| binary_form(op, &c.test.input).is_some())
            .max_by_key(size)
        else {
            failures.push(format!("{op}: no valid corpus vector with a binary form"));
            continue;
        };
        let input = &case.test.input;
        let json_answer: Value = client
            .post(server.url(&format!("/v1/{op}")))
            .json(input)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        let Value::Object(want) = &json_answer else {
            failures.push(format!("{op}: the JSON answer is not an object: {json_answer}"));
            continue;
        };
        let (npz_body, query) = binary_form(op, input).unwrap();
        let url = server.url(&format!("/v1/{op}?{query}"));
        // The request: one array as .npy, several as .npz.
        let sent_arrays: Vec<&str> = ARRAYS
            .iter()
            .filter(|a| a.op == *op && a.request.is_some() && input.get(a.field).is_some())
            .map(|a| a.field)
            .collect();
        let lone = sent_arrays.len() == 1;
        let (ctype, body) = if let ([field], true) = (required.as_slice(), lone) {
            let members = npy::npz_members(&npz_body).unwrap();
            let (_, bytes) = members.iter().find(|(n, _)| n == field).unwrap();
            (NPY, bytes.to_vec())
        } else {
            (NPZ, npz_body.clone())
        };

        let resp = post(&url, ctype, Some(NPZ), body.clone()).await;
        if resp.status() != StatusCode::OK {
            failures.push(format!("{op} ({}): {}", case.test.id, problem(resp).await.2));
            continue;
        }
        let got = resp.bytes().await.unwrap();
        let members = npy::npz_members(&got).unwrap();
        let names: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
        let want_names: Vec<&str> = want.keys().map(String::as_str).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        if sorted != want_names {
            failures.push(format!("{op}: .npz arrays {names:?}, JSON fields {want_names:?}"));
            continue;
        }
        for (name, bytes) in &members {
            if array_bits(op, name, bytes) != json_bits(&want[name.as_str()]) {
                failures.push(format!("{op}: .npz `{name}` differs from the JSON answer"));
            }
        }

        let resp = post(&url, ctype, Some(NPY), body.clone()).await;
        let omitted = resp
            .headers()
            .get("versor-omitted-arrays")
            .map(|v| v.to_str().unwrap().to_owned())
            .unwrap_or_default();
        let first = names[0];
        if array_bits(op, first, &resp.bytes().await.unwrap()) != json_bits(&want[first]) {
            failures.push(format!("{op}: .npy answer differs from the JSON `{first}`"));
        }
        if omitted != names[1..].join(", ") {
            failures
                .push(format!("{op}: Versor-Omitted-Arrays {omitted:?}, not {:?}", &names[1..]));
        }

        if let ([field], true) = (required.as_slice(), lone) {
            let a = read_npy(&body, field).unwrap();
            let resp = post(&url, RAW, Some(RAW), npy::write_raw(&a.data)).await;
            assert_eq!(resp.status(), StatusCode::OK, "{op} raw");
            let got = resp.bytes().await.unwrap();
            let want_bits = json_bits(&want[first]);
            let got_bits: Vec<u64> = if got.len() == want_bits.len() {
                // One byte per boolean.
                got.iter().map(|b| f64::from(*b).to_bits()).collect()
            } else {
                npy::read_raw(&got, first).unwrap().iter().map(|x| x.to_bits()).collect()
            };
            if got_bits != want_bits {
                failures.push(format!("{op}: raw answer differs from the JSON `{first}`"));
            }
        }
    }
    assert!(failures.is_empty(), "{} failed:\n{}", failures.len(), failures.join("\n"));
    server.stop().await;
}

/// An op whose request has no arrays: its valid vectors as JSON, answered as JSON and as .npy
/// (`Accept`), the first answer array of `ARRAYS` bit for bit the JSON answer's.
async fn answers_only(
    server: &Server,
    cases: &[versor::corpus::Case],
    op: &str,
) -> Result<(), String> {
    let Some(first) = ARRAYS.iter().find(|a| a.op == op && a.answer.is_some()) else {
        return Err(format!("{op}: no array at all in its row of the table"));
    };
    let client = reqwest::Client::new();
    let url = server.url(&format!("/v1/{op}"));
    let mut seen = 0;
    for case in cases.iter().filter(|c| c.op == op && c.test.result == "valid") {
        let input = &case.test.input;
        let json_answer: Value =
            client.post(&url).json(input).send().await.unwrap().json().await.unwrap();
        let resp = client.post(&url).header("accept", NPY).json(input).send().await.unwrap();
        if resp.status() != StatusCode::OK {
            return Err(format!("{op} {}: .npy answer {}", case.test.id, resp.status()));
        }
        let bytes = resp.bytes().await.unwrap();
        let got = array_bits(op, first.field, &bytes);
        if got != json_bits(&json_answer[first.field]) {
            return Err(format!("{op} {}: the .npy answer differs from the JSON", case.test.id));
        }
        seen += 1;
    }
    if seen == 0 { Err(format!("{op}: no valid corpus vector")) } else { Ok(()) }
}
