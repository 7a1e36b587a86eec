//! The one place where [`versor::Error`](crate::Error) becomes a gRPC status: the gRPC twin of
//! the HTTP problem+json mapping. The contract's error code travels in `google.rpc.ErrorInfo`
//! (reason = the code, domain [`ERROR_DOMAIN`]), the field it concerns in `google.rpc.BadRequest`
//! (and in the ErrorInfo metadata under `field`), the failing item of a batch in the metadata
//! under `item`, all in `grpc-status-details-bin`.

use std::collections::HashMap;

use tonic::{Code, Status};
use tonic_types::{ErrorDetails, StatusExt};

use crate::error::{Error, ErrorCode};

/// `google.rpc.ErrorInfo.domain` of every versor error.
pub const ERROR_DOMAIN: &str = "versor";

/// The gRPC status code of a contract error code: `RESOURCE_EXHAUSTED` for a request larger than
/// the service accepts, `INTERNAL` for a fault of the service, `INVALID_ARGUMENT` for everything
/// else (those are caused by the input).
#[must_use]
pub fn grpc_code(code: ErrorCode) -> Code {
    match code {
        ErrorCode::BatchTooLarge => Code::ResourceExhausted,
        ErrorCode::Internal => Code::Internal,
        ErrorCode::Unauthenticated => Code::Unauthenticated,
        // UNAVAILABLE, not RESOURCE_EXHAUSTED: that one already says "too large" here
        // (batch_too_large, not worth retrying), while a shed call is worth retrying as is.
        ErrorCode::Overloaded => Code::Unavailable,
        ErrorCode::InvalidQuaternion
        | ErrorCode::NotARotation
        | ErrorCode::InvalidEulerSequence
        | ErrorCode::InvalidAxis
        | ErrorCode::InvalidWeights
        | ErrorCode::ShapeMismatch
        | ErrorCode::NonFiniteInput
        | ErrorCode::MalformedRequest
        | ErrorCode::Overflow
        | ErrorCode::InvalidTimes
        // Not OUT_OF_RANGE: tonic answers an oversized message with it, which the door
        // rewrites to RESOURCE_EXHAUSTED (grpc::too_large_is_exhausted).
        | ErrorCode::OutOfRange => Code::InvalidArgument,
    }
}

/// The status for a core error. The status message is the error's `Display`
/// (`"invalid_quaternion (q): ..."`), so even a client that ignores the details sees the code.
#[must_use]
pub fn status(err: Error) -> Status {
    status_with(err, HashMap::new())
}

/// The status that ends a `ConvertStream` call when chunk `chunk` (0-based) fails: the status of
/// [`status`] with the message prefixed `"chunk {chunk}: "` and `ErrorInfo.metadata` carrying
/// `chunk` besides what [`status`] puts there (`item` is then the index within the chunk).
#[must_use]
pub fn chunk_status(mut err: Error, chunk: usize) -> Status {
    let metadata = HashMap::from([("chunk".to_owned(), chunk.to_string())]);
    err.message = format!("chunk {chunk}: {}", err.message);
    status_with(err, metadata)
}

