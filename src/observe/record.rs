//! What a door reports of each finished request: the [`Record`], and [`finish`], which counts
//! it in the metrics and writes its access log line (through the binary's [`access::Sink`], or
//! `tracing`).

use std::cell::RefCell;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::sync::OnceLock;
use std::time::Duration;

use metrics::counter;

use super::{Door, TraceParent, access, count_request, init, names, otlp, with_op_series};

/// What a door knows of a request once it is answered.
pub struct Record<'a> {
    pub door: Door,
    /// The `op` label ([`http_route`](super::http_route), [`grpc_op`](super::grpc_op)).
    pub op: &'static str,
    pub method: &'a str,
    pub path: &'a str,
    /// The HTTP status, or the gRPC code's number.
    pub status: u16,
    /// `ok`, or the error code ([`code_label`](super::code_label)).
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
pub(super) struct Bounded<'a>(pub(super) &'a str);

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
