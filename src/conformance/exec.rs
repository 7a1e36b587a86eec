//! The `--exec` adapter protocol (docs/conformance.md, section 3): [`ExecAdapter`], a library
//! behind a child process that answers one JSON line per request; its transport and run; and
//! [`builtin_adapter`], versor-core behind the same protocol.

use std::collections::HashMap;
use std::io::Write;
use std::sync::Arc;
use std::time::Duration;

use serde_json::Value;

use super::{BoxReply, Options, Reply, Report, run, truncate};
use crate::corpus::Case;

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
pub fn reply_of(answer: Value) -> Reply {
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
