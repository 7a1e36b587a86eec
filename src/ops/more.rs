//! The rest of scipy's `Rotation` (issue 18, second half): Davenport angles, `approx_equal`
//! and `magnitude`. Requests, responses and validated functions, as in the parent module; the
//! math is in the core (`davenport`, `compare`).

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::wire::{self, AllFinite, WireQuaternion, mat3, num_opt, vec3};
use super::{EulerResponse, Limits, angle_in, angle_out, angles_out, finished, finite3, rotation};
use crate::error::{Error, ErrorCode, Result};
use crate::rotation::{Mat3, Rotation};
use versor_core::compare::{DEFAULT_ATOL, check_atol};
use versor_core::davenport::DavenportAxes;

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromDavenportRequest {
    /// The three axes n₁, n₂, n₃, one per row, in sequence order; normalised by the service.
    /// Adjacent ones must be orthogonal (|n̂₁·n̂₂|, |n̂₂·n̂₃| ≤ 1e-7).
    #[serde(deserialize_with = "mat3")]
    #[schema(value_type = wire::Matrix3)]
    pub axes: Mat3,
    /// "extrinsic" (or "e": about the fixed axes) or "intrinsic" (or "i": the rotating axes).
    #[schema(schema_with = order_schema)]
    pub order: String,
    /// The three angles, in sequence order.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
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
    #[schema(value_type = wire::Matrix3)]
    pub axes: Mat3,
    /// "extrinsic" ("e") or "intrinsic" ("i").
    #[schema(schema_with = order_schema)]
    pub order: String,
    #[serde(default)]
    pub degrees: bool,
}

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

impl AllFinite for ApproxEqualResponse {
    fn all_finite(&self) -> bool {
        self.angle.is_finite()
    }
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

pub fn from_davenport(req: FromDavenportRequest, _: &Limits) -> Result<super::QuaternionResponse> {
    let axes = davenport_axes(req.axes, &req.order)?;
    let mut angles = finite3(req.angles, "angles")?;
    if req.degrees {
        angles = angles.map(f64::to_radians);
    }
    super::quaternion_response(Rotation::from_davenport(axes, angles)?.quaternion())
}

pub fn to_davenport(req: ToDavenportRequest, _: &Limits) -> Result<EulerResponse> {
    let q = rotation(req.q, "q")?;
    let axes = davenport_axes(req.axes, &req.order)?;
    let d = q.to_davenport(axes);
    finished(EulerResponse {
        angles: angles_out(d.angles, req.degrees),
        gimbal_lock: d.gimbal_lock,
    })
}

pub fn magnitude(req: super::QuaternionDegreesRequest, _: &Limits) -> Result<super::AngleResponse> {
    let q = rotation(req.q, "q")?;
    finished(super::AngleResponse { angle: angle_out(q.angle(), req.degrees) })
}

fn atol_schema() -> utoipa::openapi::schema::Object {
    wire::tolerance_schema(
        false,
        "The angle below which a and b are equal, finite and ≥ 0; default 1e-8 rad (scipy's), in \
         degrees with `degrees`.",
    )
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

/// `atol` in radians: the default, or the request's, checked, converted from degrees.
pub(crate) fn atol_of(atol: Option<f64>, degrees: bool) -> Result<f64> {
    match atol {
        None => Ok(DEFAULT_ATOL),
        Some(x) => {
            check_atol(x)?;
            angle_in(x, degrees, "atol")
        }
    }
}

pub fn approx_equal(req: ApproxEqualRequest, _: &Limits) -> Result<ApproxEqualResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    let atol = atol_of(req.atol, req.degrees)?;
    let c = a.approx_equal(b, atol)?;
    finished(ApproxEqualResponse { equal: c.equal, angle: angle_out(c.angle, req.degrees) })
}

// ---------------------------------------------------------------------------------------------
// Batch forms over flat arrays: one operation per single operation, `{name}_batch`, each item
// exactly the single answer (versor_core::batch::more). Their own request types, rather than
// one op with a `kind`, because the operands differ (one array, two, two and `t`, three) and
// a typed schema per op tells a client exactly which fields go together (docs/api.md).

use super::batch::WireLayout;
use super::wire::num_list;
use super::{MeanResponse, weights_of};
use versor_core::batch::more as kernels;

/// Flat quaternions, 4 numbers each in `layout` order.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionsBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub quaternions: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MagnitudeBatchRequest {
    /// Flat quaternions, used as rotations.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub quaternions: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
    #[serde(default)]
    pub degrees: bool,
}

