//! The batch engine: N rotations converted between any two representations, N vectors rotated,
//! N quaternion products, at the speed memory allows.
//!
//! The wire carries items interleaved (`[w, x, y, z, w, x, y, z, …]`, nine numbers per
//! matrix). Work is done in chunks of [`CHUNK`] items that fit in L1/L2: a chunk is transposed
//! into a structure of arrays — a faer `MatMut` over our own stack buffer, one column per
//! component (`MatMut::from_column_major_slice_mut`) — so the kernels of [`kernels`] run
//! straight down contiguous columns and vectorise; the result is transposed back into the
//! interleaved output. Memory: the input, the output and O(CHUNK) per thread.
//!
//! On AVX2 CPUs (with FMA) the hot conversions (validated matrix ↔ quaternion, quaternion →
//! quaternion, to Euler angles, rotate vectors) skip the chunk buffers: `x86` reads four or
//! eight interleaved items, transposes them in registers, computes with the same arithmetic
//! and writes them back (docs/performance.md). Which code runs is a [`SimdLevel`], detected once;
//! every level gives the same bits.
//!
//! Every item gives exactly the answer of the single operation (`from_X`, `to_Y`, or
//! `to_Y(from_X(…))`; for a quaternion into Euler angles or a matrix, the `to_euler` and
//! `to_matrix` operations, which do not normalise first; `rotate_vector`, `multiply`), bit
//! for bit: the kernels repeat the scalar arithmetic, and hand anything unusual to the scalar
//! code ([`item`]). The first bad item stops the batch; the error names its index
//! ("item 17: …").
//!
//! Batches of at least [`PAR_MIN_ITEMS`] items are split across the rayon pool; smaller ones run
//! on the calling thread. The threshold was chosen by `benches/batch.rs` (docs/performance.md).

mod item;
mod kernels;
pub mod more;
#[cfg(target_arch = "x86_64")]
mod x86;
#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{fma, fused};

use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{MatMut, MatRef};
use rayon::prelude::*;

use crate::error::{Error, ErrorCode, Result};
use crate::euler::EulerSequence;
use crate::lanes::Lane;
use crate::matrix::MatrixOptions;
use crate::quaternion::{Layout, Quaternion};
use crate::rotation::Rotation;

/// Items per chunk: 256 items × (9 + 4 + 9) columns × 8 bytes = 45 KiB of scratch per thread.
pub const CHUNK: usize = 256;

/// Batches with at least this many items are split across cores (see docs/performance.md).
pub const PAR_MIN_ITEMS: usize = 1 << 15;

/// Outputs of at least this many bytes are written with non-temporal stores where a fused
/// eight-lane path has them (validated matrix → quaternion, quaternion → matrix): far beyond
/// the caches, an ordinary store first reads the line it is about to overwrite. Measured in
/// docs/performance.md: at 10⁶ items (a 32 MB output) the data-movement floor drops from 5.6
/// to 3.9 ns per item with them, at 10⁵ (3.2 MB) the two are even, and at 10³ streaming is
/// slower, as the output would have stayed in L1 for its reader.
pub const STREAM_MIN_BYTES: usize = 4 << 20;

/// A rotation representation of the batch family, with its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Representation {
    /// 4 numbers in the given order.
    Quaternion(Layout),
    /// 9 numbers, row-major.
    Matrix,
    /// 4 numbers: the axis x, y, z, then the angle.
    AxisAngle,
    /// 3 numbers: axis · angle.
    RotationVector,
    /// 3 angles in sequence order.
    Euler(EulerSequence),
    /// 3 modified Rodrigues parameters.
    Mrp,
}

impl Representation {
    /// Numbers per item.
    #[must_use]
    pub const fn width(self) -> usize {
        match self {
            Representation::Quaternion(_) | Representation::AxisAngle => 4,
            Representation::Matrix => 9,
            Representation::RotationVector | Representation::Euler(_) | Representation::Mrp => 3,
        }
    }
}

/// The options of `convert` that concern single items.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ConvertOptions {
    /// Angles (Euler, axis-angle, rotation vector) are read and written in degrees.
    pub degrees: bool,
    /// How matrices are accepted (`tolerance`, `orthonormalize`).
    pub matrix: MatrixOptions,
}

