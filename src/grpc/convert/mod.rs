//! Mechanical conversions between the generated `pb` messages and the core's request and
//! response types (`crate::ops`). Nothing is checked here except what the proto cannot say: a
//! required message field that is absent is `malformed_request` naming the field. Numbers pass
//! through untouched (NaN included); the core refuses what it must.
//!
//! Both directions are provided: `pb` request → core request and core response → `pb` response
//! for the server, and the reverse for clients and the corpus test, which speak JSON-shaped core
//! types and need the gRPC messages.
//!
//! Shapes: the JSON 3-vector `[x, y, z]` is `Vector3 {x, y, z}`, the row-major nested matrix is
//! `Matrix3 {r00 .. r22}`, Euler angles `[a, b, c]` are `EulerAngles {first, second, third}`.
//! proto3 cannot tell an empty repeated field from an absent one, so empty `weights` means absent.

use crate::error::{Error, ErrorCode, Result};
use crate::ops::batch::{RepresentationName, WireLayout};
use crate::ops::wire::WireQuaternion;
use crate::ops::{
    AlignVectorsRequest, AlignVectorsResponse, AngleResponse, AngularDistanceRequest,
    AxisAngleResponse, DotResponse, EulerResponse, FromAxisAngleRequest, FromEulerRequest,
    FromMatrixRequest, FromMrpRequest, FromRotationVectorRequest, MatrixResponse, MeanRequest,
    MeanResponse, MrpResponse, NormResponse, PairRequest, PowerRequest, QuaternionDegreesRequest,
    QuaternionRequest, QuaternionResponse, QuaternionsResponse, RandomRequest, RotateVectorRequest,
    RotationVectorResponse, SlerpRequest, ToEulerRequest, VectorResponse,
};
use crate::ops::{
    AnglesBatchResponse, AngularDistanceBatchRequest, ApproxEqualBatchRequest,
    ApproxEqualBatchResponse, MagnitudeBatchRequest, MeanBatchRequest, PowerBatchRequest,
    QuaternionsBatchRequest, QuaternionsBatchResponse, RelativeBatchRequest, SlerpBatchRequest,
};
use crate::ops::{
    AngularVelocityRequest, AngularVelocityResponse, ApproxEqualRequest, ApproxEqualResponse,
    FromDavenportRequest, IntegrateRequest, InterpolateRequest, QuaternionDerivativeRequest,
    ToDavenportRequest, WireFrame,
};
use crate::ops::{
    ComposeRequest, ComposeResponse, ConvertRequest, ConvertResponse, RotateVectorsRequest,
    RotateVectorsResponse,
};
use crate::ops::{IdentityRequest, SplineRequest, SplineResponse};
use crate::rotation::{Mat3, Vec3};

use super::pb;

mod kind;

/// An absent required message field: the gRPC twin of a missing JSON field.
fn required<T>(value: Option<T>, field: &str) -> Result<T> {
    value.ok_or_else(|| {
        Error::new(ErrorCode::MalformedRequest, format!("missing field `{field}`")).at(field)
    })
}

// ---------------------------------------------------------------------------------------------
// Shapes.

impl From<pb::Quaternion> for WireQuaternion {
    fn from(q: pb::Quaternion) -> Self {
        WireQuaternion { w: q.w, x: q.x, y: q.y, z: q.z }
    }
}

impl From<WireQuaternion> for pb::Quaternion {
    fn from(q: WireQuaternion) -> Self {
        pb::Quaternion { w: q.w, x: q.x, y: q.y, z: q.z }
    }
}

impl From<pb::Vector3> for Vec3 {
    fn from(v: pb::Vector3) -> Self {
        [v.x, v.y, v.z]
    }
}

impl From<Vec3> for pb::Vector3 {
    fn from([x, y, z]: Vec3) -> Self {
        pb::Vector3 { x, y, z }
    }
}

impl From<pb::Matrix3> for Mat3 {
    fn from(m: pb::Matrix3) -> Self {
        [[m.r00, m.r01, m.r02], [m.r10, m.r11, m.r12], [m.r20, m.r21, m.r22]]
    }
}

