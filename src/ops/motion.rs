//! The rotations-over-time operations of the table (angular_velocity, quaternion_derivative,
//! integrate, interpolate): their wire types and validated functions. The math is
//! `versor_core::motion`; the frames and time rules are in docs/conventions.md ("Rotations
//! over time").

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, finished, rotation};
use super::schema;
use super::shapes::{QuaternionResponse, QuaternionsResponse};
use super::shapes::{requests, response};
use super::wire::{WireQuaternion, num, num_list, vec3, vec3_list};
use crate::error::Result;
use crate::motion::{self, Frame};
use crate::quaternion::Quaternion;
use crate::rotation::{Rotation, Vec3};

requests!(
    AngularVelocityRequest,
    QuaternionDerivativeRequest,
    IntegrateRequest,
    InterpolateRequest
);

/// The frame of an angular velocity: `body` (the rotating frame, q̇ = ½·q·ω; a strapped-down
/// gyroscope's) or `world` (the fixed frame, q̇ = ½·ω·q). Default `body`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum WireFrame {
    #[default]
    Body,
    World,
}

impl From<WireFrame> for Frame {
    fn from(f: WireFrame) -> Frame {
        match f {
            WireFrame::Body => Frame::Body,
            WireFrame::World => Frame::World,
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AngularVelocityRequest {
    /// The orientation at the start of the step.
    pub q0: WireQuaternion,
    /// The orientation at its end.
    pub q1: WireQuaternion,
    /// The time step, > 0 (any unit: the rate is in radians per that unit).
    #[serde(deserialize_with = "num")]
    #[schema(value_type = schema::Number)]
    pub dt: f64,
    #[serde(default)]
    pub frame: WireFrame,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AngularVelocityResponse {
    /// ω = 2·log(q0⁻¹·q1)/Δt (body) or 2·log(q1·q0⁻¹)/Δt (world), along the shorter arc.
    #[schema(value_type = schema::Vector3Result)]
    pub angular_velocity: Vec3,
}
response!(AngularVelocityResponse { angular_velocity });

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionDerivativeRequest {
    /// The orientation (normalised first).
    pub q: WireQuaternion,
    /// ω in radians per unit time, in `frame`.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub angular_velocity: Vec3,
    #[serde(default)]
    pub frame: WireFrame,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IntegrateRequest {
    /// The initial orientation (normalised first).
    pub q0: WireQuaternion,
    /// One angular velocity per step, each held constant over its step, in `frame`.
    #[serde(deserialize_with = "vec3_list")]
    #[schema(value_type = Vec<schema::Vector3>)]
    pub angular_velocities: Vec<Vec3>,
    /// The time steps: one per angular velocity, or one for all. Any finite value.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>, min_items = 1)]
    pub dt: Vec<f64>,
    #[serde(default)]
    pub frame: WireFrame,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InterpolateRequest {
    /// The key times, strictly increasing, at least two.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>, min_items = 2)]
    pub times: Vec<f64>,
    /// The key rotations, one per key time (normalised first).
    #[schema(min_items = 2)]
    pub quaternions: Vec<WireQuaternion>,
    /// The times to interpolate at.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub query_times: Vec<f64>,
    /// Continue the first and last segments beyond the keys instead of refusing a query time
    /// outside them (`out_of_range`). Default false, as scipy's `Slerp`.
    #[serde(default)]
    pub extrapolate: bool,
}

fn quaternions_response(rs: Vec<Rotation>) -> Result<QuaternionsResponse> {
    finished(QuaternionsResponse {
        quaternions: rs.into_iter().map(|r| r.quaternion().into()).collect(),
    })
}

pub fn angular_velocity(
    req: AngularVelocityRequest,
    _: &mut Call<'_>,
) -> Result<AngularVelocityResponse> {
    let (q0, q1) = (rotation(req.q0, "q0")?, rotation(req.q1, "q1")?);
    let w = motion::angular_velocity(q0, q1, req.dt, req.frame.into())?;
    finished(AngularVelocityResponse { angular_velocity: w })
}

pub fn quaternion_derivative(
    req: QuaternionDerivativeRequest,
    _: &mut Call<'_>,
) -> Result<QuaternionResponse> {
    let q = rotation(req.q, "q")?;
    let d: Quaternion = motion::quaternion_derivative(q, req.angular_velocity, req.frame.into())?;
    finished(QuaternionResponse { quaternion: d.into() })
}

pub fn integrate(req: IntegrateRequest, call: &mut Call<'_>) -> Result<QuaternionsResponse> {
    call.check(req.angular_velocities.len(), "angular_velocities")?;
    call.check(req.dt.len(), "dt")?;
    // One quaternion object per step: bounded before the work, like every growing answer.
    call.check_response(
        req.angular_velocities.len(),
        super::ItemBytes::QUATERNION,
        "angular_velocities",
    )?;
    let q0 = rotation(req.q0, "q0")?;
    quaternions_response(motion::integrate(q0, &req.angular_velocities, &req.dt, req.frame.into())?)
}

/// The key rotations of `interpolate` and `spline`, each error naming its key.
pub(crate) fn keys(qs: Vec<WireQuaternion>) -> Result<Vec<Rotation>> {
    qs.into_iter()
        .enumerate()
        .map(|(i, q)| Rotation::new(q.into()).map_err(|e| e.at(format!("quaternions[{i}]"))))
        .collect()
}

pub fn interpolate(req: InterpolateRequest, call: &mut Call<'_>) -> Result<QuaternionsResponse> {
    call.check(req.times.len(), "times")?;
    call.check(req.quaternions.len(), "quaternions")?;
    call.check(req.query_times.len(), "query_times")?;
    // One quaternion object per query time: a short time (`0,`) answers ~120 bytes.
    call.check_response(req.query_times.len(), super::ItemBytes::QUATERNION, "query_times")?;
    let keys = keys(req.quaternions)?;
    quaternions_response(motion::interpolate(&req.times, &keys, &req.query_times, req.extrapolate)?)
}
