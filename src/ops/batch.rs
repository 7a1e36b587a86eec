//! The batch family of the contract: `convert`, `rotate_vectors`, `compose`. Flat arrays of
//! numbers in, flat arrays out; the work is done by [`crate::batch`], whose every item is the
//! answer of the single operation.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::check::{Call, ItemBytes, finished, matrix_options};
use super::shapes::{requests, response};
use super::wire::{num_list, num_opt};
use super::{BatchArray, Width};
use crate::batch::{self, ConvertOptions, Representation};
use crate::error::{Error, ErrorCode, Result};
use crate::euler::EulerSequence;
use crate::quaternion::Layout;

requests!(ConvertRequest, RotateVectorsRequest, ComposeRequest);

/// The order of the four numbers of each quaternion in a flat array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum WireLayout {
    /// `[w, x, y, z]` (the default).
    #[default]
    Wxyz,
    /// `[x, y, z, w]`: scipy, ROS, Eigen's storage.
    Xyzw,
}

impl From<WireLayout> for Layout {
    fn from(l: WireLayout) -> Layout {
        match l {
            WireLayout::Wxyz => Layout::Wxyz,
            WireLayout::Xyzw => Layout::Xyzw,
        }
    }
}

/// A rotation representation; its numbers per item are given beside each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RepresentationName {
    /// 4: in `layout` order (default w, x, y, z).
    Quaternion,
    /// 9: row-major.
    Matrix,
    /// 4: axis x, y, z, then the angle.
    AxisAngle,
    /// 3: axis · angle.
    RotationVector,
    /// 3: angles in the order of `seq` (`to_seq` for the output).
    Euler,
    /// 3: modified Rodrigues parameters.
    Mrp,
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ConvertRequest {
    pub from: RepresentationName,
    pub to: RepresentationName,
    /// The items, flat: `width(from)` numbers each.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::schema::Number>)]
    pub data: Vec<f64>,
    /// Quaternion order of the input (and of the output unless `to_layout`), default "wxyz".
    #[serde(default)]
    pub layout: WireLayout,
    /// Quaternion order of the output, default `layout`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = WireLayout)]
    pub to_layout: Option<WireLayout>,
    /// The Euler sequence of the input (and of the output unless `to_seq`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = super::schema::EulerSequence)]
    pub seq: Option<String>,
    /// The Euler sequence of the output, default `seq`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = super::schema::EulerSequence)]
    pub to_seq: Option<String>,
    /// Angles (Euler, axis-angle, rotation vector) in degrees, in and out.
    #[serde(default)]
    pub degrees: bool,
    /// Matrices: use the nearest rotation (SVD polar factor) of each.
    #[serde(default)]
    pub orthonormalize: bool,
    /// Matrices: the largest accepted max|RᵀR − I|, default 1e-6.
    #[serde(default, deserialize_with = "num_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = super::schema::Number)]
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct ConvertResponse {
    /// The items, flat: `width(to)` numbers each.
    #[serde(serialize_with = "super::wire::floats")]
    pub data: Vec<f64>,
    /// Indices of the items whose Euler angles are in gimbal lock; absent when none is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gimbal_lock: Vec<usize>,
}

response!(ConvertResponse { data });

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RotateVectorsRequest {
    /// Flat quaternions (4 numbers each, in `layout` order), used as rotations.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::schema::Number>)]
    pub quaternions: Vec<f64>,
    /// Flat vectors, 3 numbers each.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::schema::Number>)]
    pub vectors: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct RotateVectorsResponse {
    /// R(qᵢ) vᵢ, flat.
    #[serde(serialize_with = "super::wire::floats")]
    pub vectors: Vec<f64>,
}

response!(RotateVectorsResponse { vectors });

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ComposeRequest {
    /// Flat quaternions (4 numbers each, in `layout` order).
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::schema::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::schema::Number>)]
    pub b: Vec<f64>,
    #[serde(default)]
    pub layout: WireLayout,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
pub struct ComposeResponse {
    /// aᵢ·bᵢ (Hamilton, not normalised), flat, in `layout` order.
    #[serde(serialize_with = "super::wire::floats")]
    pub quaternions: Vec<f64>,
}

response!(ComposeResponse { quaternions });

fn sequence(s: Option<&str>, field: &str, side: &str) -> Result<EulerSequence> {
    let s = s.ok_or_else(|| {
        Error::new(
            ErrorCode::MalformedRequest,
            format!("`seq` is required when {side} is \"euler\""),
        )
        .at(field)
    })?;
    s.parse::<EulerSequence>().map_err(|e: Error| {
        let mut e = e;
        e.field = Some(field.to_owned());
        e
    })
}

fn representation(
    name: RepresentationName,
    layout: WireLayout,
    seq: Option<&str>,
    seq_field: &str,
    side: &str,
) -> Result<Representation> {
    Ok(match name {
        RepresentationName::Quaternion => Representation::Quaternion(layout.into()),
        RepresentationName::Matrix => Representation::Matrix,
        RepresentationName::AxisAngle => Representation::AxisAngle,
        RepresentationName::RotationVector => Representation::RotationVector,
        RepresentationName::Euler => Representation::Euler(sequence(seq, seq_field, side)?),
        RepresentationName::Mrp => Representation::Mrp,
    })
}

fn items(len: usize, width: usize, call: &mut Call<'_>, field: &str) -> Result<()> {
    call.check(len / width, field)
}

pub fn convert(req: ConvertRequest, call: &mut Call<'_>) -> Result<ConvertResponse> {
    // A sequence is checked even when no side is Euler: a bad one is a mistake of the
    // client's either way, and docs/api.md promises `invalid_euler_sequence` for it.
    for (given, field) in [(&req.seq, "seq"), (&req.to_seq, "to_seq")] {
        if let Some(s) = given {
            sequence(Some(s), field, "")?;
        }
    }
    let from = representation(req.from, req.layout, req.seq.as_deref(), "seq", "`from`")?;
    let to_seq = req.to_seq.as_deref().or(req.seq.as_deref());
    let to_seq_field = if req.to_seq.is_some() { "to_seq" } else { "seq" };
    let to_layout = req.to_layout.unwrap_or(req.layout);
    let to = representation(req.to, to_layout, to_seq, to_seq_field, "`to`")?;
    items(req.data.len(), from.width(), call, "data")?;
    // Up to one gimbal-lock index per item besides the numbers, when the answer is Euler.
    let mut per_item = ItemBytes::numbers(to.width());
    if matches!(to, Representation::Euler(_)) {
        per_item = per_item.and(ItemBytes::INDEX);
    }
    let n = req.data.len() / from.width();
    call.check_response(n, per_item, "data")?;
    let opts = ConvertOptions {
        degrees: req.degrees,
        matrix: matrix_options(req.orthonormalize, req.tolerance)?,
    };
    let out = batch::convert(from, to, &req.data, &opts)?;
    finished(ConvertResponse { data: out.data, gimbal_lock: out.gimbal_lock })
}

pub fn rotate_vectors(
    req: RotateVectorsRequest,
    call: &mut Call<'_>,
) -> Result<RotateVectorsResponse> {
    items(req.quaternions.len(), 4, call, "quaternions")?;
    items(req.vectors.len(), 3, call, "vectors")?;
    let n = (req.quaternions.len() / 4).max(req.vectors.len() / 3);
    call.check_response(n, ItemBytes::numbers(3), "vectors")?;
    let vectors = batch::rotate_vectors(&req.quaternions, req.layout.into(), &req.vectors)?;
    finished(RotateVectorsResponse { vectors })
}

pub fn compose(req: ComposeRequest, call: &mut Call<'_>) -> Result<ComposeResponse> {
    items(req.a.len(), 4, call, "a")?;
    items(req.b.len(), 4, call, "b")?;
    let n = (req.a.len() / 4).max(req.b.len() / 4);
    call.check_response(n, ItemBytes::numbers(4), "a")?;
    let quaternions = batch::compose(&req.a, &req.b, req.layout.into())?;
    finished(ComposeResponse { quaternions })
}

impl RepresentationName {
    /// Numbers per item, as [`Representation::width`] (the Euler sequence does not change it).
    #[must_use]
    pub const fn width(self) -> usize {
        match self {
            RepresentationName::Quaternion | RepresentationName::AxisAngle => 4,
            RepresentationName::Matrix => 9,
            RepresentationName::RotationVector
            | RepresentationName::Euler
            | RepresentationName::Mrp => 3,
        }
    }
}

const Q: Option<Width> = Some(Width::Fixed(4));

/// `convert`'s arrays: its items in, in `from`'s width, and out in `to`'s; the Euler answer's
/// gimbal-lock indices.
pub(crate) const CONVERT: &[BatchArray] = &[
    BatchArray::new("data", Some(Width::Of("from")), Some(Width::Of("to"))),
    BatchArray::new("gimbal_lock", None, Some(Width::Fixed(1))),
];

pub(crate) const ROTATE_VECTORS: &[BatchArray] = &[
    BatchArray::new("quaternions", Q, None),
    BatchArray::new("vectors", Some(Width::Fixed(3)), Some(Width::Fixed(3))),
];

pub(crate) const COMPOSE: &[BatchArray] = &[
    BatchArray::new("a", Q, None),
    BatchArray::new("b", Q, None),
    BatchArray::new("quaternions", None, Q),
];
