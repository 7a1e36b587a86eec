//! Four AVX2 lanes: the lane type [`F64x4`], and the fused paths that read and write the
//! interleaved wire data directly, four items per step, transposed in registers (128-bit pair
//! loads + unpacks), so nothing goes through a structure-of-arrays buffer and every number is
//! loaded and stored once.
//!
//! The arithmetic is not here: it is the lane-generic code of the single operations
//! ([`shepperd_lanes`], [`matrix_of_quaternion_lanes`], [`normalize_lanes`], [`scale_lanes`],
//! [`rotate_lanes`], [`euler_angles`]) run on [`F64x4`], so a lane gives the bits of the single
//! operation; its exact products are fused multiply-subtracts (the functions here are compiled
//! for AVX2 and FMA), the `f64` code's Dekker's, with the same bits. A lane left out of the
//! mask (validation failed, non-finite, out-of-range magnitude) is recomputed, in item order,
//! by the scalar code of [`super::super::item`], which also words the error; items past the
//! last whole group of four are done there too.
//!
//! Used for validated matrix → quaternion, quaternion → matrix, quaternion → quaternion (both
//! layouts), quaternion or validated matrix → Euler angles and rotate vectors; the chunked SoA
//! path of `batch` runs its kernels on [`F64x4`] for every other conversion.

use std::arch::x86_64::*;

use crate::error::Result;
use crate::euler::{EulerSequence, euler_angles};
use crate::lanes::Lane;
use crate::matrix::{matrix_of_quaternion_lanes, shepperd_lanes};
use crate::quaternion::Layout;
use crate::rotation::{normalize_lanes, rotate_lanes, scale_lanes};

use super::super::{ConvertOptions, Representation, convert_items, item, item_error, operand};
use super::{Avx2, finish_group};

/// Four f64 lanes in an AVX2 register.
///
/// Its methods are safe because a value exists only on a CPU with AVX2: the field is private
/// to this module, whose constructors either take the [`Avx2`] token (which only detection
/// creates) or run inside `#[target_feature(enable = "avx2,fma")]` functions (which cannot be
/// entered without AVX2 but through `unsafe`).
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct F64x4(__m256d);

type V = F64x4;

impl F64x4 {
    /// The register, for the data movement of the fused paths.
    #[inline(always)]
    pub(super) fn raw(self) -> __m256d {
        self.0
    }

    /// A register as lanes; the token proves the CPU.
    #[inline(always)]
    pub(super) fn from_raw(_: Avx2, v: __m256d) -> F64x4 {
        F64x4(v)
    }
}

