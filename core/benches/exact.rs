//! What the compensated differences cost: each operation formed from the given quaternions
//! with [`dot4`]-style sums (what versor answers) against the plain f64 product of the unit
//! quaternions (what it answered before, and what scipy computes), interleaved round by round
//! on the same 10⁴ pairs so that both see the same machine state. Prints min and median ns
//! per pair and the ratio of the medians.
//!
//!     cargo bench -p versor-core --bench exact [-- ROUNDS]   (default 200 rounds)

use std::hint::black_box;
use std::time::Instant;

use versor_core::motion::{Frame, angular_velocity};
use versor_core::{Quaternion, Rotation};

type Op = fn(Rotation, Rotation) -> f64;
type QOp = fn(Quaternion, Quaternion) -> f64;

fn new(q: Quaternion) -> Rotation {
    Rotation::new(q).unwrap()
}

fn summary(mut t: Vec<f64>) -> (f64, f64) {
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn time<T: Copy>(pairs: &[(T, T)], op: fn(T, T) -> f64) -> f64 {
    let t = Instant::now();
    let mut acc = 0.0;
    for &(a, b) in pairs {
        acc += op(black_box(a), black_box(b));
    }
    black_box(acc);
    t.elapsed().as_secs_f64() * 1e9 / pairs.len() as f64
}

fn main() {
    let rounds: usize = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .map_or(200, |a| a.parse().expect("ROUNDS is a number"));
    // b = a·Exp(δ) with |δ| ~ 1e-9: the closeness does not change the cost, only the accuracy.
    let a = Rotation::random(7, 10_000);
    let d = Rotation::random(8, 10_000);
    let pairs: Vec<(Rotation, Rotation)> = a
        .iter()
        .zip(&d)
        .map(|(&a, &d)| {
            let v = d.to_rotation_vector().map(|c| c * 1e-9);
            (a, a.compose(Rotation::from_rotation_vector(v).unwrap()))
        })
        .collect();
    let cases: [(&str, Op, Op); 4] = [
        (
            "angle_to (angular_distance)",
            |a, b| a.angle_to(b),
            |a, b| a.inverse().compose(b).angle(),
        ),
        (
            "relative",
            |a, b| a.relative(b).quaternion().x,
            |a, b| a.inverse().compose(b).quaternion().x,
        ),
        (
            "angular_velocity (body)",
            |a, b| angular_velocity(a, b, 0.01, Frame::Body).unwrap()[0],
            |a, b| a.inverse().compose(b).to_rotation_vector()[0] / 0.01,
        ),
        (
            "angular_velocity (world)",
            |a, b| angular_velocity(a, b, 0.01, Frame::World).unwrap()[0],
            |a, b| b.compose(a.inverse()).to_rotation_vector()[0] / 0.01,
        ),
    ];
    // The same from the given (non-unit) quaternions, as a request or a batch item arrives:
    // the two normalisations are common to both.
    let given: Vec<(Quaternion, Quaternion)> =
        pairs.iter().map(|(a, b)| (a.quaternion().scale(0.7), b.quaternion().scale(3.1))).collect();
    let from_given: [(&str, QOp, QOp); 2] = [
        (
            "angular_distance, given q",
            |a, b| new(a).angle_to(new(b)),
            |a, b| new(a).inverse().compose(new(b)).angle(),
        ),
        (
            "relative, given q",
            |a, b| new(a).relative(new(b)).quaternion().x,
            |a, b| new(a).inverse().compose(new(b)).quaternion().x,
        ),
    ];
    // slerp at t = 0.3 and the power q^2.7, against the same formulas in plain f64: the
    // logarithm of the unit difference (or of q) scaled by t, its exponential, the product.
    let powers: [(&str, Op, Op); 2] = [
        (
            "slerp, t = 0.3",
            |a, b| a.slerp(b, 0.3, true).unwrap().quaternion().x,
            |a, b| {
                let p = plain_power(a.inverse().compose(b).quaternion(), 0.3);
                a.quaternion().mul(p).unwrap().x
            },
        ),
        (
            "power, t = 2.7",
            |a, _| a.quaternion().powf(2.7).unwrap().x,
            |a, _| plain_power(a.quaternion(), 2.7).x,
        ),
    ];
    println!("operation                    compensated min / median   plain min / median   ratio");
    for (name, exact, plain) in cases {
        report(name, rounds, &pairs, exact, plain);
    }
    for (name, exact, plain) in from_given {
        report(name, rounds, &given, exact, plain);
    }
    for (name, exact, plain) in powers {
        report(name, rounds, &pairs, exact, plain);
    }
}

/// exp(t·ln q) of a unit q in plain f64, as versor computed q^t before.
fn plain_power(q: Quaternion, t: f64) -> Quaternion {
    let l = q.ln().unwrap();
    Quaternion::from_wxyz(0.0, t * l.x, t * l.y, t * l.z).exp().unwrap()
}

fn report<T: Copy>(
    name: &str,
    rounds: usize,
    pairs: &[(T, T)],
    exact: fn(T, T) -> f64,
    plain: fn(T, T) -> f64,
) {
    let (mut e, mut p) = (vec![], vec![]);
    for _ in 0..rounds {
        e.push(time(pairs, exact));
        p.push(time(pairs, plain));
    }
    let ((e0, e1), (p0, p1)) = (summary(e), summary(p));
    println!("{name:<28} {e0:>8.2} / {e1:>6.2} ns       {p0:>6.2} / {p1:>6.2} ns   {:.2}", e1 / p1);
}
