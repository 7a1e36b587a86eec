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
    match body.iter().find(|b| !b.is_ascii_whitespace()) {
        // serde_json would say "EOF while parsing a value at line 1 column 0".
        None => return Err(empty_body::<T>()),
        // Every request is an object; serde would also read a struct from an array by position.
        Some(b'[') => return Err(not_an_object()),
        Some(_) => {}
    }
    reject_null(body)?;
    // The fast path; only a body that fails is read again, to name the field that failed.
    match serde_json::from_slice(body) {
        Ok(value) => Ok(value),
        Err(_) => {
            let mut de = serde_json::Deserializer::from_slice(body);
            let value = serde_path_to_error::deserialize(&mut de)
                .map_err(|e| with_expected_body::<T>(path_error(body, e)))?;
            de.end().map_err(|e| malformed(body, &e, None))?;
            Ok(value)
        }
    }
}

/// The request body of operation `O`, as [`parse_json`] reads it; an array of a batch
/// operation that is flat but was sent nested (`data` as `[[1, 0, 0], …]`) or as objects is
/// `malformed_request` naming the array (`data`, not `data[0]`) and saying how many numbers
/// one item takes. Only a body that failed is looked at again.
pub fn parse_request<O: Operation>(body: &[u8]) -> Result<O::Request> {
    parse_json::<O::Request>(body).map_err(|e| {
        flat_array_error(&O::INFO, e, |option| {
            let value: Value = serde_json::from_slice(body).ok()?;
            value.get(option)?.as_str().map(str::to_owned)
        })
    })
}

/// What an empty body is told: the body the request type takes, read off its schema (the
/// fields and kinds `versor ops --json` lists), so no list is kept by hand.
fn empty_body<T: ToSchema>() -> Error {
    Error::new(
        ErrorCode::MalformedRequest,
        format!("the request body is empty: send a JSON object {}", expected_body::<T>()),
    )
}

/// A required field missing at the top (`b`, not `a.z`): the detail also shows the body.
fn with_expected_body<T: ToSchema>(mut e: Error) -> Error {
    let top = e.field.as_deref().is_some_and(|f| !f.contains(['.', '[']));
    if top && e.message.starts_with("missing field") {
        e = Error { message: format!("{}; the body is {}", e.message, expected_body::<T>()), ..e }
            .bounded();
    }
    e
}

/// `{"a": quaternion, "b": quaternion}`, then the optional fields by name and what a
/// quaternion is when the type takes one, then where every operation's fields are listed.
fn expected_body<T: ToSchema>() -> String {
    let fields = super::schema::fields(&T::schema());
    let required: Vec<String> = fields
        .iter()
        .filter(|f| f.required)
        .map(|f| format!("\"{}\": {}", f.name, f.kind))
        .collect();
    let mut out = format!("{{{}}}", required.join(", "));
    let optional: Vec<&str> =
        fields.iter().filter(|f| !f.required).map(|f| f.name.as_str()).collect();
    if !optional.is_empty() {
        out += &format!(" (optional: {})", optional.join(", "));
    }
    if fields.iter().any(|f| f.kind.contains("quaternion")) {
        out += &format!("; a quaternion is {QUATERNION_SHAPE}");
    }
    out + "; every operation's fields: GET /docs or `versor ops`"
}

const QUATERNION_SHAPE: &str = r#"{"w": number, "x": number, "y": number, "z": number}"#;

/// See [`parse_request`]. `option` reads an option of the request (`from`) for an array
/// whose width depends on it.
fn flat_array_error(
    info: &super::OpInfo,
    e: Error,
    option: impl FnOnce(&str) -> Option<String>,
) -> Error {
    use super::Width;
    if e.code != ErrorCode::MalformedRequest {
        return e;
    }
    let Some(path) = e.field.as_deref() else { return e };
    let name = path.split(['[', '.']).next().unwrap_or(path);
    // Only an item of the array itself (`data[3]`), where a number goes.
    let index = &path[name.len()..];
    if !(index.starts_with('[') && index.ends_with(']') && !index[1..].contains('[')) {
        return e;
    }
    let what = if e.message.starts_with("invalid type: sequence") {
        "an array"
    } else if e.message.starts_with("invalid type: map") {
        "an object"
    } else {
        return e;
    };
    let Some(width) = info.arrays.iter().find(|a| a.field == name).and_then(|a| a.request) else {
        return e;
    };
    let (width, of) = match width {
        Width::Fixed(n) | Width::Single(n) => (n.to_string(), String::new()),
        Width::Of(of) => {
            let given = option(of);
            match given.as_deref().and_then(representation_width) {
                Some(n) => (n.to_string(), format!(" for {of} {:?}", given.unwrap_or_default())),
                None => ("width".to_owned(), format!(", the width of `{of}`")),
            }
        }
    };
    let mut err = Error::new(
        ErrorCode::MalformedRequest,
        format!(
            "`{name}` is a flat array of numbers: {width} per item{of}, the items one after \
             another (row-major, N×{width} numbers in all), not nested; {path} is {what}"
        ),
    );
    err.field = Some(name.to_owned());
    err
}

