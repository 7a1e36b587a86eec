//! The command line of `versor`: the clap types of every subcommand and its flags, the one
//! parser of a server address that every client flag uses ([`ServerAddr`]) and of a listen
//! address ([`parse_listen_addr`]), and [`parse_cli`], which applies `serve --config FILE`.

use std::fmt;
use std::net::{Ipv6Addr, SocketAddr};

use clap::{Args, Parser, Subcommand};

/// With no command, `versor` serves, so `cargo run --release` starts the service; the serve
/// flags are accepted at the top level for that, but only `versor serve --help` lists them all
/// (the top-level help shows the two addresses), so the commands fit on a screen.
#[derive(Parser)]
#[command(
    name = "versor",
    version,
    about = "Quaternion and 3-D rotation math as a service",
    mut_args = top_level_serve_flag,
    after_help = "With no command, versor serves (as `versor serve`); `versor serve --help` lists \
                  the serving flags."
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Option<Command>,
    #[command(flatten)]
    pub(crate) serve: ServeArgs,
}

/// The serve flags at the top level: accepted, but hidden from `versor --help` except the two
/// listen addresses.
fn top_level_serve_flag(arg: clap::Arg) -> clap::Arg {
    if matches!(arg.get_id().as_str(), "http_addr" | "grpc_addr") {
        arg.help_heading("Serving (with no command)")
    } else {
        arg.hide(true)
    }
}

// Parsed once at start, so the size of the `serve` variant costs nothing worth a Box.
#[allow(clippy::large_enum_variant)]
#[derive(Subcommand)]
pub(crate) enum Command {
    /// Run the HTTP and gRPC servers (the default).
    Serve(ServeArgs),
    /// Print the OpenAPI 3.1 document (YAML) to standard output.
    Openapi,
    /// List the operations: one line each, or with --json the whole registry.
    ///
    /// With --json: the operation table as JSON (fields and their kinds, arrays, gRPC messages
    /// and bytes twins).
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
    /// HTTP address to probe (`GET /healthz`, or `/readyz` with --ready): 127.0.0.1:8080 or
    /// http://127.0.0.1:8080.
    #[arg(long, required_unless_present = "grpc", value_parser = ServerAddr::parse_http)]
    pub(crate) http: Option<ServerAddr>,
    /// gRPC address to probe (`grpc.health.v1.Health/Check` of the whole server):
    /// 127.0.0.1:50051, http://127.0.0.1:50051 or grpc://127.0.0.1:50051.
    #[arg(long, value_parser = ServerAddr::parse_grpc)]
    pub(crate) grpc: Option<ServerAddr>,
    /// Ask HTTP `/readyz` (503 while draining) instead of `/healthz`.
    #[arg(long, requires = "http")]
    pub(crate) ready: bool,
    /// Seconds allowed for each probe.
    #[arg(long, default_value_t = 3.0)]
    pub(crate) timeout: f64,
}

#[derive(Args, Clone)]
pub(crate) struct ConformanceArgs {
    /// Address of the HTTP API under test: 127.0.0.1:8080 or http://127.0.0.1:8080.
    #[arg(long, value_parser = ServerAddr::parse_http)]
    pub(crate) http: Option<ServerAddr>,
    /// Address of the gRPC API under test: 127.0.0.1:50051, http://127.0.0.1:50051 or
    /// grpc://127.0.0.1:50051.
    #[arg(long, value_parser = ServerAddr::parse_grpc)]
    pub(crate) grpc: Option<ServerAddr>,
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
    /// Only these operations (repeatable; `versor ops` lists them).
    #[arg(long = "op")]
    pub(crate) ops: Vec<String>,
    /// List every skipped vector by id (without it, skips are counted by reason).
    #[arg(long)]
    pub(crate) verbose: bool,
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
    /// Address of the HTTP JSON API (IP:port, or http://IP:port; port 0 picks a free one).
    #[arg(long, env = "VERSOR_HTTP_ADDR", default_value = "127.0.0.1:8080",
          value_parser = parse_listen_addr)]
    pub(crate) http_addr: SocketAddr,
    /// Address of the gRPC API (versor.v1.VersorService, health, reflection).
    #[arg(long, env = "VERSOR_GRPC_ADDR", default_value = versor::grpc::DEFAULT_GRPC_ADDR,
          value_parser = parse_listen_addr)]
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
    #[arg(long, env = "VERSOR_METRICS_ADDR", value_parser = parse_listen_addr)]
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
    /// (`collector:4317` or `http://collector:4317`). Off by default.
    #[arg(long, env = "VERSOR_OTLP_ENDPOINT", value_parser = ServerAddr::parse_grpc)]
    pub(crate) otlp_endpoint: Option<ServerAddr>,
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

