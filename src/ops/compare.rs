//! Comparisons of rotations: the rotation angle (`magnitude`) and equality within an angle
//! (`approx_equal`, scipy's); the math is `versor_core::compare`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, angle_out, atol_of, finished, rotation};
use super::shapes::{AngleResponse, QuaternionDegreesRequest, atol_schema};
use super::shapes::{requests, response};
use super::wire::{WireQuaternion, num_opt};
use crate::error::Result;

requests!(ApproxEqualRequest);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ApproxEqualRequest {
    pub a: WireQuaternion,
    pub b: WireQuaternion,
    /// The angle below which a and b are equal, finite and ≥ 0; default 1e-8 rad (scipy's),
    /// in degrees with `degrees`.
    #[serde(default, deserialize_with = "num_opt", skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = atol_schema)]
    pub atol: Option<f64>,
    /// `atol` and the answer's `angle` in degrees.
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct ApproxEqualResponse {
    /// The angle between a and b is strictly below `atol` (q and −q are equal).
    pub equal: bool,
    /// The angle of â⁻¹·b̂, in [0, π] (or [0, 180] with `degrees`): as `angular_distance`.
    pub angle: f64,
}

response!(ApproxEqualResponse { angle });

pub fn magnitude(req: QuaternionDegreesRequest, _: &mut Call<'_>) -> Result<AngleResponse> {
    let q = rotation(req.q, "q")?;
    finished(AngleResponse { angle: angle_out(q.angle(), req.degrees) })
}

pub fn approx_equal(req: ApproxEqualRequest, _: &mut Call<'_>) -> Result<ApproxEqualResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    let atol = atol_of(req.atol, req.degrees)?;
    let c = a.approx_equal(b, atol)?;
    finished(ApproxEqualResponse { equal: c.equal, angle: angle_out(c.angle, req.degrees) })
}
