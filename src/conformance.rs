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
        Summary { total: self.results.len(), passed, failed, errored, skipped }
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
    };
    match reply {
        Reply::Errored(why) => base(Outcome::Errored, Value::Null, why),
        Reply::Skipped(why) => base(Outcome::Skipped, Value::Null, why),
        Reply::Answer(answer) => {
            let received = match &answer {
                Ok(body) => body.clone(),
                Err(code) => Value::String(format!("error {code}")),
            };
            match corpus::check(case, &answer) {
                Ok(()) => base(Outcome::Passed, received, String::new()),
                Err(why) => base(Outcome::Failed, received, why),
            }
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
pub fn http_transport(base: &str) -> impl Fn(Case) -> BoxReply + Send + Sync + 'static {
    let base = base.trim_end_matches('/').to_string();
    let client = reqwest::Client::new();
    move |case: Case| {
        let url = format!("{base}/v1/{}", case.op);
        let client = client.clone();
        Box::pin(async move {
            let resp = match client.post(&url).json(&case.test.input).send().await {
                Ok(r) => r,
                Err(e) => return Reply::Errored(e.to_string()),
            };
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
        })
    }
}

/// The gRPC transport: each vector's input, read as the core reads JSON, sent as the op's RPC
/// to `addr` (`host:port` or a URL). Inputs that have no protobuf form are skipped, by name.
pub async fn grpc_transport(
    addr: &str,
) -> Result<impl Fn(Case) -> BoxReply + Send + Sync + 'static, String> {
    use crate::grpc::client::{GrpcAnswer, call, connect};
    let url = if addr.contains("://") { addr.to_string() } else { format!("http://{addr}") };
    let client = connect(url.clone()).await.map_err(|e| format!("{url}: {e}"))?;
    Ok(move |case: Case| -> BoxReply {
        let mut client = client.clone();
        Box::pin(async move {
            match call(&mut client, &case.op, &case.test.input).await {
                GrpcAnswer::Answer(a) => Reply::Answer(a),
                GrpcAnswer::Broken(why) => Reply::Errored(why),
                GrpcAnswer::JsonOnly(code) => {
                    Reply::Skipped(format!("no protobuf form: the JSON reader refuses it ({code})"))
                }
            }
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

/// Human-readable summary: a line per operation, then every vector that did not pass.
#[must_use]
pub fn format_text(report: &Report) -> String {
    let mut out = format!("versor conformance against {}\n", report.target);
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
    let Summary { total, passed: p, failed: f, errored: e, skipped: s } = report.summary();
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
        out += "\n";
        for r in report.results.iter().filter(|r| r.outcome == Outcome::Skipped) {
            out += &format!("Skipped {}: {}\n", r.id, r.reason);
        }
    }
    out += &format!("\n{total} vectors: {p} passed, {f} failed, {e} errored, {s} skipped\n");
    out
}

/// The report as JSON: the target, the [`Summary`], and every vector's result.
#[must_use]
pub fn format_json(report: &Report) -> String {
    #[derive(Serialize)]
    struct Json<'a> {
        target: &'a str,
        #[serde(skip_serializing_if = "Option::is_none")]
        about: Option<&'a Value>,
        summary: Summary,
        by_op: BTreeMap<&'a str, OpCounts>,
        results: &'a [VectorResult],
    }
    #[derive(Serialize)]
    struct OpCounts {
        passed: usize,
        failed: usize,
        errored: usize,
        skipped: usize,
    }
    let by_op = report
        .by_op()
        .into_iter()
        .map(|(op, [passed, failed, errored, skipped])| {
            (op, OpCounts { passed, failed, errored, skipped })
        })
        .collect();
    let json = Json {
        target: &report.target,
        about: report.about.as_ref(),
        summary: report.summary(),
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

/// How many restarts in a row, with no good answer in between, the runner grants an adapter
/// within one op: the vector after the last of them failing too, the op's remaining vectors
/// are errored without being sent.
pub const EXEC_MAX_RESTARTS: usize = 3;

/// The longest answer line read from an adapter; a longer one is errored, not buffered.
pub const EXEC_MAX_LINE_BYTES: u64 = 16 << 20;

/// An in-process library behind the adapter protocol (docs/conformance.md, section 3): a child
/// process that reads one JSON request per line on stdin and writes one JSON answer per line on
/// stdout. One request at a time; a hung, crashed or garbled adapter is killed and started again
/// for the next vector.
pub struct ExecAdapter {
    argv: Vec<String>,
    timeout: Duration,
    state: tokio::sync::Mutex<ExecState>,
}

#[derive(Default)]
struct ExecState {
    running: Option<Running>,
    /// Per op, so that an op's tries are its own whatever order the vectors come in.
    failures_in_a_row: HashMap<String, usize>,
    /// The ops whose remaining vectors are errored without being sent.
    abandoned: std::collections::BTreeSet<String>,
    about: Option<Value>,
}

struct Running {
    child: tokio::process::Child,
    stdin: tokio::process::ChildStdin,
    stdout: tokio::io::BufReader<tokio::process::ChildStdout>,
    /// A request was written and its answer not yet read: the stream is out of step (the future
    /// was dropped mid-exchange), so the process must not be reused.
    in_flight: bool,
}

impl ExecAdapter {
    /// Splits `command` like a POSIX shell splits words (no shell runs it). Nothing starts yet.
    pub fn new(command: &str, timeout: Duration) -> Result<Arc<ExecAdapter>, String> {
        let argv = shlex::split(command)
            .filter(|a| !a.is_empty())
            .ok_or_else(|| format!("cannot split the command line {command:?}"))?;
        Ok(Arc::new(ExecAdapter {
            argv,
            timeout,
            state: tokio::sync::Mutex::new(ExecState::default()),
        }))
    }

    /// Starts the adapter and asks `about`. The answer (or why there is none) is kept for the
    /// report; an adapter that cannot even start is an error of the whole run.
    pub async fn start(&self) -> Result<Value, String> {
        let mut st = self.state.lock().await;
        self.ensure_running(&mut st).await?;
        Ok(st.about.clone().unwrap_or(Value::Null))
    }

    /// The adapter's `about` answer, once it has been started.
    pub async fn about(&self) -> Option<Value> {
        self.state.lock().await.about.clone()
    }

    /// Closes the adapter's stdin (its signal to exit), gives it a moment, then kills it.
    pub async fn shutdown(&self) {
        let mut st = self.state.lock().await;
        if let Some(mut run) = st.running.take() {
            drop(run.stdin);
            if tokio::time::timeout(Duration::from_secs(1), run.child.wait()).await.is_err() {
                let _ = run.child.kill().await;
            }
        }
    }

    async fn spawn(&self) -> Result<Running, String> {
        let mut cmd = tokio::process::Command::new(&self.argv[0]);
        cmd.args(&self.argv[1..])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::inherit())
            .kill_on_drop(true);
        let mut child = cmd.spawn().map_err(|e| format!("cannot start {:?}: {e}", self.argv[0]))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err("the adapter's pipes were not set up".into());
        };
        Ok(Running { child, stdin, stdout: tokio::io::BufReader::new(stdout), in_flight: false })
    }

    /// A live, in-step process, started (and asked `about`) if there is none.
    async fn ensure_running(&self, st: &mut ExecState) -> Result<(), String> {
        if st.running.as_ref().is_some_and(|r| r.in_flight) {
            kill(st.running.take()).await;
        }
        if st.running.is_some() {
            return Ok(());
        }
        let mut run = self.spawn().await?;
        let about = serde_json::json!({"id": "about", "op": "about", "input": {}});
        match exchange(&mut run, &about, self.timeout).await {
            Ok(v) => {
                st.about.get_or_insert(v);
                st.running = Some(run);
                Ok(())
            }
            Err(why) => {
                kill(Some(run)).await;
                Err(format!("no answer to `about` after start: {why}"))
            }
        }
    }

    /// Sends one vector and reads its answer, restarting the adapter first if it is down.
    pub async fn call(&self, case: &Case) -> Reply {
        let mut st = self.state.lock().await;
        if st.abandoned.contains(&case.op) {
            return Reply::Errored(format!(
                "not sent: the adapter failed {} vectors of {} in a row, restarted {EXEC_MAX_RESTARTS} \
                 times",
                EXEC_MAX_RESTARTS + 1,
                case.op
            ));
        }
        let request =
            serde_json::json!({"id": case.test.id, "op": case.op, "input": case.test.input});
        let outcome = match self.ensure_running(&mut st).await {
            Ok(()) => {
                let run = st.running.as_mut().expect("ensure_running leaves a process");
                exchange(run, &request, self.timeout).await
            }
            Err(why) => Err(why),
        };
        match outcome {
            Ok(answer) => {
                st.failures_in_a_row.remove(&case.op);
                reply_of(answer)
            }
            Err(why) => {
                kill(st.running.take()).await;
                let failures = st.failures_in_a_row.entry(case.op.clone()).or_default();
                *failures += 1;
                if *failures > EXEC_MAX_RESTARTS {
                    // Given up for the rest of the run; the other ops keep their own tries.
                    st.abandoned.insert(case.op.clone());
                }
                Reply::Errored(why)
            }
        }
    }
}

async fn kill(run: Option<Running>) {
    if let Some(mut run) = run {
        let _ = run.child.kill().await;
    }
}

/// Writes one request line and reads one answer line, all within `timeout`.
async fn exchange(run: &mut Running, request: &Value, timeout: Duration) -> Result<Value, String> {
    use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt};
    let mut line = request.to_string();
    line.push('\n');
    run.in_flight = true;
    let io = async {
        run.stdin
            .write_all(line.as_bytes())
            .await
            .map_err(|e| Some(format!("cannot write to the adapter: {e}")))?;
        run.stdin.flush().await.map_err(|e| Some(format!("cannot write to the adapter: {e}")))?;
        let mut buf = Vec::new();
        let n = (&mut run.stdout)
            .take(EXEC_MAX_LINE_BYTES)
            .read_until(b'\n', &mut buf)
            .await
            .map_err(|e| Some(format!("cannot read from the adapter: {e}")))?;
        if n == 0 {
            return Err(None);
        }
        if !buf.ends_with(b"\n") {
            return Err(if n as u64 >= EXEC_MAX_LINE_BYTES {
                Some(format!("an answer longer than {EXEC_MAX_LINE_BYTES} bytes"))
            } else {
                None
            });
        }
        serde_json::from_slice::<Value>(&buf).map_err(|e| {
            Some(format!(
                "an answer that is not JSON ({e}): {}",
                truncate(&String::from_utf8_lossy(&buf))
            ))
        })
    };
    let result = match tokio::time::timeout(timeout, io).await {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(Some(why))) => Err(why),
        // End of stream: the adapter exited (or closed stdout); say how, if it has.
        Ok(Err(None)) => {
            let status = tokio::time::timeout(Duration::from_millis(500), run.child.wait()).await;
            Err(match status {
                Ok(Ok(s)) => format!("the adapter exited ({s}) without answering"),
                _ => "the adapter closed its stdout without answering".to_string(),
            })
        }
        Err(_) => Err(format!("no answer within {timeout:?}")),
    };
    if result.is_ok() {
        run.in_flight = false;
    }
    result
}

/// What an answer line means: a body, an error code, or unsupported.
fn reply_of(answer: Value) -> Reply {
    if answer.get("unsupported").and_then(Value::as_bool) == Some(true) {
        let reason = answer.get("reason").and_then(Value::as_str).unwrap_or("no reason given");
        return Reply::Skipped(format!("unsupported: {reason}"));
    }
    match answer.get("error") {
        None => Reply::Answer(Ok(answer)),
        Some(Value::String(code)) if code == "raised" => {
            let detail = answer.get("detail").and_then(Value::as_str).unwrap_or("");
            // Never equal to a contract code, so an invalid vector fails with the detail shown.
            Reply::Answer(Err(format!("raised: {}", truncate(detail))))
        }
        Some(Value::String(code)) => Reply::Answer(Err(code.clone())),
        Some(other) => {
            Reply::Errored(format!("an error answer whose code is not a string: {other}"))
        }
    }
}

/// The exec transport over an [`ExecAdapter`], for [`run`] with a concurrency of 1.
pub fn exec_transport(
    adapter: Arc<ExecAdapter>,
) -> impl Fn(Case) -> BoxReply + Send + Sync + 'static {
    move |case: Case| -> BoxReply {
        let adapter = adapter.clone();
        Box::pin(async move { adapter.call(&case).await })
    }
}

