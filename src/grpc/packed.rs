//! The bytes form of the batch messages' arrays (`data_le` beside `data`, …: little-endian f64,
//! what numpy's `tobytes()` gives). The server moves a request's bytes into its repeated fields
//! before the ordinary conversion, and moves the answer's numbers into bytes when the request
//! came that way, so the operation and the mapping of `convert/mod.rs` see one form only. Which
//! fields are twins is read off the proto by build.rs: every message has its [`Packed`] impl.

use super::pb;
use crate::error::{Error, ErrorCode, Result};
use crate::ops::wire::le_bytes;

/// A message's bytes twins, by its type. The defaults are a message without any.
pub trait Packed {
    /// Each repeated double field and its bytes twin, as the proto names them.
    const TWINS: &'static [(&'static str, &'static str)] = &[];

    /// Moves each array given as bytes into its repeated field, and says whether any was (the
    /// answer then goes back as bytes). Both forms of one array is `malformed_request`.
    fn unpack(&mut self) -> Result<bool> {
        Ok(false)
    }

    /// Moves the numbers of an answer into its bytes fields.
    fn pack(&mut self) {}
}

fn decode(bytes: &[u8], field: &str) -> Result<Vec<f64>> {
    if !bytes.len().is_multiple_of(8) {
        return Err(Error::new(
            ErrorCode::MalformedRequest,
            format!(
                "`{field}` has {} bytes, not a whole number of f64 (8 bytes each)",
                bytes.len()
            ),
        )
        .at(field));
    }
    Ok(crate::ops::wire::le_f64s(bytes).collect())
}

/// One array of a request: its bytes twin, when given, into the repeated field.
fn twin(
    numbers: &mut Vec<f64>,
    bytes: &mut bytes::Bytes,
    field: &str,
    bytes_field: &str,
) -> Result<bool> {
    if bytes.is_empty() {
        return Ok(false);
    }
    if !numbers.is_empty() {
        return Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("`{field}` and `{bytes_field}` are both given; send one form"),
        )
        .at(bytes_field));
    }
    *numbers = decode(&std::mem::take(bytes), bytes_field)?;
    Ok(true)
}

include!(concat!(env!("OUT_DIR"), "/versor_packed.rs"));

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes form written out plainly, to check `le_bytes` against.
    fn encode(numbers: &[f64]) -> bytes::Bytes {
        numbers.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>().into()
    }

    #[test]
    fn bytes_become_numbers_and_back_bit_for_bit() {
        let numbers = [1.0, -0.0, f64::MIN_POSITIVE, 1e308, 0.1];
        let mut m = pb::ConvertRequest { data_le: encode(&numbers), ..Default::default() };
        assert!(m.unpack().unwrap());
        assert!(m.data_le.is_empty());
        assert_eq!(
            m.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            numbers.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let mut r = pb::ConvertResponse { data: numbers.to_vec(), ..Default::default() };
        r.pack();
        assert!(r.data.is_empty());
        assert_eq!(r.data_le, encode(&numbers));
    }

    #[test]
    fn both_forms_or_a_ragged_length_is_malformed() {
        let mut m = pb::ComposeRequest { a: vec![1.0], a_le: encode(&[1.0]), ..Default::default() };
        let e = m.unpack().unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::MalformedRequest, Some("a_le")));
        let mut m = pb::ComposeRequest { b_le: vec![0; 12].into(), ..Default::default() };
        assert_eq!(m.unpack().unwrap_err().field.as_deref(), Some("b_le"));
        let mut plain = pb::ComposeRequest { a: vec![1.0], ..Default::default() };
        assert!(!plain.unpack().unwrap());
        assert!(!pb::MultiplyRequest::default().unpack().unwrap());
        assert_eq!(pb::ConvertRequest::TWINS, &[("data", "data_le")]);
        assert!(pb::ApproxEqualBatchResponse::TWINS.iter().all(|(f, _)| *f != "equal"));
    }
}
