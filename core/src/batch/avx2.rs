//! Fused AVX2 paths: the interleaved wire data is read and written directly, four items per
//! step, transposed in registers (128-bit pair loads + unpacks), so nothing goes through a
//! structure-of-arrays buffer and every number is loaded and stored once.
//!
//! The arithmetic is that of [`super::kernels`] operation for operation (same formulas, same
//! order of additions, separate multiplies and adds: intrinsics are never contracted into
//! FMAs), so a lane gives the bits of the single operation. A lane the kernel would mark slow
//! (validation failed, non-finite, out-of-range magnitude) is recomputed, in item order, by the
//! scalar code of [`super::item`], which also words the error; items past the last whole group
//! of four are done there too. Branch-free decisions (Shepperd's case, the canonical sign) are
//! blends.
//!
//! Used for validated matrix → quaternion, quaternion → matrix, quaternion → quaternion (both
//! layouts), quaternion or validated matrix → Euler angles (the Euler code is generic over
//! [`crate::lanes::Lane`], so here it is the single operation's own function on lanes) and
//! rotate vectors; every other conversion keeps the chunked SoA path.

use std::arch::x86_64::*;

use crate::error::Result;
use crate::euler::{EulerSequence, euler_angles};
use crate::lanes::{Lane, finite};
use crate::matrix::{matrix_of_quaternion_lanes, shepperd_lanes};
use crate::quaternion::Layout;

use super::{ConvertOptions, Representation, avx512, convert_items, item, item_error};

type V = __m256d;

/// `f64::to_degrees` is the product with the rounded 180/π; so is every lane's.
const DEGREES: f64 = 180.0 / std::f64::consts::PI;

/// 2^1023: a finite m has exponent ≤ 1022 iff m < 2^1023.
const P1023: f64 = f64::from_bits(2046 << 52);

/// 2^1001 and 2^-1000: a normal m has exponent in [-1000, 1000] iff 2^-1000 ≤ m < 2^1001.
const P1001: f64 = f64::from_bits(2024 << 52);
const PM1000: f64 = f64::from_bits(23 << 52);

/// `Rotation::scaled` on four lanes (q·2^-e, exact); the mask of the lanes it is exact for
/// (finite, max|qᵢ| in [2^-1022, 2^1023)). Other lanes are left to the scalar code.
#[inline]
#[target_feature(enable = "avx2")]
fn scale(q: [V; 4]) -> ([V; 4], V) {
    let [a, b, c, d] = q;
    let fin = V::and(V::and(finite(a), finite(b)), V::and(finite(c), finite(d)));
    let m = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    let ok = V::and(fin, V::and(m.ge(V::splat(f64::MIN_POSITIVE)), m.lt(V::splat(P1023))));
    let s = m.pow2_neg_exponent(ok);
    (q.map(|x| x.mul(s)), ok)
}

/// `Rotation::new` on four lanes: [`scale`], then over the norm; the same mask.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn normalize(q: [V; 4]) -> ([V; 4], V) {
    let ([pa, pb, pc, pd], ok) = scale(q);
    let norm = pa.mul(pa).add(pb.mul(pb)).add(pc.mul(pc)).add(pd.mul(pd)).sqrt();
    ([pa.div(norm), pb.div(norm), pc.div(norm), pd.div(norm)], ok)
}

/// Validated matrix → canonical quaternion on four lanes: [`shepperd_lanes`], the code the
/// eight-lane path runs too.
#[inline]
#[target_feature(enable = "avx2")]
fn matrix_to_quaternion(r: [V; 9], tol: f64) -> ([V; 4], V) {
    shepperd_lanes(r, tol)
}

/// Numbers `k`, `k + 1` of four items of `W` numbers each, as two lane vectors (items in lane
/// order): a pair load per item, two unpacks.
#[inline]
#[target_feature(enable = "avx2")]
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
    (_mm256_unpacklo_pd(ac, bd), _mm256_unpackhi_pd(ac, bd))
}

/// The inverse of [`load_pair`]: numbers `k`, `k + 1` of four items from two lane vectors.
#[inline]
#[target_feature(enable = "avx2")]
fn store_pair<const W: usize>(p: &mut [f64], k: usize, a: V, b: V) {
    assert!(p.len() >= 4 * W && k + 2 <= W);
    let (ac, bd) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
    let p = p.as_mut_ptr();
    // SAFETY: as in load_pair.
    unsafe {
        _mm256_storeu2_m128d(p.add(2 * W + k), p.add(k), ac);
        _mm256_storeu2_m128d(p.add(3 * W + k), p.add(W + k), bd);
    }
}

