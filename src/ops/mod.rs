//! The operation table: every operation of the contract as one function from a request struct to
//! a response struct, with all validation done here, once. The HTTP and gRPC front doors are
//! adapters over these functions and hold no math or checks of their own.
//!
//! Each operation has one canonical snake_case name: the corpus `op`, the HTTP path
//! `POST /v1/{op}` and the gRPC method (PascalCase). The table (`op_table!`) is the one list:
//! it gives every operation a type implementing [`Operation`] (its row as [`OpInfo`], its JSON
//! and protobuf types, its function), and the front doors, the OpenAPI document, the gRPC
//! client and [`call_json`] are generic code over that trait, reached through [`each_op`] and
//! [`with_op`]. Nothing outside this file lists the operations.

pub mod batch;
pub mod compute;
mod fast;
pub mod json;
pub mod more;
pub mod motion;
pub mod spline;
pub mod wire;

use std::fmt;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::error::{Error, ErrorCode, Result};
use crate::euler::EulerSequence;
use crate::matrix::{MatrixOptions, matrix_of_quaternion};
use crate::quaternion::Quaternion;
use crate::rotation::{Mat3, Rotation, Vec3};
use wire::{AllFinite, WireQuaternion, mat3, num, num_list_opt, num_opt, vec3, vec3_list};

pub use batch::{
    ComposeRequest, ComposeResponse, ConvertRequest, ConvertResponse, RotateVectorsRequest,
    RotateVectorsResponse, compose, convert, rotate_vectors,
};
pub use json::{call_json, parse_json, to_json};
pub use more::{
    AnglesBatchResponse, AngularDistanceBatchRequest, ApproxEqualBatchRequest,
    ApproxEqualBatchResponse, MagnitudeBatchRequest, MeanBatchRequest, PowerBatchRequest,
    QuaternionsBatchRequest, QuaternionsBatchResponse, RelativeBatchRequest, SlerpBatchRequest,
    angular_distance_batch, approx_equal_batch, inverse_batch, magnitude_batch, mean_batch,
    power_batch, relative_batch, slerp_batch,
};
pub use more::{
    ApproxEqualRequest, ApproxEqualResponse, FromDavenportRequest, ToDavenportRequest,
    approx_equal, from_davenport, magnitude, to_davenport,
};
pub use more::{IdentityRequest, identity};
pub use motion::{
    AngularVelocityRequest, AngularVelocityResponse, IntegrateRequest, InterpolateRequest,
    QuaternionDerivativeRequest, WireFrame, angular_velocity, integrate, interpolate,
    quaternion_derivative,
};
pub use spline::{SplineRequest, SplineResponse, spline};

/// Limits that protect the service. They live in the core so that both front doors enforce the
/// same ones with the same error (`batch_too_large`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// The most items one request may carry: list lengths, batch items, `random`'s `count`.
    pub max_items: usize,
    /// The largest answer one request may produce, in bytes of JSON, estimated from the
    /// request before anything is computed (`--max-response-bytes`, default 64 MiB). Larger is
    /// `batch_too_large`, so a 30-byte `random` cannot ask for a gigabyte.
    pub max_response_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_items: 10_000_000, max_response_bytes: 64 * 1024 * 1024 }
    }
}

/// The most bytes one JSON number of an answer takes (`-2.2250738585072014e-308`) and its
/// comma: answer sizes are estimated from this worst case, never from the numbers' values.
pub const JSON_NUMBER_BYTES: usize = 25;

/// The most JSON bytes of one `{"w":…,"x":…,"y":…,"z":…}` in an answer.
pub const QUATERNION_JSON_BYTES: usize = 4 * JSON_NUMBER_BYTES + 20;

impl Limits {
    fn check(&self, n: usize, field: &str) -> Result<()> {
        if n > self.max_items {
            return Err(Error::new(
                ErrorCode::BatchTooLarge,
                format!("{n} items exceed the limit of {} per request", self.max_items),
            )
            .at(field));
        }
        compute::note_items(n);
        Ok(())
    }

    /// Bounds the answer of `items` items of `item_bytes` JSON bytes each (see
    /// [`Limits::max_response_bytes`]), and charges it to the memory budget of the call being
    /// served ([`compute::reserve_response`]). Called by the operations whose answer grows with
    /// the request, after parsing and before computing.
    pub fn check_response(&self, items: usize, item_bytes: usize, field: &str) -> Result<()> {
        let bytes = items.saturating_mul(item_bytes).saturating_add(64);
        if bytes > self.max_response_bytes {
            return Err(Error::new(
                ErrorCode::BatchTooLarge,
                format!(
                    "the answer would take about {bytes} bytes, over the limit of {} per response",
                    self.max_response_bytes
                ),
            )
            .at(field));
        }
        compute::reserve_response(bytes).map_err(|e| e.at(field))
    }
}

