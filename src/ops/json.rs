//! JSON in and out of the operation table, shared by the HTTP front door, the corpus runner and
//! the conformance tool, so a body is parsed, and its errors are worded, one way only.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;
use utoipa::ToSchema;

use super::wire::AllFinite;
use super::{Call, Limits, Operation, WithOp, with_op};
use crate::error::{Error, ErrorCode, Result};

/// A request type of the table: read from JSON by serde, or by a hand-written reader of its own
/// where it has one ([`RequestBody::parse_fast`], for the commonest small bodies: src/ops/fast.rs).
pub trait RequestBody: DeserializeOwned + Serialize + ToSchema + Send + 'static {
    /// The request read from `body` without serde, or `None` to leave it to serde (which then
    /// answers every error and every odd but valid body).
    fn parse_fast(_body: &[u8]) -> Option<Self> {
        None
    }
}

/// A response type of the table: written as JSON by serde, or by a writer of its own where it
/// has one ([`ResponseBody::write_fast`]); every one is checked finite before it leaves.
pub trait ResponseBody: Serialize + ToSchema + AllFinite + Send + 'static {
    /// The JSON of the answer, exactly the bytes serde would write, or `None` to use serde.
    fn write_fast(&self) -> Option<Vec<u8>> {
        None
    }
}

/// Parses a request body. Syntax and type errors are `malformed_request` naming the offending
/// field; a number too large for an f64 (`1e999`) is `non_finite_input`, which is what it is.
pub fn parse_json<T: RequestBody>(body: &[u8]) -> Result<T> {
    if let Some(value) = T::parse_fast(body) {
        return Ok(value);
    }
    // Every request is an object; serde would also read a struct from an array by position.
    if body.iter().find(|b| !b.is_ascii_whitespace()).is_some_and(|b| *b == b'[') {
        return Err(not_an_object());
    }
    reject_null(body)?;
    // The fast path; only a body that fails is read again, to name the field that failed.
    match serde_json::from_slice(body) {
        Ok(value) => Ok(value),
        Err(_) => {
            let mut de = serde_json::Deserializer::from_slice(body);
            let value =
                serde_path_to_error::deserialize(&mut de).map_err(|e| path_error(body, e))?;
            de.end().map_err(|e| malformed(body, &e, None))?;
            Ok(value)
        }
    }
}

/// A response body, as `serde_json::to_vec` writes it.
pub fn to_json<T: ResponseBody>(resp: &T) -> Result<Vec<u8>> {
    match resp.write_fast() {
        Some(bytes) => Ok(bytes),
        None => serde_bytes(resp),
    }
}

fn serde_bytes<T: Serialize>(resp: &T) -> Result<Vec<u8>> {
    // Every response type serialises (no maps with non-string keys, non-finite numbers are
    // refused before this): a failure here is a bug, not the request's fault.
    serde_json::to_vec(resp).map_err(|e| Error::internal(format!("response not serialisable: {e}")))
}

/// As [`parse_json`], from an already parsed JSON value.
pub(crate) fn from_value<T: DeserializeOwned>(value: &Value) -> Result<T> {
    if value.is_array() {
        return Err(not_an_object());
    }
    // A `Value` holds only finite numbers, so nothing here can be `non_finite_input` by
    // overflow: there is no text to re-read.
    serde_path_to_error::deserialize(value).map_err(|e| path_error(&[], e))
}

/// No field of any request is nullable in openapi.yaml, so `null` is refused where serde
/// would read it as an absent `Option` (a client that sends `"atol": null` learns that the
/// field must be left out for its default, rather than having it taken silently). The scan is
/// a byte search; only a body with `null` somewhere (perhaps in a string) is parsed once more.
fn reject_null(body: &[u8]) -> Result<()> {
    if memchr::memmem::find(body, b"null").is_none() {
        return Ok(());
    }
    // A body that does not parse is left to serde, which names its own error.
    let Ok(value) = serde_json::from_slice::<Value>(body) else { return Ok(()) };
    match null_path(&value, String::new()) {
        None => Ok(()),
        Some(path) => Err(Error::new(
            ErrorCode::MalformedRequest,
            "null is not a value here: leave an optional field out to get its default",
        )
        .at(path)),
    }
}

/// Where the first `null` in `v` is, as `a.w` or `weights[3]` (serde_path_to_error's form).
fn null_path(v: &Value, at: String) -> Option<String> {
    match v {
        Value::Null => Some(if at.is_empty() { ".".to_owned() } else { at }),
        Value::Array(items) => {
            items.iter().enumerate().find_map(|(i, x)| null_path(x, format!("{at}[{i}]")))
        }
        Value::Object(map) => map.iter().find_map(|(k, x)| {
            null_path(x, if at.is_empty() { k.clone() } else { format!("{at}.{k}") })
        }),
        _ => None,
    }
}

fn not_an_object() -> Error {
    Error::new(ErrorCode::MalformedRequest, "the request body must be a JSON object")
}

fn path_error(body: &[u8], e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    let field = (path != "." && !path.is_empty()).then_some(path);
    malformed(body, e.inner(), field)
}

