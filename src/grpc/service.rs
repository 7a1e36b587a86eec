//! `versor.v1.VersorService`: one thin adapter per RPC. Each converts the request (`convert`),
//! calls the core operation of the same name in [`crate::ops`], and converts the answer back;
//! a core error becomes a status in one place ([`super::status`]).

use tokio::sync::mpsc;
use tokio_stream::wrappers::ReceiverStream;
use tonic::codegen::BoxStream;
use tonic::{Code, Request, Response, Status, Streaming};

use crate::error::{Error, ErrorCode};
use crate::ops::{self, Limits};

use super::pb::versor_service_server::VersorService;
use super::{chunk_status, pb, status};

/// Messages above this encoded size are converted and computed on the blocking pool, so one
/// large batch cannot stall the async workers that serve everyone else (the HTTP door's
/// threshold for bodies).
const BLOCKING_THRESHOLD: usize = 64 * 1024;

/// Response chunks of a `ConvertStream` computed ahead of the client reading them: enough to
/// overlap the client's sending with the server's converting, few enough to bound memory.
const STREAM_AHEAD: usize = 2;

/// The service implementation: the core's operations with the server's limits.
#[derive(Debug, Clone, Default)]
pub struct Versor {
    /// Passed to every core operation, so both front doors enforce the same limits.
    limits: Limits,
}

impl Versor {
    #[must_use]
    pub fn new(limits: Limits) -> Self {
        Versor { limits }
    }

    /// The whole of a unary RPC: prost request → core request → core op → prost response.
    fn call<P, C, R, Q>(
        &self,
        request: Request<P>,
        op: fn(C, &Limits) -> crate::Result<R>,
    ) -> Result<Response<Q>, Status>
    where
        C: TryFrom<P, Error = Error>,
        Q: From<R>,
    {
        run(request.into_inner(), op, &self.limits).map(Response::new).map_err(status)
    }

    /// [`Versor::call`] for the batch RPCs: a message above [`BLOCKING_THRESHOLD`] is handled
    /// on the blocking pool.
    async fn call_batch<P, C, R, Q>(
        &self,
        request: Request<P>,
        op: fn(C, &Limits) -> crate::Result<R>,
    ) -> Result<Response<Q>, Status>
    where
        P: prost::Message + Send + 'static,
        C: TryFrom<P, Error = Error> + 'static,
        R: 'static,
        Q: From<R> + Send + 'static,
    {
        run_sized(request.into_inner(), op, self.limits).await.map(Response::new).map_err(status)
    }
}

fn run<P, C, R, Q>(
    message: P,
    op: fn(C, &Limits) -> crate::Result<R>,
    limits: &Limits,
) -> crate::Result<Q>
where
    C: TryFrom<P, Error = Error>,
    Q: From<R>,
{
    op(C::try_from(message)?, limits).map(Q::from)
}

async fn run_sized<P, C, R, Q>(
    message: P,
    op: fn(C, &Limits) -> crate::Result<R>,
    limits: Limits,
) -> crate::Result<Q>
where
    P: prost::Message + Send + 'static,
    C: TryFrom<P, Error = Error> + 'static,
    R: 'static,
    Q: From<R> + Send + 'static,
{
    if message.encoded_len() <= BLOCKING_THRESHOLD {
        return run(message, op, &limits);
    }
    tokio::task::spawn_blocking(move || run(message, op, &limits)).await.unwrap_or_else(|e| {
        Err(Error::new(ErrorCode::MalformedRequest, format!("request could not be completed: {e}")))
    })
}

/// One chunk of a `ConvertStream`: exactly a `Convert` call, or the status that ends the stream.
async fn convert_chunk(
    message: Result<Option<pb::ConvertStreamRequest>, Status>,
    index: usize,
    limits: Limits,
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
        Err(st) => return Some(Err(st)),
    };
    let answer =
        run_sized::<_, ops::ConvertRequest, _, pb::ConvertResponse>(chunk, ops::convert, limits)
            .await
            .map(|resp| pb::ConvertStreamResponse { chunk: Some(resp) })
            .map_err(|e| chunk_status(e, index));
    Some(answer)
}

type R<T> = Result<Response<T>, Status>;

#[tonic::async_trait]
impl VersorService for Versor {
    async fn add(&self, r: Request<pb::AddRequest>) -> R<pb::AddResponse> {
        self.call(r, ops::add)
    }
    async fn subtract(&self, r: Request<pb::SubtractRequest>) -> R<pb::SubtractResponse> {
        self.call(r, ops::subtract)
    }
    async fn multiply(&self, r: Request<pb::MultiplyRequest>) -> R<pb::MultiplyResponse> {
        self.call(r, ops::multiply)
    }
    async fn conjugate(&self, r: Request<pb::ConjugateRequest>) -> R<pb::ConjugateResponse> {
        self.call(r, ops::conjugate)
    }
    async fn norm(&self, r: Request<pb::NormRequest>) -> R<pb::NormResponse> {
        self.call(r, ops::norm)
    }
    async fn normalize(&self, r: Request<pb::NormalizeRequest>) -> R<pb::NormalizeResponse> {
        self.call(r, ops::normalize)
    }
    async fn inverse(&self, r: Request<pb::InverseRequest>) -> R<pb::InverseResponse> {
        self.call(r, ops::inverse)
    }
    async fn divide_left(&self, r: Request<pb::DivideLeftRequest>) -> R<pb::DivideLeftResponse> {
        self.call(r, ops::divide_left)
    }
    async fn divide_right(&self, r: Request<pb::DivideRightRequest>) -> R<pb::DivideRightResponse> {
        self.call(r, ops::divide_right)
    }
    async fn dot(&self, r: Request<pb::DotRequest>) -> R<pb::DotResponse> {
        self.call(r, ops::dot)
    }
    async fn exp(&self, r: Request<pb::ExpRequest>) -> R<pb::ExpResponse> {
        self.call(r, ops::exp)
    }
    async fn log(&self, r: Request<pb::LogRequest>) -> R<pb::LogResponse> {
        self.call(r, ops::log)
    }
    async fn power(&self, r: Request<pb::PowerRequest>) -> R<pb::PowerResponse> {
        self.call(r, ops::power)
    }