/// The operation families of the contract's table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    Algebra,
    Rotation,
    Conversion,
    Batch,
}

impl Family {
    /// The OpenAPI tag and the docs' heading.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Family::Algebra => "algebra",
            Family::Rotation => "rotation",
            Family::Conversion => "conversion",
            Family::Batch => "batch",
        }
    }
}

/// Where an operation's work runs. Both doors read this column, so heavy work is scheduled
/// the same way whichever door it came through.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Work {
    /// Microseconds at most for any request of sane size: computed on the async worker that
    /// read it, unless the message itself is large ([`compute::LARGE_MESSAGE_BYTES`]).
    Light,
    /// Cost that a small request can make large (`random`'s `count`) or that always involves a
    /// decomposition over every item (`mean`, `align_vectors`): always on the compute pool.
    Heavy,
}

/// How an operation's answer grows with its request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    /// A fixed, small shape (a quaternion, a matrix, a number): under 1 KiB of JSON.
    Fixed,
    /// Proportional to the number of items: the answers that compression can pay for, and
    /// the ones a response-size bound must be checked against.
    Items,
}

/// One row of the operation table: what the front doors, the OpenAPI document, the corpus
/// and the docs need to know about an operation, beyond its types.
#[derive(Debug, Clone, Copy)]
pub struct OpInfo {
    /// The canonical snake_case name: the corpus `op` and the HTTP path `/v1/{name}`.
    pub name: &'static str,
    /// The gRPC method name.
    pub pascal: &'static str,
    pub family: Family,
    pub work: Work,
    pub output: Output,
    /// One line for the OpenAPI summary and `--help`.
    pub summary: &'static str,
    /// The HTTP route, `/v1/{name}`.
    pub http_path: &'static str,
    /// The gRPC path, `/versor.v1.VersorService/{Pascal}`.
    pub grpc_path: &'static str,
}

/// An operation of the table, with its types: the JSON request and response (also the
/// OpenAPI schemas), and the protobuf messages of its RPC, each pair convertible into the
/// other. Generic code over `O: Operation` is all the front doors hold; [`each_op`] and
/// [`with_op`] reach every operation or one by name.
pub trait Operation: 'static {
    const INFO: OpInfo;
    type Request: DeserializeOwned
        + Serialize
        + ToSchema
        + TryFrom<Self::PbRequest, Error = Error>
        + Send
        + 'static;
    type Response: Serialize
        + ToSchema
        + TryFrom<Self::PbResponse, Error: fmt::Debug>
        + Send
        + 'static;
    type PbRequest: prost::Message + Default + From<Self::Request> + Send + 'static;
    type PbResponse: prost::Message + Default + From<Self::Response> + Send + 'static;

    /// The operation itself: validation and the core's math.
    fn run(req: Self::Request, limits: &Limits) -> Result<Self::Response>;
}

/// Something done once per operation, in the table's order ([`each_op`]).
pub trait EachOp {
    fn visit<O: Operation>(&mut self);
}

/// Something done with one operation, chosen by name at run time ([`with_op`]).
pub trait WithOp {
    type Output;
    fn visit<O: Operation>(self) -> Self::Output;
}

