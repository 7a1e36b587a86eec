//! The bodies of the fuzz targets. `fuzz/fuzz_targets/*.rs` hand libFuzzer's bytes to these
//! functions, and `tests/fuzz_replay.rs` replays the committed inputs (`fuzz/corpus/<target>/`,
//! `fuzz/regressions/<target>/`) through the same functions as an ordinary test, so CI needs no
//! fuzzing engine. Each function takes arbitrary bytes and panics only when a promise of the
//! contract breaks: a parser panics, an error is `internal` (reserved for faults of the
//! service), a success carries a non-finite number, or two paths that must agree do not. The
//! checks are the fuzzer's oracle, so they are `assert!`s, not `Result`s. docs/testing.md says
//! how to run the targets and what they found.

use std::sync::OnceLock;

use prost::Message as _;
use serde_json::Value;

use crate::corpus::{self, Answer, Case};
use crate::error::{Error, ErrorCode};
use crate::grpc::{GrpcOp, Packed as _, WithGrpcOp, with_grpc_op};
use crate::http::npy::{self, Array, Sink};
use crate::ops::{self, Call, Limits, OPS, Operation};

/// The limits of a fuzzed call: the server's, with fewer items, so that `random`'s `count` or a
/// long list keeps one execution in microseconds. Every limit is still enforced, so a request
/// over it must be refused with `batch_too_large`, never run.
fn limits() -> Limits {
    Limits { max_items: 256, ..Limits::default() }
}

