//! The structure-of-arrays kernels: one column (a contiguous slice) per component, run down
//! the columns a lane vector at a time.
//!
//! Each kernel is a [`Map`] from input lanes to output lanes and a mask, and its arithmetic
//! is the single operation's own lane-generic function (`normalize_lanes`, `shepperd_lanes`,
//! `unit_matrix_lanes`, `rotate_lanes`, `compose_lanes`), so a lane gives the scalar code's
//! bits by construction. [`run`] drives a kernel over whole vectors of `L` and the tail at
//! `f64` (the same function again). Where the scalar code would branch on something rare (a
//! non-finite or out-of-range number, a matrix that fails validation, a quaternion whose
//! scaling needs more than one power-of-two step), the lane is left out of the mask; [`run`]
//! marks it `slow`, and the caller recomputes that item with the scalar code of
//! [`super::item`], which also words the error.

use crate::lanes::Lane;
use crate::matrix::{shepperd_lanes, unit_matrix_lanes};
use crate::quaternion::compose_lanes;
use crate::rotation::{normalize_lanes, rotate_lanes, scale_lanes};

/// A kernel: `I` input components → `O` output components and the mask of the exact lanes.
pub(super) trait Map<const I: usize, const O: usize> {
    fn lanes<L: Lane>(&self, x: [L; I]) -> ([L; O], L::Mask);
}

/// `k` over the first `slow.len()` rows of the columns: whole vectors of `L`, then the rest
/// at `f64`; `slow[i]` is set where the kernel leaves row i to the scalar code.
#[inline(always)]
pub(super) fn run<L: Lane, K: Map<I, O>, const I: usize, const O: usize>(
    t: L::Token,
    k: &K,
    input: [&[f64]; I],
    mut output: [&mut [f64]; O],
    slow: &mut [bool],
) {
    let n = slow.len();
    let whole = n - n % L::LANES;
    rows::<L, K, I, O>(t, k, &input, &mut output, slow, 0..whole);
    rows::<f64, K, I, O>((), k, &input, &mut output, slow, whole..n);
}

#[inline(always)]
fn rows<L: Lane, K: Map<I, O>, const I: usize, const O: usize>(
    t: L::Token,
    k: &K,
    input: &[&[f64]; I],
    output: &mut [&mut [f64]; O],
    slow: &mut [bool],
    range: std::ops::Range<usize>,
) {
    let mut i = range.start;
    while i < range.end {
        let mut x = [L::load(t, &input[0][i..]); I];
        for c in 1..I {
            x[c] = L::load(t, &input[c][i..]);
        }
        let (y, ok) = k.lanes(x);
        for c in 0..O {
            y[c].store(&mut output[c][i..]);
        }
        let bits = L::mask_bits(ok);
        for l in 0..L::LANES {
            slow[i + l] |= bits >> l & 1 == 0;
        }
        i += L::LANES;
    }
}

/// `Rotation::new`: w, x, y, z → the unit quaternion.
pub(super) struct Normalize;

impl Map<4, 4> for Normalize {
    #[inline(always)]
    fn lanes<L: Lane>(&self, q: [L; 4]) -> ([L; 4], L::Mask) {
        normalize_lanes(q)
    }
}

/// Validated matrix → canonical quaternion (`Rotation::from_matrix` without orthonormalize):
/// r00, r01, …, r22 → w, x, y, z.
pub(super) struct MatrixToQuaternion {
    pub(super) tolerance: f64,
}

impl Map<9, 4> for MatrixToQuaternion {
    #[inline(always)]
    fn lanes<L: Lane>(&self, r: [L; 9]) -> ([L; 4], L::Mask) {
        shepperd_lanes(r, self.tolerance)
    }
}

/// Unit quaternion → matrix (`Rotation::to_matrix`): w, x, y, z → the nine row-major entries.
pub(super) struct UnitToMatrix;

impl Map<4, 9> for UnitToMatrix {
    #[inline(always)]
    fn lanes<L: Lane>(&self, q: [L; 4]) -> ([L; 9], L::Mask) {
        (unit_matrix_lanes(q), q[0].splat_mask(true))
    }
}

/// `rotate_vector`: w, x, y, z, v0, v1, v2 → R(q/|q|) v, from the scaled (not normalised) q,
/// as `Rotation::rotate` uses its `given`.
pub(super) struct Rotate;

impl Map<7, 3> for Rotate {
    #[inline(always)]
    fn lanes<L: Lane>(&self, x: [L; 7]) -> ([L; 3], L::Mask) {
        let (q, ok_q) = scale_lanes([x[0], x[1], x[2], x[3]]);
        let (r, ok) = rotate_lanes(q, [x[4], x[5], x[6]]);
        (r, L::and(ok_q, ok))
    }
}

/// `multiply`: aw, ax, ay, az, bw, bx, by, bz → a·b.
pub(super) struct Compose;

impl Map<8, 4> for Compose {
    #[inline(always)]
    fn lanes<L: Lane>(&self, x: [L; 8]) -> ([L; 4], L::Mask) {
        compose_lanes([x[0], x[1], x[2], x[3]], [x[4], x[5], x[6], x[7]])
    }
}
