//! Binary batch bodies on the HTTP door: the batch operations (those whose row declares arrays,
//! [`OpInfo::arrays`]) also take and give NumPy `.npy`, `.npz` and raw little-endian f64,
//! so that a numpy client sends `np.save` bytes instead of millions of decimal numbers.
//!
//! A binary request is turned into the operation's own JSON request type: the options from the
//! query string, the arrays from the body, through serde, so the operation validates it
//! exactly as a JSON request and a later batch operation needs nothing here. The answer is the
//! response type's arrays, taken out of it by a serde serializer ([`arrays_of`]).

use bytes::Bytes;
use serde::de::{self, DeserializeOwned, IntoDeserializer, MapAccess, Visitor};
use serde::ser::{self, Serialize};
use serde_json::Value;

use super::npy::{self, Array};
use crate::error::{Error, ErrorCode, Result};
use crate::ops::{BatchArray, OpInfo, RepresentationName, Width};

/// The body formats of a batch operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Json,
    /// One `.npy` array: operations of one request array (convert).
    Npy,
    /// `np.savez` of named arrays, the names being the request's fields.
    Npz,
    /// Raw little-endian f64: operations of one request array.
    Raw,
}

impl Kind {
    pub(crate) const NPY: &'static str = "application/x-npy";
    pub(crate) const NPZ: &'static str = "application/x-npz";
    pub(crate) const RAW: &'static str = "application/octet-stream";

    /// The kind of a `Content-Type` or of one media range of `Accept`.
    #[must_use]
    pub(crate) fn of_media(media: &str) -> Option<Kind> {
        // Compared without case and without allocating: this runs on every request.
        let essence = media.split(';').next().unwrap_or("").trim();
        [Kind::Json, Kind::Npy, Kind::Npz, Kind::Raw]
            .into_iter()
            .find(|k| k.media().eq_ignore_ascii_case(essence))
    }

    #[must_use]
    pub(crate) const fn media(self) -> &'static str {
        match self {
            Kind::Json => "application/json",
            Kind::Npy => Self::NPY,
            Kind::Npz => Self::NPZ,
            Kind::Raw => Self::RAW,
        }
    }

    /// The answer's kind: the first type of `Accept` that is one of ours; else (no `Accept`,
    /// `*/*`, or none of ours) the request's own.
    #[must_use]
    pub(crate) fn answer(accept: Option<&str>, request: Kind) -> Kind {
        accept.into_iter().flat_map(|a| a.split(',')).find_map(Kind::of_media).unwrap_or(request)
    }
}

/// The arrays of operation `op`, as its row of the table declares them.
fn arrays(op: &OpInfo) -> impl Iterator<Item = &'static BatchArray> {
    op.arrays.iter()
}

/// The binary types a request of `op` may have: `.npz` for a batch operation; `.npy` and raw
/// f64 too when it needs one array. Empty for the other operations. For the OpenAPI document.
#[must_use]
pub(crate) fn request_kinds(op: &OpInfo) -> Vec<Kind> {
    match required_fields(op).len() {
        0 if !op.is_batch() => Vec::new(),
        1 => vec![Kind::Npy, Kind::Npz, Kind::Raw],
        _ => vec![Kind::Npz],
    }
}

/// The binary types of `op`'s answers (every one, for every batch operation).
#[must_use]
pub(crate) fn answer_kinds(op: &OpInfo) -> Vec<Kind> {
    if op.is_batch() { vec![Kind::Npy, Kind::Npz, Kind::Raw] } else { Vec::new() }
}

/// The request arrays of `op` and whether each may be left out, in `ARRAYS` order.
#[must_use]
pub(crate) fn request_arrays(op: &OpInfo) -> Vec<(&'static str, bool)> {
    arrays(op).filter(|a| a.request.is_some()).map(|a| (a.field, a.optional)).collect()
}

/// The answer arrays of `op`, in `ARRAYS` order (the answer's own field order).
#[must_use]
pub(crate) fn answer_arrays(op: &OpInfo) -> Vec<&'static str> {
    arrays(op).filter(|a| a.answer.is_some()).map(|a| a.field).collect()
}

fn request_fields(op: &OpInfo) -> Vec<&'static str> {
    arrays(op).filter(|a| a.request.is_some()).map(|a| a.field).collect()
}

