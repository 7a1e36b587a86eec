//! The batch engine against the data-movement floor, in ns per rotation (divan; run everything
//! with scipy and the HTTP round trip through `bench/compare.sh`, results in
//! docs/performance.md).
//!
//! - `core_seq`: one thread (`parallel: false`), N = 10³ … 10⁷, into a preallocated output;
//! - `floor`: a loop that only reads the input numbers and writes the output numbers of each item
//!   (9 → 4 for matrix → quaternion, 4 → 9 back, 3 → 4 and 4 → 3 for Euler, 7 → 3 for rotate);
//! - `core_par`: the same conversions split across the rayon pool (`parallel: true`), to report
//!   the scaling on all cores and choose `PAR_MIN_ITEMS`.

use std::hint::black_box;

use divan::Bencher;
use divan::counter::ItemsCount;
use versor_core::batch::{self, ConvertOptions, Representation};
use versor_core::{EulerSequence, Layout, Rotation};

#[path = "floor/mod.rs"]
mod movement;

fn main() {
    divan::main();
}

const SIZES: [usize; 4] = [1_000, 100_000, 1_000_000, 10_000_000];
const PAR_SIZES: [usize; 6] = [4_096, 16_384, 32_768, 131_072, 1_000_000, 10_000_000];

/// Uniform random rotations (seeded), as flat wxyz quaternions.
fn quaternions(n: usize) -> Vec<f64> {
    Rotation::random(42, n).into_iter().flat_map(|r| r.quaternion().to_wxyz()).collect()
}

fn zyx() -> EulerSequence {
    "ZYX".parse().unwrap()
}

const Q: Representation = Representation::Quaternion(Layout::Wxyz);

/// The input of `from` for n random rotations (converted by the engine itself).
fn input(from: Representation, n: usize) -> Vec<f64> {
    let q = quaternions(n);
    if from == Q {
        return q;
    }
    batch::convert(Q, from, &q, &ConvertOptions::default()).unwrap().data
}

fn run(bencher: Bencher, from: Representation, to: Representation, n: usize, parallel: bool) {
    let data = input(from, n);
    let mut out = vec![0.0; n * to.width()];
    let opts = ConvertOptions::default();
    bencher.counter(ItemsCount::new(n)).bench_local(|| {
        batch::convert_into(from, to, black_box(&data), &mut out, &opts, parallel).unwrap();
        black_box(&out);
    });
}

mod core_seq {
    use super::*;

    #[divan::bench(args = SIZES)]
    fn matrix_to_quaternion(b: Bencher, n: usize) {
        run(b, Representation::Matrix, Q, n, false);
    }

    #[divan::bench(args = SIZES)]
    fn quaternion_to_matrix(b: Bencher, n: usize) {
        run(b, Q, Representation::Matrix, n, false);
    }

    #[divan::bench(args = SIZES)]
    fn euler_zyx_to_quaternion(b: Bencher, n: usize) {
        run(b, Representation::Euler(zyx()), Q, n, false);
    }

    #[divan::bench(args = SIZES)]
    fn quaternion_to_euler_zyx(b: Bencher, n: usize) {
        run(b, Q, Representation::Euler(zyx()), n, false);
    }

    #[divan::bench(args = SIZES)]
    fn rotate_vectors(b: Bencher, n: usize) {
        let q = quaternions(n);
        let v: Vec<f64> = (0..3 * n).map(|i| ((i % 7) as f64) - 3.0).collect();
        let mut out = vec![0.0; 3 * n];
        b.counter(ItemsCount::new(n)).bench_local(|| {
            batch::rotate_vectors_into(black_box(&q), Layout::Wxyz, &v, &mut out, false).unwrap();
            black_box(&out);
        });
    }
}

mod core_par {
    use super::*;

    #[divan::bench(args = PAR_SIZES)]
    fn matrix_to_quaternion(b: Bencher, n: usize) {
        run(b, Representation::Matrix, Q, n, true);
    }

    #[divan::bench(args = PAR_SIZES)]
    fn quaternion_to_matrix(b: Bencher, n: usize) {
        run(b, Q, Representation::Matrix, n, true);
    }

    #[divan::bench(args = [1_000_000])]
    fn euler_zyx_to_quaternion(b: Bencher, n: usize) {
        run(b, Representation::Euler(zyx()), Q, n, true);
    }

    #[divan::bench(args = [1_000_000])]
    fn quaternion_to_euler_zyx(b: Bencher, n: usize) {
        run(b, Q, Representation::Euler(zyx()), n, true);
    }
}

/// Reads `I` and writes `O` numbers per item and nothing else (`movement::move_data`).
fn floor<const I: usize, const O: usize>(b: Bencher, n: usize) {
    let data: Vec<f64> = (0..I * n).map(|i| (i % 13) as f64).collect();
    let mut out = vec![0.0; O * n];
    b.counter(ItemsCount::new(n)).bench_local(|| {
        movement::move_data::<I, O>(black_box(&data), &mut out);
        black_box(&out);
    });
}

mod floor {
    use super::*;

    #[divan::bench(args = SIZES)]
    fn read9_write4(b: Bencher, n: usize) {
        floor::<9, 4>(b, n);
    }

    #[divan::bench(args = SIZES)]
    fn read4_write9(b: Bencher, n: usize) {
        floor::<4, 9>(b, n);
    }

    #[divan::bench(args = SIZES)]
    fn read3_write4(b: Bencher, n: usize) {
        floor::<3, 4>(b, n);
    }

    #[divan::bench(args = SIZES)]
    fn read4_write3(b: Bencher, n: usize) {
        floor::<4, 3>(b, n);
    }

    #[divan::bench(args = SIZES)]
    fn read7_write3(b: Bencher, n: usize) {
        floor::<7, 3>(b, n);
    }
}
