//! Optional bearer-token authentication, the same on both doors: `versor serve
//! --auth-tokens-file FILE` and every request must carry `authorization: Bearer <token>` (HTTP
//! header or gRPC metadata) with one of the file's tokens. Health checks are exempt
//! (`/healthz`, `/readyz`, `grpc.health.v1.Health`), and `/metrics` with `--metrics-public`.
//!
//! The file holds one token per line; blank lines and lines starting with `#` are skipped. A
//! line `sha256:<64 hex digits>` is a token kept hashed: the file then does not reveal it.
//! Every token is held as its SHA-256 digest, and a presented token is hashed and compared
//! with every digest in constant time (`subtle`), so neither the comparison nor which token
//! matched shows in the answer's timing.
//!
//! The file is read again on SIGHUP and when its modification time changes (polled every
//! [`crate::tls::POLL_INTERVAL`]), as the TLS files are, so a token is added or revoked
//! without a restart. A reload that fails (the file gone, empty or malformed) keeps the tokens
//! in force and is logged at ERROR.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError, RwLock, Weak};
use std::time::SystemTime;

use sha2::{Digest as _, Sha256};
use subtle::ConstantTimeEq as _;

/// The accepted tokens' digests, and the file they were read from, if any.
#[derive(Debug)]
pub struct Tokens {
    digests: RwLock<Vec<[u8; 32]>>,
    file: Option<(PathBuf, Mutex<Option<SystemTime>>)>,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

impl Tokens {
    /// Reads a tokens file (see the module's documentation).
    ///
    /// # Errors
    /// The file cannot be read, a `sha256:` line is not 64 hex digits, or it holds no token.
    pub fn load(path: &Path) -> Result<Tokens, String> {
        let stamp = modified(path);
        let digests = read_digests(path)?;
        Ok(Tokens {
            digests: RwLock::new(digests),
            file: Some((path.to_owned(), Mutex::new(stamp))),
        })
    }

    /// Reads the file again (a no-op for tokens not read from a file); on failure the tokens in
    /// force are kept.
    ///
    /// # Errors
    /// As [`Tokens::load`].
    pub fn reload(&self) -> Result<(), String> {
        let Some((path, stamp)) = &self.file else { return Ok(()) };
        // Seen, whatever comes of it: a broken file is reported once, not on every poll.
        *stamp.lock().unwrap_or_else(PoisonError::into_inner) = modified(path);
        let digests = read_digests(path)?;
        let n = digests.len();
        *self.digests.write().unwrap_or_else(PoisonError::into_inner) = digests;
        tracing::info!(file = %path.display(), tokens = n, "tokens reloaded");
        Ok(())
    }

    fn changed(&self) -> bool {
        self.file.as_ref().is_some_and(|(path, stamp)| {
            *stamp.lock().unwrap_or_else(PoisonError::into_inner) != modified(path)
        })
    }

    /// Watches the file for changes and SIGHUP, until the last holder of the tokens is gone.
    /// Needs a tokio runtime.
    pub fn watch(tokens: &Arc<Tokens>) {
        if tokens.file.is_none() {
            return;
        }
        tokio::spawn(watch(Arc::downgrade(tokens)));
    }

    /// Tokens from the text of a tokens file.
    ///
    /// # Errors
    /// As [`Tokens::load`].
    pub fn parse(text: &str) -> Result<Tokens, String> {
        let mut digests = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            if let Some(hex) = line.strip_prefix("sha256:") {
                digests.push(parse_digest(hex).ok_or_else(|| {
                    format!("line {}: sha256: must be followed by 64 hex digits", n + 1)
                })?);
            } else {
                digests.push(Sha256::digest(line.as_bytes()).into());
            }
        }
        if digests.is_empty() {
            return Err("no token in the file".to_owned());
        }
        Ok(Tokens { digests: RwLock::new(digests), file: None })
    }

    /// Whether `token` is one of the accepted tokens. Every digest is compared, match or not.
    #[must_use]
    pub fn accepts(&self, token: &[u8]) -> bool {
        let presented: [u8; 32] = Sha256::digest(token).into();
        let mut found = subtle::Choice::from(0);
        for d in self.digests.read().unwrap_or_else(PoisonError::into_inner).iter() {
            found |= d.ct_eq(&presented);
        }
        found.into()
    }
}

