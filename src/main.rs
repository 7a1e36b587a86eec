//! The `versor` command: `versor serve` (the default) runs the service; `versor openapi` prints
//! the OpenAPI document that `openapi.yaml` holds; `versor conformance` runs the corpus against a
//! server; `versor health` probes one (for container healthchecks: a minimal image has no curl).

use std::net::SocketAddr;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};
use tracing_appender::non_blocking::NonBlocking;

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

#[derive(Parser)]
#[command(name = "versor", version, about = "Quaternion and 3-D rotation math as a service")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: ServeArgs,
}

// Parsed once at start, so the size of the `serve` variant costs nothing worth a Box.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
enum Command {
    /// Run the HTTP and gRPC servers (the default).
    Serve(ServeArgs),
    /// Print the OpenAPI 3.1 document (YAML) to standard output.
    Openapi,
    /// List the operations of the table: one line each, or with --json the whole registry
    /// (fields and their kinds, arrays, gRPC messages and bytes twins) as JSON.
    Ops(OpsArgs),
    /// Run the test-vector corpus against a running server and report per operation.
    Conformance(ConformanceArgs),
    /// Probe a running server: exit 0 when it answers healthy, 1 otherwise.
    Health(HealthArgs),
}

#[derive(Args, Clone)]
struct OpsArgs {
    /// The whole registry as JSON (what vectors/gen/registry.json holds).
    #[arg(long)]
    json: bool,
}

#[derive(Args, Clone)]
struct HealthArgs {
    /// HTTP address to probe (`GET /healthz`, or `/readyz` with --ready), e.g. 127.0.0.1:8080.
    #[arg(long, required_unless_present = "grpc")]
    http: Option<String>,
    /// gRPC address to probe (`grpc.health.v1.Health/Check` of the whole server), e.g.
    /// 127.0.0.1:50051.
    #[arg(long)]
    grpc: Option<String>,
    /// Ask HTTP `/readyz` (503 while draining) instead of `/healthz`.
    #[arg(long, requires = "http")]
    ready: bool,
    /// Seconds allowed for each probe.
    #[arg(long, default_value_t = 3.0)]
    timeout: f64,
}

#[derive(Args, Clone)]
struct ConformanceArgs {
    /// Base URL of the HTTP API under test, e.g. http://127.0.0.1:8080.
    #[arg(long)]
    http: Option<String>,
    /// Address of the gRPC API under test, e.g. 127.0.0.1:50051.
    #[arg(long)]
    grpc: Option<String>,
    /// Command line of an in-process library's adapter (docs/conformance.md, section 3), split
    /// like a shell splits words; it speaks JSON lines on its stdin and stdout.
    #[arg(long)]
    exec: Option<String>,
    /// Do not test anything: be an adapter yourself, answering the protocol on stdin/stdout
    /// with versor-core (versor's own row on the scoreboard; a reference for adapter writers).
    #[arg(long, conflicts_with_all = ["http", "grpc", "exec"])]
    adapter: bool,
    /// Seconds an --exec adapter has for each vector before it is killed and restarted.
    #[arg(long, default_value_t = 5.0)]
    exec_timeout_secs: f64,
    /// Read the vectors from this directory instead of the copy built into the binary.
    #[arg(long)]
    vectors: Option<std::path::PathBuf>,
    /// Only these operations (repeatable).
    #[arg(long = "op")]
    ops: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    format: Format,
    /// Seconds allowed per request.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
    /// Requests in flight at once.
    #[arg(long, default_value_t = 8)]
    concurrency: usize,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    Text,
    Json,
    Junit,
}

