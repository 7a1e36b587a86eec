//! The eight-lane AVX-512 loops of the two conversions with a data-movement target: validated
//! matrix → quaternion, and quaternion → matrix when streamed.
//!
//! Matrix → quaternion's arithmetic is [`shepperd_lanes`], the code of the four-lane path and
//! (operation for operation) of the single operation; what is particular here is the data
//! movement, which is what the loop spends most of its issue slots on once the arithmetic is
//! vectorised:
//!
//! - **Loads**: eight matrices are 72 contiguous numbers. Components 0–3 and 4–7 of items k and
//!   k + 4 are loaded as 256-bit halves of one register (the insert of the upper half takes its
//!   operand from memory, so it can issue on either vector port), then transposed 4 × 4 within
//!   the halves (one unpack and one two-source permute per register); component 8 is gathered
//!   by seven merge-masked loads.
//! - **Stores**: w, x, y, z are unpacked in pairs and written as 128-bit pieces, which need no
//!   shuffle port at all.
//! - **Streaming**: for an output of at least [`super::STREAM_MIN_BYTES`] (beyond the caches,
//!   where an ordinary store first reads the line it is about to overwrite), whole 64-byte
//!   lines are written with non-temporal stores ([`Lines`]).
//!
//! Quaternion → matrix streams too: its four-lane code ([`matrix_of_quaternion_lanes`], one
//! division per item) writes two halves of four into a buffer in L1, which goes out as lines.
//!
//! A lane left out of the mask (validation failed, or the scalar code's scaling is needed) is
//! redone by the scalar code, in item order, exactly as on the four-lane paths.

use std::arch::x86_64::*;

use crate::error::Result;
use crate::euler::euler_angles;
use crate::lanes::Lane;
use crate::matrix::{matrix_of_quaternion_lanes, shepperd_lanes};
use crate::quaternion::Layout;
use crate::rotation::scale_lanes;

use super::super::{ConvertOptions, Representation};
use super::avx2::{self, DEGREES, F64x4, load4, store3};
use super::{Avx512, finish_group};

/// Eight f64 lanes in an AVX-512 register, with mask registers: a select is one instruction
/// here, where AVX2's blend is three micro-ops.
///
/// As [`F64x4`], sound because a value exists only on a CPU with AVX-512 F and DQ: the field
/// is private to this module, whose constructors take the [`Avx512`] token or run inside
/// functions compiled for AVX-512. The masks are plain bits (`__mmask8`), harmless anywhere;
/// every operation that executes an instruction takes a lane.
#[derive(Clone, Copy)]
#[repr(transparent)]
pub(crate) struct F64x8(__m512d);