/// serde_json refuses a number beyond f64 (`1e999`) itself, before any visitor of ours sees it,
/// so the [`wire`](super::wire) number rule cannot say `non_finite_input` there. Instead the
/// token where serde_json stopped is read again by our own lexer: a valid JSON number that
/// rounds to infinity is `non_finite_input`, anything else `malformed_request`. Only a body
/// that fails is re-read, so the success path (and `src/ops/fast.rs`) is untouched; serde_json's
/// `arbitrary_precision` would have sent every number of every batch through a string instead.
fn malformed(body: &[u8], e: &serde_json::Error, field: Option<String>) -> Error {
    let at = super::wire::offset_of(body, e.line(), e.column());
    let code = if super::wire::overflowing_number_at(body, at) {
        ErrorCode::NonFiniteInput
    } else {
        ErrorCode::MalformedRequest
    };
    let mut err = Error::new(code, e.to_string());
    err.field = field;
    err
}

/// Runs operation `op` on a JSON request body and returns the JSON response body: the whole
/// contract of `POST /v1/{op}` without the HTTP.
pub fn call_json(op: &str, input: &Value, limits: &Limits) -> Result<Value> {
    struct Visit<'a> {
        input: &'a Value,
        limits: &'a Limits,
    }
    impl WithOp for Visit<'_> {
        type Output = Result<Value>;
        fn visit<O: Operation>(self) -> Result<Value> {
            let resp = O::run(from_value(self.input)?, &mut Call::new(self.limits))?;
            serde_json::to_value(resp)
                .map_err(|e| Error::internal(format!("response not serialisable: {e}")))
        }
    }
    with_op(op, Visit { input, limits }).unwrap_or_else(|| {
        Err(Error::new(ErrorCode::MalformedRequest, format!("unknown operation {op:?}")))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::ops::{ConvertRequest, FromEulerRequest, PairRequest};

    fn refusal<T: RequestBody + std::fmt::Debug>(body: &str) -> (ErrorCode, String) {
        let e = parse_json::<T>(body.as_bytes()).expect_err(body);
        (e.code, e.field.unwrap_or_default())
    }

    const B: &str = r#""b": {"w": 1, "x": 0, "y": 0, "z": 0}"#;

    #[test]
    fn a_number_beyond_f64_is_non_finite_input_naming_its_field() {
        for w in ["1e999", "-1e999", "1E+400", "-0.5e99999999999999999999", &"9".repeat(400)] {
            let body = format!(r#"{{"a": {{"w": {w}, "x": 0, "y": 0, "z": 0}}, {B}}}"#);
            assert_eq!(
                refusal::<PairRequest>(&body),
                (ErrorCode::NonFiniteInput, "a.w".into()),
                "{body}"
            );
        }
    }

    #[test]
    fn the_largest_numbers_are_fine() {
        for w in ["1e308", "-1.7976931348623157e308", "1e-999", "-0"] {
            let body = format!(r#"{{"a": {{"w": {w}, "x": 0, "y": 0, "z": 0}}, {B}}}"#);
            let req = parse_json::<PairRequest>(body.as_bytes()).expect(&body);
            assert_eq!(req.a.w, w.parse::<f64>().unwrap(), "{body}");
        }
    }

    #[test]
    fn a_huge_exponent_inside_a_batch_array() {
        // Across lines, so the error's line and column must both be read right.
        let body = "{\"from\": \"quaternion\", \"to\": \"matrix\",\n  \"data\": [1, 0, 0, 0,\n   \
                    0.5, 0.5, 0.5, 1e99999999999999999999999999]}";
        assert_eq!(refusal::<ConvertRequest>(body), (ErrorCode::NonFiniteInput, "data[7]".into()));
        let body = body.replace("1e99999999999999999999999999", "1e-99999999999999999999999999");
        let req = parse_json::<ConvertRequest>(body.as_bytes()).unwrap();
        assert_eq!(req.data[4..], [0.5, 0.5, 0.5, 0.0]);
    }

    #[test]
    fn the_first_fault_decides_and_strings_are_not_numbers() {
        // An unknown field before the huge number: serde stops there, so malformed_request.
        let body = format!(r#"{{"c": 1, "a": {{"w": 1e999, "x": 0, "y": 0, "z": 0}}, {B}}}"#);
        assert_eq!(refusal::<PairRequest>(&body).0, ErrorCode::MalformedRequest);
        // A huge number inside a string, then a real syntax error just after it.
        let body = r#"{"seq": "1e999" x, "angles": [0, 0, 0]}"#;
        assert_eq!(refusal::<FromEulerRequest>(body).0, ErrorCode::MalformedRequest);
        // Not a JSON number (a leading `+`, a bare exponent), however large.
        for w in ["+1e999", "1e", "01e999", ".1e999"] {
            let body = format!(r#"{{"a": {{"w": {w}, "x": 0, "y": 0, "z": 0}}, {B}}}"#);
            assert_eq!(refusal::<PairRequest>(&body).0, ErrorCode::MalformedRequest, "{body}");
        }
    }

    #[test]
    fn a_response_that_cannot_be_written_is_internal() {
        let mut bad = std::collections::HashMap::new();
        bad.insert(vec![1u8], 1.0);
        assert_eq!(serde_bytes(&bad).unwrap_err().code, ErrorCode::Internal);
    }
}
