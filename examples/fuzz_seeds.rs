//! Writes the fuzz targets' seeds (made from the vector corpus by `versor::fuzzing::seeds`) into
//! `fuzz/corpus/{target}/seed-{n}`: `cargo run --example fuzz_seeds`, before a first fuzzing
//! run. The fuzzer then keeps what it finds beside them.

use std::path::Path;

fn main() -> std::io::Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
    for (target, _) in versor::fuzzing::TARGETS {
        let dir = root.join(target);
        std::fs::create_dir_all(&dir)?;
        let seeds = versor::fuzzing::seeds(target);
        for (i, seed) in seeds.iter().enumerate() {
            std::fs::write(dir.join(format!("seed-{i:04}")), seed)?;
        }
        println!("{target}: {} seeds in {}", seeds.len(), dir.display());
    }
    Ok(())
}