// Every unsafe block below runs AVX-512 F or DQ instructions, and is sound because a value of
// F64x8 exists only where the CPU has both (above): each block names the F64x8 or the token it
// holds.
impl Lane for F64x8 {
    type Mask = __mmask8;
    type Token = Avx512;
    const LANES: usize = 8;
    #[inline(always)]
    fn load(_: Avx512, s: &[f64]) -> Self {
        assert!(s.len() >= 8);
        // SAFETY: 8 numbers in bounds (asserted); the token proves AVX-512 F.
        F64x8(unsafe { _mm512_loadu_pd(s.as_ptr()) })
    }
    #[inline(always)]
    fn store(self, s: &mut [f64]) {
        assert!(s.len() >= 8);
        // SAFETY: 8 numbers in bounds (asserted); `self` is an F64x8: the CPU has AVX-512 F.
        unsafe { _mm512_storeu_pd(s.as_mut_ptr(), self.0) }
    }
    #[inline(always)]
    fn mask_bits(m: __mmask8) -> u32 {
        u32::from(m)
    }
    #[inline(always)]
    fn splat(self, x: f64) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_set1_pd(x) })
    }
    #[inline(always)]
    fn splat_mask(self, b: bool) -> __mmask8 {
        if b { 0xff } else { 0 }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_sub_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_mul_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn two_prod(self, b: Self) -> (Self, Self) {
        let p = self.mul(b);
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F (whose fused multiply-subtract
        // this is) and DQ; no memory is accessed.
        (p, F64x8(unsafe { _mm512_fmsub_pd(self.0, b.0, p.0) }))
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_div_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_abs_pd(self.0) })
    }
    // As vminpd / vmaxpd on AVX2: the second operand unless the first is strictly
    // smaller / larger.
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_min_pd(b.0, self.0) })
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_max_pd(b.0, self.0) })
    }
    #[inline(always)]
    fn neg_where(self, m: __mmask8) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_mask_xor_pd(self.0, m, self.0, _mm512_set1_pd(-0.0)) })
    }
    #[inline(always)]
    fn copysign(self, s: Self) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe {
            let sign = _mm512_set1_pd(-0.0);
            F64x8(_mm512_or_pd(_mm512_andnot_pd(sign, self.0), _mm512_and_pd(sign, s.0)))
        }
    }
    #[inline(always)]
    fn sign_bit(self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_movepi64_mask(_mm512_castpd_si512(self.0)) }
    }
    #[inline(always)]
    fn lt(self, b: Self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn le(self, b: Self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn gt(self, b: Self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn ge(self, b: Self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn eq(self, b: Self) -> __mmask8 {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    fn or(a: __mmask8, b: __mmask8) -> __mmask8 {
        a | b
    }
    #[inline(always)]
    fn select(m: __mmask8, a: Self, b: Self) -> Self {
        // SAFETY: `a` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        F64x8(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
    }
    #[inline(always)]
    fn pow2_neg_exponent(self, ok: __mmask8) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe {
            let biased = _mm512_and_si512(
                _mm512_srli_epi64::<52>(_mm512_castpd_si512(self.0)),
                _mm512_set1_epi64(0x7ff),
            );
            let bits = _mm512_slli_epi64::<52>(_mm512_sub_epi64(_mm512_set1_epi64(2046), biased));
            F64x8(_mm512_mask_blend_pd(ok, _mm512_set1_pd(1.0), _mm512_castsi512_pd(bits)))
        }
    }
    #[inline(always)]
    fn pow2_exponent(self, ok: __mmask8) -> Self {
        // SAFETY: `self` is an F64x8: the CPU has AVX-512 F and DQ; no memory is accessed.
        unsafe {
            let e = _mm512_and_pd(self.0, _mm512_set1_pd(f64::INFINITY));
            F64x8(_mm512_mask_blend_pd(ok, _mm512_set1_pd(1.0), e))
        }
    }
}

/// How many groups of eight ahead the eight-lane loops prefetch their input.
pub(super) const PREFETCH_GROUPS: usize = 4;

/// Eight matrices (72 numbers from `p`) → nine component vectors, item k in lane k.
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) fn load9x8(p: &[f64]) -> [F64x8; 9] {
    assert!(p.len() >= 72);
    let p = p.as_ptr();
    // SAFETY: every load below reads within p[0..72] (asserted).
    unsafe {
        let half = |k: usize, c: usize| {
            let lo = _mm512_castpd256_pd512(_mm256_loadu_pd(p.add(9 * k + c)));
            _mm512_insertf64x4::<1>(lo, _mm256_loadu_pd(p.add(9 * (k + 4) + c)))
        };
        // a[k]: components 0-3 of items k (low half) and k + 4 (high half); b[k]: 4-7.
        let a = [half(0, 0), half(1, 0), half(2, 0), half(3, 0)];
        let b = [half(0, 4), half(1, 4), half(2, 4), half(3, 4)];
        let even = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
        let odd = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
        let t = |r: [__m512d; 4]| {
            let (e0, e1) = (_mm512_unpacklo_pd(r[0], r[1]), _mm512_unpackhi_pd(r[0], r[1]));
            let (e2, e3) = (_mm512_unpacklo_pd(r[2], r[3]), _mm512_unpackhi_pd(r[2], r[3]));
            [
                _mm512_permutex2var_pd(e0, even, e2),
                _mm512_permutex2var_pd(e1, even, e3),
                _mm512_permutex2var_pd(e0, odd, e2),
                _mm512_permutex2var_pd(e1, odd, e3),
            ]
        };
        let [c0, c1, c2, c3] = t(a);
        let [c4, c5, c6, c7] = t(b);
        // Component 8 of item k is number 9k + 8 = 8(k + 1) + k: lane k of the aligned-to-p
        // block k + 1.
        let mut c8 = _mm512_loadu_pd(p.add(8));
        for k in 1..8 {
            c8 = _mm512_mask_loadu_pd(c8, 1 << k, p.add(8 * (k + 1)));
        }
        [c0, c1, c2, c3, c4, c5, c6, c7, c8].map(F64x8)
    }
}

/// The four output components in memory order (w, x, y, z or x, y, z, w).
#[inline]
#[target_feature(enable = "avx512f")]
fn in_layout(q: [F64x8; 4], layout: Layout) -> [__m512d; 4] {
    let [w, x, y, z] = q.map(|c| c.0);
    match layout {
        Layout::Wxyz => [w, x, y, z],
        Layout::Xyzw => [x, y, z, w],
    }
}

/// Pairs (c0, c1) and (c2, c3) of every item: item 2j in 128-bit piece j of `.0`, item 2j + 1
/// in piece j of `.1`.
#[inline]
#[target_feature(enable = "avx512f")]
fn pairs(c: [__m512d; 4]) -> ([__m512d; 2], [__m512d; 2]) {
    (
        [_mm512_unpacklo_pd(c[0], c[1]), _mm512_unpacklo_pd(c[2], c[3])],
        [_mm512_unpackhi_pd(c[0], c[1]), _mm512_unpackhi_pd(c[2], c[3])],
    )
}

/// Eight quaternions (components in memory order) → 32 numbers at `out`, as 128-bit pieces.
#[inline]
#[target_feature(enable = "avx512f")]
fn store4x8(out: &mut [f64], c: [__m512d; 4]) {
    assert!(out.len() >= 32);
    let (even, odd) = pairs(c);
    let o = out.as_mut_ptr();
    // SAFETY: item k's four numbers are o[4k..4k + 4], k < 8 (asserted).
    unsafe {
        macro_rules! piece {
            ($j:literal) => {
                _mm_storeu_pd(o.add(8 * $j), _mm512_extractf64x2_pd::<$j>(even[0]));
                _mm_storeu_pd(o.add(8 * $j + 2), _mm512_extractf64x2_pd::<$j>(even[1]));
                _mm_storeu_pd(o.add(8 * $j + 4), _mm512_extractf64x2_pd::<$j>(odd[0]));
                _mm_storeu_pd(o.add(8 * $j + 6), _mm512_extractf64x2_pd::<$j>(odd[1]));
            };
        }
        piece!(0);
        piece!(1);
        piece!(2);
        piece!(3);
    }
}

/// Eight quaternions (components in memory order) → their 32 numbers as four registers of
/// eight, in memory order.
#[inline]
#[target_feature(enable = "avx512f")]
fn lines4x8(c: [__m512d; 4]) -> [__m512d; 4] {
    let (even, odd) = pairs(c);
    // p: pieces 0, 1 of even[0] and of even[1]; then lines of items (0, 1) and (2, 3).
    let p = _mm512_shuffle_f64x2::<0x44>(even[0], even[1]);
    let q = _mm512_shuffle_f64x2::<0x44>(odd[0], odd[1]);
    let r = _mm512_shuffle_f64x2::<0xee>(even[0], even[1]);
    let s = _mm512_shuffle_f64x2::<0xee>(odd[0], odd[1]);
    [
        _mm512_shuffle_f64x2::<0x88>(p, q),
        _mm512_shuffle_f64x2::<0xdd>(p, q),
        _mm512_shuffle_f64x2::<0x88>(r, s),
        _mm512_shuffle_f64x2::<0xdd>(r, s),
    ]
}

/// An output written in whole 64-byte lines with non-temporal stores, whatever its alignment:
/// blocks of numbers arrive as registers of eight, each line is spliced from two consecutive
/// registers, and the last `skew` numbers of a block wait in `carry` for the next one. The
/// line that holds `output[0]` starts before the output, so numbers 0-7 are stored normally.
struct Lines {
    /// The output's offset, in numbers, from the line it starts in.
    skew: usize,
    /// Index of `permutex2var` taking numbers skew.. of a line-aligned view of two registers.
    splice: __m512i,
    carry: __m512d,
}

impl Lines {
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn new(output: &[f64]) -> Lines {
        let skew = (output.as_ptr() as usize / 8) % 8;
        let lanes = _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0);
        let splice = _mm512_add_epi64(lanes, _mm512_set1_epi64(8 - skew as i64));
        Lines { skew, splice, carry: _mm512_setzero_pd() }
    }

    /// `regs` are the numbers output[at..at + 8W] (`at` a multiple of 8, the blocks in order).
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn put<const W: usize>(&mut self, output: &mut [f64], at: usize, regs: [__m512d; W]) {
        assert!(at.is_multiple_of(8) && at + 8 * W <= output.len());
        let o = output.as_mut_ptr();
        let mut prev = self.carry;
        for (j, cur) in regs.into_iter().enumerate() {
            let k = at + 8 * j;
            if k == 0 {
                // SAFETY: the output has at least 8 numbers (asserted).
                unsafe { _mm512_storeu_pd(o, cur) };
            } else {
                let line = _mm512_permutex2var_pd(prev, self.splice, cur);
                // SAFETY: o + k - skew is 64-byte aligned, and its 8 numbers are
                // output[k - skew..k + 8 - skew], within the output as 8 ≤ k ≤ len - 8.
                unsafe { _mm512_stream_pd(o.wrapping_add(k - self.skew), line) };
            }
            prev = cur;
        }
        self.carry = prev;
    }

    /// Before the scalar code rewrites items of the block that ends at `end`: its last numbers,
    /// still in `carry`, are stored normally; [`Lines::reload`] then takes them back.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn settle(&self, output: &mut [f64], end: usize) {
        let last = &mut output[end - 8..end];
        // SAFETY: `last` has 8 numbers.
        unsafe { _mm512_storeu_pd(last.as_mut_ptr(), self.carry) };
    }

    #[inline]
    #[target_feature(enable = "avx512f")]
    fn reload(&mut self, output: &[f64], end: usize) {
        let last = &output[end - 8..end];
        // SAFETY: `last` has 8 numbers.
        self.carry = unsafe { _mm512_loadu_pd(last.as_ptr()) };
    }

    /// After the last block (ending at `end`): its last numbers, then a fence, so that every
    /// streamed store is visible before the batch is handed to another thread.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn finish(&self, output: &mut [f64], end: usize) {
        if end > 0 {
            self.settle(output, end);
        }
        _mm_sfence();
    }
}