/// The request arrays a client must send: a lone `.npy` or raw body is the one of these when
/// there is one.
fn required_fields(op: &OpInfo) -> Vec<&'static str> {
    arrays(op).filter(|a| a.request.is_some() && !a.optional).map(|a| a.field).collect()
}

/// The options of a request (everything but its arrays), as JSON values: the query string of a
/// binary request, the top-level scalars of a JSON one.
pub(crate) type Options = Vec<(String, Value)>;

/// A query string's options: `true`/`false` are booleans, numbers are numbers, anything else a
/// string (no option of a batch operation is a string that reads as a number).
pub(crate) fn query_options(query: Option<&str>) -> Result<Options> {
    let pairs: Vec<(String, String)> = serde_urlencoded::from_str(query.unwrap_or(""))
        .map_err(|e| Error::new(ErrorCode::MalformedRequest, format!("the query string: {e}")))?;
    Ok(pairs
        .into_iter()
        .map(|(k, v)| {
            let value = match v.as_str() {
                "true" => Value::Bool(true),
                "false" => Value::Bool(false),
                _ => serde_json::from_str::<serde_json::Number>(&v)
                    .map_or(Value::String(v), Value::Number),
            };
            (k, value)
        })
        .collect())
}

/// The top-level scalar options of a JSON request body, its arrays skipped unread; used only
/// to shape a binary answer to a JSON request.
#[must_use]
pub(crate) fn json_options(body: &[u8]) -> Options {
    struct Top(Options);
    impl<'de> serde::Deserialize<'de> for Top {
        fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Top, D::Error> {
            struct V;
            impl<'de> Visitor<'de> for V {
                type Value = Top;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("an object")
                }
                fn visit_map<A: MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> std::result::Result<Top, A::Error> {
                    let mut out = Vec::new();
                    while let Some(k) = m.next_key::<String>()? {
                        if let Scalar(Some(v)) = m.next_value()? {
                            out.push((k, v));
                        }
                    }
                    Ok(Top(out))
                }
            }
            d.deserialize_map(V)
        }
    }
    struct Scalar(Option<Value>);
    impl<'de> serde::Deserialize<'de> for Scalar {
        fn deserialize<D: de::Deserializer<'de>>(d: D) -> std::result::Result<Scalar, D::Error> {
            struct V;
            impl<'de> Visitor<'de> for V {
                type Value = Scalar;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a value")
                }
                fn visit_str<E: de::Error>(self, v: &str) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(Some(Value::String(v.to_owned()))))
                }
                fn visit_bool<E: de::Error>(self, v: bool) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(Some(Value::Bool(v))))
                }
                fn visit_f64<E: de::Error>(self, _: f64) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(None))
                }
                fn visit_u64<E: de::Error>(self, _: u64) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(None))
                }
                fn visit_i64<E: de::Error>(self, _: i64) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(None))
                }
                fn visit_unit<E: de::Error>(self) -> std::result::Result<Scalar, E> {
                    Ok(Scalar(None))
                }
                fn visit_seq<A: de::SeqAccess<'de>>(
                    self,
                    mut s: A,
                ) -> std::result::Result<Scalar, A::Error> {
                    while s.next_element::<de::IgnoredAny>()?.is_some() {}
                    Ok(Scalar(None))
                }
                fn visit_map<A: MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> std::result::Result<Scalar, A::Error> {
                    while m.next_entry::<de::IgnoredAny, de::IgnoredAny>()?.is_some() {}
                    Ok(Scalar(None))
                }
            }
            d.deserialize_any(V)
        }
    }
    serde_json::from_slice::<Top>(body).map(|t| t.0).unwrap_or_default()
}

/// The numbers per item of `width` given the request's options; `None` when the option it
/// depends on is absent or not a representation (the operation then says so itself).
fn resolve(width: Width, options: &Options) -> Option<usize> {
    match width {
        Width::Fixed(n) | Width::Single(n) => Some(n),
        Width::Of(option) => {
            let (_, v) = options.iter().find(|(k, _)| k == option)?;
            serde_json::from_value::<RepresentationName>(v.clone()).ok().map(|r| r.width())
        }
    }
}

