//! `versor conformance`: runs the corpus against a running server — versor or any other
//! implementation of the API — and gives a verdict per operation and per vector.
//!
//! The judging is [`crate::corpus::check`], the same code the project's own contract tests use.
//! Every selected vector ends with exactly one outcome, in the report under its id: passed,
//! failed (an answer that breaks the vector's rule or carries the wrong error code), errored (no
//! usable answer: a transport failure, a timeout, a 5xx, a body that is not JSON, an error
//! without a problem+json `code`, a transport that panicked) or skipped (no form on this
//! transport). A run passes when nothing failed or errored; skipped vectors are counted and
//! named apart, never as passes.

use std::collections::{BTreeMap, HashMap};
use std::io::{IsTerminal, Write};
use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;
use serde_json::Value;
use tokio::sync::Semaphore;

use crate::corpus::{self, Case};

mod exec;

pub use exec::{
    EXEC_MAX_LINE_BYTES, EXEC_MAX_RESTARTS, ExecAdapter, builtin_adapter, exec_transport, reply_of,
    run_exec,
};

/// How one vector came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Passed,
    Failed,
    Errored,
    /// The vector cannot be sent over this transport (a JSON-level malformation has no
    /// protobuf form); counted apart, never as a pass.
    Skipped,
}

impl Outcome {
    /// The position of the outcome's count in [`Report::by_op`]'s arrays.
    const fn index(self) -> usize {
        match self {
            Outcome::Passed => 0,
            Outcome::Failed => 1,
            Outcome::Errored => 2,
            Outcome::Skipped => 3,
        }
    }
}

/// The verdict on one vector.
#[derive(Debug, Clone, Serialize)]
pub struct VectorResult {
    pub id: String,
    pub op: String,
    pub outcome: Outcome,
    /// The vector's rule, or `error` for invalid vectors.
    pub rule: String,
    /// What the vector expects (a body or an error code).
    pub expected: Value,
    /// What came back (a body, an error code, or the transport error).
    pub received: Value,
    /// Why it failed or errored.
    pub reason: String,
    /// A valid vector's answer (passed or failed): its error in units of ε = 2⁻⁵², normwise
    /// relative over the numbers its rule compares ([`corpus::error_eps`]); `None` (null) for
    /// an invalid vector, an error code, no answer, or nothing numeric to measure.
    pub error_eps: Option<f64>,
    /// How many times the request was sent again because the server or a proxy refused it
    /// before taking it up (GOAWAY, `REFUSED_STREAM`, a connection closed before the request
    /// was answered at all); left out of the JSON when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub retries: u32,
}

#[allow(clippy::trivially_copy_pass_by_ref)] // serde's skip_serializing_if passes a reference
fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// The errors in ε ([`VectorResult::error_eps`]) of a set of vectors: how many were measured,
/// the largest and the median (of an even count, the mean of the two middle ones), over the
/// passed and failed vectors alike; and the largest over the passed ones only (a failed answer,
/// say in another convention, is off by ~1e16 ε, which hides how exact the passing ones are).
/// `None` where there is no such vector.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ErrorStats {
    pub measured: usize,
    pub max: Option<f64>,
    pub median: Option<f64>,
    pub max_passed: Option<f64>,
}

impl ErrorStats {
    /// The statistics of the measured errors among `results`.
    pub fn of<'a>(results: impl IntoIterator<Item = &'a VectorResult>) -> ErrorStats {
        let mut e = Vec::new();
        let mut max_passed: Option<f64> = None;
        for (r, x) in results.into_iter().filter_map(|r| Some((r, r.error_eps?))) {
            e.push(x);
            if r.outcome == Outcome::Passed {
                max_passed = Some(max_passed.map_or(x, |m| m.max(x)));
            }
        }
        e.sort_by(f64::total_cmp);
        let n = e.len();
        let median = match n {
            0 => None,
            _ if n % 2 == 1 => Some(e[n / 2]),
            _ => Some(e[n / 2 - 1] / 2.0 + e[n / 2] / 2.0),
        };
        ErrorStats { measured: n, max: e.last().copied(), median, max_passed }
    }
}

