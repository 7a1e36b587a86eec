//! The conversion family: a rotation to and from axis-angle, rotation vectors, matrices
//! (Shepperd's method), Euler angles and modified Rodrigues parameters.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{
    Call, angle_in, angle_out, angles_out, finished, finite3, matrix_options, quaternion_response,
    rotation, seq,
};
use super::schema;
use super::shapes::requests;
use super::shapes::{
    AxisAngleResponse, EulerResponse, MatrixResponse, MrpResponse, QuaternionDegreesRequest,
    QuaternionRequest, QuaternionResponse, RotationVectorResponse, matrix_tolerance_schema,
};
use super::wire::{WireQuaternion, mat3, num, num_opt, vec3};
use crate::error::Result;
use crate::matrix::matrix_of_quaternion;
use crate::rotation::{Mat3, Rotation, Vec3};

requests!(
    FromAxisAngleRequest,
    FromRotationVectorRequest,
    FromEulerRequest,
    ToEulerRequest,
    FromMrpRequest
);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromAxisAngleRequest {
    /// The rotation axis; normalised by the service. Zero only with angle 0.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub axis: Vec3,
    #[serde(deserialize_with = "num")]
    #[schema(value_type = schema::Number)]
    pub angle: f64,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromRotationVectorRequest {
    /// axis · angle.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub rotation_vector: Vec3,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromMatrixRequest {
    /// Row-major 3×3.
    #[serde(deserialize_with = "mat3")]
    #[schema(value_type = schema::Matrix3)]
    pub matrix: Mat3,
    /// Use the nearest rotation (SVD polar factor) instead of refusing a non-orthogonal matrix.
    #[serde(default)]
    pub orthonormalize: bool,
    /// The largest accepted max|RᵀR − I|, default 1e-6.
    #[serde(default, deserialize_with = "num_opt", skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = matrix_tolerance_schema)]
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromEulerRequest {
    /// scipy syntax: "ZYX" intrinsic, "zyx" extrinsic; 24 sequences.
    #[schema(value_type = schema::EulerSequence)]
    pub seq: String,
    /// The three angles, in sequence order.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub angles: Vec3,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ToEulerRequest {
    pub q: WireQuaternion,
    #[schema(value_type = schema::EulerSequence)]
    pub seq: String,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromMrpRequest {
    /// Modified Rodrigues parameters p = â·tan(θ/4).
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub mrp: Vec3,
}

// ---------------------------------------------------------------------------------------------
// Conversions.

pub fn from_axis_angle(req: FromAxisAngleRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let axis = finite3(req.axis, "axis")?;
    let angle = angle_in(req.angle, req.degrees, "angle")?;
    let r = Rotation::from_axis_angle(axis, angle).map_err(|e| e.at("axis"))?;
    quaternion_response(r.quaternion())
}

pub fn to_axis_angle(req: QuaternionDegreesRequest, _: &mut Call<'_>) -> Result<AxisAngleResponse> {
    let (axis, angle) = rotation(req.q, "q")?.to_axis_angle();
    finished(AxisAngleResponse { axis, angle: angle_out(angle, req.degrees) })
}

pub fn from_rotation_vector(
    req: FromRotationVectorRequest,
    _: &mut Call<'_>,
) -> Result<QuaternionResponse> {
    let v = finite3(req.rotation_vector, "rotation_vector")?;
    let v = if req.degrees { v.map(f64::to_radians) } else { v };
    quaternion_response(Rotation::from_rotation_vector(v)?.quaternion())
}

pub fn to_rotation_vector(
    req: QuaternionDegreesRequest,
    _: &mut Call<'_>,
) -> Result<RotationVectorResponse> {
    let v = rotation(req.q, "q")?.to_rotation_vector();
    finished(RotationVectorResponse { rotation_vector: angles_out(v, req.degrees) })
}

pub fn from_matrix(req: FromMatrixRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let opts = matrix_options(req.orthonormalize, req.tolerance)?;
    for (i, row) in req.matrix.iter().enumerate() {
        finite3(*row, format_args!("matrix[{i}]"))?;
    }
    let r = Rotation::from_matrix(&req.matrix, opts).map_err(|e| e.at("matrix"))?;
    quaternion_response(r.quaternion())
}

pub fn to_matrix(req: QuaternionRequest, _: &mut Call<'_>) -> Result<MatrixResponse> {
    let matrix = matrix_of_quaternion(req.q.into()).map_err(|e| e.at("q"))?;
    finished(MatrixResponse { matrix })
}

pub fn from_euler(req: FromEulerRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let seq = seq(&req.seq)?;
    let mut angles = finite3(req.angles, "angles")?;
    if req.degrees {
        angles = angles.map(f64::to_radians);
    }
    quaternion_response(Rotation::from_euler(seq, angles)?.quaternion())
}

pub fn to_euler(req: ToEulerRequest, _: &mut Call<'_>) -> Result<EulerResponse> {
    let seq = seq(&req.seq)?;
    let e = crate::euler::quaternion_to_euler(req.q.into(), seq).map_err(|e| e.at("q"))?;
    finished(EulerResponse {
        angles: angles_out(e.angles, req.degrees),
        gimbal_lock: e.gimbal_lock,
    })
}

pub fn from_mrp(req: FromMrpRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let p = finite3(req.mrp, "mrp")?;
    quaternion_response(Rotation::from_mrp(p)?.quaternion())
}

pub fn to_mrp(req: QuaternionRequest, _: &mut Call<'_>) -> Result<MrpResponse> {
    finished(MrpResponse { mrp: rotation(req.q, "q")?.to_mrp() })
}