/// The table. Each row: `(name, Pascal, Request, Response, Family, Work, Output, "summary")`.
/// Adding an operation is one row here, its function below, its two protobuf messages and
/// RPC in proto/, and its vectors in the corpus (docs/architecture.md).
macro_rules! op_table {
    ($m:ident) => {
        $m! {
            (add, Add, PairRequest, QuaternionResponse, Algebra, Light, Fixed, "Sum a + b"),
            (subtract, Subtract, PairRequest, QuaternionResponse, Algebra, Light, Fixed, "Difference a − b"),
            (multiply, Multiply, PairRequest, QuaternionResponse, Algebra, Light, Fixed, "Hamilton product a·b"),
            (conjugate, Conjugate, QuaternionRequest, QuaternionResponse, Algebra, Light, Fixed, "Conjugate q*"),
            (norm, Norm, QuaternionRequest, NormResponse, Algebra, Light, Fixed, "Norm |q|"),
            (normalize, Normalize, QuaternionRequest, QuaternionResponse, Algebra, Light, Fixed, "Unit quaternion q/|q| (sign kept)"),
            (inverse, Inverse, QuaternionRequest, QuaternionResponse, Algebra, Light, Fixed, "Inverse q*/|q|²"),
            (divide_left, DivideLeft, PairRequest, QuaternionResponse, Algebra, Light, Fixed, "Left division a⁻¹·b"),
            (divide_right, DivideRight, PairRequest, QuaternionResponse, Algebra, Light, Fixed, "Right division a·b⁻¹"),
            (dot, Dot, PairRequest, DotResponse, Algebra, Light, Fixed, "4-D dot product a·b"),
            (exp, Exp, QuaternionRequest, QuaternionResponse, Algebra, Light, Fixed, "Quaternion exponential"),
            (log, Log, QuaternionRequest, QuaternionResponse, Algebra, Light, Fixed, "Principal quaternion logarithm"),
            (power, Power, PowerRequest, QuaternionResponse, Algebra, Light, Fixed, "Power exp(t·log(q/|q|))"),
            (rotate_vector, RotateVector, RotateVectorRequest, VectorResponse, Rotation, Light, Fixed, "Rotate a vector: R(q) v"),
            (relative, Relative, PairRequest, QuaternionResponse, Rotation, Light, Fixed, "Relative rotation â⁻¹·b̂"),
            (angular_distance, AngularDistance, AngularDistanceRequest, AngleResponse, Rotation, Light, Fixed, "Angle between two rotations"),
            (slerp, Slerp, SlerpRequest, QuaternionResponse, Rotation, Light, Fixed, "Spherical linear interpolation"),
            (mean, Mean, MeanRequest, MeanResponse, Rotation, Heavy, Fixed, "Weighted mean rotation (Markley 2007)"),
            (align_vectors, AlignVectors, AlignVectorsRequest, AlignVectorsResponse, Rotation, Heavy, Fixed, "Rotation best aligning b to a (Wahba)"),
            (random, Random, RandomRequest, QuaternionsResponse, Rotation, Heavy, Items, "Uniform random rotations from a seed"),
            (from_axis_angle, FromAxisAngle, FromAxisAngleRequest, QuaternionResponse, Conversion, Light, Fixed, "Axis-angle to quaternion"),
            (to_axis_angle, ToAxisAngle, QuaternionDegreesRequest, AxisAngleResponse, Conversion, Light, Fixed, "Quaternion to axis-angle"),
            (from_rotation_vector, FromRotationVector, FromRotationVectorRequest, QuaternionResponse, Conversion, Light, Fixed, "Rotation vector to quaternion"),
            (to_rotation_vector, ToRotationVector, QuaternionDegreesRequest, RotationVectorResponse, Conversion, Light, Fixed, "Quaternion to rotation vector"),
            (from_matrix, FromMatrix, FromMatrixRequest, QuaternionResponse, Conversion, Light, Fixed, "Rotation matrix to quaternion (Shepperd)"),
            (to_matrix, ToMatrix, QuaternionRequest, MatrixResponse, Conversion, Light, Fixed, "Quaternion to rotation matrix"),
            (from_euler, FromEuler, FromEulerRequest, QuaternionResponse, Conversion, Light, Fixed, "Euler angles to quaternion"),
            (to_euler, ToEuler, ToEulerRequest, EulerResponse, Conversion, Light, Fixed, "Quaternion to Euler angles"),
            (from_mrp, FromMrp, FromMrpRequest, QuaternionResponse, Conversion, Light, Fixed, "Modified Rodrigues parameters to quaternion"),
            (to_mrp, ToMrp, QuaternionRequest, MrpResponse, Conversion, Light, Fixed, "Quaternion to modified Rodrigues parameters"),
            (convert, Convert, ConvertRequest, ConvertResponse, Batch, Light, Items, "Convert many rotations between any two representations"),
            (rotate_vectors, RotateVectors, RotateVectorsRequest, RotateVectorsResponse, Batch, Light, Items, "Rotate many vectors (N by N, or all by one)"),
            (compose, Compose, ComposeRequest, ComposeResponse, Batch, Light, Items, "Many Hamilton products aᵢ·bᵢ at once"),
            (from_davenport, FromDavenport, FromDavenportRequest, QuaternionResponse, Conversion, Light, Fixed, "Davenport angles (any three axes) to quaternion"),
            (to_davenport, ToDavenport, ToDavenportRequest, EulerResponse, Conversion, Light, Fixed, "Quaternion to Davenport angles"),
            (magnitude, Magnitude, QuaternionDegreesRequest, AngleResponse, Rotation, Light, Fixed, "Rotation angle of q, in [0, π]"),
            (approx_equal, ApproxEqual, ApproxEqualRequest, ApproxEqualResponse, Rotation, Light, Fixed, "Whether two rotations are equal within an angle"),
            (inverse_batch, InverseBatch, QuaternionsBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many inverses q*/|q|² at once"),
            (relative_batch, RelativeBatch, RelativeBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many relative rotations âᵢ⁻¹·b̂ᵢ at once"),
            (angular_distance_batch, AngularDistanceBatch, AngularDistanceBatchRequest, AnglesBatchResponse, Batch, Light, Items, "Many angles between rotations at once"),
            (magnitude_batch, MagnitudeBatch, MagnitudeBatchRequest, AnglesBatchResponse, Batch, Light, Items, "Many rotation angles at once"),
            (power_batch, PowerBatch, PowerBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many powers exp(tᵢ·log(qᵢ/|qᵢ|)) at once"),
            (slerp_batch, SlerpBatch, SlerpBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many slerps, a t per item, at once"),
            (approx_equal_batch, ApproxEqualBatch, ApproxEqualBatchRequest, ApproxEqualBatchResponse, Batch, Light, Items, "Many rotation comparisons within an angle at once"),
            (mean_batch, MeanBatch, MeanBatchRequest, MeanResponse, Batch, Heavy, Fixed, "Weighted mean rotation of a flat array (Markley 2007)"),
            (angular_velocity, AngularVelocity, AngularVelocityRequest, AngularVelocityResponse, Rotation, Light, Fixed, "Angular velocity from two orientations and a time step"),
            (quaternion_derivative, QuaternionDerivative, QuaternionDerivativeRequest, QuaternionResponse, Rotation, Light, Fixed, "Quaternion derivative q̇ = ½·q·ω (body) or ½·ω·q (world)"),
            (integrate, Integrate, IntegrateRequest, QuaternionsResponse, Rotation, Light, Items, "Orientations from angular-velocity samples (exact per step)"),
            (interpolate, Interpolate, InterpolateRequest, QuaternionsResponse, Rotation, Light, Items, "Keyframe interpolation, piecewise slerp (scipy Slerp)"),
            (identity, Identity, IdentityRequest, QuaternionsBatchResponse, Batch, Heavy, Items, "N identity rotations as a flat array (scipy Rotation.identity)"),
            (spline, Spline, SplineRequest, SplineResponse, Rotation, Heavy, Items, "Rotation spline, C² through the keys, with rates (scipy RotationSpline)"),
        }
    };
}

macro_rules! expand_table {
    ($(($name:ident, $pascal:ident, $req:ident, $resp:ident, $family:ident, $work:ident, $output:ident, $summary:literal)),* $(,)?) => {
        /// One type per operation, named as its RPC: `op::Multiply` is `multiply`.
        pub mod op {
            $(
                #[doc = $summary]
                #[derive(Debug, Clone, Copy)]
                pub struct $pascal;
            )*
        }

        paste::paste! {
            $(
                impl Operation for op::$pascal {
                    const INFO: OpInfo = OpInfo {
                        name: stringify!($name),
                        pascal: stringify!($pascal),
                        family: Family::$family,
                        work: Work::$work,
                        output: Output::$output,
                        summary: $summary,
                        http_path: concat!("/v1/", stringify!($name)),
                        grpc_path: concat!("/versor.v1.VersorService/", stringify!($pascal)),
                    };
                    type Request = $req;
                    type Response = $resp;
                    type PbRequest = crate::grpc::pb::[<$pascal Request>];
                    type PbResponse = crate::grpc::pb::[<$pascal Response>];

                    fn run(req: $req, limits: &Limits) -> Result<$resp> {
                        $name(req, limits)
                    }
                }
            )*
        }

        /// Every operation, in the contract's order.
        pub const OPS: &[OpInfo] = &[$(<op::$pascal as Operation>::INFO),*];

        /// Calls `v.visit::<O>()` for every operation, in the contract's order.
        pub fn each_op(v: &mut impl EachOp) {
            $(v.visit::<op::$pascal>();)*
        }

        /// Calls `v.visit::<O>()` for the operation named `name`; `None` when there is none.
        pub fn with_op<V: WithOp>(name: &str, v: V) -> Option<V::Output> {
            match name {
                $(stringify!($name) => Some(v.visit::<op::$pascal>()),)*
                _ => None,
            }
        }
    };
}
op_table!(expand_table);
// The gRPC door expands the table once more, for the method names of tonic's service trait.
pub(crate) use op_table;

/// Looks an operation up by its canonical name.
#[must_use]
pub fn op_info(name: &str) -> Option<&'static OpInfo> {
    OPS.iter().find(|op| op.name == name)
}

// ---------------------------------------------------------------------------------------------
// Requests. Unknown fields are refused: a mistyped option must not silently take its default.

fn yes() -> bool {
    true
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

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PowerRequest {
    pub q: WireQuaternion,
    /// The exponent, any finite real.
    #[serde(deserialize_with = "num")]
    #[schema(value_type = wire::Number)]
    pub t: f64,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RotateVectorRequest {
    pub q: WireQuaternion,
    /// The vector [x, y, z] to rotate.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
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
    #[schema(value_type = wire::Number)]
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
    #[schema(value_type = Vec<wire::Number>)]
    pub weights: Option<Vec<f64>>,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AlignVectorsRequest {
    /// The target vectors aᵢ.
    #[serde(deserialize_with = "vec3_list")]
    #[schema(min_items = 1)]
    #[schema(value_type = Vec<wire::Vector3>)]
    pub a: Vec<Vec3>,
    /// The vectors bᵢ to rotate onto aᵢ.
    #[serde(deserialize_with = "vec3_list")]
    #[schema(min_items = 1)]
    #[schema(value_type = Vec<wire::Vector3>)]
    pub b: Vec<Vec3>,
    #[serde(default, deserialize_with = "num_list_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Vec<wire::Number>)]
    pub weights: Option<Vec<f64>>,
    /// The index of the primary pair, aligned exactly (scipy's infinite weight; its entry in
    /// `weights` is ignored), the others fitted about it. Default: none.
    #[serde(
        default,
        deserialize_with = "more::index_opt",
        skip_serializing_if = "Option::is_none"
    )]
    #[schema(value_type = u64, minimum = 0)]
    pub primary: Option<u64>,
    /// Also return scipy's sensitivity matrix (two or more pairs, no primary). Default false.
    #[serde(default)]
    pub return_sensitivity: bool,
}

fn one() -> u64 {
    1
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

/// Also `convert`'s (src/ops/batch.rs).
pub(crate) fn matrix_tolerance_schema() -> utoipa::openapi::schema::Object {
    wire::tolerance_schema(true, "The largest accepted max|RᵀR − I|, finite and > 0; default 1e-6.")
}

fn seed_schema() -> utoipa::openapi::schema::Object {
    wire::uint64_schema(
        0,
        "The SplitMix64 seed, any unsigned 64-bit integer; the same seed always gives the same \
         rotations. Below 2^64; a whole number in a float's form (`7.0`) is taken as the double it \
         parses to (exactly the number written up to 2^53).",
    )
}

fn count_schema() -> utoipa::openapi::schema::Object {
    wire::uint64_schema(
        1,
        "How many rotations, default 1: at most `--max-items`, with an answer of at most \
         `--max-response-bytes` (about 120 bytes of JSON per rotation).",
    )
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromAxisAngleRequest {
    /// The rotation axis; normalised by the service. Zero only with angle 0.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
    pub axis: Vec3,
    #[serde(deserialize_with = "num")]
    #[schema(value_type = wire::Number)]
    pub angle: f64,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromRotationVectorRequest {
    /// axis · angle.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
    pub rotation_vector: Vec3,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromMatrixRequest {
    /// Row-major 3×3.
    #[serde(deserialize_with = "mat3")]
    #[schema(value_type = wire::Matrix3)]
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
    #[schema(value_type = wire::EulerSequence)]
    pub seq: String,
    /// The three angles, in sequence order.
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
    pub angles: Vec3,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ToEulerRequest {
    pub q: WireQuaternion,
    #[schema(value_type = wire::EulerSequence)]
    pub seq: String,
    #[serde(default)]
    pub degrees: bool,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FromMrpRequest {
    /// Modified Rodrigues parameters p = â·tan(θ/4).
    #[serde(deserialize_with = "vec3")]
    #[schema(value_type = wire::Vector3)]
    pub mrp: Vec3,
}

// ---------------------------------------------------------------------------------------------
// Responses.

macro_rules! all_finite {
    ($ty:ident { $($field:ident),* }) => {
        impl AllFinite for $ty {
            fn all_finite(&self) -> bool {
                true $(&& self.$field.all_finite())*
            }
        }
    };
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct QuaternionResponse {
    #[schema(value_type = wire::QuaternionResult)]
    pub quaternion: WireQuaternion,
}
all_finite!(QuaternionResponse { quaternion });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct NormResponse {
    pub norm: f64,
}
all_finite!(NormResponse { norm });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct DotResponse {
    pub dot: f64,
}
all_finite!(DotResponse { dot });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AngleResponse {
    /// In [0, π] (or [0, 180] with `degrees`).
    pub angle: f64,
}
all_finite!(AngleResponse { angle });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct VectorResponse {
    #[schema(value_type = wire::Vector3Result)]
    pub vector: Vec3,
}
all_finite!(VectorResponse { vector });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct RotationVectorResponse {
    #[schema(value_type = wire::Vector3Result)]
    pub rotation_vector: Vec3,
}
all_finite!(RotationVectorResponse { rotation_vector });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MatrixResponse {
    #[schema(value_type = wire::Matrix3Result)]
    pub matrix: Mat3,
}
all_finite!(MatrixResponse { matrix });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AxisAngleResponse {
    /// Unit axis; [1, 0, 0] for the identity.
    #[schema(value_type = wire::Vector3Result)]
    pub axis: Vec3,
    /// In [0, π] (or [0, 180] with `degrees`).
    pub angle: f64,
}
all_finite!(AxisAngleResponse { axis, angle });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct EulerResponse {
    /// In sequence order: first and third in [−π, π], second in [−π/2, π/2] (Tait–Bryan) or
    /// [0, π] (proper Euler).
    #[schema(value_type = wire::Vector3Result)]
    pub angles: Vec3,
    /// The middle angle is within 1e-7 rad of a singular value; the angles still reproduce the
    /// rotation, but the first and third are then poorly separated.
    pub gimbal_lock: bool,
}
all_finite!(EulerResponse { angles, gimbal_lock });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MrpResponse {
    #[schema(value_type = wire::Vector3Result)]
    pub mrp: Vec3,
}
all_finite!(MrpResponse { mrp });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct MeanResponse {
    #[schema(value_type = wire::QuaternionResult)]
    pub quaternion: WireQuaternion,
    /// `mean_not_unique` when the largest eigenvalue is repeated.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}
all_finite!(MeanResponse { quaternion });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct AlignVectorsResponse {
    #[schema(value_type = wire::QuaternionResult)]
    pub quaternion: WireQuaternion,
    /// √(Σ wᵢ‖aᵢ − R bᵢ‖²), as scipy's `rssd`.
    pub rssd: f64,
    /// `rotation_not_unique` when the pairs do not determine the rotation.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// scipy's sensitivity matrix, with `return_sensitivity` only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<wire::Matrix3Result>)]
    pub sensitivity: Option<Mat3>,
}
all_finite!(AlignVectorsResponse { quaternion, rssd, sensitivity });

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct QuaternionsResponse {
    #[schema(value_type = Vec<wire::QuaternionResult>)]
    pub quaternions: Vec<WireQuaternion>,
}
all_finite!(QuaternionsResponse { quaternions });

// ---------------------------------------------------------------------------------------------
// Validation helpers: the field names here are the wire names, so errors point at the request.

// The field is `impl Display` so that names like `matrix[1][2]` are only formatted for an error:
// formatting them eagerly cost from_matrix a fifth of its whole request (12 `format!`s).
fn finite(x: f64, field: impl fmt::Display) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::new(ErrorCode::NonFiniteInput, format!("{x} is not a finite number"))
            .at(field.to_string()))
    }
}

fn finite3(v: Vec3, field: impl fmt::Display) -> Result<Vec3> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            finite(*x, format_args!("{field}[{i}]"))?;
        }
    }
    Ok(v)
}

/// A quaternion as four numbers (algebra): only finiteness is required.
fn algebraic(q: WireQuaternion, field: &str) -> Result<Quaternion> {
    let q = Quaternion::from(q);
    if !q.is_finite() {
        return Err(Error::new(
            ErrorCode::NonFiniteInput,
            "every component of the quaternion must be finite",
        )
        .at(field));
    }
    Ok(q)
}

/// A quaternion used as a rotation: normalised; zero or non-finite is `invalid_quaternion`.
fn rotation(q: WireQuaternion, field: &str) -> Result<Rotation> {
    Rotation::new(q.into()).map_err(|e| e.at(field))
}

fn seq(s: &str) -> Result<EulerSequence> {
    s.parse::<EulerSequence>().map_err(|e: Error| e.at("seq"))
}

fn angle_in(x: f64, degrees: bool, field: &str) -> Result<f64> {
    let x = finite(x, field)?;
    Ok(if degrees { x.to_radians() } else { x })
}

fn angle_out(x: f64, degrees: bool) -> f64 {
    if degrees { x.to_degrees() } else { x }
}

fn angles_out(v: Vec3, degrees: bool) -> Vec3 {
    v.map(|x| angle_out(x, degrees))
}

/// The last guard before a response leaves the core.
fn finished<T: AllFinite>(resp: T) -> Result<T> {
    if resp.all_finite() {
        Ok(resp)
    } else {
        Err(Error::new(ErrorCode::Overflow, "the result is not representable as a finite number"))
    }
}

fn quaternion_response(q: Quaternion) -> Result<QuaternionResponse> {
    finished(QuaternionResponse { quaternion: q.into() })
}

// ---------------------------------------------------------------------------------------------
// Algebra.

pub fn add(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.add(algebraic(req.b, "b")?)?)
}

pub fn subtract(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.sub(algebraic(req.b, "b")?)?)
}

pub fn multiply(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.a, "a")?.mul(algebraic(req.b, "b")?)?)
}

pub fn conjugate(req: QuaternionRequest, _: &Limits) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.q, "q")?.conjugate()?)
}

