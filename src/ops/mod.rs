//! The operation table: every operation of the contract as one function from a request struct to
//! a response struct, with all validation done here, once. The HTTP and gRPC front doors are
//! adapters over these functions and hold no math or checks of their own, and nothing here knows
//! of either: no HTTP, protobuf or tonic type is named under `src/ops`.
//!
//! Each operation has one canonical snake_case name: the corpus `op`, the HTTP path
//! `POST /v1/{op}` and the gRPC method (PascalCase). The table (`op_table!`) is the one list:
//! it gives every operation a type implementing [`Operation`] (its row as [`OpInfo`], its JSON
//! types, its function, the arrays of its binary forms), and the doors, the OpenAPI document, the
//! corpus runner and `versor ops` are generic code over that trait, reached through [`each_op`]
//! and [`with_op`]. The gRPC door expands the same table once more for its own trait (its
//! protobuf messages); a row without its RPC in proto/ does not compile.
//!
//! Modules, leaves first: [`wire`] (the JSON number and quaternion rules), [`schema`] (the
//! OpenAPI-only types), [`shapes`] (requests and responses several operations share), [`check`]
//! (validation helpers and the call context), then one module per family: [`algebra`],
//! [`rotation`], [`conversion`], [`davenport`], [`compare`], [`motion`], [`spline`], [`batch`]
//! (convert, rotate_vectors, compose) and [`batch_forms`] (the `_batch` operations).

pub(crate) mod algebra;
pub(crate) mod batch;
pub(crate) mod batch_forms;
pub(crate) mod check;
pub(crate) mod compare;
pub(crate) mod conversion;
pub(crate) mod davenport;
mod fast;
pub(crate) mod json;
pub(crate) mod motion;
pub(crate) mod rotation;
pub(crate) mod schema;
pub(crate) mod shapes;
pub(crate) mod spline;
pub(crate) mod wire;

pub use algebra::*;
pub use batch::*;
pub use batch_forms::*;
pub use check::{Budget, Call, Encoding, ItemBytes, Limits};
pub use compare::*;
pub use conversion::*;
pub use davenport::*;
pub use json::{RequestBody, ResponseBody, call_json, parse_json, parse_request, to_json};
pub use motion::*;
pub use rotation::*;
pub use shapes::*;
pub use spline::*;

use crate::error::Result;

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
    /// read it, unless the message itself is large (`serving::compute::LARGE_MESSAGE_BYTES`).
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
    /// The arrays of a batch operation, for the binary bodies of both doors (`.npy`, `.npz`,
    /// raw f64 on HTTP; the `_le` bytes twins on gRPC); empty for the other operations. An
    /// operation takes binary bodies exactly when it has some.
    pub arrays: &'static [BatchArray],
}

impl OpInfo {
    /// Whether the operation takes and gives binary bodies.
    #[must_use]
    pub const fn is_batch(&self) -> bool {
        !self.arrays.is_empty()
    }
}

/// How many numbers one item of a batch array holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    Fixed(usize),
    /// The width of the representation named by this option of the request (`from`, `to`).
    Of(&'static str),
    /// One item of this many numbers for the whole batch, shaped `(n,)` in an answer: a
    /// reduction's (`mean_batch`'s quaternion).
    Single(usize),
}

/// One array field of a batch operation: its width as a request field and as an answer field,
/// where it is one. Declared beside the operation (`batch::CONVERT`, …) and named in its row.
#[derive(Debug, Clone, Copy)]
pub struct BatchArray {
    pub field: &'static str,
    pub request: Option<Width>,
    pub answer: Option<Width>,
    /// A request array the client may leave out (`mean_batch`'s `weights`): an operation
    /// whose other request arrays are one also takes a lone `.npy` or raw body.
    pub optional: bool,
}

impl BatchArray {
    /// An array of the request, of the answer, or both.
    #[must_use]
    pub const fn new(field: &'static str, request: Option<Width>, answer: Option<Width>) -> Self {
        BatchArray { field, request, answer, optional: false }
    }

    /// A request array the client may leave out.
    #[must_use]
    pub const fn optional(field: &'static str, request: Width) -> Self {
        BatchArray { field, request: Some(request), answer: None, optional: true }
    }
}

