//! Rotation matrices: quaternion → matrix by the contract's formula, and matrix → quaternion by
//! Shepperd's method, with an optional orthonormalisation (the polar factor from the SVD).
//!
//! Matrices are row-major, `m[row][col]`, and act on column vectors: v' = R v.

use crate::error::{Error, ErrorCode, Result};
use crate::exact::{
    add2_lanes, mul2_round_lanes, norm2_lanes, recip2_lanes, sub2_lanes, twice_lanes,
};
use crate::lanes::Lane;
use crate::linalg::{det3, mul_abt, svd3};
use crate::quaternion::Quaternion;
use crate::rotation::{Mat3, Rotation};
use crate::scale::scale_for;

/// How [`Rotation::from_matrix`] treats a matrix that is not exactly orthogonal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixOptions {
    /// The largest accepted max|RᵀR − I|; must be finite and > 0. Ignored when
    /// `orthonormalize` is set (the nearest rotation is used whatever the error).
    pub tolerance: f64,
    /// Replace the matrix by the nearest rotation (the polar factor U Vᵀ of its SVD) instead of
    /// rejecting it. A reflection or a rank-deficient matrix is still rejected.
    pub orthonormalize: bool,
}

impl Default for MatrixOptions {
    fn default() -> Self {
        MatrixOptions { tolerance: 1e-6, orthonormalize: false }
    }
}

impl Rotation {
    /// The rotation matrix of the contract: for the unit q = (w, x, y, z),
    /// R = [[1−2(y²+z²), 2(xy−wz), 2(xz+wy)], [2(xy+wz), 1−2(x²+z²), 2(yz−wx)],
    /// [2(xz−wy), 2(yz+wx), 1−2(x²+y²)]], so that R v = q v q*.
    ///
    /// This is the matrix of the rotation's stored unit quaternion. The service's `to_matrix`
    /// takes the request's quaternion as given instead ([`matrix_of_quaternion`]), which skips
    /// the rounding of q/|q| and can differ from this in the last bit.
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::Rotation;
    ///
    /// // A quarter turn about z: x to y, y to −x.
    /// let m = Rotation::from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2)?.to_matrix();
    /// let want = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    /// for (row, w) in m.iter().zip(want) {
    ///     assert!(row.iter().zip(w).all(|(a, b)| (a - b).abs() < 1e-15));
    /// }
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_matrix(self) -> Mat3 {
        let m = unit_matrix_lanes(self.quaternion().to_wxyz());
        [[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]]
    }

    /// The rotation of a 3×3 matrix, as a canonical quaternion.
    ///
    /// The matrix is accepted when it is finite, max|RᵀR − I| ≤ `opts.tolerance` and det R > 0;
    /// otherwise `not_a_rotation`, with both measured figures in the message. With
    /// `opts.orthonormalize` the nearest rotation (the polar factor U Vᵀ of the SVD
    /// R = U Σ Vᵀ) is used instead; a reflection (det < 0) or a rank-deficient matrix is still
    /// `not_a_rotation`. The quaternion is then extracted by Shepperd's method (see
    /// `quaternion_from_matrix` in this module).
    ///
    /// ```
    /// use versor_core::{ErrorCode, MatrixOptions, Rotation};
    ///
    /// // A half turn about z: exact, where the trace-based formula alone would divide by ~0.
    /// let r = Rotation::from_matrix(
    ///     &[[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
    ///     MatrixOptions::default(),
    /// )?;
    /// assert_eq!(r.quaternion().to_wxyz(), [0.0, 0.0, 0.0, 1.0]);
    ///
    /// // A reflection is refused, not turned into some rotation.
    /// let flip = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
    /// let e = Rotation::from_matrix(&flip, MatrixOptions::default()).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::NotARotation);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_matrix(m: &Mat3, opts: MatrixOptions) -> Result<Rotation> {
        if !m.iter().flatten().all(|v| v.is_finite()) {
            return Err(
                Error::new(ErrorCode::NonFiniteInput, "the matrix must be finite").at("matrix")
            );
        }
        if !opts.tolerance.is_finite() || opts.tolerance <= 0.0 {
            return Err(Error::new(
                ErrorCode::MalformedRequest,
                format!("tolerance must be a finite number > 0, not {}", opts.tolerance),
            )
            .at("tolerance"));
        }
        let err = orthogonality_error(m);
        let det = det3(m);
        let figures = || format!("max|RᵀR − I| = {}; det R = {}", fmt_figure(err), fmt_figure(det));
        let r = if opts.orthonormalize {
            nearest_rotation(m).map_err(|why| {
                Error::new(ErrorCode::NotARotation, format!("{why} ({})", figures())).at("matrix")
            })?
        } else if err > opts.tolerance {
            return Err(Error::new(
                ErrorCode::NotARotation,
                format!(
                    "max|RᵀR − I| = {} exceeds tolerance {}; det R = {}",
                    fmt_figure(err),
                    opts.tolerance,
                    fmt_figure(det)
                ),
            )
            .at("matrix"));
        } else if det.is_nan() || det <= 0.0 {
            return Err(Error::new(
                ErrorCode::NotARotation,
                format!(
                    "det R = {} is not positive (a reflection); max|RᵀR − I| = {}",
                    fmt_figure(det),
                    fmt_figure(err)
                ),
            )
            .at("matrix"));
        } else {
            *m
        };
        quaternion_from_matrix(&r).map_err(|_| {
            Error::new(ErrorCode::NotARotation, format!("no rotation found ({})", figures()))
                .at("matrix")
        })
    }
}

