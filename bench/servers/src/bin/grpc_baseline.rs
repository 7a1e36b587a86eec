//! The peer of versor's gRPC benchmark (`bench/grpc.sh`): the smallest tonic server that answers
//! `/versor.v1.VersorService/Multiply` (same proto, same generated messages) with the
//! `MultiplyResponse` versor gives for the benchmark's request, without converting, validating
//! or computing anything. It decodes the request like any tonic handler must. versor's RPCs/s
//! divided by this one's is the cost of everything versor does beyond tonic itself.
//!
//!     cargo run --release -p versor-bench --bin grpc_baseline -- 127.0.0.1:18091

use std::convert::Infallible;
use std::task::{Context, Poll};

use tonic::codegen::{Body, BoxFuture, StdError, http};
use tonic::server::{NamedService, UnaryService};
use tonic::{Request, Response, Status};

use versor::grpc::pb;

/// What versor answers for the benchmark's Multiply, (1 + i)(2 − 2√3 j).
fn answer() -> pb::MultiplyResponse {
    let s = -3.464_101_615_137_754_4;
    pb::MultiplyResponse { quaternion: Some(pb::Quaternion { w: 2.0, x: 2.0, y: s, z: s }) }
}

struct Fixed;

impl UnaryService<pb::MultiplyRequest> for Fixed {
    type Response = pb::MultiplyResponse;
    type Future = std::future::Ready<Result<Response<pb::MultiplyResponse>, Status>>;
    fn call(&mut self, _: Request<pb::MultiplyRequest>) -> Self::Future {
        std::future::ready(Ok(Response::new(answer())))
    }
}

/// The routing of a generated server, for one method; every other path is UNIMPLEMENTED.
#[derive(Clone)]
struct Baseline;

impl NamedService for Baseline {
    const NAME: &'static str = versor::grpc::SERVICE_NAME;
}

impl<B> tower::Service<http::Request<B>> for Baseline
where
    B: Body + Send + 'static,
    B::Error: Into<StdError> + Send + 'static,
{
    type Response = http::Response<tonic::body::Body>;
    type Error = Infallible;
    type Future = BoxFuture<Self::Response, Self::Error>;

    fn poll_ready(&mut self, _: &mut Context<'_>) -> Poll<Result<(), Infallible>> {
        Poll::Ready(Ok(()))
    }

    fn call(&mut self, req: http::Request<B>) -> Self::Future {
        if req.uri().path() == "/versor.v1.VersorService/Multiply" {
            Box::pin(async move {
                let mut grpc = tonic::server::Grpc::new(tonic_prost::ProstCodec::default());
                Ok(grpc.unary(Fixed, req).await)
            })
        } else {
            Box::pin(async {
                Ok(Status::unimplemented("baseline serves Multiply only").into_http())
            })
        }
    }
}

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let addr = std::env::args().nth(1).unwrap_or_else(|| "127.0.0.1:18091".to_string());
    let listener = tokio::net::TcpListener::bind(&addr).await?;
    let incoming = tonic::transport::server::TcpIncoming::from(listener).with_nodelay(Some(true));
    tonic::transport::Server::builder().add_service(Baseline).serve_with_incoming(incoming).await?;
    Ok(())
}
