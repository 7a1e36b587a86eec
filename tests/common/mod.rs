//! Shared by the integration tests: the corpus, and a real server on a loopback port.
#![allow(dead_code)]

use std::path::PathBuf;

use proptest::prelude::*;
use versor::Quaternion;
use versor::corpus::{self, Case};

/// The corpus as committed (not the copy embedded in the binary), so a test run sees edits.
pub fn cases() -> Vec<Case> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vectors");
    let cases = corpus::load_dir(&dir).expect("the corpus loads");
    assert!(!cases.is_empty(), "the corpus in {} is empty", dir.display());
    cases
}

/// Ids of vectors that are known to fail, each with the reason. A listed vector that passes is
/// an error too, so this list cannot go stale.
pub const KNOWN_GAPS: &[(&str, &str)] = &[];

/// Runs `answer` for every case and fails with the ids (and reasons) of every failure.
pub fn run_all(cases: &[Case], mut answer: impl FnMut(&Case) -> corpus::Answer) {
    let mut failures = Vec::new();
    let mut stale = Vec::new();
    for case in cases {
        let result = corpus::check(case, &answer(case));
        let gap = KNOWN_GAPS.iter().find(|(id, _)| *id == case.test.id);
        match (result, gap) {
            (Ok(()), Some((id, _))) => stale.push(id.to_string()),
            (Err(why), None) => failures.push(format!("{}: {why}", case.test.id)),
            _ => {}
        }
    }
    assert!(stale.is_empty(), "known gaps that now pass (remove them): {stale:?}");
    assert!(
        failures.is_empty(),
        "{} of {} vectors failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// max |a − b| over components, up to the sign of the quaternion (q and −q are one rotation).
pub fn diff_up_to_sign(a: Quaternion, b: Quaternion) -> f64 {
    let m = |s: f64| {
        (a.w - s * b.w)
            .abs()
            .max((a.x - s * b.x).abs())
            .max((a.y - s * b.y).abs())
            .max((a.z - s * b.z).abs())
    };
    m(1.0).min(m(-1.0))
}

/// The contract's canonical sign: w > 0, or where w = 0 the first non-zero of x, y, z positive.
pub fn is_canonical(q: Quaternion) -> bool {
    q.w > 0.0
        || (q.w == 0.0 && (q.x > 0.0 || (q.x == 0.0 && (q.y > 0.0 || (q.y == 0.0 && q.z > 0.0)))))
}

/// Any f64, weighted towards the troublesome ones.
pub fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => proptest::num::f64::ANY,
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(1e-310),
        1 => Just(f64::MAX),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE),
        2 => -10.0..10.0f64,
    ]
}
