//! TLS and mTLS on both doors (issue 15), with certificates this test makes (rcgen) and real
//! clients: a rustls HTTPS client, a tonic client with TLS, and curl when it is installed. A good
//! certificate connects; a client trusting another CA, a missing client certificate and one from
//! another CA are refused; a changed certificate file is served without a restart, and SIGHUP
//! reloads one whose modification time did not change (the real binary).
//!
//! The Python grpcio check (`ssl_channel_credentials`) is scripts/tls/grpcio-tls.sh, run by CI.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

use crate::common::Server;
use rcgen::{BasicConstraints, CertificateParams, DnType, IsCa, Issuer, KeyPair};
use rustls::pki_types::pem::PemObject as _;
use rustls::pki_types::{CertificateDer, PrivateKeyDer};
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Identity};
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_client::HealthClient;
use versor::server::ServerConfig;
use versor::tls::TlsConfig;

/// A CA: its certificate (PEM) and what signs with it.
struct Ca {
    pem: String,
    issuer: Issuer<'static, KeyPair>,
}

fn ca(name: &str) -> Ca {
    let mut params = CertificateParams::new(Vec::<String>::new()).unwrap();
    params.is_ca = IsCa::Ca(BasicConstraints::Unconstrained);
    params.distinguished_name.push(DnType::CommonName, name);
    let key = KeyPair::generate().unwrap();
    let cert = params.self_signed(&key).unwrap();
    Ca { pem: cert.pem(), issuer: Issuer::new(params, key) }
}

/// A leaf certificate for `localhost` and 127.0.0.1 signed by `ca`: (cert PEM, key PEM).
fn leaf(ca: &Ca, cn: &str) -> (String, String) {
    let mut params =
        CertificateParams::new(vec!["localhost".to_string(), "127.0.0.1".to_string()]).unwrap();
    params.distinguished_name.push(DnType::CommonName, cn);
    let key = KeyPair::generate().unwrap();
    let cert = params.signed_by(&key, &ca.issuer).unwrap();
    (cert.pem(), key.serialize_pem())
}

fn temp_dir() -> PathBuf {
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "versor-tls-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// Both doors with `tls`.
async fn start(tls: TlsConfig) -> Server {
    Server::both(ServerConfig { tls: Some(tls), ..ServerConfig::default() }).await
}

/// A rustls client configuration trusting `ca_pem`, presenting `identity` (cert PEM, key PEM)
/// when given, offering `alpn`.
fn client_config(
    ca_pem: &str,
    identity: Option<(&str, &str)>,
    alpn: &[&[u8]],
) -> rustls::ClientConfig {
    let mut roots = rustls::RootCertStore::empty();
    for c in CertificateDer::pem_slice_iter(ca_pem.as_bytes()) {
        roots.add(c.unwrap()).unwrap();
    }
    // The server's provider (ring), deprecated only for lacking post-quantum key exchange.
    #[allow(deprecated)]
    let provider = std::sync::Arc::new(rustls::crypto::ring::default_provider());
    let builder = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots);
    let mut config = match identity {
        None => builder.with_no_client_auth(),
        Some((cert, key)) => {
            let chain = CertificateDer::pem_slice_iter(cert.as_bytes())
                .collect::<Result<Vec<_>, _>>()
                .unwrap();
            let key = PrivateKeyDer::from_pem_slice(key.as_bytes()).unwrap();
            builder.with_client_auth_cert(chain, key).unwrap()
        }
    };
    config.alpn_protocols = alpn.iter().map(|p| p.to_vec()).collect();
    config
}