/// Two flat arrays of rotations: N with N, or 1 with N (broadcast).
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RelativeBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub b: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AngularDistanceBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub b: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ApproxEqualBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub b: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
    /// As `approx_equal`'s: one tolerance for every pair, default 1e-8 rad.
    #[serde(default, deserialize_with = "num_opt", skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = atol_schema)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PowerBatchRequest {
    /// Flat quaternions (four numbers, not normalised: `power` is algebra).
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub quaternions: Vec<f64>,
    /// One exponent per quaternion, or one for all (or one quaternion for all exponents).
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub t: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SlerpBatchRequest {
    /// Flat start rotations: N, or 1 for all.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub q0: Vec<f64>,
    /// Flat end rotations: N, or 1 for all.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub q1: Vec<f64>,
    /// One parameter per item, or one for all: with one q0 and one q1, N values of t sample
    /// one arc.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub t: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
    /// As `slerp`'s, for every item. Default true.
    #[serde(default = "super::yes")]
    pub shortest: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeanBatchRequest {
    /// The members, flat: 4 numbers each in `layout` order, at least one.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<wire::Number>)]
    pub quaternions: Vec<f64>,
    /// One non-negative weight per member, not all zero. Default: all 1.
    #[serde(
        default,
        deserialize_with = "super::wire::num_list_opt",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Vec<wire::Number>)]
    pub weights: Option<Vec<f64>>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct QuaternionsBatchResponse {
    /// One quaternion per item, flat, in `layout` order.
    #[serde(serialize_with = "super::wire::floats")]
    pub quaternions: Vec<f64>,
}