/// Runs the selected cases through an adapter command, one at a time, each within `timeout`.
pub async fn run_exec(command: &str, cases: Vec<Case>, opts: &Options) -> Result<Report, String> {
    let adapter = ExecAdapter::new(command, opts.timeout)?;
    adapter.start().await?;
    // The adapter times each exchange itself (and restarts); this outer bound only catches a
    // runner bug, so it leaves room for a restart and its `about`.
    let outer = Options {
        timeout: opts.timeout * 3 + Duration::from_secs(5),
        concurrency: 1,
        ..opts.clone()
    };
    let mut report =
        run(&format!("exec: {command}"), cases, &outer, exec_transport(adapter.clone())).await;
    report.about = adapter.about().await;
    adapter.shutdown().await;
    Ok(report)
}

/// versor-core behind the adapter protocol (`versor conformance --adapter`): versor's own row
/// on the scoreboard comes from the same runner as every library's, and adapter writers have a
/// reference that answers everything. Reads requests until end of input.
pub fn builtin_adapter(
    input: impl std::io::BufRead,
    mut output: impl Write,
) -> std::io::Result<()> {
    for line in input.lines() {
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = match serde_json::from_str::<Value>(&line) {
            Err(e) => {
                serde_json::json!({"error": "raised", "detail": format!("request not JSON: {e}")})
            }
            Ok(req) => {
                let op = req.get("op").and_then(Value::as_str).unwrap_or("");
                let input = req.get("input").cloned().unwrap_or(Value::Null);
                if op == "about" {
                    serde_json::json!({
                        "library": "versor-core",
                        "version": env!("CARGO_PKG_VERSION"),
                        "language": "rust",
                        "adapter": "builtin",
                    })
                } else if crate::ops::op_info(op).is_none() {
                    serde_json::json!({"unsupported": true, "reason": format!("versor has no op {op:?}")})
                } else {
                    match crate::ops::call_json(op, &input, &crate::ops::Limits::default()) {
                        Ok(body) => body,
                        Err(e) => serde_json::json!({"error": e.code.as_str()}),
                    }
                }
            }
        };
        writeln!(output, "{answer}")?;
        output.flush()?;
    }
    Ok(())
}
