//! Davenport angles about any three axes with adjacent ones orthogonal (scipy's
//! `from_davenport` / `as_davenport`); the math is `versor_core::davenport`.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, angles_out, finished, finite3, quaternion_response, rotation};
use super::schema;
use super::shapes::requests;
use super::shapes::{EulerResponse, QuaternionResponse};
use super::wire::{WireQuaternion, mat3, vec3};
use crate::error::{Error, ErrorCode, Result};
use crate::rotation::{Mat3, Rotation};
use versor_core::davenport::DavenportAxes;

requests!(FromDavenportRequest, ToDavenportRequest);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromDavenportRequest {
    /// The three axes n₁, n₂, n₃, one per row, in sequence order; normalised by the service.
    /// Adjacent ones must be orthogonal (|n̂₁·n̂₂|, |n̂₂·n̂₃| ≤ 1e-7).
    #[serde(deserialize_with = "mat3")]
    #[schema(value_type = schema::Matrix3)]
    pub axes: Mat3,
    /// "extrinsic" (or "e": about the fixed axes) or "intrinsic" (or "i": the rotating axes).
    #[schema(schema_with = order_schema)]
    pub order: String,
    /// The three angles, in sequence order.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub angles: [f64; 3],
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ToDavenportRequest {
    pub q: WireQuaternion,
    /// As in `from_davenport`.
    #[serde(deserialize_with = "mat3")]
    #[schema(value_type = schema::Matrix3)]
    pub axes: Mat3,
    /// "extrinsic" ("e") or "intrinsic" ("i").
    #[schema(schema_with = order_schema)]
    pub order: String,
    #[serde(default)]
    pub degrees: bool,
}

/// "extrinsic"/"e" or "intrinsic"/"i" (scipy's spellings): whether the axes rotate.
fn intrinsic(order: &str) -> Result<bool> {
    match order {
        "e" | "extrinsic" => Ok(false),
        "i" | "intrinsic" => Ok(true),
        _ => Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("order is \"extrinsic\" (\"e\") or \"intrinsic\" (\"i\"), not {order:?}"),
        )
        .at("order")),
    }
}

fn davenport_axes(axes: Mat3, order: &str) -> Result<DavenportAxes> {
    let intrinsic = intrinsic(order)?;
    for (i, a) in axes.iter().enumerate() {
        finite3(*a, format_args!("axes[{i}]"))?;
    }
    DavenportAxes::new(axes, intrinsic)
}

pub fn from_davenport(req: FromDavenportRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let axes = davenport_axes(req.axes, &req.order)?;
    let mut angles = finite3(req.angles, "angles")?;
    if req.degrees {
        angles = angles.map(f64::to_radians);
    }
    quaternion_response(Rotation::from_davenport(axes, angles)?.quaternion())
}

pub fn to_davenport(req: ToDavenportRequest, _: &mut Call<'_>) -> Result<EulerResponse> {
    let q = rotation(req.q, "q")?;
    let axes = davenport_axes(req.axes, &req.order)?;
    let d = q.to_davenport(axes);
    finished(EulerResponse {
        angles: angles_out(d.angles, req.degrees),
        gimbal_lock: d.gimbal_lock,
    })
}

/// The Davenport `order` strings [`intrinsic`] reads.
fn order_schema() -> utoipa::openapi::schema::Object {
    utoipa::openapi::schema::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::String)
        .enum_values(Some(["extrinsic", "intrinsic", "e", "i"]))
        .description(Some(
            "\"extrinsic\" (or \"e\": about the fixed axes) or \"intrinsic\" (or \"i\": the \
             rotating axes).",
        ))
        .build()
}
