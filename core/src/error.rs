//! The one error type of versor. Every public function of the core returns [`Result`]; the HTTP
//! and gRPC front doors map [`ErrorCode`] to their status codes in one place each, so a client
//! sees the same `code` whichever door it used.

use std::fmt;

/// The contract's error codes (`../shared/conventions.md`, "Errors"), plus `overflow` for a
/// result that would not be a finite f64 and `internal` for a fault of the service itself. The
/// `snake_case` name is the wire code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// A quaternion used as a rotation is zero, subnormal-only or non-finite; or normalize,
    /// inverse, ln or a power of a zero quaternion, or a division by a zero quaternion.
    InvalidQuaternion,
    /// A matrix that is not a rotation: orthogonality error above the tolerance, or det ≤ 0
    /// (a reflection, refused even with orthonormalize).
    NotARotation,
    /// A sequence that is not one of the 24 (`"ZYX"`, `"zyx"`, …).
    InvalidEulerSequence,
    /// An axis with no direction (a zero axis with a non-zero angle, a zero vector in
    /// align_vectors' only or primary pair), or adjacent Davenport axes not orthogonal.
    InvalidAxis,
    /// A negative weight, or all weights zero (mean, align_vectors).
    InvalidWeights,
    /// Inputs whose lengths do not fit together: empty lists, lists of different lengths, a
    /// flat batch that is not a whole number of items.
    ShapeMismatch,
    /// More items (or a larger answer) than the service accepts.
    BatchTooLarge,
    /// NaN or ±∞ anywhere except inside a quaternion used as a rotation.
    NonFiniteInput,
    /// A request that cannot be read as one: a wrong type, an unknown or missing field, an
    /// option out of its range (a `tolerance` that is not a finite number > 0).
    MalformedRequest,
    /// The exact result is not a finite f64 (the sum of two 1e308s, exp of w = 1000).
    Overflow,
    /// Key times not strictly increasing, or a time step that is not positive
    /// (`interpolate`, `spline`, `angular_velocity`).
    InvalidTimes,
    /// A query time outside the key times where extrapolation was not asked for.
    OutOfRange,
    /// A bug or a failure inside the service (a panicked task, a response that cannot be
    /// written): never caused by the input, so never answered as the client's fault, and never
    /// the expected error of a test vector.
    Internal,
    /// The server requires a bearer token and the request had none it accepts (only when the
    /// operator turned authentication on).
    Unauthenticated,
    /// The service has no room for the request now (its compute queue is full, or the bytes
    /// in flight would exceed its memory budget): not the request's fault, and worth retrying
    /// shortly. HTTP 503 with `Retry-After`, gRPC `UNAVAILABLE` (docs/conventions.md).
    Overloaded,
}

impl ErrorCode {
    /// Every code, in declaration order: for tables of codes (the docs, the doors' status
    /// maps) and for [`ErrorCode::parse`].
    pub const ALL: [ErrorCode; 15] = [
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
        ErrorCode::InvalidTimes,
        ErrorCode::OutOfRange,
        ErrorCode::Internal,
        ErrorCode::Unauthenticated,
        ErrorCode::Overloaded,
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
            ErrorCode::InvalidTimes => "invalid_times",
            ErrorCode::OutOfRange => "out_of_range",
            ErrorCode::Internal => "internal",
            ErrorCode::Unauthenticated => "unauthenticated",
            ErrorCode::Overloaded => "overloaded",
        }
    }

    /// The code of a wire name ([`ErrorCode::as_str`]'s inverse); `None` for any other text,
    /// case included (`"Internal"` is not a code).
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
            ErrorCode::InvalidTimes => {
                "The times are not strictly increasing, or a step is not positive"
            }
            ErrorCode::OutOfRange => "A query time is outside the key times",
            ErrorCode::Internal => "The service failed to answer; the request was not at fault",
            ErrorCode::Unauthenticated => "Authentication required",
            ErrorCode::Overloaded => "The server is busy",
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A typed error: the code a client branches on, a message a person reads, the request field
/// it concerns where there is one (`"q"`, `"matrix"`, `"weights[3]"`), and for a batch the
/// index of the failing item.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// What went wrong, for programs: the one part of an error a client should branch on.
    pub code: ErrorCode,
    /// For people; its wording may change, so no program should parse it.
    pub message: String,
    /// The request field the error concerns (`"q"`, `"matrix"`, `"weights[3]"`), where there
    /// is one; the innermost layer that knows it names it ([`Error::at`]).
    pub field: Option<String>,
    /// The 0-based index of the failing item of a batch (`convert`, `rotate_vectors`,
    /// `compose`): an item spans several numbers of the flat `field`, so it is not an index into
    /// it. The doors send it as a field of its own (problem+json `item`, gRPC ErrorInfo
    /// metadata `item`), so a client never has to read it out of the message.
    pub item: Option<usize>,
}

