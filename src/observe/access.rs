//! The access line, formatted by hand for the binary's log writer.
//!
//! Through `tracing`'s formatter an access line cost about 3 µs of the ~26 µs of server CPU a
//! small request takes (each of its dozen fields goes through a visitor and `Debug`, the
//! timestamp through a calendar conversion, the level through the colour code even with
//! colours off). The binary instead installs a [`Sink`] ([`super::set_access_sink`]): the line
//! is written into a per-thread buffer here, in the same shape the formatter would give it
//! (text or JSON), and handed to the same non-blocking writer as every other line. Without a
//! sink (the library embedded in a program with its own subscriber, the tests) the line stays a
//! `tracing` event, so that program's subscriber sees it.

use std::net::SocketAddr;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use super::Record;
use super::record::Bounded;

/// Writes one whole line.
pub type WriteLine = dyn Fn(&[u8]) + Send + Sync;

/// Where hand-formatted access lines go: the binary's log writer, one call per whole line.
pub struct Sink {
    /// JSON lines (`--log-json`) instead of text.
    pub json: bool,
    pub write: Box<WriteLine>,
}

/// Appends `r`'s access line (ending in a newline) to `out`, as of `now`.
pub fn format(out: &mut String, r: &Record<'_>, json: bool, now: SystemTime) {
    let since = now.duration_since(UNIX_EPOCH).unwrap_or_default();
    if json {
        out.push_str("{\"timestamp\":\"");
        timestamp(out, since);
        out.push_str("\",\"level\":\"INFO\",\"fields\":{\"message\":\"request\"");
    } else {
        timestamp(out, since);
        out.push_str("  INFO versor::access: request");
    }
    let mut f = Fields { out, json };
    f.text("door", r.door.as_str());
    f.text("method", r.method);
    // The path is client text: at most 256 characters, and escaped like every string.
    if r.path.len() <= 256 {
        f.text("path", r.path);
    } else {
        f.text("path", &Bounded(r.path).to_string());
    }
    f.number("status", u64::from(r.status));
    f.text("code", r.code);
    f.key("duration_ms");
    millis(f.out, r.duration);
    if let Some(n) = r.bytes_in {
        f.number("bytes_in", n);
    }
    if let Some(n) = r.bytes_out {
        f.number("bytes_out", n);
    }
    f.text("request_id", r.request_id);
    if let Some(peer) = r.peer {
        f.key("peer");
        if f.json {
            f.out.push('"');
        }
        socket_addr(f.out, peer);
        if f.json {
            f.out.push('"');
        }
    }
    if let Some(t) = r.trace {
        f.text("trace_id", &t.trace_id_hex());
    }
    if json {
        out.push_str("},\"target\":\"versor::access\"}");
    }
    out.push('\n');
}

struct Fields<'a> {
    out: &'a mut String,
    json: bool,
}

impl Fields<'_> {
    fn key(&mut self, k: &str) {
        if self.json {
            self.out.push_str(",\"");
            self.out.push_str(k);
            self.out.push_str("\":");
        } else {
            self.out.push(' ');
            self.out.push_str(k);
            self.out.push('=');
        }
    }

    fn number(&mut self, k: &str, n: u64) {
        self.key(k);
        push_u64(self.out, n);
    }

    /// A quoted string, escaped so that no client text can end the field or the line: JSON's
    /// escapes, which read the same in the text form.
    fn text(&mut self, k: &str, v: &str) {
        self.key(k);
        self.out.push('"');
        if !v.bytes().any(|b| b < 0x20 || b == b'"' || b == b'\\' || b == 0x7f) {
            self.out.push_str(v);
            self.out.push('"');
            return;
        }
        for c in v.chars() {
            match c {
                '"' => self.out.push_str("\\\""),
                '\\' => self.out.push_str("\\\\"),
                '\n' => self.out.push_str("\\n"),
                '\r' => self.out.push_str("\\r"),
                '\t' => self.out.push_str("\\t"),
                c if u32::from(c) < 0x20 || c == '\u{7f}' => {
                    let n = u32::from(c);
                    self.out.push_str("\\u00");
                    self.out.push(HEX[(n >> 4) as usize] as char);
                    self.out.push(HEX[(n & 15) as usize] as char);
                }
                c => self.out.push(c),
            }
        }
        self.out.push('"');
    }
}

