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
use crate::matrix::{matrix_of_quaternion_lanes, shepperd_lanes};
use crate::quaternion::Layout;

use super::{ConvertOptions, Representation, avx2};

/// How many groups of eight ahead the eight-lane loops prefetch their input.
pub(super) const PREFETCH_GROUPS: usize = 4;

/// Eight matrices (72 numbers from `p`) → nine component vectors, item k in lane k.
#[inline]
#[target_feature(enable = "avx512f")]
pub(super) fn load9x8(p: &[f64]) -> [__m512d; 9] {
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
        [c0, c1, c2, c3, c4, c5, c6, c7, c8]
    }
}

/// The four output components in memory order (w, x, y, z or x, y, z, w).
#[inline]
#[target_feature(enable = "avx512f")]
fn in_layout(q: [__m512d; 4], layout: Layout) -> [__m512d; 4] {
    let [w, x, y, z] = q;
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
#[target_feature(enable = "avx2,avx512f,avx512dq")]
#[allow(clippy::too_many_arguments)]
pub(super) fn matrix_to_quaternion(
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
            avx2::finish_group(
                Representation::Matrix,
                to,
                input,
                output,
                group,
                base,
                opts,
                locks,
            )?;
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
#[target_feature(enable = "avx2,avx512f,avx512dq")]
pub(super) fn quaternion_to_matrix_streamed(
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
            let (m, ok) =
                matrix_of_quaternion_lanes(avx2::load4(&input[32 * g + 16 * h..], layout));
            avx2::store9(&mut staged[36 * h..], m);
            slow |= (!_mm256_movemask_pd(ok) as u32 & 0xf) << (4 * h);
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
            avx2::finish_group(
                from,
                Representation::Matrix,
                input,
                output,
                group,
                base,
                opts,
                locks,
            )?;
            lines.reload(output, end);
        }
    }
    lines.finish(output, 72 * groups);
    Ok(groups * 8)
}
