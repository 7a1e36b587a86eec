//! `spline`, scipy's `RotationSpline`: its wire types and validated function. The math is
//! `versor_core::spline`; the frames and time rules are those of `interpolate`
//! (docs/conventions.md, "Rotations over time").

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, ItemBytes, finished};
use super::motion::WireFrame;
use super::schema;
use super::shapes::{requests, response};
use super::wire::{self, WireQuaternion, num_list};
use crate::error::{Error, ErrorCode, Result};
use crate::rotation::Vec3;
use versor_core::spline;

requests!(SplineRequest);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SplineRequest {
    /// The key times, strictly increasing, at least two.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>, min_items = 2)]
    pub times: Vec<f64>,
    /// The key rotations, one per key time (normalised first).
    #[schema(min_items = 2)]
    pub quaternions: Vec<WireQuaternion>,
    /// The times to evaluate the spline at.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub query_times: Vec<f64>,
    /// 0: rotations only (default); 1: and the angular rates; 2: and the angular
    /// accelerations (scipy's `spline(t, order)`, all at once).
    #[serde(default, deserialize_with = "order_of")]
    #[schema(minimum = 0, maximum = 2)]
    pub order: u8,
    /// The frame of the rates and accelerations: `body` (default, as scipy) or `world`.
    #[serde(default)]
    pub frame: WireFrame,
    /// Continue the end cubics beyond the keys instead of refusing a query time outside them
    /// (`out_of_range`). Default false, as `interpolate`; scipy's `RotationSpline` always
    /// extrapolates.
    #[serde(default)]
    pub extrapolate: bool,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct SplineResponse {
    /// The rotation at each query time: key k (as given) times exp(θ(t)) on segment k.
    #[schema(value_type = Vec<schema::QuaternionResult>)]
    pub quaternions: Vec<WireQuaternion>,
    /// With `order` ≥ 1: the angular rate at each query time, rad per time unit, in `frame`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(value_type = Vec<schema::Vector3Result>)]
    pub angular_rates: Vec<Vec3>,
    /// With `order` 2: the angular acceleration at each query time, in `frame`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    #[schema(value_type = Vec<schema::Vector3Result>)]
    pub angular_accelerations: Vec<Vec3>,
}

response!(SplineResponse { quaternions, angular_rates, angular_accelerations });

/// `order` as `random`'s `count` is read: an unsigned integer, a whole number in a float's form
/// (`2.0`) included; beyond a byte is malformed, 3 to 255 refused by [`spline`] by name.
fn order_of<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<u8, D::Error> {
    let v = wire::whole_u64(d)?;
    u8::try_from(v).map_err(|_| serde::de::Error::custom(format!("order is 0, 1 or 2, not {v}")))
}

pub fn spline(req: SplineRequest, call: &mut Call<'_>) -> Result<SplineResponse> {
    call.check(req.times.len(), "times")?;
    call.check(req.quaternions.len(), "quaternions")?;
    call.check(req.query_times.len(), "query_times")?;
    if req.order > 2 {
        return Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("order is 0, 1 or 2, not {}", req.order),
        )
        .at("order"));
    }
    // A quaternion object and, per order, one more 3-vector.
    let per = ItemBytes::QUATERNION.and(ItemBytes::VECTOR.times(usize::from(req.order)));
    call.check_response(req.query_times.len(), per, "query_times")?;
    let keys = super::motion::keys(req.quaternions)?;
    let (rs, angular_rates, angular_accelerations) = spline::spline(
        &req.times,
        &keys,
        &req.query_times,
        req.order,
        req.frame.into(),
        req.extrapolate,
    )?;
    finished(SplineResponse {
        quaternions: rs.into_iter().map(|r| r.quaternion().into()).collect(),
        angular_rates,
        angular_accelerations,
    })
}