pub fn norm(req: QuaternionRequest, _: &Limits) -> Result<NormResponse> {
    finished(NormResponse { norm: algebraic(req.q, "q")?.norm()? })
}

pub fn normalize(req: QuaternionRequest, _: &Limits) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.normalize().map_err(|e| e.at("q"))?)
}

pub fn inverse(req: QuaternionRequest, _: &Limits) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.inverse().map_err(|e| e.at("q"))?)
}

pub fn divide_left(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    let (a, b) = (algebraic(req.a, "a")?, algebraic(req.b, "b")?);
    quaternion_response(a.divide_left(b).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "a"))?)
}

pub fn divide_right(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    let (a, b) = (algebraic(req.a, "a")?, algebraic(req.b, "b")?);
    quaternion_response(a.divide_right(b).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "b"))?)
}

/// Names the field only for the error that concerns it (a zero divisor), not for an overflow
/// of the result, which belongs to no one field.
fn at_if(e: Error, code: ErrorCode, field: &str) -> Error {
    if e.code == code { e.at(field) } else { e }
}

pub fn dot(req: PairRequest, _: &Limits) -> Result<DotResponse> {
    finished(DotResponse { dot: algebraic(req.a, "a")?.dot(algebraic(req.b, "b")?)? })
}

pub fn exp(req: QuaternionRequest, _: &Limits) -> Result<QuaternionResponse> {
    quaternion_response(algebraic(req.q, "q")?.exp()?)
}

