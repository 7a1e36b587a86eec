//! JSON in and out of the operation table, shared by the HTTP front door, the corpus runner and
//! the conformance tool, so a body is parsed, and its errors are worded, one way only.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::*;

/// Parses a request body. Syntax and type errors are `malformed_request` naming the offending
/// field; a number too large for an f64 (`1e999`) is `non_finite_input`, which is what it is.
pub fn parse_json<T: DeserializeOwned + 'static>(body: &[u8]) -> Result<T> {
    if let Some(value) = super::fast::parse(body) {
        return Ok(value);
    }
    // Every request is an object; serde would also read a struct from an array by position.
    if body.iter().find(|b| !b.is_ascii_whitespace()).is_some_and(|b| *b == b'[') {
        return Err(not_an_object());
    }
    // The fast path; only a body that fails is read again, to name the field that failed.
    match serde_json::from_slice(body) {
        Ok(value) => Ok(value),
        Err(_) => {
            let mut de = serde_json::Deserializer::from_slice(body);
            let value = serde_path_to_error::deserialize(&mut de).map_err(path_error)?;
            de.end().map_err(|e| malformed(&e, None))?;
            Ok(value)
        }
    }
}

/// A response body, as `serde_json::to_vec` writes it.
pub fn to_json<T: Serialize + 'static>(resp: &T) -> Result<Vec<u8>> {
    if let Some(bytes) = super::fast::write(resp) {
        return Ok(bytes);
    }
    serde_json::to_vec(resp)
        .map_err(|e| Error::new(ErrorCode::Overflow, format!("response not serialisable: {e}")))
}

/// As [`parse_json`], from an already parsed JSON value.
pub fn from_value<T: DeserializeOwned>(value: &Value) -> Result<T> {
    if value.is_array() {
        return Err(not_an_object());
    }
    serde_path_to_error::deserialize(value).map_err(path_error)
}

fn not_an_object() -> Error {
    Error::new(ErrorCode::MalformedRequest, "the request body must be a JSON object")
}

fn path_error(e: serde_path_to_error::Error<serde_json::Error>) -> Error {
    let path = e.path().to_string();
    let field = (path != "." && !path.is_empty()).then_some(path);
    malformed(e.inner(), field)
}

fn malformed(e: &serde_json::Error, field: Option<String>) -> Error {
    let text = e.to_string();
    let code = if text.starts_with("number out of range") {
        ErrorCode::NonFiniteInput
    } else {
        ErrorCode::MalformedRequest
    };
    let mut err = Error::new(code, text);
    err.field = field;
    err
}

/// Runs operation `op` on a JSON request body and returns the JSON response body: the whole
/// contract of `POST /v1/{op}` without the HTTP.
pub fn call_json(op: &str, input: &Value, limits: &Limits) -> Result<Value> {
    struct Call<'a> {
        input: &'a Value,
        limits: &'a Limits,
    }
    impl WithOp for Call<'_> {
        type Output = Result<Value>;
        fn visit<O: Operation>(self) -> Result<Value> {
            let resp = O::run(from_value(self.input)?, self.limits)?;
            serde_json::to_value(resp).map_err(|e| {
                Error::new(ErrorCode::Overflow, format!("response not serialisable: {e}"))
            })
        }
    }
    with_op(op, Call { input, limits }).unwrap_or_else(|| {
        Err(Error::new(ErrorCode::MalformedRequest, format!("unknown operation {op:?}")))
    })
}
