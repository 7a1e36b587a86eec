//! # versor
//!
//! Quaternion and 3-D rotation math as a service: one exact core behind two front doors.
//!
//! The core (no I/O):
//! - [`error`]: the typed error and the contract's error codes.
//! - [`quaternion`]: the `Quaternion` type, its algebra, and batch `Layout`s.
//! - [`rotation`]: unit quaternions as rotations; axis-angle, rotation vectors, MRPs, slerp.
//! - [`matrix`]: rotation matrices (the contract's formula; Shepperd's method back, with an
//!   optional orthonormalisation).
//! - [`euler`]: Euler angles in all 24 sequences (scipy's syntax; Bernardes & Viollet 2022).
//! - [`stats`]: the mean of rotations (Markley et al. 2007) and Wahba's problem
//!   (`align_vectors`).
//! - [`random`]: reproducible uniform rotations (SplitMix64 + Shoemake 1992).
//! - [`batch`]: the batch engine (convert, rotate_vectors, compose over N items), SoA kernels
//!   over faer views, split across cores when large.
//! - `lanes` (private): arithmetic written once for one number or four AVX2 lanes, so that
//!   the batch engine's Euler angles are the single operation's to the bit.
//! - `linalg` (private): the SVD and symmetric eigendecomposition; with [`batch`], the only
//!   users of faer.
//! - [`ops`]: the operation table, one validated function per operation of the contract.
//!
//! Around it:
//! - [`corpus`]: the test-vector corpus and the rules that judge an answer.
//! - [`conformance`]: running the corpus against any server.
//! - [`http`]: the axum HTTP JSON front door and its OpenAPI document.
//! - [`grpc`]: the tonic gRPC front door (`versor.v1.VersorService`), health and reflection.
//! - [`server`]: `run`, which serves the front doors until shutdown.

pub mod batch;
pub mod conformance;
pub mod corpus;
pub mod error;
pub mod euler;
pub mod grpc;
pub mod http;
mod lanes;
mod linalg;
pub mod matrix;
pub mod ops;
pub mod quaternion;
pub mod random;
pub mod rotation;
pub mod server;
pub mod stats;

pub use error::{Error, ErrorCode, Result};
pub use euler::{EulerAngles, EulerSequence};
pub use matrix::MatrixOptions;
pub use quaternion::{Layout, Quaternion};
pub use rotation::{Mat3, Rotation, Vec3};
pub use stats::{Alignment, Mean};