/// The result of [`convert`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Converted {
    /// `width(to)` numbers per item, interleaved.
    pub data: Vec<f64>,
    /// The indices of the items whose Euler angles are in gimbal lock (ascending).
    pub gimbal_lock: Vec<usize>,
}

/// The message names the item for people; `item` carries it for programs.
fn item_error(i: usize, e: Error, field: &str) -> Error {
    let err = Error::new(e.code, format!("item {i}: {}", e.message)).item(i);
    if field.is_empty() { err } else { err.at(field) }
}

fn shape(field: &str, len: usize, width: usize) -> Result<usize> {
    if len.is_multiple_of(width) {
        return Ok(len / width);
    }
    Err(Error::new(
        ErrorCode::ShapeMismatch,
        format!(
            "{len} numbers are not a whole number of items of {width}: item {} is incomplete",
            len / width
        ),
    )
    .at(field))
}

/// The instruction set a batch runs on. Every level gives every item the single operation's
/// bits; a level only changes the speed. [`SimdLevel::detected`] is what the batch functions
/// use; the `_at` functions take a level, capped at the detected one, so that tests and
/// benchmarks can run each (the portable code included, on any CPU).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// Plain f64 code for the baseline target (the only level off x86-64).
    Portable,
    /// Four lanes of AVX2 (with FMA, for exact products).
    Avx2,
    /// Eight lanes of AVX-512 F and DQ where a conversion has them, AVX2 elsewhere.
    Avx512,
}

impl SimdLevel {
    /// Every level, lowest first: what tests and benchmarks run each batch function at.
    pub const ALL: [SimdLevel; 3] = [SimdLevel::Portable, SimdLevel::Avx2, SimdLevel::Avx512];

    /// The highest level this CPU runs (detected once).
    #[must_use]
    pub fn detected() -> SimdLevel {
        #[cfg(target_arch = "x86_64")]
        return x86::detected();
        #[cfg(not(target_arch = "x86_64"))]
        SimdLevel::Portable
    }

    /// Whether this CPU runs the level (else the `_at` functions run the detected one).
    #[must_use]
    pub fn is_available(self) -> bool {
        self <= SimdLevel::detected()
    }
}

/// Column slices of a SoA chunk (faer views over our own buffers, column-major, no padding).
#[inline(always)]
fn cols<const W: usize>(m: MatRef<'_, f64>) -> [&[f64]; W] {
    let m = m.try_as_col_major().expect("column-major chunk");
    std::array::from_fn(|j| m.col(j).try_as_col_major().expect("contiguous column").as_slice())
}

#[inline(always)]
fn cols_mut<const W: usize>(m: MatMut<'_, f64>) -> [&mut [f64]; W] {
    let mut rest = Some(m);
    std::array::from_fn(|_| {
        let m = rest.take().expect("enough columns");
        let (head, tail) = m.split_at_col_mut(1);
        rest = Some(tail);
        head.col_mut(0).try_as_col_major_mut().expect("contiguous column").as_slice_mut()
    })
}

/// Interleaved items (`W` numbers each) → SoA columns; `perm[j]` is the column of number j.
#[inline(always)]
fn load<const W: usize>(src: &[f64], dst: MatMut<'_, f64>, perm: [usize; W]) {
    let n = src.len() / W;
    let mut c = cols_mut::<W>(dst).map(Some);
    let c: [&mut [f64]; W] = perm.map(|p| c[p].take().expect("a permutation"));
    for j in 0..W {
        // A strided gather per column: each pass is a simple loop LLVM unrolls.
        let col = &mut c[j][..n];
        for (x, item) in col.iter_mut().zip(src.chunks_exact(W)) {
            *x = item[j];
        }
    }
}

/// SoA columns → interleaved items; number j of each item comes from column `perm[j]`.
#[inline(always)]
fn store<const W: usize>(src: MatRef<'_, f64>, dst: &mut [f64], perm: [usize; W]) {
    let c = cols::<W>(src);
    let c: [&[f64]; W] = perm.map(|p| c[p]);
    let n = dst.len() / W;
    for j in 0..W {
        let col = &c[j][..n];
        for (item, x) in dst.chunks_exact_mut(W).zip(col) {
            item[j] = *x;
        }
    }
}