impl AllFinite for QuaternionsBatchResponse {
    fn all_finite(&self) -> bool {
        self.quaternions.iter().all(|x| x.is_finite())
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AnglesBatchResponse {
    /// One angle per item, in [0, π] (or [0, 180] with `degrees`).
    #[serde(serialize_with = "super::wire::floats")]
    pub angles: Vec<f64>,
}

impl AllFinite for AnglesBatchResponse {
    fn all_finite(&self) -> bool {
        self.angles.iter().all(|x| x.is_finite())
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct ApproxEqualBatchResponse {
    /// Per pair: the angle is strictly below `atol`.
    pub equal: Vec<bool>,
    /// Per pair: the angle of âᵢ⁻¹·b̂ᵢ, in [0, π] (or [0, 180] with `degrees`).
    #[serde(serialize_with = "super::wire::floats")]
    pub angles: Vec<f64>,
}

impl AllFinite for ApproxEqualBatchResponse {
    fn all_finite(&self) -> bool {
        self.angles.iter().all(|x| x.is_finite())
    }
}

fn count(len: usize, limits: &Limits, field: &str) -> Result<()> {
    limits.check(len / 4, field)
}

fn degrees_out(mut v: Vec<f64>, degrees: bool) -> Vec<f64> {
    if degrees {
        v.iter_mut().for_each(|x| *x = angle_out(*x, true));
    }
    v
}

pub fn inverse_batch(
    req: QuaternionsBatchRequest,
    limits: &Limits,
) -> Result<QuaternionsBatchResponse> {
    count(req.quaternions.len(), limits, "quaternions")?;
    let quaternions = kernels::inverse(&req.quaternions, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn relative_batch(
    req: RelativeBatchRequest,
    limits: &Limits,
) -> Result<QuaternionsBatchResponse> {
    count(req.a.len(), limits, "a")?;
    count(req.b.len(), limits, "b")?;
    let quaternions = kernels::relative(&req.a, &req.b, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn angular_distance_batch(
    req: AngularDistanceBatchRequest,
    limits: &Limits,
) -> Result<AnglesBatchResponse> {
    count(req.a.len(), limits, "a")?;
    count(req.b.len(), limits, "b")?;
    let angles = kernels::angular_distance(&req.a, &req.b, req.layout.into())?;
    finished(AnglesBatchResponse { angles: degrees_out(angles, req.degrees) })
}

pub fn magnitude_batch(req: MagnitudeBatchRequest, limits: &Limits) -> Result<AnglesBatchResponse> {
    count(req.quaternions.len(), limits, "quaternions")?;
    let angles = kernels::magnitude(&req.quaternions, req.layout.into())?;
    finished(AnglesBatchResponse { angles: degrees_out(angles, req.degrees) })
}

pub fn approx_equal_batch(
    req: ApproxEqualBatchRequest,
    limits: &Limits,
) -> Result<ApproxEqualBatchResponse> {
    count(req.a.len(), limits, "a")?;
    count(req.b.len(), limits, "b")?;
    let atol = atol_of(req.atol, req.degrees)?;
    let (equal, angles) = kernels::approx_equal(&req.a, &req.b, req.layout.into(), atol)?;
    finished(ApproxEqualBatchResponse { equal, angles: degrees_out(angles, req.degrees) })
}

pub fn power_batch(req: PowerBatchRequest, limits: &Limits) -> Result<QuaternionsBatchResponse> {
    count(req.quaternions.len(), limits, "quaternions")?;
    limits.check(req.t.len(), "t")?;
    let quaternions = kernels::power(&req.quaternions, &req.t, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn slerp_batch(req: SlerpBatchRequest, limits: &Limits) -> Result<QuaternionsBatchResponse> {
    count(req.q0.len(), limits, "q0")?;
    count(req.q1.len(), limits, "q1")?;
    limits.check(req.t.len(), "t")?;
    let quaternions = kernels::slerp(&req.q0, &req.q1, &req.t, req.layout.into(), req.shortest)?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn mean_batch(req: MeanBatchRequest, limits: &Limits) -> Result<MeanResponse> {
    let n = req.quaternions.len() / 4;
    count(req.quaternions.len(), limits, "quaternions")?;
    if !req.quaternions.len().is_multiple_of(4) {
        return Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!("{} numbers are not a whole number of quaternions", req.quaternions.len()),
        )
        .at("quaternions"));
    }
    if n == 0 {
        return Err(Error::new(ErrorCode::ShapeMismatch, "the mean of no rotations is undefined")
            .at("quaternions"));
    }
    let weights = weights_of(req.weights, n)?;
    let m = kernels::mean(&req.quaternions, weights.as_deref(), req.layout.into())?;
    let warnings = if m.unique { vec![] } else { vec!["mean_not_unique".to_string()] };
    finished(MeanResponse { quaternion: m.rotation.quaternion().into(), warnings })
}

// ---------------------------------------------------------------------------------------------
// identity: N identity rotations in the batch shape, for a client that builds a batch around
// them (scipy's `Rotation.identity(num)`).

/// The bytes one identity quaternion takes in an answer: four numbers of 8 bytes, the packed
/// protobuf form and the larger of the two (each JSON number is `1.0` or `0.0` and its comma,
/// 4 bytes). Exact, not a worst case, since every item is known before it is computed.
const IDENTITY_BYTES: usize = 4 * 8;

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IdentityRequest {
    /// How many identity rotations, default 1; 0 gives an empty array. At most `--max-items`,
    /// and the answer at most `--max-response-bytes` (32 bytes per rotation).
    #[serde(default = "super::one", deserialize_with = "wire::whole_u64")]
    #[schema(schema_with = identity_count_schema)]
    pub count: u64,
    /// The order of the four numbers of each quaternion. Default wxyz.
    #[serde(default)]
    pub layout: WireLayout,
}

fn identity_count_schema() -> utoipa::openapi::schema::Object {
    wire::uint64_schema(
        0,
        "How many identity rotations, default 1; 0 gives an empty array. At most \
         `--max-items`, with an answer of at most `--max-response-bytes` (32 bytes per rotation).",
    )
}

pub fn identity(req: IdentityRequest, limits: &Limits) -> Result<QuaternionsBatchResponse> {
    let count = usize::try_from(req.count).unwrap_or(usize::MAX);
    limits.check(count, "count")?;
    limits.check_response(count, IDENTITY_BYTES, "count")?;
    let one: [f64; 4] = match req.layout {
        WireLayout::Wxyz => [1.0, 0.0, 0.0, 0.0],
        WireLayout::Xyzw => [0.0, 0.0, 0.0, 1.0],
    };
    let quaternions = one.iter().copied().cycle().take(4 * count).collect();
    finished(QuaternionsBatchResponse { quaternions })
}

/// An optional index (`align_vectors`' `primary`): absent is None; present, an unsigned 64-bit
/// integer as `random`'s `count` is read (a whole number in a float's form included).
pub(crate) fn index_opt<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<u64>, D::Error> {
    wire::whole_u64(d).map(Some)
}
