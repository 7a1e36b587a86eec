//! The batch family of the contract: `convert`, `rotate_vectors`, `compose`. Flat arrays of
//! numbers in, flat arrays out; the work is done by [`crate::batch`], whose every item is the
//! answer of the single operation.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::wire::{AllFinite, num_list, num_opt};
use super::{JSON_NUMBER_BYTES, Limits, finished, matrix_options};
use crate::batch::{self, ConvertOptions, Representation};
use crate::error::{Error, ErrorCode, Result};
use crate::euler::EulerSequence;
use crate::quaternion::Layout;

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
    #[schema(value_type = Vec<super::wire::Number>)]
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
    #[schema(value_type = super::wire::EulerSequence)]
    pub seq: Option<String>,
    /// The Euler sequence of the output, default `seq`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = super::wire::EulerSequence)]
    pub to_seq: Option<String>,
    /// Angles (Euler, axis-angle, rotation vector) in degrees, in and out.
    #[serde(default)]
    pub degrees: bool,
    /// Matrices: use the nearest rotation (SVD polar factor) of each.
    #[serde(default)]
    pub orthonormalize: bool,
    /// Matrices: the largest accepted max|RᵀR − I|, default 1e-6.
    #[serde(default, deserialize_with = "num_opt", skip_serializing_if = "Option::is_none")]
    #[schema(value_type = super::wire::Number)]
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

impl AllFinite for ConvertResponse {
    fn all_finite(&self) -> bool {
        self.data.iter().all(|x| x.is_finite())
    }
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct RotateVectorsRequest {
    /// Flat quaternions (4 numbers each, in `layout` order), used as rotations.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::wire::Number>)]
    pub quaternions: Vec<f64>,
    /// Flat vectors, 3 numbers each.
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::wire::Number>)]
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

impl AllFinite for RotateVectorsResponse {
    fn all_finite(&self) -> bool {
        self.vectors.iter().all(|x| x.is_finite())
    }
}

#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ComposeRequest {
    /// Flat quaternions (4 numbers each, in `layout` order).
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::wire::Number>)]
    pub a: Vec<f64>,
    #[serde(deserialize_with = "num_list")]
    #[schema(value_type = Vec<super::wire::Number>)]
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

impl AllFinite for ComposeResponse {
    fn all_finite(&self) -> bool {
        self.quaternions.iter().all(|x| x.is_finite())
    }
}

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

fn items(len: usize, width: usize, limits: &Limits, field: &str) -> Result<()> {
    limits.check(len / width, field)
}

pub fn convert(req: ConvertRequest, limits: &Limits) -> Result<ConvertResponse> {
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
    items(req.data.len(), from.width(), limits, "data")?;
    // Up to one gimbal-lock index per item besides the numbers, when the answer is Euler.
    let index_bytes = if matches!(to, Representation::Euler(_)) { 12 } else { 0 };
    let n = req.data.len() / from.width();
    limits.check_response(n, to.width() * JSON_NUMBER_BYTES + index_bytes, "data")?;
    let opts = ConvertOptions {
        degrees: req.degrees,
        matrix: matrix_options(req.orthonormalize, req.tolerance)?,
    };
    let out = batch::convert(from, to, &req.data, &opts)?;
    finished(ConvertResponse { data: out.data, gimbal_lock: out.gimbal_lock })
}

pub fn rotate_vectors(req: RotateVectorsRequest, limits: &Limits) -> Result<RotateVectorsResponse> {
    items(req.quaternions.len(), 4, limits, "quaternions")?;
    items(req.vectors.len(), 3, limits, "vectors")?;
    let n = (req.quaternions.len() / 4).max(req.vectors.len() / 3);
    limits.check_response(n, 3 * JSON_NUMBER_BYTES, "vectors")?;
    let vectors = batch::rotate_vectors(&req.quaternions, req.layout.into(), &req.vectors)?;
    finished(RotateVectorsResponse { vectors })
}