/// A server that a client flag names (`health --http`, `conformance --grpc`, `serve
/// --otlp-endpoint`): `host:port`, or that as a URL, `http://host:port` (a trailing `/` allowed;
/// for gRPC also `grpc://host:port`). Parsed once, by clap, so a bad address is refused before
/// anything runs, and every subcommand takes the same forms. No path, user or query: the
/// commands add the paths themselves. No `https://`: the clients are cleartext only (the binary
/// has no TLS client), so TLS servers are probed with their own tools.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ServerAddr {
    /// `host:port`, an IPv6 host in brackets, as given.
    authority: String,
}

impl ServerAddr {
    /// An HTTP server: `host:port` or `http://host:port[/]`.
    pub(crate) fn parse_http(s: &str) -> Result<ServerAddr, String> {
        ServerAddr::parse(s, &["http"], "host:port or http://host:port[/]")
    }

    /// A gRPC server: `host:port`, `http://host:port[/]` or `grpc://host:port[/]`.
    pub(crate) fn parse_grpc(s: &str) -> Result<ServerAddr, String> {
        ServerAddr::parse(
            s,
            &["http", "grpc"],
            "host:port, http://host:port[/] or grpc://host:port[/]",
        )
    }

    fn parse(s: &str, schemes: &[&str], forms: &str) -> Result<ServerAddr, String> {
        let refuse = |why: &str| format!("expected {forms}, got {s:?}{why}");
        let rest = match s.split_once("://") {
            None => s,
            Some(("https", _)) => {
                return Err(refuse(
                    " (no https://: versor's clients speak cleartext only, without TLS)",
                ));
            }
            Some((scheme, rest)) if schemes.contains(&scheme) => rest,
            Some(_) => return Err(refuse("")),
        };
        let authority = rest.strip_suffix('/').unwrap_or(rest);
        if authority.contains(['/', '?', '#', '@']) {
            return Err(refuse(" (no path, query or user)"));
        }
        let (host, port) = match authority.strip_prefix('[') {
            Some(v6) => {
                let Some((ip, port)) = v6.split_once("]:") else { return Err(refuse("")) };
                if ip.parse::<Ipv6Addr>().is_err() {
                    return Err(refuse(" (not an IPv6 address in brackets)"));
                }
                (ip, port)
            }
            None => authority.rsplit_once(':').ok_or_else(|| refuse(" (no port)"))?,
        };
        let name_ok = |h: &str| {
            !h.is_empty()
                && h.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_'))
        };
        if !authority.starts_with('[') && !name_ok(host) {
            return Err(refuse(if host.contains(':') {
                " (an IPv6 host goes in brackets: [::1]:port)"
            } else {
                " (not a host name or IP address)"
            }));
        }
        match port.parse::<u16>() {
            Ok(p) if p > 0 => Ok(ServerAddr { authority: authority.to_owned() }),
            _ => Err(refuse(" (the port is 1 to 65535)")),
        }
    }

    /// `http://host:port`: the base URL of an HTTP server, and what tonic connects to.
    pub(crate) fn url(&self) -> String {
        format!("http://{}", self.authority)
    }
}

/// `host:port`.
impl fmt::Display for ServerAddr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.authority)
    }
}

/// An address to listen on (`--http-addr`, `--grpc-addr`, `--metrics-addr`): `IP:port`, or
/// `http://IP:port[/]` as the client flags take it.
pub(crate) fn parse_listen_addr(s: &str) -> Result<SocketAddr, String> {
    let forms = "IP:port or http://IP:port[/] (127.0.0.1:8080, 0.0.0.0:8080, [::]:8080)";
    let rest = s.strip_prefix("http://").unwrap_or(s);
    let rest = rest.strip_suffix('/').unwrap_or(rest);
    if s.starts_with("https://") {
        return Err(format!("expected {forms}, got {s:?} (TLS is --tls-cert and --tls-key)"));
    }
    rest.parse::<SocketAddr>().map_err(|_| {
        let name =
            rest.rsplit_once(':').is_some_and(|(h, _)| h.parse::<std::net::IpAddr>().is_err());
        let hint =
            if name { " (an IP address, not a host name: 127.0.0.1 for localhost)" } else { "" };
        format!("expected {forms}, got {s:?}{hint}")
    })
}