fn status_with(err: Error, mut metadata: HashMap<String, String>) -> Status {
    // The message and field end up in trailers (twice with BadRequest): cut, they stay far
    // below the 16 KiB of headers a grpc-core client accepts.
    let err = err.bounded();
    let mut details = ErrorDetails::new();
    if err.code == ErrorCode::Overloaded {
        let secs = u64::from(crate::serving::compute::RETRY_AFTER_SECS);
        details.set_retry_info(Some(std::time::Duration::from_secs(secs)));
    }
    if let Some(item) = err.item {
        metadata.insert("item".to_owned(), item.to_string());
    }
    // The violation names the request field (`data`), not `data[item]`: a batch item spans
    // several numbers of the flat field, so an index into it would point at the wrong element.
    // The item is in the metadata, and the core's message names it for people.
    if let Some(field) = &err.field {
        metadata.insert("field".to_owned(), field.clone());
        details.add_bad_request_violation(field.clone(), err.message.clone());
    }
    details.set_error_info(err.code.as_str(), ERROR_DOMAIN, metadata);
    Status::with_error_details(grpc_code(err.code), err.to_string(), details)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_code_maps_with_its_reason() {
        for code in ErrorCode::ALL {
            let st = status(Error::new(code, "boom").at("q"));
            assert_eq!(st.code(), grpc_code(code));
            let info = st.get_details_error_info().expect("ErrorInfo");
            assert_eq!(info.reason, code.as_str());
            assert_eq!(info.domain, ERROR_DOMAIN);
            assert_eq!(info.metadata.get("field").map(String::as_str), Some("q"));
            let bad = st.get_details_bad_request().expect("BadRequest");
            assert_eq!(bad.field_violations[0].field, "q");
            assert_eq!(bad.field_violations[0].description, "boom");
        }
        assert_eq!(grpc_code(ErrorCode::BatchTooLarge), Code::ResourceExhausted);
        assert_eq!(grpc_code(ErrorCode::InvalidQuaternion), Code::InvalidArgument);
    }

    #[test]
    fn chunk_status_names_the_chunk_and_the_item() {
        let err = Error::new(ErrorCode::NotARotation, "item 17: det R = -1").item(17).at("data");
        let st = chunk_status(err, 3);
        assert_eq!(st.message(), "not_a_rotation (data): chunk 3: item 17: det R = -1");
        let info = st.get_details_error_info().unwrap();
        assert_eq!(info.reason, "not_a_rotation");
        assert_eq!(info.metadata.get("chunk").map(String::as_str), Some("3"));
        assert_eq!(info.metadata.get("item").map(String::as_str), Some("17"));
        assert_eq!(info.metadata.get("field").map(String::as_str), Some("data"));
        let st = chunk_status(Error::new(ErrorCode::MalformedRequest, "no chunk"), 0);
        assert!(!st.get_details_error_info().unwrap().metadata.contains_key("item"));
    }

    #[test]
    fn the_item_comes_from_the_field_not_the_message() {
        // The message happens to start like a batch error's, but names no batch item: parsing
        // the text would have reported item 2.
        let err = Error::new(ErrorCode::InvalidWeights, "item 2: weights must be >= 0");
        let st = chunk_status(err.clone(), 0);
        assert!(!st.get_details_error_info().unwrap().metadata.contains_key("item"));
        assert!(!status(err).get_details_error_info().unwrap().metadata.contains_key("item"));
        // And the item is sent when the message does not say it, in unary calls too.
        let err = Error::new(ErrorCode::InvalidQuaternion, "the quaternion is zero").item(41);
        let info = status(err.clone()).get_details_error_info().unwrap();
        assert_eq!(info.metadata.get("item").map(String::as_str), Some("41"));
        let info = chunk_status(err.at("quaternions"), 5).get_details_error_info().unwrap();
        assert_eq!(info.metadata.get("item").map(String::as_str), Some("41"));
        assert_eq!(info.metadata.get("chunk").map(String::as_str), Some("5"));
    }

    #[test]
    fn internal_is_internal_never_invalid_argument() {
        let st = status(Error::internal("the blocking task panicked"));
        assert_eq!(st.code(), Code::Internal);
        assert_eq!(st.get_details_error_info().unwrap().reason, "internal");
        for code in ErrorCode::ALL.into_iter().filter(|c| *c != ErrorCode::Internal) {
            assert_ne!(grpc_code(code), Code::Internal, "{code}");
        }
        let st = status(Error::new(ErrorCode::Overloaded, "busy"));
        assert_eq!(st.code(), Code::Unavailable);
        assert!(st.get_details_retry_info().is_some());
        let st = status(Error::new(ErrorCode::InvalidEulerSequence, "s".repeat(5000)).at("seq"));
        assert!(st.message().len() < 1000 && st.details().len() < 2000, "{}", st.details().len());
    }

    #[test]
    fn no_field_means_no_bad_request() {
        let st = status(Error::new(ErrorCode::ShapeMismatch, "empty"));
        assert!(st.get_details_bad_request().is_none());
        assert_eq!(st.get_details_error_info().unwrap().reason, "shape_mismatch");
    }
}
