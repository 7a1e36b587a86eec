//! Kernel against floor, interleaved: the same machine state for both, so that the ratio
//! survives the drift of a shared host (docs/performance.md). For each conversion with a
//! floor target and each N, rounds alternate one call of the kernel (single thread, into a
//! preallocated output) and one pass of the data-movement floor (`movement::move_data`); the
//! output is the minimum and median ns per item of each and the ratio of the medians.
//!
//!     cargo bench --bench ratio [-- ROUNDS]        (ROUNDS scales the rounds per N; 1 by default)

use std::hint::black_box;
use std::time::Instant;

use versor_core::batch::{self, ConvertOptions, Representation};
use versor_core::{Layout, Rotation};

#[path = "floor/mod.rs"]
mod movement;

const Q: Representation = Representation::Quaternion(Layout::Wxyz);

fn per_item(t: Instant, n: usize) -> f64 {
    t.elapsed().as_secs_f64() * 1e9 / n as f64
}

fn summary(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn main() {
    let scale: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map_or(1, |a| a.parse().expect("ROUNDS is a number"));
    println!("conversion             N   kernel min / median   floor min / median   ratio");
    for n in [1_000, 100_000, 1_000_000, 10_000_000] {
        let q: Vec<f64> =
            Rotation::random(42, n).into_iter().flat_map(|r| r.quaternion().to_wxyz()).collect();
        let opts = ConvertOptions::default();
        let m = batch::convert(Q, Representation::Matrix, &q, &opts).unwrap().data;
        let rounds = scale * (100_000_000 / n).clamp(20, 2_000);
        for (name, from, to, data) in [
            ("matrix → quaternion", Representation::Matrix, Q, &m),
            ("quaternion → matrix", Q, Representation::Matrix, &q),
        ] {
            let mut out = vec![0.0; n * to.width()];
            let (mut kernel, mut moved) = (vec![], vec![]);
            for _ in 0..rounds {
                let t = Instant::now();
                batch::convert_into(from, to, black_box(data), &mut out, &opts, false).unwrap();
                black_box(&out);
                kernel.push(per_item(t, n));
                let t = Instant::now();
                if from == Representation::Matrix {
                    movement::move_data::<9, 4>(black_box(data), &mut out);
                } else {
                    movement::move_data::<4, 9>(black_box(data), &mut out);
                }
                black_box(&out);
                moved.push(per_item(t, n));
            }
            let ((k0, k50), (f0, f50)) = (summary(kernel), summary(moved));
            println!(
                "{name}  {n:>9}   {k0:>6.2} / {k50:>6.2}      {f0:>6.2} / {f50:>6.2}      {:.2}",
                k50 / f50
            );
        }
    }
}
