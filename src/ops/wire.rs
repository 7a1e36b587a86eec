//! Wire shapes shared by the operations: the JSON number rule and the quaternion object.
//!
//! JSON has no NaN or infinity, yet a client must be able to send one and be told it is wrong
//! (rather than have its request fail as unparseable, which hides the real problem). So wherever
//! a number goes, the strings `"NaN"`, `"Infinity"` and `"-Infinity"` are accepted too, as the
//! proto3 JSON mapping does for doubles; the operations then refuse them with a typed error.
//! A number token too large for an f64 (`1e999`) is refused by serde_json before it reaches
//! [`Num`]; [`overflowing_number_at`] recognises it there, so it is `non_finite_input` too.

use std::fmt;

use serde::de::{self, Deserializer, SeqAccess, Visitor};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::quaternion::Quaternion;

/// One JSON number (or one of the three proto3 strings for non-finite doubles).
#[derive(Clone, Copy)]
pub(crate) struct Num(pub(crate) f64);

impl<'de> Deserialize<'de> for Num {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Num;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Num, E> {
                Ok(Num(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Num, E> {
                Ok(Num(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Num, E> {
                match v {
                    "NaN" => Ok(Num(f64::NAN)),
                    "Infinity" => Ok(Num(f64::INFINITY)),
                    "-Infinity" => Ok(Num(f64::NEG_INFINITY)),
                    _ => Err(E::invalid_value(de::Unexpected::Str(v), &self)),
                }
            }
        }
        d.deserialize_any(V)
    }
}

pub(crate) fn num<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Num::deserialize(d).map(|n| n.0)
}

/// The end of the range of a number in a float's form taken as an unsigned 64-bit integer:
/// 2⁶⁴, exclusive (the schema says `maximum: 18446744073709551615`).
pub(crate) const U64_END: f64 = 18_446_744_073_709_551_616.0;

/// An unsigned 64-bit integer (`seed`, `count`), also when written in a float's form (`7.0`,
/// `1e19`): JSON does not tell integers from floats, and JSON Schema counts `1.0` as an integer,
/// so a generated or reformatted request may say `7.0`. Such a number is taken as the float it
/// parses to when that is a whole number below 2⁶⁴; up to 2⁵³ that is always the number
/// written, above it a float's form may already have rounded (write large seeds as integers).
pub(crate) fn whole_u64<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    struct V;
    impl Visitor<'_> for V {
        type Value = u64;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("an unsigned 64-bit integer")
        }
        fn visit_u64<E: de::Error>(self, v: u64) -> Result<u64, E> {
            Ok(v)
        }
        fn visit_i64<E: de::Error>(self, v: i64) -> Result<u64, E> {
            u64::try_from(v).map_err(|_| E::invalid_value(de::Unexpected::Signed(v), &self))
        }
        fn visit_f64<E: de::Error>(self, v: f64) -> Result<u64, E> {
            if v.fract() == 0.0 && (0.0..U64_END).contains(&v) {
                // Exact: a whole float below 2⁶⁴ converts without rounding.
                #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                return Ok(v as u64);
            }
            Err(E::invalid_value(de::Unexpected::Float(v), &self))
        }
    }
    d.deserialize_any(V)
}

pub(crate) fn num_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Option::<Num>::deserialize(d).map(|n| n.map(|n| n.0))
}

pub(crate) fn vec3<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
    <[Num; 3]>::deserialize(d).map(|v| v.map(|n| n.0))
}

pub(crate) fn mat3<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 3]; 3], D::Error> {
    <[[Num; 3]; 3]>::deserialize(d).map(|m| m.map(|r| r.map(|n| n.0)))
}

pub(crate) fn vec3_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 3]>, D::Error> {
    Vec::<[Num; 3]>::deserialize(d).map(|l| l.into_iter().map(|v| v.map(|n| n.0)).collect())
}

pub(crate) fn num_list_opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    Option::<NumList>::deserialize(d).map(|l| l.map(|l| l.0))
}

pub(crate) fn num_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    NumList::deserialize(d).map(|l| l.0)
}

/// A flat list of numbers read straight into a `Vec<f64>`: batches are long, so no per-item
/// wrapper allocation or second copy.
struct NumList(Vec<f64>);

