#!/usr/bin/env bash
# Builds the Rust adapters (nalgebra, glam, cgmath at the versions pinned in Cargo.toml and
# Cargo.lock) into ./target/release/versor-rust-adapters. Idempotent: cargo rebuilds nothing
# when nothing changed. Release, as programs ship these libraries (glam's debug-only asserts
# are then off). Needs cargo and crates.io (or a filled cargo cache).
set -euo pipefail
cd "$(dirname "$0")"
cargo build --release --locked --quiet