    async fn rotate_vector(
        &self,
        r: Request<pb::RotateVectorRequest>,
    ) -> R<pb::RotateVectorResponse> {
        self.call(r, ops::rotate_vector)
    }
    async fn relative(&self, r: Request<pb::RelativeRequest>) -> R<pb::RelativeResponse> {
        self.call(r, ops::relative)
    }
    async fn angular_distance(
        &self,
        r: Request<pb::AngularDistanceRequest>,
    ) -> R<pb::AngularDistanceResponse> {
        self.call(r, ops::angular_distance)
    }
    async fn slerp(&self, r: Request<pb::SlerpRequest>) -> R<pb::SlerpResponse> {
        self.call(r, ops::slerp)
    }
    async fn mean(&self, r: Request<pb::MeanRequest>) -> R<pb::MeanResponse> {
        self.call(r, ops::mean)
    }
    async fn align_vectors(
        &self,
        r: Request<pb::AlignVectorsRequest>,
    ) -> R<pb::AlignVectorsResponse> {
        self.call(r, ops::align_vectors)
    }
    async fn random(&self, r: Request<pb::RandomRequest>) -> R<pb::RandomResponse> {
        self.call(r, ops::random)
    }

    async fn from_axis_angle(
        &self,
        r: Request<pb::FromAxisAngleRequest>,
    ) -> R<pb::FromAxisAngleResponse> {
        self.call(r, ops::from_axis_angle)
    }
    async fn to_axis_angle(
        &self,
        r: Request<pb::ToAxisAngleRequest>,
    ) -> R<pb::ToAxisAngleResponse> {
        self.call(r, ops::to_axis_angle)
    }
    async fn from_rotation_vector(
        &self,
        r: Request<pb::FromRotationVectorRequest>,
    ) -> R<pb::FromRotationVectorResponse> {
        self.call(r, ops::from_rotation_vector)
    }
    async fn to_rotation_vector(
        &self,
        r: Request<pb::ToRotationVectorRequest>,
    ) -> R<pb::ToRotationVectorResponse> {
        self.call(r, ops::to_rotation_vector)
    }
    async fn from_matrix(&self, r: Request<pb::FromMatrixRequest>) -> R<pb::FromMatrixResponse> {
        self.call(r, ops::from_matrix)
    }
    async fn to_matrix(&self, r: Request<pb::ToMatrixRequest>) -> R<pb::ToMatrixResponse> {
        self.call(r, ops::to_matrix)
    }
    async fn from_euler(&self, r: Request<pb::FromEulerRequest>) -> R<pb::FromEulerResponse> {
        self.call(r, ops::from_euler)
    }
    async fn to_euler(&self, r: Request<pb::ToEulerRequest>) -> R<pb::ToEulerResponse> {
        self.call(r, ops::to_euler)
    }
    async fn from_mrp(&self, r: Request<pb::FromMrpRequest>) -> R<pb::FromMrpResponse> {
        self.call(r, ops::from_mrp)
    }
    async fn to_mrp(&self, r: Request<pb::ToMrpRequest>) -> R<pb::ToMrpResponse> {
        self.call(r, ops::to_mrp)
    }

    async fn convert(&self, r: Request<pb::ConvertRequest>) -> R<pb::ConvertResponse> {
        self.call_batch(r, ops::convert).await
    }

    type ConvertStreamStream = BoxStream<pb::ConvertStreamResponse>;

    /// Each request chunk is converted on its own, exactly as a `Convert` call (no options are
    /// carried from one chunk to the next), and answered by one response chunk, in order. The
    /// first failing chunk ends the stream with its status (`chunk_status`: which chunk, which
    /// item). Chunks are converted one after another, at most [`STREAM_AHEAD`] answers ahead of
    /// the client.
    async fn convert_stream(
        &self,
        r: Request<Streaming<pb::ConvertStreamRequest>>,
    ) -> R<Self::ConvertStreamStream> {
        let mut inbound = r.into_inner();
        let limits = self.limits;
        let (tx, rx) = mpsc::channel(STREAM_AHEAD);
        tokio::spawn(async move {
            for index in 0.. {
                let Some(answer) = convert_chunk(inbound.message().await, index, limits).await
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
        Ok(Response::new(Box::pin(ReceiverStream::new(rx))))
    }

    async fn rotate_vectors(
        &self,
        r: Request<pb::RotateVectorsRequest>,
    ) -> R<pb::RotateVectorsResponse> {
        self.call_batch(r, ops::rotate_vectors).await
    }
    async fn compose(&self, r: Request<pb::ComposeRequest>) -> R<pb::ComposeResponse> {
        self.call_batch(r, ops::compose).await
    }
}