/// The same numbers, bit for bit (NaN included): two readers of one input must agree exactly.
fn same_array(a: &Array, b: &Array) -> bool {
    a.shape == b.shape
        && a.data.len() == b.data.len()
        && a.data.iter().zip(&b.data).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn assert_not_internal(e: &Error, what: &str) {
    assert!(e.code != ErrorCode::Internal, "{what}: internal error: {}", e.message);
}

/// `.npy` as a request body or `.npz` member: read whole, then, if it is readable, written back
/// and read again (the same array); and the streaming sink fed the same bytes in chunks whose
/// size the first byte picks gives the same array, or an error of the same code.
pub fn npy(data: &[u8]) {
    let (chunk, body) = match data.split_first() {
        Some((c, rest)) => (usize::from(*c) + 1, rest),
        None => (1, data),
    };
    let whole = npy::read_npy(body, "rotations");
    if let Err(e) = &whole {
        assert_not_internal(e, "read_npy");
    }
    if let Ok(a) = &whole {
        assert_eq!(a.shape.iter().product::<usize>(), a.data.len(), "shape and data disagree");
        let again = npy::read_npy(&npy::write_npy(&a.shape, &a.data), "rotations")
            .expect("versor's own .npy must read back");
        assert!(same_array(a, &again), "write_npy then read_npy changed the array");
    }
    for declared in [None, Some(body.len())] {
        let mut sink = Sink::npy("rotations", declared);
        for piece in body.chunks(chunk) {
            sink.push(piece);
        }
        assert_eq!(sink.received(), body.len());
        match (&whole, sink.finish()) {
            (Ok(a), Ok(b)) => assert!(same_array(a, &b), "the sink read another array"),
            (Err(a), Err(b)) => assert_eq!(a.code, b.code, "sink: {} / whole: {}", b, a),
            (a, b) => panic!("read_npy and the sink disagree: {a:?} / {b:?}"),
        }
    }
    let _ = npy::read_npy_or_indices(body, "gimbal_lock");
    let _ = npy::read_npy_text(body, "seq");
}

/// Raw little-endian f64 bodies: whole and streamed, the same numbers or the same error.
pub fn raw(data: &[u8]) {
    let (chunk, body) = match data.split_first() {
        Some((c, rest)) => (usize::from(*c) + 1, rest),
        None => (1, data),
    };
    let whole = npy::read_raw(body, "data");
    let mut sink = Sink::raw("data", Some(body.len()));
    for piece in body.chunks(chunk) {
        sink.push(piece);
    }
    match (&whole, sink.finish()) {
        (Ok(a), Ok(b)) => {
            assert_eq!(b.shape, vec![a.len()]);
            assert!(a.iter().zip(&b.data).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
        (Err(a), Err(b)) => assert_eq!(a.code, b.code),
        (a, b) => panic!("read_raw and the raw sink disagree: {a:?} / {b:?}"),
    }
    if let Ok(a) = &whole {
        let back = npy::write_raw(a);
        assert_eq!(back, body, "write_raw(read_raw(b)) is not b");
    }
}

/// `.npz` bodies (a zip of `.npy` members): the member list and every reader of it.
pub fn npz(data: &[u8]) {
    if let Err(e) = npy::npz_members(data) {
        assert_not_internal(&e, "npz_members");
    }
    match npy::read_npz(data) {
        Ok(members) => {
            for (name, a) in &members {
                assert!(!name.is_empty() || members.len() == 1, "an unnamed member");
                assert_eq!(a.shape.iter().product::<usize>(), a.data.len());
            }
        }
        Err(e) => assert_not_internal(&e, "read_npz"),
    }
    let _ = npy::read_npz_or_indices(data);
}

/// Every float of a successful answer, written as TOML (which, unlike JSON, keeps NaN and
/// infinity as themselves): `None` when the answer has a shape TOML cannot hold.
fn floats_finite(resp: &impl serde::Serialize) -> Option<bool> {
    fn walk(v: &toml::Value) -> bool {
        match v {
            toml::Value::Float(f) => f.is_finite(),
            toml::Value::Array(a) => a.iter().all(walk),
            toml::Value::Table(t) => t.values().all(walk),
            _ => true,
        }
    }
    toml::Value::try_from(resp).ok().map(|v| walk(&v))
}

/// The operation the first byte picks, and the rest of the input.
fn pick_op(data: &[u8]) -> Option<(&'static str, &[u8])> {
    let (first, rest) = data.split_first()?;
    Some((OPS[usize::from(*first) % OPS.len()].name, rest))
}

/// What one door made of a request: the answer as JSON, or the error's code.
type Outcome = std::result::Result<Value, ErrorCode>;

fn outcome<O: Operation>(result: crate::Result<O::Response>, door: &str) -> Outcome {
    match result {
        Ok(resp) => {
            assert_ne!(
                floats_finite(&resp),
                Some(false),
                "{door}: a non-finite number in {}",
                O::INFO.name
            );
            Ok(serde_json::to_value(&resp).expect("every response serialises"))
        }
        Err(e) => {
            assert_not_internal(&e, O::INFO.name);
            Err(e.code)
        }
    }
}

/// One operation's request body through the HTTP JSON door's reader and the operation, and the
/// same decoded request through the gRPC door's path (to the protobuf message, encoded, decoded,
/// in the repeated-doubles form and in the bytes form, back to the request, run, the answer to
/// its message and back): every path gives the same answer to the bit, or the same error code.
/// The first byte picks the operation, the rest is the body.
pub fn op_json(data: &[u8]) {
    let Some((name, body)) = pick_op(data) else { return };
    struct Visit<'a>(&'a [u8]);
    impl WithGrpcOp for Visit<'_> {
        type Output = ();
        fn visit<O: GrpcOp>(self) {
            differential::<O>(self.0);
        }
    }
    with_grpc_op(name, Visit(body)).expect("every operation of OPS has its RPC");
}

fn differential<O: GrpcOp>(body: &[u8]) {
    let limits = limits();
    // The JSON reader's fast path (`parse_fast`, hand-written) and serde's must read a body
    // alike: the fast path answers only bodies serde would accept, with the same request.
    if let Some(fast) = <O::Request as ops::RequestBody>::parse_fast(body) {
        let slow: O::Request = serde_json::from_slice(body).unwrap_or_else(|e| {
            panic!("{}: parse_fast read a body serde refuses: {e}", O::INFO.name)
        });
        let (fast, slow) = (serde_json::to_value(&fast), serde_json::to_value(&slow));
        assert_eq!(
            fast.ok(),
            slow.ok(),
            "{}: parse_fast and serde read different requests",
            O::INFO.name
        );
    }
    let json = match ops::parse_request::<O>(body) {
        Ok(req) => outcome::<O>(O::run(req, &mut Call::new(&limits)), "HTTP"),
        Err(e) => {
            assert_not_internal(&e, "parse_request");
            return;
        }
    };
    for bytes_form in [false, true] {
        // The request types are not `Clone` (and a NaN has no JSON to copy it through): the
        // gRPC path gets its own read of the body.
        let req = ops::parse_request::<O>(body).expect("a body read once reads again");
        let mut message = O::PbRequest::from(req);
        if bytes_form {
            message.pack();
        }
        let wire = message.encode_to_vec();
        let decoded = O::PbRequest::decode(wire.as_slice()).expect("our own message decodes");
        let grpc = grpc_run::<O>(decoded, &limits);
        match (&json, &grpc) {
            (Ok(a), Ok(b)) => assert!(a == b, "{}: HTTP {a} / gRPC {b}", O::INFO.name),
            (Err(a), Err(b)) => assert_eq!(a, b, "{}: the doors' codes differ", O::INFO.name),
            (a, b) => panic!("{}: HTTP {a:?} / gRPC {b:?}", O::INFO.name),
        }
    }
}

/// The gRPC door's path for a decoded message (`grpc::answer`, what the service runs, without
/// the scheduling), then the answer's message encoded, decoded and read back as a client would.
fn grpc_run<O: GrpcOp>(message: O::PbRequest, limits: &Limits) -> Outcome {
    let run = || -> crate::Result<O::Response> {
        let (answer, _) = crate::grpc::answer::<O>(message, Call::new(limits))?;
        let mut back = O::PbResponse::decode(answer.encode_to_vec().as_slice())
            .expect("our own answer decodes");
        back.unpack()?;
        Ok(back.try_into().expect("our own answer reads back"))
    };
    outcome::<O>(run(), "gRPC")
}

/// Arbitrary bytes as an operation's protobuf request (the first byte picks it), through the
/// gRPC door's path: never a panic, never `internal`, never a non-finite number answered.
pub fn op_protobuf(data: &[u8]) {
    let Some((name, body)) = pick_op(data) else { return };
    struct Visit<'a>(&'a [u8]);
    impl WithGrpcOp for Visit<'_> {
        type Output = ();
        fn visit<O: GrpcOp>(self) {
            // tonic answers a message that does not decode before the service sees it.
            if let Ok(message) = O::PbRequest::decode(self.0) {
                let _ = grpc_run::<O>(message, &limits());
            }
        }
    }
    with_grpc_op(name, Visit(body)).expect("every operation of OPS has its RPC");
}

