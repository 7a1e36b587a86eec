//! Calling the gRPC door with a JSON request body: the corpus's `input` is read into the core's
//! request type exactly as the HTTP door reads it, converted to the protobuf message, sent, and
//! the answer converted back to the core's response type and then to JSON. Used by the gRPC
//! contract test and by `versor conformance --grpc`, so both speak to the server the same way.

use serde_json::Value;
use tonic::transport::Channel;
use tonic_types::StatusExt;

use super::pb;
use super::pb::versor_service_client::VersorServiceClient;
use crate::corpus::Answer;
use crate::ops;

pub type Client = VersorServiceClient<Channel>;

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

macro_rules! client_dispatch {
    ($(($name:ident, $pascal:ident, $req:ident, $resp:ident, $family:ident, $summary:literal)),* $(,)?) => {
        paste::paste! {
            /// Sends `input`, the JSON body of operation `op`, as the op's RPC.
            pub async fn call(client: &mut Client, op: &str, input: &Value) -> GrpcAnswer {
                match op {
                    $(stringify!($name) => {
                        let req: ops::$req = match ops::json::from_value(input) {
                            Ok(req) => req,
                            Err(e) => return GrpcAnswer::JsonOnly(e.code.as_str().to_string()),
                        };
                        // `<_ as From>` spelled out: prost gives ConvertRequest a getter named `from`.
                        let message = <pb::[<$pascal Request>] as From<ops::$req>>::from(req);
                        match client.$name(message).await {
                            Ok(resp) => match ops::$resp::try_from(resp.into_inner()) {
                                Ok(r) => json_answer(r),
                                Err(e) => GrpcAnswer::Broken(format!("bad response message: {e:?}")),
                            },
                            Err(st) => status_answer(&st),
                        }
                    })*
                    other => GrpcAnswer::Broken(format!("no operation {other:?}")),
                }
            }
        }
    };
}
crate::for_each_op!(client_dispatch);
