//! TLS for both doors (rustls, the *ring* provider): the certificate and key from PEM files,
//! optional client certificates (mTLS) checked against a CA bundle, and reloading.
//!
//! The files are read again on SIGHUP and whenever one of their modification times changes
//! (polled every [`POLL_INTERVAL`]), so a renewed certificate is served without a restart: new
//! handshakes use it, connections already open keep theirs. A reload that fails (a missing or
//! malformed file, a key that does not match) is logged at ERROR and the previous certificate
//! stays in use; at start, the same failure is an error and the server does not start.

use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Arc, RwLock};
use std::time::{Duration, SystemTime};

use rustls::RootCertStore;
use rustls::pki_types::pem::PemObject as _;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use rustls::server::WebPkiClientVerifier;
use tokio::net::TcpStream;
use tokio_rustls::TlsAcceptor;
use tokio_rustls::server::TlsStream;

/// How often the certificate files' modification times are looked at.
pub const POLL_INTERVAL: Duration = Duration::from_secs(2);

/// ALPN of the HTTP door: HTTP/2 preferred, HTTP/1.1 accepted.
pub const ALPN_HTTP: &[&[u8]] = &[b"h2", b"http/1.1"];
/// ALPN of the gRPC door: HTTP/2 only.
pub const ALPN_GRPC: &[&[u8]] = &[b"h2"];

/// Where the PEM files are.
#[derive(Debug, Clone)]
pub struct TlsConfig {
    /// The certificate chain, leaf first.
    pub cert: PathBuf,
    /// The private key (PKCS#8, PKCS#1 or SEC1).
    pub key: PathBuf,
    /// When set, clients must present a certificate issued by one of these CAs.
    pub client_ca: Option<PathBuf>,
}

struct Loaded {
    http: Arc<rustls::ServerConfig>,
    grpc: Arc<rustls::ServerConfig>,
    stamps: Vec<Option<SystemTime>>,
}

/// The certificate in force for both doors, replaced on reload. Clones share it.
#[derive(Clone)]
pub struct TlsSource {
    config: TlsConfig,
    loaded: Arc<RwLock<Loaded>>,
}

impl std::fmt::Debug for TlsSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TlsSource").field("config", &self.config).finish_non_exhaustive()
    }
}

fn err(path: &Path, what: impl std::fmt::Display) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, format!("{}: {what}", path.display()))
}

fn certs(path: &Path) -> io::Result<Vec<CertificateDer<'static>>> {
    let certs = CertificateDer::pem_file_iter(path)
        .map_err(|e| err(path, e))?
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| err(path, e))?;
    if certs.is_empty() {
        return Err(err(path, "no PEM certificate in the file"));
    }
    Ok(certs)
}