/// The tokens file: whatever it holds, every plain token line it accepts is then accepted as a
/// bearer token, and a near miss is not.
pub fn tokens(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(tokens) = crate::auth::Tokens::parse(text) else { return };
    for line in text.lines().map(str::trim) {
        if line.is_empty() || line.starts_with('#') || line.starts_with("sha256:") {
            continue;
        }
        assert!(tokens.accepts(line.as_bytes()), "a token of the file is refused: {line:?}");
    }
    let miss = format!("{}\u{1}", text.lines().next().unwrap_or(""));
    if !text.lines().any(|l| l.trim() == miss.trim()) && !text.contains("sha256:") {
        assert!(!tokens.accepts(miss.as_bytes()), "a token not in the file is accepted");
    }
}

/// A configuration file: TOML, then versor's mapping of its keys onto flags
/// ([`crate::config::file_args`]) against a command with each kind of flag `versor serve` has.
pub fn config(data: &[u8]) {
    use clap::{Arg, ArgAction, Command};
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(table) = text.parse::<toml::Table>() else { return };
    let cmd = || {
        Command::new("serve")
            .arg(Arg::new("http_addr").long("http-addr").default_value("127.0.0.1:8080"))
            .arg(Arg::new("max_items").long("max-items").value_parser(clap::value_parser!(u64)))
            .arg(Arg::new("log_json").long("log-json").action(ArgAction::SetTrue))
            .arg(Arg::new("cors_allow_origin").long("cors-allow-origin").action(ArgAction::Append))
            .arg(Arg::new("config").long("config"))
    };
    let matches = cmd().try_get_matches_from(["serve"]).expect("no arguments parse");
    if let Ok(extra) = crate::config::file_args(&cmd(), &matches, &table) {
        let argv = std::iter::once("serve".into()).chain(extra);
        // clap may refuse a value (a bad number): an error to print, never a panic.
        let _ = cmd().try_get_matches_from(argv);
    }
}