/// The prefetch of the `len` numbers from `at`, if they are in `data`.
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) fn prefetch(data: &[f64], at: usize, len: usize) {
    if at + len <= data.len() {
        let p = data[at..].as_ptr();
        for line in (0..len).step_by(8) {
            // SAFETY: in bounds (checked above); a prefetch never faults anyway.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.add(line).cast()) };
        }
    }
}

/// Validated matrix → quaternion in `layout`, eight items at a time, with non-temporal stores
/// when `stream`; returns how many items it did (whole groups of eight). The caller checked
/// that the CPU has AVX-512 F and DQ.
#[target_feature(enable = "avx2,fma,avx512f,avx512dq")]
#[allow(clippy::too_many_arguments)]
pub(super) fn matrix_to_quaternion(
    _: Avx512,
    input: &[f64],
    output: &mut [f64],
    layout: Layout,
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
    stream: bool,
) -> Result<usize> {
    let groups = (input.len() / 9).min(output.len() / 4) / 8;
    let mut lines = stream.then(|| Lines::new(output));
    let tol = opts.matrix.tolerance;
    let to = Representation::Quaternion(layout);
    for g in 0..groups {
        // The hardware prefetcher alone leaves the loads exposed behind this much arithmetic.
        prefetch(input, 72 * (g + PREFETCH_GROUPS), 72);
        let (q, ok) = shepperd_lanes(load9x8(&input[72 * g..72 * g + 72]), tol);
        let c = in_layout(q, layout);
        match &mut lines {
            None => store4x8(&mut output[32 * g..32 * g + 32], c),
            Some(lines) => lines.put(output, 32 * g, lines4x8(c)),
        }
        let slow = !u32::from(ok) & 0xff;
        if slow != 0 {
            // By the scalar code; where the output streams, the group's pending numbers are
            // stored first and read back after, so that the next line carries its answers.
            let end = 32 * g + 32;
            if let Some(lines) = &lines {
                lines.settle(output, end);
            }
            let group = (8 * g, 8, slow, 0);
            finish_group(Representation::Matrix, to, input, output, group, base, opts, locks)?;
            if let Some(lines) = &mut lines {
                lines.reload(output, end);
            }
        }
    }
    if let Some(lines) = &lines {
        lines.finish(output, 32 * groups);
    }
    Ok(groups * 8)
}

