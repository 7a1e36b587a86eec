//! The `versor` command: `versor serve` (the default) runs the service; `versor openapi` prints
//! the OpenAPI document that `openapi.yaml` holds; `versor conformance` runs the corpus against a
//! server; `versor health` probes one (for container healthchecks: a minimal image has no curl).

use std::process::ExitCode;
use std::time::Duration;

use tracing_appender::non_blocking::NonBlocking;

mod cli;

use cli::{Command, ConformanceArgs, Format, HealthArgs, ServeArgs, parse_cli};

/// A request allocates a few dozen small, short-lived blocks (headers, bodies, futures);
/// mimalloc serves those markedly cheaper than the system allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use tracing_subscriber::EnvFilter;

use versor::grpc::GrpcConfig;
use versor::http::HttpConfig;
use versor::ops::Limits;
use versor::server::{self, ServerConfig};
use versor::serving::compute::{Compute, ComputeConfig};
use versor::serving::listen::ConnConfig;
use versor::tls::TlsConfig;

fn main() -> ExitCode {
    versor::sys::return_freed_memory_at_once();
    let cli = parse_cli();
    match cli.command {
        Some(Command::Openapi) => match versor::http::openapi::openapi_yaml() {
            Ok(yaml) => {
                print!("{yaml}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("versor openapi: {e}");
                ExitCode::FAILURE
            }
        },
        Some(Command::Ops(args)) => {
            if args.json {
                let text = serde_json::to_string_pretty(&versor::registry::registry());
                println!("{}", text.unwrap_or_default());
            } else {
                print!("{}", versor::registry::registry_text());
            }
            ExitCode::SUCCESS
        }
        Some(Command::Serve(args)) => serve(&args),
        Some(Command::Conformance(args)) => conformance(&args),
        Some(Command::Health(args)) => health(&args),
        None => serve(&cli.serve),
    }
}

/// The access lines of one thread not yet handed to the log writer.
struct AccessLines {
    /// The thread's clone of the writer (one per thread, not one per line).
    writer: Option<NonBlocking>,
    lines: Vec<u8>,
    /// Whether lines are gathered: only on a runtime worker, from its first park on, since
    /// its park hook is what hands them over ([`hand_over_access_lines`]).
    gather: bool,
}

thread_local! {
    static ACCESS_LINES: std::cell::RefCell<AccessLines> = const {
        std::cell::RefCell::new(AccessLines { writer: None, lines: Vec::new(), gather: false })
    };
}

/// Gathered lines are handed over at this size, or when their worker goes idle.
const ACCESS_GATHER_BYTES: usize = 8 * 1024;

impl AccessLines {
    /// One line: gathered on a worker that has parked, else written at once.
    fn push(&mut self, line: &[u8], writer: impl FnOnce() -> NonBlocking) {
        self.writer.get_or_insert_with(writer);
        self.lines.extend_from_slice(line);
        if !self.gather || self.lines.len() >= ACCESS_GATHER_BYTES {
            self.hand_over();
        }
    }

    /// Writes what is gathered, in one message to the log thread.
    fn hand_over(&mut self) {
        use std::io::Write as _;
        if let (Some(w), false) = (self.writer.as_mut(), self.lines.is_empty()) {
            let _ = w.write_all(&self.lines);
            self.lines.clear();
        }
    }
}

/// A runtime worker going idle (or stopping) hands its gathered access lines to the log writer
/// in one message. A line per message cost the request threads a channel send each and woke
/// the writer thread that often: about 4 % of a small request's CPU. A line waits at most until
/// its worker runs out of work, which under load is a few requests later.
fn hand_over_access_lines() {
    ACCESS_LINES.with(|a| {
        let mut a = a.borrow_mut();
        a.gather = a.writer.is_some();
        a.hand_over();
    });
}

fn serve(args: &ServeArgs) -> ExitCode {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // Logs go to standard error, as the README says: standard output stays free for what a
    // command prints (`versor openapi`), and a supervisor can keep the two apart. The request
    // threads only format a line; one thread writes them, gathered in a buffer that it flushes
    // whenever no line is waiting, so a busy server makes one write per many lines instead of
    // one per line. Not lossy: when LOG_LINES_WAITING messages wait (each one line, or up to
    // ACCESS_GATHER_BYTES of a worker's access lines), a request waits for the writer rather
    // than its line being dropped, so the memory they take stays bounded (about 4 MiB).
    // `_log_flush` writes what is left when serve returns.
    const LOG_LINES_WAITING: usize = 512;
    use std::io::IsTerminal as _;
    let ansi = std::io::stderr().is_terminal();
    let (writer, _log_flush) = tracing_appender::non_blocking::NonBlockingBuilder::default()
        .lossy(false)
        .buffered_lines_limit(LOG_LINES_WAITING)
        .thread_name("versor-log")
        .finish(std::io::BufWriter::with_capacity(64 * 1024, std::io::stderr()));
    // Access lines skip the formatter (src/observe/access.rs), but go to the same writer in
    // the same shape; a terminal gets them from the formatter, in colour like the rest.
    if args.log_json || !ansi {
        let access = writer.clone();
        versor::observe::set_access_sink(versor::observe::access::Sink {
            json: args.log_json,
            write: Box::new(move |line| {
                ACCESS_LINES.with(|a| a.borrow_mut().push(line, || access.clone()));
            }),
        });
    }
    if args.log_json {
        tracing_subscriber::fmt().json().with_env_filter(filter).with_writer(writer).init();
    } else {
        // Colours only for a terminal: escape codes in a log file or a collector are noise.
        tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_ansi(ansi)
            .with_writer(writer)
            .init();
    }
    // The decompositions are 3×3 and 4×4: threads would cost more than they save. The batch
    // engine chooses its own parallelism per call.
    versor_core::set_decompositions_sequential();
    versor::observe::init();
    let auth = match &args.auth_tokens_file {
        None => versor::auth::Auth::default(),
        Some(path) => match versor::auth::Tokens::load(path) {
            Ok(tokens) => versor::auth::Auth {
                tokens: Some(std::sync::Arc::new(tokens)),
                metrics_public: args.metrics_public,
            },
            Err(e) => {
                eprintln!("versor: {e}");
                return ExitCode::from(2);
            }
        },
    };
    let limits = Limits { max_items: args.max_items, max_response_bytes: args.max_response_bytes };
    // One pool and one budget for both doors.
    let defaults = ComputeConfig::default();
    let compute = Compute::new(ComputeConfig {
        threads: if args.compute_threads == 0 { defaults.threads } else { args.compute_threads },
        queue: args.compute_queue,
        max_inflight_bytes: args.max_inflight_bytes,
        max_concurrency: args.max_concurrency,
    });
    let config = ServerConfig {
        http: HttpConfig {
            max_body_bytes: args.max_body_bytes,
            request_timeout: Duration::from_secs(args.request_timeout_secs),
            max_concurrency: args.max_concurrency,
            auth: auth.clone(),
            cors_allow_origins: args.cors_allow_origin.clone(),
            limits,
            body_timeout: Duration::from_secs(args.body_timeout_secs),
            compute: compute.clone(),
            batch_compression: args.batch_compression,
        },
        // One set of limits for both doors: the body limit is the gRPC message limit too.
        grpc: GrpcConfig {
            limits,
            compute,
            max_message_bytes: args.max_body_bytes,
            request_timeout: Duration::from_secs(args.request_timeout_secs),
            max_connection_age: (args.grpc_max_connection_age_secs > 0)
                .then(|| Duration::from_secs(args.grpc_max_connection_age_secs)),
            max_connection_age_grace: Duration::from_secs(args.grpc_max_connection_age_grace_secs),
            drain_timeout: Duration::from_secs(args.drain_timeout_secs),
            auth,
            ..GrpcConfig::default()
        },
        conn: ConnConfig {
            header_read_timeout: Duration::from_secs(args.header_read_timeout_secs),
            idle_timeout: Duration::from_secs(args.idle_timeout_secs),
            max_connections: args.max_connections,
            http2_max_concurrent_streams: args.http2_max_concurrent_streams,
            http2_max_header_list_size: args.http2_max_header_list_bytes,
            http2_keepalive_interval: (args.http2_keepalive_interval_secs > 0)
                .then(|| Duration::from_secs(args.http2_keepalive_interval_secs)),
            http2_keepalive_timeout: Duration::from_secs(args.http2_keepalive_timeout_secs),
            drain_timeout: Duration::from_secs(args.drain_timeout_secs),
        },
        tls: match (&args.tls_cert, &args.tls_key) {
            (Some(cert), Some(key)) => Some(TlsConfig {
                cert: cert.clone(),
                key: key.clone(),
                client_ca: args.tls_client_ca.clone(),
            }),
            _ => None,
        },
    };
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .on_thread_park(hand_over_access_lines)
        .on_thread_stop(hand_over_access_lines)
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("versor: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = runtime.block_on(async {
        let http = tokio::net::TcpListener::bind(args.http_addr).await?;
        let grpc = tokio::net::TcpListener::bind(args.grpc_addr).await?;
        if let Some(endpoint) = &args.otlp_endpoint {
            versor::observe::otlp::install(&endpoint.url()).map_err(std::io::Error::other)?;
        }
        if let Some(addr) = args.metrics_addr {
            let listener = tokio::net::TcpListener::bind(addr).await?;
            tracing::info!(addr = %listener.local_addr()?, "metrics listening");
            tokio::spawn(async move {
                if let Err(e) = axum::serve(listener, versor::http::metrics_only()).await {
                    tracing::error!(error = %e, "the metrics listener failed");
                }
            });
        }
        if let Some(tokens) = &config.http.auth.tokens {
            versor::auth::Tokens::watch(tokens);
        }
        server::run(http, Some(grpc), config, server::shutdown_signal()).await
    });
    // Work still on the blocking pool after the drain (a computation whose client was cut off)
    // must not hold the exit: the drain deadline is the promise.
    runtime.shutdown_timeout(Duration::from_millis(500));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("versor: {e}");
            ExitCode::FAILURE
        }
    }
}