fn embedded_cases() -> &'static [Case] {
    static CASES: OnceLock<Vec<Case>> = OnceLock::new();
    CASES.get_or_init(|| corpus::load_embedded().expect("the embedded corpus loads"))
}

/// One answer line of a library adapter (`versor conformance --exec`), read as the runner reads
/// it and compared with a vector of the corpus (the first two bytes pick it): the comparison of
/// any answer at all with any vector ends in a verdict, never a panic.
pub fn adapter_line(data: &[u8]) {
    let [a, b, line @ ..] = data else { return };
    let cases = embedded_cases();
    let case = &cases[usize::from(u16::from_le_bytes([*a, *b])) % cases.len()];
    let Ok(value) = serde_json::from_slice::<Value>(line) else { return };
    let answer: Answer = match crate::conformance::reply_of(value) {
        crate::conformance::Reply::Answer(answer) => answer,
        _ => return,
    };
    let _ = corpus::check(case, &answer);
    if let Ok(body) = &answer {
        let _ = corpus::error_eps(case, body);
    }
}

/// A target's body: arbitrary bytes in, a panic when a promise breaks.
pub type Target = fn(&[u8]);

/// Every fuzz target: its name (the file `fuzz/fuzz_targets/{name}.rs`, the folders
/// `fuzz/corpus/{name}/` and `fuzz/regressions/{name}/`) and its body. tests/fuzz_replay.rs
/// checks that fuzz/ has exactly these.
pub const TARGETS: &[(&str, Target)] = &[
    ("npy", npy),
    ("raw", raw),
    ("npz", npz),
    ("op_json", op_json),
    ("op_protobuf", op_protobuf),
    ("tokens", tokens),
    ("config", config),
    ("adapter_line", adapter_line),
];

/// The index byte [`pick_op`] maps to `op`.
fn op_byte(op: &str) -> Option<u8> {
    OPS.iter().position(|o| o.name == op).and_then(|i| u8::try_from(i).ok())
}

