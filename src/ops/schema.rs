//! The OpenAPI-only schema types and schema helpers of the operations' request and response
//! types. Requests accept a number or one of the three proto3 strings wherever a number goes
//! (see [`super::wire`]); responses never carry a non-finite value, so their numbers are plain
//! `number`s. Keeping the two apart gives client generators a plain `float` / `number` for every
//! result. They live beside the types whose `ToSchema` derives name them, as a leaf of `ops`:
//! the HTTP door's document (`http::openapi`) only collects them.

use serde_json::Value;
use utoipa::ToSchema;
use utoipa::openapi::schema::{
    ArrayBuilder, ObjectBuilder, OneOfBuilder, Schema, SchemaFormat, Type,
};
use utoipa::openapi::{KnownFormat, RefOr};

/// The schema of a [`whole_u64`](super::wire::whole_u64) field: an integer of the unsigned 64-bit range (`format:
/// uint64`; utoipa would say int64), from `minimum` up.
pub(crate) fn uint64_schema(minimum: u8, description: &str) -> utoipa::openapi::schema::Object {
    utoipa::openapi::schema::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::Integer)
        .format(Some(utoipa::openapi::schema::SchemaFormat::Custom("uint64".to_owned())))
        .minimum(Some(f64::from(minimum)))
        // Written as the integer itself: as a double it would be 2⁶⁴, one past the end.
        .maximum(Some(utoipa::Number::UInt(usize::try_from(u64::MAX).unwrap_or(usize::MAX))))
        .description(Some(description))
        .build()
}

/// The schema of a tolerance: a finite number (not the non-finite strings `Num` reads, which
/// the operations refuse), at least 0, or above 0 when `positive`.
pub(crate) fn tolerance_schema(
    positive: bool,
    description: &str,
) -> utoipa::openapi::schema::Object {
    let b = utoipa::openapi::schema::ObjectBuilder::new()
        .schema_type(utoipa::openapi::schema::Type::Number)
        .format(Some(utoipa::openapi::schema::SchemaFormat::KnownFormat(
            utoipa::openapi::schema::KnownFormat::Double,
        )))
        .description(Some(description));
    if positive { b.exclusive_minimum(Some(0.0)) } else { b.minimum(Some(0.0)) }.build()
}

fn double() -> ObjectBuilder {
    ObjectBuilder::new()
        .schema_type(Type::Number)
        .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
}

fn fixed<I: Into<RefOr<Schema>>>(item: I, n: usize) -> ArrayBuilder {
    let item: RefOr<Schema> = item.into();
    ArrayBuilder::new().items(item).min_items(Some(n)).max_items(Some(n))
}

fn reference<T: ToSchema>() -> RefOr<Schema> {
    utoipa::openapi::Ref::from_schema_name(T::name()).into()
}

macro_rules! schema_type {
    ($(#[$doc:meta])* $name:ident => $body:expr) => {
        $(#[$doc])*
        pub(crate) struct $name;

        impl utoipa::PartialSchema for $name {
            fn schema() -> RefOr<Schema> {
                $body.into()
            }
        }

        impl ToSchema for $name {
            fn name() -> std::borrow::Cow<'static, str> {
                stringify!($name).into()
            }
        }
    };
}

schema_type!(
    /// The three strings that stand for non-finite doubles (proto3 JSON mapping).
    NonFinite => ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(["NaN", "Infinity", "-Infinity"]))
        .description(Some(
            "A non-finite double, written as in the proto3 JSON mapping. Accepted so that such \
             input is reported as `non_finite_input` rather than as unparseable JSON; no \
             operation accepts it as a value.",
        ))
);

schema_type!(
    /// A number in a request: a JSON number, or one of the [`NonFinite`] strings.
    Number => OneOfBuilder::new()
        .item(double())
        .item(reference::<NonFinite>())
        .description(Some("A JSON number (or one of the NonFinite strings, which are refused)."))
);

schema_type!(
    /// A 3-vector `[x, y, z]` in a request.
    Vector3 => fixed(reference::<Number>(), 3).description(Some("[x, y, z]"))
);

schema_type!(
    /// A row-major 3×3 matrix in a request.
    Matrix3 => fixed(fixed(reference::<Number>(), 3), 3)
        .description(Some("row-major [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]"))
);

schema_type!(
    /// A 3-vector `[x, y, z]` in a response: always finite.
    Vector3Result => fixed(double(), 3).description(Some("[x, y, z]"))
);

schema_type!(
    /// A row-major 3×3 matrix in a response: always finite.
    Matrix3Result => fixed(fixed(double(), 3), 3)
        .description(Some("row-major [[r00, r01, r02], [r10, r11, r12], [r20, r21, r22]]"))
);