/// Checks an array's shape against its item width: `(N, w)`, `(N, 3, 3)` for 9 numbers (a
/// matrix), `(N,)` for 1, or one item alone (`(w,)`, `(3, 3)`).
fn check_shape(a: &Array, width: usize, field: &str) -> Result<()> {
    let fits = match a.shape.as_slice() {
        [n] => *n == width || width == 1 || *n == 0,
        [3, 3] if width == 9 => true,
        [_, w] => *w == width,
        [_, 3, 3] => width == 9,
        _ => false,
    };
    if fits {
        return Ok(());
    }
    let expected = match width {
        1 => "(N,)".to_owned(),
        9 => "(N, 3, 3) or (N, 9)".to_owned(),
        w => format!("(N, {w})"),
    };
    Err(Error::new(
        ErrorCode::ShapeMismatch,
        format!("`{field}` has shape {:?}; {expected} was expected", a.shape),
    )
    .at(field))
}

/// A binary request: `op`'s request type from the options and the body's arrays, each array's
/// shape checked against its field's item width first.
pub(crate) fn request<R: DeserializeOwned>(
    op: &OpInfo,
    kind: Kind,
    options: &Options,
    body: &[u8],
) -> Result<R> {
    let given: Vec<(String, Array)> = match kind {
        Kind::Npz => npy::read_npz(body)?,
        Kind::Npy | Kind::Raw => {
            let required = required_fields(op);
            let [field] = required.as_slice() else {
                return Err(Error::new(
                    ErrorCode::MalformedRequest,
                    format!(
                        "{} takes {} arrays ({}): send them as one application/x-npz (np.savez)",
                        op.name,
                        required.len(),
                        required.join(", ")
                    ),
                ));
            };
            let array = if kind == Kind::Npy {
                npy::read_npy(body, field)?
            } else {
                let data = npy::read_raw(body, field)?;
                Array { shape: vec![data.len()], data }
            };
            vec![((*field).to_owned(), array)]
        }
        Kind::Json => return Err(Error::internal("a JSON body read as binary")),
    };
    request_of(op, kind, options, given)
}

/// The one array a lone `.npy` or raw body of `op` is for, when `op` takes such a body.
#[must_use]
pub(crate) fn lone_array(op: &OpInfo) -> Option<&'static str> {
    match required_fields(op).as_slice() {
        [field] => Some(field),
        _ => None,
    }
}

/// As [`request`], for arrays already decoded (a `.npy` or raw body read by an [`npy::Sink`]
/// as it arrived).
pub(crate) fn request_of<R: DeserializeOwned>(
    op: &OpInfo,
    kind: Kind,
    options: &Options,
    mut given: Vec<(String, Array)>,
) -> Result<R> {
    let fields = request_fields(op);
    for (name, _) in &given {
        if !fields.contains(&name.as_str()) {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("unknown array `{name}`: {} takes {}", op.name, fields.join(", ")),
            )
            .at(name.clone()));
        }
    }
    for a in arrays(op) {
        let Some(width) = a.request.and_then(|w| resolve(w, options)) else { continue };
        if let Some((_, array)) = given.iter().find(|(n, _)| n == a.field) {
            // Raw numbers have no shape of their own: only their count is checked, by the
            // operation, as for JSON.
            if kind != Kind::Raw {
                check_shape(array, width, a.field)?;
            }
        }
    }
    let mut entries: Vec<(String, Entry)> =
        options.iter().map(|(k, v)| (k.clone(), Entry::Json(v.clone()))).collect();
    entries.extend(given.drain(..).map(|(k, a)| (k, Entry::Floats(a.data))));
    let de = Fields { entries: entries.into_iter(), value: None };
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let mut err = Error::new(ErrorCode::MalformedRequest, e.inner().to_string());
        if path != "." && !path.is_empty() {
            err.field = Some(path);
        }
        err
    })
}

/// An array of a binary request, as a sequence; also as `Some` of one, for an optional array
/// field (`mean_batch`'s `weights`), which a plain sequence deserializer cannot be.
struct Floats(Vec<f64>);

impl<'de> de::Deserializer<'de> for Floats {
    type Error = serde_json::Error;
    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> std::result::Result<V::Value, Self::Error> {
        // A `NumList` field takes the vector whole (src/ops/wire.rs); others number by number.
        match crate::ops::wire::hand_over_whole(self.0) {
            Ok(()) => v.visit_unit(),
            Err(numbers) => {
                de::value::SeqDeserializer::<_, serde_json::Error>::new(numbers.into_iter())
                    .deserialize_any(v)
            }
        }
    }
    fn deserialize_option<V: Visitor<'de>>(
        self,
        v: V,
    ) -> std::result::Result<V::Value, Self::Error> {
        v.visit_some(self)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        identifier ignored_any
    }
}