/// Column of each number of a quaternion item in `layout`, in the SoA order w, x, y, z.
const fn quaternion_perm(layout: Layout) -> [usize; 4] {
    match layout {
        Layout::Wxyz => [0, 1, 2, 3],
        Layout::Xyzw => [1, 2, 3, 0],
    }
}

const IDENTITY9: [usize; 9] = [0, 1, 2, 3, 4, 5, 6, 7, 8];

fn rotation_at(q: [&[f64]; 4], i: usize) -> Rotation {
    Rotation::from_unit_unchecked(Quaternion::from_wxyz(q[0][i], q[1][i], q[2][i], q[3][i]))
}

fn set_q(q: &mut [&mut [f64]; 4], i: usize, r: Quaternion) {
    q[0][i] = r.w;
    q[1][i] = r.x;
    q[2][i] = r.y;
    q[3][i] = r.z;
}

/// The given items by the scalar code ([`item::convert_item`]), in order: the first bad one's error wins; Euler
/// outputs in gimbal lock are added to `locks`.
#[allow(clippy::too_many_arguments)]
pub(super) fn convert_items(
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    items: impl Iterator<Item = usize>,
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    let (wi, wo) = (from.width(), to.width());
    for i in items {
        let (c, o) = (&input[i * wi..(i + 1) * wi], &mut output[i * wo..(i + 1) * wo]);
        if item::convert_item(from, to, c, opts, o).map_err(|e| item_error(base + i, e, "data"))? {
            locks.push(base + i);
        }
    }
    Ok(())
}

/// The chunked SoA path of `convert`, its kernels on lanes of `L`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn convert_block<L: Lane>(
    t: L::Token,
    from: Representation,
    to: Representation,
    input: &[f64],
    output: &mut [f64],
    base: usize,
    opts: &ConvertOptions,
    locks: &mut Vec<usize>,
) -> Result<()> {
    let (wi, wo) = (from.width(), to.width());
    if let (Representation::Quaternion(_), Representation::Euler(_) | Representation::Matrix) =
        (from, to)
    {
        // The `to_euler` and `to_matrix` operations' own paths (no normalisation), item by
        // item (AVX2 CPUs take the fused paths of `avx2` instead).
        return convert_items(from, to, input, output, 0..input.len() / wi, base, opts, locks);
    }
    let mut in_buf = [0.0_f64; 9 * CHUNK];
    let mut q_buf = [0.0_f64; 4 * CHUNK];
    let mut out_buf = [0.0_f64; 9 * CHUNK];
    let mut slow = [false; CHUNK];
    for (k, (inp, out)) in input.chunks(CHUNK * wi).zip(output.chunks_mut(CHUNK * wo)).enumerate() {
        let n = inp.len() / wi;
        let start = base + k * CHUNK;
        let slow = &mut slow[..n];
        slow.fill(false);
        let mut q = MatMut::from_column_major_slice_mut(&mut q_buf[..4 * n], n, 4);
        // from_X: into unit quaternions, columns w, x, y, z.
        match from {
            Representation::Quaternion(layout) => {
                let mut r = MatMut::from_column_major_slice_mut(&mut in_buf[..4 * n], n, 4);
                load::<4>(inp, r.rb_mut(), quaternion_perm(layout));
                let (r, q) = (cols::<4>(r.rb()), cols_mut::<4>(q.rb_mut()));
                kernels::run::<L, _, 4, 4>(t, &kernels::Normalize, r, q, slow);
            }
            Representation::Matrix if !opts.matrix.orthonormalize => {
                let mut m = MatMut::from_column_major_slice_mut(&mut in_buf[..9 * n], n, 9);
                load::<9>(inp, m.rb_mut(), IDENTITY9);
                let k = kernels::MatrixToQuaternion { tolerance: opts.matrix.tolerance };
                kernels::run::<L, _, 9, 4>(
                    t,
                    &k,
                    cols::<9>(m.rb()),
                    cols_mut::<4>(q.rb_mut()),
                    slow,
                );
            }
            _ => slow.fill(true),
        }
        {
            let mut qc = cols_mut::<4>(q.rb_mut());
            for i in 0..n {
                if slow[i] {
                    let r = item::from_item(from, &inp[i * wi..(i + 1) * wi], opts)
                        .map_err(|e| item_error(start + i, e, "data"))?;
                    set_q(&mut qc, i, r.quaternion());
                }
            }
        }
        // to_Y.
        let qc = cols::<4>(q.rb());
        match to {
            Representation::Quaternion(layout) => store::<4>(q.rb(), out, quaternion_perm(layout)),
            Representation::Matrix => {
                let mut m = MatMut::from_column_major_slice_mut(&mut out_buf[..9 * n], n, 9);
                let none = &mut [false; CHUNK][..n];
                kernels::run::<L, _, 4, 9>(
                    t,
                    &kernels::UnitToMatrix,
                    qc,
                    cols_mut::<9>(m.rb_mut()),
                    none,
                );
                store::<9>(m.rb(), out, IDENTITY9);
            }
            _ => {
                for (i, o) in out.chunks_exact_mut(wo).enumerate() {
                    if item::to_item(to, rotation_at(qc, i), opts.degrees, o) {
                        locks.push(start + i);
                    }
                }
            }
        }
    }
    Ok(())
}

