//! Shared by the integration tests: the corpus, and a real server on a loopback port.
#![allow(dead_code)]

use std::path::PathBuf;

use versor::corpus::{self, Case};

pub(crate) mod server;

pub(crate) use server::Server;

/// The corpus as committed (not the copy embedded in the binary), so a test run sees edits.
pub(crate) fn cases() -> Vec<Case> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("vectors");
    let cases = corpus::load_dir(&dir).expect("the corpus loads");
    assert!(!cases.is_empty(), "the corpus in {} is empty", dir.display());
    cases
}

/// Ids of vectors that are known to fail, each with the reason. A listed vector that passes is
/// an error too, so this list cannot go stale.
pub(crate) const KNOWN_GAPS: &[(&str, &str)] = &[];

/// Runs `answer` for every case and fails with the ids (and reasons) of every failure.
pub(crate) fn run_all(cases: &[Case], mut answer: impl FnMut(&Case) -> corpus::Answer) {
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
