//! Binary answers: a batch response's arrays, pulled out of it by a serde [`ser::Serializer`]
//! ([`arrays_of`]), and written as `.npy`, `.npz` or raw bytes ([`answer`]).

use bytes::Bytes;
use serde::ser::{self, Serialize};

use super::npy;
use super::{Kind, Options, arrays, resolve};
use crate::error::{Error, Result};
use crate::ops::{OpInfo, Width};

/// The numbers of one array of an answer.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Column {
    Floats(Vec<f64>),
    /// Item indices (convert's `gimbal_lock`).
    Ints(Vec<u64>),
    /// Per-item answers yes or no (`approx_equal_batch`'s `equal`), `|b1` in `.npy`.
    Bools(Vec<bool>),
    /// Words (`mean_batch`'s `warnings`), `<U` in `.npy`.
    Texts(Vec<String>),
}

impl Column {
    fn len(&self) -> usize {
        match self {
            Column::Floats(v) => v.len(),
            Column::Ints(v) => v.len(),
            Column::Bools(v) => v.len(),
            Column::Texts(v) => v.len(),
        }
    }
}

/// A binary answer: the body, in pieces sent one after the other (an `.npy` of numbers is its
/// header and then the answer's own vector, not a copy of it), and the answer arrays it leaves
/// out (an `.npy` or raw answer holds the first; `Versor-Omitted-Arrays` names the others that
/// are not empty).
pub(crate) struct Answer {
    pub body: Vec<Bytes>,
    pub omitted: Vec<&'static str>,
}

#[cfg(test)]
impl Answer {
    /// The body in one piece.
    #[must_use]
    pub(crate) fn joined(&self) -> Vec<u8> {
        self.body.concat()
    }
}

/// Writes `resp` (a batch response) in `kind`, shaping each array by its width.
pub(crate) fn answer<T: Serialize>(
    op: &OpInfo,
    kind: Kind,
    options: &Options,
    resp: &T,
) -> Result<Answer> {
    let mut columns = arrays_of(resp)?;
    let shape = |field: &str, len: usize| -> Vec<usize> {
        let width = arrays(op).find(|a| a.field == field).and_then(|a| a.answer);
        match width.and_then(|w| resolve(w, options)) {
            _ if matches!(width, Some(Width::Single(_))) => vec![len],
            Some(9) if len.is_multiple_of(9) => vec![len / 9, 3, 3],
            Some(w) if w > 1 && len.is_multiple_of(w) => vec![len / w, w],
            _ => vec![len],
        }
    };
    let npy_of = |field: &str, c: &Column| match c {
        Column::Floats(v) => npy::write_npy(&shape(field, v.len()), v),
        Column::Ints(v) => npy::write_npy_i64(&[v.len()], v),
        Column::Bools(v) => npy::write_npy_bool(&[v.len()], v),
        Column::Texts(v) => npy::write_npy_text(v),
    };
    let omitted = columns
        .iter()
        .skip(1)
        .filter(|(_, c)| c.len() > 0)
        .map(|(n, _)| *n)
        .collect::<Vec<&'static str>>();
    if columns.is_empty() {
        return Err(Error::internal("a batch answer with no array"));
    }
    Ok(match kind {
        Kind::Npz => Answer {
            body: vec![Bytes::from(npy::write_npz(
                &columns.iter().map(|(n, c)| ((*n).to_owned(), npy_of(n, c))).collect::<Vec<_>>(),
            ))],
            omitted: Vec::new(),
        },
        Kind::Npy => {
            let (field, first) = columns.swap_remove(0);
            let body = match first {
                Column::Floats(v) => {
                    vec![
                        Bytes::from(npy::npy_header(&shape(field, v.len()))),
                        crate::ops::wire::le_bytes(v),
                    ]
                }
                other => vec![Bytes::from(npy_of(field, &other))],
            };
            Answer { body, omitted }
        }
        Kind::Raw => {
            let body = match columns.swap_remove(0).1 {
                Column::Floats(v) => crate::ops::wire::le_bytes(v),
                Column::Ints(v) => v.iter().flat_map(|i| i.to_le_bytes()).collect(),
                Column::Bools(v) => v.iter().map(|b| u8::from(*b)).collect(),
                Column::Texts(v) => v.join("\n").into_bytes().into(),
            };
            Answer { body: vec![body], omitted }
        }
        Kind::Json => return Err(Error::internal("a JSON answer written as binary")),
    })
}

/// The array fields of a response, in its field order, by serializing it into columns.
pub(crate) fn arrays_of<T: Serialize>(resp: &T) -> Result<Vec<(&'static str, Column)>> {
    let mut out = Vec::new();
    crate::ops::wire::collecting_whole(|| resp.serialize(Top(&mut out)))
        .map_err(|e| Error::internal(format!("a batch answer that is not arrays: {e}")))?;
    Ok(out)
}

