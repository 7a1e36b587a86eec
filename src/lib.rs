//! # versor
//!
//! Quaternion and 3-D rotation math as a service: one exact core behind two front doors.
//!
//! The math is the [`versor_core`] crate (no I/O), re-exported here under the same module
//! names (`versor::Quaternion`, `versor::batch`, ...), so the service's code and its users see
//! one set of paths.
//!
//! The service:
//! - [`ops`]: the operation table, one validated function per operation of the contract.
//! - [`corpus`]: the test-vector corpus and the rules that judge an answer.
//! - [`conformance`]: running the corpus against any server.
//! - [`http`]: the axum HTTP JSON front door and its OpenAPI document.
//! - [`grpc`]: the tonic gRPC front door (`versor.v1.VersorService`), health and reflection.
//! - [`server`]: `run`, which serves the front doors until shutdown.
//! - [`serving`]: the plumbing both doors share (connections, admission, the compute pool).
//! - [`observe`]: metrics, access logs and spans; it only observes.
//! - [`registry`]: the operation table as data (`versor ops`).
//! - [`sys`]: the service's only unsafe code (libc, mimalloc), audited in one place.

pub mod auth;
pub mod config;
pub mod conformance;
pub mod corpus;
pub mod cors;
/// The fuzz targets' bodies, shared by fuzz/ and the replay test; not an API.
#[doc(hidden)]
pub mod fuzzing;
pub mod grpc;
pub mod http;
pub mod observe;
pub mod ops;
pub mod registry;
pub mod server;
pub mod serving;
pub mod sys;
pub mod tls;

pub use versor_core::motion;
pub use versor_core::{
    Alignment, Error, ErrorCode, EulerAngles, EulerSequence, Layout, Mat3, MatrixOptions, Mean,
    Quaternion, Result, Rotation, Vec3,
};
pub use versor_core::{batch, error, euler, matrix, quaternion, random, rotation, stats};