/// A whole `Vec<f64>` handed between the two ends of a serde call, which can only pass numbers
/// one at a time: the end that can take the vector says so for the length of the call
/// ([`wanting`]), the other end [`offer`]s it and then passes a unit, and the first [`take`]s
/// it on seeing that unit. Fed number by number, with serde's bookkeeping for each, 9×10⁶
/// numbers took about 80 ms on the way in and 4×10⁶ about 10 ms on the way out.
struct Handoff {
    wanted: std::cell::Cell<bool>,
    slot: std::cell::RefCell<Option<Vec<f64>>>,
}

type HandoffKey = std::thread::LocalKey<Handoff>;

thread_local! {
    /// A binary request's arrays (src/http/binary/mod.rs) into a `NumList` field.
    static INTO_NUM_LIST: Handoff = const {
        Handoff { wanted: std::cell::Cell::new(false), slot: std::cell::RefCell::new(None) }
    };
    /// A [`floats`] field of an answer into the binary answer collecting it.
    static OUT_OF_ANSWER: Handoff = const {
        Handoff { wanted: std::cell::Cell::new(false), slot: std::cell::RefCell::new(None) }
    };
}

/// Runs `f` with a whole vector wanted through `key`; reset afterwards even when `f` fails, so
/// no later call is handed one.
fn wanting<T>(key: &'static HandoffKey, f: impl FnOnce() -> T) -> T {
    struct Reset(&'static HandoffKey);
    impl Drop for Reset {
        fn drop(&mut self) {
            self.0.with(|h| {
                h.wanted.set(false);
                h.slot.take();
            });
        }
    }
    key.with(|h| h.wanted.set(true));
    let _reset = Reset(key);
    f()
}

fn is_wanted(key: &'static HandoffKey) -> bool {
    key.with(|h| h.wanted.get())
}

/// Leaves `numbers` to be taken when they are wanted; else gives them back.
fn offer(key: &'static HandoffKey, numbers: Vec<f64>) -> Result<(), Vec<f64>> {
    key.with(|h| {
        if !h.wanted.get() {
            return Err(numbers);
        }
        *h.slot.borrow_mut() = Some(numbers);
        Ok(())
    })
}

fn take(key: &'static HandoffKey) -> Option<Vec<f64>> {
    key.with(|h| h.slot.take())
}

/// For a binary deserializer: whether the field being read takes a whole `Vec<f64>`, and if it
/// does, the vector, to be followed by `visit_unit` on the visitor it was given.
pub(crate) fn hand_over_whole(numbers: Vec<f64>) -> Result<(), Vec<f64>> {
    offer(&INTO_NUM_LIST, numbers)
}

impl<'de> Deserialize<'de> for NumList {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NumList;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an array of numbers")
            }
            fn visit_unit<E: de::Error>(self) -> Result<NumList, E> {
                match take(&INTO_NUM_LIST) {
                    Some(numbers) => Ok(NumList(numbers)),
                    None => Err(E::invalid_type(de::Unexpected::Unit, &self)),
                }
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<NumList, A::Error> {
                // The size hint comes from the client; cap the pre-allocation so a lying hint
                // cannot reserve memory the body does not back.
                let mut out = Vec::with_capacity(seq.size_hint().unwrap_or(0).min(1 << 16));
                while let Some(Num(v)) = seq.next_element()? {
                    out.push(v);
                }
                Ok(NumList(out))
            }
        }
        wanting(&INTO_NUM_LIST, || d.deserialize_seq(V))
    }
}

/// Serializes an answer's array of numbers; a binary answer (src/http/binary/answer.rs), which
/// wants it whole while it collects, gets it in one `memcpy` instead of number by number.
pub(crate) fn floats<S: serde::Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
    if is_wanted(&OUT_OF_ANSWER) {
        let _ = offer(&OUT_OF_ANSWER, v.to_vec());
        return s.serialize_unit();
    }
    s.collect_seq(v)
}

/// Runs `f` (a serializer collecting an answer's arrays) with every [`floats`] field giving its
/// array whole, to be taken by [`take_given`] when the serializer sees `serialize_unit`.
pub(crate) fn collecting_whole<T>(f: impl FnOnce() -> T) -> T {
    wanting(&OUT_OF_ANSWER, f)
}

/// The array a [`floats`] field gave, if it just gave one.
pub(crate) fn take_given() -> Option<Vec<f64>> {
    take(&OUT_OF_ANSWER)
}

