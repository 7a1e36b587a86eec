//! Arithmetic written once for one number or for a vector of them.
//!
//! A function generic over [`Lane`] is compiled for `f64` (the single operations, and the
//! portable batch path) and for four AVX2 or eight AVX-512 lanes (the batch engine's
//! `batch::x86`). Both instantiations perform the same IEEE operations in the same order — no
//! fused multiply-adds, no reassociation: Rust never contracts, and the intrinsics are
//! separate instructions — and decide with selects rather than branches, so every lane of a
//! batch gives the single operation's answer to the last bit by construction, not by keeping
//! two copies of the code in step. The one fused multiply-add, in [`Lane::two_prod`], forms
//! an exact number (a product's rounding error), which Dekker's product in the `f64` code
//! forms too: an exact value has one set of bits however it is found.
//!
//! The SIMD lane types live beside their instruction set (`batch/x86/avx2.rs`,
//! `batch/x86/avx512.rs`). Their safe methods are sound because no value of them exists
//! without proof that the CPU has the instructions: [`Lane::load`] takes a [`Lane::Token`]
//! that only the CPU detection creates, and every other constructor derives from an existing
//! lane (`x.splat(c)`, not `L::splat(c)`).

/// A number, or a vector of numbers computed in lockstep.
pub(crate) trait Lane: Copy {
    /// One truth value per lane.
    type Mask: Copy;
    /// The proof that the CPU runs this type's instructions (`()` for `f64`).
    type Token: Copy;
    /// Numbers per lane vector.
    const LANES: usize;
    /// `s[..LANES]`, one number per lane.
    fn load(t: Self::Token, s: &[f64]) -> Self;
    /// Into `s[..LANES]`.
    fn store(self, s: &mut [f64]);
    /// Bit l set where lane l of `m` is true.
    fn mask_bits(m: Self::Mask) -> u32;
    /// `x` in every lane (a vector of the same kind as `self`, whose value is unused).
    fn splat(self, x: f64) -> Self;
    /// The same truth value in every lane.
    fn splat_mask(self, b: bool) -> Self::Mask;
    fn add(self, b: Self) -> Self;
    fn sub(self, b: Self) -> Self;
    fn mul(self, b: Self) -> Self;
    fn div(self, b: Self) -> Self;
    /// self·b = p + e exactly, (p, e) (for |self|, |b| below 2^995 and e above the smallest
    /// normal, as [`crate::exact::two_prod`]): the SIMD lanes by a fused multiply-subtract,
    /// `f64` by Dekker's product, with the same bits.
    fn two_prod(self, b: Self) -> (Self, Self);
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// The smaller / larger of two numbers that are not NaN.
    fn min(self, b: Self) -> Self;
    fn max(self, b: Self) -> Self;
    /// −self where `m` (a sign flip: exact, and −0 for 0).
    fn neg_where(self, m: Self::Mask) -> Self;
    /// |self| with the sign bit of `s` (`f64::copysign`).
    fn copysign(self, s: Self) -> Self;
    /// The sign bit (true for −0 too).
    fn sign_bit(self) -> Self::Mask;
    fn lt(self, b: Self) -> Self::Mask;
    fn le(self, b: Self) -> Self::Mask;
    fn gt(self, b: Self) -> Self::Mask;
    fn ge(self, b: Self) -> Self::Mask;
    fn eq(self, b: Self) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `if m { a } else { b }`, per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// 2^-e with e = floor(log2 self) where `ok` (self normal and below 2^1023: exact, from
    /// the exponent bits, as [`crate::scale::pow2_neg_exponent`]), 1 elsewhere.
    fn pow2_neg_exponent(self, ok: Self::Mask) -> Self;
    /// 2^e with e = floor(log2 self) where `ok` (self normal: its exponent bits alone), 1
    /// elsewhere.
    fn pow2_exponent(self, ok: Self::Mask) -> Self;
}