/// A transport's answer to one request.
#[derive(Debug, Clone)]
pub enum Reply {
    /// A response body or an error code, to be judged.
    Answer(corpus::Answer),
    /// No usable answer: why.
    Errored(String),
    /// The vector cannot be expressed on this transport: why.
    Skipped(String),
    /// `reply`, after the request was sent `retries` more times (the transport's retry of a
    /// refused request).
    Retried { retries: u32, reply: Box<Reply> },
}

impl Reply {
    /// `reply`, noting `retries` if there were any.
    #[must_use]
    pub fn after(retries: u32, reply: Reply) -> Reply {
        if retries == 0 { reply } else { Reply::Retried { retries, reply: Box::new(reply) } }
    }
}

/// A transport: sends one case, returns its reply.
pub type BoxReply = std::pin::Pin<Box<dyn std::future::Future<Output = Reply> + Send>>;

/// The result of a whole run: one [`VectorResult`] per selected vector, in corpus order.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    pub target: String,
    /// What an `--exec` adapter said of itself (its answer to the `about` request), if anything.
    pub about: Option<Value>,
    pub results: Vec<VectorResult>,
}

/// How many vectors had each outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Summary {
    pub total: usize,
    pub passed: usize,
    pub failed: usize,
    pub errored: usize,
    pub skipped: usize,
    /// Requests sent again over all vectors ([`VectorResult::retries`]).
    pub retries: u64,
}

impl Summary {
    /// Nothing failed and nothing errored. Skipped vectors neither pass nor fail the run; they
    /// are reported beside it.
    #[must_use]
    pub fn passed(&self) -> bool {
        self.failed + self.errored == 0
    }
}

impl Report {
    /// See [`Summary::passed`].
    #[must_use]
    pub fn passed(&self) -> bool {
        self.summary().passed()
    }

    #[must_use]
    pub fn summary(&self) -> Summary {
        let mut counts = [0; 4];
        for r in &self.results {
            counts[r.outcome.index()] += 1;
        }
        let [passed, failed, errored, skipped] = counts;
        let retries = self.results.iter().map(|r| u64::from(r.retries)).sum();
        Summary { total: self.results.len(), passed, failed, errored, skipped, retries }
    }

    /// Per operation: (passed, failed, errored, skipped).
    #[must_use]
    pub fn by_op(&self) -> BTreeMap<&str, [usize; 4]> {
        let mut m: BTreeMap<&str, [usize; 4]> = BTreeMap::new();
        for r in &self.results {
            let e = m.entry(r.op.as_str()).or_default();
            e[r.outcome.index()] += 1;
        }
        m
    }

    /// [`ErrorStats`] over every vector of the report.
    #[must_use]
    pub fn error_stats(&self) -> ErrorStats {
        ErrorStats::of(&self.results)
    }

    /// [`ErrorStats`] per operation.
    #[must_use]
    pub fn error_stats_by_op(&self) -> BTreeMap<&str, ErrorStats> {
        let mut by: BTreeMap<&str, Vec<&VectorResult>> = BTreeMap::new();
        for r in &self.results {
            by.entry(r.op.as_str()).or_default().push(r);
        }
        by.into_iter().map(|(op, rs)| (op, ErrorStats::of(rs))).collect()
    }

    /// How many vectors were skipped for each reason, the most frequent reason first.
    #[must_use]
    pub fn skipped_by_reason(&self) -> Vec<(&str, usize)> {
        let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
        for r in self.results.iter().filter(|r| r.outcome == Outcome::Skipped) {
            *counts.entry(r.reason.as_str()).or_default() += 1;
        }
        let mut counts: Vec<(&str, usize)> = counts.into_iter().collect();
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(b.0)));
        counts
    }

    /// The ids of every vector that did not pass.
    #[must_use]
    pub fn not_passed(&self) -> Vec<&str> {
        self.results
            .iter()
            .filter(|r| matches!(r.outcome, Outcome::Failed | Outcome::Errored))
            .map(|r| r.id.as_str())
            .collect()
    }
}

