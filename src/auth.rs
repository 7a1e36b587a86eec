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

use std::path::Path;
use std::sync::Arc;

use sha2::{Digest as _, Sha256};
use subtle::ConstantTimeEq as _;

/// The accepted tokens' digests.
#[derive(Debug)]
pub struct Tokens {
    digests: Vec<[u8; 32]>,
}

impl Tokens {
    /// Reads a tokens file (see the module's documentation).
    ///
    /// # Errors
    /// The file cannot be read, a `sha256:` line is not 64 hex digits, or it holds no token.
    pub fn load(path: &Path) -> Result<Tokens, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the tokens file {}: {e}", path.display()))?;
        Tokens::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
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
        Ok(Tokens { digests })
    }

    /// Whether `token` is one of the accepted tokens. Every digest is compared, match or not.
    #[must_use]
    pub fn accepts(&self, token: &[u8]) -> bool {
        let presented: [u8; 32] = Sha256::digest(token).into();
        let mut found = subtle::Choice::from(0);
        for d in &self.digests {
            found |= d.ct_eq(&presented);
        }
        found.into()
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
}