/// One field of a binary request: an option, or an array.
enum Entry {
    Json(Value),
    Floats(Vec<f64>),
}

/// The request as a serde map: the options, then the arrays, fed to the request type's own
/// `Deserialize` (so `deny_unknown_fields`, defaults and the number rule all apply).
struct Fields<I> {
    entries: I,
    value: Option<Entry>,
}

impl<'de, I: Iterator<Item = (String, Entry)>> de::Deserializer<'de> for Fields<I> {
    type Error = serde_json::Error;
    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> std::result::Result<V::Value, Self::Error> {
        v.visit_map(self)
    }
    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map struct enum
        identifier ignored_any
    }
}

impl<'de, I: Iterator<Item = (String, Entry)>> MapAccess<'de> for Fields<I> {
    type Error = serde_json::Error;
    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> std::result::Result<Option<K::Value>, Self::Error> {
        let Some((key, value)) = self.entries.next() else { return Ok(None) };
        self.value = Some(value);
        seed.deserialize(key.into_deserializer()).map(Some)
    }
    fn next_value_seed<V: de::DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> std::result::Result<V::Value, Self::Error> {
        match self.value.take() {
            Some(Entry::Json(v)) => seed.deserialize(v),
            Some(Entry::Floats(f)) => seed.deserialize(Floats(f)),
            None => Err(de::Error::custom("a value without its key")),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Answers.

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
    use crate::ops::{ConvertRequest, ConvertResponse, Operation, RotateVectorsRequest, op};

    #[test]
    fn accept_picks_the_first_of_ours_else_the_request_kind() {
        assert_eq!(Kind::answer(None, Kind::Npy), Kind::Npy);
        assert_eq!(Kind::answer(Some("*/*"), Kind::Json), Kind::Json);
        assert_eq!(Kind::answer(Some("text/html, application/x-npy;q=0.9"), Kind::Json), Kind::Npy);
        assert_eq!(Kind::answer(Some("application/json"), Kind::Raw), Kind::Json);
    }

    #[test]
    fn a_binary_request_is_the_json_request_with_the_same_options() {
        let opts = query_options(Some(
            "from=matrix&to=quaternion&layout=xyzw&tolerance=1e-3&degrees=true",
        ))
        .unwrap();
        let m = npy::write_npy(&[1, 3, 3], &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
        let req: ConvertRequest = request(&op::Convert::INFO, Kind::Npy, &opts, &m).unwrap();
        assert_eq!(req.data.len(), 9);
        assert_eq!(req.tolerance, Some(1e-3));
        assert!(req.degrees);
        let e = request::<ConvertRequest>(
            &op::Convert::INFO,
            Kind::Npy,
            &query_options(Some("from=quaternion&to=matrix")).unwrap(),
            &m,
        )
        .unwrap_err();
        assert_eq!(e.code, ErrorCode::ShapeMismatch);
        assert_eq!(e.field.as_deref(), Some("data"));
        let e = request::<ConvertRequest>(
            &op::Convert::INFO,
            Kind::Npy,
            &query_options(Some("from=matrix&to=quaternion&colour=red")).unwrap(),
            &m,
        )
        .unwrap_err();
        assert_eq!(e.code, ErrorCode::MalformedRequest);
    }

    #[test]
    fn two_arrays_come_as_npz_by_name() {
        let q = npy::write_npy(&[4], &[1.0, 0.0, 0.0, 0.0]);
        let v = npy::write_npy(&[2, 3], &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let z = npy::write_npz(&[("quaternions".into(), q.clone()), ("vectors".into(), v)]);
        let req: RotateVectorsRequest =
            request(&op::RotateVectors::INFO, Kind::Npz, &vec![], &z).unwrap();
        assert_eq!(req.quaternions, vec![1.0, 0.0, 0.0, 0.0]);
        assert_eq!(req.vectors.len(), 6);
        let e = request::<RotateVectorsRequest>(&op::RotateVectors::INFO, Kind::Npy, &vec![], &q)
            .unwrap_err();
        assert!(e.message.contains("application/x-npz"), "{}", e.message);
        let z = npy::write_npz(&[("quaternions".into(), q)]);
        let e = request::<RotateVectorsRequest>(&op::RotateVectors::INFO, Kind::Npz, &vec![], &z)
            .unwrap_err();
        assert_eq!(e.code, ErrorCode::MalformedRequest);
    }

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