/// Splits `n` items into pieces for the pool, or one piece below [`PAR_MIN_ITEMS`].
fn piece_len(n: usize, parallel: bool) -> usize {
    let threads = rayon::current_num_threads();
    if !parallel || n < PAR_MIN_ITEMS || threads < 2 {
        return n.max(1);
    }
    // A few pieces per thread, whole chunks each, so that uneven items balance out.
    let pieces = 4 * threads;
    n.div_ceil(pieces).div_ceil(CHUNK) * CHUNK
}

/// Runs `block(output piece, index of its first item)` over pieces of the output, in parallel
/// when large; the error of the first bad item (lowest index) wins.
fn run_pieces<T: Send>(
    n: usize,
    parallel: bool,
    output: &mut [f64],
    width: usize,
    block: impl Fn(&mut [f64], usize) -> Result<T> + Sync,
) -> Result<Vec<T>> {
    let per = piece_len(n, parallel);
    if per >= n {
        return Ok(vec![block(output, 0)?]);
    }
    // Collected in order first: rayon's own Result collection may return any error, not the
    // first item's.
    let results: Vec<Result<T>> =
        output.par_chunks_mut(per * width).enumerate().map(|(k, o)| block(o, k * per)).collect();
    results.into_iter().collect()
}

/// Converts `data` (`from.width()` numbers per item) into `to`'s representation: per item
/// exactly `to_Y(from_X(item))`. The batch is split across cores when large.
///
/// ```
/// use versor_core::batch::{self, ConvertOptions, Representation};
/// use versor_core::{Layout, MatrixOptions, Rotation};
///
/// // Two quaternions (wxyz) to two row-major matrices, each bit for bit the single conversion.
/// let q = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
/// let from = Representation::Quaternion(Layout::Wxyz);
/// let out = batch::convert(from, Representation::Matrix, &q, &ConvertOptions::default())?;
/// assert_eq!(out.data.len(), 18);
/// let r = Rotation::from_matrix(&[[-1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
///     MatrixOptions::default())?;
/// let m = r.to_matrix();
/// assert_eq!(out.data[9..], m.concat()[..]);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn convert(
    from: Representation,
    to: Representation,
    data: &[f64],
    opts: &ConvertOptions,
) -> Result<Converted> {
    let n = shape("data", data.len(), from.width())?;
    let mut out = vec![0.0; n * to.width()];
    let gimbal_lock = convert_into(from, to, data, &mut out, opts, true)?;
    Ok(Converted { data: out, gimbal_lock })
}

/// As [`convert`], into a caller's buffer of `n · to.width()` numbers, optionally on the calling
/// thread only (`parallel: false`); returns the gimbal-lock indices. For benchmarks and callers
/// that reuse buffers.
pub fn convert_into(
    from: Representation,
    to: Representation,
    data: &[f64],
    out: &mut [f64],
    opts: &ConvertOptions,
    parallel: bool,
) -> Result<Vec<usize>> {
    convert_into_at(SimdLevel::detected(), from, to, data, out, opts, parallel)
}