/// The little-endian f64 in `bytes`, a trailing part of a number ignored (callers check the
/// length first, with their own error).
pub(crate) fn le_f64s(bytes: &[u8]) -> impl Iterator<Item = f64> + '_ {
    bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
}

/// The numbers as raw little-endian f64, without a copy where the machine is little-endian:
/// the bytes are the vector's own.
#[must_use]
pub(crate) fn le_bytes(data: Vec<f64>) -> bytes::Bytes {
    #[cfg(target_endian = "little")]
    {
        struct Le(Vec<f64>);
        impl AsRef<[u8]> for Le {
            fn as_ref(&self) -> &[u8] {
                bytemuck::cast_slice(&self.0)
            }
        }
        bytes::Bytes::from_owner(Le(data))
    }
    #[cfg(not(target_endian = "little"))]
    {
        bytes::Bytes::from(data.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>())
    }
}

/// The byte offset of serde_json's error position: `line` is 1-based, `column` counts the bytes
/// of that line read so far. Line 0 (an error with no position, as from a `Value`) gives 0.
pub(crate) fn offset_of(body: &[u8], line: usize, column: usize) -> usize {
    let line_start = if line <= 1 {
        0
    } else {
        body.iter()
            .enumerate()
            .filter(|(_, b)| **b == b'\n')
            .nth(line - 2)
            .map_or(body.len(), |(i, _)| i + 1)
    };
    line_start.saturating_add(column).min(body.len())
}

/// Whether the JSON text `body` holds, where a parser reading it stopped at byte `at`, a number
/// token that is valid JSON and too large for an f64 (`1e999`, `-1e999`, 400 digits). The text
/// is cut into strings and words (runs between whitespace and `,:[]{}"`), so a number inside a
/// string is not one, and a word counts only when all of it is a JSON number (`01e999`,
/// `+1e999`, `.1e999` are not). A parser stops within the token or just after it (serde_json:
/// at most one byte past its last digit), so a token counts when `at` is in `start + 1 ..= end + 1`.
pub(crate) fn overflowing_number_at(body: &[u8], at: usize) -> bool {
    let delimiter = |b: u8| b.is_ascii_whitespace() || b",:[]{}\"".contains(&b);
    let mut i = 0;
    while i < body.len() && i <= at {
        if body[i] == b'"' {
            i += 1;
            while let Some(&b) = body.get(i) {
                i += if b == b'\\' { 2 } else { 1 };
                if b == b'"' {
                    break;
                }
            }
        } else if delimiter(body[i]) {
            i += 1;
        } else {
            let start = i;
            while body.get(i).is_some_and(|&b| !delimiter(b)) {
                i += 1;
            }
            let word = &body[start..i];
            if start < at && at <= i + 1 && is_number(word) && number_overflows(word) {
                return true;
            }
        }
    }
    false
}

/// Whether all of `b` is a JSON number: `-? (0 | [1-9][0-9]*) (. [0-9]+)? ([eE] [+-]? [0-9]+)?`.
fn is_number(b: &[u8]) -> bool {
    let digits = |mut i: usize| {
        while b.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        i
    };
    let mut i = usize::from(b.first() == Some(&b'-'));
    match b.get(i) {
        Some(b'0') => i += 1,
        Some(b'1'..=b'9') => i = digits(i),
        _ => return false,
    }
    if b.get(i) == Some(&b'.') {
        let end = digits(i + 1);
        if end == i + 1 {
            return false;
        }
        i = end;
    }
    if let Some(b'e' | b'E') = b.get(i) {
        i += 1;
        if let Some(b'+' | b'-') = b.get(i) {
            i += 1;
        }
        let end = digits(i);
        if end == i {
            return false;
        }
        i = end;
    }
    i == b.len()
}

/// A JSON number token is also a Rust float literal, and `str::parse` rounds correctly (as
/// serde_json's `float_roundtrip` does) and gives ±infinity past f64::MAX.
fn number_overflows(token: &[u8]) -> bool {
    std::str::from_utf8(token)
        .ok()
        .and_then(|t| t.parse::<f64>().ok())
        .is_some_and(f64::is_infinite)
}

