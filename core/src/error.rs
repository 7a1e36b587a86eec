//! The one error type of versor. Every public function of the core returns [`Result`]; the HTTP
//! and gRPC front doors map [`ErrorCode`] to their status codes in one place each, so a client
//! sees the same `code` whichever door it used.

use std::fmt;

/// The contract's error codes (`../shared/conventions.md`, "Errors"), plus `overflow` for a
/// result that would not be a finite f64. The `snake_case` name is the wire code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    InvalidQuaternion,
    NotARotation,
    InvalidEulerSequence,
    InvalidAxis,
    InvalidWeights,
    ShapeMismatch,
    BatchTooLarge,
    NonFiniteInput,
    MalformedRequest,
    Overflow,
}

impl ErrorCode {
    pub const ALL: [ErrorCode; 10] = [
        ErrorCode::InvalidQuaternion,
        ErrorCode::NotARotation,
        ErrorCode::InvalidEulerSequence,
        ErrorCode::InvalidAxis,
        ErrorCode::InvalidWeights,
        ErrorCode::ShapeMismatch,
        ErrorCode::BatchTooLarge,
        ErrorCode::NonFiniteInput,
        ErrorCode::MalformedRequest,
        ErrorCode::Overflow,
    ];

    /// The wire name: the corpus `error`, the problem+json `code`, the gRPC ErrorInfo `reason`.
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            ErrorCode::InvalidQuaternion => "invalid_quaternion",
            ErrorCode::NotARotation => "not_a_rotation",
            ErrorCode::InvalidEulerSequence => "invalid_euler_sequence",
            ErrorCode::InvalidAxis => "invalid_axis",
            ErrorCode::InvalidWeights => "invalid_weights",
            ErrorCode::ShapeMismatch => "shape_mismatch",
            ErrorCode::BatchTooLarge => "batch_too_large",
            ErrorCode::NonFiniteInput => "non_finite_input",
            ErrorCode::MalformedRequest => "malformed_request",
            ErrorCode::Overflow => "overflow",
        }
    }

    #[must_use]
    pub fn parse(s: &str) -> Option<ErrorCode> {
        ErrorCode::ALL.into_iter().find(|c| c.as_str() == s)
    }

    /// A one-line title for problem+json and the docs.
    #[must_use]
    pub const fn title(self) -> &'static str {
        match self {
            ErrorCode::InvalidQuaternion => "The quaternion cannot be used as a rotation",
            ErrorCode::NotARotation => "The matrix is not a rotation",
            ErrorCode::InvalidEulerSequence => "The Euler sequence is not valid",
            ErrorCode::InvalidAxis => "The rotation axis is not valid",
            ErrorCode::InvalidWeights => "The weights are not valid",
            ErrorCode::ShapeMismatch => "The inputs do not have matching shapes",
            ErrorCode::BatchTooLarge => "The request is larger than the service accepts",
            ErrorCode::NonFiniteInput => "An input number is not finite",
            ErrorCode::MalformedRequest => "The request is malformed",
            ErrorCode::Overflow => "The result is not representable as a finite number",
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A typed error: the code a client branches on, a message a person reads, and the request
/// field it concerns where there is one (`"q"`, `"matrix"`, `"weights[3]"`).
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    pub code: ErrorCode,
    pub message: String,
    pub field: Option<String>,
}

impl Error {
    #[must_use]
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Error { code, message: message.into(), field: None }
    }

    /// Names the request field the error concerns, unless a deeper layer already named one
    /// (then the deeper name is kept: it is the more precise).
    #[must_use]
    pub fn at(mut self, field: impl Into<String>) -> Self {
        if self.field.is_none() {
            self.field = Some(field.into());
        }
        self
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.field {
            Some(field) => write!(f, "{} ({}): {}", self.code, field, self.message),
            None => write!(f, "{}: {}", self.code, self.message),
        }
    }
}

impl std::error::Error for Error {}

pub type Result<T> = std::result::Result<T, Error>;