/// As [`convert_into`], on `level` (capped at [`SimdLevel::detected`]).
pub fn convert_into_at(
    level: SimdLevel,
    from: Representation,
    to: Representation,
    data: &[f64],
    out: &mut [f64],
    opts: &ConvertOptions,
    parallel: bool,
) -> Result<Vec<usize>> {
    convert_with(level, None, from, to, data, out, opts, parallel)
}

/// [`convert_into_at`], with non-temporal stores forced on or off where a path has them
/// (`None`: by the output's size, [`STREAM_MIN_BYTES`]).
#[allow(clippy::too_many_arguments)]
fn convert_with(
    level: SimdLevel,
    stream: Option<bool>,
    from: Representation,
    to: Representation,
    data: &[f64],
    out: &mut [f64],
    opts: &ConvertOptions,
    parallel: bool,
) -> Result<Vec<usize>> {
    let n = shape("data", data.len(), from.width())?;
    assert_eq!(out.len(), n * to.width(), "output buffer of the wrong length");
    if !(opts.matrix.tolerance.is_finite() && opts.matrix.tolerance > 0.0) {
        return Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("tolerance must be a finite number > 0, not {}", opts.matrix.tolerance),
        )
        .at("tolerance"));
    }
    let (wi, wo) = (from.width(), to.width());
    // Decided for the whole output: a piece of a large batch is as far beyond the caches.
    #[cfg(target_arch = "x86_64")]
    let stream = stream.unwrap_or(out.len() * 8 >= STREAM_MIN_BYTES);
    #[cfg(not(target_arch = "x86_64"))]
    let _ = stream;
    let pieces = run_pieces(n, parallel, out, wo, |o, base| {
        let m = o.len() / wo;
        let input = &data[base * wi..(base + m) * wi];
        let mut locks = Vec::new();
        #[cfg(target_arch = "x86_64")]
        if let (Some(t), wide) = x86::tokens(level) {
            if x86::has(from, to, opts) {
                x86::convert(t, wide, from, to, input, o, base, opts, &mut locks, stream)?;
            } else {
                x86::convert_block(t, from, to, input, o, base, opts, &mut locks)?;
            }
            return Ok(locks);
        }
        convert_block::<f64>((), from, to, input, o, base, opts, &mut locks).map(|()| locks)
    })?;
    Ok(pieces.concat())
}

/// The item count of two broadcastable operands: equal counts, or one of them 1.
fn broadcast(na: usize, nb: usize, names: (&str, &str)) -> Result<usize> {
    if na == nb || nb == 1 {
        Ok(na)
    } else if na == 1 {
        Ok(nb)
    } else {
        Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!(
                "{na} items in {} but {nb} in {}: give the same number, or 1 to broadcast",
                names.0, names.1
            ),
        )
        .at(names.1))
    }
}

/// Item i of an operand of `count` items, each of `w` numbers (broadcast when count = 1).
fn operand(data: &[f64], w: usize, count: usize, i: usize) -> &[f64] {
    let i = if count == 1 { 0 } else { i };
    &data[i * w..(i + 1) * w]
}