/// Four interleaved matrices (36 numbers) → nine component vectors.
#[inline]
#[target_feature(enable = "avx2")]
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
#[target_feature(enable = "avx2")]
pub(super) fn store9(p: &mut [f64], c: [V; 9]) {
    store_pair::<9>(p, 0, c[0], c[1]);
    store_pair::<9>(p, 2, c[2], c[3]);
    store_pair::<9>(p, 4, c[4], c[5]);
    store_pair::<9>(p, 6, c[6], c[7]);
    store_pair::<9>(p, 7, c[7], c[8]);
}

/// Three component vectors → four interleaved triples (number 1 is written twice, the same).
#[inline]
#[target_feature(enable = "avx2")]
fn store3(p: &mut [f64], c: [V; 3]) {
    store_pair::<3>(p, 0, c[0], c[1]);
    store_pair::<3>(p, 1, c[1], c[2]);
}

/// Four interleaved quaternions in `layout` → w, x, y, z vectors.
#[inline]
#[target_feature(enable = "avx2")]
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
#[target_feature(enable = "avx2")]
fn store4(p: &mut [f64], q: [V; 4], layout: Layout) {
    let [w, x, y, z] = q;
    let c = match layout {
        Layout::Wxyz => [w, x, y, z],
        Layout::Xyzw => [x, y, z, w],
    };
    store_pair::<4>(p, 0, c[0], c[1]);
    store_pair::<4>(p, 2, c[2], c[3]);
}

/// The fused conversions this module has, for the CPU it runs on.
pub(super) fn has(from: Representation, to: Representation, opts: &ConvertOptions) -> bool {
    use Representation::{Euler, Matrix, Quaternion};
    let pair = matches!(
        (from, to),
        (Matrix, Quaternion(_) | Euler(_)) | (Quaternion(_), Matrix | Quaternion(_) | Euler(_))
    );
    let pair = pair && !(from == Matrix && opts.matrix.orthonormalize);
    pair && std::arch::is_x86_feature_detected!("avx2")
}

/// Euler angles of four lanes of unit quaternions into four interleaved triples: the very
/// function the single operation runs ([`crate::euler::euler_angles`]), on lanes; the mask
/// of the lanes in gimbal lock.
#[inline]
#[target_feature(enable = "avx2")]
fn store_euler(out: &mut [f64], q: [V; 4], seq: EulerSequence, degrees: bool) -> V {
    let (angles, lock) = euler_angles(q, seq);
    let angles = if degrees { angles.map(|a| a.mul(V::splat(DEGREES))) } else { angles };
    store3(out, angles);
    lock
}

/// `convert_block` for a pair [`has`] accepts (the caller checked it, AVX2 included).
/// `stream`: the whole batch's output (of which this is a piece) is of at least
/// [`super::STREAM_MIN_BYTES`].
#[allow(clippy::too_many_arguments)]
pub(super) fn convert(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
    stream: bool,
) -> Result<()> {
    convert_lanes(from, to, input, output, base, opts, locks, has_avx512(), Some(stream))
}

/// AVX-512 F and DQ, which matrix → quaternion and the Euler conversions use for eight lanes
/// at a time.
pub(super) fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512dq")
}

/// [`convert`], with the eight-lane paths only when `wide`, and non-temporal stores where they
/// have them when `stream`, or by the output's size when `None` (tests run every path).
#[allow(clippy::too_many_arguments)]
pub(super) fn convert_lanes(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
    wide: bool,
    stream: Option<bool>,
) -> Result<()> {
    assert!(has(from, to, opts));
    let mut done = 0;
    use Representation::{Euler, Matrix, Quaternion};
    let eight =
        matches!((from, to), (Matrix, Quaternion(_) | Euler(_)) | (Quaternion(_), Euler(_)));
    let stream = stream.unwrap_or(output.len() * 8 >= super::STREAM_MIN_BYTES);
    let wide = wide && has_avx512();
    // SAFETY (every call below): the CPU has AVX-512 F and DQ (`wide`), hence AVX2.
    if let (true, Matrix, Quaternion(layout)) = (wide, from, to) {
        done = unsafe {
            avx512::matrix_to_quaternion(input, output, layout, base, opts, locks, stream)?
        };
    } else if let (true, Quaternion(layout), Matrix) = (wide && stream, from, to) {
        done = unsafe {
            avx512::quaternion_to_matrix_streamed(input, output, layout, base, opts, locks)?
        };
    } else if wide && eight {
        // SAFETY: as above.
        done = unsafe { wide_avx512(from, to, input, output, base, opts, locks)? };
    }
    let (wi, wo) = (from.width(), to.width());
    let (input, output) = (&input[done * wi..], &mut output[done * wo..]);
    // SAFETY: `has` checked that the CPU has AVX2.
    unsafe { convert_avx2(from, to, input, output, base + done, opts, locks) }
}

