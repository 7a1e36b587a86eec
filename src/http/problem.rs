//! RFC 9457 problem details: the one shape of every HTTP error, and the one place where error
//! codes become status codes.

use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

use crate::error::{Error, ErrorCode};
use crate::serving::compute::RETRY_AFTER_SECS;

pub(crate) const PROBLEM_JSON: &str = "application/problem+json";

/// An `application/problem+json` body.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub(crate) struct Problem {
    /// `urn:versor:problem:{code}`.
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    /// The machine-readable error code (the contract's codes, `internal` and `overloaded`,
    /// plus the transport's own: `not_found`, `method_not_allowed`, `unsupported_media_type`,
    /// `timeout`, `uri_too_long`, `too_many_headers`).
    pub code: String,
    /// The request field the error concerns, where there is one (`q`, `matrix[1]`, `weights[3]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field: Option<String>,
    /// The 0-based index of the failing item of a batch (`convert`, `rotate_vectors`,
    /// `compose`), where there is one. An item spans several numbers of the flat `field`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub item: Option<usize>,
    /// Seconds to wait before retrying, for `overloaded`.
    #[schema(ignore)]
    #[serde(skip)]
    pub retry_after: Option<u32>,
}

/// The HTTP status of a contract error code. Every code is listed, so a new one must be given
/// its status here deliberately.
#[must_use]
pub(crate) fn status_of(code: ErrorCode) -> StatusCode {
    match code {
        ErrorCode::MalformedRequest => StatusCode::BAD_REQUEST,
        ErrorCode::BatchTooLarge => StatusCode::PAYLOAD_TOO_LARGE,
        ErrorCode::Internal => StatusCode::INTERNAL_SERVER_ERROR,
        ErrorCode::Unauthenticated => StatusCode::UNAUTHORIZED,
        ErrorCode::Overloaded => StatusCode::SERVICE_UNAVAILABLE,
        ErrorCode::InvalidQuaternion
        | ErrorCode::NotARotation
        | ErrorCode::InvalidEulerSequence
        | ErrorCode::InvalidAxis
        | ErrorCode::InvalidWeights
        | ErrorCode::ShapeMismatch
        | ErrorCode::NonFiniteInput
        | ErrorCode::Overflow
        | ErrorCode::InvalidTimes
        | ErrorCode::OutOfRange => StatusCode::UNPROCESSABLE_ENTITY,
    }
}

impl Problem {
    #[must_use]
    pub(crate) fn new(
        status: StatusCode,
        code: &str,
        title: &str,
        detail: impl Into<String>,
    ) -> Self {
        Problem {
            kind: format!("urn:versor:problem:{code}"),
            title: title.to_string(),
            status: status.as_u16(),
            detail: detail.into(),
            code: code.to_string(),
            field: None,
            item: None,
            retry_after: None,
        }
    }
}

impl From<Error> for Problem {
    fn from(e: Error) -> Self {
        // Cut again here: code that builds an error by hand may have put any text in it.
        let e = e.bounded();
        let mut p = Problem::new(status_of(e.code), e.code.as_str(), e.code.title(), e.message);
        p.field = e.field;
        p.item = e.item;
        if e.code == ErrorCode::Overloaded {
            p.retry_after = Some(RETRY_AFTER_SECS);
        }
        p
    }
}

impl IntoResponse for Problem {
    fn into_response(self) -> Response {
        let status = StatusCode::from_u16(self.status).unwrap_or(StatusCode::BAD_REQUEST);
        let body = serde_json::to_vec(&self).unwrap_or_default();
        let mut resp = (status, body).into_response();
        let headers = resp.headers_mut();
        headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
        if let Some(secs) = self.retry_after {
            headers.insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        resp.extensions_mut()
            .insert(crate::observe::ErrorTag(crate::observe::code_label(&self.code)));
        resp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn internal_is_500_and_only_internal_and_overloaded_are_5xx() {
        assert_eq!(status_of(ErrorCode::Internal), StatusCode::INTERNAL_SERVER_ERROR);
        assert_eq!(status_of(ErrorCode::Overloaded), StatusCode::SERVICE_UNAVAILABLE);
        let p = Problem::from(Error::new(ErrorCode::Overloaded, "busy"));
        assert_eq!(p.retry_after, Some(RETRY_AFTER_SECS));
        for code in ErrorCode::ALL
            .into_iter()
            .filter(|c| !matches!(c, ErrorCode::Internal | ErrorCode::Overloaded))
        {
            assert!(status_of(code).is_client_error(), "{code}: {}", status_of(code));
        }
        let p = Problem::from(Error::internal("the blocking task panicked"));
        assert_eq!((p.status, p.code.as_str()), (500, "internal"));
    }

    #[test]
    fn the_item_is_a_member_of_its_own() {
        let e = Error::new(ErrorCode::NotARotation, "item 17: det R = -1").item(17).at("data");
        let body = serde_json::to_value(Problem::from(e)).unwrap();
        assert_eq!(body["item"], 17);
        assert_eq!(body["field"], "data");
        assert_eq!(body["status"], 422);
        let body = serde_json::to_value(Problem::from(Error::new(
            ErrorCode::InvalidWeights,
            "item 2: not a batch item",
        )))
        .unwrap();
        assert!(body.get("item").is_none() && body.get("field").is_none(), "{body}");
    }
}
