//! What an operator sees of versor: the Prometheus metrics, the access log line of every
//! request, request ids and W3C trace context. Both front doors report each finished request
//! through one function, [`finish`], so the metrics and the log lines of HTTP and gRPC are the
//! same by construction; only how a door learns the facts (its guard, its tower layer) differs.
//!
//! The metrics are process-wide: a scrape sees the whole process, whichever door or server
//! instance served the request. Counters and the other gauges live in the `metrics` crate's
//! recorder, exported by `metrics-exporter-prometheus`; the histograms ([`hist`]) and the
//! in-flight gauge are versor's own atomics, rendered beside them, because they change on every
//! request and must neither grow nor contend. Every label value is taken
//! from a fixed set (the operation table, the error codes, a few route names), so no client
//! input can grow the number of series.

pub mod access;
pub(crate) mod hist;
pub mod otlp;

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{LazyLock, OnceLock};
use std::time::Duration;

use metrics::{Counter, counter, gauge};
use metrics_exporter_prometheus::{PrometheusBuilder, PrometheusHandle};

use crate::error::ErrorCode;
use crate::ops::OPS;

/// Which front door served a request: the `door` label and the access log's `door` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Door {
    Http,
    Grpc,
}

impl Door {
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Door::Http => "http",
            Door::Grpc => "grpc",
        }
    }
}

/// The metric names, all in one place (docs/operations.md lists them with their labels).
pub mod names {
    pub const REQUESTS: &str = "versor_requests_total";
    pub const DURATION: &str = "versor_request_duration_seconds";
    pub const REQUEST_BYTES: &str = "versor_request_size_bytes";
    pub const RESPONSE_BYTES: &str = "versor_response_size_bytes";
    pub const BATCH_ITEMS: &str = "versor_batch_items";
    pub const IN_FLIGHT: &str = "versor_in_flight_requests";
    pub const SHED: &str = "versor_shed_requests_total";
    pub const TIMED_OUT: &str = "versor_timed_out_requests_total";
    pub const QUEUE_DEPTH: &str = "versor_compute_queue_depth";
    pub const BUILD_INFO: &str = "versor_build_info";
}

/// The process's recorder, installed the first time anything is recorded or rendered. The
/// registry is process-wide: a scrape sees every door and every server of the process. It
/// holds the counters and gauges; the histograms are [`hist`]'s.
static HANDLE: LazyLock<PrometheusHandle> = LazyLock::new(install);

// 50 µs to ~100 s: a small operation answers in tens of microseconds, a large batch in seconds;
// the time limit is 30 s by default.
static DURATION: LazyLock<hist::Family> = LazyLock::new(|| {
    hist::Family::new(
        names::DURATION,
        "Time from a request's arrival to its answer, by door and operation",
        1e9,
        50_000,
        2,
        22,
    )
});
// 64 B to 64 MiB (the default body limit), by factors of 4.
static REQUEST_BYTES: LazyLock<hist::Family> = LazyLock::new(|| {
    hist::Family::new(
        names::REQUEST_BYTES,
        "Request body sizes (HTTP Content-Length where sent, gRPC bytes), by door and operation",
        1.0,
        64,
        4,
        11,
    )
});
static RESPONSE_BYTES: LazyLock<hist::Family> = LazyLock::new(|| {
    hist::Family::new(
        names::RESPONSE_BYTES,
        "Response body sizes where known, by door and operation",
        1.0,
        64,
        4,
        11,
    )
});
// 1 to ~16 M items (the default item limit is 10 M), by factors of 4.
static BATCH_ITEMS: LazyLock<hist::Family> = LazyLock::new(|| {
    hist::Family::new(
        names::BATCH_ITEMS,
        "Items per batch request, by door and operation",
        1.0,
        1,
        4,
        13,
    )
});