pub fn log(req: QuaternionRequest, _: &Limits) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    quaternion_response(q.ln().map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "q"))?)
}

pub fn power(req: PowerRequest, _: &Limits) -> Result<QuaternionResponse> {
    let q = algebraic(req.q, "q")?;
    let t = finite(req.t, "t")?;
    quaternion_response(q.powf(t).map_err(|e| at_if(e, ErrorCode::InvalidQuaternion, "q"))?)
}

// ---------------------------------------------------------------------------------------------
// Rotations.

pub fn rotate_vector(req: RotateVectorRequest, _: &Limits) -> Result<VectorResponse> {
    let q = rotation(req.q, "q")?;
    let q = if req.inverse { q.inverse() } else { q };
    let v = finite3(req.v, "v")?;
    finished(VectorResponse { vector: q.rotate(v)? })
}

pub fn relative(req: PairRequest, _: &Limits) -> Result<QuaternionResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    quaternion_response(a.relative(b).quaternion())
}

pub fn angular_distance(req: AngularDistanceRequest, _: &Limits) -> Result<AngleResponse> {
    let (a, b) = (rotation(req.a, "a")?, rotation(req.b, "b")?);
    finished(AngleResponse { angle: angle_out(a.angle_to(b), req.degrees) })
}

pub fn slerp(req: SlerpRequest, _: &Limits) -> Result<QuaternionResponse> {
    let (q0, q1) = (rotation(req.q0, "q0")?, rotation(req.q1, "q1")?);
    let t = finite(req.t, "t")?;
    quaternion_response(q0.slerp(q1, t, req.shortest)?.quaternion())
}