/// Quaternion in `layout` → matrix with non-temporal stores, eight items at a time: each half
/// of four is computed by the four-lane code into a buffer of 72 numbers in L1, which then goes
/// out as whole lines. Returns how many items it did (whole groups of eight). The caller
/// checked that the CPU has AVX-512 F and DQ.
#[target_feature(enable = "avx2,fma,avx512f,avx512dq")]
pub(super) fn quaternion_to_matrix_streamed(
    _: Avx512,
    input: &[f64],
    output: &mut [f64],
    layout: Layout,
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<usize> {
    let groups = (input.len() / 4).min(output.len() / 9) / 8;
    let mut lines = Lines::new(output);
    let mut staged = [0.0_f64; 72];
    let from = Representation::Quaternion(layout);
    for g in 0..groups {
        prefetch(input, 32 * (g + PREFETCH_GROUPS), 32);
        let mut slow = 0;
        for h in 0..2 {
            let (m, ok) = matrix_of_quaternion_lanes(load4(&input[32 * g + 16 * h..], layout));
            avx2::store9(&mut staged[36 * h..], m);
            slow |= (!F64x4::mask_bits(ok) & 0xf) << (4 * h);
        }
        // SAFETY: staged has 72 numbers.
        let regs: [__m512d; 9] =
            std::array::from_fn(|j| unsafe { _mm512_loadu_pd(staged[8 * j..].as_ptr()) });
        lines.put(output, 72 * g, regs);
        if slow != 0 {
            // As in `matrix_to_quaternion`.
            let end = 72 * g + 72;
            lines.settle(output, end);
            let group = (8 * g, 8, slow, 0);
            finish_group(from, Representation::Matrix, input, output, group, base, opts, locks)?;
            lines.reload(output, end);
        }
    }
    lines.finish(output, 72 * groups);
    Ok(groups * 8)
}

/// Validated matrix → Euler angles and quaternion → Euler angles, eight items at a time: the
/// matrices are loaded as by `avx512::matrix_to_quaternion`, the quaternions by halves of four
/// with the AVX2 code, then [`shepperd_lanes`] and [`euler_angles`] run on eight AVX-512 lanes.
/// Returns how many items it did (whole groups of eight).
#[target_feature(enable = "avx2,fma,avx512f,avx512dq")]
#[allow(clippy::too_many_arguments)]
pub(super) fn euler(
    t: Avx512,
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<usize> {
    let (wi, wo) = (from.width(), to.width());
    let n = input.len() / wi;
    let join = |lo: F64x4, hi: F64x4| {
        F64x8(_mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo.raw()), hi.raw()))
    };
    for g in 0..n / 8 {
        // The hardware prefetcher alone leaves the loads exposed behind this much arithmetic.
        prefetch(input, 8 * wi * (g + PREFETCH_GROUPS), 8 * wi);
        let inp =
            [&input[8 * g * wi..(8 * g + 4) * wi], &input[(8 * g + 4) * wi..(8 * g + 8) * wi]];
        let (q, slow): ([F64x8; 4], u32) = match from {
            Representation::Matrix => {
                let m = load9x8(&input[72 * g..72 * g + 72]);
                let (q, ok) = shepperd_lanes(m, opts.matrix.tolerance);
                (q, u32::from(!ok))
            }
            Representation::Quaternion(layout) => {
                let ((lo, ok_lo), (hi, ok_hi)) =
                    (scale_lanes(load4(inp[0], layout)), scale_lanes(load4(inp[1], layout)));
                let ok = F64x4::mask_bits(ok_lo) | F64x4::mask_bits(ok_hi) << 4;
                (std::array::from_fn(|c| join(lo[c], hi[c])), !ok & 0xff)
            }
            _ => unreachable!("checked by the caller"),
        };
        let halves = |a: F64x8| {
            let t = t.avx2();
            [_mm512_castpd512_pd256(a.0), _mm512_extractf64x4_pd::<1>(a.0)]
                .map(|h| F64x4::from_raw(t, h))
        };
        let (lo_out, hi_out) = output[8 * g * wo..(8 * g + 8) * wo].split_at_mut(4 * wo);
        let Representation::Euler(seq) = to else { unreachable!("checked by the caller") };
        let (angles, locked) = euler_angles(q, seq);
        let angles = if opts.degrees { angles.map(|a| a.mul(a.splat(DEGREES))) } else { angles };
        let [a, b, c] = angles.map(halves);
        store3(lo_out, [a[0], b[0], c[0]]);
        store3(hi_out, [a[1], b[1], c[1]]);
        let lock = u32::from(locked);
        finish_group(from, to, input, output, (8 * g, 8, slow, lock), base, opts, locks)?;
    }
    Ok(n / 8 * 8)
}