pub fn compose(req: ComposeRequest, limits: &Limits) -> Result<ComposeResponse> {
    items(req.a.len(), 4, limits, "a")?;
    items(req.b.len(), 4, limits, "b")?;
    let n = (req.a.len() / 4).max(req.b.len() / 4);
    limits.check_response(n, 4 * JSON_NUMBER_BYTES, "a")?;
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

/// How many numbers one item of a batch array holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Width {
    Fixed(usize),
    /// The width of the representation named by this option of the request (`from`, `to`).
    Of(&'static str),
    /// One item of this many numbers for the whole batch, shaped `(n,)` in an answer: a
    /// reduction's (`mean_batch`'s quaternion).
    Single(usize),
}

/// One array field of a batch operation, for the binary bodies (`.npy`, `.npz`, raw f64; see
/// `src/http/binary.rs`): its width as a request field and as an answer field, where it is one.
#[derive(Debug, Clone, Copy)]
pub struct BatchArray {
    pub op: &'static str,
    pub field: &'static str,
    pub request: Option<Width>,
    pub answer: Option<Width>,
    /// A request array the client may leave out (`mean_batch`'s `weights`): an operation
    /// whose other request arrays are one also takes a lone `.npy` or raw body.
    pub optional: bool,
}

const fn array(
    op: &'static str,
    field: &'static str,
    request: Option<Width>,
    answer: Option<Width>,
) -> BatchArray {
    BatchArray { op, field, request, answer, optional: false }
}

const fn optional(op: &'static str, field: &'static str, request: Width) -> BatchArray {
    BatchArray { op, field, request: Some(request), answer: None, optional: true }
}

const Q: Option<Width> = Some(Width::Fixed(4));
const ONE: Option<Width> = Some(Width::Fixed(1));

/// The arrays of the batch operations. An operation takes binary bodies when it has a line
/// here per array field: its request arrays are checked against these widths (and shaped by
/// them in answers), so a batch operation added to the table needs one line per array
/// (`tests/binary.rs` fails for a batch operation of the table that has none).
pub const ARRAYS: &[BatchArray] = &[
    array("convert", "data", Some(Width::Of("from")), Some(Width::Of("to"))),
    array("convert", "gimbal_lock", None, ONE),
    array("rotate_vectors", "quaternions", Q, None),
    array("rotate_vectors", "vectors", Some(Width::Fixed(3)), Some(Width::Fixed(3))),
    array("compose", "a", Q, None),
    array("compose", "b", Q, None),
    array("compose", "quaternions", None, Q),
    array("inverse_batch", "quaternions", Q, Q),
    array("relative_batch", "a", Q, None),
    array("relative_batch", "b", Q, None),
    array("relative_batch", "quaternions", None, Q),
    array("angular_distance_batch", "a", Q, None),
    array("angular_distance_batch", "b", Q, None),
    array("angular_distance_batch", "angles", None, ONE),
    array("magnitude_batch", "quaternions", Q, None),
    array("magnitude_batch", "angles", None, ONE),
    array("power_batch", "quaternions", Q, Q),
    array("power_batch", "t", ONE, None),
    array("slerp_batch", "q0", Q, None),
    array("slerp_batch", "q1", Q, None),
    array("slerp_batch", "t", ONE, None),
    array("slerp_batch", "quaternions", None, Q),
    array("approx_equal_batch", "a", Q, None),
    array("approx_equal_batch", "b", Q, None),
    array("approx_equal_batch", "equal", None, ONE),
    array("approx_equal_batch", "angles", None, ONE),
    array("mean_batch", "quaternions", Q, None),
    optional("mean_batch", "weights", Width::Fixed(1)),
    // The mean itself: the JSON answer's `{w, x, y, z}` object, as 4 numbers in that order.
    array("mean_batch", "quaternion", None, Some(Width::Single(4))),
    array("mean_batch", "warnings", None, ONE),
    // No array in: a JSON request, its answer as .npy / .npz / raw on `Accept`.
    array("identity", "quaternions", None, Q),
];
