//! # versor
//!
//! Quaternion and 3-D rotation math as a service. One exact core, two front doors.
//!
//! Modules:
//! - [`error`]: the typed error and the contract's error codes.
//! - [`quaternion`]: the `Quaternion` type, its algebra, and batch `Layout`s.
//! - [`rotation`]: unit quaternions as rotations and the conversions between representations.
//! - [`matrix`]: rotation matrices (the contract's formula; Shepperd's method back, with an
//!   optional orthonormalisation).
//! - [`euler`]: Euler angles in all 24 sequences (scipy's syntax; Bernardes & Viollet 2022).
//! - [`stats`]: the mean of rotations (Markley et al. 2007) and Wahba's problem
//!   (`align_vectors`).
//! - `linalg` (private): the SVD and symmetric eigendecomposition, the only user of faer.

pub mod error;
pub mod euler;
mod linalg;
pub mod matrix;
pub mod quaternion;
pub mod rotation;
pub mod stats;

pub use error::{Error, ErrorCode, Result};
pub use euler::{EulerAngles, EulerSequence};
pub use matrix::MatrixOptions;
pub use quaternion::{Layout, Quaternion};
pub use rotation::{Mat3, Rotation, Vec3};
pub use stats::{Alignment, Mean};
