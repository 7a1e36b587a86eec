//! Request ids (the client's `x-request-id` when it is sane, else a fresh UUID v7) and the
//! W3C `traceparent` of a request.

use std::fmt::Write as _;

/// The longest client `x-request-id` that is kept.
pub const MAX_REQUEST_ID_LEN: usize = 128;

/// Whether a client's `x-request-id` is kept: 1 to [`MAX_REQUEST_ID_LEN`] characters, each an
/// ASCII letter, digit or one of `. _ : - / + =` (UUIDs, ULIDs, base64 and dotted ids pass; no
/// spaces, quotes or control characters that could forge log lines). Anything else is replaced.
#[must_use]
pub fn sane_request_id(id: &[u8]) -> bool {
    !id.is_empty()
        && id.len() <= MAX_REQUEST_ID_LEN
        && id.iter().all(|b| b.is_ascii_alphanumeric() || b".:_-/+=".contains(b))
}

/// A fresh request id: a UUID v7 (time-ordered, random in its low 74 bits), unique across
/// restarts and instances.
#[must_use]
pub fn new_request_id() -> axum::http::HeaderValue {
    let millis = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_millis()).unwrap_or(u64::MAX));
    let id = uuid::Builder::from_unix_timestamp_millis(millis, &id_random_bytes()).into_uuid();
    let mut buf = [0u8; uuid::fmt::Hyphenated::LENGTH];
    let text = id.hyphenated().encode_lower(&mut buf);
    axum::http::HeaderValue::from_str(text).expect("a UUID is a valid header value")
}

/// The random part of a request id, from a per-thread SplitMix64 seeded once from the OS:
/// `Uuid::now_v7` asks the kernel (getrandom) for every id, a syscall per request that showed
/// in the profile of the single-operation benchmark. Request ids need to be unique, not secret.
fn id_random_bytes() -> [u8; 10] {
    thread_local! {
        static STATE: std::cell::Cell<u64> = std::cell::Cell::new({
            let b = uuid::Uuid::new_v4().into_bytes();
            u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[8]])
        });
    }
    let next = || {
        STATE.with(|s| {
            let mut z = s.get().wrapping_add(0x9E37_79B9_7F4A_7C15);
            s.set(z);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        })
    };
    let (a, b) = (next().to_le_bytes(), next().to_le_bytes());
    [a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], b[0], b[1]]
}

/// The client's `x-request-id` when it is sane, else a fresh one.
#[must_use]
pub fn request_id(given: Option<&axum::http::HeaderValue>) -> axum::http::HeaderValue {
    match given {
        Some(v) if sane_request_id(v.as_bytes()) => v.clone(),
        _ => new_request_id(),
    }
}

/// A W3C `traceparent` (version 00): the caller's trace and span, and its flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TraceParent {
    pub trace_id: [u8; 16],
    pub parent_id: [u8; 8],
    pub flags: u8,
}

impl TraceParent {
    /// Parses `00-<32 hex>-<16 hex>-<2 hex>`; `None` for anything else, an all-zero trace or
    /// parent id included (the specification says to ignore such a header). A later version
    /// may add fields after a `-`, which are ignored.
    #[must_use]
    pub fn parse(value: &[u8]) -> Option<TraceParent> {
        if value.len() < 55 || (value.len() > 55 && value[55] != b'-') {
            return None;
        }
        let version = hex_byte(&value[0..2])?;
        if version == 0xff || (version == 0 && value.len() != 55) {
            return None;
        }
        if value[2] != b'-' || value[35] != b'-' || value[52] != b'-' {
            return None;
        }
        let mut trace_id = [0u8; 16];
        for (i, b) in trace_id.iter_mut().enumerate() {
            *b = hex_byte(&value[3 + 2 * i..5 + 2 * i])?;
        }
        let mut parent_id = [0u8; 8];
        for (i, b) in parent_id.iter_mut().enumerate() {
            *b = hex_byte(&value[36 + 2 * i..38 + 2 * i])?;
        }
        let flags = hex_byte(&value[53..55])?;
        if trace_id == [0; 16] || parent_id == [0; 8] {
            return None;
        }
        Some(TraceParent { trace_id, parent_id, flags })
    }

    /// The trace id as 32 lowercase hex digits, as it appears in the header and the log.
    #[must_use]
    pub fn trace_id_hex(&self) -> String {
        hex(&self.trace_id)
    }
}

/// The caller's trace context from a request's headers, when its `traceparent` is valid.
#[must_use]
pub fn trace_parent(headers: &axum::http::HeaderMap) -> Option<TraceParent> {
    // A `HeaderName` made once: looking up by `&str` parses the name on every request.
    static TRACEPARENT: axum::http::HeaderName = axum::http::HeaderName::from_static("traceparent");
    headers.get(&TRACEPARENT).and_then(|v| TraceParent::parse(v.as_bytes()))
}

fn hex_byte(two: &[u8]) -> Option<u8> {
    // Lowercase only: the specification forbids uppercase hex in traceparent.
    let digit = |c: u8| match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        _ => None,
    };
    Some(digit(two[0])? << 4 | digit(two[1])?)
}

fn hex(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        let _ = write!(s, "{b:02x}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_ids_are_kept_only_when_sane() {
        assert!(sane_request_id(b"0191f3a2-7c1e-7b4a-9f00-0123456789ab"));
        assert!(sane_request_id(b"01ARZ3NDEKTSV4RRFFQ69G5FAV"));
        assert!(sane_request_id(b"svc.a:42/x+y="));
        assert!(sane_request_id(&[b'a'; MAX_REQUEST_ID_LEN]));
        assert!(!sane_request_id(&[b'a'; MAX_REQUEST_ID_LEN + 1]));
        assert!(!sane_request_id(b""));
        assert!(!sane_request_id(b"two words"));
        assert!(!sane_request_id(b"a\"b"));
        assert!(!sane_request_id("é".as_bytes()));
        let given = axum::http::HeaderValue::from_static("abc");
        assert_eq!(request_id(Some(&given)), "abc");
        let long = axum::http::HeaderValue::from_str(&"x".repeat(8192)).unwrap();
        let replaced = request_id(Some(&long));
        assert_eq!(replaced.len(), 36);
        assert_ne!(new_request_id(), new_request_id());
    }

    #[test]
    fn traceparent_parses_as_the_specification_says() {
        let ok = b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01";
        let t = TraceParent::parse(ok).unwrap();
        assert_eq!(t.trace_id_hex(), "4bf92f3577b34da6a3ce929d0e0e4736");
        assert_eq!(t.parent_id, [0x00, 0xf0, 0x67, 0xaa, 0x0b, 0xa9, 0x02, 0xb7]);
        assert_eq!(t.flags, 1);
        for bad in [
            &b"00-00000000000000000000000000000000-00f067aa0ba902b7-01"[..],
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-0000000000000000-01",
            b"00-4BF92F3577B34DA6A3CE929D0E0E4736-00f067aa0ba902b7-01",
            b"ff-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01",
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-extra",
            b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7",
            b"",
        ] {
            assert!(TraceParent::parse(bad).is_none(), "{}", String::from_utf8_lossy(bad));
        }
        // A later version may carry more fields.
        let v1 = b"01-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01-what-ever";
        assert!(TraceParent::parse(v1).is_some());
    }
}