#[derive(Args, Clone)]
struct ServeArgs {
    /// Address of the HTTP JSON API.
    #[arg(long, env = "VERSOR_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    http_addr: SocketAddr,
    /// Address of the gRPC API (versor.v1.VersorService, health, reflection).
    #[arg(long, env = "VERSOR_GRPC_ADDR", default_value = versor::grpc::DEFAULT_GRPC_ADDR)]
    grpc_addr: SocketAddr,
    /// Largest request body in bytes.
    #[arg(long, env = "VERSOR_MAX_BODY_BYTES", default_value_t = 64 * 1024 * 1024)]
    max_body_bytes: usize,
    /// Most items (list entries, batch items, `count`) in one request.
    #[arg(long, env = "VERSOR_MAX_ITEMS", default_value_t = 10_000_000)]
    max_items: usize,
    /// Seconds one request may take.
    #[arg(long, env = "VERSOR_REQUEST_TIMEOUT_SECS", default_value_t = 30)]
    request_timeout_secs: u64,
    /// Requests served at once before load is shed with 503.
    #[arg(long, env = "VERSOR_MAX_CONCURRENCY", default_value_t = 512)]
    max_concurrency: usize,
    /// Seconds a gRPC connection may live before the server sends GOAWAY and the client
    /// reconnects (so long-lived clients rebalance onto new instances); 0 = for ever.
    #[arg(long, env = "VERSOR_GRPC_MAX_CONNECTION_AGE_SECS", default_value_t = 300)]
    grpc_max_connection_age_secs: u64,
    /// Seconds the calls still open on an aged-out gRPC connection may take to finish.
    #[arg(long, env = "VERSOR_GRPC_MAX_CONNECTION_AGE_GRACE_SECS", default_value_t = 30)]
    grpc_max_connection_age_grace_secs: u64,
    /// Largest answer one request may produce, in bytes (estimated as JSON before computing);
    /// larger is refused with 413 / RESOURCE_EXHAUSTED `batch_too_large`.
    #[arg(long, env = "VERSOR_MAX_RESPONSE_BYTES", default_value_t = 64 * 1024 * 1024)]
    max_response_bytes: usize,
    /// Bytes in flight over both doors (requests plus their estimated answers) before calls
    /// are shed with 503 / UNAVAILABLE `overloaded`.
    #[arg(long, env = "VERSOR_MAX_INFLIGHT_BYTES", default_value_t = 1 << 30)]
    max_inflight_bytes: usize,
    /// Threads of the compute pool that runs large and heavy requests (0: one per core).
    #[arg(long, env = "VERSOR_COMPUTE_THREADS", default_value_t = 0)]
    compute_threads: usize,
    /// Jobs waiting for a compute thread before more are shed with `overloaded`.
    #[arg(long, env = "VERSOR_COMPUTE_QUEUE", default_value_t = 256)]
    compute_queue: usize,
    /// Seconds a request body may take to arrive before it is answered 408 `timeout`.
    #[arg(long, env = "VERSOR_BODY_TIMEOUT_SECS", default_value_t = 10)]
    body_timeout_secs: u64,
    /// Log as JSON lines instead of text.
    #[arg(long, env = "VERSOR_LOG_JSON")]
    log_json: bool,
    /// Seconds a client has to send a complete request header (the first one from the accept,
    /// TLS handshake included; later ones from their first byte). Both doors.
    #[arg(long, env = "VERSOR_HEADER_READ_TIMEOUT_SECS", default_value_t = 10)]
    header_read_timeout_secs: u64,
    /// Seconds a connection with no request in flight may stay open. Both doors.
    #[arg(long, env = "VERSOR_IDLE_TIMEOUT_SECS", default_value_t = 60)]
    idle_timeout_secs: u64,
    /// Open client connections, both doors together; lowered at start to fit the open-file
    /// limit (ulimit -n) less 64. At the cap the longest-idle connection is closed.
    #[arg(long, env = "VERSOR_MAX_CONNECTIONS", default_value_t = 10_000)]
    max_connections: usize,
    /// HTTP/2 streams open at once per connection (HTTP and gRPC ports).
    #[arg(long, env = "VERSOR_HTTP2_MAX_CONCURRENT_STREAMS", default_value_t = 256)]
    http2_max_concurrent_streams: u32,
    /// Largest HTTP/2 header list a client may send, in bytes (HTTP and gRPC ports).
    #[arg(long, env = "VERSOR_HTTP2_MAX_HEADER_LIST_BYTES", default_value_t = 65_536)]
    http2_max_header_list_bytes: u32,
    /// Seconds between HTTP/2 keepalive pings to clients; 0 = no pings.
    #[arg(long, env = "VERSOR_HTTP2_KEEPALIVE_INTERVAL_SECS", default_value_t = 30)]
    http2_keepalive_interval_secs: u64,
    /// Seconds a keepalive ping may go unanswered before the connection is closed.
    #[arg(long, env = "VERSOR_HTTP2_KEEPALIVE_TIMEOUT_SECS", default_value_t = 20)]
    http2_keepalive_timeout_secs: u64,
    /// On SIGTERM, seconds the requests in flight may take to finish before the remaining
    /// connections are closed and the process exits.
    #[arg(long, env = "VERSOR_DRAIN_TIMEOUT_SECS", default_value_t = 25)]
    drain_timeout_secs: u64,
    /// TLS certificate chain (PEM) for both doors; needs --tls-key. Reloaded on SIGHUP and
    /// when the file changes.
    #[arg(long, env = "VERSOR_TLS_CERT", requires = "tls_key")]
    tls_cert: Option<std::path::PathBuf>,
    /// TLS private key (PEM) for --tls-cert.
    #[arg(long, env = "VERSOR_TLS_KEY", requires = "tls_cert")]
    tls_key: Option<std::path::PathBuf>,
    /// CA bundle (PEM): clients must present a certificate it issued (mTLS). Needs --tls-cert.
    #[arg(long, env = "VERSOR_TLS_CLIENT_CA", requires = "tls_cert")]
    tls_client_ca: Option<std::path::PathBuf>,
    /// Read settings from this TOML file: keys are these flags' long names (`max-concurrency`
    /// or `max_concurrency`); flags and environment variables win over it.
    #[arg(long, env = "VERSOR_CONFIG")]
    config: Option<std::path::PathBuf>,
    /// Also serve `GET /metrics` on this address (a listener of its own, e.g. for a
    /// scrape-only network); `/metrics` on the HTTP address stays.
    #[arg(long, env = "VERSOR_METRICS_ADDR")]
    metrics_addr: Option<SocketAddr>,
    /// Require `authorization: Bearer <token>` on both doors, with a token from this file (one
    /// per line, or `sha256:<hex>` of one). Health checks are exempt. Reloaded on SIGHUP and
    /// when the file changes.
    #[arg(long, env = "VERSOR_AUTH_TOKENS_FILE")]
    auth_tokens_file: Option<std::path::PathBuf>,
    /// With --auth-tokens-file: `/metrics` answers without a token.
    #[arg(long, env = "VERSOR_METRICS_PUBLIC")]
    metrics_public: bool,
    /// Let browser pages on this origin (`https://app.example:8443`, or `*`) call the HTTP API
    /// (CORS). Repeatable; none by default.
    #[arg(long = "cors-allow-origin", env = "VERSOR_CORS_ALLOW_ORIGIN", value_delimiter = ',',
          value_parser = versor::cors::parse_origin)]
    cors_allow_origin: Vec<String>,
    /// Export one OpenTelemetry span per request over OTLP/gRPC to this collector
    /// (`http://collector:4317`). Off by default.
    #[arg(long, env = "VERSOR_OTLP_ENDPOINT")]
    otlp_endpoint: Option<String>,
    /// Compression of batch answers for clients that accept it: off (the default: faster on
    /// any fast link), fastest or default (gzip, zstd or brotli as the client prefers), zstd or
    /// br (that codec alone, at its fastest level). For slow links; docs/batch.md.
    #[arg(long, env = "VERSOR_BATCH_COMPRESSION", value_enum, default_value = "off")]
    batch_compression: versor::http::BatchCompression,
}