/// The chunked SoA path of `rotate_vectors`, its kernel on lanes of `L`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rotate_block<L: Lane>(
    t: L::Token,
    quaternions: &[f64],
    nq: usize,
    layout: Layout,
    vectors: &[f64],
    nv: usize,
    output: &mut [f64],
    base: usize,
) -> Result<()> {
    let mut q_buf = [0.0_f64; 4 * CHUNK];
    let mut v_buf = [0.0_f64; 3 * CHUNK];
    let mut r_buf = [0.0_f64; 3 * CHUNK];
    let mut slow = [false; CHUNK];
    let perm = quaternion_perm(layout);
    for (k, out) in output.chunks_mut(CHUNK * 3).enumerate() {
        let n = out.len() / 3;
        let start = base + k * CHUNK;
        let slow = &mut slow[..n];
        slow.fill(false);
        let mut q = MatMut::from_column_major_slice_mut(&mut q_buf[..4 * n], n, 4);
        let mut v = MatMut::from_column_major_slice_mut(&mut v_buf[..3 * n], n, 3);
        let slice = |d: &'static str, count: usize| {
            let (data, w) = if d == "q" { (quaternions, 4) } else { (vectors, 3) };
            if count == 1 { None } else { Some(&data[start * w..(start + n) * w]) }
        };
        match slice("q", nq) {
            Some(s) => load::<4>(s, q.rb_mut(), perm),
            None => {
                let c =
                    layout.read([quaternions[0], quaternions[1], quaternions[2], quaternions[3]]);
                for (col, x) in cols_mut::<4>(q.rb_mut()).into_iter().zip(c.to_wxyz()) {
                    col.fill(x);
                }
            }
        }
        match slice("v", nv) {
            Some(s) => load::<3>(s, v.rb_mut(), [0, 1, 2]),
            None => {
                for (col, x) in cols_mut::<3>(v.rb_mut()).into_iter().zip(&vectors[..3]) {
                    col.fill(*x);
                }
            }
        }
        let mut r = MatMut::from_column_major_slice_mut(&mut r_buf[..3 * n], n, 3);
        let ([w, x, y, z], [v0, v1, v2]) = (cols::<4>(q.rb()), cols::<3>(v.rb()));
        let input = [w, x, y, z, v0, v1, v2];
        kernels::run::<L, _, 7, 3>(t, &kernels::Rotate, input, cols_mut::<3>(r.rb_mut()), slow);
        store::<3>(r.rb(), out, [0, 1, 2]);
        for i in 0..n {
            if slow[i] {
                let g = start + i;
                let c = operand(quaternions, 4, nq, g);
                let qi = layout.read([c[0], c[1], c[2], c[3]]);
                let r = item::rotate_item(qi, operand(vectors, 3, nv, g))
                    .map_err(|(e, field)| item_error(g, e, field))?;
                out[3 * i..3 * i + 3].copy_from_slice(&r);
            }
        }
    }
    Ok(())
}

/// Rotates each vector (3 numbers) by its quaternion (4 numbers in `layout`, used as a
/// rotation): per item exactly `rotate_vector`. N quaternions with N vectors, or one of either
/// with N of the other.
pub fn rotate_vectors(quaternions: &[f64], layout: Layout, vectors: &[f64]) -> Result<Vec<f64>> {
    let nq = shape("quaternions", quaternions.len(), 4)?;
    let nv = shape("vectors", vectors.len(), 3)?;
    let n = broadcast(nq, nv, ("quaternions", "vectors"))?;
    let mut out = vec![0.0; n * 3];
    rotate_vectors_into(quaternions, layout, vectors, &mut out, true)?;
    Ok(out)
}

/// As [`rotate_vectors`], into a caller's buffer of 3 numbers per item.
pub fn rotate_vectors_into(
    quaternions: &[f64],
    layout: Layout,
    vectors: &[f64],
    out: &mut [f64],
    parallel: bool,
) -> Result<()> {
    rotate_vectors_into_at(SimdLevel::detected(), quaternions, layout, vectors, out, parallel)
}

/// As [`rotate_vectors_into`], on `level` (capped at [`SimdLevel::detected`]).
pub fn rotate_vectors_into_at(
    level: SimdLevel,
    quaternions: &[f64],
    layout: Layout,
    vectors: &[f64],
    out: &mut [f64],
    parallel: bool,
) -> Result<()> {
    let nq = shape("quaternions", quaternions.len(), 4)?;
    let nv = shape("vectors", vectors.len(), 3)?;
    let n = broadcast(nq, nv, ("quaternions", "vectors"))?;
    assert_eq!(out.len(), 3 * n, "output buffer of the wrong length");
    // The pieces carry the output only; each block reads its operands by global index.
    run_pieces(n, parallel, out, 3, |o, base| {
        #[cfg(target_arch = "x86_64")]
        if let (Some(t), _) = x86::tokens(level) {
            return x86::rotate(t, quaternions, nq, layout, vectors, nv, o, base);
        }
        rotate_block::<f64>((), quaternions, nq, layout, vectors, nv, o, base)
    })?;
    Ok(())
}

