//! The command line of `versor`: the clap types of every subcommand and its flags, and
//! [`parse_cli`], which applies `serve --config FILE`.

use std::net::SocketAddr;

use clap::{Args, Parser, Subcommand};

#[derive(Parser)]
#[command(name = "versor", version, about = "Quaternion and 3-D rotation math as a service")]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    #[command(flatten)]
    pub(crate) serve: ServeArgs,
}

// Parsed once at start, so the size of the `serve` variant costs nothing worth a Box.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub(crate) enum Command {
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
pub(crate) struct OpsArgs {
    /// The whole registry as JSON (what vectors/gen/registry.json holds).
    #[arg(long)]
    pub(crate) json: bool,
}

#[derive(Args, Clone)]
pub(crate) struct HealthArgs {
    /// HTTP address to probe (`GET /healthz`, or `/readyz` with --ready), e.g. 127.0.0.1:8080.
    #[arg(long, required_unless_present = "grpc")]
    pub(crate) http: Option<String>,
    /// gRPC address to probe (`grpc.health.v1.Health/Check` of the whole server), e.g.
    /// 127.0.0.1:50051.
    #[arg(long)]
    pub(crate) grpc: Option<String>,
    /// Ask HTTP `/readyz` (503 while draining) instead of `/healthz`.
    #[arg(long, requires = "http")]
    pub(crate) ready: bool,
    /// Seconds allowed for each probe.
    #[arg(long, default_value_t = 3.0)]
    pub(crate) timeout: f64,
}

#[derive(Args, Clone)]
pub(crate) struct ConformanceArgs {
    /// Base URL of the HTTP API under test, e.g. http://127.0.0.1:8080.
    #[arg(long)]
    pub(crate) http: Option<String>,
    /// Address of the gRPC API under test, e.g. 127.0.0.1:50051.
    #[arg(long)]
    pub(crate) grpc: Option<String>,
    /// Command line of an in-process library's adapter (docs/conformance.md, section 3), split
    /// like a shell splits words; it speaks JSON lines on its stdin and stdout.
    #[arg(long)]
    pub(crate) exec: Option<String>,
    /// Do not test anything: be an adapter yourself, answering the protocol on stdin/stdout
    /// with versor-core (versor's own row on the scoreboard; a reference for adapter writers).
    #[arg(long, conflicts_with_all = ["http", "grpc", "exec"])]
    pub(crate) adapter: bool,
    /// Seconds an --exec adapter has for each vector before it is killed and restarted.
    #[arg(long, default_value_t = 5.0)]
    pub(crate) exec_timeout_secs: f64,
    /// Read the vectors from this directory instead of the copy built into the binary.
    #[arg(long)]
    pub(crate) vectors: Option<std::path::PathBuf>,
    /// Only these operations (repeatable).
    #[arg(long = "op")]
    pub(crate) ops: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value = "text")]
    pub(crate) format: Format,
    /// Seconds allowed per request.
    #[arg(long, default_value_t = 10.0)]
    pub(crate) timeout: f64,
    /// Requests in flight at once.
    #[arg(long, default_value_t = 8)]
    pub(crate) concurrency: usize,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(crate) enum Format {
    Text,
    Json,
    Junit,
}

