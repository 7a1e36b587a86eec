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
mod ids;
pub mod otlp;
mod record;

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::LazyLock;
use std::sync::atomic::{AtomicI64, Ordering};

use metrics::{Counter, counter, gauge};
use metrics_exporter_prometheus::{PrometheusBuilder, PrometheusHandle};

use crate::error::ErrorCode;
use crate::ops::OPS;

pub use ids::{
    MAX_REQUEST_ID_LEN, TraceParent, new_request_id, request_id, sane_request_id, trace_parent,
};
pub use record::{Record, finish, set_access_sink};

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
        "/limits" => ("limits", Some("/limits")),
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
const TRANSPORT_CODES: &[&str] = &[
    "not_found",
    "method_not_allowed",
    "unsupported_media_type",
    "overloaded",
    "timeout",
    "uri_too_long",
    "too_many_headers",
];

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

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(code_label("too_many_headers"), "too_many_headers");
        assert_eq!(code_label("uri_too_long"), "uri_too_long");
        assert_eq!(code_label("made up"), "other");
    }
}