schema_type!(
    /// A quaternion in a response: always finite.
    QuaternionResult => ObjectBuilder::new()
        .property("w", double())
        .property("x", double())
        .property("y", double())
        .property("z", double())
        .required("w")
        .required("x")
        .required("y")
        .required("z")
        .description(Some("A quaternion w + x i + y j + z k (Hamilton)."))
);

/// The 24 Euler sequences: UPPERCASE intrinsic, lowercase extrinsic.
pub(crate) const EULER_SEQUENCES: [&str; 24] = [
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ", "xyz",
    "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",
];

/// `INTRINSIC_XYZ` for "XYZ", `EXTRINSIC_XYZ` for "xyz".
fn euler_member_name(seq: &str) -> String {
    let kind = if seq.starts_with(char::is_uppercase) { "INTRINSIC" } else { "EXTRINSIC" };
    format!("{kind}_{}", seq.to_ascii_uppercase())
}

schema_type!(
    /// An Euler sequence in scipy's syntax.
    EulerSequence => ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(EULER_SEQUENCES))
        // Names for generated enums: "XYZ" and "xyz" differ only in case, which most
        // languages' enum member names cannot show.
        .extensions(Some(
            utoipa::openapi::extensions::ExtensionsBuilder::new()
                .add("x-enum-varnames", EULER_SEQUENCES.map(euler_member_name).to_vec())
                .build(),
        ))
        .description(Some(
            "scipy's syntax: UPPERCASE intrinsic (rotating axes), lowercase extrinsic (fixed \
             axes); 6 Tait–Bryan and 6 proper Euler orders each.",
        ))
);

/// Every schema-only type above, for the document's components.
pub(crate) fn schemas() -> Vec<(String, RefOr<Schema>)> {
    fn entry<T: ToSchema>() -> (String, RefOr<Schema>) {
        (T::name().into_owned(), T::schema())
    }
    vec![
        entry::<NonFinite>(),
        entry::<Number>(),
        entry::<Vector3>(),
        entry::<Matrix3>(),
        entry::<Vector3Result>(),
        entry::<Matrix3Result>(),
        entry::<QuaternionResult>(),
        entry::<EulerSequence>(),
    ]
}

/// One field of a request or response type, as its schema documents it.
pub(crate) struct FieldKind {
    pub(crate) name: String,
    pub(crate) required: bool,
    /// In the registry's own words (see [`kind`]).
    pub(crate) kind: String,
}

/// An object schema's fields in declaration order: each name, whether it is required, and its
/// kind. `versor ops --json` (src/registry.rs) prints them, and the errors of a request that
/// misses them (src/ops/json.rs) show them, so both say what the JSON door takes.
pub(crate) fn fields(schema: &RefOr<Schema>) -> Vec<FieldKind> {
    let RefOr::T(Schema::Object(o)) = schema else { return Vec::new() };
    o.properties
        .iter()
        .map(|(name, p)| {
            let p = serde_json::to_value(p).unwrap_or(Value::Null);
            FieldKind { name: name.clone(), required: o.required.contains(name), kind: kind(&p) }
        })
        .collect()
}

/// A field's kind, in the registry's own words: `quaternion`, `vector3`, `matrix3`, `number`,
/// `bool`, `string`, `euler_sequence`, `layout`, `representation`, `frame`, `u64`, `integer`, or
/// `list<…>` of one of them. Read off the schema the JSON door documents, so a kind cannot drift
/// from what the door takes.
fn kind(p: &Value) -> String {
    if let Some(r) = p["$ref"].as_str() {
        let name = r.rsplit('/').next().unwrap_or(r);
        return match name {
            "Quaternion" | "QuaternionResult" => "quaternion",
            "Vector3" | "Vector3Result" => "vector3",
            "Matrix3" | "Matrix3Result" => "matrix3",
            "Number" => "number",
            "EulerSequence" => "euler_sequence",
            "WireLayout" => "layout",
            "RepresentationName" => "representation",
            "WireFrame" => "frame",
            other => return format!("schema:{other}"),
        }
        .to_owned();
    }
    if let Some(items) = p["oneOf"].as_array() {
        // An optional field of a response (`sensitivity`): the kind of the one that is not null.
        let some = items.iter().find(|i| i["type"] != "null");
        return some.map_or_else(|| "null".to_owned(), kind);
    }
    match (p["type"].as_str(), p["format"].as_str()) {
        (Some("array"), _) => format!("list<{}>", kind(&p["items"])),
        (Some("boolean"), _) => "bool".to_owned(),
        (Some("number"), _) => "number".to_owned(),
        (Some("integer"), Some("uint64")) => "u64".to_owned(),
        (Some("integer"), _) => "integer".to_owned(),
        (Some("string"), _) => "string".to_owned(),
        _ => format!("unknown:{p}"),
    }
}