// Every unsafe block below runs AVX2 (or AVX) instructions, and is sound because a value of
// F64x4 exists only where the CPU has AVX2 (above): each block names the F64x4 or the token
// it holds.
impl Lane for F64x4 {
    type Mask = F64x4;
    type Token = Avx2;
    const LANES: usize = 4;
    #[inline(always)]
    fn load(_: Avx2, s: &[f64]) -> Self {
        assert!(s.len() >= 4);
        // SAFETY: 4 numbers in bounds (asserted); the token proves AVX2.
        F64x4(unsafe { _mm256_loadu_pd(s.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 4);
        // SAFETY: 4 numbers in bounds (asserted); `self` is an F64x4: the CPU has AVX2.
        unsafe { _mm256_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn mask_bits(m: Self) -> u32 {
        // SAFETY: `m` is an F64x4: the CPU has AVX2; no memory is accessed.
        unsafe { _mm256_movemask_pd(m.0) as u32 }
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn splat_mask(self, b: bool) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_castsi256_pd(_mm256_set1_epi64x(-i64::from(b))) })
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_sub_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_mul_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn two_prod(self, b: Self) -> (Self, Self) {
        let p = self.mul(b);
        // SAFETY: `self` is an F64x4: the CPU has AVX2 and FMA (the token's detection asks
        // for both); no memory is accessed.
        (p, F64x4(unsafe { _mm256_fmsub_pd(self.0, b.0, p.0) }))
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_div_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    // vminpd / vmaxpd return the second operand unless the first is strictly smaller /
    // larger: `b < a ? b : a` is min(b, a) in that order.
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_min_pd(b.0, self.0) })
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_max_pd(b.0, self.0) })
    }
    #[inline(always)]
    fn neg_where(self, m: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_and_pd(m.0, _mm256_set1_pd(-0.0))) })
    }
    #[inline(always)]
    fn copysign(self, s: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        unsafe {
            let sign = _mm256_set1_pd(-0.0);
            F64x4(_mm256_or_pd(_mm256_andnot_pd(sign, self.0), _mm256_and_pd(sign, s.0)))
        }
    }
    #[inline(always)]
    fn sign_bit(self) -> Self {
        // Arithmetic shift of the sign bit across the lane: all ones where it is set.
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        unsafe {
            let bits = _mm256_castpd_si256(self.0);
            F64x4(_mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_setzero_si256(), bits)))
        }
    }
    #[inline(always)]
    fn lt(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, b.0) })
    }
    #[inline(always)]
    fn le(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, b.0) })
    }
    #[inline(always)]
    fn gt(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, b.0) })
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, b.0) })
    }
    #[inline(always)]
    fn eq(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, b.0) })
    }
    #[inline(always)]
    fn and(a: Self, b: Self) -> Self {
        // SAFETY: `a` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_and_pd(a.0, b.0) })
    }
    #[inline(always)]
    fn or(a: Self, b: Self) -> Self {
        // SAFETY: `a` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_or_pd(a.0, b.0) })
    }
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        // SAFETY: `m` is an F64x4: the CPU has AVX2; no memory is accessed.
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn pow2_neg_exponent(self, ok: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        unsafe {
            let biased = _mm256_and_si256(
                _mm256_srli_epi64::<52>(_mm256_castpd_si256(self.0)),
                _mm256_set1_epi64x(0x7ff),
            );
            // (-e + 1023) << 52 with e = biased - 1023, as `scale::pow2_neg_exponent`.
            let bits = _mm256_slli_epi64::<52>(_mm256_sub_epi64(_mm256_set1_epi64x(2046), biased));
            F64x4(_mm256_blendv_pd(_mm256_set1_pd(1.0), _mm256_castsi256_pd(bits), ok.0))
        }
    }
    #[inline(always)]
    fn pow2_exponent(self, ok: Self) -> Self {
        // SAFETY: `self` is an F64x4: the CPU has AVX2; no memory is accessed.
        unsafe {
            let e = _mm256_and_pd(self.0, _mm256_set1_pd(f64::INFINITY));
            F64x4(_mm256_blendv_pd(_mm256_set1_pd(1.0), e, ok.0))
        }
    }
}

/// `f64::to_degrees` is the product with the rounded 180/π; so is every lane's.
pub(super) const DEGREES: f64 = 180.0 / std::f64::consts::PI;

/// Numbers `k`, `k + 1` of four items of `W` numbers each, as two lane vectors (items in lane
/// order): a pair load per item, two unpacks.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn load_pair<const W: usize>(p: &[f64], k: usize) -> (V, V) {
    assert!(p.len() >= 4 * W && k + 2 <= W);
    let p = p.as_ptr();
    // SAFETY: items 0..4 of W numbers are in bounds (asserted), and k + 1 < W.
    let (ac, bd) = unsafe {
        (
            _mm256_loadu2_m128d(p.add(2 * W + k), p.add(k)),
            _mm256_loadu2_m128d(p.add(3 * W + k), p.add(W + k)),
        )
    };
    (F64x4(_mm256_unpacklo_pd(ac, bd)), F64x4(_mm256_unpackhi_pd(ac, bd)))
}