impl From<Mat3> for pb::Matrix3 {
    fn from([[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]: Mat3) -> Self {
        pb::Matrix3 { r00, r01, r02, r10, r11, r12, r20, r21, r22 }
    }
}

impl From<pb::EulerAngles> for Vec3 {
    fn from(e: pb::EulerAngles) -> Self {
        [e.first, e.second, e.third]
    }
}

impl From<Vec3> for pb::EulerAngles {
    fn from([first, second, third]: Vec3) -> Self {
        pb::EulerAngles { first, second, third }
    }
}

// ---------------------------------------------------------------------------------------------
// Batch: flat packed doubles move through untouched (no copy); the enums map one to one, and
// an enum number the proto does not define is `malformed_request`, as an unknown JSON name is.

fn representation(value: i32, field: &str) -> Result<RepresentationName> {
    use pb::Representation as P;
    let name = match P::try_from(value) {
        Ok(P::Quaternion) => RepresentationName::Quaternion,
        Ok(P::Matrix) => RepresentationName::Matrix,
        Ok(P::AxisAngle) => RepresentationName::AxisAngle,
        Ok(P::RotationVector) => RepresentationName::RotationVector,
        Ok(P::Euler) => RepresentationName::Euler,
        Ok(P::Mrp) => RepresentationName::Mrp,
        Ok(P::Unspecified) => {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("`{field}` is required (REPRESENTATION_UNSPECIFIED)"),
            )
            .at(field));
        }
        Err(_) => {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("unknown representation {value} in `{field}`"),
            )
            .at(field));
        }
    };
    Ok(name)
}

impl From<RepresentationName> for pb::Representation {
    fn from(r: RepresentationName) -> Self {
        match r {
            RepresentationName::Quaternion => pb::Representation::Quaternion,
            RepresentationName::Matrix => pb::Representation::Matrix,
            RepresentationName::AxisAngle => pb::Representation::AxisAngle,
            RepresentationName::RotationVector => pb::Representation::RotationVector,
            RepresentationName::Euler => pb::Representation::Euler,
            RepresentationName::Mrp => pb::Representation::Mrp,
        }
    }
}

/// `LAYOUT_UNSPECIFIED` is the default order, wxyz (the proto says so).
fn layout(value: i32, field: &str) -> Result<WireLayout> {
    match pb::Layout::try_from(value) {
        Ok(pb::Layout::Unspecified | pb::Layout::Wxyz) => Ok(WireLayout::Wxyz),
        Ok(pb::Layout::Xyzw) => Ok(WireLayout::Xyzw),
        Err(_) => Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("unknown layout {value} in `{field}`"),
        )
        .at(field)),
    }
}

impl From<WireLayout> for pb::Layout {
    fn from(l: WireLayout) -> Self {
        match l {
            WireLayout::Wxyz => pb::Layout::Wxyz,
            WireLayout::Xyzw => pb::Layout::Xyzw,
        }
    }
}

/// `FRAME_UNSPECIFIED` is the default frame, body (the proto says so).
fn frame(value: i32, field: &str) -> Result<WireFrame> {
    match pb::Frame::try_from(value) {
        Ok(pb::Frame::Unspecified | pb::Frame::Body) => Ok(WireFrame::Body),
        Ok(pb::Frame::World) => Ok(WireFrame::World),
        Err(_) => Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("unknown frame {value} in `{field}`"),
        )
        .at(field)),
    }
}

impl From<WireFrame> for pb::Frame {
    fn from(f: WireFrame) -> Self {
        match f {
            WireFrame::Body => pb::Frame::Body,
            WireFrame::World => pb::Frame::World,
        }
    }
}

/// Both directions of each mapping, from one line: the core type, the protobuf messages of
/// that shape, and each field with its kind. The field names are the same on both sides (the
/// contract's wire names), so an error names the field as the JSON door does. Requests use
/// pb → core on the server and core → pb in the client; responses the other way round.
macro_rules! messages {
    ($($core:ident <=> [$($pb:ident),+ $(,)?] $fields:tt)*) => {
        $($(message!($core, $pb, $fields);)+)*
    };
}

/// The fields of a message that its mapping line names; with its bytes twins, they must be all
/// of the message's fields in proto/ (a test below reads the descriptor), so a field added to the
/// proto cannot be left at its default by a line that forgot it.
pub trait Mapped {
    const FIELDS: &'static [&'static str];
}