/// A quaternion on the wire: named fields, so scalar-first / scalar-last cannot be confused.
/// Only a JSON object is accepted: serde would otherwise also read `[w, x, y, z]` by position,
/// which is exactly the order confusion the named fields exist to prevent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
#[schema(as = Quaternion, example = json!({"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}))]
// For the schema (`additionalProperties: false`): the Deserialize below refuses unknown fields.
#[serde(deny_unknown_fields)]
pub struct WireQuaternion {
    #[schema(value_type = crate::ops::schema::Number)]
    pub w: f64,
    #[schema(value_type = crate::ops::schema::Number)]
    pub x: f64,
    #[schema(value_type = crate::ops::schema::Number)]
    pub y: f64,
    #[schema(value_type = crate::ops::schema::Number)]
    pub z: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuaternionFields {
    #[serde(deserialize_with = "num")]
    w: f64,
    #[serde(deserialize_with = "num")]
    x: f64,
    #[serde(deserialize_with = "num")]
    y: f64,
    #[serde(deserialize_with = "num")]
    z: f64,
}

impl<'de> Deserialize<'de> for WireQuaternion {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WireQuaternion;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a quaternion object {\"w\", \"x\", \"y\", \"z\"}")
            }
            fn visit_map<A: de::MapAccess<'de>>(self, map: A) -> Result<WireQuaternion, A::Error> {
                let q = QuaternionFields::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(WireQuaternion { w: q.w, x: q.x, y: q.y, z: q.z })
            }
        }
        d.deserialize_map(V)
    }
}

impl From<WireQuaternion> for Quaternion {
    fn from(q: WireQuaternion) -> Self {
        Quaternion::from_wxyz(q.w, q.x, q.y, q.z)
    }
}

impl From<Quaternion> for WireQuaternion {
    fn from(q: Quaternion) -> Self {
        WireQuaternion { w: q.w, x: q.x, y: q.y, z: q.z }
    }
}

/// Implemented by every response: the last guard that no NaN or infinity reaches a client
/// (serde_json would print it as `null`, and a gRPC client would get it silently).
pub trait AllFinite {
    /// No NaN and no infinity anywhere in the value.
    fn all_finite(&self) -> bool;
}

impl AllFinite for f64 {
    fn all_finite(&self) -> bool {
        self.is_finite()
    }
}

impl AllFinite for bool {
    fn all_finite(&self) -> bool {
        true
    }
}

impl AllFinite for String {
    fn all_finite(&self) -> bool {
        true
    }
}

impl AllFinite for WireQuaternion {
    fn all_finite(&self) -> bool {
        Quaternion::from(*self).is_finite()
    }
}

impl<T: AllFinite, const N: usize> AllFinite for [T; N] {
    fn all_finite(&self) -> bool {
        self.iter().all(AllFinite::all_finite)
    }
}

impl<T: AllFinite> AllFinite for Vec<T> {
    fn all_finite(&self) -> bool {
        self.iter().all(AllFinite::all_finite)
    }
}

impl<T: AllFinite> AllFinite for Option<T> {
    fn all_finite(&self) -> bool {
        self.as_ref().is_none_or(AllFinite::all_finite)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_numbers_by_the_grammar() {
        for yes in ["0", "-0", "1e999", "-1.5E+3", "10", "0.0e-0"] {
            assert!(is_number(yes.as_bytes()), "{yes}");
        }
        for no in ["", "-", "01", "+1", ".5", "1.", "1e", "1e+", "1.e5", "0x1", "1e5x", "--1"] {
            assert!(!is_number(no.as_bytes()), "{no}");
        }
    }

    #[test]
    fn the_overflowing_token_must_be_where_the_parser_stopped() {
        let body = br#"[1e999, 2, "1e999", 3e999x]"#;
        // `1e999` spans 1..6: found from just inside it to one past its end.
        assert!(!overflowing_number_at(body, 1));
        assert!((2..=7).all(|at| overflowing_number_at(body, at)));
        // `2` is a fine number, the string holds no number, and `3e999x` is no JSON number.
        assert!(!overflowing_number_at(body, 9));
        assert!((12..18).all(|at| !overflowing_number_at(body, at)));
        assert!((20..27).all(|at| !overflowing_number_at(body, at)));
    }

    #[test]
    fn offsets_count_lines_and_columns() {
        let body = b"ab\ncd\n\nef";
        assert_eq!(offset_of(body, 1, 2), 2);
        assert_eq!(offset_of(body, 2, 1), 4);
        assert_eq!(offset_of(body, 3, 0), 6);
        assert_eq!(offset_of(body, 4, 1), 8);
        assert_eq!(offset_of(body, 0, 0), 0);
        assert_eq!(offset_of(body, 9, 9), body.len());
    }
}