fn read_digests(path: &Path) -> Result<Vec<[u8; 32]>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the tokens file {}: {e}", path.display()))?;
    let tokens = Tokens::parse(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(tokens.digests.into_inner().unwrap_or_else(PoisonError::into_inner))
}

async fn watch(tokens: Weak<Tokens>) {
    let mut trigger = crate::tls::ReloadTrigger::new();
    loop {
        let forced = trigger.next().await;
        let Some(tokens) = tokens.upgrade() else { return };
        if (forced || tokens.changed())
            && let Err(e) = tokens.reload()
        {
            tracing::error!("tokens reload failed, keeping the tokens in force: {e}");
        }
    }
}

fn parse_digest(hex: &str) -> Option<[u8; 32]> {
    let hex = hex.as_bytes();
    if hex.len() != 64 {
        return None;
    }
    let mut out = [0u8; 32];
    for (i, b) in out.iter_mut().enumerate() {
        let s = std::str::from_utf8(&hex[2 * i..2 * i + 2]).ok()?;
        *b = u8::from_str_radix(s, 16).ok()?;
    }
    Some(out)
}

/// Authentication settings of a door: off (the default) or a set of tokens.
#[derive(Debug, Clone, Default)]
pub struct Auth {
    pub tokens: Option<Arc<Tokens>>,
    /// `/metrics` answers without a token.
    pub metrics_public: bool,
}

/// Why a request was refused.
pub const UNAUTHENTICATED_DETAIL: &str =
    "this server requires a bearer token: send authorization: Bearer <token>";

impl Auth {
    /// Whether a request with this `authorization` value may pass. Always when authentication
    /// is off.
    #[must_use]
    pub fn allows(&self, authorization: Option<&[u8]>) -> bool {
        let Some(tokens) = &self.tokens else { return true };
        let Some(value) = authorization else { return false };
        // The scheme is case-insensitive (RFC 9110); one space after it.
        if value.len() < 7 || !value[..7].eq_ignore_ascii_case(b"bearer ") {
            return false;
        }
        tokens.accepts(value[7..].trim_ascii())
    }

    /// Whether authentication is on.
    #[must_use]
    pub fn enabled(&self) -> bool {
        self.tokens.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_and_hashed_tokens_are_accepted_and_nothing_else() {
        // sha256("s3cret-two")
        let hashed: String =
            Sha256::digest(b"s3cret-two").iter().map(|b| format!("{b:02x}")).collect();
        let text = format!("# ops team\ns3cret-one\n\nsha256:{hashed}\n");
        let auth =
            Auth { tokens: Some(Arc::new(Tokens::parse(&text).unwrap())), ..Auth::default() };
        assert!(auth.allows(Some(b"Bearer s3cret-one")));
        assert!(auth.allows(Some(b"bearer s3cret-two")));
        assert!(!auth.allows(Some(b"Bearer s3cret-on")));
        assert!(!auth.allows(Some(b"Bearer sha256:".as_slice())));
        assert!(!auth.allows(Some(b"Basic s3cret-one")));
        assert!(!auth.allows(Some(b"s3cret-one")));
        assert!(!auth.allows(None));
        assert!(Auth::default().allows(None));
        assert!(Tokens::parse("# nothing\n\n").is_err());
        assert!(Tokens::parse("sha256:abcd").is_err());
    }

    #[test]
    fn a_reload_takes_the_files_new_tokens_and_a_broken_file_keeps_the_old() {
        let dir = std::env::temp_dir().join(format!("versor-tokens-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("tokens");
        std::fs::write(&path, "old-token\n").unwrap();
        let tokens = Tokens::load(&path).unwrap();
        assert!(tokens.accepts(b"old-token"));
        std::fs::write(&path, "new-token\n").unwrap();
        tokens.reload().unwrap();
        assert!(tokens.accepts(b"new-token") && !tokens.accepts(b"old-token"));
        std::fs::write(&path, "# revoked all\n").unwrap();
        assert!(tokens.reload().is_err());
        assert!(tokens.accepts(b"new-token"), "a failed reload keeps the tokens in force");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