/// The error of an `--op` that no vector has: the nearest names, or all of them.
pub(crate) fn unknown_ops_message<'a>(
    unknown: &[&str],
    known: impl IntoIterator<Item = &'a str>,
) -> String {
    let known: std::collections::BTreeSet<&str> = known.into_iter().collect();
    let mut out = String::new();
    for op in unknown {
        let near = versor::registry::nearest(op, known.iter().copied());
        out += &format!("no vectors for --op {op}: no such operation");
        if near.is_empty() {
            out += "\n";
        } else {
            out += &format!("; did you mean {}?\n", near.join(", "));
        }
    }
    if unknown.iter().any(|op| versor::registry::nearest(op, known.iter().copied()).is_empty()) {
        out += "the operations:\n";
        let mut line = String::from(" ");
        for k in &known {
            if line.len() + k.len() > 90 {
                out += &line;
                out += "\n";
                line = String::from(" ");
            }
            line += " ";
            line += k;
        }
        out += &line;
        out += "\n";
    }
    out += "(`versor ops` describes each)";
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_client_flag_takes_host_port_and_a_url() {
        for s in ["127.0.0.1:8080", "http://127.0.0.1:8080", "http://127.0.0.1:8080/"] {
            assert_eq!(ServerAddr::parse_http(s).unwrap().url(), "http://127.0.0.1:8080", "{s}");
            assert_eq!(ServerAddr::parse_grpc(s).unwrap().to_string(), "127.0.0.1:8080", "{s}");
        }
        assert_eq!(
            ServerAddr::parse_grpc("grpc://h-1.example:50051/").unwrap().url(),
            "http://h-1.example:50051"
        );
        assert_eq!(ServerAddr::parse_http("[::1]:80").unwrap().url(), "http://[::1]:80");
        assert_eq!(ServerAddr::parse_http("localhost:8080").unwrap().to_string(), "localhost:8080");
    }

    #[test]
    fn a_bad_server_address_shows_the_accepted_forms() {
        for s in [
            "",
            "127.0.0.1",
            "http://127.0.0.1",
            "http://",
            "ftp://h:1",
            "grpc://h:1",
            "http://h:1/v1",
            "h:0",
            "h:99999",
            "h:x",
            "::1:80",
            "[::1]",
            "[nope]:1",
            "u@h:1",
            "http://http://h:1",
            "two words:1",
            "https://h:443",
        ] {
            let e = ServerAddr::parse_http(s).unwrap_err();
            assert!(e.starts_with("expected host:port or http://host:port[/]"), "{s}: {e}");
            assert!(e.contains(&format!("got {s:?}")), "{s}: {e}");
        }
        let e = ServerAddr::parse_grpc("https://h:443").unwrap_err();
        assert!(e.contains("grpc://host:port[/]") && e.contains("TLS"), "{e}");
    }

    #[test]
    fn a_listen_address_is_an_ip_and_port_or_its_url() {
        for s in ["127.0.0.1:0", "http://127.0.0.1:0", "http://127.0.0.1:0/"] {
            assert_eq!(parse_listen_addr(s).unwrap(), "127.0.0.1:0".parse().unwrap(), "{s}");
        }
        assert_eq!(parse_listen_addr("[::]:8080").unwrap(), "[::]:8080".parse().unwrap());
        let e = parse_listen_addr("localhost:8080").unwrap_err();
        assert!(e.starts_with("expected IP:port") && e.contains("host name"), "{e}");
        assert!(parse_listen_addr("https://127.0.0.1:1").unwrap_err().contains("--tls-cert"));
        assert!(parse_listen_addr("8080").is_err());
    }

    #[test]
    fn an_unknown_op_names_the_nearest_or_all() {
        let known = ["add", "angle_between", "slerp", "to_matrix", "from_matrix"];
        let e = unknown_ops_message(&["ad"], known);
        assert!(e.contains("--op ad") && e.contains("did you mean add?"), "{e}");
        assert!(!e.contains("the operations:"), "{e}");
        assert!(
            unknown_ops_message(&["matrix"], known).contains("to_matrix, from_matrix")
                || unknown_ops_message(&["matrix"], known).contains("from_matrix, to_matrix")
        );
        let e = unknown_ops_message(&["nonsense"], known);
        assert!(
            e.contains("the operations:\n  add angle_between from_matrix slerp to_matrix"),
            "{e}"
        );
        assert!(e.ends_with("(`versor ops` describes each)"), "{e}");
    }
}
