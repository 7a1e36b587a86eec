//! # versor
//!
//! Quaternion and 3-D rotation math as a service. One exact core, two front doors.
//!
//! Modules:
//! - [`error`]: the typed error and the contract's error codes.
//! - [`quaternion`]: the `Quaternion` type, its algebra, and batch `Layout`s.
//! - [`rotation`]: unit quaternions as rotations and the conversions between representations.

pub mod error;
pub mod quaternion;
pub mod rotation;
pub mod grpc;

pub use error::{Error, ErrorCode, Result};
pub use quaternion::{Layout, Quaternion};
pub use rotation::{Mat3, Rotation, Vec3};