fn weights_of(weights: Option<Vec<f64>>, n: usize) -> Result<Option<Vec<f64>>> {
    if let Some(w) = &weights {
        if w.len() != n {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                format!("{} weights for {n} items", w.len()),
            )
            .at("weights"));
        }
        for (i, x) in w.iter().enumerate() {
            finite(*x, format_args!("weights[{i}]"))?;
        }
    }
    Ok(weights)
}

pub fn mean(req: MeanRequest, limits: &Limits) -> Result<MeanResponse> {
    let n = req.quaternions.len();
    limits.check(n, "quaternions")?;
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

pub fn align_vectors(req: AlignVectorsRequest, limits: &Limits) -> Result<AlignVectorsResponse> {
    limits.check(req.a.len().max(req.b.len()), "a")?;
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

pub fn random(req: RandomRequest, limits: &Limits) -> Result<QuaternionsResponse> {
    let count = usize::try_from(req.count).unwrap_or(usize::MAX);
    limits.check(count, "count")?;
    if count == 0 {
        return Err(Error::new(ErrorCode::ShapeMismatch, "count must be at least 1").at("count"));
    }
    // `{"w":…,"x":…,"y":…,"z":…}`: four numbers, their names and the braces.
    limits.check_response(count, QUATERNION_JSON_BYTES, "count")?;
    let quaternions =
        Rotation::random(req.seed, count).into_iter().map(|r| r.quaternion().into()).collect();
    finished(QuaternionsResponse { quaternions })
}

// ---------------------------------------------------------------------------------------------
// Conversions.

pub fn from_axis_angle(req: FromAxisAngleRequest, _: &Limits) -> Result<QuaternionResponse> {
    let axis = finite3(req.axis, "axis")?;
    let angle = angle_in(req.angle, req.degrees, "angle")?;
    let r = Rotation::from_axis_angle(axis, angle).map_err(|e| e.at("axis"))?;
    quaternion_response(r.quaternion())
}

pub fn to_axis_angle(req: QuaternionDegreesRequest, _: &Limits) -> Result<AxisAngleResponse> {
    let (axis, angle) = rotation(req.q, "q")?.to_axis_angle();
    finished(AxisAngleResponse { axis, angle: angle_out(angle, req.degrees) })
}

pub fn from_rotation_vector(
    req: FromRotationVectorRequest,
    _: &Limits,
) -> Result<QuaternionResponse> {
    let v = finite3(req.rotation_vector, "rotation_vector")?;
    let v = if req.degrees { v.map(f64::to_radians) } else { v };
    quaternion_response(Rotation::from_rotation_vector(v)?.quaternion())
}

pub fn to_rotation_vector(
    req: QuaternionDegreesRequest,
    _: &Limits,
) -> Result<RotationVectorResponse> {
    let v = rotation(req.q, "q")?.to_rotation_vector();
    finished(RotationVectorResponse { rotation_vector: angles_out(v, req.degrees) })
}

/// The `tolerance` and `orthonormalize` options of every matrix input, checked once.
pub(crate) fn matrix_options(
    orthonormalize: bool,
    tolerance: Option<f64>,
) -> Result<MatrixOptions> {
    let mut opts = MatrixOptions { orthonormalize, ..MatrixOptions::default() };
    if let Some(tol) = tolerance {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("tolerance must be a finite number > 0, not {tol}"),
            )
            .at("tolerance"));
        }
        opts.tolerance = tol;
    }
    Ok(opts)
}