/// [`Rotation::to_matrix`] on lanes: the nine row-major entries of R(q) for a unit q.
#[inline(always)]
pub(crate) fn unit_matrix_lanes<L: Lane>(q: [L; 4]) -> [L; 9] {
    let [w, x, y, z] = q;
    let (one, two) = (w.splat(1.0), w.splat(2.0));
    let (xx, yy, zz) = (x.mul(x), y.mul(y), z.mul(z));
    let (xy, xz, yz) = (x.mul(y), x.mul(z), y.mul(z));
    let (wx, wy, wz) = (w.mul(x), w.mul(y), w.mul(z));
    [
        one.sub(two.mul(yy.add(zz))),
        two.mul(xy.sub(wz)),
        two.mul(xz.add(wy)),
        two.mul(xy.add(wz)),
        one.sub(two.mul(xx.add(zz))),
        two.mul(yz.sub(wx)),
        two.mul(xz.sub(wy)),
        two.mul(yz.add(wx)),
        one.sub(two.mul(xx.add(yy))),
    ]
}

/// R of a finite non-zero quaternion q of any length (the `to_matrix` operation, and the batch
/// engine's quaternion → matrix): with s = 2/|q|²,
/// R = [[1 − s(y²+z²), s(xy−wz), s(xz+wy)], [s(xy+wz), 1 − s(x²+z²), s(yz−wx)],
/// [s(xz−wy), s(yz+wx), 1 − s(x²+y²)]], the matrix of q/|q| without q/|q| itself. Every
/// product of two components is exact (a fused multiply-subtract on SIMD lanes, Dekker's
/// product otherwise: the same bits), the sums, |q|² and s are carried to twice the precision,
/// and each entry is rounded once, at the end: within half an ulp of R's true entry but for
/// a term of order ε², so max|error| ≤ ε/2 · max|R| (0.36 ε measured on the accuracy search;
/// the plain formula, with |q|² rounded and then divided into 2, reached 3.6 ε). No square
/// root, one division. q is used as it is when |q|² is in [2^-200, 2^200); otherwise it is
/// first scaled by a power of two (exact, and R does not depend on |q|), and a non-finite or
/// zero q is `invalid_quaternion`, as for `Rotation::new`.
///
/// ```
/// use versor_core::matrix::matrix_of_quaternion;
/// use versor_core::{ErrorCode, Quaternion, Rotation};
///
/// // |q| = 2√2 does not matter: the matrix of q/|q|, the quarter turn about z.
/// let m = matrix_of_quaternion(Quaternion::from_wxyz(2.0, 0.0, 0.0, 2.0))?;
/// let r = Rotation::new(Quaternion::from_wxyz(2.0, 0.0, 0.0, 2.0))?.to_matrix();
/// assert!(m.iter().flatten().zip(r.iter().flatten()).all(|(a, b)| (a - b).abs() < 1e-15));
/// let e = matrix_of_quaternion(Quaternion::ZERO).unwrap_err();
/// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn matrix_of_quaternion(q: Quaternion) -> Result<Mat3> {
    let (mut m, ok) = matrix_of_quaternion_lanes::<f64>([q.w, q.x, q.y, q.z]);
    if !ok {
        let p = Rotation::scaled(q)?;
        m = matrix_of_quaternion_lanes::<f64>([p.w, p.x, p.y, p.z]).0;
    }
    Ok([[m[0], m[1], m[2]], [m[3], m[4], m[5]], [m[6], m[7], m[8]]])
}