/// The command line, with `serve --config FILE` applied (see `versor::config`).
fn parse_cli() -> Cli {
    use clap::{CommandFactory as _, FromArgMatches as _};
    let matches = Cli::command().get_matches();
    let (cmd, serve) = match matches.subcommand() {
        Some(("serve", sub)) => (Cli::command().find_subcommand("serve").cloned(), sub),
        Some(_) => (None, &matches),
        None => (Some(Cli::command()), &matches),
    };
    let file = serve.get_one::<std::path::PathBuf>("config");
    let (Some(cmd), Some(file)) = (cmd, file) else {
        return Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    };
    let extra = versor::config::read(file)
        .and_then(|table| versor::config::file_args(&cmd, serve, &table))
        .unwrap_or_else(|e| {
            eprintln!("versor: {e}");
            std::process::exit(2);
        });
    Cli::parse_from(std::env::args_os().chain(extra))
}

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
            versor::observe::otlp::install(endpoint).map_err(std::io::Error::other)?;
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
            "versor conformance: name a server with --http URL and/or --grpc ADDR, or a \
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
        eprintln!("versor conformance: no vectors for --op {}", unknown.join(", "));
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
        let transport = conformance::http_transport(http);
        reports.push(runtime.block_on(conformance::run(http, cases.clone(), &opts, transport)));
    }
    if let Some(grpc) = &args.grpc {
        let target = format!("grpc://{grpc}");
        match runtime.block_on(conformance::grpc_transport(grpc)) {
            Ok(transport) => {
                reports.push(runtime.block_on(conformance::run(
                    &target,
                    cases.clone(),
                    &opts,
                    transport,
                )));
            }
            Err(e) => {
                eprintln!("versor conformance: cannot connect to {grpc}: {e}");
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
    for report in &reports {
        let text = match args.format {
            Format::Text => conformance::format_text(report),
            Format::Json => conformance::format_json(report),
            Format::Junit => conformance::format_junit(report),
        };
        print!("{text}");
    }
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
        let url = format!("http://{addr}{path}");
        match runtime.block_on(http_probe(&url, timeout)) {
            Ok(()) => println!("{url}: healthy"),
            Err(e) => {
                eprintln!("{url}: {e}");
                healthy = false;
            }
        }
    }
    if let Some(addr) = &args.grpc {
        match runtime.block_on(grpc_probe(addr, timeout)) {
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

async fn grpc_probe(addr: &str, timeout: Duration) -> Result<(), String> {
    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::{HealthCheckRequest, health_client::HealthClient};
    let endpoint = tonic::transport::Endpoint::from_shared(format!("http://{addr}"))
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