/// Settings of a run.
#[derive(Debug, Clone)]
pub struct Options {
    /// Time allowed for one request; a server that hangs is errored, not waited for.
    pub timeout: Duration,
    /// Requests in flight at once.
    pub concurrency: usize,
    /// Only these operations (all when empty); [`run`] leaves the others out of the report.
    pub ops: Vec<String>,
    /// Draw a progress bar on standard error (only when it is a terminal).
    pub progress: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options { timeout: Duration::from_secs(10), concurrency: 8, ops: vec![], progress: false }
    }
}

impl Options {
    /// Whether `case` is one of the operations this run is limited to.
    #[must_use]
    pub fn selects(&self, case: &Case) -> bool {
        self.ops.is_empty() || self.ops.contains(&case.op)
    }
}

/// The cases [`run`] sends with these options.
#[must_use]
pub fn select(cases: Vec<Case>, opts: &Options) -> Vec<Case> {
    cases.into_iter().filter(|c| opts.selects(c)).collect()
}

fn judge(case: &Case, reply: Reply) -> VectorResult {
    let t = &case.test;
    let (rule, expected) = if t.result == "valid" {
        (t.rule.clone().unwrap_or_else(|| "abs".into()), t.expected.clone().unwrap_or(Value::Null))
    } else {
        ("error".to_string(), Value::String(t.error.clone().unwrap_or_default()))
    };
    let base = |outcome, received, reason| VectorResult {
        id: t.id.clone(),
        op: case.op.clone(),
        outcome,
        rule: rule.clone(),
        expected: expected.clone(),
        received,
        reason,
        error_eps: None,
        retries: 0,
    };
    match reply {
        Reply::Retried { retries, reply } => {
            let mut r = judge(case, *reply);
            r.retries += retries;
            r
        }
        Reply::Errored(why) => base(Outcome::Errored, Value::Null, why),
        Reply::Skipped(why) => base(Outcome::Skipped, Value::Null, why),
        Reply::Answer(answer) => {
            let received = match &answer {
                Ok(body) => body.clone(),
                Err(code) => Value::String(format!("error {code}")),
            };
            let mut r = match corpus::check(case, &answer) {
                Ok(()) => base(Outcome::Passed, received, String::new()),
                Err(why) => base(Outcome::Failed, received, why),
            };
            r.error_eps = answer.as_ref().ok().and_then(|body| corpus::error_eps(case, body));
            r
        }
    }
}

/// Runs every case that `opts` selects through `call` (a transport), `concurrency` at a time.
/// Each one ends in the report with its outcome: a transport (or rule) that panics on a vector
/// makes that vector errored, and the run goes on.
pub async fn run<F, Fut>(target: &str, cases: Vec<Case>, opts: &Options, call: F) -> Report
where
    F: Fn(Case) -> Fut + Send + Sync + 'static,
    Fut: std::future::Future<Output = Reply> + Send + 'static,
{
    let cases = select(cases, opts);
    let total = cases.len();
    let permits = Arc::new(Semaphore::new(opts.concurrency.max(1)));
    let call = Arc::new(call);
    let mut set = tokio::task::JoinSet::new();
    // A panicked task returns no value, only its id: this says whose vector it was.
    let mut index_of = HashMap::with_capacity(total);
    for (i, case) in cases.iter().enumerate() {
        let permits = permits.clone();
        let call = call.clone();
        let timeout = opts.timeout;
        let case = case.clone();
        // Taking the permit here, not in the task, sends the vectors in corpus order: with one
        // permit (an adapter) an op's vectors then go one after another, not interleaved.
        let permit = permits.acquire_owned().await;
        let task = set.spawn(async move {
            let _permit = permit;
            let reply = match tokio::time::timeout(timeout, call(case.clone())).await {
                Ok(r) => r,
                Err(_) => Reply::Errored(format!("no answer within {timeout:?}")),
            };
            judge(&case, reply)
        });
        index_of.insert(task.id(), i);
    }
    let mut results: Vec<Option<VectorResult>> = vec![None; total];
    let tty = opts.progress && std::io::stderr().is_terminal();
    let mut done = 0;
    while let Some(joined) = set.join_next_with_id().await {
        let (i, result) = match joined {
            Ok((id, r)) => (index_of[&id], r),
            Err(e) => {
                let i = index_of[&e.id()];
                (i, judge(&cases[i], Reply::Errored(task_failure(e))))
            }
        };
        results[i] = Some(result);
        done += 1;
        if tty && (done % 16 == 0 || done == total) {
            let width = 40;
            let filled = done * width / total.max(1);
            eprint!("\r[{}{}] {done}/{total}", "#".repeat(filled), " ".repeat(width - filled));
            let _ = std::io::stderr().flush();
        }
    }
    if tty {
        eprintln!();
    }
    // Every task was joined once, so every slot is filled; were one not, the vector would still
    // be reported (errored), not dropped.
    let results = results
        .into_iter()
        .zip(&cases)
        .map(|(r, case)| {
            r.unwrap_or_else(|| judge(case, Reply::Errored("the run lost this vector".into())))
        })
        .collect();
    Report { target: target.to_string(), about: None, results }
}