/// `GET /healthz` over HTTPS (HTTP/1.1 on a fresh connection, so a changed server certificate
/// is seen): "ok" or why not. Also checks that offering h2 first would have chosen h2.
async fn https_get(
    server: SocketAddr,
    ca_pem: &str,
    identity: Option<(&str, &str)>,
) -> Result<String, String> {
    use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
    let name = rustls::pki_types::ServerName::try_from("localhost").unwrap();
    let h2 = tokio_rustls::TlsConnector::from(std::sync::Arc::new(client_config(
        ca_pem,
        identity,
        &[b"h2", b"http/1.1"],
    )));
    let tcp = tokio::net::TcpStream::connect(server).await.map_err(|e| e.to_string())?;
    let tls = h2.connect(name.clone(), tcp).await.map_err(|e| format!("handshake: {e}"))?;
    let alpn = tls.get_ref().1.alpn_protocol().map(<[u8]>::to_vec);
    drop(tls);
    let h1 = tokio_rustls::TlsConnector::from(std::sync::Arc::new(client_config(
        ca_pem,
        identity,
        &[b"http/1.1"],
    )));
    let tcp = tokio::net::TcpStream::connect(server).await.map_err(|e| e.to_string())?;
    let mut tls = h1.connect(name, tcp).await.map_err(|e| format!("handshake: {e}"))?;
    tls.write_all(b"GET /healthz HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n")
        .await
        .map_err(|e| format!("write: {e}"))?;
    let mut answer = Vec::new();
    tokio::time::timeout(Duration::from_secs(5), tls.read_to_end(&mut answer))
        .await
        .map_err(|_| "no answer in 5 s".to_string())?
        .map_err(|e| format!("read: {e}"))?;
    let text = String::from_utf8_lossy(&answer).to_string();
    if !text.starts_with("HTTP/1.1 200") || !text.ends_with("ok") {
        return Err(format!("unexpected answer: {text:?}"));
    }
    Ok(format!("{} ok", if alpn.as_deref() == Some(b"h2") { "h2" } else { "no-h2" }))
}

async fn grpc_check(
    server: SocketAddr,
    ca_pem: &str,
    identity: Option<(&str, &str)>,
) -> Result<(), String> {
    let mut tls = ClientTlsConfig::new()
        .ca_certificate(Certificate::from_pem(ca_pem))
        .domain_name("localhost");
    if let Some((cert, key)) = identity {
        tls = tls.identity(Identity::from_pem(cert, key));
    }
    let channel = Channel::from_shared(format!("https://localhost:{}", server.port()))
        .unwrap()
        .tls_config(tls)
        .map_err(|e| format!("{e:?}"))?
        .connect_timeout(Duration::from_secs(5))
        .timeout(Duration::from_secs(5));
    // `localhost` resolves to 127.0.0.1 here; connect to the exact address to be sure.
    let channel = channel
        .connect_with_connector(tower::service_fn(move |_: tonic::codegen::http::Uri| async move {
            tokio::net::TcpStream::connect(server).await.map(hyper_util::rt::TokioIo::new)
        }))
        .await
        .map_err(|e| format!("connect: {e:?}"))?;
    HealthClient::new(channel)
        .check(HealthCheckRequest { service: String::new() })
        .await
        .map(|_| ())
        .map_err(|s| format!("{s:?}"))
}

/// curl's answer for `/healthz`, or `None` (with a printed reason) when curl is not installed.
async fn curl(server: SocketAddr, ca: &Path, identity: Option<(&Path, &Path)>) -> Option<bool> {
    let mut cmd = tokio::process::Command::new("curl");
    cmd.args(["-sS", "--max-time", "5", "--cacert"]).arg(ca);
    cmd.arg("--resolve").arg(format!("localhost:{}:127.0.0.1", server.port()));
    if let Some((cert, key)) = identity {
        cmd.arg("--cert").arg(cert).arg("--key").arg(key);
    }
    cmd.arg(format!("https://localhost:{}/healthz", server.port()));
    match cmd.output().await {
        Err(e) => {
            eprintln!("curl not run ({e}); skipping the curl checks");
            None
        }
        Ok(out) => Some(out.status.success() && out.stdout == b"ok"),
    }
}

