//! The metrics' memory does not grow with traffic when nobody scrapes `/metrics`. Its own test
//! binary, with one test, so that no other test's allocations move the process's resident
//! size while it is measured.
//!
//! The exporter's histograms, which versor used before, kept every observation until a scrape:
//! the million requests below grew the process by 52 MB.

use std::time::Duration;

use versor::observe::{self, Door, Record};

fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("Linux /proc");
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("statm");
    pages * 4096
}

fn record(i: u64) {
    observe::finish(&Record {
        door: if i.is_multiple_of(2) { Door::Http } else { Door::Grpc },
        op: "multiply",
        method: "POST",
        path: "/v1/multiply",
        status: 200,
        code: "ok",
        duration: Duration::from_nanos(20_000 + i % 1000),
        bytes_in: Some(96),
        bytes_out: Some(80),
        request_id: "0193f0a0-0000-7000-8000-000000000000",
        peer: None,
        trace: None,
    });
}

#[test]
fn a_million_unscraped_requests_leave_the_metrics_the_same_size() {
    // The series exist and the allocator has warmed up before the measurement starts.
    for i in 0..10_000 {
        record(i);
    }
    let before = resident_bytes();
    for i in 0..1_000_000 {
        record(i);
    }
    let grown = resident_bytes().saturating_sub(before);
    assert!(grown < 4 << 20, "1,000,000 requests grew the process by {grown} bytes");
    let text = observe::render();
    let count = r#"versor_request_duration_seconds_count{door="http",op="multiply"} "#;
    let line = text.lines().find(|l| l.starts_with(count)).expect("the duration series");
    assert_eq!(line[count.len()..].parse::<u64>().ok(), Some(505_000), "{line}");
}