/// The lanes of `slow` by the scalar code and the other lanes of `lock` into `locks`, in lane
/// order (so that the gimbal-lock indices stay ascending); `first` is the group's first item.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn finish_group(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    (first, lanes, slow, lock): (usize, usize, u32, u32),
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    let lock = lock & !slow;
    if (slow | lock) == 0 {
        return Ok(());
    }
    finish_lanes(from, to, input, output, (first, lanes, slow, lock), base, opts, locks)
}

// Rare (a slow lane or gimbal lock) and large: kept out of the loops that call it, where
// inlined it cost matrix → quaternion a nanosecond per item in L1 (register pressure).
#[cold]
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn finish_lanes(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    (first, lanes, slow, lock): (usize, usize, u32, u32),
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    for l in 0..lanes {
        let i = first + l;
        if slow & (1 << l) != 0 {
            convert_items(from, to, input, output, i..i + 1, base, opts, locks)?;
        } else if lock & (1 << l) != 0 {
            locks.push(base + i);
        }
    }
    Ok(())
}

/// Validated matrix → Euler angles and quaternion → Euler angles, eight items at a time: the
/// matrices are loaded as by `avx512::matrix_to_quaternion`, the quaternions by halves of four
/// with the AVX2 code, then [`shepperd_lanes`] and [`euler_angles`] run on eight AVX-512 lanes.
/// Returns how many items it did (whole groups of eight).
#[target_feature(enable = "avx2,avx512f,avx512dq")]
fn wide_avx512(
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
    let join = |lo: V, hi: V| _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo), hi);
    for g in 0..n / 8 {
        // The hardware prefetcher alone leaves the loads exposed behind this much arithmetic.
        avx512::prefetch(input, 8 * wi * (g + avx512::PREFETCH_GROUPS), 8 * wi);
        let inp =
            [&input[8 * g * wi..(8 * g + 4) * wi], &input[(8 * g + 4) * wi..(8 * g + 8) * wi]];
        let (q, slow): ([__m512d; 4], u32) = match from {
            Representation::Matrix => {
                let m = avx512::load9x8(&input[72 * g..72 * g + 72]);
                let (q, ok) = shepperd_lanes(m, opts.matrix.tolerance);
                (q, u32::from(!ok))
            }
            Representation::Quaternion(layout) => {
                let ((lo, ok_lo), (hi, ok_hi)) =
                    (scale(load4(inp[0], layout)), scale(load4(inp[1], layout)));
                let ok = _mm256_movemask_pd(ok_lo) as u32 | (_mm256_movemask_pd(ok_hi) as u32) << 4;
                (std::array::from_fn(|c| join(lo[c], hi[c])), !ok & 0xff)
            }
            _ => unreachable!("checked by the caller"),
        };
        let halves = |a: __m512d| [_mm512_castpd512_pd256(a), _mm512_extractf64x4_pd::<1>(a)];
        let (lo_out, hi_out) = output[8 * g * wo..(8 * g + 8) * wo].split_at_mut(4 * wo);
        let Representation::Euler(seq) = to else { unreachable!("checked by the caller") };
        let (angles, locked) = euler_angles(q, seq);
        let angles = if opts.degrees {
            angles.map(|a| _mm512_mul_pd(a, _mm512_set1_pd(DEGREES)))
        } else {
            angles
        };
        let [a, b, c] = angles.map(halves);
        store3(lo_out, [a[0], b[0], c[0]]);
        store3(hi_out, [a[1], b[1], c[1]]);
        let lock = u32::from(locked);
        finish_group(from, to, input, output, (8 * g, 8, slow, lock), base, opts, locks)?;
    }
    Ok(n / 8 * 8)
}