const HEX: &[u8; 16] = b"0123456789abcdef";

fn push_u64(out: &mut String, mut n: u64) {
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    loop {
        i -= 1;
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    // The digits are ASCII.
    out.push_str(std::str::from_utf8(&buf[i..]).unwrap_or("0"));
}

/// `n` as exactly `width` digits, zero-padded (`n` < 10^width).
fn push_padded(out: &mut String, n: u64, width: usize) {
    let mut buf = [b'0'; 20];
    let mut n = n;
    for i in (0..width).rev() {
        buf[i] = b'0' + (n % 10) as u8;
        n /= 10;
    }
    out.push_str(std::str::from_utf8(&buf[..width]).unwrap_or(""));
}

/// A duration in milliseconds with up to six decimals (nanoseconds), trailing zeros dropped
/// but one decimal kept: `0.003487`, `12.5`, `3.0`.
fn millis(out: &mut String, d: Duration) {
    let ns = u64::try_from(d.as_nanos()).unwrap_or(u64::MAX);
    push_u64(out, ns / 1_000_000);
    out.push('.');
    let mut frac = ns % 1_000_000;
    let mut width = 6;
    while width > 1 && frac % 10 == 0 {
        frac /= 10;
        width -= 1;
    }
    push_padded(out, frac, width);
}

fn socket_addr(out: &mut String, a: SocketAddr) {
    match a {
        SocketAddr::V4(v4) => {
            for (i, o) in v4.ip().octets().iter().enumerate() {
                if i > 0 {
                    out.push('.');
                }
                push_u64(out, u64::from(*o));
            }
            out.push(':');
            push_u64(out, u64::from(v4.port()));
        }
        SocketAddr::V6(_) => {
            use std::fmt::Write as _;
            let _ = write!(out, "{a}");
        }
    }
}

/// RFC 3339 in UTC with microseconds (`2026-12-17T22:55:25.210958Z`), as the formatter writes
/// the other lines. The calendar date is worked out once per second per thread.
fn timestamp(out: &mut String, since_epoch: Duration) {
    use std::cell::Cell;
    thread_local! {
        static DAY: Cell<(u64, [u8; 19])> = const { Cell::new((u64::MAX, [0; 19])) };
    }
    let secs = since_epoch.as_secs();
    let (cached, mut text) = DAY.get();
    if cached != secs {
        text = date_time(secs);
        DAY.set((secs, text));
    }
    out.push_str(std::str::from_utf8(&text).unwrap_or("1970-01-01T00:00:00"));
    out.push('.');
    push_padded(out, u64::from(since_epoch.subsec_micros()), 6);
    out.push('Z');
}

/// `YYYY-MM-DDTHH:MM:SS` of a count of seconds since 1970-01-01T00:00:00Z.
fn date_time(secs: u64) -> [u8; 19] {
    let days = secs / 86_400;
    let rem = secs % 86_400;
    let (y, m, d) = civil_date(days);
    let mut s = String::with_capacity(19);
    push_padded(&mut s, y, 4);
    s.push('-');
    push_padded(&mut s, m, 2);
    s.push('-');
    push_padded(&mut s, d, 2);
    s.push('T');
    push_padded(&mut s, rem / 3600, 2);
    s.push(':');
    push_padded(&mut s, rem % 3600 / 60, 2);
    s.push(':');
    push_padded(&mut s, rem % 60, 2);
    let mut out = [0u8; 19];
    out.copy_from_slice(&s.as_bytes()[..19]);
    out
}

/// The proleptic Gregorian (year, month, day) of a day count since 1970-01-01, by whole
/// 400-year eras (146,097 days each) counted from 0000-03-01, so that the leap day ends a year.
fn civil_date(days: u64) -> (u64, u64, u64) {
    // 719,468 days from 0000-03-01 to 1970-01-01.
    let z = days + 719_468;
    let era = z / 146_097;
    let doe = z % 146_097; // day of the era, 0..146096
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // year of the era
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // day of the year from 1 March
    let mp = (5 * doy + 2) / 153; // month from March, 0..11
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = era * 400 + yoe + u64::from(m <= 2);
    (y, m, d)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::{Door, TraceParent};

    fn at(secs: u64, micros: u32) -> SystemTime {
        UNIX_EPOCH + Duration::new(secs, micros * 1000)
    }

    fn record<'a>(trace: Option<&'a TraceParent>) -> Record<'a> {
        Record {
            door: Door::Http,
            op: "multiply",
            method: "POST",
            path: "/v1/multiply",
            status: 200,
            code: "ok",
            duration: Duration::from_nanos(3_487),
            bytes_in: Some(96),
            bytes_out: Some(80),
            request_id: "01a28637-ac1a-7478-9bb0-caec005b4e5d",
            peer: Some("127.0.0.1:45622".parse().unwrap()),
            trace,
        }
    }

    // Expected dates from Python's `datetime.fromtimestamp(s, timezone.utc)`.
    #[test]
    fn timestamps_are_utc_calendar_dates() {
        let cases = [
            (0, "1970-01-01T00:00:00"),
            (951_782_400, "2000-02-29T00:00:00"),
            (951_868_799, "2000-02-29T23:59:59"),
            (1_709_251_199, "2024-02-29T23:59:59"),
            (1_797_548_125, "2026-12-17T22:55:25"),
            (4_107_542_400, "2100-03-01T00:00:00"),
            (253_402_300_799, "9999-12-31T23:59:59"),
        ];
        for (secs, want) in cases {
            assert_eq!(std::str::from_utf8(&date_time(secs)).unwrap(), want, "{secs}");
        }
        let mut s = String::new();
        timestamp(&mut s, Duration::new(1_797_548_125, 210_958_999));
        assert_eq!(s, "2026-12-17T22:55:25.210958Z");
    }

    #[test]
    fn durations_are_milliseconds_to_the_nanosecond() {
        for (ns, want) in [
            (3_487, "0.003487"),
            (0, "0.0"),
            (12_500_000, "12.5"),
            (3_000_000, "3.0"),
            (1_000_000_001, "1000.000001"),
        ] {
            let mut s = String::new();
            millis(&mut s, Duration::from_nanos(ns));
            assert_eq!(s, want);
        }
    }

    #[test]
    fn the_text_line_has_the_formatter_s_shape() {
        let mut s = String::new();
        format(&mut s, &record(None), false, at(1_797_548_125, 210_958));
        assert_eq!(
            s,
            "2026-12-17T22:55:25.210958Z  INFO versor::access: request door=\"http\" \
             method=\"POST\" path=\"/v1/multiply\" status=200 code=\"ok\" duration_ms=0.003487 \
             bytes_in=96 bytes_out=80 request_id=\"01a28637-ac1a-7478-9bb0-caec005b4e5d\" \
             peer=127.0.0.1:45622\n"
        );
    }

    #[test]
    fn the_json_line_parses_with_every_field() {
        let trace =
            TraceParent::parse(b"00-4bf92f3577b34da6a3ce929d0e0e4736-00f067aa0ba902b7-01").unwrap();
        let mut r = record(Some(&trace));
        r.bytes_out = None;
        r.peer = Some("[::1]:8080".parse().unwrap());
        let path = "/v1/x\"y\\z\n\u{1}é";
        r.path = path;
        let mut s = String::new();
        format(&mut s, &r, true, at(1_797_548_125, 7));
        assert!(s.ends_with("}\n") && s.matches('\n').count() == 1, "{s}");
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["timestamp"], "2026-12-17T22:55:25.000007Z");
        assert_eq!(v["level"], "INFO");
        assert_eq!(v["target"], "versor::access");
        let f = &v["fields"];
        assert_eq!(f["message"], "request");
        assert_eq!(f["door"], "http");
        assert_eq!(f["path"], path);
        assert_eq!(f["status"], 200);
        assert_eq!(f["duration_ms"], 0.003_487);
        assert_eq!(f["bytes_in"], 96);
        assert!(f.get("bytes_out").is_none());
        assert_eq!(f["peer"], "[::1]:8080");
        assert_eq!(f["trace_id"], "4bf92f3577b34da6a3ce929d0e0e4736");
    }

    #[test]
    fn a_long_path_is_cut_to_256_characters() {
        let long = "/".repeat(1000);
        let mut r = record(None);
        r.path = &long;
        let mut s = String::new();
        format(&mut s, &r, true, at(0, 0));
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["fields"]["path"].as_str().unwrap(), format!("{}…", "/".repeat(256)));
    }
}