fn task_failure(e: tokio::task::JoinError) -> String {
    if !e.is_panic() {
        return format!("the request task ended early: {e}");
    }
    let payload = e.into_panic();
    let why = payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_owned());
    format!("the transport panicked: {why}")
}

/// The HTTP transport: `POST {base}/v1/{op}` with the vector's input as the body.
///
/// A request that got no byte of an answer because its connection closed under it is sent
/// again on a new connection, up to [`crate::grpc::client::MAX_ATTEMPTS`] times in all: a
/// keep-alive connection the server (or a proxy) closed just as the request went out, which
/// HTTP/1.1 cannot tell apart from a request the server read and then dropped. Every versor
/// operation is a pure function of its body, so sending it twice is harmless (RFC 9112 §9.3.1
/// allows the retry for idempotent requests, which these are in effect). An answer cut short
/// after its status line, a timeout or a 5xx is reported as it came.
pub fn http_transport(base: &str) -> impl Fn(Case) -> BoxReply + Send + Sync + 'static {
    let base = base.trim_end_matches('/').to_string();
    let client = reqwest::Client::new();
    move |case: Case| {
        let url = format!("{base}/v1/{}", case.op);
        let client = client.clone();
        Box::pin(async move {
            let mut retries = 0;
            let resp = loop {
                match client.post(&url).json(&case.test.input).send().await {
                    Ok(r) => break r,
                    Err(e)
                        if retries + 1 < crate::grpc::client::MAX_ATTEMPTS
                            && closed_before_answer(&e) =>
                    {
                        retries += 1;
                    }
                    Err(e) => return Reply::after(retries, Reply::Errored(e.to_string())),
                }
            };
            Reply::after(retries, http_reply(resp).await)
        })
    }
}

/// Whether a request failed because its connection closed (or could not be made) before any
/// byte of an answer: hyper's "canceled" (never written) and "incomplete message" (closed before
/// the response head), or a reset or broken pipe while the request was being written.
fn closed_before_answer(e: &reqwest::Error) -> bool {
    use std::error::Error as _;
    if e.is_connect() {
        return true;
    }
    let mut cause = e.source();
    while let Some(c) = cause {
        if let Some(h) = c.downcast_ref::<hyper::Error>()
            && (h.is_canceled() || h.is_incomplete_message())
        {
            return true;
        }
        if let Some(io) = c.downcast_ref::<std::io::Error>()
            && matches!(
                io.kind(),
                std::io::ErrorKind::ConnectionReset | std::io::ErrorKind::BrokenPipe
            )
        {
            return true;
        }
        cause = c.source();
    }
    false
}

