//! Batch forms over flat arrays: one operation per single operation, `{name}_batch`, each item
//! exactly the single answer (versor_core::batch::more). Their own request types, rather than
//! one op with a `kind`, because the operands differ (one array, two, two and `t`, three) and
//! a typed schema per op tells a client exactly which fields go together (docs/api.md). Also
//! `identity`, N identity rotations in the batch shape.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::batch::WireLayout;
use super::check::{Call, ItemBytes, angle_out, atol_of, finished, weights_of};
use super::schema;
use super::shapes::{MeanResponse, atol_schema, one, yes};
use super::shapes::{requests, response};
use super::wire::{self, num_list, num_opt};
use super::{BatchArray, Width};
use crate::error::{Error, ErrorCode, Result};
use versor_core::batch::more as kernels;

requests!(
    QuaternionsBatchRequest,
    MagnitudeBatchRequest,
    RelativeBatchRequest,
    AngularDistanceBatchRequest,
    ApproxEqualBatchRequest,
    PowerBatchRequest,
    SlerpBatchRequest,
    MeanBatchRequest,
    IdentityRequest
);

/// Flat quaternions, 4 numbers each in `layout` order.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct QuaternionsBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub quaternions: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MagnitudeBatchRequest {
    /// Flat quaternions, used as rotations.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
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
    #[schema(value_type = Vec<schema::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub b: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AngularDistanceBatchRequest {
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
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
    #[schema(value_type = Vec<schema::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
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
    #[schema(value_type = Vec<schema::Number>)]
    pub quaternions: Vec<f64>,
    /// One exponent per quaternion, or one for all (or one quaternion for all exponents).
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub t: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SlerpBatchRequest {
    /// Flat start rotations: N, or 1 for all.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub q0: Vec<f64>,
    /// Flat end rotations: N, or 1 for all.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub q1: Vec<f64>,
    /// One parameter per item, or one for all: with one q0 and one q1, N values of t sample
    /// one arc.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub t: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
    /// As `slerp`'s, for every item. Default true.
    #[serde(default = "yes")]
    pub shortest: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeanBatchRequest {
    /// The members, flat: 4 numbers each in `layout` order, at least one.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<schema::Number>)]
    pub quaternions: Vec<f64>,
    /// One non-negative weight per member, not all zero. Default: all 1.
    #[serde(
        default,
        deserialize_with = "super::wire::num_list_opt",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = Vec<schema::Number>)]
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

response!(QuaternionsBatchResponse { quaternions });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AnglesBatchResponse {
    /// One angle per item, in [0, π] (or [0, 180] with `degrees`).
    #[serde(serialize_with = "super::wire::floats")]
    pub angles: Vec<f64>,
}

response!(AnglesBatchResponse { angles });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct ApproxEqualBatchResponse {
    /// Per pair: the angle is strictly below `atol`.
    pub equal: Vec<bool>,
    /// Per pair: the angle of âᵢ⁻¹·b̂ᵢ, in [0, π] (or [0, 180] with `degrees`).
    #[serde(serialize_with = "super::wire::floats")]
    pub angles: Vec<f64>,
}

response!(ApproxEqualBatchResponse { angles });

fn count(len: usize, call: &mut Call<'_>, field: &str) -> Result<()> {
    call.check(len / 4, field)
}

/// The answer checked against `--max-response-bytes` (and the memory budget) before anything is
/// computed: as many items as the longest operand, since an operand of one item is used for
/// every item, each of `per_item` bytes; named after `field`, the first operand.
fn answer(call: &mut Call<'_>, items: usize, per_item: ItemBytes, field: &str) -> Result<()> {
    call.check_response(items, per_item, field)
}

fn degrees_out(mut v: Vec<f64>, degrees: bool) -> Vec<f64> {
    if degrees {
        v.iter_mut().for_each(|x| *x = angle_out(*x, true));
    }
    v
}

