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
    ComposeRequest, ComposeResponse, ConvertRequest, ConvertResponse, RotateVectorsRequest,
    RotateVectorsResponse,
};
use crate::rotation::{Mat3, Vec3};

use super::pb;

/// An absent required message field: the gRPC twin of a missing JSON field.
fn required<T>(value: Option<T>, field: &str) -> Result<T> {
    value.ok_or_else(|| {
        Error::new(ErrorCode::MalformedRequest, format!("missing field `{field}`")).at(field)
    })
}

fn weights(w: Vec<f64>) -> Option<Vec<f64>> {
    if w.is_empty() { None } else { Some(w) }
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

fn quaternion(q: Option<pb::Quaternion>, field: &str) -> Result<WireQuaternion> {
    required(q, field).map(WireQuaternion::from)
}

fn vector(v: Option<pb::Vector3>, field: &str) -> Result<Vec3> {
    required(v, field).map(Vec3::from)
}

// ---------------------------------------------------------------------------------------------
// Requests that share a core type: `{a, b}`, `{q}`, `{q, degrees}`.

macro_rules! pair_requests {
    ($($pb:ident),* $(,)?) => {$(
        impl TryFrom<pb::$pb> for PairRequest {
            type Error = Error;
            fn try_from(r: pb::$pb) -> Result<Self> {
                Ok(PairRequest { a: quaternion(r.a, "a")?, b: quaternion(r.b, "b")? })
            }
        }
        impl From<PairRequest> for pb::$pb {
            fn from(r: PairRequest) -> Self {
                pb::$pb { a: Some(r.a.into()), b: Some(r.b.into()) }
            }
        }
    )*};
}
pair_requests!(
    AddRequest,
    SubtractRequest,
    MultiplyRequest,
    DivideLeftRequest,
    DivideRightRequest,
    DotRequest,
    RelativeRequest,
);

macro_rules! quaternion_requests {
    ($($pb:ident),* $(,)?) => {$(
        impl TryFrom<pb::$pb> for QuaternionRequest {
            type Error = Error;
            fn try_from(r: pb::$pb) -> Result<Self> {
                Ok(QuaternionRequest { q: quaternion(r.q, "q")? })
            }
        }
        impl From<QuaternionRequest> for pb::$pb {
            fn from(r: QuaternionRequest) -> Self {
                pb::$pb { q: Some(r.q.into()) }
            }
        }
    )*};
}
quaternion_requests!(
    ConjugateRequest,
    NormRequest,
    NormalizeRequest,
    InverseRequest,
    ExpRequest,
    LogRequest,
    ToMatrixRequest,
    ToMrpRequest,
);

macro_rules! quaternion_degrees_requests {
    ($($pb:ident),* $(,)?) => {$(
        impl TryFrom<pb::$pb> for QuaternionDegreesRequest {
            type Error = Error;
            fn try_from(r: pb::$pb) -> Result<Self> {
                Ok(QuaternionDegreesRequest {
                    q: quaternion(r.q, "q")?,
                    degrees: r.degrees.unwrap_or(false),
                })
            }
        }
        impl From<QuaternionDegreesRequest> for pb::$pb {
            fn from(r: QuaternionDegreesRequest) -> Self {
                pb::$pb { q: Some(r.q.into()), degrees: Some(r.degrees) }
            }
        }
    )*};
}
quaternion_degrees_requests!(ToAxisAngleRequest, ToRotationVectorRequest);

// ---------------------------------------------------------------------------------------------
// Requests with a core type of their own.

impl TryFrom<pb::PowerRequest> for PowerRequest {
    type Error = Error;
    fn try_from(r: pb::PowerRequest) -> Result<Self> {
        Ok(PowerRequest { q: quaternion(r.q, "q")?, t: r.t })
    }
}

impl From<PowerRequest> for pb::PowerRequest {
    fn from(r: PowerRequest) -> Self {
        pb::PowerRequest { q: Some(r.q.into()), t: r.t }
    }
}

impl TryFrom<pb::RotateVectorRequest> for RotateVectorRequest {
    type Error = Error;
    fn try_from(r: pb::RotateVectorRequest) -> Result<Self> {
        Ok(RotateVectorRequest { q: quaternion(r.q, "q")?, v: vector(r.v, "v")? })
    }
}

impl From<RotateVectorRequest> for pb::RotateVectorRequest {
    fn from(r: RotateVectorRequest) -> Self {
        pb::RotateVectorRequest { q: Some(r.q.into()), v: Some(r.v.into()) }
    }
}

impl TryFrom<pb::AngularDistanceRequest> for AngularDistanceRequest {
    type Error = Error;
    fn try_from(r: pb::AngularDistanceRequest) -> Result<Self> {
        Ok(AngularDistanceRequest {
            a: quaternion(r.a, "a")?,
            b: quaternion(r.b, "b")?,
            degrees: r.degrees.unwrap_or(false),
        })
    }
}

impl From<AngularDistanceRequest> for pb::AngularDistanceRequest {
    fn from(r: AngularDistanceRequest) -> Self {
        pb::AngularDistanceRequest {
            a: Some(r.a.into()),
            b: Some(r.b.into()),
            degrees: Some(r.degrees),
        }
    }
}

impl TryFrom<pb::SlerpRequest> for SlerpRequest {
    type Error = Error;
    fn try_from(r: pb::SlerpRequest) -> Result<Self> {
        Ok(SlerpRequest {
            q0: quaternion(r.q0, "q0")?,
            q1: quaternion(r.q1, "q1")?,
            t: r.t,
            // The contract's default: the shortest path unless told otherwise.
            shortest: r.shortest.unwrap_or(true),
        })
    }
}

impl From<SlerpRequest> for pb::SlerpRequest {
    fn from(r: SlerpRequest) -> Self {
        pb::SlerpRequest {
            q0: Some(r.q0.into()),
            q1: Some(r.q1.into()),
            t: r.t,
            shortest: Some(r.shortest),
        }
    }
}

impl TryFrom<pb::MeanRequest> for MeanRequest {
    type Error = Error;
    fn try_from(r: pb::MeanRequest) -> Result<Self> {
        Ok(MeanRequest {
            quaternions: r.quaternions.into_iter().map(WireQuaternion::from).collect(),
            weights: weights(r.weights),
        })
    }
}

impl From<MeanRequest> for pb::MeanRequest {
    fn from(r: MeanRequest) -> Self {
        pb::MeanRequest {
            quaternions: r.quaternions.into_iter().map(pb::Quaternion::from).collect(),
            weights: r.weights.unwrap_or_default(),
        }
    }
}

impl TryFrom<pb::AlignVectorsRequest> for AlignVectorsRequest {
    type Error = Error;
    fn try_from(r: pb::AlignVectorsRequest) -> Result<Self> {
        Ok(AlignVectorsRequest {
            a: r.a.into_iter().map(Vec3::from).collect(),
            b: r.b.into_iter().map(Vec3::from).collect(),
            weights: weights(r.weights),
        })
    }
}

impl From<AlignVectorsRequest> for pb::AlignVectorsRequest {
    fn from(r: AlignVectorsRequest) -> Self {
        pb::AlignVectorsRequest {
            a: r.a.into_iter().map(pb::Vector3::from).collect(),
            b: r.b.into_iter().map(pb::Vector3::from).collect(),
            weights: r.weights.unwrap_or_default(),
        }
    }
}

impl TryFrom<pb::RandomRequest> for RandomRequest {
    type Error = Error;
    fn try_from(r: pb::RandomRequest) -> Result<Self> {
        Ok(RandomRequest { seed: r.seed, count: r.count.unwrap_or(1) })
    }
}

impl From<RandomRequest> for pb::RandomRequest {
    fn from(r: RandomRequest) -> Self {
        pb::RandomRequest { seed: r.seed, count: Some(r.count) }
    }
}

impl TryFrom<pb::FromAxisAngleRequest> for FromAxisAngleRequest {
    type Error = Error;
    fn try_from(r: pb::FromAxisAngleRequest) -> Result<Self> {
        Ok(FromAxisAngleRequest {
            axis: vector(r.axis, "axis")?,
            angle: r.angle,
            degrees: r.degrees.unwrap_or(false),
        })
    }
}

impl From<FromAxisAngleRequest> for pb::FromAxisAngleRequest {
    fn from(r: FromAxisAngleRequest) -> Self {
        pb::FromAxisAngleRequest {
            axis: Some(r.axis.into()),
            angle: r.angle,
            degrees: Some(r.degrees),
        }
    }
}

impl TryFrom<pb::FromRotationVectorRequest> for FromRotationVectorRequest {
    type Error = Error;
    fn try_from(r: pb::FromRotationVectorRequest) -> Result<Self> {
        Ok(FromRotationVectorRequest {
            rotation_vector: vector(r.rotation_vector, "rotation_vector")?,
            degrees: r.degrees.unwrap_or(false),
        })
    }
}

impl From<FromRotationVectorRequest> for pb::FromRotationVectorRequest {
    fn from(r: FromRotationVectorRequest) -> Self {
        pb::FromRotationVectorRequest {
            rotation_vector: Some(r.rotation_vector.into()),
            degrees: Some(r.degrees),
        }
    }
}

impl TryFrom<pb::FromMatrixRequest> for FromMatrixRequest {
    type Error = Error;
    fn try_from(r: pb::FromMatrixRequest) -> Result<Self> {
        Ok(FromMatrixRequest {
            matrix: required(r.matrix, "matrix")?.into(),
            orthonormalize: r.orthonormalize.unwrap_or(false),
            tolerance: r.tolerance,
        })
    }
}

impl From<FromMatrixRequest> for pb::FromMatrixRequest {
    fn from(r: FromMatrixRequest) -> Self {
        pb::FromMatrixRequest {
            matrix: Some(r.matrix.into()),
            orthonormalize: Some(r.orthonormalize),
            tolerance: r.tolerance,
        }
    }
}

impl TryFrom<pb::FromEulerRequest> for FromEulerRequest {
    type Error = Error;
    fn try_from(r: pb::FromEulerRequest) -> Result<Self> {
        Ok(FromEulerRequest {
            seq: r.seq,
            angles: required(r.angles, "angles")?.into(),
            degrees: r.degrees.unwrap_or(false),
        })
    }
}

impl From<FromEulerRequest> for pb::FromEulerRequest {
    fn from(r: FromEulerRequest) -> Self {
        pb::FromEulerRequest { seq: r.seq, angles: Some(r.angles.into()), degrees: Some(r.degrees) }
    }
}

impl TryFrom<pb::ToEulerRequest> for ToEulerRequest {
    type Error = Error;
    fn try_from(r: pb::ToEulerRequest) -> Result<Self> {
        Ok(ToEulerRequest {
            q: quaternion(r.q, "q")?,
            seq: r.seq,
            degrees: r.degrees.unwrap_or(false),
        })
    }
}

impl From<ToEulerRequest> for pb::ToEulerRequest {
    fn from(r: ToEulerRequest) -> Self {
        pb::ToEulerRequest { q: Some(r.q.into()), seq: r.seq, degrees: Some(r.degrees) }
    }
}

impl TryFrom<pb::FromMrpRequest> for FromMrpRequest {
    type Error = Error;
    fn try_from(r: pb::FromMrpRequest) -> Result<Self> {
        Ok(FromMrpRequest { mrp: vector(r.mrp, "mrp")? })
    }
}

impl From<FromMrpRequest> for pb::FromMrpRequest {
    fn from(r: FromMrpRequest) -> Self {
        pb::FromMrpRequest { mrp: Some(r.mrp.into()) }
    }
}

// ---------------------------------------------------------------------------------------------
// Responses. The reverse direction (pb → core) is for clients: an absent message field there
// is the server's fault, reported as `malformed_request` all the same.

macro_rules! quaternion_responses {
    ($($pb:ident),* $(,)?) => {$(
        impl From<QuaternionResponse> for pb::$pb {
            fn from(r: QuaternionResponse) -> Self {
                pb::$pb { quaternion: Some(r.quaternion.into()) }
            }
        }
        impl TryFrom<pb::$pb> for QuaternionResponse {
            type Error = Error;
            fn try_from(r: pb::$pb) -> Result<Self> {
                Ok(QuaternionResponse { quaternion: quaternion(r.quaternion, "quaternion")? })
            }
        }
    )*};
}
quaternion_responses!(
    AddResponse,
    SubtractResponse,
    MultiplyResponse,
    ConjugateResponse,
    NormalizeResponse,
    InverseResponse,
    DivideLeftResponse,
    DivideRightResponse,
    ExpResponse,
    LogResponse,
    PowerResponse,
    RelativeResponse,
    SlerpResponse,
    FromAxisAngleResponse,
    FromRotationVectorResponse,
    FromMatrixResponse,
    FromEulerResponse,
    FromMrpResponse,
);

/// Responses whose fields are plain scalars on both sides: one `From` each way.
macro_rules! plain_responses {
    ($($core:ident => $pb:ident { $($field:ident),* }),* $(,)?) => {$(
        impl From<$core> for pb::$pb {
            fn from(r: $core) -> Self {
                pb::$pb { $($field: r.$field),* }
            }
        }
        impl From<pb::$pb> for $core {
            fn from(r: pb::$pb) -> Self {
                $core { $($field: r.$field),* }
            }
        }
    )*};
}
plain_responses!(
    NormResponse => NormResponse { norm },
    DotResponse => DotResponse { dot },
    AngleResponse => AngularDistanceResponse { angle },
);

impl From<VectorResponse> for pb::RotateVectorResponse {
    fn from(r: VectorResponse) -> Self {
        pb::RotateVectorResponse { vector: Some(r.vector.into()) }
    }
}

impl TryFrom<pb::RotateVectorResponse> for VectorResponse {
    type Error = Error;
    fn try_from(r: pb::RotateVectorResponse) -> Result<Self> {
        Ok(VectorResponse { vector: vector(r.vector, "vector")? })
    }
}

impl From<MeanResponse> for pb::MeanResponse {
    fn from(r: MeanResponse) -> Self {
        pb::MeanResponse { quaternion: Some(r.quaternion.into()), warnings: r.warnings }
    }
}

impl TryFrom<pb::MeanResponse> for MeanResponse {
    type Error = Error;
    fn try_from(r: pb::MeanResponse) -> Result<Self> {
        Ok(MeanResponse {
            quaternion: quaternion(r.quaternion, "quaternion")?,
            warnings: r.warnings,
        })
    }
}

impl From<AlignVectorsResponse> for pb::AlignVectorsResponse {
    fn from(r: AlignVectorsResponse) -> Self {
        pb::AlignVectorsResponse {
            quaternion: Some(r.quaternion.into()),
            rssd: r.rssd,
            warnings: r.warnings,
        }
    }
}

impl TryFrom<pb::AlignVectorsResponse> for AlignVectorsResponse {
    type Error = Error;
    fn try_from(r: pb::AlignVectorsResponse) -> Result<Self> {
        Ok(AlignVectorsResponse {
            quaternion: quaternion(r.quaternion, "quaternion")?,
            rssd: r.rssd,
            warnings: r.warnings,
        })
    }
}

impl From<QuaternionsResponse> for pb::RandomResponse {
    fn from(r: QuaternionsResponse) -> Self {
        pb::RandomResponse {
            quaternions: r.quaternions.into_iter().map(pb::Quaternion::from).collect(),
        }
    }
}

impl From<pb::RandomResponse> for QuaternionsResponse {
    fn from(r: pb::RandomResponse) -> Self {
        QuaternionsResponse {
            quaternions: r.quaternions.into_iter().map(WireQuaternion::from).collect(),
        }
    }
}

impl From<AxisAngleResponse> for pb::ToAxisAngleResponse {
    fn from(r: AxisAngleResponse) -> Self {
        pb::ToAxisAngleResponse { axis: Some(r.axis.into()), angle: r.angle }
    }
}

impl TryFrom<pb::ToAxisAngleResponse> for AxisAngleResponse {
    type Error = Error;
    fn try_from(r: pb::ToAxisAngleResponse) -> Result<Self> {
        Ok(AxisAngleResponse { axis: vector(r.axis, "axis")?, angle: r.angle })
    }
}

impl From<RotationVectorResponse> for pb::ToRotationVectorResponse {
    fn from(r: RotationVectorResponse) -> Self {
        pb::ToRotationVectorResponse { rotation_vector: Some(r.rotation_vector.into()) }
    }
}

impl TryFrom<pb::ToRotationVectorResponse> for RotationVectorResponse {
    type Error = Error;
    fn try_from(r: pb::ToRotationVectorResponse) -> Result<Self> {
        Ok(RotationVectorResponse {
            rotation_vector: vector(r.rotation_vector, "rotation_vector")?,
        })
    }
}

impl From<MatrixResponse> for pb::ToMatrixResponse {
    fn from(r: MatrixResponse) -> Self {
        pb::ToMatrixResponse { matrix: Some(r.matrix.into()) }
    }
}

impl TryFrom<pb::ToMatrixResponse> for MatrixResponse {
    type Error = Error;
    fn try_from(r: pb::ToMatrixResponse) -> Result<Self> {
        Ok(MatrixResponse { matrix: required(r.matrix, "matrix")?.into() })
    }
}

impl From<EulerResponse> for pb::ToEulerResponse {
    fn from(r: EulerResponse) -> Self {
        pb::ToEulerResponse { angles: Some(r.angles.into()), gimbal_lock: r.gimbal_lock }
    }
}

impl TryFrom<pb::ToEulerResponse> for EulerResponse {
    type Error = Error;
    fn try_from(r: pb::ToEulerResponse) -> Result<Self> {
        Ok(EulerResponse {
            angles: required(r.angles, "angles")?.into(),
            gimbal_lock: r.gimbal_lock,
        })
    }
}

impl From<MrpResponse> for pb::ToMrpResponse {
    fn from(r: MrpResponse) -> Self {
        pb::ToMrpResponse { mrp: Some(r.mrp.into()) }
    }
}

impl TryFrom<pb::ToMrpResponse> for MrpResponse {
    type Error = Error;
    fn try_from(r: pb::ToMrpResponse) -> Result<Self> {
        Ok(MrpResponse { mrp: vector(r.mrp, "mrp")? })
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

fn layout_number(l: WireLayout) -> i32 {
    pb::Layout::from(l).into()
}

impl TryFrom<pb::ConvertRequest> for ConvertRequest {
    type Error = Error;
    fn try_from(r: pb::ConvertRequest) -> Result<Self> {
        Ok(ConvertRequest {
            from: representation(r.from, "from")?,
            to: representation(r.to, "to")?,
            data: r.data,
            layout: layout(r.layout, "layout")?,
            to_layout: r.to_layout.map(|l| layout(l, "to_layout")).transpose()?,
            seq: r.seq,
            to_seq: r.to_seq,
            degrees: r.degrees.unwrap_or(false),
            orthonormalize: r.orthonormalize.unwrap_or(false),
            tolerance: r.tolerance,
        })
    }
}

impl From<ConvertRequest> for pb::ConvertRequest {
    fn from(r: ConvertRequest) -> Self {
        pb::ConvertRequest {
            from: pb::Representation::from(r.from).into(),
            to: pb::Representation::from(r.to).into(),
            data: r.data,
            layout: layout_number(r.layout),
            seq: r.seq,
            to_seq: r.to_seq,
            degrees: Some(r.degrees),
            orthonormalize: Some(r.orthonormalize),
            tolerance: r.tolerance,
            to_layout: r.to_layout.map(layout_number),
        }
    }
}

impl From<ConvertResponse> for pb::ConvertResponse {
    fn from(r: ConvertResponse) -> Self {
        pb::ConvertResponse {
            data: r.data,
            gimbal_lock: r.gimbal_lock.into_iter().map(|i| i as u64).collect(),
        }
    }
}

impl TryFrom<pb::ConvertResponse> for ConvertResponse {
    type Error = Error;
    fn try_from(r: pb::ConvertResponse) -> Result<Self> {
        let gimbal_lock = r
            .gimbal_lock
            .into_iter()
            .map(|i| {
                usize::try_from(i).map_err(|_| {
                    Error::new(ErrorCode::MalformedRequest, format!("gimbal_lock index {i}"))
                        .at("gimbal_lock")
                })
            })
            .collect::<Result<_>>()?;
        Ok(ConvertResponse { data: r.data, gimbal_lock })
    }
}

impl TryFrom<pb::RotateVectorsRequest> for RotateVectorsRequest {
    type Error = Error;
    fn try_from(r: pb::RotateVectorsRequest) -> Result<Self> {
        Ok(RotateVectorsRequest {
            quaternions: r.quaternions,
            vectors: r.vectors,
            layout: layout(r.layout, "layout")?,
        })
    }
}

impl From<RotateVectorsRequest> for pb::RotateVectorsRequest {
    fn from(r: RotateVectorsRequest) -> Self {
        pb::RotateVectorsRequest {
            quaternions: r.quaternions,
            vectors: r.vectors,
            layout: layout_number(r.layout),
        }
    }
}

impl TryFrom<pb::ComposeRequest> for ComposeRequest {
    type Error = Error;
    fn try_from(r: pb::ComposeRequest) -> Result<Self> {
        Ok(ComposeRequest { a: r.a, b: r.b, layout: layout(r.layout, "layout")? })
    }
}

impl From<ComposeRequest> for pb::ComposeRequest {
    fn from(r: ComposeRequest) -> Self {
        pb::ComposeRequest { a: r.a, b: r.b, layout: layout_number(r.layout) }
    }
}

plain_responses!(
    RotateVectorsResponse => RotateVectorsResponse { vectors },
    ComposeResponse => ComposeResponse { quaternions },
);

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

    #[test]
    fn matrix_is_row_major() {
        let m: Mat3 = pb::Matrix3::from([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]).into();
        assert_eq!(m, [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]);
        let p = pb::Matrix3::from(m);
        assert_eq!((p.r01, p.r10, p.r21), (2.0, 4.0, 8.0));
    }
}
