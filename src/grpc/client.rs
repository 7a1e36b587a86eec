//! Calling the gRPC door with a JSON request body: the corpus's `input` is read into the core's
//! request type exactly as the HTTP door reads it, converted to the protobuf message, sent, and
//! the answer converted back to the core's response type and then to JSON. Used by the gRPC
//! contract test and by `versor conformance --grpc`, so both speak to the server the same way.

use std::future::Future;
use std::pin::Pin;

use serde_json::Value;
use tonic::codegen::http::uri::PathAndQuery;
use tonic::transport::Channel;
use tonic_types::StatusExt;

use super::table::{GrpcOp, WithGrpcOp, with_grpc_op};
use crate::corpus::Answer;
use crate::ops;

/// A client of any versor gRPC server: the generic tonic client, as every RPC is reached
/// through the operation table (its path and message types) rather than a generated method.
pub type Client = tonic::client::Grpc<Channel>;

/// What came of sending one JSON body over gRPC.
#[derive(Debug, Clone)]
pub enum GrpcAnswer {
    /// The body cannot be expressed as a protobuf message at all (an unknown field, a string
    /// where a number goes, an array of the wrong length): the JSON reader refused it with this
    /// code before there was anything to send.
    JsonOnly(String),
    /// The server's answer: a JSON response body, or the error's `ErrorInfo.reason`.
    Answer(Answer),
    /// No usable answer (transport error, a status without ErrorInfo, a malformed message).
    Broken(String),
}

fn status_answer(st: &tonic::Status) -> GrpcAnswer {
    match st.get_details_error_info() {
        Some(info) => GrpcAnswer::Answer(Err(info.reason)),
        None => GrpcAnswer::Broken(format!(
            "gRPC status {:?} without ErrorInfo: {}",
            st.code(),
            st.message()
        )),
    }
}

fn json_answer<T: serde::Serialize>(resp: T) -> GrpcAnswer {
    match serde_json::to_value(resp) {
        Ok(v) => GrpcAnswer::Answer(Ok(v)),
        Err(e) => GrpcAnswer::Broken(format!("response not serialisable: {e}")),
    }
}

/// Connects to a gRPC server at `url` (`http://host:port`).
///
/// # Errors
/// When the address is not a URI or nothing answers there.
pub async fn connect(url: String) -> Result<Client, tonic::transport::Error> {
    let channel = tonic::transport::Endpoint::new(url)?.connect().await?;
    Ok(tonic::client::Grpc::new(channel))
}

/// Sends `input`, the JSON body of operation `op`, as the op's RPC.
pub async fn call(client: &mut Client, op: &str, input: &Value) -> GrpcAnswer {
    struct Call<'a> {
        client: &'a mut Client,
        input: &'a Value,
    }
    impl<'a> WithGrpcOp for Call<'a> {
        type Output = Pin<Box<dyn Future<Output = GrpcAnswer> + Send + 'a>>;
        fn visit<O: GrpcOp>(self) -> Self::Output {
            Box::pin(call_op::<O>(self.client, self.input))
        }
    }
    match with_grpc_op(op, Call { client, input }) {
        Some(answer) => answer.await,
        None => GrpcAnswer::Broken(format!("no operation {op:?}")),
    }
}

/// One unary call of operation `O`, through the same JSON reader as the HTTP door.
async fn call_op<O: GrpcOp>(client: &mut Client, input: &Value) -> GrpcAnswer {
    let req: O::Request = match ops::json::from_value(input) {
        Ok(req) => req,
        Err(e) => return GrpcAnswer::JsonOnly(e.code.as_str().to_string()),
    };
    if let Err(e) = client.ready().await {
        return GrpcAnswer::Broken(format!("the channel is not ready: {e}"));
    }
    let path = PathAndQuery::from_static(O::INFO.grpc_path);
    let codec = tonic_prost::ProstCodec::<O::PbRequest, O::PbResponse>::default();
    match client.unary(tonic::Request::new(O::PbRequest::from(req)), path, codec).await {
        Ok(resp) => match TryInto::<O::Response>::try_into(resp.into_inner()) {
            Ok(r) => json_answer(r),
            Err(e) => GrpcAnswer::Broken(format!("bad response message: {e:?}")),
        },
        Err(st) => status_answer(&st),
    }
}
