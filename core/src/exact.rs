//! Error-free transformations: sums and products whose rounding error is kept as a second
//! f64, so that a difference of nearly equal products is formed as if in twice the precision.
//!
//! Where two rotations are nearly equal, the vector part of a⁻¹·b is four products of size ~1
//! that cancel to size ~θ. In plain f64 its absolute error is ~ε, so its relative error is
//! ~ε/θ: at θ = 1e-12 an angle keeps four digits. Formed with [`dot4`] the error is ~ε·|result|
//! plus a term of order ε², which is below an ulp of the result down to θ ≈ 1e-15.

use crate::lanes::Lane;

/// a + b = s + e exactly (Knuth's TwoSum; no condition on the order of |a| and |b|).
#[inline(always)]
pub(crate) fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// a·b = p + e exactly, for |a|, |b| below 2^995 and e above the smallest normal (far under an
/// ulp of anything the callers form from operands scaled to [1, 2)).
///
/// `FUSED` picks how e is found, never what it is (both are exact, so both give the same
/// bits): with the fused multiply-add, one instruction in code compiled for FMA (see
/// `crate::batch::fused`); without, Dekker's product, for the x86-64 baseline, where
/// `mul_add` is a call into libm: splitting each factor into halves of 26 bits makes every
/// partial product exact in plain f64 arithmetic.
#[inline(always)]
pub(crate) fn two_prod<const FUSED: bool>(a: f64, b: f64) -> (f64, f64) {
    Halves::new(a).times::<FUSED>(Halves::new(b))
}

/// x = h + l with h of at most 26 significant bits and l of at most 27 (Veltkamp's split).
#[inline(always)]
fn split(x: f64) -> (f64, f64) {
    let c = 134_217_729.0 * x; // 2^27 + 1
    let h = c - (c - x);
    (h, x - h)
}

/// A factor with its [`split`], for a factor of several products: the split is done once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Halves {
    x: f64,
    h: f64,
    l: f64,
}

impl Halves {
    #[inline(always)]
    pub(crate) fn new(x: f64) -> Halves {
        let (h, l) = split(x);
        Halves { x, h, l }
    }

    /// [`two_prod`] of the two factors (the halves are dead code when `FUSED`).
    #[inline(always)]
    pub(crate) fn times<const FUSED: bool>(self, b: Halves) -> (f64, f64) {
        let p = self.x * b.x;
        if FUSED {
            (p, self.x.mul_add(b.x, -p))
        } else {
            (p, ((self.h * b.h - p) + self.h * b.l + self.l * b.h) + self.l * b.l)
        }
    }
}

/// Σ pᵢ for four exact products pᵢ = hiᵢ + loᵢ (from [`two_prod`]) as an unevaluated sum
/// hi + lo with |lo| ≤ ulp(hi)/2, as accurate as if computed in twice the precision (Ogita,
/// Rump and Oishi's Dot2, whose last addition is kept exact): |hi + lo − Σ| ≤ 9ε²·Σ|pᵢ|, so hi
/// alone is Σ rounded once, to within that term.
#[inline(always)]
pub(crate) fn sum4(p: [(f64, f64); 4]) -> (f64, f64) {
    let (mut hi, mut lo) = p[0];
    for &(h, r) in &p[1..] {
        let (sum, q) = two_sum(hi, h);
        hi = sum;
        lo += q + r;
    }
    two_sum(hi, lo)
}

/// Σ xᵢ rounded once but for a term of order ε³·Σ|xᵢ| (Ogita, Rump and Oishi's SumK with
/// K = 3: two error-free passes of TwoSum, then the plain sum): for a sum that cancels to
/// almost nothing, where twice the precision is not enough.
pub(crate) fn sum3<const N: usize>(x: [f64; N]) -> f64 {
    sum3_2(x).0
}

/// [`sum3`] as an unevaluated sum hi + lo (hi is [`sum3`]'s answer), for callers that go on
/// in twice the precision.
#[inline(always)]
pub(crate) fn sum3_2<const N: usize>(mut x: [f64; N]) -> (f64, f64) {
    for _ in 0..2 {
        for i in 1..N {
            (x[i], x[i - 1]) = two_sum(x[i], x[i - 1]);
        }
    }
    two_sum(x[N - 1], x[..N - 1].iter().sum::<f64>())
}

