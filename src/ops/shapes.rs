//! The request and response shapes that several operations share (a pair of quaternions, one
//! quaternion, the `{"quaternion": Q}` answer, …), and the `response!` macro every response
//! type goes through. Unknown request fields are refused: a mistyped option must not silently
//! take its default.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::schema;
use super::wire::WireQuaternion;
use crate::rotation::{Mat3, Vec3};

/// serde's default for the options that are on unless turned off (`shortest`).
pub(crate) fn yes() -> bool {
    true
}

/// serde's default for a count of one (`random`'s and `identity`'s `count`).
pub(crate) fn one() -> u64 {
    1
}

/// Two quaternions `a` and `b`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PairRequest {
    pub a: WireQuaternion,
    pub b: WireQuaternion,
}

/// One quaternion `q`.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionRequest {
    pub q: WireQuaternion,
}

/// One quaternion `q`, and whether angles come back in degrees.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionDegreesRequest {
    pub q: WireQuaternion,
    #[serde(default)]
    pub degrees: bool,
}

/// The schema of every matrix input's `tolerance` (`from_matrix`, `convert`).
pub(crate) fn matrix_tolerance_schema() -> utoipa::openapi::schema::Object {
    schema::tolerance_schema(
        true,
        "The largest accepted max|RᵀR − I|, finite and > 0; default 1e-6.",
    )
}

/// The schema of an `atol` (`approx_equal`, `approx_equal_batch`).
pub(crate) fn atol_schema() -> utoipa::openapi::schema::Object {
    schema::tolerance_schema(
        false,
        "The angle below which a and b are equal, finite and ≥ 0; default 1e-8 rad (scipy's), in \
         degrees with `degrees`.",
    )
}

// ---------------------------------------------------------------------------------------------
// Responses.

/// Makes `$ty` an answer of the table: the last guard that none of its `fields` holds a NaN or
/// an infinity ([`AllFinite`]), and its JSON through serde ([`ResponseBody`]; the few answers
/// with a fast writer of their own are in `src/ops/fast.rs`, not here).
macro_rules! response {
    ($ty:ident { $($field:ident),* }) => {
        response!($ty { $($field),* } fast);
        impl $crate::ops::json::ResponseBody for $ty {}
    };
    ($ty:ident { $($field:ident),* } fast) => {
        impl $crate::ops::wire::AllFinite for $ty {
            fn all_finite(&self) -> bool {
                true $(&& $crate::ops::wire::AllFinite::all_finite(&self.$field))*
            }
        }
    };
}
pub(crate) use response;

/// Makes each type a request of the table whose JSON is read by serde ([`RequestBody`]).
macro_rules! requests {
    ($($ty:ty),* $(,)?) => {
        $(impl $crate::ops::json::RequestBody for $ty {})*
    };
}
pub(crate) use requests;

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct QuaternionResponse {
    #[schema(value_type = schema::QuaternionResult)]
    pub quaternion: WireQuaternion,
}
response!(QuaternionResponse { quaternion } fast);

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct NormResponse {
    pub norm: f64,
}
response!(NormResponse { norm });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct DotResponse {
    pub dot: f64,
}
response!(DotResponse { dot });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AngleResponse {
    /// In [0, π] (or [0, 180] with `degrees`).
    pub angle: f64,
}
response!(AngleResponse { angle });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct VectorResponse {
    #[schema(value_type = schema::Vector3Result)]
    pub vector: Vec3,
}
response!(VectorResponse { vector });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct RotationVectorResponse {
    #[schema(value_type = schema::Vector3Result)]
    pub rotation_vector: Vec3,
}
response!(RotationVectorResponse { rotation_vector });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MatrixResponse {
    #[schema(value_type = schema::Matrix3Result)]
    pub matrix: Mat3,
}
response!(MatrixResponse { matrix });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AxisAngleResponse {
    /// Unit axis; [1, 0, 0] for the identity.
    #[schema(value_type = schema::Vector3Result)]
    pub axis: Vec3,
    /// In [0, π] (or [0, 180] with `degrees`).
    pub angle: f64,
}
response!(AxisAngleResponse { axis, angle });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct EulerResponse {
    /// In sequence order: first and third in [−π, π], second in [−π/2, π/2] (Tait–Bryan) or
    /// [0, π] (proper Euler).
    #[schema(value_type = schema::Vector3Result)]
    pub angles: Vec3,
    /// The middle angle is within 1e-7 rad of a singular value; the angles still reproduce the
    /// rotation, but the first and third are then poorly separated.
    pub gimbal_lock: bool,
}
response!(EulerResponse { angles, gimbal_lock });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MrpResponse {
    #[schema(value_type = schema::Vector3Result)]
    pub mrp: Vec3,
}
response!(MrpResponse { mrp });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MeanResponse {
    #[schema(value_type = schema::QuaternionResult)]
    pub quaternion: WireQuaternion,
    /// `mean_not_unique` when the largest eigenvalue is repeated.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}
response!(MeanResponse { quaternion });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AlignVectorsResponse {
    #[schema(value_type = schema::QuaternionResult)]
    pub quaternion: WireQuaternion,
    /// √(Σ wᵢ‖aᵢ − R bᵢ‖²), as scipy's `rssd`.
    pub rssd: f64,
    /// `rotation_not_unique` when the pairs do not determine the rotation.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// scipy's sensitivity matrix, with `return_sensitivity` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<schema::Matrix3Result>)]
    pub sensitivity: Option<Mat3>,
}
response!(AlignVectorsResponse { quaternion, rssd, sensitivity });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct QuaternionsResponse {
    #[schema(value_type = Vec<schema::QuaternionResult>)]
    pub quaternions: Vec<WireQuaternion>,
}
response!(QuaternionsResponse { quaternions });

requests!(QuaternionDegreesRequest);