fn install() -> PrometheusHandle {
    let builder = PrometheusBuilder::new();
    let recorder = builder.build_recorder();
    let handle = recorder.handle();
    // Only fails when a recorder is already installed (an embedding program's own): versor's
    // metrics then go to that one and /metrics shows what this handle saw (nothing).
    let _ = metrics::set_global_recorder(recorder);
    describe();
    gauge!(
        names::BUILD_INFO,
        "version" => env!("CARGO_PKG_VERSION"),
        "git_commit" => option_env!("VERSOR_GIT_COMMIT").unwrap_or("unknown"),
        "simd" => simd_level(),
    )
    .set(1.0);
    handle
}

fn simd_level() -> &'static str {
    use versor_core::batch::SimdLevel;
    match SimdLevel::detected() {
        SimdLevel::Portable => "portable",
        SimdLevel::Avx2 => "avx2",
        SimdLevel::Avx512 => "avx512",
    }
}

fn describe() {
    use metrics::{describe_counter, describe_gauge};
    describe_counter!(
        names::REQUESTS,
        "Requests answered, by door, operation (op) and outcome code (ok or the error code)"
    );
    describe_counter!(
        names::SHED,
        "Requests refused at once because too many were in flight (code overloaded), by door"
    );
    describe_counter!(
        names::TIMED_OUT,
        "Requests dropped at the server's time limit (code timeout), by door"
    );
    describe_gauge!(names::QUEUE_DEPTH, "Jobs waiting for the compute pool");
    describe_gauge!(
        names::BUILD_INFO,
        "The running build: version, git commit, SIMD level; always 1"
    );
}

/// Makes sure the recorder is installed (so metrics recorded from now on are kept).
pub fn init() {
    LazyLock::force(&HANDLE);
}

/// The metrics in the Prometheus text exposition format (version 0.0.4).
#[must_use]
pub fn render() -> String {
    let mut text = HANDLE.render();
    render_in_flight(&mut text);
    for family in [&DURATION, &REQUEST_BYTES, &RESPONSE_BYTES, &BATCH_ITEMS] {
        family.render(&mut text);
    }
    text
}

/// The content type of [`render`]'s text.
pub const METRICS_CONTENT_TYPE: &str = "text/plain; version=0.0.4; charset=utf-8";

/// For the compute pool: how many jobs are waiting now. One call per change is enough; the
/// gauge keeps the last value.
#[allow(clippy::cast_precision_loss)]
pub fn set_queue_depth(n: usize) {
    init();
    gauge!(names::QUEUE_DEPTH).set(n as f64);
}

/// For a batch operation that knows its item count: one observation of `versor_batch_items`.
pub fn batch_items(door: Door, op: &'static str, items: usize) {
    BATCH_ITEMS.series(door, op).record(u64::try_from(items).unwrap_or(u64::MAX));
}

/// One request in flight on `door`, counted until it is dropped.
pub struct InFlight(Door);

/// Requests in flight, by door: plain integers rather than the exporter's gauges, whose every
/// change is a floating-point compare-and-swap loop, two per request on a counter every worker
/// shares.
static IN_FLIGHT: [AtomicI64; 2] = [AtomicI64::new(0), AtomicI64::new(0)];

impl InFlight {
    #[must_use]
    pub fn start(door: Door) -> InFlight {
        IN_FLIGHT[door as usize].fetch_add(1, Ordering::Relaxed);
        InFlight(door)
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        IN_FLIGHT[self.0 as usize].fetch_sub(1, Ordering::Relaxed);
    }
}

fn render_in_flight(out: &mut String) {
    let name = names::IN_FLIGHT;
    let _ = write!(out, "# HELP {name} Requests being served now, by door\n# TYPE {name} gauge\n");
    for door in [Door::Http, Door::Grpc] {
        let n = IN_FLIGHT[door as usize].load(Ordering::Relaxed);
        let _ = writeln!(out, "{name}{{door=\"{}\"}} {n}", door.as_str());
    }
    out.push('\n');
}

/// A label string's identity: its address and length. Every label value is a `'static` string
/// from a fixed set, so a map keyed by them stays small; two equal strings at different
/// addresses only make two entries for the same series.
type LabelKey = (usize, usize);