/// The range of |q|² that [`matrix_of_quaternion`] takes without scaling: no product it forms
/// overflows (nor does the split of a factor in Dekker's product), and none that could show in R's leading digits
/// underflows.
const N2_MIN: f64 = f64::from_bits((1023 - 200) << 52);
const N2_END: f64 = f64::from_bits((1023 + 200) << 52);

/// [`matrix_of_quaternion`] on lanes: the nine row-major entries, and the mask of the lanes
/// whose |q|² is in range (the scalar code redoes the others, scaled, or words their error).
#[inline(always)]
pub(crate) fn matrix_of_quaternion_lanes<L: Lane>(q: [L; 4]) -> ([L; 9], L::Mask) {
    let [w, x, y, z] = q;
    let ([_, xx, yy, zz], n2) = norm2_lanes(q);
    let (yz_, xz_, xy_) = (add2_lanes(yy, zz), add2_lanes(xx, zz), add2_lanes(xx, yy));
    // A NaN |q|² fails both comparisons, an infinite one the second.
    let ok = L::and(n2.0.ge(w.splat(N2_MIN)), n2.0.lt(w.splat(N2_END)));
    let r = recip2_lanes(n2);
    let s = twice_lanes(r);
    // The off-diagonal numerators' factor 2 goes into one factor of each product (exact).
    let (w2, x2, y2) = (w.add(w), x.add(x), y.add(y));
    let (xy, xz, yz) = (x2.two_prod(y), x2.two_prod(z), y2.two_prod(z));
    let (wx, wy, wz) = (w2.two_prod(x), w2.two_prod(y), w2.two_prod(z));
    let m = [
        one_minus_lanes(yz_, s),
        mul2_round_lanes(sub2_lanes(xy, wz), r),
        mul2_round_lanes(add2_lanes(xz, wy), r),
        mul2_round_lanes(add2_lanes(xy, wz), r),
        one_minus_lanes(xz_, s),
        mul2_round_lanes(sub2_lanes(yz, wx), r),
        mul2_round_lanes(sub2_lanes(xz, wy), r),
        mul2_round_lanes(add2_lanes(yz, wx), r),
        one_minus_lanes(xy_, s),
    ];
    (m, ok)
}

/// 1 − a·s rounded once but for a term of order ε², for unevaluated sums a and s with a·s in
/// [0, 2] (a diagonal entry, 1 − 2(y² + z²)/|q|²): 1 − p is either exact (p ≥ 1/2, Sterbenz)
/// or of a p below 1, so Dekker's Fast2Sum (three operations, not TwoSum's six) finds its
/// error. This rather than (w² + x² − y² − z²)/|q|² like the other entries: three sums of two
/// squares fewer, and those are two-sums.
#[inline(always)]
fn one_minus_lanes<L: Lane>((ah, al): (L, L), (sh, sl): (L, L)) -> L {
    let (p, e) = ah.two_prod(sh);
    let c = e.add(ah.mul(sl).add(al.mul(sh)));
    let one = p.splat(1.0);
    let d = one.sub(p);
    // 1 − p = d + err with err = −(p + (d − 1)), exactly.
    let z = d.sub(one);
    d.sub(p.add(z).add(c))
}

