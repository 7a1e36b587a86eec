//! The serving plumbing both front doors share, below them and above the operations: connections
//! (limits, timeouts, the drain: [`listen`]) and the admission and scheduling of every operation
//! call (the memory budget, the concurrency limit and the compute pool: [`compute`]). It knows
//! the operation table only through [`crate::ops::OpInfo`] and [`crate::ops::Budget`], and
//! neither door's message types; each door's guard (`http::guard`, `grpc::guard`) and adapter
//! call into it, and [`crate::observe`] is told what happened.

pub mod compute;
pub mod listen;
