//! Calling the gRPC door with a JSON request body: the corpus's `input` is read into the core's
//! request type exactly as the HTTP door reads it, converted to the protobuf message, sent, and
//! the answer converted back to the core's response type and then to JSON. Used by the gRPC
//! contract test and by `versor conformance --grpc`, so both speak to the server the same way.
//!
//! A call the server provably never took up is sent again, at most [`MAX_ATTEMPTS`] times in
//! all: a stream the server refused by GOAWAY (its id above the last one the server says it
//! processed) or by `RST_STREAM(REFUSED_STREAM)`, and a request the connection closed on before
//! it was written (hyper's "canceled"). Those are what a proxy's connection limits produce
//! (nginx sends GOAWAY after `keepalive_requests`), and what grpcio and grpc-go retry unasked.
//! A call that may have reached the service is not retried: the connection broke with the
//! stream in flight (h2 reports that alike whether or not the answer had begun), a reset with
//! another reason, a timeout. Every operation is a pure function of its request, so a second
//! run would be harmless, but a lost answer is a fault of the server or of the path to it, and
//! a conformance run must show it, not hide a server that dies on one input behind a retry
//! that happens to reach another instance (docs/conformance.md, "Retries").

use std::error::Error as _;
use std::future::Future;
use std::pin::Pin;
use std::time::Duration;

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

/// The most times one call is sent: the first attempt and up to three retries.
pub const MAX_ATTEMPTS: u32 = 4;

/// Why a failed call is known never to have reached the service, or `None` if it may have:
/// the error chain under the status holds h2's or hyper's own account of the failure.
#[must_use]
pub fn never_processed(st: &tonic::Status) -> Option<&'static str> {
    let mut cause: Option<&(dyn std::error::Error + 'static)> = st.source();
    while let Some(e) = cause {
        if let Some(h2) = e.downcast_ref::<h2::Error>() {
            // h2 gives a remote GOAWAY's error only to the streams above its last stream id
            // (and to streams opened after it). With NO_ERROR, the graceful shutdown a proxy
            // sends, the streams at or below it go on to their answers; a GOAWAY with an error
            // code may end those too, with the same error, so it is not taken as a refusal.
            if h2.is_go_away() && h2.is_remote() && h2.reason() == Some(h2::Reason::NO_ERROR) {
                return Some("GOAWAY");
            }
            if h2.is_reset() && h2.is_remote() && h2.reason() == Some(h2::Reason::REFUSED_STREAM) {
                return Some("REFUSED_STREAM");
            }
        }
        if e.downcast_ref::<hyper::Error>().is_some_and(hyper::Error::is_canceled) {
            return Some("connection closed before the request was sent");
        }
        cause = e.source();
    }
    None
}

/// The pause before retry number `n` (1-based): none for the first, as a GOAWAY's refused
/// streams go straight to a new connection; then 10 and 40 ms, for a server that refuses
/// streams because it is busy.
fn backoff(n: u32) -> Duration {
    match n {
        0 | 1 => Duration::ZERO,
        n => Duration::from_millis(10 << (2 * (n - 2)).min(8)),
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

/// Sends `input`, the JSON body of operation `op`, as the op's RPC (retrying a refused call,
/// as the module says).
pub async fn call(client: &mut Client, op: &str, input: &Value) -> GrpcAnswer {
    call_counted(client, op, input).await.0
}

/// [`call`], and how many times the call was sent again.
pub async fn call_counted(client: &mut Client, op: &str, input: &Value) -> (GrpcAnswer, u32) {
    struct Call<'a> {
        client: &'a mut Client,
        input: &'a Value,
    }
    impl<'a> WithGrpcOp for Call<'a> {
        type Output = Pin<Box<dyn Future<Output = (GrpcAnswer, u32)> + Send + 'a>>;
        fn visit<O: GrpcOp>(self) -> Self::Output {
            Box::pin(call_op::<O>(self.client, self.input))
        }
    }
    match with_grpc_op(op, Call { client, input }) {
        Some(answer) => answer.await,
        None => (GrpcAnswer::Broken(format!("no operation {op:?}")), 0),
    }
}

/// One unary call of operation `O`, through the same JSON reader as the HTTP door.
async fn call_op<O: GrpcOp>(client: &mut Client, input: &Value) -> (GrpcAnswer, u32) {
    let req: O::Request = match ops::json::from_value(input) {
        Ok(req) => req,
        Err(e) => return (GrpcAnswer::JsonOnly(e.code.as_str().to_string()), 0),
    };
    let message = O::PbRequest::from(req);
    let mut retries = 0;
    loop {
        let last = retries + 1 >= MAX_ATTEMPTS;
        tokio::time::sleep(backoff(retries)).await;
        if let Err(e) = client.ready().await {
            // Not ready is before anything was sent: a new connection may be.
            if !last {
                retries += 1;
                continue;
            }
            return (GrpcAnswer::Broken(format!("the channel is not ready: {e}")), retries);
        }
        let path = PathAndQuery::from_static(O::INFO.grpc_path);
        let codec = tonic_prost::ProstCodec::<O::PbRequest, O::PbResponse>::default();
        let answer = match client.unary(tonic::Request::new(message.clone()), path, codec).await {
            Ok(resp) => match TryInto::<O::Response>::try_into(resp.into_inner()) {
                Ok(r) => json_answer(r),
                Err(e) => GrpcAnswer::Broken(format!("bad response message: {e:?}")),
            },
            Err(st) if !last && never_processed(&st).is_some() => {
                retries += 1;
                continue;
            }
            Err(st) => status_answer(&st),
        };
        return (answer, retries);
    }
}