/// An operation of the table, with its JSON request and response types (also the OpenAPI
/// schemas). Generic code over `O: Operation` is all the front doors hold; [`each_op`] and
/// [`with_op`] reach every operation or one by name. The gRPC door adds the protobuf messages
/// in a trait of its own (`grpc::GrpcOp`).
pub trait Operation: 'static {
    const INFO: OpInfo;
    type Request: RequestBody;
    type Response: ResponseBody;

    /// The operation itself: validation and the core's math, within the limits of `call`.
    fn run(req: Self::Request, call: &mut Call<'_>) -> Result<Self::Response>;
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

/// The table. Each row: `(name, Pascal, Request, Response, Family, Work, Output, "summary")`,
/// and for a batch operation its arrays last. Adding an operation is one row here, its types
/// and function in its family's module, its two protobuf messages and RPC in proto/, and its
/// vectors in the corpus (docs/architecture.md).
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
            (convert, Convert, ConvertRequest, ConvertResponse, Batch, Light, Items, "Convert many rotations between any two representations", batch::CONVERT),
            (rotate_vectors, RotateVectors, RotateVectorsRequest, RotateVectorsResponse, Batch, Light, Items, "Rotate many vectors (N by N, or all by one)", batch::ROTATE_VECTORS),
            (compose, Compose, ComposeRequest, ComposeResponse, Batch, Light, Items, "Many Hamilton products aᵢ·bᵢ at once", batch::COMPOSE),
            (from_davenport, FromDavenport, FromDavenportRequest, QuaternionResponse, Conversion, Light, Fixed, "Davenport angles (any three axes) to quaternion"),
            (to_davenport, ToDavenport, ToDavenportRequest, EulerResponse, Conversion, Light, Fixed, "Quaternion to Davenport angles"),
            (magnitude, Magnitude, QuaternionDegreesRequest, AngleResponse, Rotation, Light, Fixed, "Rotation angle of q, in [0, π]"),
            (approx_equal, ApproxEqual, ApproxEqualRequest, ApproxEqualResponse, Rotation, Light, Fixed, "Whether two rotations are equal within an angle"),
            (inverse_batch, InverseBatch, QuaternionsBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many inverses q*/|q|² at once", batch_forms::INVERSE),
            (relative_batch, RelativeBatch, RelativeBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many relative rotations âᵢ⁻¹·b̂ᵢ at once", batch_forms::RELATIVE),
            (angular_distance_batch, AngularDistanceBatch, AngularDistanceBatchRequest, AnglesBatchResponse, Batch, Light, Items, "Many angles between rotations at once", batch_forms::ANGULAR_DISTANCE),
            (magnitude_batch, MagnitudeBatch, MagnitudeBatchRequest, AnglesBatchResponse, Batch, Light, Items, "Many rotation angles at once", batch_forms::MAGNITUDE),
            (power_batch, PowerBatch, PowerBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many powers exp(tᵢ·log(qᵢ/|qᵢ|)) at once", batch_forms::POWER),
            (slerp_batch, SlerpBatch, SlerpBatchRequest, QuaternionsBatchResponse, Batch, Light, Items, "Many slerps, a t per item, at once", batch_forms::SLERP),
            (approx_equal_batch, ApproxEqualBatch, ApproxEqualBatchRequest, ApproxEqualBatchResponse, Batch, Light, Items, "Many rotation comparisons within an angle at once", batch_forms::APPROX_EQUAL),
            (mean_batch, MeanBatch, MeanBatchRequest, MeanResponse, Batch, Heavy, Fixed, "Weighted mean rotation of a flat array (Markley 2007)", batch_forms::MEAN),
            (angular_velocity, AngularVelocity, AngularVelocityRequest, AngularVelocityResponse, Rotation, Light, Fixed, "Angular velocity from two orientations and a time step"),
            (quaternion_derivative, QuaternionDerivative, QuaternionDerivativeRequest, QuaternionResponse, Rotation, Light, Fixed, "Quaternion derivative q̇ = ½·q·ω (body) or ½·ω·q (world)"),
            (integrate, Integrate, IntegrateRequest, QuaternionsResponse, Rotation, Light, Items, "Orientations from angular-velocity samples (exact per step)"),
            (interpolate, Interpolate, InterpolateRequest, QuaternionsResponse, Rotation, Light, Items, "Keyframe interpolation, piecewise slerp (scipy Slerp)"),
            (identity, Identity, IdentityRequest, QuaternionsBatchResponse, Batch, Heavy, Items, "N identity rotations as a flat array (scipy Rotation.identity)", batch_forms::IDENTITY),
            (spline, Spline, SplineRequest, SplineResponse, Rotation, Heavy, Items, "Rotation spline, C² through the keys, with rates (scipy RotationSpline)"),
        }
    };
}

/// A row's arrays: the ones it names, else none.
macro_rules! arrays_of {
    () => {
        &[]
    };
    ($arrays:path) => {
        $arrays
    };
}

macro_rules! expand_table {
    ($(($name:ident, $pascal:ident, $req:ident, $resp:ident, $family:ident, $work:ident, $output:ident, $summary:literal $(, $arrays:path)?)),* $(,)?) => {
        /// One type per operation, named as its RPC: `op::Multiply` is `multiply`.
        pub mod op {
            $(
                #[doc = $summary]
                #[derive(Debug, Clone, Copy)]
                pub struct $pascal;
            )*
        }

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
                    arrays: arrays_of!($($arrays)?),
                };
                type Request = $req;
                type Response = $resp;

                fn run(req: $req, call: &mut Call<'_>) -> Result<$resp> {
                    $name(req, call)
                }
            }
        )*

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
// The gRPC door expands the table once more, for its protobuf messages and tonic's trait.
pub(crate) use op_table;

/// Looks an operation up by its canonical name.
#[must_use]
pub fn op_info(name: &str) -> Option<&'static OpInfo> {
    OPS.iter().find(|op| op.name == name)
}