fn conformance(args: &ConformanceArgs) -> ExitCode {
    use versor::conformance::{self, Options};
    if args.adapter {
        let stdin = std::io::stdin().lock();
        return match conformance::builtin_adapter(stdin, std::io::stdout().lock()) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("versor conformance --adapter: {e}");
                ExitCode::FAILURE
            }
        };
    }
    let loaded = match &args.vectors {
        Some(dir) => versor::corpus::load_dir(dir),
        None => versor::corpus::load_embedded(),
    };
    let cases = match loaded {
        Ok(c) => c,
        Err(e) => {
            eprintln!("versor conformance: cannot read the vectors: {e}");
            return ExitCode::from(2);
        }
    };
    if args.http.is_none() && args.grpc.is_none() && args.exec.is_none() {
        eprintln!(
            "versor conformance: name a server with --http ADDR and/or --grpc ADDR, or a \
             library adapter with --exec CMD"
        );
        return ExitCode::from(2);
    }
    // A mistyped --op would otherwise select nothing of that name and still pass.
    let unknown: Vec<&str> = args
        .ops
        .iter()
        .filter(|op| !cases.iter().any(|c| &c.op == *op))
        .map(String::as_str)
        .collect();
    if !unknown.is_empty() {
        let known = cases.iter().map(|c| c.op.as_str());
        eprintln!("versor conformance: {}", cli::unknown_ops_message(&unknown, known));
        return ExitCode::from(2);
    }
    let opts = Options {
        timeout: Duration::from_secs_f64(args.timeout.max(0.001)),
        concurrency: args.concurrency,
        ops: args.ops.clone(),
        progress: true,
    };
    if !cases.iter().any(|c| opts.selects(c)) {
        eprintln!("versor conformance: no vectors selected");
        return ExitCode::from(2);
    }
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("versor conformance: cannot start the runtime: {e}");
            return ExitCode::from(2);
        }
    };
    let mut reports = Vec::new();
    if let Some(http) = &args.http {
        let url = http.url();
        let transport = conformance::http_transport(&url);
        reports.push(runtime.block_on(conformance::run(&url, cases.clone(), &opts, transport)));
    }
    if let Some(grpc) = &args.grpc {
        match runtime.block_on(conformance::grpc_transport(&grpc.url())) {
            Ok(transport) => {
                reports.push(runtime.block_on(conformance::run(
                    &format!("grpc://{grpc}"),
                    cases.clone(),
                    &opts,
                    transport,
                )));
            }
            Err(e) => {
                eprintln!("versor conformance: cannot connect to grpc://{grpc}: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    if let Some(command) = &args.exec {
        let exec_opts = Options {
            timeout: Duration::from_secs_f64(args.exec_timeout_secs.max(0.001)),
            ..opts.clone()
        };
        match runtime.block_on(conformance::run_exec(command, cases, &exec_opts)) {
            Ok(report) => reports.push(report),
            Err(e) => {
                eprintln!("versor conformance: the adapter {command:?} did not start: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let text = match args.format {
        Format::Text => conformance::format_text_reports(&reports, args.verbose),
        // One document per report, one after another (a JSON stream, as `jq` reads it).
        Format::Json => reports.iter().map(conformance::format_json).collect(),
        Format::Junit => reports.iter().map(conformance::format_junit).collect(),
    };
    print!("{text}");
    if reports.iter().all(conformance::Report::passed) {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn health(args: &HealthArgs) -> ExitCode {
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let runtime = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("versor health: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut healthy = true;
    if let Some(addr) = &args.http {
        let path = if args.ready { "/readyz" } else { "/healthz" };
        let url = format!("{}{path}", addr.url());
        match runtime.block_on(http_probe(&url, timeout)) {
            Ok(()) => println!("{url}: healthy"),
            Err(e) => {
                eprintln!("{url}: {e}");
                healthy = false;
            }
        }
    }
    if let Some(addr) = &args.grpc {
        match runtime.block_on(grpc_probe(&addr.url(), timeout)) {
            Ok(()) => println!("grpc://{addr}: SERVING"),
            Err(e) => {
                eprintln!("grpc://{addr}: {e}");
                healthy = false;
            }
        }
    }
    if healthy { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

async fn http_probe(url: &str, timeout: Duration) -> Result<(), String> {
    let client = reqwest::Client::builder().timeout(timeout).build().map_err(|e| e.to_string())?;
    let resp = client.get(url).send().await.map_err(|e| e.to_string())?;
    if resp.status().is_success() { Ok(()) } else { Err(format!("HTTP {}", resp.status())) }
}

async fn grpc_probe(url: &str, timeout: Duration) -> Result<(), String> {
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::{HealthCheckRequest, health_client::HealthClient};
    let endpoint = tonic::transport::Endpoint::from_shared(url.to_owned())
        .map_err(|e| e.to_string())?
        .connect_timeout(timeout)
        .timeout(timeout);
    let channel = endpoint.connect().await.map_err(|e| format!("cannot connect: {e}"))?;
    // The empty service name asks about the server as a whole, as Kubernetes' grpc probe does.
    let reply = HealthClient::new(channel)
        .check(HealthCheckRequest { service: String::new() })
        .await
        .map_err(|s| format!("{:?}: {}", s.code(), s.message()))?;
    match reply.into_inner().status() {
        ServingStatus::Serving => Ok(()),
        other => Err(other.as_str_name().to_string()),
    }
}
