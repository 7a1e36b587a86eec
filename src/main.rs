//! The `versor` command: `versor serve` (the default) runs the service; `versor openapi` prints
//! the OpenAPI document that `openapi.yaml` holds; `versor conformance` runs the corpus against a
//! server; `versor health` probes one (for container healthchecks: a minimal image has no curl).

use std::net::SocketAddr;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Args, Parser, Subcommand};

/// A request allocates a few dozen small, short-lived blocks (headers, bodies, futures);
/// mimalloc serves those markedly cheaper than the system allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;
use tracing_subscriber::EnvFilter;

use versor::grpc::GrpcConfig;
use versor::http::HttpConfig;
use versor::ops::Limits;
use versor::server::{self, ServerConfig};

#[derive(Parser)]
#[command(name = "versor", version, about = "Quaternion and 3-D rotation math as a service")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    serve: ServeArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run the HTTP and gRPC servers (the default).
    Serve(ServeArgs),
    /// Print the OpenAPI 3.1 document (YAML) to standard output.
    Openapi,
    /// Run the test-vector corpus against a running server and report per operation.
    Conformance(ConformanceArgs),
    /// Probe a running server: exit 0 when it answers healthy, 1 otherwise.
    Health(HealthArgs),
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
    /// Log as JSON lines instead of text.
    #[arg(long, env = "VERSOR_LOG_JSON")]
    log_json: bool,
    /// gzip of batch answers for clients that accept it: off (the default: faster on any fast
    /// link), fastest or default (for slow links; docs/batch.md).
    #[arg(long, env = "VERSOR_BATCH_COMPRESSION", value_enum, default_value = "off")]
    batch_compression: versor::http::BatchCompression,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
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
        Some(Command::Serve(args)) => serve(&args),
        Some(Command::Conformance(args)) => conformance(&args),
        Some(Command::Health(args)) => health(&args),
        None => serve(&cli.serve),
    }
}

fn serve(args: &ServeArgs) -> ExitCode {
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    // Logs go to standard error, as the README says: standard output stays free for what a
    // command prints (`versor openapi`), and a supervisor can keep the two apart.
    if args.log_json {
        tracing_subscriber::fmt()
            .json()
            .with_env_filter(filter)
            .with_writer(std::io::stderr)
            .init();
    } else {
        tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).init();
    }
    // The decompositions are 3×3 and 4×4: threads would cost more than they save. The batch
    // engine chooses its own parallelism per call.
    versor_core::set_decompositions_sequential();
    let config = ServerConfig {
        http: HttpConfig {
            max_body_bytes: args.max_body_bytes,
            request_timeout: Duration::from_secs(args.request_timeout_secs),
            max_concurrency: args.max_concurrency,
            limits: Limits { max_items: args.max_items },
            batch_compression: args.batch_compression,
        },
        // One set of limits for both doors: the body limit is the gRPC message limit too.
        grpc: GrpcConfig {
            limits: Limits { max_items: args.max_items },
            max_message_bytes: args.max_body_bytes,
            request_timeout: Duration::from_secs(args.request_timeout_secs),
            max_connection_age: (args.grpc_max_connection_age_secs > 0)
                .then(|| Duration::from_secs(args.grpc_max_connection_age_secs)),
            max_connection_age_grace: Duration::from_secs(args.grpc_max_connection_age_grace_secs),
            ..GrpcConfig::default()
        },
    };
    let runtime = match tokio::runtime::Builder::new_multi_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("versor: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = runtime.block_on(async {
        let http = tokio::net::TcpListener::bind(args.http_addr).await?;
        let grpc = tokio::net::TcpListener::bind(args.grpc_addr).await?;
        server::run(http, Some(grpc), config, server::shutdown_signal()).await
    });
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
    if args.http.is_none() && args.grpc.is_none() {
        eprintln!("versor conformance: name a server with --http URL and/or --grpc ADDR");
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
                reports.push(runtime.block_on(conformance::run(&target, cases, &opts, transport)));
            }
            Err(e) => {
                eprintln!("versor conformance: cannot connect to {grpc}: {e}");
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