/// The inverse of [`load_pair`]: numbers `k`, `k + 1` of four items from two lane vectors.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn store_pair<const W: usize>(p: &mut [f64], k: usize, a: V, b: V) {
    assert!(p.len() >= 4 * W && k + 2 <= W);
    let (ac, bd) = (_mm256_unpacklo_pd(a.0, b.0), _mm256_unpackhi_pd(a.0, b.0));
    let p = p.as_mut_ptr();
    // SAFETY: as in load_pair.
    unsafe {
        _mm256_storeu2_m128d(p.add(2 * W + k), p.add(k), ac);
        _mm256_storeu2_m128d(p.add(3 * W + k), p.add(W + k), bd);
    }
}

/// Four interleaved matrices (36 numbers) → nine component vectors.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn load9(p: &[f64]) -> [V; 9] {
    let (c0, c1) = load_pair::<9>(p, 0);
    let (c2, c3) = load_pair::<9>(p, 2);
    let (c4, c5) = load_pair::<9>(p, 4);
    let (c6, c7) = load_pair::<9>(p, 6);
    let (_, c8) = load_pair::<9>(p, 7);
    [c0, c1, c2, c3, c4, c5, c6, c7, c8]
}

/// Nine component vectors → four interleaved matrices (number 7 is written twice, the same).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) fn store9(p: &mut [f64], c: [V; 9]) {
    store_pair::<9>(p, 0, c[0], c[1]);
    store_pair::<9>(p, 2, c[2], c[3]);
    store_pair::<9>(p, 4, c[4], c[5]);
    store_pair::<9>(p, 6, c[6], c[7]);
    store_pair::<9>(p, 7, c[7], c[8]);
}

/// Three component vectors → four interleaved triples (number 1 is written twice, the same).
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) fn store3(p: &mut [f64], c: [V; 3]) {
    store_pair::<3>(p, 0, c[0], c[1]);
    store_pair::<3>(p, 1, c[1], c[2]);
}

/// Four interleaved quaternions in `layout` → w, x, y, z vectors.
#[inline]
#[target_feature(enable = "avx2,fma")]
pub(super) fn load4(p: &[f64], layout: Layout) -> [V; 4] {
    let (c0, c1) = load_pair::<4>(p, 0);
    let (c2, c3) = load_pair::<4>(p, 2);
    match layout {
        Layout::Wxyz => [c0, c1, c2, c3],
        Layout::Xyzw => [c3, c0, c1, c2],
    }
}

/// w, x, y, z vectors → four interleaved quaternions in `layout`.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn store4(p: &mut [f64], q: [V; 4], layout: Layout) {
    let [w, x, y, z] = q;
    let c = match layout {
        Layout::Wxyz => [w, x, y, z],
        Layout::Xyzw => [x, y, z, w],
    };
    store_pair::<4>(p, 0, c[0], c[1]);
    store_pair::<4>(p, 2, c[2], c[3]);
}

/// Euler angles of four lanes of unit quaternions into four interleaved triples: the very
/// function the single operation runs ([`crate::euler::euler_angles`]), on lanes; the mask
/// of the lanes in gimbal lock.
#[inline]
#[target_feature(enable = "avx2,fma")]
fn store_euler(out: &mut [f64], q: [V; 4], seq: EulerSequence, degrees: bool) -> V {
    let (angles, lock) = euler_angles(q, seq);
    let angles = if degrees { angles.map(|a| a.mul(a.splat(DEGREES))) } else { angles };
    store3(out, angles);
    lock
}

