//! The validation helpers every operation uses, and the call context they run in: the service's
//! limits and the budget an answer is charged to. A leaf of `ops`: it knows the shapes, not
//! the operations. The field names here are the wire names, so errors point at the request.

use std::fmt;

use super::shapes::QuaternionResponse;
use super::wire::{AllFinite, WireQuaternion};
use crate::error::{Error, ErrorCode, Result};
use crate::euler::EulerSequence;
use crate::matrix::MatrixOptions;
use crate::quaternion::Quaternion;
use crate::rotation::{Rotation, Vec3};
use versor_core::compare::{DEFAULT_ATOL, check_atol};

/// Limits that protect the service. They live in the core so that both front doors enforce the
/// same ones with the same error (`batch_too_large`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// The most items one request may carry: list lengths, batch items, `random`'s `count`.
    pub max_items: usize,
    /// The largest answer one request may produce, in bytes of the encoding it will be sent
    /// in (JSON, or the packed doubles of `.npy`, raw f64 and protobuf), estimated from the
    /// request before anything is computed (`--max-response-bytes`, default 64 MiB). Larger is
    /// `batch_too_large`, so a 30-byte `random` cannot ask for a gigabyte.
    pub max_response_bytes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_items: 10_000_000, max_response_bytes: 64 * 1024 * 1024 }
    }
}

/// The most bytes one JSON number of an answer takes (`-2.2250738585072014e-308`) and its
/// comma: answer sizes are estimated from this worst case, never from the numbers' values.
const JSON_NUMBER_BYTES: usize = 25;

/// The most JSON bytes of one `{"w":…,"x":…,"y":…,"z":…}` in an answer.
const QUATERNION_JSON_BYTES: usize = 4 * JSON_NUMBER_BYTES + 20;

/// How a call's answer will be sent, which decides how many bytes each number takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Encoding {
    /// JSON text: up to [`JSON_NUMBER_BYTES`] per number.
    #[default]
    Json,
    /// Packed little-endian doubles: a binary HTTP body (`.npy`, `.npz`, raw f64) or a
    /// protobuf message, 8 bytes per number and a few bytes of framing.
    Packed,
}

/// The most bytes one item of an answer takes in each encoding: see
/// [`Call::check_response`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ItemBytes {
    /// As JSON.
    pub json: usize,
    /// As packed doubles or protobuf.
    pub packed: usize,
}

impl ItemBytes {
    /// `n` numbers of a flat array: in protobuf a packed `repeated double`, in `.npy` f64.
    #[must_use]
    pub const fn numbers(n: usize) -> Self {
        ItemBytes { json: n * JSON_NUMBER_BYTES, packed: n * 8 }
    }

    /// One quaternion object: in protobuf a `Quaternion` message in a repeated field (its tag
    /// and length, then four tagged doubles).
    pub const QUATERNION: Self = ItemBytes { json: QUATERNION_JSON_BYTES, packed: 2 + 4 * 9 };

    /// One 3-vector object in a list: `[x, y, z]` in JSON, a `Vector3` message in protobuf.
    pub const VECTOR: Self = ItemBytes { json: 3 * JSON_NUMBER_BYTES + 4, packed: 2 + 3 * 9 };

    /// An item index (convert's `gimbal_lock`): a JSON integer, a protobuf varint or an
    /// `.npy` int64.
    pub const INDEX: Self = ItemBytes { json: 12, packed: 10 };

    /// A boolean of a flat array (`approx_equal_batch`'s `equal`): `false,` in JSON, one byte
    /// packed (a protobuf packed bool, an `.npy` bool).
    pub const BOOL: Self = ItemBytes { json: 6, packed: 1 };

    /// Both together.
    #[must_use]
    pub const fn and(self, other: ItemBytes) -> Self {
        ItemBytes { json: self.json + other.json, packed: self.packed + other.packed }
    }