pub fn from_matrix(req: FromMatrixRequest, _: &Limits) -> Result<QuaternionResponse> {
    let opts = matrix_options(req.orthonormalize, req.tolerance)?;
    for (i, row) in req.matrix.iter().enumerate() {
        finite3(*row, format_args!("matrix[{i}]"))?;
    }
    let r = Rotation::from_matrix(&req.matrix, opts).map_err(|e| e.at("matrix"))?;
    quaternion_response(r.quaternion())
}

pub fn to_matrix(req: QuaternionRequest, _: &Limits) -> Result<MatrixResponse> {
    let matrix = matrix_of_quaternion(req.q.into()).map_err(|e| e.at("q"))?;
    finished(MatrixResponse { matrix })
}

pub fn from_euler(req: FromEulerRequest, _: &Limits) -> Result<QuaternionResponse> {
    let seq = seq(&req.seq)?;
    let mut angles = finite3(req.angles, "angles")?;
    if req.degrees {
        angles = angles.map(f64::to_radians);
    }
    quaternion_response(Rotation::from_euler(seq, angles)?.quaternion())
}

pub fn to_euler(req: ToEulerRequest, _: &Limits) -> Result<EulerResponse> {
    let seq = seq(&req.seq)?;
    let e = crate::euler::quaternion_to_euler(req.q.into(), seq).map_err(|e| e.at("q"))?;
    finished(EulerResponse {
        angles: angles_out(e.angles, req.degrees),
        gimbal_lock: e.gimbal_lock,
    })
}

pub fn from_mrp(req: FromMrpRequest, _: &Limits) -> Result<QuaternionResponse> {
    let p = finite3(req.mrp, "mrp")?;
    quaternion_response(Rotation::from_mrp(p)?.quaternion())
}

pub fn to_mrp(req: QuaternionRequest, _: &Limits) -> Result<MrpResponse> {
    finished(MrpResponse { mrp: rotation(req.q, "q")?.to_mrp() })
}
