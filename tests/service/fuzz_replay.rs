//! The fuzz targets' committed inputs, replayed without a fuzzing engine: every file of
//! `fuzz/corpus/{target}/` (the inputs the fuzzer kept) and `fuzz/regressions/{target}/` (each
//! crash it found, kept after the fix), and the seeds made from the vector corpus, through the
//! same function the fuzzer calls (`versor::fuzzing`). A broken promise panics there, with the
//! file named here. Also checks that fuzz/ has a target binary for exactly the targets listed.

use std::path::Path;

use versor::fuzzing::{TARGETS, seeds};

fn replay(target: &str, body: fn(&[u8]), dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let mut n = 0;
    for entry in entries {
        let path = entry.expect("a readable directory entry").path();
        let data = std::fs::read(&path).expect("a readable input file");
        let run = std::panic::catch_unwind(|| body(&data));
        assert!(run.is_ok(), "{target}: {} broke a promise (see the panic above)", path.display());
        n += 1;
    }
    n
}

#[test]
fn committed_inputs_and_seeds_keep_every_promise() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    for (target, body) in TARGETS {
        let seeds = seeds(target);
        assert!(!seeds.is_empty(), "{target}: no seeds");
        for (i, seed) in seeds.iter().enumerate() {
            let run = std::panic::catch_unwind(|| body(seed));
            assert!(run.is_ok(), "{target}: seed {i} broke a promise");
        }
        // The fuzzer's kept inputs are committed for every target: none replayed means the
        // folder moved, not that there is nothing to check.
        let kept = replay(target, *body, &root.join("corpus").join(target));
        assert!(kept > 0, "{target}: no committed inputs in fuzz/corpus/{target}/");
        replay(target, *body, &root.join("regressions").join(target));
    }
}

#[test]
fn fuzz_folder_has_exactly_the_listed_targets() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut files: Vec<String> = std::fs::read_dir(root.join("fuzz_targets"))
        .expect("fuzz/fuzz_targets")
        .map(|e| e.unwrap().file_name().to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    files.sort();
    let mut listed: Vec<String> = TARGETS.iter().map(|(n, _)| (*n).to_owned()).collect();
    listed.sort();
    assert_eq!(files, listed, "fuzz/fuzz_targets/ and versor::fuzzing::TARGETS differ");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).expect("fuzz/Cargo.toml");
    for name in &listed {
        let text = std::fs::read_to_string(root.join(format!("fuzz_targets/{name}.rs"))).unwrap();
        assert!(
            text.contains(&format!("versor::fuzzing::{name}(")),
            "{name}.rs calls another body"
        );
        assert!(manifest.contains(&format!("name = \"{name}\"")), "fuzz/Cargo.toml lacks {name}");
    }
}