fn label_key(s: &'static str) -> LabelKey {
    (s.as_ptr() as usize, s.len())
}

/// Hashes label keys with a multiply per word rather than SipHash, whose defence against
/// chosen keys these do not need: versor's own addresses and lengths, never a client's text.
#[derive(Default)]
struct LabelHasher(u64);

impl std::hash::Hasher for LabelHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }

    fn write_u64(&mut self, n: u64) {
        self.0 = (self.0.rotate_left(5) ^ n).wrapping_mul(0x517c_c1b7_2722_0a95);
    }

    fn write_usize(&mut self, n: usize) {
        self.write_u64(n as u64);
    }
}

type LabelMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<LabelHasher>>;

/// The series of one operation on one door.
struct OpSeries {
    duration: &'static hist::Series,
    request_bytes: &'static hist::Series,
    response_bytes: &'static hist::Series,
}

thread_local! {
    // Each request's series, looked up once per thread rather than on every request: the
    // registry builds and hashes a key each time, a measurable share of a small request.
    static OP_SERIES: RefCell<LabelMap<(Door, LabelKey), OpSeries>> =
        RefCell::new(LabelMap::default());
    static REQUEST_COUNTERS: RefCell<LabelMap<(Door, LabelKey, LabelKey), Counter>> =
        RefCell::new(LabelMap::default());
}

fn with_op_series<R>(door: Door, op: &'static str, f: impl FnOnce(&OpSeries) -> R) -> R {
    OP_SERIES.with(|m| {
        let mut m = m.borrow_mut();
        let series = m.entry((door, label_key(op))).or_insert_with(|| OpSeries {
            duration: DURATION.series(door, op),
            request_bytes: REQUEST_BYTES.series(door, op),
            response_bytes: RESPONSE_BYTES.series(door, op),
        });
        f(series)
    })
}

fn count_request(door: Door, op: &'static str, code: &'static str) {
    REQUEST_COUNTERS.with(|m| {
        m.borrow_mut()
            .entry((door, label_key(op), label_key(code)))
            .or_insert_with(
                || counter!(names::REQUESTS, "door" => door.as_str(), "op" => op, "code" => code),
            )
            .increment(1);
    });
}

/// The `op` label of an HTTP path: the operation's name, one of the service's own routes, or
/// `other` (so that probing random paths cannot create series); and the path itself as a
/// `'static` string when it is one of the service's (`None` for `other`), so that the common
/// case keeps it without a copy.
#[must_use]
pub fn http_route(path: &str) -> (&'static str, Option<&'static str>) {
    if let Some(name) = path.strip_prefix("/v1/") {
        return OPS
            .iter()
            .find(|o| o.name == name)
            .map_or(("other", None), |o| (o.name, Some(o.http_path)));
    }
    match path {
        "/healthz" => ("healthz", Some("/healthz")),
        "/readyz" => ("readyz", Some("/readyz")),
        "/metrics" => ("metrics", Some("/metrics")),
        _ => ("other", None),
    }
}

/// The `op` label of a gRPC path (`/versor.v1.VersorService/Multiply` → `multiply`).
#[must_use]
pub fn grpc_op(path: &str) -> &'static str {
    if let Some(method) = path.strip_prefix("/versor.v1.VersorService/") {
        if method == "ConvertStream" {
            return "convert_stream";
        }
        return OPS.iter().find(|o| o.pascal == method).map_or("other", |o| o.name);
    }
    if path.starts_with("/grpc.health.v1.Health/") {
        return "health";
    }
    if path.starts_with("/grpc.reflection.") {
        return "reflection";
    }
    "other"
}

/// The transport's own codes, besides the contract's ([`ErrorCode`]).
const TRANSPORT_CODES: &[&str] =
    &["not_found", "method_not_allowed", "unsupported_media_type", "overloaded", "timeout"];

