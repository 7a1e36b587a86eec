//! # versor-core
//!
//! The exact quaternion and 3-D rotation math of versor, with no I/O: no networking, no
//! serialisation, no logging. The versor service (HTTP and gRPC) is a thin layer over this
//! crate, so a Rust program that depends on it alone gets the same bits as the service when it
//! calls the function the operation calls (each is in the service's `src/ops/<family>.rs`).
//! Two of them take a quaternion of any length as given, where the method of the same name
//! takes a [`Rotation`] (already normalised, so one rounding more, which can show in the last
//! bit): `to_matrix` is [`matrix::matrix_of_quaternion`], not `Rotation::to_matrix`, and
//! `to_euler` is [`euler::quaternion_to_euler`], not `Rotation::to_euler`. `examples/core.rs`
//! prints the lecture's examples this way, and a test checks it against the server.
//!
//! Conventions (the contract, `docs/conventions.md`): Hamilton quaternions `w + xi + yj + zk`;
//! active rotations of column vectors, v' = q v q*; `a.mul(b)` applies `b` first; row-major
//! matrices; radians; Euler sequences in scipy's syntax (`"ZYX"` intrinsic, `"zyx"` extrinsic).
//! Bad input is a typed [`Error`], never a panic or a NaN.
//!
//! ```
//! use versor_core::{Quaternion, Rotation};
//!
//! // A quarter turn about x, then the vector y rotated by it.
//! let r = Rotation::from_axis_angle([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2)?;
//! let v = r.rotate([0.0, 1.0, 0.0])?;
//! assert!((v[2] - 1.0).abs() < 1e-15 && v[1].abs() < 1e-15);
//!
//! // The lecture's product qa·qb.
//! let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
//! let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
//! assert_eq!(qa.mul(qb)?.to_wxyz(), [2.0, 2.0, -2.0 * 3f64.sqrt(), -2.0 * 3f64.sqrt()]);
//! # Ok::<(), versor_core::Error>(())
//! ```
//!
//! Modules, one concept each:
//! - [`error`]: the typed error and the contract's error codes.
//! - [`quaternion`]: the `Quaternion` type and its algebra; batch [`Layout`]s.
//! - [`rotation`]: unit quaternions as rotations; axis-angle, rotation vectors, MRPs, slerp.
//! - [`matrix`]: rotation matrices (the contract's formula; Shepperd's method back, with an
//!   optional orthonormalisation).
//! - [`euler`]: Euler angles in all 24 sequences (scipy's syntax; Bernardes & Viollet 2022).
//! - [`stats`]: the mean of rotations (Markley et al. 2007) and Wahba's problem
//!   (`align_vectors`).
//! - [`davenport`]: Davenport angles about any three axes with adjacent ones orthogonal.
//! - [`compare`]: rotations equal within an angle (`approx_equal`).
//! - [`motion`]: rotations over time: angular velocity, the quaternion derivative, gyro
//!   integration, keyframe interpolation (scipy's `Slerp`).
//! - [`spline`]: rotation splines (scipy's `RotationSpline`): C² cubics through keys, with
//!   angular rate and acceleration.
//! - [`random`]: reproducible uniform rotations (SplitMix64 + Shoemake 1992).
//! - [`batch`]: many rotations at once (convert, rotate_vectors, compose) over flat arrays,
//!   each item bit-identical to the single operation.
//! - `lanes` (private): arithmetic written once for one number or a vector of SIMD lanes, so
//!   that the batch kernels and the single operations share one definition.
//! - `scale` (private): exact power-of-two scaling, the one definition every module uses.
//! - `linalg` (private): the SVD and the symmetric eigendecomposition, on faer.

pub mod batch;
pub mod compare;
pub mod davenport;
pub mod error;
pub mod euler;
mod exact;
mod lanes;
mod linalg;
pub mod matrix;
pub mod motion;
pub mod quaternion;
pub mod random;
pub mod rotation;
mod scale;
pub mod spline;
pub mod stats;

pub use compare::Comparison;
pub use davenport::DavenportAxes;
pub use error::{Error, ErrorCode, Result};
pub use euler::{EulerAngles, EulerSequence};
pub use matrix::MatrixOptions;
pub use quaternion::{Layout, Quaternion};
pub use rotation::{Mat3, Rotation, Vec3};
pub use stats::{AlignOptions, Alignment, Mean};

/// Runs faer's decompositions on the calling thread only. They are 3×3 and 4×4, where threads
/// cost more than they save; a program that also uses faer for large work of its own can
/// leave this unset. The batch engine chooses its own parallelism per call.
pub fn set_decompositions_sequential() {
    faer::set_global_parallelism(faer::Par::Seq);
}
