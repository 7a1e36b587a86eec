//! The algebra family: quaternions as four numbers (sum, products, conjugate, norm, inverse,
//! divisions, exp, log, power). Only finiteness is required of the operands.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, algebraic, at_if, finished, finite, quaternion_response};
use super::schema;
use super::shapes::requests;
use super::shapes::{
    DotResponse, NormResponse, PairRequest, QuaternionRequest, QuaternionResponse,
};
use super::wire::{WireQuaternion, num};
use crate::error::{ErrorCode, Result};

requests!(PowerRequest);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PowerRequest {
    pub q: WireQuaternion,
    /// The exponent, any finite real.
    #[serde(deserialize_with = "num")]
    #[schema(value_type = schema::Number)]
    pub t: f64,
}

// ---------------------------------------------------------------------------------------------
// Algebra.

pub fn add(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.add(algebraic(req.b, "b")?)?)
}

pub fn subtract(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.sub(algebraic(req.b, "b")?)?)
}

pub fn multiply(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.mul(algebraic(req.b, "b")?)?)
}

pub fn conjugate(req: QuaternionRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.q, "q")?.conjugate()?)
}

pub fn norm(req: QuaternionRequest, _: &mut Call<'_>) -> Result<NormResponse> {
    finished(NormResponse { norm: algebraic(req.q, "q")?.norm()? })
}

pub fn normalize(req: QuaternionRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.normalize().map_err(|e| e.at("q"))?)
}

pub fn inverse(req: QuaternionRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.inverse().map_err(|e| e.at("q"))?)
}

pub fn divide_left(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let (a, b) = (algebraic(req.a, "a")?, algebraic(req.b, "b")?);
    quaternion_response(a.divide_left(b).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "a"))?)
}

pub fn divide_right(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let (a, b) = (algebraic(req.a, "a")?, algebraic(req.b, "b")?);
    quaternion_response(a.divide_right(b).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "b"))?)
}

pub fn dot(req: PairRequest, _: &mut Call<'_>) -> Result<DotResponse> {
    finished(DotResponse { dot: algebraic(req.a, "a")?.dot(algebraic(req.b, "b")?)? })
}

pub fn exp(req: QuaternionRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.q, "q")?.exp()?)
}

pub fn log(req: QuaternionRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.ln().map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "q"))?)
}

pub fn power(req: PowerRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    let t = finite(req.t, "t")?;
    quaternion_response(q.powf(t).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "q"))?)
}