/// The `code` label of an error code as a string: itself when it is one of the service's codes,
/// else `other`.
#[must_use]
pub fn code_label(code: &str) -> &'static str {
    if let Some(c) = ErrorCode::parse(code) {
        return c.as_str();
    }
    TRANSPORT_CODES.iter().find(|c| **c == code).copied().unwrap_or("other")
}

/// The error code of an HTTP answer, put in its extensions by `Problem::into_response`, so the
/// guard can label the answer without reading its body.
#[derive(Debug, Clone, Copy)]
pub struct ErrorTag(pub &'static str);

/// What a door knows of a request once it is answered.
pub struct Record<'a> {
    pub door: Door,
    /// The `op` label ([`http_route`], [`grpc_op`]).
    pub op: &'static str,
    pub method: &'a str,
    pub path: &'a str,
    /// The HTTP status, or the gRPC code's number.
    pub status: u16,
    /// `ok`, or the error code ([`code_label`]).
    pub code: &'static str,
    pub duration: Duration,
    pub bytes_in: Option<u64>,
    pub bytes_out: Option<u64>,
    pub request_id: &'a str,
    pub peer: Option<SocketAddr>,
    pub trace: Option<&'a TraceParent>,
}

/// Counts the request in the metrics and writes its access log line (INFO, target
/// `versor::access`; `RUST_LOG=versor::access=off` silences it).
pub fn finish(r: &Record<'_>) {
    init();
    let door = r.door.as_str();
    count_request(r.door, r.op, r.code);
    with_op_series(r.door, r.op, |series| {
        series.duration.record(u64::try_from(r.duration.as_nanos()).unwrap_or(u64::MAX));
        if let Some(n) = r.bytes_in {
            series.request_bytes.record(n);
        }
        if let Some(n) = r.bytes_out {
            series.response_bytes.record(n);
        }
    });
    match r.code {
        "overloaded" => counter!(names::SHED, "door" => door).increment(1),
        "timeout" => counter!(names::TIMED_OUT, "door" => door).increment(1),
        _ => {}
    }
    access_log(r);
    otlp::record(r);
}

static ACCESS_SINK: OnceLock<access::Sink> = OnceLock::new();

/// Sends access lines, formatted here ([`access`]), to `sink` instead of through `tracing`'s
/// formatter; `RUST_LOG` still decides whether they are written. For the binary, whose log
/// writer it is; once per process (a second call is ignored and answers false).
pub fn set_access_sink(sink: access::Sink) -> bool {
    ACCESS_SINK.set(sink).is_ok()
}

fn access_log(r: &Record<'_>) {
    if !tracing::enabled!(target: "versor::access", tracing::Level::INFO) {
        return;
    }
    if let Some(sink) = ACCESS_SINK.get() {
        thread_local! {
            static LINE: RefCell<String> = RefCell::new(String::with_capacity(512));
        }
        LINE.with(|line| {
            let mut line = line.borrow_mut();
            line.clear();
            access::format(&mut line, r, sink.json, std::time::SystemTime::now());
            (sink.write)(line.as_bytes());
        });
        return;
    }
    let mut trace_id = String::new();
    if let Some(t) = r.trace {
        let _ = write!(trace_id, "{}", t.trace_id_hex());
    }
    tracing::info!(
        target: "versor::access",
        door = r.door.as_str(),
        method = r.method,
        path = %Bounded(r.path),
        status = r.status,
        code = r.code,
        duration_ms = r.duration.as_secs_f64() * 1000.0,
        bytes_in = r.bytes_in,
        bytes_out = r.bytes_out,
        request_id = r.request_id,
        peer = r.peer.map(tracing::field::display),
        trace_id = (!trace_id.is_empty()).then_some(trace_id.as_str()),
        "request"
    );
}

/// At most 256 characters of client text in a log line.
struct Bounded<'a>(&'a str);

impl std::fmt::Display for Bounded<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const MAX: usize = 256;
        if self.0.len() <= MAX {
            return f.write_str(self.0);
        }
        let mut end = MAX;
        while !self.0.is_char_boundary(end) {
            end -= 1;
        }
        write!(f, "{}…", &self.0[..end])
    }
}

