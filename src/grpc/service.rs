//! `versor.v1.VersorService`: one thin adapter per RPC. Each converts the request (`convert`),
//! calls the core operation of the same name in [`crate::ops`], and converts the answer back;
//! a core error becomes a status in one place ([`super::status`]).

use tonic::codegen::BoxStream;
use tonic::{Request, Response, Status, Streaming};

use crate::error::Error;
use crate::ops::{self, Limits};

use super::pb::versor_service_server::VersorService;
use super::{pb, status};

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
        let req = C::try_from(request.into_inner()).map_err(status)?;
        op(req, &self.limits).map(|resp| Response::new(Q::from(resp))).map_err(status)
    }
}

/// The batch operations belong to the batch engine, which `crate::ops` does not have yet.
fn batch_unimplemented(op: &str) -> Status {
    Status::unimplemented(format!(
        "{op} is not implemented yet: the batch engine has not landed in versor::ops"
    ))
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

    async fn convert(&self, _: Request<pb::ConvertRequest>) -> R<pb::ConvertResponse> {
        Err(batch_unimplemented("convert"))
    }

    type ConvertStreamStream = BoxStream<pb::ConvertStreamResponse>;

    async fn convert_stream(
        &self,
        _: Request<Streaming<pb::ConvertStreamRequest>>,
    ) -> R<Self::ConvertStreamStream> {
        Err(batch_unimplemented("convert"))
    }

    async fn rotate_vectors(
        &self,
        _: Request<pb::RotateVectorsRequest>,
    ) -> R<pb::RotateVectorsResponse> {
        Err(batch_unimplemented("rotate_vectors"))
    }
    async fn compose(&self, _: Request<pb::ComposeRequest>) -> R<pb::ComposeResponse> {
        Err(batch_unimplemented("compose"))
    }
}