/// Validated matrix → canonical quaternion on lanes (`Rotation::from_matrix` without
/// orthonormalize, for the batch engine): `r` holds the nine row-major components; returns
/// w, x, y, z and the mask of the lanes that are valid and exact. The validation is fused:
/// max|RᵀR − I| ≤ `tol` (which implies finiteness) and det R > 0 are decided in the same
/// pass, and a lane that fails is only left out of the mask (the scalar path then words the
/// error with its figures). Operation for operation the scalar code's arithmetic
/// ([`orthogonality_error`], [`det3`], [`quaternion_from_matrix`]), so a lane gives its bits.
///
/// Shepperd's case is selected without branches: the four candidates share their sums and
/// differences, and each output component is a select among them, so the comparisons
/// tr ≥ r00, r11, r22 / r00 ≥ r11, r22 / r11 ≥ r22 decide exactly as the scalar `if` chain
/// does, half turns included (no copysign: near 180° the signs of the small components would
/// be rounding noise).
#[inline(always)]
pub(crate) fn shepperd_lanes<L: Lane>(r: [L; 9], tol: f64) -> ([L; 4], L::Mask) {
    let (one, zero) = (r[0].splat(1.0), r[0].splat(0.0));
    let m = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
    // max|RᵀR − I| as one chain of maxima and a single comparison, off-diagonal entries first.
    // `x.max(y)` drops a NaN y, but no failure is lost: without a NaN among the inputs a
    // diagonal entry (a sum of squares) is never NaN, and an infinite input, or products that
    // overflow (the only way to a NaN off-diagonal), make one of them +∞, which the later
    // maxima keep; a NaN input makes the determinant NaN, which fails `det > 0`. So there is no
    // separate finiteness test either, and the scalar path then words the error.
    // (No closures in lane code: they are not `inline(always)`.)
    let mut err = zero;
    for (a, b) in [(0, 1), (0, 2), (1, 2), (0, 0), (1, 1), (2, 2)] {
        let g = m[0][a].mul(m[0][b]).add(m[1][a].mul(m[1][b])).add(m[2][a].mul(m[2][b]));
        err = if a == b { g.sub(one) } else { g }.abs().max(err);
    }
    let mut ok = err.le(one.splat(tol));
    // Expanded along the first row, as `det3`.
    let minor_00 = m[1][1].mul(m[2][2]).sub(m[1][2].mul(m[2][1]));
    let minor_01 = m[1][0].mul(m[2][2]).sub(m[1][2].mul(m[2][0]));
    let minor_02 = m[1][0].mul(m[2][1]).sub(m[1][1].mul(m[2][0]));
    let det = m[0][0].mul(minor_00).sub(m[0][1].mul(minor_01)).add(m[0][2].mul(minor_02));
    ok = L::and(ok, det.gt(zero));
    let [a, b, c, d] = shepperd_candidate(m);
    // The scalar code's unscaled range; outside it (a tolerance > 1) the lane is left to it.
    let mx = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    ok = L::and(ok, L::and(mx.ge(one.splat(UNSCALED_MIN)), mx.lt(one.splat(UNSCALED_END))));
    let inv = one.div(a.mul(a).add(b.mul(b)).add(c.mul(c)).add(d.mul(d)).sqrt());
    // The canonical sign is the unit quaternion's. Decided on the candidate instead (off the
    // path through the square root and the division) it is the same wherever no component can
    // round to zero on the way: inv > 1/32, so |x| ≥ 2^-1069 or x = 0 suffices (d decides
    // only when a = b = c = 0, and is then the largest). Other lanes go to the scalar code.
    let tiny = one.splat(f64::from_bits(1 << 5));
    for x in [a, b, c] {
        ok = L::and(ok, L::or(x.abs().ge(tiny), x.eq(zero)));
    }
    let inv = inv.neg_where(canonical_negates_lanes([a, b, c, d]));
    ([a.mul(inv).add(zero), b.mul(inv).add(zero), c.mul(inv).add(zero), d.mul(inv).add(zero)], ok)
}