pub fn inverse_batch(
    req: QuaternionsBatchRequest,
    call: &mut Call<'_>,
) -> Result<QuaternionsBatchResponse> {
    count(req.quaternions.len(), call, "quaternions")?;
    answer(call, req.quaternions.len() / 4, ItemBytes::numbers(4), "quaternions")?;
    let quaternions = kernels::inverse(&req.quaternions, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn relative_batch(
    req: RelativeBatchRequest,
    call: &mut Call<'_>,
) -> Result<QuaternionsBatchResponse> {
    count(req.a.len(), call, "a")?;
    count(req.b.len(), call, "b")?;
    answer(call, req.a.len().max(req.b.len()) / 4, ItemBytes::numbers(4), "a")?;
    let quaternions = kernels::relative(&req.a, &req.b, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn angular_distance_batch(
    req: AngularDistanceBatchRequest,
    call: &mut Call<'_>,
) -> Result<AnglesBatchResponse> {
    count(req.a.len(), call, "a")?;
    count(req.b.len(), call, "b")?;
    answer(call, req.a.len().max(req.b.len()) / 4, ItemBytes::numbers(1), "a")?;
    let angles = kernels::angular_distance(&req.a, &req.b, req.layout.into())?;
    finished(AnglesBatchResponse { angles: degrees_out(angles, req.degrees) })
}

pub fn magnitude_batch(
    req: MagnitudeBatchRequest,
    call: &mut Call<'_>,
) -> Result<AnglesBatchResponse> {
    count(req.quaternions.len(), call, "quaternions")?;
    answer(call, req.quaternions.len() / 4, ItemBytes::numbers(1), "quaternions")?;
    let angles = kernels::magnitude(&req.quaternions, req.layout.into())?;
    finished(AnglesBatchResponse { angles: degrees_out(angles, req.degrees) })
}

pub fn approx_equal_batch(
    req: ApproxEqualBatchRequest,
    call: &mut Call<'_>,
) -> Result<ApproxEqualBatchResponse> {
    count(req.a.len(), call, "a")?;
    count(req.b.len(), call, "b")?;
    let per_pair = ItemBytes::BOOL.and(ItemBytes::numbers(1));
    answer(call, req.a.len().max(req.b.len()) / 4, per_pair, "a")?;
    let atol = atol_of(req.atol, req.degrees)?;
    let (equal, angles) = kernels::approx_equal(&req.a, &req.b, req.layout.into(), atol)?;
    finished(ApproxEqualBatchResponse { equal, angles: degrees_out(angles, req.degrees) })
}

pub fn power_batch(
    req: PowerBatchRequest,
    call: &mut Call<'_>,
) -> Result<QuaternionsBatchResponse> {
    count(req.quaternions.len(), call, "quaternions")?;
    call.check(req.t.len(), "t")?;
    let items = (req.quaternions.len() / 4).max(req.t.len());
    answer(call, items, ItemBytes::numbers(4), "quaternions")?;
    let quaternions = kernels::power(&req.quaternions, &req.t, req.layout.into())?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn slerp_batch(
    req: SlerpBatchRequest,
    call: &mut Call<'_>,
) -> Result<QuaternionsBatchResponse> {
    count(req.q0.len(), call, "q0")?;
    count(req.q1.len(), call, "q1")?;
    call.check(req.t.len(), "t")?;
    let items = (req.q0.len().max(req.q1.len()) / 4).max(req.t.len());
    answer(call, items, ItemBytes::numbers(4), "q0")?;
    let quaternions = kernels::slerp(&req.q0, &req.q1, &req.t, req.layout.into(), req.shortest)?;
    finished(QuaternionsBatchResponse { quaternions })
}

pub fn mean_batch(req: MeanBatchRequest, call: &mut Call<'_>) -> Result<MeanResponse> {
    let n = req.quaternions.len() / 4;
    count(req.quaternions.len(), call, "quaternions")?;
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

/// The bytes one identity quaternion takes in an answer: four numbers of 8 bytes packed; as
/// JSON each number is `1.0` or `0.0` and its comma, 4 bytes, but it is counted as packed too,
/// so that the largest `count` is one figure for every door and encoding (the corpus's
/// `identity/count-above-response` relies on it).
const IDENTITY_BYTES: ItemBytes = ItemBytes { json: 4 * 8, packed: 4 * 8 };

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct IdentityRequest {
    /// How many identity rotations, default 1; 0 gives an empty array. At most `--max-items`,
    /// and the answer at most `--max-response-bytes` (32 bytes per rotation).
    #[serde(default = "one", deserialize_with = "wire::whole_u64")]
    #[schema(schema_with = identity_count_schema)]
    pub count: u64,
    /// The order of the four numbers of each quaternion. Default wxyz.
    #[serde(default)]
    pub layout: WireLayout,
}

fn identity_count_schema() -> utoipa::openapi::schema::Object {
    schema::uint64_schema(
        0,
        "How many identity rotations, default 1; 0 gives an empty array. At most \
         `--max-items`, with an answer of at most `--max-response-bytes` (32 bytes per rotation).",
    )
}

pub fn identity(req: IdentityRequest, call: &mut Call<'_>) -> Result<QuaternionsBatchResponse> {
    let count = usize::try_from(req.count).unwrap_or(usize::MAX);
    call.check(count, "count")?;
    call.check_response(count, IDENTITY_BYTES, "count")?;
    let one: [f64; 4] = match req.layout {
        WireLayout::Wxyz => [1.0, 0.0, 0.0, 0.0],
        WireLayout::Xyzw => [0.0, 0.0, 0.0, 1.0],
    };
    let quaternions = one.iter().copied().cycle().take(4 * count).collect();
    finished(QuaternionsBatchResponse { quaternions })
}

// ---------------------------------------------------------------------------------------------
// The arrays of each operation above, for the binary bodies of both doors (`OpInfo::arrays`).

const Q: Option<Width> = Some(Width::Fixed(4));
const ONE: Option<Width> = Some(Width::Fixed(1));

pub(crate) const INVERSE: &[BatchArray] = &[BatchArray::new("quaternions", Q, Q)];

pub(crate) const RELATIVE: &[BatchArray] = &[
    BatchArray::new("a", Q, None),
    BatchArray::new("b", Q, None),
    BatchArray::new("quaternions", None, Q),
];

pub(crate) const ANGULAR_DISTANCE: &[BatchArray] = &[
    BatchArray::new("a", Q, None),
    BatchArray::new("b", Q, None),
    BatchArray::new("angles", None, ONE),
];

pub(crate) const MAGNITUDE: &[BatchArray] =
    &[BatchArray::new("quaternions", Q, None), BatchArray::new("angles", None, ONE)];

pub(crate) const POWER: &[BatchArray] =
    &[BatchArray::new("quaternions", Q, Q), BatchArray::new("t", ONE, None)];

pub(crate) const SLERP: &[BatchArray] = &[
    BatchArray::new("q0", Q, None),
    BatchArray::new("q1", Q, None),
    BatchArray::new("t", ONE, None),
    BatchArray::new("quaternions", None, Q),
];

pub(crate) const APPROX_EQUAL: &[BatchArray] = &[
    BatchArray::new("a", Q, None),
    BatchArray::new("b", Q, None),
    BatchArray::new("equal", None, ONE),
    BatchArray::new("angles", None, ONE),
];

pub(crate) const MEAN: &[BatchArray] = &[
    BatchArray::new("quaternions", Q, None),
    BatchArray::optional("weights", Width::Fixed(1)),
    // The mean itself: the JSON answer's `{w, x, y, z}` object, as 4 numbers in that order.
    BatchArray::new("quaternion", None, Some(Width::Single(4))),
    BatchArray::new("warnings", None, ONE),
];

/// No array in: a JSON request, its answer as .npy / .npz / raw on `Accept`.
pub(crate) const IDENTITY: &[BatchArray] = &[BatchArray::new("quaternions", None, Q)];