/// (cos(k·|v|), sin(k·|v|)/|v|) for k = 1 or ½ and 1 ≤ |v| < 2^20, with |v| carried to twice
/// the precision: the rounding of |v| alone, ε·k·|v| in the argument, would be an error of
/// about k·|v| ulps in cos and sin (8 ε at |v| = 20). The low part enters to first order,
/// cos(h + l) = cos h − l·sin h, sin(h + l) = sin h + l·cos h.
pub(crate) fn cos_sinc_of_norm(v: [f64; 3], k: f64) -> (f64, f64) {
    let (nh, nl) = sqrt2::<false>(sum_sq2::<false, 3>(v.map(|c| (c, 0.0))));
    let (h, l) = (k * nh, k * nl);
    let (sin, cos) = h.sin_cos();
    let (sin, cos) = (sin + l * cos, cos - l * sin);
    // sin/|v| with |v| = nh·(1 + nl/nh).
    (cos, sin / nh * (1.0 - nl / nh))
}

/// atan(k/8) for k = 0 … 8 as hi + lo (mpmath at 60 digits, rounded to f64 twice).
const ATAN_EIGHTHS: [(f64, f64); 9] = [
    (0.0, 0.0),
    (0.124_354_994_546_761_44, -3.125_324_142_453_938_3e-18),
    (0.244_978_663_126_864_14, 1.069_875_561_873_445_1e-17),
    (0.358_770_670_270_572_25, -2.462_381_558_263_863_5e-17),
    (0.463_647_609_000_806_1, 2.269_877_745_296_168_7e-17),
    (0.558_599_315_343_562_4, -5.455_630_548_591_626_4e-18),
    (0.643_501_108_793_284_4, 1.583_478_505_144_428_6e-17),
    (0.718_829_999_621_624_5, -2.147_838_844_445_698_3e-17),
    (std::f64::consts::FRAC_PI_4, 3.061_616_997_868_383e-17),
];

/// π/2 and π as hi + lo.
const HALF_PI: (f64, f64) = (std::f64::consts::FRAC_PI_2, 6.123_233_995_736_766e-17);
pub(crate) const PI: (f64, f64) = (std::f64::consts::PI, 1.224_646_799_147_353_2e-16);

/// atan2(y, x) ∈ [0, π] for y > 0 and any x, both unevaluated sums hi + lo, to 2^-70 of the
/// answer (the f64 rounding of the series' s⁵ term; an f64 atan2 rounds by up to 2^-53): for
/// an angle that is multiplied afterwards (a power's t·φ) the rounding of the angle would be
/// multiplied too. No libm: by the octant, atan2 is kπ/2 ± atan r with
/// r = min/max ≤ 1; atan r = atan c + atan s with c the nearest eighth and
/// s = (r − c)/(1 + rc), |s| ≤ 1/16, whose series needs 12 terms in plain f64 beyond s itself.
#[inline(always)]
pub(crate) fn atan2_2<const FUSED: bool>(y: (f64, f64), x: (f64, f64)) -> (f64, f64) {
    let negative = x.0 < 0.0;
    let x = if negative { (-x.0, -x.1) } else { x };
    let swap = y.0 > x.0;
    let (r, rl) = if swap { div2::<FUSED>(x, y) } else { div2::<FUSED>(y, x) };
    let k = (r * 8.0).round();
    let c = k * 0.125;
    // r − c is exact: c = 0, or r and c within a factor of two (Sterbenz).
    let (nh, nl) = two_sum(r - c, rl);
    let (p, pl) = two_prod::<FUSED>(r, c);
    let (dh, dl) = two_sum(1.0, p);
    let (sh, sl) = div2::<FUSED>((nh, nl), (dh, dl + pl + rl * c));
    // atan s = s − s³/3 + s⁵·P(s²), P(u) = Σₘ (−1)ᵐ u^(m−2)/(2m + 1) for m = 2 … 12 (the
    // terms left out are below 2^-104 of s); s³/3 to twice the precision (in plain f64 its
    // rounding would be 2^-62 of the angle, s⁵'s is 2^-70).
    let (s2, s2l) = two_prod::<FUSED>(sh, sh);
    let (c, cl) = two_prod::<FUSED>(s2, sh);
    let (third, third_l) = div2::<FUSED>((c, cl + s2l * sh), (3.0, 0.0));
    let mut poly = 0.0;
    for m in (2..=12).rev() {
        let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
        poly = poly * s2 + sign / f64::from(2 * m + 1);
    }
    // The low part of s enters through atan's slope 1/(1 + s²) ≈ 1 − s².
    let tail = sl * (1.0 - s2) - third_l + c * s2 * poly;
    let a = ATAN_EIGHTHS[k as usize];
    let (h, l) = two_sum(a.0, sh);
    let (h, l2) = two_sum(h, -third);
    let mut angle = two_sum(h, l + l2 + a.1 + tail);
    if swap {
        angle = sub2(HALF_PI, angle);
    }
    if negative {
        angle = sub2(PI, angle);
    }
    angle
}