/// The longest client `x-request-id` that is kept.
pub const MAX_REQUEST_ID_LEN: usize = 128;

/// Whether a client's `x-request-id` is kept: 1 to [`MAX_REQUEST_ID_LEN`] characters, each an
/// ASCII letter, digit or one of `. _ : - / + =` (UUIDs, ULIDs, base64 and dotted ids pass; no
/// spaces, quotes or control characters that could forge log lines). Anything else is replaced.
#[must_use]
pub fn sane_request_id(id: &[u8]) -> bool {
    !id.is_empty()
        && id.len() <= MAX_REQUEST_ID_LEN
        && id.iter().all(|b| b.is_ascii_alphanumeric() || b".:_-/+=".contains(b))
}

/// A fresh request id: a UUID v7 (time-ordered, random in its low 74 bits), unique across
/// restarts and instances.
#[must_use]
pub fn new_request_id() -> axum::http::HeaderValue {
    let millis = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_millis()).unwrap_or(u64::MAX));
    let id = uuid::Builder::from_unix_timestamp_millis(millis, &id_random_bytes()).into_uuid();
    let mut buf = [0u8; uuid::fmt::Hyphenated::LENGTH];
    let text = id.hyphenated().encode_lower(&mut buf);
    axum::http::HeaderValue::from_str(text).expect("a UUID is a valid header value")
}

/// The random part of a request id, from a per-thread SplitMix64 seeded once from the OS:
/// `Uuid::now_v7` asks the kernel (getrandom) for every id, a syscall per request that showed
/// in the profile of the single-operation benchmark. Request ids need to be unique, not secret.
fn id_random_bytes() -> [u8; 10] {
    thread_local! {
        static STATE: std::cell::Cell<u64> = std::cell::Cell::new({
            let b = uuid::Uuid::new_v4().into_bytes();
            u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[8]])
        });
    }
    let next = || {
        STATE.with(|s| {
            let mut z = s.get().wrapping_add(0x9E37_79B9_7F4A_7C15);
            s.set(z);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        })
    };
    let (a, b) = (next().to_le_bytes(), next().to_le_bytes());
    [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], b[0], b[1]]
}

/// The client's `x-request-id` when it is sane, else a fresh one.
#[must_use]
pub fn request_id(given: Option<&axum::http::HeaderValue>) -> axum::http::HeaderValue {
    match given {
        Some(v) if sane_request_id(v.as_bytes()) => v.clone(),
        _ => new_request_id(),
    }
}

/// A W3C `traceparent` (version 00): the caller's trace and span, and its flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceParent {
    pub trace_id: [u8; 16],
    pub parent_id: [u8; 8],
    pub flags: u8,
}

impl TraceParent {
    /// Parses `00-<32 hex>-<16 hex>-<2 hex>`; `None` for anything else, an all-zero trace or
    /// parent id included (the specification says to ignore such a header). A later version
    /// may add fields after a `-`, which are ignored.
    #[must_use]
    pub fn parse(value: &[u8]) -> Option<TraceParent> {
        if value.len() < 55 || (value.len() > 55 && value[55] != b'-') {
            return None;
        }
        let version = hex_byte(&value[0..2])?;
        if version == 0xff || (version == 0 && value.len() != 55) {
            return None;
        }
        if value[2] != b'-' || value[35] != b'-' || value[52] != b'-' {
            return None;
        }
        let mut trace_id = [0u8; 16];
        for (i, b) in trace_id.iter_mut().enumerate() {
            *b = hex_byte(&value[3 + 2 * i..5 + 2 * i])?;
        }
        let mut parent_id = [0u8; 8];
        for (i, b) in parent_id.iter_mut().enumerate() {
            *b = hex_byte(&value[36 + 2 * i..38 + 2 * i])?;
        }
        let flags = hex_byte(&value[53..55])?;
        if trace_id == [0; 16] || parent_id == [0; 8] {
            return None;
        }
        Some(TraceParent { trace_id, parent_id, flags })
    }