#[derive(Debug)]
struct NotArrays(String);
impl std::fmt::Display for NotArrays {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for NotArrays {}
impl ser::Error for NotArrays {
    fn custom<T: std::fmt::Display>(msg: T) -> Self {
        NotArrays(msg.to_string())
    }
}

fn not_arrays<T>(what: &str) -> std::result::Result<T, NotArrays> {
    Err(NotArrays(format!("{what} is not an array of numbers")))
}

/// Refuses every serializer method named, as not an array of numbers.
macro_rules! refuse {
    ($($m:ident($($t:ty),*)),* $(,)?) => {
        $(fn $m(self $(, _: $t)*) -> std::result::Result<Self::Ok, NotArrays> {
            not_arrays(stringify!($m))
        })*
    };
}

/// The compound serializer types a serializer does not support.
macro_rules! no_compounds {
    () => {
        type SerializeTuple = ser::Impossible<Self::Ok, NotArrays>;
        type SerializeTupleStruct = ser::Impossible<Self::Ok, NotArrays>;
        type SerializeTupleVariant = ser::Impossible<Self::Ok, NotArrays>;
        type SerializeMap = ser::Impossible<Self::Ok, NotArrays>;
        type SerializeStructVariant = ser::Impossible<Self::Ok, NotArrays>;
        fn serialize_tuple(self, _: usize) -> std::result::Result<Self::SerializeTuple, NotArrays> {
            not_arrays("a tuple")
        }
        fn serialize_tuple_struct(
            self,
            _: &'static str,
            _: usize,
        ) -> std::result::Result<Self::SerializeTupleStruct, NotArrays> {
            not_arrays("a tuple struct")
        }
        fn serialize_tuple_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> std::result::Result<Self::SerializeTupleVariant, NotArrays> {
            not_arrays("a variant")
        }
        fn serialize_map(
            self,
            _: Option<usize>,
        ) -> std::result::Result<Self::SerializeMap, NotArrays> {
            not_arrays("a map")
        }
        fn serialize_struct_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: usize,
        ) -> std::result::Result<Self::SerializeStructVariant, NotArrays> {
            not_arrays("a variant")
        }
        fn serialize_unit_variant(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
        ) -> std::result::Result<Self::Ok, NotArrays> {
            not_arrays("a variant")
        }
        fn serialize_newtype_struct<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            v: &T,
        ) -> std::result::Result<Self::Ok, NotArrays> {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: ?Sized + Serialize>(
            self,
            _: &'static str,
            _: u32,
            _: &'static str,
            _: &T,
        ) -> std::result::Result<Self::Ok, NotArrays> {
            not_arrays("a variant")
        }
        fn serialize_unit_struct(
            self,
            _: &'static str,
        ) -> std::result::Result<Self::Ok, NotArrays> {
            not_arrays("a unit")
        }
        refuse!(serialize_char(char), serialize_bytes(&[u8]));
    };
}

