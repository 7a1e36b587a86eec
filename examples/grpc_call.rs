//! Calling versor's gRPC API from Rust with the tonic client generated from `proto/`. With no
//! argument it starts a versor server in this process on a free loopback port; give an
//! address (`http://127.0.0.1:50051`) to call a running server instead.
//!
//!     cargo run --example grpc_call
//!     cargo run --example grpc_call -- http://127.0.0.1:50051

use tonic_types::StatusExt as _;
use versor::grpc::pb;
use versor::grpc::pb::versor_service_client::VersorServiceClient;

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let addr = match std::env::args().nth(1) {
        Some(addr) => addr,
        None => start_server().await?,
    };
    let mut client = VersorServiceClient::connect(addr).await?;

    // The Hamilton product qa·qb of the lecture: qa = 1 + i, qb = 2 − 2√3 j. Quaternions are
    // sent whole: proto3 would read a missing component as 0.
    let qa = pb::Quaternion { w: 1.0, x: 1.0, y: 0.0, z: 0.0 };
    let qb = pb::Quaternion { w: 2.0, x: 0.0, y: -3.4641016151377544, z: 0.0 };
    let request = pb::MultiplyRequest { a: Some(qa), b: Some(qb) };
    let product = client.multiply(request).await?.into_inner().quaternion;
    println!("Multiply → {product:?}");

    // A zero quaternion as a rotation: INVALID_ARGUMENT, with the contract's code in ErrorInfo.
    let zero = pb::Quaternion { w: 0.0, x: 0.0, y: 0.0, z: 0.0 };
    let request = pb::ToMatrixRequest { q: Some(zero) };
    let status = client.to_matrix(request).await.unwrap_err();
    let reason = status.get_details_error_info().map(|info| info.reason);
    println!("ToMatrix (zero) → {:?}, reason {reason:?}", status.code());
    Ok(())
}

/// Starts versor (HTTP and gRPC) on 127.0.0.1 with OS-chosen ports; returns the gRPC address.
async fn start_server() -> std::io::Result<String> {
    let http = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let grpc = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let addr = format!("http://{}", grpc.local_addr()?);
    let config = versor::server::ServerConfig::default();
    tokio::spawn(versor::server::run(http, Some(grpc), config, std::future::pending()));
    Ok(addr)
}