fn stamps(config: &TlsConfig) -> Vec<Option<SystemTime>> {
    [Some(&config.cert), Some(&config.key), config.client_ca.as_ref()]
        .into_iter()
        .flatten()
        .map(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .collect()
}

/// *ring* builds with nothing but a C compiler (aws-lc-rs wants cmake); rustls marks its
/// provider deprecated only because it has no post-quantum key exchange, which is not offered.
#[allow(deprecated)]
fn provider() -> Arc<rustls::crypto::CryptoProvider> {
    Arc::new(rustls::crypto::ring::default_provider())
}

fn load(config: &TlsConfig) -> io::Result<Loaded> {
    let stamps = stamps(config);
    let provider = provider();
    let chain = certs(&config.cert)?;
    let key = PrivateKeyDer::from_pem_file(&config.key).map_err(|e| err(&config.key, e))?;
    let builder = rustls::ServerConfig::builder_with_provider(provider.clone())
        .with_safe_default_protocol_versions()
        .map_err(io::Error::other)?;
    let builder = match &config.client_ca {
        None => builder.with_no_client_auth(),
        Some(ca) => {
            let mut roots = RootCertStore::empty();
            for c in certs(ca)? {
                roots.add(c).map_err(|e| err(ca, e))?;
            }
            let verifier = WebPkiClientVerifier::builder_with_provider(Arc::new(roots), provider)
                .build()
                .map_err(|e| err(ca, e))?;
            builder.with_client_cert_verifier(verifier)
        }
    };
    let base = builder.with_single_cert(chain, key).map_err(|e| err(&config.cert, e))?;
    let with_alpn = |alpn: &[&[u8]]| {
        let mut c = base.clone();
        c.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
        Arc::new(c)
    };
    Ok(Loaded { http: with_alpn(ALPN_HTTP), grpc: with_alpn(ALPN_GRPC), stamps })
}

impl TlsSource {
    /// Loads the files (an error if any is missing or malformed) and starts watching them for
    /// changes and SIGHUP.
    ///
    /// # Errors
    /// When a file cannot be read or parsed, or the key does not match the certificate.
    pub fn start(config: TlsConfig) -> io::Result<Self> {
        let loaded = load(&config)?;
        let source = TlsSource { config, loaded: Arc::new(RwLock::new(loaded)) };
        tracing::info!(cert = %source.config.cert.display(), mtls = source.config.client_ca.is_some(), "TLS on");
        tokio::spawn(watch(source.clone()));
        Ok(source)
    }

    /// Reads the files again; on failure the certificate in force is kept.
    ///
    /// # Errors
    /// As [`TlsSource::start`].
    pub fn reload(&self) -> io::Result<()> {
        let loaded = load(&self.config)?;
        *self.loaded.write().unwrap_or_else(std::sync::PoisonError::into_inner) = loaded;
        tracing::info!(cert = %self.config.cert.display(), "TLS certificate reloaded");
        Ok(())
    }

    fn changed(&self) -> bool {
        let now = stamps(&self.config);
        self.loaded.read().unwrap_or_else(std::sync::PoisonError::into_inner).stamps != now
    }

    /// The TLS handshake of one connection, offering `alpn`.
    pub(crate) async fn accept(
        &self,
        tcp: TcpStream,
        alpn: &[&[u8]],
    ) -> io::Result<TlsStream<TcpStream>> {
        let config = {
            let l = self.loaded.read().unwrap_or_else(std::sync::PoisonError::into_inner);
            if alpn == ALPN_GRPC { l.grpc.clone() } else { l.http.clone() }
        };
        TlsAcceptor::from(config).accept(tcp).await
    }
}

/// When to read reloadable files again: on SIGHUP (forced) or every [`POLL_INTERVAL`] (to
/// check modification times). Shared by the TLS files and the tokens file.
pub(crate) struct ReloadTrigger {
    #[cfg(unix)]
    hup: Option<tokio::signal::unix::Signal>,
    tick: tokio::time::Interval,
}

impl ReloadTrigger {
    pub(crate) fn new() -> Self {
        let mut tick = tokio::time::interval(POLL_INTERVAL);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        ReloadTrigger {
            #[cfg(unix)]
            hup: tokio::signal::unix::signal(tokio::signal::unix::SignalKind::hangup()).ok(),
            tick,
        }
    }

    /// Waits for the next occasion; true when it is SIGHUP (reload whatever the times say).
    pub(crate) async fn next(&mut self) -> bool {
        #[cfg(unix)]
        let hup = async {
            match self.hup.as_mut() {
                Some(s) => {
                    s.recv().await;
                }
                None => std::future::pending::<()>().await,
            }
        };
        #[cfg(not(unix))]
        let hup = std::future::pending::<()>();
        tokio::select! {
            () = hup => true,
            _ = self.tick.tick() => false,
        }
    }
}

async fn watch(source: TlsSource) {
    let mut trigger = ReloadTrigger::new();
    loop {
        let forced = trigger.next().await;
        // Only the tick and the signal hold the source: once every door is gone, the task
        // would keep the process's runtime busy for nothing, so it ends with them.
        if Arc::strong_count(&source.loaded) == 1 {
            return;
        }
        if (forced || source.changed())
            && let Err(e) = source.reload()
        {
            // Mark the failed files as seen, so a broken file is reported once, not every tick.
            let stamps = stamps(&source.config);
            source.loaded.write().unwrap_or_else(std::sync::PoisonError::into_inner).stamps =
                stamps;
            tracing::error!("TLS reload failed, keeping the certificate in force: {e}");
        }
    }
}