    /// `k` times this.
    #[must_use]
    pub const fn times(self, k: usize) -> Self {
        ItemBytes { json: self.json * k, packed: self.packed * k }
    }
}

/// The framing an answer has besides its items: JSON's braces and names, an `.npy` header
/// (128 bytes), an `.npz` archive's headers for a few arrays, a protobuf message's tags.
const ANSWER_FRAMING_BYTES: usize = 1024;

/// What a served call's answer is charged to: the memory budget of the server that admitted it
/// (`serving::compute::Ticket`). The operations know only this trait, not the server.
pub trait Budget {
    /// Adds `bytes` to what the call holds, or refuses (`batch_too_large`, `overloaded`).
    fn reserve(&mut self, bytes: usize) -> Result<()>;
}

/// One call of an operation: the limits it runs under, the budget its answer is charged to
/// when a server is serving it, and the most items it checked (for the metrics). Passed to
/// every operation's function, so what a call uses is a value the door sees, not a side channel.
pub struct Call<'a> {
    limits: &'a Limits,
    budget: Option<&'a mut dyn Budget>,
    encoding: Encoding,
    items: usize,
}

impl<'a> Call<'a> {
    /// A call outside any server (the corpus runner, unit tests): nothing to charge.
    #[must_use]
    pub fn new(limits: &'a Limits) -> Self {
        Call { limits, budget: None, encoding: Encoding::Json, items: 0 }
    }

    /// A call served under `budget`.
    #[must_use]
    pub fn charged(limits: &'a Limits, budget: &'a mut dyn Budget) -> Self {
        Call { limits, budget: Some(budget), encoding: Encoding::Json, items: 0 }
    }

    /// The same call, its answer to be sent in `encoding` (JSON unless the door says so).
    #[must_use]
    pub fn answered_as(mut self, encoding: Encoding) -> Self {
        self.encoding = encoding;
        self
    }

    /// The most items the operation checked against `Limits::max_items`: 0 for a one-item call.
    #[must_use]
    pub fn items(&self) -> usize {
        self.items
    }

    /// Refuses more than `max_items` items (`batch_too_large`, naming `field`).
    pub fn check(&mut self, n: usize, field: &str) -> Result<()> {
        if n > self.limits.max_items {
            return Err(Error::new(
                ErrorCode::BatchTooLarge,
                format!("{n} items exceed the limit of {} per request", self.limits.max_items),
            )
            .at(field));
        }
        self.items = self.items.max(n);
        Ok(())
    }

    /// Bounds the answer of `items` items of `per_item` bytes each, in the encoding the answer
    /// will be sent in (see [`Limits::max_response_bytes`]), and charges it to the call's
    /// [`Budget`]. Called by the operations whose answer grows with the request, after parsing
    /// and before computing.
    pub fn check_response(&mut self, items: usize, per_item: ItemBytes, field: &str) -> Result<()> {
        let item_bytes = match self.encoding {
            Encoding::Json => per_item.json,
            Encoding::Packed => per_item.packed,
        };
        let bytes = items.saturating_mul(item_bytes).saturating_add(ANSWER_FRAMING_BYTES);
        let max = self.limits.max_response_bytes;
        if bytes > max {
            let form = match self.encoding {
                Encoding::Json => "as JSON",
                Encoding::Packed => "as packed doubles",
            };
            return Err(Error::new(
                ErrorCode::BatchTooLarge,
                format!(
                    "the answer would take about {bytes} bytes {form}, over the limit of {max} \
                     per response"
                ),
            )
            .at(field));
        }
        match self.budget.as_deref_mut() {
            Some(budget) => budget.reserve(bytes).map_err(|e| e.at(field)),
            None => Ok(()),
        }
    }
}

// The field is `impl Display` so that names like `matrix[1][2]` are only formatted for an error:
// formatting them eagerly cost from_matrix a fifth of its whole request (12 `format!`s).
pub(crate) fn finite(x: f64, field: impl fmt::Display) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::new(ErrorCode::NonFiniteInput, format!("{x} is not a finite number"))
            .at(field.to_string()))
    }
}