/// a − b for unevaluated sums, renormalised (no cancellation: here a > b ≥ 0).
#[inline(always)]
fn sub2(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let (h, l) = two_sum(a.0, -b.0);
    two_sum(h, l + a.1 - b.1)
}

/// √(x) for x = hi + lo > 0 (lo ≤ ulp(hi)/2) as an unevaluated sum, to ~ε² relative: one
/// Newton step from the f64 root, whose residual hi − r² is exact with [`two_prod`].
#[inline(always)]
pub(crate) fn sqrt2<const FUSED: bool>((hi, lo): (f64, f64)) -> (f64, f64) {
    let r = hi.sqrt();
    let (sq, sq_lo) = two_prod::<FUSED>(r, r);
    (r, ((hi - sq) - sq_lo + lo) / (2.0 * r))
}

/// a/b for a and b given as unevaluated sums (b ≠ 0), to ~ε² relative: the f64 quotient and
/// its correction from the exact residual a − q·b.
#[inline(always)]
pub(crate) fn div2<const FUSED: bool>((ah, al): (f64, f64), (bh, bl): (f64, f64)) -> (f64, f64) {
    let q = ah / bh;
    let (p, pl) = two_prod::<FUSED>(q, bh);
    (q, ((ah - p) - pl + al - q * bl) / bh)
}

/// x/|x| for x given as four unevaluated sums (each component below 16, |x| ≥ 1/8), each
/// component rounded once.
#[inline(always)]
pub(crate) fn unit2<const FUSED: bool>(x: [(f64, f64); 4]) -> [f64; 4] {
    unit2_parts::<FUSED>(x).map(|(h, l)| h + l)
}

/// [`unit2`] before the rounding: each component as an unevaluated sum.
#[inline(always)]
pub(crate) fn unit2_parts<const FUSED: bool>(x: [(f64, f64); 4]) -> [(f64, f64); 4] {
    let n = sqrt2::<FUSED>(sum_sq2::<FUSED, 4>(x));
    let inv = div2::<FUSED>((1.0, 0.0), n);
    x.map(|(h, l)| {
        let (p, pl) = two_prod::<FUSED>(h, inv.0);
        (p, pl + h * inv.1 + l * inv.0)
    })
}

/// Σ xᵢ² for x given as unevaluated sums, to ~ε² relative (the terms are all positive, so
/// nothing cancels): the exact squares of the high parts, plus 2·hiᵢ·loᵢ.
#[inline(always)]
pub(crate) fn sum_sq2<const FUSED: bool, const N: usize>(x: [(f64, f64); N]) -> (f64, f64) {
    let (mut hi, mut lo) = (0.0, 0.0);
    for (h, l) in x {
        let (sq, sq_lo) = two_prod::<FUSED>(h, h);
        let (s, e) = two_sum(hi, sq);
        hi = s;
        lo += e + sq_lo + 2.0 * h * l;
    }
    two_sum(hi, lo)
}

/// [`two_sum`] on lanes.
#[inline(always)]
pub(crate) fn two_sum_lanes<L: Lane>(a: L, b: L) -> (L, L) {
    let s = a.add(b);
    let bb = s.sub(a);
    (s, a.sub(s.sub(bb)).add(b.sub(bb)))
}

/// 2·x for an unevaluated sum on lanes (exact).
#[inline(always)]
pub(crate) fn twice_lanes<L: Lane>((hi, lo): (L, L)) -> (L, L) {
    (hi.add(hi), lo.add(lo))
}

