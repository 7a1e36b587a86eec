//! Compiles `proto/` for the gRPC front door (`src/grpc`). No system `protoc`: protox parses
//! the protos in pure Rust, tonic-prost-build generates the messages, the server and the client,
//! and the encoded file descriptor set (with source info, so comments) is written beside them
//! for server reflection.

use std::path::PathBuf;

use protox::prost::Message as _;

const PROTOS: &[&str] = &["proto/versor/v1/versor.proto"];
const INCLUDES: &[&str] = &["proto"];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("cargo:rerun-if-changed=proto");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR")?);

    // Source info kept on purpose: reflection serves these bytes, and a reflection client
    // (grpcurl describe, an IDE) shows the proto's comments only if they are in them.
    let fds = protox::Compiler::new(INCLUDES)?
        .include_source_info(true)
        .include_imports(true)
        .open_files(PROTOS)?
        .file_descriptor_set();
    std::fs::write(out_dir.join("versor_descriptor.bin"), fds.encode_to_vec())?;

    tonic_prost_build::configure()
        .build_server(true)
        .build_client(true)
        .emit_rerun_if_changed(false)
        .compile_fds(fds)?;
    Ok(())
}