#[derive(Args, Clone)]
pub(crate) struct ServeArgs {
    /// Address of the HTTP JSON API.
    #[arg(long, env = "VERSOR_HTTP_ADDR", default_value = "127.0.0.1:8080")]
    pub(crate) http_addr: SocketAddr,
    /// Address of the gRPC API (versor.v1.VersorService, health, reflection).
    #[arg(long, env = "VERSOR_GRPC_ADDR", default_value = versor::grpc::DEFAULT_GRPC_ADDR)]
    pub(crate) grpc_addr: SocketAddr,
    /// Largest request body in bytes.
    #[arg(long, env = "VERSOR_MAX_BODY_BYTES", default_value_t = 64 * 1024 * 1024)]
    pub(crate) max_body_bytes: usize,
    /// Most items (list entries, batch items, `count`) in one request.
    #[arg(long, env = "VERSOR_MAX_ITEMS", default_value_t = 10_000_000)]
    pub(crate) max_items: usize,
    /// Seconds one request may take.
    #[arg(long, env = "VERSOR_REQUEST_TIMEOUT_SECS", default_value_t = 30)]
    pub(crate) request_timeout_secs: u64,
    /// Requests served at once before load is shed with 503.
    #[arg(long, env = "VERSOR_MAX_CONCURRENCY", default_value_t = 512)]
    pub(crate) max_concurrency: usize,
    /// Seconds a gRPC connection may live before the server sends GOAWAY and the client
    /// reconnects (so long-lived clients rebalance onto new instances); 0 = for ever.
    #[arg(long, env = "VERSOR_GRPC_MAX_CONNECTION_AGE_SECS", default_value_t = 300)]
    pub(crate) grpc_max_connection_age_secs: u64,
    /// Seconds the calls still open on an aged-out gRPC connection may take to finish.
    #[arg(long, env = "VERSOR_GRPC_MAX_CONNECTION_AGE_GRACE_SECS", default_value_t = 30)]
    pub(crate) grpc_max_connection_age_grace_secs: u64,
    /// Largest answer one request may produce, in bytes (estimated as JSON before computing);
    /// larger is refused with 413 / RESOURCE_EXHAUSTED `batch_too_large`.
    #[arg(long, env = "VERSOR_MAX_RESPONSE_BYTES", default_value_t = 64 * 1024 * 1024)]
    pub(crate) max_response_bytes: usize,
    /// Bytes in flight over both doors (requests plus their estimated answers) before calls
    /// are shed with 503 / UNAVAILABLE `overloaded`.
    #[arg(long, env = "VERSOR_MAX_INFLIGHT_BYTES", default_value_t = 1 << 30)]
    pub(crate) max_inflight_bytes: usize,
    /// Threads of the compute pool that runs large and heavy requests (0: one per core).
    #[arg(long, env = "VERSOR_COMPUTE_THREADS", default_value_t = 0)]
    pub(crate) compute_threads: usize,
    /// Jobs waiting for a compute thread before more are shed with `overloaded`.
    #[arg(long, env = "VERSOR_COMPUTE_QUEUE", default_value_t = 256)]
    pub(crate) compute_queue: usize,
    /// Seconds a request body may take to arrive before it is answered 408 `timeout`.
    #[arg(long, env = "VERSOR_BODY_TIMEOUT_SECS", default_value_t = 10)]
    pub(crate) body_timeout_secs: u64,
    /// Log as JSON lines instead of text.
    #[arg(long, env = "VERSOR_LOG_JSON")]
    pub(crate) log_json: bool,
    /// Seconds a client has to send a complete request header (the first one from the accept,
    /// TLS handshake included; later ones from their first byte). Both doors.
    #[arg(long, env = "VERSOR_HEADER_READ_TIMEOUT_SECS", default_value_t = 10)]
    pub(crate) header_read_timeout_secs: u64,
    /// Seconds a connection with no request in flight may stay open. Both doors.
    #[arg(long, env = "VERSOR_IDLE_TIMEOUT_SECS", default_value_t = 60)]
    pub(crate) idle_timeout_secs: u64,
    /// Open client connections, both doors together; lowered at start to fit the open-file
    /// limit (ulimit -n) less 64. At the cap the longest-idle connection is closed.
    #[arg(long, env = "VERSOR_MAX_CONNECTIONS", default_value_t = 10_000)]
    pub(crate) max_connections: usize,
    /// HTTP/2 streams open at once per connection (HTTP and gRPC ports).
    #[arg(long, env = "VERSOR_HTTP2_MAX_CONCURRENT_STREAMS", default_value_t = 256)]
    pub(crate) http2_max_concurrent_streams: u32,
    /// Largest HTTP/2 header list a client may send, in bytes (HTTP and gRPC ports).
    #[arg(long, env = "VERSOR_HTTP2_MAX_HEADER_LIST_BYTES", default_value_t = 65_536)]
    pub(crate) http2_max_header_list_bytes: u32,
    /// Seconds between HTTP/2 keepalive pings to clients; 0 = no pings.
    #[arg(long, env = "VERSOR_HTTP2_KEEPALIVE_INTERVAL_SECS", default_value_t = 30)]
    pub(crate) http2_keepalive_interval_secs: u64,
    /// Seconds a keepalive ping may go unanswered before the connection is closed.
    #[arg(long, env = "VERSOR_HTTP2_KEEPALIVE_TIMEOUT_SECS", default_value_t = 20)]
    pub(crate) http2_keepalive_timeout_secs: u64,
    /// On SIGTERM, seconds the requests in flight may take to finish before the remaining
    /// connections are closed and the process exits.
    #[arg(long, env = "VERSOR_DRAIN_TIMEOUT_SECS", default_value_t = 25)]
    pub(crate) drain_timeout_secs: u64,
    /// TLS certificate chain (PEM) for both doors; needs --tls-key. Reloaded on SIGHUP and
    /// when the file changes.
    #[arg(long, env = "VERSOR_TLS_CERT", requires = "tls_key")]
    pub(crate) tls_cert: Option<std::path::PathBuf>,
    /// TLS private key (PEM) for --tls-cert.
    #[arg(long, env = "VERSOR_TLS_KEY", requires = "tls_cert")]
    pub(crate) tls_key: Option<std::path::PathBuf>,
    /// CA bundle (PEM): clients must present a certificate it issued (mTLS). Needs --tls-cert.
    #[arg(long, env = "VERSOR_TLS_CLIENT_CA", requires = "tls_cert")]
    pub(crate) tls_client_ca: Option<std::path::PathBuf>,
    /// Read settings from this TOML file: keys are these flags' long names (`max-concurrency`
    /// or `max_concurrency`); flags and environment variables win over it.
    #[arg(long, env = "VERSOR_CONFIG")]
    pub(crate) config: Option<std::path::PathBuf>,
    /// Also serve `GET /metrics` on this address (a listener of its own, e.g. for a
    /// scrape-only network); `/metrics` on the HTTP address stays.
    #[arg(long, env = "VERSOR_METRICS_ADDR")]
    pub(crate) metrics_addr: Option<SocketAddr>,
    /// Require `authorization: Bearer <token>` on both doors, with a token from this file (one
    /// per line, or `sha256:<hex>` of one). Health checks are exempt. Reloaded on SIGHUP and
    /// when the file changes.
    #[arg(long, env = "VERSOR_AUTH_TOKENS_FILE")]
    pub(crate) auth_tokens_file: Option<std::path::PathBuf>,
    /// With --auth-tokens-file: `/metrics` answers without a token.
    #[arg(long, env = "VERSOR_METRICS_PUBLIC")]
    pub(crate) metrics_public: bool,
    /// Let browser pages on this origin (`https://app.example:8443`, or `*`) call the HTTP API
    /// (CORS). Repeatable; none by default.
    #[arg(long = "cors-allow-origin", env = "VERSOR_CORS_ALLOW_ORIGIN", value_delimiter = ',',
          value_parser = versor::cors::parse_origin)]
    pub(crate) cors_allow_origin: Vec<String>,
    /// Export one OpenTelemetry span per request over OTLP/gRPC to this collector
    /// (`http://collector:4317`). Off by default.
    #[arg(long, env = "VERSOR_OTLP_ENDPOINT")]
    pub(crate) otlp_endpoint: Option<String>,
    /// Compression of batch answers for clients that accept it: off (the default: faster on
    /// any fast link), fastest or default (gzip, zstd or brotli as the client prefers), zstd or
    /// br (that codec alone, at its fastest level). For slow links; docs/batch.md.
    #[arg(long, env = "VERSOR_BATCH_COMPRESSION", value_enum, default_value = "off")]
    pub(crate) batch_compression: versor::http::BatchCompression,
}

/// The command line, with `serve --config FILE` applied (see `versor::config`).
pub(crate) fn parse_cli() -> Cli {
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