pub(crate) fn finite3(v: Vec3, field: impl fmt::Display) -> Result<Vec3> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            finite(*x, format_args!("{field}[{i}]"))?;
        }
    }
    Ok(v)
}

/// A quaternion as four numbers (algebra): only finiteness is required.
pub(crate) fn algebraic(q: WireQuaternion, field: &str) -> Result<Quaternion> {
    let q = Quaternion::from(q);
    if !q.is_finite() {
        return Err(Error::new(
            ErrorCode::NonFiniteInput,
            "every component of the quaternion must be finite",
        )
        .at(field));
    }
    Ok(q)
}

/// A quaternion used as a rotation: normalised; zero or non-finite is `invalid_quaternion`.
pub(crate) fn rotation(q: WireQuaternion, field: &str) -> Result<Rotation> {
    Rotation::new(q.into()).map_err(|e| e.at(field))
}

pub(crate) fn seq(s: &str) -> Result<EulerSequence> {
    s.parse::<EulerSequence>().map_err(|e: Error| e.at("seq"))
}

pub(crate) fn angle_in(x: f64, degrees: bool, field: &str) -> Result<f64> {
    let x = finite(x, field)?;
    Ok(if degrees { x.to_radians() } else { x })
}

pub(crate) fn angle_out(x: f64, degrees: bool) -> f64 {
    if degrees { x.to_degrees() } else { x }
}

pub(crate) fn angles_out(v: Vec3, degrees: bool) -> Vec3 {
    v.map(|x| angle_out(x, degrees))
}

/// The last guard before a response leaves the core.
pub(crate) fn finished<T: AllFinite>(resp: T) -> Result<T> {
    if resp.all_finite() {
        Ok(resp)
    } else {
        Err(Error::new(ErrorCode::Overflow, "the result is not representable as a finite number"))
    }
}

pub(crate) fn quaternion_response(q: Quaternion) -> Result<QuaternionResponse> {
    finished(QuaternionResponse { quaternion: q.into() })
}

/// Names the field only for the error that concerns it (a zero divisor), not for an overflow
/// of the result, which belongs to no one field.
pub(crate) fn at_if(e: Error, code: ErrorCode, field: &str) -> Error {
    if e.code == code { e.at(field) } else { e }
}

/// An empty list of weights means none (equal weights) on both doors: proto3 cannot tell an
/// empty repeated field from a missing one, so the JSON door may not tell them apart either.
pub(crate) fn weights_of(weights: Option<Vec<f64>>, n: usize) -> Result<Option<Vec<f64>>> {
    let weights = weights.filter(|w| !w.is_empty());
    if let Some(w) = &weights {
        if w.len() != n {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                format!("{} weights for {n} items", w.len()),
            )
            .at("weights"));
        }
        for (i, x) in w.iter().enumerate() {
            finite(*x, format_args!("weights[{i}]"))?;
        }
    }
    Ok(weights)
}

/// The `tolerance` and `orthonormalize` options of every matrix input, checked once.
pub(crate) fn matrix_options(
    orthonormalize: bool,
    tolerance: Option<f64>,
) -> Result<MatrixOptions> {
    let mut opts = MatrixOptions { orthonormalize, ..MatrixOptions::default() };
    if let Some(tol) = tolerance {
        if !(tol.is_finite() && tol > 0.0) {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("tolerance must be a finite number > 0, not {tol}"),
            )
            .at("tolerance"));
        }
        opts.tolerance = tol;
    }
    Ok(opts)
}

/// `atol` in radians: the default, or the request's, checked, converted from degrees.
pub(crate) fn atol_of(atol: Option<f64>, degrees: bool) -> Result<f64> {
    match atol {
        None => Ok(DEFAULT_ATOL),
        Some(x) => {
            check_atol(x)?;
            angle_in(x, degrees, "atol")
        }
    }
}