#[tokio::test]
async fn a_good_certificate_connects_and_another_ca_is_refused() {
    let dir = temp_dir();
    let (good, other) = (ca("versor test CA"), ca("some other CA"));
    let (cert, key) = leaf(&good, "versor");
    let tls = TlsConfig {
        cert: write(&dir, "server.pem", &cert),
        key: write(&dir, "server.key", &key),
        client_ca: None,
    };
    let ca_path = write(&dir, "ca.pem", &good.pem);
    let other_path = write(&dir, "other.pem", &other.pem);
    let server = start(tls).await;

    let answer =
        https_get(server.http_addr(), &good.pem, None).await.expect("HTTPS with the right CA");
    assert_eq!(answer, "h2 ok", "ALPN should pick HTTP/2");
    grpc_check(server.grpc_addr(), &good.pem, None).await.expect("gRPC over TLS with the right CA");
    assert!(https_get(server.http_addr(), &other.pem, None).await.is_err(), "a wrong CA must fail");
    assert!(
        grpc_check(server.grpc_addr(), &other.pem, None).await.is_err(),
        "a wrong CA must fail"
    );
    // Cleartext on a TLS port is refused too, not served.
    let plain = reqwest::Client::new().get(server.url("/healthz")).send().await;
    assert!(plain.is_err() || plain.unwrap().status() != 200);
    if let Some(ok) = curl(server.http_addr(), &ca_path, None).await {
        assert!(ok, "curl with --cacert must get ok");
        assert_eq!(
            curl(server.http_addr(), &other_path, None).await,
            Some(false),
            "curl, wrong CA"
        );
    }
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test]
async fn mtls_needs_a_client_certificate_from_the_client_ca() {
    let dir = temp_dir();
    let (server_ca, client_ca, stranger_ca) = (ca("server CA"), ca("client CA"), ca("stranger CA"));
    let (cert, key) = leaf(&server_ca, "versor");
    let (ccert, ckey) = leaf(&client_ca, "a client");
    let (scert, skey) = leaf(&stranger_ca, "a stranger");
    let tls = TlsConfig {
        cert: write(&dir, "server.pem", &cert),
        key: write(&dir, "server.key", &key),
        client_ca: Some(write(&dir, "client-ca.pem", &client_ca.pem)),
    };
    let ca_path = write(&dir, "ca.pem", &server_ca.pem);
    let (ccert_path, ckey_path) = (write(&dir, "c.pem", &ccert), write(&dir, "c.key", &ckey));
    let server = start(tls).await;

    let id = Some((ccert.as_str(), ckey.as_str()));
    https_get(server.http_addr(), &server_ca.pem, id)
        .await
        .expect("HTTPS with a client certificate");
    grpc_check(server.grpc_addr(), &server_ca.pem, id)
        .await
        .expect("gRPC with a client certificate");
    assert!(
        https_get(server.http_addr(), &server_ca.pem, None).await.is_err(),
        "no client cert: refused"
    );
    assert!(
        grpc_check(server.grpc_addr(), &server_ca.pem, None).await.is_err(),
        "no client cert: refused"
    );
    let stranger = Some((scert.as_str(), skey.as_str()));
    assert!(
        https_get(server.http_addr(), &server_ca.pem, stranger).await.is_err(),
        "other CA: refused"
    );
    assert!(
        grpc_check(server.grpc_addr(), &server_ca.pem, stranger).await.is_err(),
        "other CA: refused"
    );
    if let Some(ok) = curl(server.http_addr(), &ca_path, Some((&ccert_path, &ckey_path))).await {
        assert!(ok, "curl with --cert must get ok");
        assert_eq!(
            curl(server.http_addr(), &ca_path, None).await,
            Some(false),
            "curl without --cert"
        );
    }
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

/// Polls until `f` holds, for up to `limit`.
async fn eventually<F, Fut>(limit: Duration, mut f: F) -> bool
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = bool>,
{
    let start = Instant::now();
    while start.elapsed() < limit {
        if f().await {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    false
}

#[tokio::test]
async fn a_changed_certificate_file_is_served_without_a_restart() {
    let dir = temp_dir();
    let (old_ca, new_ca) = (ca("old CA"), ca("new CA"));
    let (cert, key) = leaf(&old_ca, "old");
    let tls = TlsConfig {
        cert: write(&dir, "server.pem", &cert),
        key: write(&dir, "server.key", &key),
        client_ca: None,
    };
    let server = start(tls).await;
    https_get(server.http_addr(), &old_ca.pem, None).await.expect("the first certificate");
    let (cert, key) = leaf(&new_ca, "new");
    write(&dir, "server.key", &key);
    write(&dir, "server.pem", &cert);
    let (addr, pem) = (server.http_addr(), new_ca.pem.clone());
    let served = eventually(Duration::from_secs(8), || {
        let pem = pem.clone();
        async move { https_get(addr, &pem, None).await.is_ok() }
    })
    .await;
    assert!(served, "the new certificate was not served within 8 s");
    assert!(https_get(server.http_addr(), &old_ca.pem, None).await.is_err(), "the old one is gone");
    grpc_check(server.grpc_addr(), &new_ca.pem, None).await.expect("gRPC serves the new one too");
    server.stop().await;
    let _ = std::fs::remove_dir_all(dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[allow(unsafe_code, reason = "signals to our own child: what std cannot send")]
async fn sighup_reloads_the_certificate_in_the_real_binary() {
    use std::io::{BufRead as _, BufReader};
    let dir = temp_dir();
    let (old_ca, new_ca) = (ca("old CA"), ca("new CA"));
    let (cert, key) = leaf(&old_ca, "old");
    let cert_path = write(&dir, "server.pem", &cert);
    let key_path = write(&dir, "server.key", &key);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_versor"))
        .args(["serve", "--http-addr", "127.0.0.1:0", "--grpc-addr", "127.0.0.1:0", "--log-json"])
        .arg("--tls-cert")
        .arg(&cert_path)
        .arg("--tls-key")
        .arg(&key_path)
        .env("RUST_LOG", "info")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let stderr = child.stderr.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stderr).lines().map_while(Result::ok) {
            let v: serde_json::Value = serde_json::from_str(&line).unwrap_or_default();
            if v["fields"]["message"] == "HTTPS listening" {
                let _ =
                    tx.send(v["fields"]["addr"].as_str().unwrap().parse::<SocketAddr>().unwrap());
            }
        }
    });
    let addr = rx.recv_timeout(Duration::from_secs(30)).expect("versor starts with TLS");
    https_get(addr, &old_ca.pem, None).await.expect("the first certificate");

    // New files with the old modification times: the file watch cannot see the change, so
    // only SIGHUP can load it.
    let stamp = |p: &Path| std::fs::metadata(p).unwrap().modified().unwrap();
    let (cert_time, key_time) = (stamp(&cert_path), stamp(&key_path));
    let (cert, key) = leaf(&new_ca, "new");
    for (path, time, text) in [(&cert_path, cert_time, &cert), (&key_path, key_time, &key)] {
        // Written aside, dated back, then renamed over: the watch never sees a new time.
        let aside = write(&dir, "aside", text);
        std::fs::File::options().write(true).open(&aside).unwrap().set_modified(time).unwrap();
        std::fs::rename(&aside, path).unwrap();
    }
    tokio::time::sleep(Duration::from_millis(2_500)).await;
    assert!(https_get(addr, &old_ca.pem, None).await.is_ok(), "reloaded without a signal");
    let pid = i32::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on our own child with a valid signal.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGHUP) }, 0);
    let pem = new_ca.pem.clone();
    let served = eventually(Duration::from_secs(5), || {
        let pem = pem.clone();
        async move { https_get(addr, &pem, None).await.is_ok() }
    })
    .await;
    // SAFETY: as above.
    unsafe { libc::kill(pid, libc::SIGTERM) };
    let _ = child.wait();
    assert!(served, "SIGHUP did not load the new certificate");
    let _ = std::fs::remove_dir_all(dir);
}