async fn http_reply(resp: reqwest::Response) -> Reply {
    let status = resp.status();
    let text = match resp.text().await {
        Ok(t) => t,
        Err(e) => return Reply::Errored(e.to_string()),
    };
    let Ok(body) = serde_json::from_str::<Value>(&text) else {
        return Reply::Errored(format!("HTTP {status}: not JSON: {}", truncate(&text)));
    };
    if status.is_success() {
        Reply::Answer(Ok(body))
    } else if status.is_client_error() {
        match body.get("code").and_then(Value::as_str) {
            Some(code) => Reply::Answer(Err(code.to_string())),
            None => Reply::Errored(format!(
                "HTTP {status} without a problem+json code: {}",
                truncate(&text)
            )),
        }
    } else {
        Reply::Errored(format!("HTTP {status}: {}", truncate(&text)))
    }
}

/// The gRPC transport: each vector's input, read as the core reads JSON, sent as the op's RPC
/// to `addr` (`host:port` or a URL). Inputs that have no protobuf form are skipped, by name.
pub async fn grpc_transport(
    addr: &str,
) -> Result<impl Fn(Case) -> BoxReply + Send + Sync + 'static, String> {
    use crate::grpc::client::{GrpcAnswer, call_counted, connect};
    let url = if addr.contains("://") { addr.to_string() } else { format!("http://{addr}") };
    let client = connect(url.clone()).await.map_err(|e| format!("{url}: {e}"))?;
    Ok(move |case: Case| -> BoxReply {
        let mut client = client.clone();
        Box::pin(async move {
            let (answer, retries) = call_counted(&mut client, &case.op, &case.test.input).await;
            Reply::after(
                retries,
                match answer {
                    GrpcAnswer::Answer(a) => Reply::Answer(a),
                    GrpcAnswer::Broken(why) => Reply::Errored(why),
                    GrpcAnswer::JsonOnly(code) => Reply::Skipped(format!(
                        "no protobuf form: the JSON reader refuses it ({code})"
                    )),
                },
            )
        })
    })
}

fn truncate(s: &str) -> String {
    if s.len() <= 200 {
        s.to_string()
    } else {
        let mut end = 200;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}…", &s[..end])
    }
}

/// Human-readable report: a heading, a line per operation, every vector that failed or errored
/// (always in full), the skipped vectors counted by reason (listed by id only when `verbose`),
/// and the four counts as the last line.
#[must_use]
pub fn format_text(report: &Report, verbose: bool) -> String {
    let heading = format!("versor conformance against {}", report.target);
    let mut out = format!("{heading}\n{}\n", "=".repeat(heading.chars().count()));
    if let Some(about) = &report.about {
        out += &format!("{}\n", about_line(about));
    }
    out += "\n";
    out += &format!(
        "{:<22} {:>7} {:>7} {:>8} {:>8}\n",
        "operation", "passed", "failed", "errored", "skipped"
    );
    for (op, [p, f, e, s]) in report.by_op() {
        out += &format!("{op:<22} {p:>7} {f:>7} {e:>8} {s:>8}\n");
    }
    let Summary { passed: p, failed: f, errored: e, skipped: s, .. } = report.summary();
    out += &format!("{:<22} {p:>7} {f:>7} {e:>8} {s:>8}\n", "total");
    for r in
        report.results.iter().filter(|r| matches!(r.outcome, Outcome::Failed | Outcome::Errored))
    {
        out += &format!(
            "\n{:?} {} (rule {}): {}\n  expected: {}\n  received: {}\n",
            r.outcome, r.id, r.rule, r.reason, r.expected, r.received
        );
    }
    if s > 0 {
        let hint = if verbose { "" } else { " (--verbose lists each)" };
        out += &format!("\n{s} skipped, by reason{hint}:\n");
        for (reason, n) in report.skipped_by_reason() {
            out += &format!("{n:>7}  {reason}\n");
        }
        if verbose {
            out += "\n";
            for r in report.results.iter().filter(|r| r.outcome == Outcome::Skipped) {
                out += &format!("Skipped {}: {}\n", r.id, r.reason);
            }
        }
    }
    out += &format!("\n{}\n", summary_line(report));
    out
}