    /// The trace id as 32 lowercase hex digits, as it appears in the header and the log.
    #[must_use]
    pub fn trace_id_hex(&self) -> String {
        hex(&self.trace_id)
    }
}

/// The caller's trace context from a request's headers, when its `traceparent` is valid.
#[must_use]
pub fn trace_parent(headers: &axum::http::HeaderMap) -> Option<TraceParent> {
    // A `HeaderName` made once: looking up by `&str` parses the name on every request.
    static TRACEPARENT: axum::http::HeaderName = axum::http::HeaderName::from_static("traceparent");
    headers.get(&TRACEPARENT).and_then(|v| TraceParent::parse(v.as_bytes()))
}

fn hex_byte(two: &[u8]) -> Option<u8> {
    // Lowercase only: the specification forbids uppercase hex in traceparent.
    let digit = |c: u8| match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    };
    Some(digit(two[0])? << 4 | digit(two[1])?)
}

fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_ids_are_kept_only_when_sane() {
        assert!(sane_request_id(b"0191f3a2-7c1e-7b4a-9f00-0123456789ab"));
        assert!(sane_request_id(b"01ARZ3NDEKTSV4RRFFQ69G5FAV"));
        assert!(sane_request_id(b"svc.a:42/x+y="));
        assert!(sane_request_id(&[b'a'; MAX_REQUEST_ID_LEN]));
        assert!(!sane_request_id(&[b'a'; MAX_REQUEST_ID_LEN + 1]));
        assert!(!sane_request_id(b""));
        assert!(!sane_request_id(b"two words"));
        assert!(!sane_request_id(b"a\"b"));
        assert!(!sane_request_id("é".as_bytes()));
        let given = axum::http::HeaderValue::from_static("abc");
        assert_eq!(request_id(Some(&given)), "abc");
        let long = axum::http::HeaderValue::from_str(&"x".repeat(8192)).unwrap();
        let replaced = request_id(Some(&long));
        assert_eq!(replaced.len(), 36);
        assert_ne!(new_request_id(), new_request_id());
    }

    #[test]
    fn traceparent_parses_as_the_specification_says() {
        let ok = b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01";
        let t = TraceParent::parse(ok).unwrap();
        assert_eq!(t.trace_id_hex(), "4bf92f3577b34da6a3ce929d0e0e4736");
        assert_eq!(t.parent_id, [0x00, 0xf0, 0x67, 0xaa, 0x0b, 0xa9, 0x02, 0xb7]);
        assert_eq!(t.flags, 1);
        for bad in [
            &b"00-00000000000000000000000000000000-00f067aa0ba902b7-01"[..],
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-0000000000000000-01",
            b"00-4BF92F3577B34DA6A3CE929D0E0E4736-00f067aa0ba902b7-01",
            b"ff-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01",
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-extra",
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7",
            b"",
        ] {
            assert!(TraceParent::parse(bad).is_none(), "{}", String::from_utf8_lossy(bad));
        }
        // A later version may carry more fields.
        let v1 = b"01-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-what-ever";
        assert!(TraceParent::parse(v1).is_some());
    }

    #[test]
    fn labels_come_from_fixed_sets() {
        assert_eq!(http_route("/v1/multiply"), ("multiply", Some("/v1/multiply")));
        assert_eq!(http_route("/v1/no_such_op"), ("other", None));
        assert_eq!(http_route("/random/path"), ("other", None));
        assert_eq!(http_route("/healthz"), ("healthz", Some("/healthz")));
        assert_eq!(grpc_op("/versor.v1.VersorService/Multiply"), "multiply");
        assert_eq!(grpc_op("/versor.v1.VersorService/Nope"), "other");
        assert_eq!(grpc_op("/grpc.health.v1.Health/Check"), "health");
        assert_eq!(code_label("invalid_quaternion"), "invalid_quaternion");
        assert_eq!(code_label("overloaded"), "overloaded");
        assert_eq!(code_label("made up"), "other");
    }
}