/// The response itself: a struct whose fields are arrays.
struct Top<'a>(&'a mut Vec<(&'static str, Column)>);

impl<'a> ser::Serializer for Top<'a> {
    type Ok = ();
    type Error = NotArrays;
    type SerializeSeq = ser::Impossible<(), NotArrays>;
    type SerializeStruct = Self;
    no_compounds!();
    refuse!(
        serialize_i8(i8),
        serialize_i16(i16),
        serialize_i32(i32),
        serialize_i64(i64),
        serialize_u8(u8),
        serialize_u16(u16),
        serialize_u32(u32),
        serialize_u64(u64),
        serialize_f32(f32),
        serialize_f64(f64),
        serialize_none(),
        serialize_bool(bool),
        serialize_str(&str),
        serialize_unit()
    );
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> std::result::Result<(), NotArrays> {
        v.serialize(self)
    }
    fn serialize_seq(self, _: Option<usize>) -> std::result::Result<Self::SerializeSeq, NotArrays> {
        not_arrays("the answer")
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> std::result::Result<Self, NotArrays> {
        Ok(self)
    }
}

impl ser::SerializeStruct for Top<'_> {
    type Ok = ();
    type Error = NotArrays;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> std::result::Result<(), NotArrays> {
        let mut col = Collect::default();
        value.serialize(&mut col)?;
        let column = if !col.bools.is_empty() {
            if !(col.floats.is_empty() && col.ints.is_empty() && col.texts.is_empty()) {
                return not_arrays("a field of booleans and other things");
            }
            Column::Bools(col.bools)
        } else if !col.texts.is_empty() {
            if !(col.floats.is_empty() && col.ints.is_empty()) {
                return not_arrays("a field of words and numbers");
            }
            Column::Texts(col.texts)
        } else if col.floats.is_empty() && !col.ints.is_empty() {
            Column::Ints(col.ints)
        } else {
            Column::Floats(col.floats)
        };
        self.0.push((key, column));
        Ok(())
    }
    fn end(self) -> std::result::Result<(), NotArrays> {
        Ok(())
    }
}

/// The numbers of one field, nested sequences and structs (a `{w, x, y, z}` quaternion)
/// flattened in order.
#[derive(Default)]
struct Collect {
    floats: Vec<f64>,
    ints: Vec<u64>,
    bools: Vec<bool>,
    texts: Vec<String>,
}

impl Collect {
    fn int(&mut self, v: u64) {
        // A column of integers stays integers; one float makes it all floats.
        if self.floats.is_empty() {
            self.ints.push(v);
        } else {
            self.floats.push(v as f64);
        }
    }
    fn float(&mut self, v: f64) {
        if !self.ints.is_empty() {
            self.floats.extend(self.ints.drain(..).map(|i| i as f64));
        }
        self.floats.push(v);
    }
}

impl ser::Serializer for &mut Collect {
    type Ok = ();
    type Error = NotArrays;
    type SerializeSeq = Self;
    type SerializeStruct = Self;
    no_compounds!();
    fn serialize_bool(self, v: bool) -> std::result::Result<(), NotArrays> {
        self.bools.push(v);
        Ok(())
    }
    fn serialize_str(self, v: &str) -> std::result::Result<(), NotArrays> {
        self.texts.push(v.to_owned());
        Ok(())
    }
    fn serialize_i8(self, v: i8) -> std::result::Result<(), NotArrays> {
        self.serialize_i64(v.into())
    }
    fn serialize_i16(self, v: i16) -> std::result::Result<(), NotArrays> {
        self.serialize_i64(v.into())
    }
    fn serialize_i32(self, v: i32) -> std::result::Result<(), NotArrays> {
        self.serialize_i64(v.into())
    }
    fn serialize_i64(self, v: i64) -> std::result::Result<(), NotArrays> {
        match u64::try_from(v) {
            Ok(u) => self.int(u),
            Err(_) => self.float(v as f64),
        }
        Ok(())
    }
    fn serialize_u8(self, v: u8) -> std::result::Result<(), NotArrays> {
        self.serialize_u64(v.into())
    }
    fn serialize_u16(self, v: u16) -> std::result::Result<(), NotArrays> {
        self.serialize_u64(v.into())
    }
    fn serialize_u32(self, v: u32) -> std::result::Result<(), NotArrays> {
        self.serialize_u64(v.into())
    }
    fn serialize_u64(self, v: u64) -> std::result::Result<(), NotArrays> {
        self.int(v);
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> std::result::Result<(), NotArrays> {
        self.serialize_f64(v.into())
    }
    fn serialize_f64(self, v: f64) -> std::result::Result<(), NotArrays> {
        self.float(v);
        Ok(())
    }
    fn serialize_none(self) -> std::result::Result<(), NotArrays> {
        Ok(())
    }
    /// A whole array of numbers, given by `wire::floats` (the only unit an answer has).
    fn serialize_unit(self) -> std::result::Result<(), NotArrays> {
        let Some(given) = crate::ops::wire::take_given() else { return not_arrays("a unit") };
        if self.floats.is_empty() && self.ints.is_empty() {
            self.floats = given;
        } else {
            for v in given {
                self.float(v);
            }
        }
        Ok(())
    }
    fn serialize_some<T: ?Sized + Serialize>(self, v: &T) -> std::result::Result<(), NotArrays> {
        v.serialize(self)
    }
    fn serialize_seq(self, n: Option<usize>) -> std::result::Result<Self, NotArrays> {
        self.floats.reserve(n.unwrap_or(0));
        Ok(self)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> std::result::Result<Self, NotArrays> {
        Ok(self)
    }
}

/// A struct of numbers (a `{w, x, y, z}` quaternion): its fields in their declared order.
impl ser::SerializeStruct for &mut Collect {
    type Ok = ();
    type Error = NotArrays;
    fn serialize_field<T: ?Sized + Serialize>(
        &mut self,
        _: &'static str,
        v: &T,
    ) -> std::result::Result<(), NotArrays> {
        v.serialize(&mut **self)
    }
    fn end(self) -> std::result::Result<(), NotArrays> {
        Ok(())
    }
}

impl ser::SerializeSeq for &mut Collect {
    type Ok = ();
    type Error = NotArrays;
    fn serialize_element<T: ?Sized + Serialize>(
        &mut self,
        v: &T,
    ) -> std::result::Result<(), NotArrays> {
        v.serialize(&mut **self)
    }
    fn end(self) -> std::result::Result<(), NotArrays> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::http::binary::query_options;
    use crate::ops::{ConvertResponse, Operation, op};

    #[test]
    fn answers_take_their_natural_shape() {
        let resp = ConvertResponse { data: vec![0.0; 18], gimbal_lock: vec![1] };
        let opts = query_options(Some("from=quaternion&to=matrix")).unwrap();
        let a = answer(&op::Convert::INFO, Kind::Npy, &opts, &resp).unwrap();
        assert_eq!(npy::read_npy(&a.joined(), "data").unwrap().shape, vec![2, 3, 3]);
        assert_eq!(a.omitted, vec!["gimbal_lock"]);
        let z = answer(&op::Convert::INFO, Kind::Npz, &opts, &resp).unwrap();
        assert!(z.omitted.is_empty());
        let cols = arrays_of(&resp).unwrap();
        assert_eq!(cols[1], ("gimbal_lock", Column::Ints(vec![1])));
    }
}