/// `N vectors: P passed, F failed, E errored, S skipped`: the last line of [`format_text`],
/// with `; R retries` when a request had to be sent again.
#[must_use]
pub fn summary_line(report: &Report) -> String {
    let Summary { total, passed, failed, errored, skipped, retries } = report.summary();
    let retried = if retries > 0 { format!("; {retries} retries") } else { String::new() };
    format!(
        "{total} vectors: {passed} passed, {failed} failed, {errored} errored, {skipped} \
         skipped{retried}"
    )
}

/// The reports of one run (one per door: `--http`, `--grpc`, `--exec`), each by
/// [`format_text`] under its own heading, two blank lines between them; with more than one, a
/// summary line per report at the end, so the doors' verdicts can be read side by side.
#[must_use]
pub fn format_text_reports(reports: &[Report], verbose: bool) -> String {
    let mut out = reports.iter().map(|r| format_text(r, verbose)).collect::<Vec<_>>().join("\n\n");
    if reports.len() > 1 {
        let width = reports.iter().map(|r| r.target.chars().count()).max().unwrap_or(0);
        out += "\n\nSummary:\n";
        for r in reports {
            out += &format!("  {:<width$}  {}\n", r.target, summary_line(r));
        }
    }
    out
}

/// The report as JSON: the target, the [`Summary`], the [`ErrorStats`] (of the whole run and
/// per operation), and every vector's result.
#[must_use]
pub fn format_json(report: &Report) -> String {
    #[derive(Serialize)]
    struct Json<'a> {
        target: &'a str,
        #[serde(skip_serializing_if = "Option::is_none")]
        about: Option<&'a Value>,
        summary: Summary,
        error_eps: ErrorStats,
        by_op: BTreeMap<&'a str, OpCounts>,
        results: &'a [VectorResult],
    }
    #[derive(Serialize)]
    struct OpCounts {
        passed: usize,
        failed: usize,
        errored: usize,
        skipped: usize,
        error_eps: ErrorStats,
    }
    let errors = report.error_stats_by_op();
    let by_op = report
        .by_op()
        .into_iter()
        .map(|(op, [passed, failed, errored, skipped])| {
            let error_eps = errors.get(op).copied().unwrap_or_default();
            (op, OpCounts { passed, failed, errored, skipped, error_eps })
        })
        .collect();
    let json = Json {
        target: &report.target,
        about: report.about.as_ref(),
        summary: report.summary(),
        error_eps: report.error_stats(),
        by_op,
        results: &report.results,
    };
    serde_json::to_string_pretty(&json).unwrap_or_default() + "\n"
}

/// JUnit XML, one test case per vector, one suite per operation.
#[must_use]
pub fn format_junit(report: &Report) -> String {
    fn esc(s: &str) -> String {
        s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
    }
    let Summary { total, failed, errored, skipped, .. } = report.summary();
    let mut out = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"versor-conformance\" \
         tests=\"{total}\" failures=\"{failed}\" errors=\"{errored}\" skipped=\"{skipped}\">\n",
    );
    for (op, [p, f, e, s]) in report.by_op() {
        out += &format!(
            "  <testsuite name=\"{op}\" tests=\"{}\" failures=\"{f}\" errors=\"{e}\" skipped=\"{s}\">\n",
            p + f + e + s
        );
        for r in report.results.iter().filter(|r| r.op == op) {
            out += &format!("    <testcase classname=\"{op}\" name=\"{}\"", esc(&r.id));
            match r.outcome {
                Outcome::Passed => out += "/>\n",
                Outcome::Skipped => {
                    out += &format!(
                        ">\n      <skipped message=\"{}\"/>\n    </testcase>\n",
                        esc(&r.reason)
                    );
                }
                Outcome::Failed | Outcome::Errored => {
                    let tag = if r.outcome == Outcome::Failed { "failure" } else { "error" };
                    out += &format!(
                        ">\n      <{tag} message=\"{}\">expected: {}\nreceived: {}</{tag}>\n    </testcase>\n",
                        esc(&r.reason),
                        esc(&r.expected.to_string()),
                        esc(&r.received.to_string())
                    );
                }
            }
        }
        out += "  </testsuite>\n";
    }
    out += "</testsuites>\n";
    out
}

