//! Every vector of the corpus, run through the core's operation table (no transport).

use crate::common;
use versor::ops::{self, Limits};

#[test]
fn every_vector_passes_against_the_core() {
    let cases = common::cases();
    let limits = Limits::default();
    common::run_all(&cases, |case| {
        ops::call_json(&case.op, &case.test.input, &limits).map_err(|e| e.code.as_str().to_string())
    });
}

#[test]
fn every_operation_has_valid_and_invalid_vectors() {
    let cases = common::cases();
    for op in ops::OPS {
        let valid = cases.iter().filter(|c| c.op == op.name && c.test.result == "valid").count();
        let invalid =
            cases.iter().filter(|c| c.op == op.name && c.test.result == "invalid").count();
        assert!(valid > 0 && invalid > 0, "{}: {valid} valid, {invalid} invalid vectors", op.name);
    }
    for case in &cases {
        assert!(ops::op_info(&case.op).is_some(), "{}: unknown op {}", case.test.id, case.op);
    }
}

#[test]
fn embedded_corpus_matches_the_files() {
    let on_disk: Vec<String> = common::cases().into_iter().map(|c| c.test.id).collect();
    let embedded: Vec<String> = versor::corpus::load_embedded()
        .expect("embedded corpus")
        .into_iter()
        .map(|c| c.test.id)
        .collect();
    assert_eq!(on_disk, embedded, "the embedded corpus differs from vectors/: rebuild");
}
