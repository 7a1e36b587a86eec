//! The gRPC front door (work in progress): the generated code and the error mapping.

mod error;

pub use error::{ERROR_DOMAIN, grpc_code, status};

/// The generated protobuf messages, the `VersorService` server and its client.
pub mod pb {
    #![allow(missing_docs, clippy::all, clippy::pedantic)]
    tonic::include_proto!("versor.v1");

    /// The encoded `FileDescriptorSet` of proto/, served by reflection.
    pub const FILE_DESCRIPTOR_SET: &[u8] =
        include_bytes!(concat!(env!("OUT_DIR"), "/versor_descriptor.bin"));
}