#[target_feature(enable = "avx2")]
fn convert_avx2(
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
    let none = _mm256_setzero_pd();
    for g in 0..n / 4 {
        let inp = &input[4 * wi * g..4 * wi * (g + 1)];
        let out = &mut output[4 * wo * g..4 * wo * (g + 1)];
        let (ok, lock) = match (from, to) {
            (Representation::Matrix, Representation::Quaternion(layout)) => {
                let (q, ok) = matrix_to_quaternion(load9(inp), opts.matrix.tolerance);
                store4(out, q, layout);
                (ok, none)
            }
            (Representation::Matrix, Representation::Euler(seq)) => {
                let (q, ok) = matrix_to_quaternion(load9(inp), opts.matrix.tolerance);
                (ok, store_euler(out, q, seq, opts.degrees))
            }
            (Representation::Quaternion(layout), Representation::Matrix) => {
                let (m, ok) = matrix_of_quaternion_lanes(load4(inp, layout));
                store9(out, m);
                (ok, none)
            }
            (Representation::Quaternion(a), Representation::Quaternion(b)) => {
                let (q, ok) = normalize(load4(inp, a));
                store4(out, q, b);
                (ok, none)
            }
            (Representation::Quaternion(layout), Representation::Euler(seq)) => {
                let (q, ok) = scale(load4(inp, layout));
                (ok, store_euler(out, q, seq, opts.degrees))
            }
            _ => unreachable!("checked by has()"),
        };
        let slow = !_mm256_movemask_pd(ok) as u32 & 0xf;
        let group = (4 * g, 4, slow, _mm256_movemask_pd(lock) as u32);
        finish_group(from, to, input, output, group, base, opts, locks)?;
    }
    convert_items(from, to, input, output, n / 4 * 4..n, base, opts, locks)
}

/// `kernels::rotate` on four lanes: R(q) v for unit q, v scaled by 2^-e; the mask of the lanes
/// it is exact for (v finite, max|vᵢ| in [2^-1000, 2^1001), a finite result).
#[inline]
#[target_feature(enable = "avx2")]
fn rotate_lanes(q: [V; 4], v: [V; 3]) -> ([V; 3], V) {
    let [w, x, y, z] = q;
    let fin = V::and(V::and(finite(v[0]), finite(v[1])), finite(v[2]));
    let m = _mm256_setzero_pd().max(v[0].abs()).max(v[1].abs()).max(v[2].abs());
    let mut ok = V::and(fin, V::and(m.ge(V::splat(PM1000)), m.lt(V::splat(P1001))));
    let down = m.pow2_neg_exponent(ok);
    // 2^e: the exponent bits of m alone.
    let up = V::select(ok, _mm256_and_pd(m, V::splat(f64::INFINITY)), V::splat(1.0));
    let p = v.map(|c| c.mul(down));
    let u = [x, y, z];
    let two = V::splat(2.0);
    let t = [
        two.mul(u[1].mul(p[2]).sub(u[2].mul(p[1]))),
        two.mul(u[2].mul(p[0]).sub(u[0].mul(p[2]))),
        two.mul(u[0].mul(p[1]).sub(u[1].mul(p[0]))),
    ];
    let ut = [
        u[1].mul(t[2]).sub(u[2].mul(t[1])),
        u[2].mul(t[0]).sub(u[0].mul(t[2])),
        u[0].mul(t[1]).sub(u[1].mul(t[0])),
    ];
    let r = [0, 1, 2].map(|k| p[k].add(w.mul(t[k])).add(ut[k]).mul(up));
    ok = V::and(ok, V::and(V::and(finite(r[0]), finite(r[1])), finite(r[2])));
    (r, ok)
}

/// `rotate_block` on AVX2 (the caller checked it): N quaternions with N vectors, or one of
/// either (broadcast) with N of the other.
pub(super) fn rotate(
    quaternions: &[f64],
    nq: usize,
    layout: Layout,
    vectors: &[f64],
    nv: usize,
    output: &mut [f64],
    base: usize,
) -> Result<()> {
    assert!(std::arch::is_x86_feature_detected!("avx2"));
    // SAFETY: the CPU has AVX2, asserted just above.
    unsafe { rotate_avx2(quaternions, nq, layout, vectors, nv, output, base) }
}

#[target_feature(enable = "avx2")]
fn rotate_avx2(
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
        let c = super::operand(quaternions, 4, nq, g);
        let qi = layout.read([c[0], c[1], c[2], c[3]]);
        let r = item::rotate_item(qi, super::operand(vectors, 3, nv, g))
            .map_err(|(e, field)| item_error(g, e, field))?;
        output[3 * i..3 * i + 3].copy_from_slice(&r);
        Ok(())
    };
    // A broadcast operand, in lanes once.
    let one_q = (nq == 1).then(|| {
        let c = layout.read([quaternions[0], quaternions[1], quaternions[2], quaternions[3]]);
        normalize(c.to_wxyz().map(V::splat))
    });
    let one_v = (nv == 1).then(|| [vectors[0], vectors[1], vectors[2]].map(V::splat));
    for k in 0..n / 4 {
        let i = 4 * k;
        let (q, okq) = match one_q {
            Some(q) => q,
            None => normalize(load4(&quaternions[4 * (base + i)..4 * (base + i + 4)], layout)),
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
        let slow = !_mm256_movemask_pd(V::and(ok, okq)) & 0xf;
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