/// The numbers per item of a representation named in a request (`"matrix"`: 9).
fn representation_width(name: &str) -> Option<usize> {
    serde_json::from_value::<super::RepresentationName>(Value::String(name.to_owned()))
        .ok()
        .map(super::RepresentationName::width)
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
    let at = (path != "." && !path.is_empty()).then_some(path);
    let field = missing_field(&e.inner().to_string(), at.as_deref()).or(at);
    malformed(body, e.inner(), field)
}

/// serde names a missing field only in its message ("missing field `b`"), and the path it
/// gives is the object's: the field is the object's path and the name (`b`, `a.z`,
/// `quaternions[2].w`), as the gRPC door names a missing message field.
fn missing_field(message: &str, at: Option<&str>) -> Option<String> {
    let name = message.strip_prefix("missing field `")?.split('`').next()?;
    Some(match at {
        Some(at) => format!("{at}.{name}"),
        None => name.to_owned(),
    })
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
            let input = self.input;
            let req = from_value(input).map_err(|e| {
                flat_array_error(&O::INFO, e, |option| {
                    input.get(option)?.as_str().map(str::to_owned)
                })
            })?;
            let resp = O::run(req, &mut Call::new(self.limits))?;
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

    use crate::ops::{
        ConvertRequest, FromEulerRequest, FromMatrixRequest, PairRequest, QuaternionRequest,
    };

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

    /// The code and field of a bad body do not depend on the reader: the fast readers give up
    /// on it, and serde over the bytes (the HTTP door) and over a parsed value (the corpus
    /// runner, `call_json`) name the same field.
    #[test]
    fn every_reader_names_the_same_field() {
        fn both<T: RequestBody + std::fmt::Debug>(body: &str, field: &str) {
            assert!(T::parse_fast(body.as_bytes()).is_none(), "fast path took {body}");
            let bytes = refusal::<T>(body);
            let value: Value = serde_json::from_str(body).unwrap();
            let e = from_value::<T>(&value).expect_err(body);
            let parsed = (e.code, e.field.unwrap_or_default());
            assert_eq!(bytes, (ErrorCode::MalformedRequest, field.to_owned()), "{body}");
            assert_eq!(parsed, bytes, "{body}");
        }
        let q = r#"{"w": 1, "x": 0, "y": 0, "z": 0}"#;
        both::<PairRequest>(&format!(r#"{{"a": {q}}}"#), "b");
        both::<PairRequest>(&format!(r#"{{"b": {q}}}"#), "a");
        both::<PairRequest>(&format!(r#"{{"a": {{"w": 1, "x": 0, "y": 0}}, "b": {q}}}"#), "a.z");
        both::<PairRequest>(&format!(r#"{{"a": {q}, "b": {q}, "c": 1}}"#), "c");
        both::<PairRequest>(
            &format!(r#"{{"a": {{"w": 1, "x": 0, "y": 0, "z": 0, "v": 1}}, "b": {q}}}"#),
            "a.v",
        );
        both::<PairRequest>(&format!(r#"{{"a": "one", "b": {q}}}"#), "a");
        both::<PairRequest>(
            &format!(r#"{{"a": {{"w": true, "x": 0, "y": 0, "z": 0}}, "b": {q}}}"#),
            "a.w",
        );
        both::<QuaternionRequest>("{}", "q");
        both::<QuaternionRequest>(r#"{"q": [1, 0, 0, 0]}"#, "q");
        both::<FromMatrixRequest>(r#"{"matrix": [[1, 0, 0], [0, 1, 0]]}"#, "matrix");
        both::<FromMatrixRequest>(
            r#"{"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, "one"]]}"#,
            "matrix[2][2]",
        );
        both::<FromMatrixRequest>(r#"{"tolerance": 1e-3}"#, "matrix");
        both::<ConvertRequest>(r#"{"from": "matrix", "data": []}"#, "to");
        both::<ConvertRequest>(
            r#"{"from": "matrix", "to": "euler", "data": [], "degree": true}"#,
            "degree",
        );
    }

    #[test]
    fn an_empty_body_is_shown_the_body_it_should_be() {
        for body in ["", " ", "\r\n\t "] {
            let e = parse_json::<PairRequest>(body.as_bytes()).unwrap_err();
            assert_eq!((e.code, e.field.as_deref()), (ErrorCode::MalformedRequest, None));
            assert!(e.message.starts_with("the request body is empty"), "{}", e.message);
            assert!(e.message.contains(r#"{"a": quaternion, "b": quaternion}"#), "{}", e.message);
        }
        // Every operation's expected body fits in a message, and names its required fields.
        struct Each;
        impl crate::ops::EachOp for Each {
            fn visit<O: Operation>(&mut self) {
                let e = parse_request::<O>(b"").map(|_| ()).unwrap_err();
                assert!(!e.message.ends_with('…'), "{}: {}", O::INFO.name, e.message);
                for f in
                    super::super::schema::fields(&<O::Request as utoipa::PartialSchema>::schema())
                        .iter()
                        .filter(|f| f.required)
                {
                    let want = format!("\"{}\": {}", f.name, f.kind);
                    assert!(e.message.contains(&want), "{}: {want} in {}", O::INFO.name, e.message);
                }
            }
        }
        crate::ops::each_op(&mut Each);
    }

    #[test]
    fn a_nested_flat_array_is_told_its_width() {
        let refused = |op: &str, body: Value| {
            let e = call_json(op, &body, &Limits::default()).unwrap_err();
            let bytes = serde_json::to_vec(&body).unwrap();
            let http = crate::ops::with_op(op, Http(&bytes)).unwrap();
            assert_eq!((http.code, &http.field), (e.code, &e.field));
            // serde's own messages say the position in the text only when there is text.
            if e.message.contains("flat array") {
                assert_eq!(http.message, e.message);
            }
            (e.code, e.field.unwrap_or_default(), e.message)
        };
        struct Http<'a>(&'a [u8]);
        impl crate::ops::WithOp for Http<'_> {
            type Output = Error;
            fn visit<O: Operation>(self) -> Error {
                parse_request::<O>(self.0).map(|_| ()).unwrap_err()
            }
        }
        let i3 = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 1]]);
        let (code, field, message) = refused(
            "convert",
            serde_json::json!({"from": "matrix", "to": "quaternion", "data": [i3, i3]}),
        );
        assert_eq!((code, field.as_str()), (ErrorCode::MalformedRequest, "data"));
        assert!(message.contains(r#"9 per item for from "matrix""#), "{message}");
        let (_, field, message) =
            refused("convert", serde_json::json!({"to": "quaternion", "data": [[1, 0, 0, 0]]}));
        assert_eq!(field, "data");
        assert!(message.contains("the width of `from`"), "{message}");
        let (_, field, message) = refused(
            "slerp_batch",
            serde_json::json!({"q0": [1, 0, 0, 0], "q1": [1, 0, 0, 0], "t": [[0.5]]}),
        );
        assert_eq!(field, "t");
        assert!(
            message.contains("1 per item") && message.contains("t[0] is an array"),
            "{message}"
        );
        // Not a flat array, or not nested: serde's own words.
        let (_, field, message) =
            refused("align_vectors", serde_json::json!({"a": [[1, 0, 0]], "b": [[[1, 0, 0]]]}));
        assert_eq!(field, "b[0][0]");
        assert!(!message.contains("flat"), "{message}");
        let (_, field, _) = refused(
            "convert",
            serde_json::json!({"from": "matrix", "to": "quaternion", "data": [true]}),
        );
        assert_eq!(field, "data[0]");
    }

    #[test]
    fn a_response_that_cannot_be_written_is_internal() {
        let mut bad = std::collections::HashMap::new();
        bad.insert(vec![1u8], 1.0);
        assert_eq!(serde_bytes(&bad).unwrap_err().code, ErrorCode::Internal);
    }
}