/// Shepperd's unnormalised candidate (see [`quaternion_from_matrix`]), on lanes: the four
/// candidates share their sums and differences, and each output component is a select among
/// them, so the comparisons tr ≥ r00, r11, r22 / r00 ≥ r11, r22 / r11 ≥ r22 decide exactly as
/// an `if` chain would.
#[inline(always)]
fn shepperd_candidate<L: Lane>(m: [[L; 3]; 3]) -> [L; 4] {
    let one = m[0][0].splat(1.0);
    let (r00, r11, r22) = (m[0][0], m[1][1], m[2][2]);
    let tr = r00.add(r11).add(r22);
    let d21 = m[2][1].sub(m[1][2]);
    let d02 = m[0][2].sub(m[2][0]);
    let d10 = m[1][0].sub(m[0][1]);
    let s01 = m[0][1].add(m[1][0]);
    let s02 = m[0][2].add(m[2][0]);
    let s12 = m[1][2].add(m[2][1]);
    // Shepperd's case: the later selects win, so the priority is that of the scalar if chain.
    let c0 = L::and(L::and(tr.ge(r00), tr.ge(r11)), tr.ge(r22));
    let c1 = L::and(r00.ge(r11), r00.ge(r22));
    let c2 = r11.ge(r22);
    let t0 = one.add(tr);
    let t1 = one.add(r00).sub(r11).sub(r22);
    let t2 = one.sub(r00).add(r11).sub(r22);
    let t3 = one.sub(r00).sub(r11).add(r22);
    let cases = (c0, c1, c2);
    let w = pick(cases, [t0, d21, d02, d10]);
    let x = pick(cases, [d21, t1, s01, s02]);
    let y = pick(cases, [d02, s01, t2, s12]);
    let z = pick(cases, [d10, s02, s12, t3]);
    [w, x, y, z]
}

/// The candidate of Shepperd's case: the first whose condition holds, the last otherwise.
#[inline(always)]
fn pick<L: Lane>((c0, c1, c2): (L::Mask, L::Mask, L::Mask), v: [L; 4]) -> L {
    L::select(c0, v[0], L::select(c1, v[1], L::select(c2, v[2], v[3])))
}

/// Whether `Quaternion::canonical` negates, on lanes: w < 0, or w = 0 and the first non-zero
/// of x, y, z is negative.
#[inline(always)]
fn canonical_negates_lanes<L: Lane>(q: [L; 4]) -> L::Mask {
    let [a, b, c, d] = q;
    let z = a.splat(0.0);
    L::or(
        a.lt(z),
        L::and(a.eq(z), L::or(b.lt(z), L::and(b.eq(z), L::or(c.lt(z), L::and(c.eq(z), d.lt(z)))))),
    )
}

/// Shepperd's method (S. W. Shepperd, "Quaternion from rotation matrix", Journal of Guidance
/// and Control 1(3), 1978, pp. 223–224), in the unnormalised form scipy uses: of 4w², 4x², 4y²,
/// 4z² = 1 + tr, 1 + r00 − r11 − r22, 1 − r00 + r11 − r22, 1 − r00 − r11 + r22, the largest is
/// found by comparing tr, r00, r11, r22; that component is computed from the diagonal and the
/// other three from sums or differences of off-diagonal pairs, so every division is by a number
/// ≥ 1/2 (after normalisation) and the result is exact to rounding everywhere, 180° included.
/// The four numbers are then scaled as by [`Rotation::new`], normalised (by a reciprocal) and
/// given the canonical sign.
pub(crate) fn quaternion_from_matrix(r: &Mat3) -> Result<Rotation> {
    let [w, x, y, z] = shepperd_candidate(*r);
    let q = Quaternion::from_wxyz(w, x, y, z);
    // The candidate's largest component is 4 max(|w|, |x|, |y|, |z|)² of the rotation, in
    // about [1, 1 + 3√2] for every matrix a tolerance ≤ 1 accepts. In [1/2, 16) it is normalised as
    // it is: the sum of squares can neither overflow nor lose anything to underflow that would
    // change its rounding. Elsewhere (only a tolerance > 1 lets such a matrix through) it is
    // first scaled by a power of two, as by `Rotation::new`.
    let unscaled = (UNSCALED_MIN..UNSCALED_END).contains(&q.max_abs());
    let p = if unscaled { q } else { Rotation::scaled(q)? };
    // One division and four products rather than four divisions: the divider is what limits
    // the batch engine's throughput here, and the reciprocal costs at most half an ulp more
    // per component (tests/accuracy.rs measures 6.7e-16 worst over 1.1 million rotations,
    // 7.8e-16 with four divisions). The canonical sign is that of the unit quaternion: decided
    // on the candidate, a subnormal component that the normalisation rounds to zero would
    // leave the next one deciding nothing.
    let inv = 1.0 / (p.w * p.w + p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
    let unit = Quaternion::from_wxyz(p.w * inv, p.x * inv, p.y * inv, p.z * inv).canonical();
    Ok(Rotation::from_unit_unchecked(unit))
}

/// The range of max|candidate| that [`quaternion_from_matrix`] normalises without scaling.
pub(crate) const UNSCALED_MIN: f64 = 0.5;
pub(crate) const UNSCALED_END: f64 = 16.0;

/// max over i, j of |(RᵀR − I)ᵢⱼ|; +∞ when that overflows (never NaN).
fn orthogonality_error(m: &Mat3) -> f64 {
    let mut e: f64 = 0.0;
    for i in 0..3 {
        for j in i..3 {
            let g = m[0][i] * m[0][j] + m[1][i] * m[1][j] + m[2][i] * m[2][j];
            let d = (g - if i == j { 1.0 } else { 0.0 }).abs();
            if d.is_nan() || d > e {
                e = if d.is_nan() { f64::INFINITY } else { d };
            }
        }
    }
    e
}

/// The polar factor U Vᵀ of m = U Σ Vᵀ: the rotation nearest to m in the Frobenius norm, when
/// m has full rank and a positive determinant. The matrix is first scaled by a power of two
/// (exactly), so that the SVD sees entries of order 1 whatever the input's magnitude.
fn nearest_rotation(m: &Mat3) -> std::result::Result<Mat3, &'static str> {
    let max = m.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
    if max == 0.0 {
        return Err("the zero matrix has no nearest rotation");
    }
    let s = scale_for(max);
    let scaled: Mat3 = std::array::from_fn(|i| std::array::from_fn(|j| m[i][j] * s));
    let (u, sv, v) = svd3(&scaled).map_err(|_| "the SVD did not converge")?;
    // Rank-deficient (to the SVD's backward error): the nearest rotation is not determined,
    // nor is the sign of the determinant.
    if sv[2] <= 16.0 * f64::EPSILON * sv[0] {
        return Err("the matrix is rank-deficient, so its nearest rotation is not determined");
    }
    if det3(&u) * det3(&v) < 0.0 {
        return Err("the nearest orthogonal matrix is a reflection (det < 0), not a rotation");
    }
    Ok(mul_abt(&u, &v))
}

