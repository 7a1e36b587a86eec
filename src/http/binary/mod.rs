//! Binary batch bodies on the HTTP door: the batch operations (those whose row declares arrays,
//! [`OpInfo::arrays`]) also take and give NumPy `.npy`, `.npz` and raw little-endian f64,
//! so that a numpy client sends `np.save` bytes instead of millions of decimal numbers.
//!
//! A binary request is turned into the operation's own JSON request type: the options from the
//! query string, the arrays from the body, through serde, so the operation validates it
//! exactly as a JSON request and a later batch operation needs nothing here. The answer is the
//! response type's arrays, taken out of it by a serde serializer
//! ([`arrays_of`](answer::arrays_of)).

use serde::de::{self, DeserializeOwned, IntoDeserializer, MapAccess, Visitor};
use serde_json::Value;

use super::npy::{self, Array};
use crate::error::{Error, ErrorCode, Result};
use crate::ops::{BatchArray, OpInfo, RepresentationName, Width};

mod answer;

pub(crate) use answer::answer;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ops::{ConvertRequest, Operation, RotateVectorsRequest, op};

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
}
