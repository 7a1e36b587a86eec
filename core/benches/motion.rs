//! Rotations over time at scale: `interpolate` and `spline` at 10⁶ query times (100 keys) and
//! `integrate` over 10⁶ steps, in ns per item (best and median of a few rounds, single thread). The scipy
//! figures for the same work come from bench/scipy_motion.py; bench/motion.sh runs both and
//! prints the ratio.
//!
//!     cargo bench -p versor-core --bench motion [-- N]

use std::hint::black_box;
use std::time::Instant;

use versor_core::Rotation;
use versor_core::motion::{Frame, integrate, interpolate};
use versor_core::spline::spline;

fn summary(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn time(rounds: usize, n: usize, mut f: impl FnMut()) -> (f64, f64) {
    summary(
        (0..rounds)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64() * 1e9 / n as f64
            })
            .collect(),
    )
}

fn main() {
    let n: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map_or(1_000_000, |a| a.parse::<f64>().expect("N is a number") as usize);
    // The same inputs as bench/scipy_motion.py: 100 keys at integer times, N queries spread
    // over them; N gyro samples of a slow tumble at 1 kHz.
    let keys = Rotation::random(42, 100);
    let times: Vec<f64> = (0..100).map(f64::from).collect();
    let query: Vec<f64> = (0..n).map(|i| 99.0 * i as f64 / n as f64).collect();
    let (min, med) = time(5, n, || {
        black_box(interpolate(&times, &keys, black_box(&query), false).unwrap());
    });
    println!("versor interpolate {n} {min:.2} {med:.2}");
    // Spline keys: a smooth tumble, the same formula as bench/scipy_motion.py (random keys a
    // radian or more apart are a harder fit than a spline is for).
    let smooth: Vec<Rotation> = (0..100)
        .map(|k| {
            let k = f64::from(k);
            Rotation::from_rotation_vector([
                0.7 * (0.3 * k).sin(),
                0.5 * (0.2 * k).cos(),
                0.04 * k * (0.1 * k).sin(),
            ])
            .unwrap()
        })
        .collect();
    for (order, name) in [(0, "spline"), (2, "spline_order2")] {
        let (min, med) = time(5, n, || {
            black_box(
                spline(&times, &smooth, black_box(&query), order, Frame::Body, false).unwrap(),
            );
        });
        println!("versor {name} {n} {min:.2} {med:.2}");
    }
    let omega: Vec<[f64; 3]> = (0..n).map(|i| [0.3, -0.2 + 1e-7 * i as f64, 0.9]).collect();
    let (min, med) = time(5, n, || {
        black_box(integrate(Rotation::IDENTITY, black_box(&omega), &[1e-3], Frame::Body).unwrap());
    });
    println!("versor integrate {n} {min:.2} {med:.2}");
}