/// The chunked SoA path of `compose`, its kernel on lanes of `L`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn compose_block<L: Lane>(
    t: L::Token,
    a: &[f64],
    na: usize,
    b: &[f64],
    nb: usize,
    layout: Layout,
    output: &mut [f64],
    base: usize,
) -> Result<()> {
    let mut a_buf = [0.0_f64; 4 * CHUNK];
    let mut b_buf = [0.0_f64; 4 * CHUNK];
    let mut c_buf = [0.0_f64; 4 * CHUNK];
    let mut slow = [false; CHUNK];
    let perm = quaternion_perm(layout);
    for (k, out) in output.chunks_mut(CHUNK * 4).enumerate() {
        let n = out.len() / 4;
        let start = base + k * CHUNK;
        let slow = &mut slow[..n];
        slow.fill(false);
        let mut qa = MatMut::from_column_major_slice_mut(&mut a_buf[..4 * n], n, 4);
        let mut qb = MatMut::from_column_major_slice_mut(&mut b_buf[..4 * n], n, 4);
        for (d, count, m) in [(a, na, qa.rb_mut()), (b, nb, qb.rb_mut())] {
            if count == 1 {
                let c = layout.read([d[0], d[1], d[2], d[3]]);
                for (col, x) in cols_mut::<4>(m).into_iter().zip(c.to_wxyz()) {
                    col.fill(x);
                }
            } else {
                load::<4>(&d[start * 4..(start + n) * 4], m, perm);
            }
        }
        let mut qc = MatMut::from_column_major_slice_mut(&mut c_buf[..4 * n], n, 4);
        let ([aw, ax, ay, az], [bw, bx, by, bz]) = (cols::<4>(qa.rb()), cols::<4>(qb.rb()));
        let input = [aw, ax, ay, az, bw, bx, by, bz];
        kernels::run::<L, _, 8, 4>(t, &kernels::Compose, input, cols_mut::<4>(qc.rb_mut()), slow);
        store::<4>(qc.rb(), out, perm);
        for i in 0..n {
            if slow[i] {
                let g = start + i;
                let (ca, cb) = (operand(a, 4, na, g), operand(b, 4, nb, g));
                let p = item::compose_item(
                    layout.read([ca[0], ca[1], ca[2], ca[3]]),
                    layout.read([cb[0], cb[1], cb[2], cb[3]]),
                )
                .map_err(|(e, field)| item_error(g, e, field))?;
                out[4 * i..4 * i + 4].copy_from_slice(&layout.write(p));
            }
        }
    }
    Ok(())
}

/// The Hamilton products aᵢ·bᵢ (4 numbers each in `layout`, not normalised): per item exactly
/// `multiply`. N with N, or one of either with N of the other.
pub fn compose(a: &[f64], b: &[f64], layout: Layout) -> Result<Vec<f64>> {
    let na = shape("a", a.len(), 4)?;
    let nb = shape("b", b.len(), 4)?;
    let n = broadcast(na, nb, ("a", "b"))?;
    let mut out = vec![0.0; n * 4];
    compose_into(a, b, layout, &mut out, true)?;
    Ok(out)
}

/// As [`compose`], into a caller's buffer of 4 numbers per item.
pub fn compose_into(
    a: &[f64],
    b: &[f64],
    layout: Layout,
    out: &mut [f64],
    parallel: bool,
) -> Result<()> {
    compose_into_at(SimdLevel::detected(), a, b, layout, out, parallel)
}

/// As [`compose_into`], on `level` (capped at [`SimdLevel::detected`]).
pub fn compose_into_at(
    level: SimdLevel,
    a: &[f64],
    b: &[f64],
    layout: Layout,
    out: &mut [f64],
    parallel: bool,
) -> Result<()> {
    let na = shape("a", a.len(), 4)?;
    let nb = shape("b", b.len(), 4)?;
    let n = broadcast(na, nb, ("a", "b"))?;
    assert_eq!(out.len(), 4 * n, "output buffer of the wrong length");
    run_pieces(n, parallel, out, 4, |o, base| {
        #[cfg(target_arch = "x86_64")]
        if let (Some(t), _) = x86::tokens(level) {
            return x86::compose_block(t, a, na, b, nb, layout, o, base);
        }
        compose_block::<f64>((), a, na, b, nb, layout, o, base)
    })?;
    Ok(())
}

#[cfg(test)]
mod tests;
