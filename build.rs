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
        // The bytes twins of the batch arrays (`data_le`, …, the proto's only `bytes` fields)
        // as `Bytes`: a request's are then slices of the received message, not copies, and an
        // answer's are the answer's own numbers (10^6 matrices: 72 MB not copied on the way in).
        .bytes(".versor.v1")
        .build_server(true)
        .build_client(true)
        .emit_rerun_if_changed(false)
        .compile_fds(fds)?;
    git_commit();
    Ok(())
}

/// `VERSOR_GIT_COMMIT` for the `versor_build_info` metric (src/observe): the commit being built
/// when this is a git checkout and the variable is not already set (a container build can pass
/// it in). Outside git nothing is set and the metric says `unknown`.
fn git_commit() {
    println!("cargo:rerun-if-env-changed=VERSOR_GIT_COMMIT");
    if std::env::var_os("VERSOR_GIT_COMMIT").is_some() {
        return;
    }
    let git = |args: &[&str]| -> Option<String> {
        let out = std::process::Command::new("git").args(args).output().ok()?;
        out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    let Some(commit) = git(&["rev-parse", "--short=12", "HEAD"]) else { return };
    // Rebuilt when HEAD moves: HEAD itself (a checkout) and the branch it names (a commit).
    // A missing file (a packed ref) would make cargo rerun this every build, so only files.
    let head = git(&["rev-parse", "--git-path", "HEAD"]);
    let branch = git(&["rev-parse", "--symbolic-full-name", "HEAD"])
        .and_then(|r| git(&["rev-parse", "--git-path", &r]));
    for path in [head, branch].into_iter().flatten() {
        if std::path::Path::new(&path).is_file() {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    println!("cargo:rustc-env=VERSOR_GIT_COMMIT={commit}");
}