macro_rules! message {
    ($core:ident, $pb:ident, { $($field:ident: $kind:ident),* $(,)? }) => {
        impl Mapped for pb::$pb {
            const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];
        }
        impl TryFrom<pb::$pb> for $core {
            type Error = Error;
            fn try_from(m: pb::$pb) -> Result<Self> {
                Ok($core { $($field: kind::$kind::to_core(m.$field, stringify!($field))?),* })
            }
        }
        impl From<$core> for pb::$pb {
            // The batch messages' bytes forms (`data_le`, …) are not fields of the core type:
            // they are filled by `super::packed`, so left empty here.
            #[allow(clippy::needless_update)]
            fn from(c: $core) -> Self {
                pb::$pb { $($field: kind::$kind::to_pb(c.$field)),*, ..Default::default() }
            }
        }
    };
}

messages! {
    // Requests.
    PairRequest <=> [
        AddRequest, SubtractRequest, MultiplyRequest, DivideLeftRequest, DivideRightRequest,
        DotRequest, RelativeRequest,
    ] { a: required, b: required }
    QuaternionRequest <=> [
        ConjugateRequest, NormRequest, NormalizeRequest, InverseRequest, ExpRequest, LogRequest,
        ToMatrixRequest, ToMrpRequest,
    ] { q: required }
    QuaternionDegreesRequest <=> [ToAxisAngleRequest, ToRotationVectorRequest]
        { q: required, degrees: off }
    PowerRequest <=> [PowerRequest] { q: required, t: same }
    RotateVectorRequest <=> [RotateVectorRequest] { q: required, v: required, inverse: off }
    AngularDistanceRequest <=> [AngularDistanceRequest] { a: required, b: required, degrees: off }
    SlerpRequest <=> [SlerpRequest] { q0: required, q1: required, t: same, shortest: on }
    MeanRequest <=> [MeanRequest] { quaternions: list, weights: weights }
    AlignVectorsRequest <=> [AlignVectorsRequest]
        { a: list, b: list, weights: weights, primary: same, return_sensitivity: off }
    RandomRequest <=> [RandomRequest] { seed: same, count: count }
    FromAxisAngleRequest <=> [FromAxisAngleRequest] { axis: required, angle: same, degrees: off }
    FromRotationVectorRequest <=> [FromRotationVectorRequest]
        { rotation_vector: required, degrees: off }
    FromMatrixRequest <=> [FromMatrixRequest]
        { matrix: required, orthonormalize: off, tolerance: same }
    FromEulerRequest <=> [FromEulerRequest] { seq: same, angles: required, degrees: off }
    ToEulerRequest <=> [ToEulerRequest] { q: required, seq: same, degrees: off }
    FromMrpRequest <=> [FromMrpRequest] { mrp: required }
    ConvertRequest <=> [ConvertRequest] {
        from: representation, to: representation, data: same, layout: layout,
        to_layout: maybe_layout, seq: same, to_seq: same, degrees: off, orthonormalize: off,
        tolerance: same,
    }
    RotateVectorsRequest <=> [RotateVectorsRequest]
        { quaternions: same, vectors: same, layout: layout }
    ComposeRequest <=> [ComposeRequest] { a: same, b: same, layout: layout }
    FromDavenportRequest <=> [FromDavenportRequest]
        { axes: axes, order: same, angles: required, degrees: off }
    ToDavenportRequest <=> [ToDavenportRequest] { q: required, axes: axes, order: same, degrees: off }
    QuaternionDegreesRequest <=> [MagnitudeRequest] { q: required, degrees: off }
    ApproxEqualRequest <=> [ApproxEqualRequest]
        { a: required, b: required, atol: same, degrees: off }
    QuaternionsBatchRequest <=> [InverseBatchRequest] { quaternions: same, layout: layout }
    RelativeBatchRequest <=> [RelativeBatchRequest] { a: same, b: same, layout: layout }
    AngularDistanceBatchRequest <=> [AngularDistanceBatchRequest]
        { a: same, b: same, layout: layout, degrees: off }
    MagnitudeBatchRequest <=> [MagnitudeBatchRequest]
        { quaternions: same, layout: layout, degrees: off }
    PowerBatchRequest <=> [PowerBatchRequest] { quaternions: same, t: same, layout: layout }
    SlerpBatchRequest <=> [SlerpBatchRequest]
        { q0: same, q1: same, t: same, layout: layout, shortest: on }
    ApproxEqualBatchRequest <=> [ApproxEqualBatchRequest]
        { a: same, b: same, layout: layout, atol: same, degrees: off }
    MeanBatchRequest <=> [MeanBatchRequest]
        { quaternions: same, weights: weights, layout: layout }
    AngularVelocityRequest <=> [AngularVelocityRequest]
        { q0: required, q1: required, dt: same, frame: frame }
    QuaternionDerivativeRequest <=> [QuaternionDerivativeRequest]
        { q: required, angular_velocity: required, frame: frame }
    IntegrateRequest <=> [IntegrateRequest]
        { q0: required, angular_velocities: list, dt: same, frame: frame }
    InterpolateRequest <=> [InterpolateRequest]
        { times: same, quaternions: list, query_times: same, extrapolate: off }
    IdentityRequest <=> [IdentityRequest] { count: count, layout: layout }
    SplineRequest <=> [SplineRequest] {
        times: same, quaternions: list, query_times: same, order: order, frame: frame,
        extrapolate: off,
    }

    // Responses. In the client direction an absent message field is the server's fault,
    // reported as `malformed_request` all the same.
    QuaternionResponse <=> [
        AddResponse, SubtractResponse, MultiplyResponse, ConjugateResponse, NormalizeResponse,
        InverseResponse, DivideLeftResponse, DivideRightResponse, ExpResponse, LogResponse,
        PowerResponse, RelativeResponse, SlerpResponse, FromAxisAngleResponse,
        FromRotationVectorResponse, FromMatrixResponse, FromEulerResponse, FromMrpResponse,
    ] { quaternion: required }
    NormResponse <=> [NormResponse] { norm: same }
    DotResponse <=> [DotResponse] { dot: same }
    AngleResponse <=> [AngularDistanceResponse] { angle: same }
    VectorResponse <=> [RotateVectorResponse] { vector: required }
    MeanResponse <=> [MeanResponse] { quaternion: required, warnings: same }
    AlignVectorsResponse <=> [AlignVectorsResponse]
        { quaternion: required, rssd: same, warnings: same, sensitivity: maybe }
    QuaternionsResponse <=> [RandomResponse] { quaternions: list }
    AxisAngleResponse <=> [ToAxisAngleResponse] { axis: required, angle: same }
    RotationVectorResponse <=> [ToRotationVectorResponse] { rotation_vector: required }
    MatrixResponse <=> [ToMatrixResponse] { matrix: required }
    EulerResponse <=> [ToEulerResponse] { angles: required, gimbal_lock: same }
    MrpResponse <=> [ToMrpResponse] { mrp: required }
    ConvertResponse <=> [ConvertResponse] { data: same, gimbal_lock: indices }
    RotateVectorsResponse <=> [RotateVectorsResponse] { vectors: same }
    ComposeResponse <=> [ComposeResponse] { quaternions: same }
    QuaternionResponse <=> [FromDavenportResponse] { quaternion: required }
    EulerResponse <=> [ToDavenportResponse] { angles: required, gimbal_lock: same }
    AngleResponse <=> [MagnitudeResponse] { angle: same }
    ApproxEqualResponse <=> [ApproxEqualResponse] { equal: same, angle: same }
    QuaternionsBatchResponse <=> [
        InverseBatchResponse, RelativeBatchResponse, PowerBatchResponse, SlerpBatchResponse,
    ] { quaternions: same }
    AnglesBatchResponse <=> [AngularDistanceBatchResponse, MagnitudeBatchResponse]
        { angles: same }
    ApproxEqualBatchResponse <=> [ApproxEqualBatchResponse] { equal: same, angles: same }
    MeanResponse <=> [MeanBatchResponse] { quaternion: required, warnings: same }
    AngularVelocityResponse <=> [AngularVelocityResponse] { angular_velocity: required }
    QuaternionResponse <=> [QuaternionDerivativeResponse] { quaternion: required }
    QuaternionsResponse <=> [IntegrateResponse, InterpolateResponse] { quaternions: list }
    QuaternionsBatchResponse <=> [IdentityResponse] { quaternions: same }
    SplineResponse <=> [SplineResponse]
        { quaternions: list, angular_rates: list, angular_accelerations: list }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absent_message_field_is_malformed_request_naming_it() {
        let err = PairRequest::try_from(pb::MultiplyRequest { a: None, b: None }).unwrap_err();
        assert_eq!(err.code, ErrorCode::MalformedRequest);
        assert_eq!(err.field.as_deref(), Some("a"));
    }

    #[test]
    fn options_take_the_contract_defaults_when_absent() {
        let q = Some(pb::Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 });
        let r = SlerpRequest::try_from(pb::SlerpRequest { q0: q, q1: q, t: 0.5, shortest: None })
            .unwrap();
        assert!(r.shortest);
        let r = FromMatrixRequest::try_from(pb::FromMatrixRequest {
            matrix: Some([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].into()),
            orthonormalize: None,
            tolerance: None,
        })
        .unwrap();
        assert!(!r.orthonormalize);
        assert_eq!(r.tolerance, None);
        assert_eq!(
            RandomRequest::try_from(pb::RandomRequest { seed: 7, count: None }).unwrap().count,
            1
        );
        let m = MeanRequest::try_from(pb::MeanRequest { quaternions: vec![], weights: vec![] })
            .unwrap();
        assert_eq!(m.weights, None);
    }

    #[test]
    fn batch_enums_map_and_unspecified_representation_is_malformed() {
        let req = pb::ConvertRequest {
            from: pb::Representation::Matrix.into(),
            to: pb::Representation::Unspecified.into(),
            ..pb::ConvertRequest::default()
        };
        let err = ConvertRequest::try_from(req).unwrap_err();
        assert_eq!(err.code, ErrorCode::MalformedRequest);
        assert_eq!(err.field.as_deref(), Some("to"));

        let req = pb::ConvertRequest {
            from: pb::Representation::Quaternion.into(),
            to: pb::Representation::Euler.into(),
            layout: pb::Layout::Unspecified.into(),
            to_layout: Some(pb::Layout::Xyzw.into()),
            ..pb::ConvertRequest::default()
        };
        let core = ConvertRequest::try_from(req).unwrap();
        assert_eq!(
            (core.from, core.to),
            (RepresentationName::Quaternion, RepresentationName::Euler)
        );
        assert_eq!((core.layout, core.to_layout), (WireLayout::Wxyz, Some(WireLayout::Xyzw)));
        let back: pb::ConvertRequest = core.into();
        assert_eq!(back.to_layout, Some(pb::Layout::Xyzw.into()));

        let err = ComposeRequest::try_from(pb::ComposeRequest { layout: 7, ..Default::default() })
            .unwrap_err();
        assert_eq!((err.code, err.field.as_deref()), (ErrorCode::MalformedRequest, Some("layout")));
    }

    /// Every field of every message of the table's RPCs is mapped (or is a bytes twin).
    #[test]
    fn every_field_of_the_proto_is_mapped() {
        use prost::Message as _;

        use crate::grpc::{EachGrpcOp, GrpcOp, Packed, each_grpc_op};
        struct Check(Vec<String>, prost_types::FileDescriptorSet);
        impl Check {
            fn message<M: Mapped + Packed>(&mut self) {
                let full = std::any::type_name::<M>();
                let name = full.rsplit("::").next().unwrap_or(full);
                let Some(desc) =
                    self.1.file.iter().flat_map(|f| &f.message_type).find(|m| m.name() == name)
                else {
                    return self.0.push(format!("{name}: not in proto/"));
                };
                let mut want: Vec<&str> = desc.field.iter().map(|f| f.name()).collect();
                let mut have: Vec<&str> = M::FIELDS.to_vec();
                have.extend(M::TWINS.iter().map(|(_, bytes)| *bytes));
                want.sort_unstable();
                have.sort_unstable();
                if want != have {
                    self.0.push(format!("{name}: proto has {want:?}, the mapping {have:?}"));
                }
            }
        }
        impl EachGrpcOp for Check {
            fn visit<O: GrpcOp>(&mut self) {
                self.message::<O::PbRequest>();
                self.message::<O::PbResponse>();
            }
        }
        let fds = prost_types::FileDescriptorSet::decode(pb::FILE_DESCRIPTOR_SET).unwrap();
        let mut check = Check(Vec::new(), fds);
        each_grpc_op(&mut check);
        assert!(check.0.is_empty(), "{:#?}", check.0);
    }

    #[test]
    fn matrix_is_row_major() {
        let m: Mat3 = pb::Matrix3::from([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]).into();
        assert_eq!(m, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
        let p = pb::Matrix3::from(m);
        assert_eq!((p.r01, p.r10, p.r21), (2.0, 4.0, 8.0));
    }
}