fn fmt_figure(x: f64) -> String {
    if x.is_finite() { format!("{x:.3e}") } else { "an overflowing value".to_owned() }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn rot(w: f64, x: f64, y: f64, z: f64) -> Rotation {
        Rotation::new(Quaternion::from_wxyz(w, x, y, z)).unwrap()
    }

    fn assert_q_close(a: Quaternion, b: Quaternion, tol: f64) {
        let d =
            (a.w - b.w).abs().max((a.x - b.x).abs()).max((a.y - b.y).abs()).max((a.z - b.z).abs());
        assert!(d <= tol, "expected {b:?}, got {a:?}, max diff {d:e}");
    }

    fn assert_m_close(a: &Mat3, b: &Mat3, tol: f64) {
        for i in 0..3 {
            for j in 0..3 {
                let d = (a[i][j] - b[i][j]).abs();
                assert!(d <= tol, "expected {b:?}, got {a:?}: [{i}][{j}] differs by {d:e}");
            }
        }
    }

    #[test]
    fn half_turns_about_the_axes() {
        let cases = [
            (
                [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]],
                Quaternion::from_wxyz(0.0, 1.0, 0.0, 0.0),
            ),
            (
                [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
                Quaternion::from_wxyz(0.0, 0.0, 1.0, 0.0),
            ),
            (
                [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
                Quaternion::from_wxyz(0.0, 0.0, 0.0, 1.0),
            ),
            (
                [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]],
                Quaternion::from_wxyz(0.0, 0.5_f64.sqrt(), 0.5_f64.sqrt(), 0.0),
            ),
        ];
        for (m, q) in cases {
            for orthonormalize in [false, true] {
                let r = Rotation::from_matrix(
                    &m,
                    MatrixOptions { orthonormalize, ..Default::default() },
                )
                .unwrap();
                assert_q_close(r.quaternion(), q, 2e-16);
            }
            assert_m_close(&Rotation::new(q).unwrap().to_matrix(), &m, 5e-16);
        }
    }

    #[test]
    fn qb_to_matrix() {
        let s3 = 3.0_f64.sqrt();
        let qb = rot(2.0 / 4.0, 0.0, -2.0 * s3 / 4.0, 0.0);
        let m = qb.to_matrix();
        let expected = [[-0.5, 0.0, -s3 / 2.0], [0.0, 1.0, 0.0], [s3 / 2.0, 0.0, -0.5]];
        assert_m_close(&m, &expected, 5e-16);
        let back = Rotation::from_matrix(&m, MatrixOptions::default()).unwrap();
        assert_q_close(back.quaternion(), qb.quaternion(), 3e-16);
    }

    #[test]
    fn nalgebra_bug_matrix_is_a_half_turn() {
        // nalgebra issue: this matrix was once converted to the identity. It is a 180° rotation
        // (trace −1), orthogonal only to ~1e-8.
        let m = [[-1.0, 0.0, 0.0], [0.0, -0.98495889, -0.17278871], [0.0, -0.17278871, 0.98495889]];
        assert!(orthogonality_error(&m) > 1e-9 && orthogonality_error(&m) < 1e-6);
        let r = Rotation::from_matrix(&m, MatrixOptions::default()).unwrap().quaternion();
        assert!(r.w.abs() < 1e-8, "{r:?}");
        // axis ±(0, 0.0868, −0.9962): canonical puts y > 0
        assert!(r.x.abs() < 1e-8 && r.y > 0.08 && r.y < 0.09 && r.z < -0.99, "{r:?}");
        let strict = MatrixOptions { tolerance: 1e-12, orthonormalize: false };
        let e = Rotation::from_matrix(&m, strict).unwrap_err();
        assert_eq!(e.code, ErrorCode::NotARotation);
        assert!(
            e.message.contains("exceeds tolerance") && e.message.contains("det R"),
            "{}",
            e.message
        );
        let fixed =
            Rotation::from_matrix(&m, MatrixOptions { orthonormalize: true, ..strict }).unwrap();
        assert_q_close(fixed.quaternion(), r, 1e-8);
    }

    #[test]
    fn reflections_and_singular_matrices_are_refused() {
        let refl = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        let minus_i = [[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]];
        let zero = [[0.0; 3]; 3];
        let rank2 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
        for m in [refl, minus_i, zero, rank2] {
            for orthonormalize in [false, true] {
                let e = Rotation::from_matrix(
                    &m,
                    MatrixOptions { orthonormalize, ..Default::default() },
                )
                .unwrap_err();
                assert_eq!(e.code, ErrorCode::NotARotation, "{m:?}: {e}");
                assert!(e.message.contains("det R"), "{}", e.message);
            }
        }
        let e = Rotation::from_matrix(&refl, MatrixOptions::default()).unwrap_err();
        assert!(e.message.contains("-1.000e0"), "{}", e.message);
    }

    #[test]
    fn orthonormalize_finds_the_polar_factor() {
        // M = R · diag(s) · 1e200 is a polar form R·P (P symmetric positive definite): the polar
        // factor is R itself, whatever the scale.
        let r = rot(0.9, 0.1, -0.3, 0.2);
        let m = r.to_matrix();
        let stretched: Mat3 = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let s = [3.0, 2.0, 0.5];
                m[i][j] * s[j] * 1e200
            })
        });
        let back = Rotation::from_matrix(
            &stretched,
            MatrixOptions { orthonormalize: true, ..Default::default() },
        )
        .unwrap();
        assert_q_close(back.quaternion(), r.quaternion().canonical(), 1e-15);
        let e = Rotation::from_matrix(&stretched, MatrixOptions::default()).unwrap_err();
        assert_eq!(e.code, ErrorCode::NotARotation);
    }

    #[test]
    fn bad_input_and_options() {
        let mut m = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e =
                Rotation::from_matrix(&m, MatrixOptions { tolerance: t, orthonormalize: false })
                    .unwrap_err();
            assert_eq!(e.code, ErrorCode::MalformedRequest);
        }
        m[1][2] = f64::NAN;
        let e = Rotation::from_matrix(&m, MatrixOptions::default()).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        let huge = [[1e308, -1e308, 1e308], [1e308, 1e308, -1e308], [-1e308, 1e308, 1e308]];
        let e = Rotation::from_matrix(&huge, MatrixOptions::default()).unwrap_err();
        assert_eq!(e.code, ErrorCode::NotARotation);
        assert!(!e.message.contains("NaN"), "{}", e.message);
    }

    /// An exact number as hi + lo (hi the rounded value).
    pub(crate) type Exact = (f64, f64);

    /// max|got − exact| / max|exact| in units of ε, for an exact answer given as hi + lo
    /// (got − hi is exact where it matters: Sterbenz).
    pub(crate) fn normwise_eps(got: &[f64], exact: &[Exact]) -> f64 {
        let max = exact.iter().map(|e| e.0.abs()).fold(0.0, f64::max);
        let err = got.iter().zip(exact).map(|(g, e)| ((g - e.0) - e.1).abs()).fold(0.0, f64::max);
        err / max / f64::EPSILON
    }

    // Exact answers from mpmath at 50 digits, from these very f64 inputs, as hi + lo: the plain
    // formula's worst input on the search (3.6 ε), one near a half turn, an ordinary one and
    // one that is scaled first. Each entry is rounded once, so the bound is half an ulp of the
    // largest entry, and a term of order ε².
    #[test]
    fn to_matrix_is_within_half_an_ulp_of_the_exact_matrix() {
        #[rustfmt::skip]
        let cases: [([f64; 4], [Exact; 9]); 4] = [
            ([-18.530110595602746, 45.81498452499905, -20.24811664523385, -9.733786251090223],
             [(0.6574727683202274, 4.683786840215675e-17), (-0.7519468566374604, -4.2669600665545265e-17),
              (-0.04801545282905321, 3.573288620163602e-19), (-0.5071401174231528, 3.810702864520393e-17),
              (-0.48875266563608794, -1.857141716374561e-17), (0.7098800836293756, -3.718872683316574e-17),
              (-0.5572597780365701, 1.5237104017219433e-17), (-0.44237626137334823, 1.4744037396227003e-17),
              (-0.7026839852707415, -4.899366597804962e-17)]),
            ([8.35724276815418e-12, 0.0009347401649677692, 0.0010022715498458105, -0.0009567929931810322],
             [(-0.37450221397546446, -3.9060275868269265e-18), (0.6706876031119472, 4.306152464565729e-17),
              (-0.6402548170528876, -4.1352118967194944e-17), (0.6706875916632791, -8.21018975180436e-18),
              (-0.2808578010347672, -3.1432063661226367e-18), (-0.6865107792211466, 5.5390026656071944e-17),
              (-0.6402548290457372, 3.3283520648965215e-17), (-0.6865107680363551, -3.6091790648326595e-17),
              (-0.3446399849897682, -3.973068509566111e-18)]),
            ([0.1, -0.7, 0.3, 1.9e-05],
             [(0.6949152532002298, -3.603104637391526e-17), (-0.7118708470220587, 2.1667221954846964e-17),
              (0.10164983044627868, -6.379701619319759e-19), (-0.7118579656661344, -2.226157959857501e-17),
              (-0.661016949359954, 1.5374597991912215e-17), (0.23730745748191867, 1.1668783481569102e-17),
              (-0.10173999993774893, 2.83897514741943e-18), (-0.2372688134141457, -4.680885358174352e-18),
              (-0.9661016937122666, 3.502177161373313e-17)]),
            ([3e-170, 1e-170, -2e-170, 7e-171],
             [(0.38026224982746726, 7.953363658654414e-18), (-0.5659075224292616, 3.2522297108247e-17),
              (-0.7315389924085576, -4.532373058881848e-17), (0.01380262249827469, -4.707858271247448e-19),
              (0.7943409247757074, 9.068220599476424e-18), (-0.6073153899240855, -4.181591558697469e-17),
              (0.9247757073844031, -5.0375331639644816e-17), (0.22084195997239475, 1.116943511886997e-17),
              (0.3098688750862664, 1.6645622175715924e-17)]),
        ];
        for (q, exact) in cases {
            let m = matrix_of_quaternion(Quaternion::from_wxyz(q[0], q[1], q[2], q[3])).unwrap();
            let e = normwise_eps(m.as_flattened(), &exact);
            assert!(e <= 0.5 + 1e-9, "{q:?}: {e} ε from the exact matrix, got {m:?}");
        }
    }
}