/// The `about` answer as one line of the report: `library 1.2 (python, adapter 0.1)`.
#[must_use]
pub fn about_line(about: &Value) -> String {
    let field = |k: &str| about.get(k).and_then(Value::as_str).unwrap_or("?").to_string();
    if about.get("unsupported").and_then(Value::as_bool) == Some(true) {
        return "adapter: (it does not say what it tests)".to_string();
    }
    format!(
        "library: {} {} ({}, adapter {})",
        field("library"),
        field("version"),
        field("language"),
        field("adapter")
    )
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::*;

    fn case(id: &str, result: &str) -> Case {
        let test = serde_json::from_value(json!({
            "id": id, "input": {}, "result": result, "expected": {"angle": 2.0},
            "rule": "abs", "tol": 1e-15, "error": "invalid_quaternion",
        }))
        .unwrap();
        Case { op: "magnitude".into(), test }
    }

    #[test]
    fn passed_and_failed_valid_vectors_carry_their_error_and_the_rest_none() {
        let valid = case("v", "valid");
        let passed = judge(&valid, Reply::Answer(Ok(json!({"angle": 2.0 + 4.0 * f64::EPSILON}))));
        assert_eq!((passed.outcome, passed.error_eps), (Outcome::Passed, Some(2.0)));
        let failed = judge(&valid, Reply::Answer(Ok(json!({"angle": 2.5}))));
        assert_eq!(failed.outcome, Outcome::Failed);
        assert_eq!(failed.error_eps, Some(0.25 / f64::EPSILON));
        let coded = judge(&valid, Reply::Answer(Err("invalid_quaternion".into())));
        assert_eq!((coded.outcome, coded.error_eps), (Outcome::Failed, None));
        let errored = judge(&valid, Reply::Errored("timeout".into()));
        assert_eq!(errored.error_eps, None);
        let invalid = judge(&case("i", "invalid"), Reply::Answer(Err("invalid_quaternion".into())));
        assert_eq!((invalid.outcome, invalid.error_eps), (Outcome::Passed, None));

        let report = Report {
            target: "t".into(),
            about: None,
            results: vec![passed, failed, coded, errored, invalid],
        };
        let all = report.error_stats();
        assert_eq!(all.measured, 2);
        assert_eq!(all.max, Some(0.25 / f64::EPSILON));
        assert_eq!(all.median, Some(1.0 + 0.125 / f64::EPSILON));
        assert_eq!(all.max_passed, Some(2.0));
        let json: Value = serde_json::from_str(&format_json(&report)).unwrap();
        assert_eq!(json["error_eps"]["measured"], 2);
        assert_eq!(json["by_op"]["magnitude"]["error_eps"]["max"], 0.25 / f64::EPSILON);
        assert_eq!(json["results"][0]["error_eps"], 2.0);
        assert_eq!(json["results"][2]["error_eps"], Value::Null);
    }

    #[test]
    fn the_median_of_an_odd_count_is_the_middle_one() {
        let r = |e: Option<f64>, outcome| {
            let mut r = judge(&case("v", "valid"), Reply::Errored(String::new()));
            (r.error_eps, r.outcome) = (e, outcome);
            r
        };
        let rs = [
            r(Some(9.0), Outcome::Failed),
            r(None, Outcome::Failed),
            r(Some(0.5), Outcome::Passed),
            r(Some(1.0), Outcome::Passed),
        ];
        let want =
            ErrorStats { measured: 3, max: Some(9.0), median: Some(1.0), max_passed: Some(1.0) };
        assert_eq!(ErrorStats::of(&rs), want);
        assert_eq!(ErrorStats::of(&rs[1..2]), ErrorStats::default());
    }
}
