//! The gRPC door's side of the operation table: each operation's protobuf messages. The door
//! expands `ops::op_table!` once more, so every row has its [`GrpcOp`] impl naming
//! `pb::{Pascal}Request` and `pb::{Pascal}Response`: a row whose RPC or messages are missing
//! from proto/, or whose messages have no mapping in `convert/mod.rs`, does not compile.

use std::fmt;

use super::convert::Mapped;
use super::packed::Packed;
use super::pb;
use crate::error::Error;
use crate::ops::{Operation, op};

/// An operation of the table with its RPC's messages, each convertible to and from the
/// operation's JSON types (`convert/mod.rs`).
pub trait GrpcOp: Operation {
    type PbRequest: prost::Message
        + Default
        + Clone
        + From<Self::Request>
        + TryInto<Self::Request, Error = Error>
        + Packed
        + Mapped
        + Send
        + 'static;
    type PbResponse: prost::Message
        + Default
        + From<Self::Response>
        + TryInto<Self::Response, Error: fmt::Debug>
        + Packed
        + Mapped
        + Send
        + 'static;
}

/// Something done once per operation, with its messages ([`each_grpc_op`]).
pub trait EachGrpcOp {
    fn visit<O: GrpcOp>(&mut self);
}

/// Something done with one operation chosen by name, with its messages ([`with_grpc_op`]).
pub trait WithGrpcOp {
    type Output;
    fn visit<O: GrpcOp>(self) -> Self::Output;
}

macro_rules! grpc_table {
    ($(($name:ident, $pascal:ident, $($rest:tt)*)),* $(,)?) => {
        paste::paste! {
            $(
                impl GrpcOp for op::$pascal {
                    type PbRequest = pb::[<$pascal Request>];
                    type PbResponse = pb::[<$pascal Response>];
                }
            )*
        }

        /// Calls `v.visit::<O>()` for every operation, in the table's order.
        pub fn each_grpc_op(v: &mut impl EachGrpcOp) {
            $(v.visit::<op::$pascal>();)*
        }

        /// Calls `v.visit::<O>()` for the operation named `name`; `None` when there is none.
        pub fn with_grpc_op<V: WithGrpcOp>(name: &str, v: V) -> Option<V::Output> {
            match name {
                $(stringify!($name) => Some(v.visit::<op::$pascal>()),)*
                _ => None,
            }
        }
    };
}
crate::ops::op_table!(grpc_table);