impl Lane for f64 {
    type Mask = bool;
    type Token = ();
    const LANES: usize = 1;
    #[inline(always)]
    fn load((): (), s: &[f64]) -> Self {
        s[0]
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        s[0] = self;
    }
    #[inline(always)]
    fn mask_bits(m: bool) -> u32 {
        u32::from(m)
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn splat_mask(self, b: bool) -> bool {
        b
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self + b
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self - b
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self * b
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self / b
    }
    #[inline(always)]
    fn two_prod(self, b: Self) -> (Self, Self) {
        crate::exact::two_prod::<false>(self, b)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        if b < self { b } else { self }
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        if b > self { b } else { self }
    }
    #[inline(always)]
    fn neg_where(self, m: bool) -> Self {
        if m { -self } else { self }
    }
    #[inline(always)]
    fn copysign(self, s: Self) -> Self {
        f64::copysign(self, s)
    }
    #[inline(always)]
    fn sign_bit(self) -> bool {
        self.is_sign_negative()
    }
    #[inline(always)]
    fn lt(self, b: Self) -> bool {
        self < b
    }
    #[inline(always)]
    fn le(self, b: Self) -> bool {
        self <= b
    }
    #[inline(always)]
    fn gt(self, b: Self) -> bool {
        self > b
    }
    #[inline(always)]
    fn ge(self, b: Self) -> bool {
        self >= b
    }
    #[inline(always)]
    fn eq(self, b: Self) -> bool {
        self == b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
    #[inline(always)]
    fn pow2_neg_exponent(self, ok: bool) -> Self {
        if ok { crate::scale::pow2_neg_exponent(self) } else { 1.0 }
    }
    #[inline(always)]
    fn pow2_exponent(self, ok: bool) -> Self {
        if ok { crate::scale::pow2_exponent(self) } else { 1.0 }
    }
}

/// The lanes that are finite (|x| < ∞; false for NaN).
#[inline(always)]
pub(crate) fn finite<L: Lane>(x: L) -> L::Mask {
    x.abs().lt(x.splat(f64::INFINITY))
}

/// Where the arctangent's reduction and tables come from.
///
/// The core polynomial and the hi/lo table are fdlibm's `s_atan.c` (Sun Microsystems, 1993;
/// also musl's `atan.c`), whose error is below one ulp: atan(z) = z − z·P(z²) for |z| ≤ 7/16.
/// What differs is the reduction of atan2(y, x), made for lanes: t = min(|x|, |y|) /
/// max(|x|, |y|) ∈ [0, 1] is never formed; the reduced argument is one division, either
/// n / d, (2n − d) / (2d + n) or (n − d) / (n + d) on fdlibm's intervals, so every lane does
/// one division, one polynomial and a few selects whatever its quadrant. The
/// quadrant is folded into the hi/lo constant (π/2 − atan past the diagonal, π − atan for
/// x < 0), so no lo part is lost to a rounding near π/2 or π.
mod atan_tables {
    pub(super) const AT: [f64; 11] = [
        f64::from_bits(0x3fd5_5555_5555_550d),
        f64::from_bits(0xbfc9_9999_9998_ebc4),
        f64::from_bits(0x3fc2_4924_9200_83ff),
        f64::from_bits(0xbfbc_71c6_fe23_1671),
        f64::from_bits(0x3fb7_45cd_c54c_206e),
        f64::from_bits(0xbfb3_b0f2_af74_9a6d),
        f64::from_bits(0x3fb1_0d66_a0d0_3d51),
        f64::from_bits(0xbfad_de2d_52de_fd9a),
        f64::from_bits(0x3fa9_7b4b_2476_0deb),
        f64::from_bits(0xbfa2_b444_2c6a_6c2f),
        f64::from_bits(0x3f90_ad3a_e322_da11),
    ];
    /// atan(1/2), atan(2), π/4, π/2, π as hi + lo (hi the rounded value, lo the rest).
    pub(super) const ATAN_HALF: (f64, f64) =
        (f64::from_bits(0x3fdd_ac67_0561_bb4f), f64::from_bits(0x3c7a_2b7f_222f_65e2));
    pub(super) const ATAN_TWO: (f64, f64) =
        (f64::from_bits(0x3ff1_b6e1_92eb_be44), f64::from_bits(0x3c9b_1b46_6a88_828e));
    pub(super) const PI_4: (f64, f64) =
        (f64::from_bits(0x3fe9_21fb_5444_2d18), f64::from_bits(0x3c81_a626_3314_5c07));
    pub(super) const PI_2: (f64, f64) =
        (f64::from_bits(0x3ff9_21fb_5444_2d18), f64::from_bits(0x3c91_a626_3314_5c07));
    pub(super) const PI: (f64, f64) =
        (f64::from_bits(0x4009_21fb_5444_2d18), f64::from_bits(0x3ca1_a626_3314_5c07));
    /// π − atan(1/2), π − atan(2), 3π/4: the same for x < 0, where atan2 = π − atan(|y/x|).
    pub(super) const PI_MINUS_ATAN_HALF: (f64, f64) =
        (f64::from_bits(0x4005_6c6e_7397_f5ae), f64::from_bits(0x3ca6_60b6_4ece_6f4b));
    pub(super) const PI_MINUS_ATAN_TWO: (f64, f64) =
        (f64::from_bits(0x4000_468a_8ace_4df6), f64::from_bits(0x3c80_620b_f740_6aff));
    pub(super) const THREE_PI_4: (f64, f64) =
        (f64::from_bits(0x4002_d97c_7f33_21d2), f64::from_bits(0x3c9a_7939_4c9e_8a0a));
}

/// atan2(y, x) for finite y, x with |x|, |y| < 2^1022 (the reduction doubles them), within
/// about one ulp of the true value, with `f64::atan2`'s results at zeros and signs:
/// atan2(±0, +0) = ±0, atan2(±0, −0) = ±π.
#[inline(always)]
pub(crate) fn atan2<L: Lane>(y: L, x: L) -> L {
    let (ax, ay) = (x.abs(), y.abs());
    // Past the diagonal, atan(|y|/|x|) = π/2 − atan(|x|/|y|): reduce the ratio below 1.
    let swap = ay.gt(ax);
    let (num, den) = (ax.min(ay), ax.max(ay));
    atan_of_ratio(num, den, swap, Some(x.sign_bit())).copysign(y)
}

/// The angle of the ratio num/den ∈ [0, 1], past the diagonal when `swap` (π/2 − atan) and
/// in the left half-plane when `west` (π − atan; `None`: never): [0, π].
#[inline(always)]
fn atan_of_ratio<L: Lane>(num: L, den: L, swap: L::Mask, west: Option<L::Mask>) -> L {
    // t = num/den in (11/16, 1]: atan t = π/4 + atan((t − 1)/(t + 1)); in (7/16, 11/16]:
    // atan t = atan(1/2) + atan((2t − 1)/(2 + t)); below, atan t itself. The numerators n − d
    // and 2n − d are exact there (Sterbenz), and |z| ≤ 7/16 in all three.
    let far = num.gt(den.mul(num.splat(11.0 / 16.0)));
    let mid = num.gt(den.mul(num.splat(7.0 / 16.0)));
    let two = num.splat(2.0);
    let zn = L::select(far, num.sub(den), L::select(mid, two.mul(num).sub(den), num));
    let den0 = L::select(den.eq(num.splat(0.0)), num.splat(1.0), den); // atan2(±0, ±0): z = 0
    let zd = L::select(far, num.add(den), L::select(mid, two.mul(den).add(num), den0));
    // The angle is H + atan(z) with H from the table and z the reduced argument, negated past
    // the diagonal and again in the left half-plane: the constant absorbs every quadrant, so
    // its lo part is never lost to an intermediate rounding near π/2 or π.
    let z = zn.div(zd).neg_where(swap);
    let z = if let Some(w) = west { z.neg_where(w) } else { z };
    let (hi, lo): (L, L) =
        (table(num, far, mid, swap, west, 0), table(num, far, mid, swap, west, 1));
    let zz = z.mul(z);
    let w = zz.mul(zz);
    // Horner in w = z⁴ over the even and the odd coefficients, as fdlibm splits them.
    let s1 = zz.mul(horner(w, 0));
    let s2 = w.mul(horner(w, 1));
    // fdlibm's order: the small terms first, the table's hi part last.
    hi.sub(z.mul(s1.add(s2)).sub(lo).sub(z))
}

/// The hi (`f` = 0) or lo (`f` = 1) part of atan2's constant for the lane's reduction and
/// quadrant. Plain functions rather than closures here and below: closures are not
/// `inline(always)`, and an out-of-line call would leave the AVX2 intrinsics uninlined.
#[inline(always)]
fn table<L: Lane>(
    v: L,
    far: L::Mask,
    mid: L::Mask,
    swap: L::Mask,
    west: Option<L::Mask>,
    f: usize,
) -> L {
    use atan_tables::*;
    let near = L::select(swap, part(v, PI_2, f), side(v, west, (0.0, 0.0), PI, f));
    let middle = L::select(
        swap,
        side(v, west, ATAN_TWO, PI_MINUS_ATAN_TWO, f),
        side(v, west, ATAN_HALF, PI_MINUS_ATAN_HALF, f),
    );
    L::select(far, side(v, west, PI_4, THREE_PI_4, f), L::select(mid, middle, near))
}

/// `c`'s hi or lo part in every lane (`v` only gives the kind of vector).
#[inline(always)]
fn part<L: Lane>(v: L, c: (f64, f64), f: usize) -> L {
    v.splat(if f == 0 { c.0 } else { c.1 })
}

#[inline(always)]
fn side<L: Lane>(v: L, west: Option<L::Mask>, east: (f64, f64), w: (f64, f64), f: usize) -> L {
    match west {
        Some(m) => L::select(m, part(v, w, f), part(v, east, f)),
        None => part(v, east, f),
    }
}

/// AT[first] + w·(AT[first + 2] + w·(…)), innermost first.
#[inline(always)]
fn horner<L: Lane>(w: L, first: usize) -> L {
    use atan_tables::AT;
    let mut k = first + (AT.len() - 1 - first) / 2 * 2;
    let mut acc = w.splat(AT[k]);
    while k >= first + 2 {
        k -= 2;
        acc = w.splat(AT[k]).add(w.mul(acc));
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place between a and b.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let i = x.to_bits() as i64;
            if i < 0 { i64::MIN - i } else { i }
        };
        key(a).abs_diff(key(b))
    }

    /// A deterministic stream of numbers spread over many magnitudes and both signs.
    fn numbers(n: usize) -> impl Iterator<Item = f64> {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        (0..n).map(move |_| {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let m = (s >> 11) as f64 / (1u64 << 53) as f64;
            let e = ((s >> 3) % 40) as i32 - 20;
            let v = m * 2f64.powi(e);
            if s & 1 == 0 { v } else { -v }
        })
    }

    // libm's atan2 (glibc's) is an independent implementation, correctly rounded or within
    // an ulp of it; ours must never be more than one ulp from it.
    #[test]
    fn atan2_is_within_one_ulp_of_libm() {
        let ys: Vec<f64> = numbers(400_000).collect();
        let mut worst = 0;
        for pair in ys.chunks_exact(2) {
            let (y, x) = (pair[0], pair[1]);
            for (y, x) in [(y, x), (x, y), (y, y), (y, -y), (y, y * 0.6875), (y, y / 0.4375)] {
                let d = ulps(atan2(y, x), y.atan2(x));
                assert!(d <= 1, "atan2({y:e}, {x:e}): {} against libm {}", atan2(y, x), y.atan2(x));
                worst = worst.max(d);
            }
        }
        // A dense sweep of the ratios where the two reductions meet (t = 1/2) and of the
        // polynomial's widest arguments.
        for k in 0..200_000 {
            let t = 0.40 + 0.2 * f64::from(k) / 200_000.0;
            for x in [1.0, -3.7, 1e-5] {
                let y = t * x;
                for (y, x) in [(y, x), (x, y), (-y, x)] {
                    let d = ulps(atan2(y, x), y.atan2(x));
                    assert!(d <= 1, "atan2({y:e}, {x:e}): {} against {}", atan2(y, x), y.atan2(x));
                }
            }
        }
        assert!(worst >= 1, "the comparison saw no rounding at all");
    }

    #[test]
    fn atan2_zeros_axes_and_signs() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        let cases = [
            (0.0, 1.0, 0.0),
            (-0.0, 1.0, -0.0),
            (0.0, -1.0, PI),
            (-0.0, -1.0, -PI),
            (0.0, 0.0, 0.0),
            (-0.0, 0.0, -0.0),
            (0.0, -0.0, PI),
            (-0.0, -0.0, -PI),
            (1.0, 0.0, FRAC_PI_2),
            (-1.0, -0.0, -FRAC_PI_2),
            (1.0, 1.0, FRAC_PI_4),
            (-1.0, -1.0, f64::atan2(-1.0, -1.0)),
            (1e-300, 1.0, 1e-300),
        ];
        for (y, x, want) in cases {
            let got = atan2(y, x);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "atan2({y:e}, {x:e}) = {got:e}, want {want:e}"
            );
        }
    }
}
