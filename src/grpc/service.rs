//! `versor.v1.VersorService`: one generic adapter for every RPC ([`Versor::unary`]): convert
//! the request (`convert`), run the operation of the table, convert the answer back; a core
//! error becomes a status in one place ([`super::status`]).

use prost::Message as _;
use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::codegen::BoxStream;
use tonic::{Code, Request, Response, Status, Streaming};

use crate::error::{Error, ErrorCode};
use crate::ops::{Call, Encoding, Limits, op};
use crate::serving::compute::Compute;

use super::packed::Packed as _;
use super::pb::versor_service_server::VersorService;
use super::table::GrpcOp;
use super::{chunk_status, pb, status};

/// Response chunks of a `ConvertStream` computed ahead of the client reading them: enough to
/// overlap the client's sending with the server's converting, few enough to bound memory.
const STREAM_AHEAD: usize = 2;

/// The service implementation: the core's operations with the server's limits.
#[derive(Debug, Clone, Default)]
pub struct Versor {
    /// Passed to every core operation, so both front doors enforce the same limits.
    limits: Limits,
    /// The pool and memory budget, shared with the HTTP door: both doors admit and schedule
    /// calls in the same place ([`crate::serving::compute`]).
    compute: Compute,
}

impl Versor {
    #[must_use]
    pub fn new(limits: Limits) -> Self {
        Versor { limits, compute: Compute::default() }
    }

    /// The service admitting and scheduling its calls through `compute`.
    #[must_use]
    pub fn with_compute(limits: Limits, compute: Compute) -> Self {
        Versor { limits, compute }
    }

    /// Every unary RPC: protobuf request → core request → the operation, run where
    /// [`compute`] says → protobuf response; a core error becomes a status in one place.
    async fn unary<O: GrpcOp>(
        &self,
        request: Request<O::PbRequest>,
    ) -> Result<Response<O::PbResponse>, Status> {
        let message = request.into_inner();
        run::<O>(message, self.limits, &self.compute).await.map(Response::new).map_err(status)
    }
}

/// One call through the shared admission: the decoded request is charged to the budget at its
/// encoded size, and the response estimate is added by the operation before it computes. The
/// ticket is given back when the response message is handed to tonic to encode.
async fn run<O: GrpcOp>(
    message: O::PbRequest,
    limits: Limits,
    compute: &Compute,
) -> crate::Result<O::PbResponse> {
    let size = message.encoded_len();
    let ticket = compute.admit(size)?;
    let work = move |ticket: &mut crate::serving::compute::Ticket| {
        answer::<O>(message, Call::charged(&limits, ticket))
    };
    let ((resp, items), _ticket) = compute.run(ticket, &O::INFO, size, work).await?;
    if items > 0 {
        crate::observe::batch_items(crate::observe::Door::Grpc, O::INFO.name, items);
    }
    Ok(resp)
}

/// The door's work on one decoded message, within `call`'s limits and budget: the answer's
/// message and its item count. The fuzz targets (`crate::fuzzing`) run exactly this.
pub(crate) fn answer<O: GrpcOp>(
    mut message: O::PbRequest,
    call: Call<'_>,
) -> crate::Result<(O::PbResponse, usize)> {
    // Arrays sent as bytes (`data_le`, …) become the repeated fields the mapping reads, and
    // the answer goes back in the form the request came in.
    let as_bytes = message.unpack()?;
    let req: O::Request = message.try_into()?;
    // Every gRPC answer is protobuf: packed doubles, not JSON text.
    let mut call = call.answered_as(Encoding::Packed);
    let mut answer = O::run(req, &mut call).map(O::PbResponse::from)?;
    if as_bytes {
        answer.pack();
    }
    Ok((answer, call.items()))
}

/// One chunk of a `ConvertStream`: exactly a `Convert` call, or the status that ends the stream.
async fn convert_chunk(
    message: Result<Option<pb::ConvertStreamRequest>, Status>,
    index: usize,
    limits: Limits,
    compute: &Compute,
) -> Option<Result<pb::ConvertStreamResponse, Status>> {
    let chunk = match message {
        Ok(None) => return None,
        Ok(Some(pb::ConvertStreamRequest { chunk: Some(chunk) })) => chunk,
        Ok(Some(pb::ConvertStreamRequest { chunk: None })) => {
            let err = Error::new(ErrorCode::MalformedRequest, "missing field `chunk`").at("chunk");
            return Some(Err(chunk_status(err, index)));
        }
        // tonic refuses a message above the decoding limit with OUT_OF_RANGE: the contract
        // says RESOURCE_EXHAUSTED, batch_too_large, as for a unary call.
        Err(st) if st.code() == Code::OutOfRange => {
            let err = Error::new(ErrorCode::BatchTooLarge, st.message().to_owned());
            return Some(Err(chunk_status(err, index)));
        }
        // Bytes that are not a chunk's protobuf: malformed_request, naming the chunk.
        Err(st) => {
            return Some(Err(super::guard::unreadable(&st).map_or(st, |e| chunk_status(e, index))));
        }
    };
    let answer = run::<op::Convert>(chunk, limits, compute)
        .await
        .map(|resp| pb::ConvertStreamResponse { chunk: Some(resp) })
        .map_err(|e| chunk_status(e, index));
    Some(answer)
}

/// Each request chunk is converted on its own, exactly as a `Convert` call (no options are
/// carried from one chunk to the next), and answered by one response chunk, in order. The
/// first failing chunk ends the stream with its status (`chunk_status`: which chunk, which
/// item). Chunks are converted one after another, at most [`STREAM_AHEAD`] answers ahead of
/// the client.
fn convert_stream(
    mut inbound: Streaming<pb::ConvertStreamRequest>,
    limits: Limits,
    compute: Compute,
) -> BoxStream<pb::ConvertStreamResponse> {
    let (tx, rx) = mpsc::channel(STREAM_AHEAD);
    tokio::spawn(async move {
        for index in 0.. {
            let Some(answer) =
                convert_chunk(inbound.message().await, index, limits, &compute).await
            else {
                break;
            };
            let failed = answer.is_err();
            // The client hung up: nothing more to do.
            if tx.send(answer).await.is_err() || failed {
                break;
            }
        }
    });
    Box::pin(ReceiverStream::new(rx))
}

type R<T> = Result<Response<T>, Status>;

/// tonic's service trait, one method per RPC, each the generic [`Versor::unary`] of its
/// operation: written by the table, not by hand. `ConvertStream` is the one RPC that is not
/// an operation of its own (it is `convert`, chunked), so it is named here.
macro_rules! service {
    ($(($name:ident, $pascal:ident, $($rest:tt)*)),* $(,)?) => {
        paste::paste! {
            #[tonic::async_trait]
            impl VersorService for Versor {
                $(
                    async fn $name(
                        &self,
                        r: Request<pb::[<$pascal Request>]>,
                    ) -> R<pb::[<$pascal Response>]> {
                        self.unary::<op::$pascal>(r).await
                    }
                )*

                type ConvertStreamStream = BoxStream<pb::ConvertStreamResponse>;

                async fn convert_stream(
                    &self,
                    r: Request<Streaming<pb::ConvertStreamRequest>>,
                ) -> R<Self::ConvertStreamStream> {
                    Ok(Response::new(convert_stream(r.into_inner(), self.limits, self.compute.clone())))
                }
            }
        }
    };
}
crate::ops::op_table!(service);
