//! Optional export of one OpenTelemetry span per request over OTLP/gRPC (`versor serve
//! --otlp-endpoint http://collector:4317`; off by default).
//!
//! A small exporter of its own rather than the OpenTelemetry SDK: versor makes exactly one
//! span per request, already knows everything in it when the request is answered
//! ([`super::Record`]), and has no other instrumentation to bridge. The span is queued
//! ([`QUEUE`] at most; when full, spans are dropped rather than slowing requests) and a task
//! sends them in batches of up to [`BATCH`], at least every [`FLUSH`], with the collector's
//! `TraceService/Export`.
//!
//! The span continues the caller's trace: its trace id and parent come from `traceparent`, and a
//! caller that marked its trace not sampled (flags without bit 0) gets no span. Without a
//! `traceparent` the span starts a trace of its own.

use std::sync::OnceLock;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use opentelemetry_proto::tonic::collector::trace::v1::ExportTraceServiceRequest;
use opentelemetry_proto::tonic::collector::trace::v1::trace_service_client::TraceServiceClient;
use opentelemetry_proto::tonic::common::v1::any_value::Value;
use opentelemetry_proto::tonic::common::v1::{AnyValue, InstrumentationScope, KeyValue};
use opentelemetry_proto::tonic::resource::v1::Resource;
use opentelemetry_proto::tonic::trace::v1::span::SpanKind;
use opentelemetry_proto::tonic::trace::v1::status::StatusCode;
use opentelemetry_proto::tonic::trace::v1::{ResourceSpans, ScopeSpans, Span, Status};
use tokio::sync::mpsc;

use super::{Door, Record};

/// Spans waiting to be sent; beyond this they are dropped.
pub const QUEUE: usize = 8192;
/// Most spans in one export call.
pub const BATCH: usize = 512;
/// Longest a span waits for its batch to fill.
pub const FLUSH: Duration = Duration::from_millis(200);

static EXPORT: OnceLock<mpsc::Sender<Span>> = OnceLock::new();

/// Starts exporting to `endpoint` (`http://host:4317`). Call once, inside the runtime; the
/// connection is made lazily and remade when lost.
///
/// # Errors
/// When the endpoint is not a URI or an exporter is already installed.
pub fn install(endpoint: &str) -> Result<(), String> {
    let channel = tonic::transport::Endpoint::from_shared(endpoint.to_owned())
        .map_err(|e| format!("--otlp-endpoint {endpoint:?}: {e}"))?
        .connect_timeout(Duration::from_secs(5))
        .timeout(Duration::from_secs(10))
        .connect_lazy();
    let (tx, rx) = mpsc::channel(QUEUE);
    EXPORT.set(tx).map_err(|_| "an OTLP exporter is already installed".to_owned())?;
    tokio::spawn(run(TraceServiceClient::new(channel), rx));
    tracing::info!(endpoint, "exporting request spans over OTLP");
    Ok(())
}

async fn run(
    mut client: TraceServiceClient<tonic::transport::Channel>,
    mut rx: mpsc::Receiver<Span>,
) {
    let mut batch = Vec::with_capacity(BATCH);
    while let Some(first) = rx.recv().await {
        batch.push(first);
        let deadline = tokio::time::sleep(FLUSH);
        tokio::pin!(deadline);
        while batch.len() < BATCH {
            tokio::select! {
                span = rx.recv() => match span {
                    Some(span) => batch.push(span),
                    None => break,
                },
                () = &mut deadline => break,
            }
        }
        let n = batch.len();
        let request = ExportTraceServiceRequest {
            resource_spans: vec![ResourceSpans {
                resource: Some(Resource {
                    attributes: vec![
                        text("service.name", "versor"),
                        text("service.version", env!("CARGO_PKG_VERSION")),
                    ],
                    ..Resource::default()
                }),
                scope_spans: vec![ScopeSpans {
                    scope: Some(InstrumentationScope {
                        name: "versor".to_owned(),
                        version: env!("CARGO_PKG_VERSION").to_owned(),
                        ..InstrumentationScope::default()
                    }),
                    spans: std::mem::take(&mut batch),
                    schema_url: String::new(),
                }],
                schema_url: String::new(),
            }],
        };
        if let Err(st) = client.export(request).await {
            tracing::warn!(target: "versor::otlp", spans = n, error = %st.message(), "OTLP export failed; spans dropped");
        }
    }
}

fn text(key: &str, value: &str) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: Some(AnyValue { value: Some(Value::StringValue(value.to_owned())) }),
        ..KeyValue::default()
    }
}

fn int(key: &str, value: i64) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: Some(AnyValue { value: Some(Value::IntValue(value)) }),
        ..KeyValue::default()
    }
}

fn nanos(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH).map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// The span of one answered request, queued when an exporter is installed.
pub(super) fn record(r: &Record<'_>) {
    let Some(tx) = EXPORT.get() else { return };
    let random = uuid::Uuid::new_v4().into_bytes();
    let (trace_id, parent) = match r.trace {
        Some(t) if t.flags & 1 == 0 => return,
        Some(t) => (t.trace_id.to_vec(), t.parent_id.to_vec()),
        None => (uuid::Uuid::new_v4().into_bytes().to_vec(), Vec::new()),
    };
    let end = SystemTime::now();
    let start = end.checked_sub(r.duration).unwrap_or(end);
    let (name, status_attr, failed) = match r.door {
        // The semantic conventions' names: `{method} {route}` and `{service}/{method}`.
        Door::Http => (
            if r.op == "other" { r.method.to_owned() } else { format!("{} {}", r.method, r.path) },
            int("http.response.status_code", i64::from(r.status)),
            r.status >= 500,
        ),
        Door::Grpc => (
            r.path.trim_start_matches('/').to_owned(),
            int("rpc.grpc.status_code", i64::from(r.status)),
            // The server's fault, as the conventions count it for gRPC servers.
            matches!(r.status, 2 | 4 | 12 | 13 | 14 | 15),
        ),
    };
    let mut attributes = vec![
        text("versor.door", r.door.as_str()),
        text("versor.op", r.op),
        text("versor.code", r.code),
        text("versor.request_id", r.request_id),
        status_attr,
    ];
    if r.door == Door::Grpc {
        attributes.push(text("rpc.system", "grpc"));
    }
    let span = Span {
        trace_id,
        span_id: random[..8].to_vec(),
        parent_span_id: parent,
        name,
        kind: SpanKind::Server as i32,
        start_time_unix_nano: nanos(start),
        end_time_unix_nano: nanos(end),
        attributes,
        status: Some(Status {
            code: if failed { StatusCode::Error } else { StatusCode::Unset } as i32,
            message: if failed { r.code.to_owned() } else { String::new() },
        }),
        ..Span::default()
    };
    // A full queue (the collector is down or slow) drops the span, never delays the answer.
    let _ = tx.try_send(span);
}