impl Error {
    /// An error with its code and message (cut to [`MAX_MESSAGE_CHARS`]), naming no field and
    /// no item yet: [`Error::at`] and [`Error::item`] add them.
    #[must_use]
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        Error { code, message: bounded(message.into(), MAX_MESSAGE_CHARS), field: None, item: None }
    }

    /// An [`ErrorCode::Internal`] error: for a fault of the service (a panicked task, a bug),
    /// which the doors answer as 500 / `INTERNAL`, never as the client's fault.
    #[must_use]
    pub fn internal(message: impl Into<String>) -> Self {
        Error::new(ErrorCode::Internal, message)
    }

    /// Names the failing item of a batch. As with [`Error::at`], an index already set by a
    /// deeper layer is kept.
    #[must_use]
    pub fn item(mut self, index: usize) -> Self {
        if self.item.is_none() {
            self.item = Some(index);
        }
        self
    }

    /// Names the request field the error concerns, unless a deeper layer already named one
    /// (then the deeper name is kept: it is the more precise).
    #[must_use]
    pub fn at(mut self, field: impl Into<String>) -> Self {
        if self.field.is_none() {
            self.field = Some(bounded(field.into(), MAX_FIELD_CHARS));
        }
        self
    }

    /// The error with its message and field cut to [`MAX_MESSAGE_CHARS`] and
    /// [`MAX_FIELD_CHARS`], for code that set them directly rather than through
    /// [`Error::new`] and [`Error::at`]. The doors call it before answering.
    #[must_use]
    pub fn bounded(mut self) -> Self {
        self.message = bounded(self.message, MAX_MESSAGE_CHARS);
        self.field = self.field.map(|f| bounded(f, MAX_FIELD_CHARS));
        self
    }
}

/// The most characters of an error message. Messages quote what the client sent (a field name,
/// an Euler sequence, a number), and a client may send a megabyte of it: an error answer must
/// stay small, and a gRPC status must fit in the 16 KiB of trailers a grpc-core client accepts.
pub const MAX_MESSAGE_CHARS: usize = 512;

/// The most characters of an error's `field` (a request path such as `data[7]` or `a.w`).
pub const MAX_FIELD_CHARS: usize = 128;

/// What replaces the end of a text that was cut.
const CUT: &str = "…";

/// `text` cut to at most `max` characters (the last of them [`CUT`]), at a character boundary.
fn bounded(mut text: String, max: usize) -> String {
    if text.len() <= max {
        return text;
    }
    if let Some((at, _)) = text.char_indices().nth(max - 1) {
        text.truncate(at);
        text.push_str(CUT);
    }
    text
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

/// The result of every fallible function of the core: a value, or the typed [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wire_names_are_unique_and_parse_back() {
        for code in ErrorCode::ALL {
            assert_eq!(ErrorCode::parse(code.as_str()), Some(code));
            assert_eq!(ErrorCode::ALL.iter().filter(|c| c.as_str() == code.as_str()).count(), 1);
        }
        assert_eq!(ErrorCode::parse("internal"), Some(ErrorCode::Internal));
        assert_eq!(ErrorCode::parse("Internal"), None);
    }

    #[test]
    fn echoed_text_is_bounded() {
        let huge = "k".repeat(1_000_000);
        let e =
            Error::new(ErrorCode::MalformedRequest, format!("unknown field `{huge}`")).at(&*huge);
        assert_eq!(e.message.chars().count(), MAX_MESSAGE_CHARS);
        assert!(e.message.starts_with("unknown field `kkk") && e.message.ends_with(CUT));
        assert_eq!(e.field.as_ref().unwrap().chars().count(), MAX_FIELD_CHARS);
        // Multi-byte characters are cut at a boundary, and short texts are left alone.
        let e = Error::new(ErrorCode::InvalidEulerSequence, "é".repeat(5000));
        assert_eq!(e.message.chars().count(), MAX_MESSAGE_CHARS);
        assert_eq!(
            Error::new(ErrorCode::Overflow, "short").at("q").to_string(),
            "overflow (q): short"
        );
        let mut e = Error::new(ErrorCode::ShapeMismatch, "x");
        e.message = huge.clone();
        e.field = Some(huge);
        let e = e.bounded();
        assert!(e.message.len() < 600 && e.field.unwrap().len() < 200);
    }

    #[test]
    fn internal_is_its_own_code() {
        let e = Error::internal("task panicked");
        assert_eq!((e.code, e.field, e.item), (ErrorCode::Internal, None, None));
        assert_eq!(e.message, "task panicked");
    }

    #[test]
    fn the_deepest_item_and_field_are_kept() {
        let e = Error::new(ErrorCode::NotARotation, "det R = -1").item(3).item(9).at("data");
        assert_eq!(e.item, Some(3));
        assert_eq!(e.at("other").field.as_deref(), Some("data"));
        assert_eq!(Error::new(ErrorCode::ShapeMismatch, "x").item, None);
    }

    #[test]
    fn batch_errors_carry_the_item_index() {
        use crate::batch;
        use crate::quaternion::Layout;
        // Item 1 of each: 1e200² overflows; a zero quaternion is no rotation.
        let big = [1.0, 0.0, 0.0, 0.0, 1e200, 0.0, 0.0, 0.0];
        let e = batch::compose(&big, &big, Layout::Wxyz).unwrap_err();
        assert_eq!((e.code, e.item), (ErrorCode::Overflow, Some(1)));
        let q = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let e = batch::rotate_vectors(&q, Layout::Wxyz, &[0.0; 9]).unwrap_err();
        assert_eq!((e.code, e.item), (ErrorCode::InvalidQuaternion, Some(1)));
        assert_eq!(e.field.as_deref(), Some("quaternions"));
        // A shape error concerns no one item.
        let e = batch::compose(&big[..5], &big[..5], Layout::Wxyz).unwrap_err();
        assert_eq!((e.code, e.item), (ErrorCode::ShapeMismatch, None));
    }
}