/// The exact squares of q's four components and |q|², their sum, as unevaluated sums on lanes.
#[inline(always)]
pub(crate) fn norm2_lanes<L: Lane>(q: [L; 4]) -> ([(L, L); 4], (L, L)) {
    let [ww, xx, yy, zz] = q.map(|c| c.two_prod(c));
    ([ww, xx, yy, zz], add2_lanes(add2_lanes(ww, xx), add2_lanes(yy, zz)))
}

/// a + b for unevaluated sums (hi, lo) with |lo| of the order of an ulp of hi or less: the
/// exact sum of the high parts, with the low parts added to its error. The result's low part
/// is not renormalised (nothing downstream needs |lo| ≤ ulp(hi)/2); its rounding is of order
/// ε² of the terms.
#[inline(always)]
pub(crate) fn add2_lanes<L: Lane>((ah, al): (L, L), (bh, bl): (L, L)) -> (L, L) {
    let (s, e) = two_sum_lanes(ah, bh);
    (s, e.add(al.add(bl)))
}

/// a − b, as [`add2_lanes`] (TwoSum of a and −b, with the negation folded in).
#[inline(always)]
pub(crate) fn sub2_lanes<L: Lane>((ah, al): (L, L), (bh, bl): (L, L)) -> (L, L) {
    let s = ah.sub(bh);
    let bb = s.sub(ah);
    let e = ah.sub(s.sub(bb)).sub(bh.add(bb));
    (s, e.add(al.sub(bl)))
}

/// 1/n for n = hi + lo > 0 as an unevaluated sum, to ~ε² relative: the f64 reciprocal r and
/// r·δ, δ = 1 − r·n from the exact product r·hi (1 − r·hi is then exact: Sterbenz).
#[inline(always)]
pub(crate) fn recip2_lanes<L: Lane>((hi, lo): (L, L)) -> (L, L) {
    let one = hi.splat(1.0);
    let r = one.div(hi);
    let (p, pl) = r.two_prod(hi);
    let delta = one.sub(p).sub(pl).sub(r.mul(lo));
    (r, r.mul(delta))
}