/// Starting inputs for a target, made from the corpus (each vector's request, as the target
/// reads it), so the fuzzer begins where the contract's cases are. `fuzz/seed.sh` writes them
/// into `fuzz/corpus/`; the replay test runs them too.
#[must_use]
pub fn seeds(target: &str) -> Vec<Vec<u8>> {
    let cases = embedded_cases();
    let bodies = || {
        cases.iter().filter_map(|c| {
            let body = serde_json::to_vec(&c.test.input).ok()?;
            Some((c, op_byte(&c.op)?, body))
        })
    };
    match target {
        "op_json" => bodies().map(|(_, i, body)| [vec![i], body].concat()).collect(),
        "op_protobuf" => bodies()
            .filter_map(|(c, i, _)| Some([vec![i], protobuf_of(&c.op, &c.test.input)?].concat()))
            .collect(),
        "npy" | "raw" | "npz" => {
            let arrays = cases.iter().filter_map(|c| {
                let data = c.test.input.get("data")?.as_array()?;
                let data: Vec<f64> = data.iter().filter_map(Value::as_f64).collect();
                (!data.is_empty()).then_some(data)
            });
            arrays
                .take(64)
                .map(|d| match target {
                    "raw" => [vec![7], npy::write_raw(&d)].concat(),
                    "npz" => npy::write_npz(&[("data".to_owned(), npy::write_npy(&[d.len()], &d))]),
                    _ => [vec![31], npy::write_npy(&[d.len()], &d)].concat(),
                })
                .collect()
        }
        "tokens" => vec![
            b"# tokens\nalpha\n  beta  \n".to_vec(),
            format!("sha256:{}\nplain\n", "ab".repeat(32)).into_bytes(),
        ],
        "config" => vec![
            b"http_addr = \"0.0.0.0:9000\"\nmax_items = 5\nlog_json = true\n".to_vec(),
            b"cors_allow_origin = [\"https://a.example\", \"https://b.example\"]\n".to_vec(),
        ],
        "adapter_line" => cases
            .iter()
            .enumerate()
            .take(512)
            .filter_map(|(n, c)| {
                let line = match (&c.test.expected, &c.test.error) {
                    (Some(v), _) => v.to_string(),
                    (None, Some(code)) => serde_json::json!({ "error": code }).to_string(),
                    (None, None) => return None,
                };
                let n = u16::try_from(n).ok()?.to_le_bytes();
                Some([&n[..], line.as_bytes(), b"\n"].concat())
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// A corpus request as its operation's protobuf message, encoded (`None` when the JSON has no
/// protobuf form, such as a string where a number goes).
fn protobuf_of(op: &str, input: &Value) -> Option<Vec<u8>> {
    struct Visit<'a>(&'a Value);
    impl WithGrpcOp for Visit<'_> {
        type Output = Option<Vec<u8>>;
        fn visit<O: GrpcOp>(self) -> Option<Vec<u8>> {
            let req: O::Request = ops::json::from_value(self.0).ok()?;
            Some(O::PbRequest::from(req).encode_to_vec())
        }
    }
    with_grpc_op(op, Visit(input))?
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Serialize)]
    struct Shape {
        scalar: f64,
        rows: Vec<[f64; 3]>,
        missing: Option<f64>,
        name: &'static str,
    }

    /// The oracle itself: a NaN or an infinity anywhere in an answer is seen, and a finite
    /// answer with the shapes answers have (nested arrays, an absent option) passes.
    #[test]
    fn the_finite_check_sees_every_non_finite_number() {
        let ok = Shape { scalar: 1.0, rows: vec![[0.0, -0.0, 1e308]], missing: None, name: "x" };
        assert_eq!(floats_finite(&ok), Some(true));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let deep = Shape { scalar: 1.0, rows: vec![[0.0, bad, 1.0]], missing: None, name: "x" };
            assert_eq!(floats_finite(&deep), Some(false));
            let top = Shape { scalar: bad, rows: vec![], missing: Some(1.0), name: "x" };
            assert_eq!(floats_finite(&top), Some(false));
        }
    }

    /// Every valid corpus vector's answer can be checked (TOML holds its shape), so the check
    /// is not vacuous for any operation.
    #[test]
    fn every_operation_answer_can_be_checked() {
        struct Visit<'a>(&'a Value);
        impl WithGrpcOp for Visit<'_> {
            type Output = Option<Option<bool>>;
            fn visit<O: GrpcOp>(self) -> Self::Output {
                let req: O::Request = ops::json::from_value(self.0).ok()?;
                let resp = O::run(req, &mut Call::new(&Limits::default())).ok()?;
                Some(floats_finite(&resp))
            }
        }
        let mut unchecked = Vec::new();
        for case in embedded_cases().iter().filter(|c| c.test.result == "valid") {
            if let Some(Some(None)) = with_grpc_op(&case.op, Visit(&case.test.input)) {
                unchecked.push(case.test.id.clone());
            }
        }
        assert!(unchecked.is_empty(), "answers TOML cannot hold: {unchecked:?}");
    }
}