/// The fused four-lane loop of `convert` for a pair [`super::has`] accepts.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) fn convert(
    _: Avx2,
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    let (wi, wo) = (from.width(), to.width());
    let n = input.len() / wi;
    let none = F64x4(_mm256_setzero_pd());
    for g in 0..n / 4 {
        let inp = &input[4 * wi * g..4 * wi * (g + 1)];
        let out = &mut output[4 * wo * g..4 * wo * (g + 1)];
        let (ok, lock) = match (from, to) {
            (Representation::Matrix, Representation::Quaternion(layout)) => {
                let (q, ok) = shepperd_lanes(load9(inp), opts.matrix.tolerance);
                store4(out, q, layout);
                (ok, none)
            }
            (Representation::Matrix, Representation::Euler(seq)) => {
                let (q, ok) = shepperd_lanes(load9(inp), opts.matrix.tolerance);
                (ok, store_euler(out, q, seq, opts.degrees))
            }
            (Representation::Quaternion(layout), Representation::Matrix) => {
                let (m, ok) = matrix_of_quaternion_lanes(load4(inp, layout));
                store9(out, m);
                (ok, none)
            }
            (Representation::Quaternion(a), Representation::Quaternion(b)) => {
                let (q, ok) = normalize_lanes(load4(inp, a));
                store4(out, q, b);
                (ok, none)
            }
            (Representation::Quaternion(layout), Representation::Euler(seq)) => {
                let (q, ok) = scale_lanes(load4(inp, layout));
                (ok, store_euler(out, q, seq, opts.degrees))
            }
            _ => unreachable!("checked by has()"),
        };
        let slow = !V::mask_bits(ok) & 0xf;
        let group = (4 * g, 4, slow, V::mask_bits(lock));
        finish_group(from, to, input, output, group, base, opts, locks)?;
    }
    convert_items(from, to, input, output, n / 4 * 4..n, base, opts, locks)
}

/// `rotate_block` on four lanes: N quaternions with N vectors, or one of either (broadcast)
/// with N of the other.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
pub(super) fn rotate(
    _: Avx2,
    quaternions: &[f64],
    nq: usize,
    layout: Layout,
    vectors: &[f64],
    nv: usize,
    output: &mut [f64],
    base: usize,
) -> Result<()> {
    let n = output.len() / 3;
    let slow_item = |output: &mut [f64], i: usize| -> Result<()> {
        let g = base + i;
        let c = operand(quaternions, 4, nq, g);
        let qi = layout.read([c[0], c[1], c[2], c[3]]);
        let r = item::rotate_item(qi, operand(vectors, 3, nv, g))
            .map_err(|(e, field)| item_error(g, e, field))?;
        output[3 * i..3 * i + 3].copy_from_slice(&r);
        Ok(())
    };
    // A broadcast operand, in lanes once.
    let one_q = (nq == 1).then(|| {
        let c = layout.read([quaternions[0], quaternions[1], quaternions[2], quaternions[3]]);
        scale_lanes(c.to_wxyz().map(|x| F64x4(_mm256_set1_pd(x))))
    });
    let one_v =
        (nv == 1).then(|| [vectors[0], vectors[1], vectors[2]].map(|x| F64x4(_mm256_set1_pd(x))));
    for k in 0..n / 4 {
        let i = 4 * k;
        let (q, okq) = match one_q {
            Some(q) => q,
            None => scale_lanes(load4(&quaternions[4 * (base + i)..4 * (base + i + 4)], layout)),
        };
        let v = match one_v {
            Some(v) => v,
            None => {
                let s = &vectors[3 * (base + i)..3 * (base + i + 4)];
                let (v0, v1) = load_pair::<3>(s, 0);
                let (_, v2) = load_pair::<3>(s, 1);
                [v0, v1, v2]
            }
        };
        let (r, ok) = rotate_lanes(q, v);
        let out = &mut output[3 * i..3 * i + 12];
        store_pair::<3>(out, 0, r[0], r[1]);
        store_pair::<3>(out, 1, r[1], r[2]);
        let slow = !V::mask_bits(V::and(ok, okq)) & 0xf;
        if slow != 0 {
            for l in (0..4).filter(|l| slow & (1 << l) != 0) {
                slow_item(output, i + l)?;
            }
        }
    }
    for i in n / 4 * 4..n {
        slow_item(output, i)?;
    }
    Ok(())
}
