//! The bytes form of the batch messages' arrays (`data_le` beside `data`, …: little-endian f64,
//! what numpy's `tobytes()` gives). The server moves a request's bytes into its repeated fields
//! before the ordinary conversion, and moves the answer's numbers into bytes when the request
//! came that way, so the operation and the mapping of `convert.rs` see one form only.

use std::any::Any;

use super::pb;
use crate::error::{Error, ErrorCode, Result};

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

/// One line per batch message: each repeated double field and its bytes twin. A batch message
/// added to the proto with a bytes form needs its line here.
macro_rules! packed {
    ($($msg:ident { $($field:ident => $bytes:ident),* $(,)? })*) => {
        /// Moves each array of a request given as bytes into its repeated field, and says
        /// whether any was (the answer then goes back as bytes). Both forms of one array is
        /// `malformed_request`. Messages without a bytes form pass untouched.
        pub(super) fn unpack(message: &mut dyn Any) -> Result<bool> {
            $(if let Some(m) = message.downcast_mut::<pb::$msg>() {
                let mut any = false;
                $(if !m.$bytes.is_empty() {
                    if !m.$field.is_empty() {
                        return Err(Error::new(
                            ErrorCode::MalformedRequest,
                            concat!("`", stringify!($field), "` and `", stringify!($bytes),
                                "` are both given; send one form"),
                        )
                        .at(stringify!($bytes)));
                    }
                    m.$field = decode(&std::mem::take(&mut m.$bytes), stringify!($bytes))?;
                    any = true;
                })*
                return Ok(any);
            })*
            Ok(false)
        }

        /// Moves the numbers of an answer into its bytes fields.
        pub(super) fn pack(message: &mut dyn Any) {
            $(if let Some(m) = message.downcast_mut::<pb::$msg>() {
                $(m.$bytes = crate::ops::wire::le_bytes(std::mem::take(&mut m.$field));)*
                return;
            })*
        }
    };
}

packed! {
    ConvertRequest { data => data_le }
    ConvertResponse { data => data_le }
    RotateVectorsRequest { quaternions => quaternions_le, vectors => vectors_le }
    RotateVectorsResponse { vectors => vectors_le }
    ComposeRequest { a => a_le, b => b_le }
    ComposeResponse { quaternions => quaternions_le }
    InverseBatchRequest { quaternions => quaternions_le }
    InverseBatchResponse { quaternions => quaternions_le }
    RelativeBatchRequest { a => a_le, b => b_le }
    RelativeBatchResponse { quaternions => quaternions_le }
    AngularDistanceBatchRequest { a => a_le, b => b_le }
    AngularDistanceBatchResponse { angles => angles_le }
    MagnitudeBatchRequest { quaternions => quaternions_le }
    MagnitudeBatchResponse { angles => angles_le }
    PowerBatchRequest { quaternions => quaternions_le, t => t_le }
    PowerBatchResponse { quaternions => quaternions_le }
    SlerpBatchRequest { q0 => q0_le, q1 => q1_le, t => t_le }
    SlerpBatchResponse { quaternions => quaternions_le }
    ApproxEqualBatchRequest { a => a_le, b => b_le }
    // `equal` (booleans) has no bytes form; only the angles move.
    ApproxEqualBatchResponse { angles => angles_le }
    // The answer is one quaternion: nothing to move.
    MeanBatchRequest { quaternions => quaternions_le, weights => weights_le }
}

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
        assert!(unpack(&mut m).unwrap());
        assert!(m.data_le.is_empty());
        assert_eq!(
            m.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            numbers.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        let mut r = pb::ConvertResponse { data: numbers.to_vec(), ..Default::default() };
        pack(&mut r);
        assert!(r.data.is_empty());
        assert_eq!(r.data_le, encode(&numbers));
    }

    #[test]
    fn both_forms_or_a_ragged_length_is_malformed() {
        let mut m = pb::ComposeRequest { a: vec![1.0], a_le: encode(&[1.0]), ..Default::default() };
        let e = unpack(&mut m).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::MalformedRequest, Some("a_le")));
        let mut m = pb::ComposeRequest { b_le: vec![0; 12].into(), ..Default::default() };
        assert_eq!(unpack(&mut m).unwrap_err().field.as_deref(), Some("b_le"));
        let mut plain = pb::ComposeRequest { a: vec![1.0], ..Default::default() };
        assert!(!unpack(&mut plain).unwrap());
        assert!(!unpack(&mut pb::MultiplyRequest::default()).unwrap());
    }
}
