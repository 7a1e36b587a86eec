//! The rotation family: quaternions used as rotations (normalised first; zero or non-finite is
//! `invalid_quaternion`): rotating a vector, relative rotations and distances, slerp, the
//! mean, Wahba's problem and uniform random rotations.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{
    Call, ItemBytes, angle_out, finished, finite, finite3, quaternion_response, rotation,
    weights_of,
};
use super::schema;
use super::shapes::requests;
use super::shapes::{
    AlignVectorsResponse, AngleResponse, MeanResponse, PairRequest, QuaternionResponse,
    QuaternionsResponse, VectorResponse, one, yes,
};
use super::wire::{self, WireQuaternion, num, num_list_opt, vec3, vec3_list};
use crate::error::{Error, ErrorCode, Result};
use crate::quaternion::Quaternion;
use crate::rotation::{Rotation, Vec3};

requests!(
    RotateVectorRequest,
    AngularDistanceRequest,
    SlerpRequest,
    MeanRequest,
    AlignVectorsRequest,
    RandomRequest
);

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RotateVectorRequest {
    pub q: WireQuaternion,
    /// The vector [x, y, z] to rotate.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = schema::Vector3)]
    pub v: Vec3,
    /// Apply the inverse rotation, R(q)ᵀ v (scipy's `apply(v, inverse=True)`). Default false.
    #[serde(default)]
    pub inverse: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AngularDistanceRequest {
    pub a: WireQuaternion,
    pub b: WireQuaternion,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SlerpRequest {
    pub q0: WireQuaternion,
    pub q1: WireQuaternion,
    /// The interpolation parameter: 0 gives q0, 1 gives q1; any real (extrapolation allowed).
    #[serde(deserialize_with = "num")]
    #[schema(value_type = schema::Number)]
    pub t: f64,
    /// Take the shorter arc (negate q1 when q0·q1 < 0). Default true.
    #[serde(default = "yes")]
    pub shortest: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MeanRequest {
    #[schema(min_items = 1)]
    pub quaternions: Vec<WireQuaternion>,
    /// One non-negative weight per quaternion, not all zero. Default: all 1.
    #[serde(default, deserialize_with = "num_list_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Vec<schema::Number>)]
    pub weights: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AlignVectorsRequest {
    /// The target vectors aᵢ.
    #[serde(deserialize_with = "vec3_list")]
    #[schema(min_items = 1)]
    #[schema(value_type = Vec<schema::Vector3>)]
    pub a: Vec<Vec3>,
    /// The vectors bᵢ to rotate onto aᵢ.
    #[serde(deserialize_with = "vec3_list")]
    #[schema(min_items = 1)]
    #[schema(value_type = Vec<schema::Vector3>)]
    pub b: Vec<Vec3>,
    #[serde(default, deserialize_with = "num_list_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Vec<schema::Number>)]
    pub weights: Option<Vec<f64>>,
    /// The index of the primary pair, aligned exactly (scipy's infinite weight; its entry in
    /// `weights` is ignored), the others fitted about it. Default: none.
    #[serde(default, deserialize_with = "index_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = u64, minimum = 0)]
    pub primary: Option<u64>,
    /// Also return scipy's sensitivity matrix (two or more pairs, no primary). Default false.
    #[serde(default)]
    pub return_sensitivity: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RandomRequest {
    /// The SplitMix64 seed, any unsigned 64-bit integer; the same seed always gives the same
    /// rotations. A whole number in a float's form (`7.0`) is taken as the double it parses to.
    #[serde(deserialize_with = "wire::whole_u64")]
    #[schema(schema_with = seed_schema)]
    pub seed: u64,
    /// How many rotations, default 1; at most `--max-items`, and the answer at most
    /// `--max-response-bytes` (about 120 bytes per rotation).
    #[serde(default = "one", deserialize_with = "wire::whole_u64")]
    #[schema(schema_with = count_schema)]
    pub count: u64,
}

fn seed_schema() -> utoipa::openapi::schema::Object {
    schema::uint64_schema(
        0,
        "The SplitMix64 seed, any unsigned 64-bit integer; the same seed always gives the same \
         rotations. Below 2^64; a whole number in a float's form (`7.0`) is taken as the double it \
         parses to (exactly the number written up to 2^53).",
    )
}

fn count_schema() -> utoipa::openapi::schema::Object {
    schema::uint64_schema(
        1,
        "How many rotations, default 1: at most `--max-items`, with an answer of at most \
         `--max-response-bytes` (about 120 bytes of JSON per rotation).",
    )
}

// ---------------------------------------------------------------------------------------------
// Rotations.

pub fn rotate_vector(req: RotateVectorRequest, _: &mut Call<'_>) -> Result<VectorResponse> {
    let q = rotation(req.q, "q")?;
    let q = if req.inverse { q.inverse() } else { q };
    let v = finite3(req.v, "v")?;
    finished(VectorResponse { vector: q.rotate(v)? })
}

pub fn relative(req: PairRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    quaternion_response(a.relative(b).quaternion())
}

pub fn angular_distance(req: AngularDistanceRequest, _: &mut Call<'_>) -> Result<AngleResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    finished(AngleResponse { angle: angle_out(a.angle_to(b), req.degrees) })
}

pub fn slerp(req: SlerpRequest, _: &mut Call<'_>) -> Result<QuaternionResponse> {
    let (q0, q1) = (rotation(req.q0, "q0")?, rotation(req.q1, "q1")?);
    let t = finite(req.t, "t")?;
    quaternion_response(q0.slerp(q1, t, req.shortest)?.quaternion())
}

pub fn mean(req: MeanRequest, call: &mut Call<'_>) -> Result<MeanResponse> {
    let n = req.quaternions.len();
    call.check(n, "quaternions")?;
    if n == 0 {
        return Err(Error::new(ErrorCode::ShapeMismatch, "the mean of no rotations is undefined")
            .at("quaternions"));
    }
    let weights = weights_of(req.weights, n)?;
    let qs: Vec<Quaternion> = req.quaternions.into_iter().map(Quaternion::from).collect();
    let m = Rotation::mean(&qs, weights.as_deref())?;
    let warnings = if m.unique { vec![] } else { vec!["mean_not_unique".to_string()] };
    finished(MeanResponse { quaternion: m.rotation.quaternion().into(), warnings })
}

pub fn align_vectors(
    req: AlignVectorsRequest,
    call: &mut Call<'_>,
) -> Result<AlignVectorsResponse> {
    call.check(req.a.len().max(req.b.len()), "a")?;
    if req.a.len() != req.b.len() {
        return Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!("{} vectors in a but {} in b", req.a.len(), req.b.len()),
        )
        .at("b"));
    }
    if req.a.is_empty() {
        return Err(
            Error::new(ErrorCode::ShapeMismatch, "at least one pair of vectors is needed").at("a")
        );
    }
    for (name, list) in [("a", &req.a), ("b", &req.b)] {
        for (i, v) in list.iter().enumerate() {
            finite3(*v, format_args!("{name}[{i}]"))?;
        }
    }
    let weights = weights_of(req.weights, req.a.len())?;
    let opts = crate::stats::AlignOptions {
        primary: req.primary.map(|k| usize::try_from(k).unwrap_or(usize::MAX)),
        sensitivity: req.return_sensitivity,
    };
    let al = Rotation::align_vectors_with(&req.a, &req.b, weights.as_deref(), opts)?;
    let warnings = if al.unique { vec![] } else { vec!["rotation_not_unique".to_string()] };
    finished(AlignVectorsResponse {
        quaternion: al.rotation.quaternion().into(),
        rssd: al.rssd,
        warnings,
        sensitivity: al.sensitivity,
    })
}

pub fn random(req: RandomRequest, call: &mut Call<'_>) -> Result<QuaternionsResponse> {
    let count = usize::try_from(req.count).unwrap_or(usize::MAX);
    call.check(count, "count")?;
    if count == 0 {
        return Err(Error::new(ErrorCode::ShapeMismatch, "count must be at least 1").at("count"));
    }
    // `{"w":…,"x":…,"y":…,"z":…}`: four numbers, their names and the braces.
    call.check_response(count, ItemBytes::QUATERNION, "count")?;
    let quaternions =
        Rotation::random(req.seed, count).into_iter().map(|r| r.quaternion().into()).collect();
    finished(QuaternionsResponse { quaternions })
}

/// An optional index (`align_vectors`' `primary`): absent is None; present, an unsigned 64-bit
/// integer as `random`'s `count` is read (a whole number in a float's form included).
pub(crate) fn index_opt<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<u64>, D::Error> {
    wire::whole_u64(d).map(Some)
}