/// a·b rounded once but for a term of order ε² of |a·b|, for unevaluated sums a and b: the
/// exact product of the high parts, then the cross terms. Not a fused a.hi·b.hi + rest: the
/// `f64` code has no single rounding of that to give the same bits.
#[inline(always)]
pub(crate) fn mul2_round_lanes<L: Lane>((ah, al): (L, L), (bh, bl): (L, L)) -> L {
    let (p, e) = ah.two_prod(bh);
    p.add(e.add(ah.mul(bl)).add(al.mul(bh)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_sum_and_two_prod_keep_what_rounding_drops() {
        assert_eq!(two_sum(1.0, 1e-17), (1.0, 1e-17));
        assert_eq!(two_sum(1e-17, 1.0), (1.0, 1e-17));
        let third = 1.0 / 3.0;
        let (p, e) = two_prod::<false>(third, 3.0);
        // 3 · fl(1/3) = 1 − 2⁻⁵⁴ exactly: rounds to 1 and leaves −2⁻⁵⁴.
        assert_eq!((p, e), (1.0, -(2f64.powi(-54))));
        // The error term is the fused multiply-add's, which is exact.
        for (a, b) in [(1.1, 1.3), (-0.7, 1.999_999_999_9), (1e-5, 3.3), (1.5, -0.123_456_789)] {
            assert_eq!(two_prod::<false>(a, b), (a * b, a.mul_add(b, -(a * b))), "{a} {b}");
            assert_eq!(two_prod::<true>(a, b), two_prod::<false>(a, b));
            assert_eq!(Halves::new(a).times::<false>(Halves::new(b)), two_prod::<false>(a, b));
        }
    }

    fn dot4(a: [f64; 4], b: [f64; 4]) -> (f64, f64) {
        sum4([0, 1, 2, 3].map(|i| two_prod::<false>(a[i], b[i])))
    }

    #[test]
    fn dot4_keeps_the_digits_of_a_cancelling_sum() {
        // (1 + 2⁻³⁰)² − 1 − 2⁻²⁹ = 2⁻⁶⁰: every naive partial sum rounds the answer away.
        let x = 1.0 + 2f64.powi(-30);
        let terms = ([x, -1.0, -(2f64.powi(-29)), 0.0], [x, 1.0, 1.0, 0.0]);
        let naive: f64 = (0..4).map(|i| terms.0[i] * terms.1[i]).sum();
        assert_eq!(naive, 0.0);
        assert_eq!(dot4(terms.0, terms.1), (2f64.powi(-60), 0.0));
        // 1/3·3 − 1 = −2⁻⁵⁴ exactly, and 2⁻⁸⁰ beside it survives as the low part.
        let (hi, lo) =
            dot4([1.0 / 3.0, -1.0, 2f64.powi(-40), 0.0], [3.0, 1.0, 2f64.powi(-40), 0.0]);
        assert_eq!((hi, lo), (-(2f64.powi(-54)) + 2f64.powi(-80), 0.0));
    }

    #[test]
    fn atan2_2_is_mpmath_to_twice_the_precision() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
        // (y, x, atan2(y, x) as hi + lo): mpmath at 60 digits from these exact f64 inputs.
        let cases = [
            (1.0, 1.0, FRAC_PI_4, 3.061616997868383e-17),
            (1e-10, -1.0, 3.141592653489793, 1.3073871701100146e-16),
            (3.0, -4.0, 2.498091544796509, -4.392407599224622e-18),
            (0.7, 0.2, 1.2924966677897853, -9.972945404658236e-17),
            (1.0, 0.0, FRAC_PI_2, 6.123233995736766e-17),
            (0.3, 0.9999999999, 0.29145679450539, -6.7697746763174374e-18),
            (0.0025, -0.6, 3.13742601103553, -1.4923197987996604e-16),
            (1.9, 1.9000000000000001, FRAC_PI_4, -2.7816620791061254e-17),
            (0.0625, 1.0, 0.06241880999595735, -1.5490756308295046e-18),
        ];
        for (y, x, hi, lo) in cases {
            for (h, l) in
                [atan2_2::<false>((y, 0.0), (x, 0.0)), atan2_2::<true>((y, 0.0), (x, 0.0))]
            {
                // The f64 part correctly rounded, the rest to 2^-70 of the angle.
                assert_eq!(h, hi, "atan2({y}, {x})");
                assert!((l - lo).abs() <= hi * 2f64.powi(-70), "atan2({y}, {x}): {l} vs {lo}");
            }
        }
    }

    #[test]
    fn sum3_rounds_once_where_twice_the_precision_is_not_enough() {
        // 1 + 2⁻⁶⁰ + 2⁻¹²⁰ − 1 − 2⁻⁶⁰: the answer 2⁻¹²⁰ is below ε² of the terms.
        let (a, b) = (2f64.powi(-60), 2f64.powi(-120));
        assert_eq!(sum3([1.0, a, b, -1.0, -a]), b);
        assert_eq!(sum3([1e300, -1e300, 3.0, 1e-300]), 3.0);
        // fl(0.1) + fl(0.2) − fl(0.3) is exactly 2⁻⁵⁵; the plain sum says 2⁻⁵⁴.
        assert_eq!(0.1 + 0.2 - 0.3, 2f64.powi(-54));
        assert_eq!(sum3([0.1, 0.2, -0.3]), 2f64.powi(-55));
    }

    #[test]
    fn sqrt2_and_sum_sq2_carry_the_low_part() {
        // √2 to twice the precision: hi is the f64 root, lo its correction to within ε².
        let (hi, lo) = sqrt2::<false>((2.0, 0.0));
        assert_eq!(hi, 2f64.sqrt());
        let (sq, sq_lo) = two_prod::<false>(hi, hi);
        let residual = (sq - 2.0) + sq_lo + 2.0 * hi * lo;
        assert!(residual.abs() < 1e-30, "{residual:e}");
        // 3² + 4² + 12² = 13², with low parts that add 2·(3·2⁻⁶⁰ + 4·2⁻⁶⁰) exactly.
        let e = 2f64.powi(-60);
        assert_eq!(sum_sq2::<false, 3>([(3.0, e), (4.0, e), (12.0, 0.0)]), (169.0, 14.0 * e));
        // 1/3 to twice the precision: hi·3 + lo·3 is 1 to within ε².
        let (hi, lo) = div2::<false>((1.0, 0.0), (3.0, 0.0));
        let (p, pl) = two_prod::<false>(hi, 3.0);
        assert!(((p - 1.0) + pl + 3.0 * lo).abs() < 1e-31);
    }
}
