//! The data-movement floor of the batch benchmarks: a loop that reads `I` and writes `O`
//! numbers per item and nothing else (the sums keep every read live), moving the data at
//! least as well as the kernels it bounds: whole 64-byte loads and stores, the input
//! prefetched as far ahead as the eight-lane loops do, and for an output of at least
//! `batch::STREAM_MIN_BYTES` non-temporal stores of whole aligned lines, as the streamed
//! conversions have.

use versor_core::batch;

pub fn move_data<const I: usize, const O: usize>(data: &[f64], out: &mut [f64]) {
    let stream = out.len() * 8 >= batch::STREAM_MIN_BYTES;
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512 F.
        unsafe { move_data_avx512::<I, O>(data, out, stream) };
        return;
    }
    let _ = stream;
    for (i, (x, y)) in data.chunks_exact(I).zip(out.chunks_exact_mut(O)).enumerate() {
        prefetch(data, (i + 32) * I);
        let s: f64 = x.iter().sum();
        for (k, o) in y.iter_mut().enumerate() {
            *o = s + x[k % I];
        }
    }
}

/// Eight items per step: `I` loads of eight numbers, `O` stores of eight; the output's first
/// numbers up to a 64-byte line and its last partial line are written one by one.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn move_data_avx512<const I: usize, const O: usize>(data: &[f64], out: &mut [f64], stream: bool) {
    use std::arch::x86_64::*;
    let n = data.len() / I;
    let head = out.as_ptr().align_offset(64).min(out.len());
    let (first, rest) = out.split_at_mut(head);
    first.fill(data[0]);
    let lines = rest.len() / 8;
    let mut done = 0;
    for g in 0..n / 8 {
        for k in 0..I {
            prefetch(data, 8 * I * (g + 4) + 8 * k);
        }
        let p = data[8 * I * g..8 * I * (g + 1)].as_ptr();
        let mut s = _mm512_setzero_pd();
        for k in 0..I {
            // SAFETY: within this group's 8·I numbers.
            s = _mm512_add_pd(s, unsafe { _mm512_loadu_pd(p.add(8 * k)) });
        }
        for k in 0..O {
            let line = O * g + k;
            if line < lines {
                let v = _mm512_add_pd(s, _mm512_set1_pd(k as f64));
                let o = rest[8 * line..8 * line + 8].as_mut_ptr();
                // SAFETY: 8 numbers of the output, 64-byte aligned (after `head`).
                unsafe { if stream { _mm512_stream_pd(o, v) } else { _mm512_storeu_pd(o, v) } }
                done = line + 1;
            }
        }
    }
    let tail: f64 = data[n / 8 * 8 * I..].iter().sum();
    rest[8 * done..].fill(tail);
    if stream {
        _mm_sfence();
    }
}

/// The cache line holding `data[at]`, if any, on its way to L1.
#[inline(always)]
pub fn prefetch(data: &[f64], at: usize) {
    #[cfg(target_arch = "x86_64")]
    if at < data.len() {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // SAFETY: a prefetch of an in-bounds address; it never faults and changes no data.
        unsafe { _mm_prefetch::<_MM_HINT_T0>(data[at..].as_ptr().cast()) };
    }
}
