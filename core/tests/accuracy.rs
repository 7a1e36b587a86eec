//! Accuracy of the matrix and Euler conversions, measured against references of higher
//! precision over 10⁶ seeded random rotations plus targeted hard cases (half turns, near half
//! turns, tiny angles, every Euler sequence at and near gimbal lock).
//!
//! Run with `cargo test --test accuracy -- --nocapture` to see the measured maxima.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use versor_core::batch::{self, Representation};
use versor_core::{EulerSequence, Layout, Mat3, MatrixOptions, Quaternion, Rotation};

use common::diff_up_to_sign;

/// The bound the contract's "to rounding error" is held to here, absolute.
const BOUND: f64 = 2e-15;
const N: usize = 1_000_000;

// ---- seeded uniform rotations: SplitMix64 + Shoemake (the `random` operation's recipe) ----

struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn rotation(&mut self) -> Quaternion {
        let (u1, u2, u3) = (self.uniform(), self.uniform(), self.uniform());
        let (r1, r2) = ((1.0 - u1).sqrt(), u1.sqrt());
        let (t1, t2) = (2.0 * PI * u2, 2.0 * PI * u3);
        Quaternion::from_wxyz(r2 * t2.cos(), r1 * t1.sin(), r1 * t1.cos(), r2 * t2.sin())
    }
}

// ---- double-double arithmetic for the reference matrix ----

#[derive(Clone, Copy)]
struct Dd(f64, f64);

fn two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    let bb = s - a;
    Dd(s, (a - (s - bb)) + (b - bb))
}

fn prod(a: f64, b: f64) -> Dd {
    let p = a * b;
    Dd(p, a.mul_add(b, -p))
}

fn add(a: Dd, b: Dd) -> Dd {
    let s = two_sum(a.0, b.0);
    let t = two_sum(a.1, b.1);
    let v = two_sum(s.0, s.1 + t.0);
    two_sum(v.0, v.1 + t.1)
}

fn neg(a: Dd) -> Dd {
    Dd(-a.0, -a.1)
}

fn scale2(a: Dd) -> Dd {
    Dd(2.0 * a.0, 2.0 * a.1)
}

/// The contract's formula for q (taken as exact, unit or not), evaluated in double-double and
/// rounded once: the correctly rounded matrix, to ~1e-32.
fn reference_matrix(q: Quaternion) -> Mat3 {
    let Quaternion { w, x, y, z } = q;
    let one = Dd(1.0, 0.0);
    let diag = |a: f64, b: f64| add(one, neg(scale2(add(prod(a, a), prod(b, b))))).0;
    let off = |a: Dd, b: Dd| scale2(add(a, b)).0;
    [
        [diag(y, z), off(prod(x, y), neg(prod(w, z))), off(prod(x, z), prod(w, y))],
        [off(prod(x, y), prod(w, z)), diag(x, z), off(prod(y, z), neg(prod(w, x)))],
        [off(prod(x, z), neg(prod(w, y))), off(prod(y, z), prod(w, x)), diag(x, y)],
    ]
}

/// a / b to about 1e-32 (one correction step).
fn div(a: Dd, b: Dd) -> Dd {
    let q1 = a.0 / b.0;
    let r = add(a, neg(add(prod(q1, b.0), prod(q1, b.1))));
    two_sum(q1, r.0 / b.0)
}

/// The matrix of q/|q| for q taken as exact, of any length: 1 − 2(a² + b²)/|q|² on the
/// diagonal and 2(ab ± cd)/|q|² off it, in double-double, rounded once.
fn reference_matrix_of(q: Quaternion) -> Mat3 {
    let Quaternion { w, x, y, z } = q;
    let n2 = add(add(prod(w, w), prod(x, x)), add(prod(y, y), prod(z, z)));
    let one = Dd(1.0, 0.0);
    let diag = |a: f64, b: f64| add(one, neg(div(scale2(add(prod(a, a), prod(b, b))), n2))).0;
    let off = |a: Dd, b: Dd| div(scale2(add(a, b)), n2).0;
    [
        [diag(y, z), off(prod(x, y), neg(prod(w, z))), off(prod(x, z), prod(w, y))],
        [off(prod(x, y), prod(w, z)), diag(x, z), off(prod(y, z), neg(prod(w, x)))],
        [off(prod(x, z), neg(prod(w, y))), off(prod(y, z), prod(w, x)), diag(x, y)],
    ]
}

fn max_diff_m(a: &Mat3, b: &Mat3) -> f64 {
    let mut d: f64 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            d = d.max((a[i][j] - b[i][j]).abs());
        }
    }
    d
}

#[derive(Default)]
struct Maxima {
    to_matrix: f64,
    /// Every quaternion given to `matrix`, scaled by a varying factor, for the `to_matrix`
    /// operation's own path (which does not normalise first).
    raw: Vec<f64>,
    from_matrix: f64,
    euler_round_trip: f64,
    euler_round_trip_gimbal: f64,
    worst_euler: String,
    count: usize,
}

impl Maxima {
    fn matrix(&mut self, q: Quaternion) {
        let r = Rotation::new(q).unwrap();
        let p = r.quaternion();
        let exact = reference_matrix(p);
        self.to_matrix = self.to_matrix.max(max_diff_m(&r.to_matrix(), &exact));
        let k = [1.0, 3.7, 1e-3, 0.5, 1e150, 1e-150, 17.0][self.count % 7];
        self.raw.extend([q.w, q.x, q.y, q.z].map(|c| c * k));
        let back = Rotation::from_matrix(&exact, MatrixOptions::default()).unwrap();
        self.from_matrix = self.from_matrix.max(diff_up_to_sign(back.quaternion(), p));
        self.count += 1;
    }

    fn euler(&mut self, q: Quaternion, seq: EulerSequence, near_gimbal: bool) {
        let p = Rotation::new(q).unwrap();
        let e = p.to_euler(seq);
        let [a, b, c] = e.angles;
        assert!((-PI..=PI).contains(&a) && (-PI..=PI).contains(&c), "{seq}: {e:?}");
        if seq.is_proper() {
            assert!((0.0..=PI).contains(&b), "{seq}: {e:?}");
        } else {
            assert!((-FRAC_PI_2..=FRAC_PI_2).contains(&b), "{seq}: {e:?}");
        }
        let back = Rotation::from_euler(seq, e.angles).unwrap();
        let d = diff_up_to_sign(back.quaternion(), p.quaternion());
        let slot = if near_gimbal {
            &mut self.euler_round_trip_gimbal
        } else {
            &mut self.euler_round_trip
        };
        if d > *slot {
            *slot = d;
            if d > self.euler_round_trip.max(self.euler_round_trip_gimbal) * 0.999 {
                self.worst_euler = format!("{seq} q = {:?} → {e:?}", p.quaternion());
            }
        }
    }
}

fn axis_angle(axis: [f64; 3], angle: f64) -> Quaternion {
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let (s, c) = (0.5 * angle).sin_cos();
    Quaternion::from_wxyz(c, s * axis[0] / n, s * axis[1] / n, s * axis[2] / n)
}

#[test]
fn matrix_and_euler_accuracy() {
    let start = std::time::Instant::now();
    let seqs = EulerSequence::all();
    let mut m = Maxima::default();
    let mut rng = SplitMix64(20240917);

    // Random rotations: every one through the matrix conversions and one Euler sequence (in
    // turn), and every 8th through all 24.
    for i in 0..N {
        let q = rng.rotation();
        m.matrix(q);
        if i % 8 == 0 {
            for &s in &seqs {
                m.euler(q, s, false);
            }
        } else {
            m.euler(q, seqs[i % 24], false);
        }
    }

    // Targeted: half turns, near half turns, tiny angles, about the axes and oblique axes.
    let mut axes = vec![
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, -1.0],
        [0.0, -1.0, 1.0],
        [1.0, 1.0, 1.0],
        [-1.0, 2.0, 3.0],
        [1e-8, 1.0, 0.0],
    ];
    for _ in 0..200 {
        let q = rng.rotation();
        axes.push([q.x, q.y, q.z]);
    }
    for axis in &axes {
        for angle in [PI, -PI, PI - 1e-9, PI - 1e-6, 1e-12, -1e-12, 1e-300, 0.0, 1.0] {
            let q = axis_angle(*axis, angle);
            m.matrix(q);
            for &s in &seqs {
                m.euler(q, s, false);
            }
        }
    }

    // Every sequence at, and within 1e-6 of, gimbal lock, with random outer angles.
    let offsets = [0.0, 1e-7, -1e-7, 1e-6, -1e-6, 1e-9, -1e-9, 1e-12, -1e-12, 1e-15, -1e-15];
    for &s in &seqs {
        let singular: &[f64] = if s.is_proper() { &[0.0, PI] } else { &[FRAC_PI_2, -FRAC_PI_2] };
        for &mid in singular {
            for &off in &offsets {
                for _ in 0..200 {
                    let a = (rng.uniform() * 2.0 - 1.0) * PI;
                    let c = (rng.uniform() * 2.0 - 1.0) * PI;
                    let q = Rotation::from_euler(s, [a, mid + off, c]).unwrap().quaternion();
                    let e = Rotation::new(q).unwrap().to_euler(s);
                    if off.abs() < 1e-7 {
                        assert!(e.gimbal_lock, "{s} {mid} {off}: {e:?}");
                    } else if off.abs() > 1e-7 * 1.5 {
                        assert!(!e.gimbal_lock, "{s} {mid} {off}: {e:?}");
                    }
                    m.matrix(q);
                    for &t in &seqs {
                        m.euler(q, t, t == s);
                    }
                }
            }
        }
    }

    // The `to_matrix` operation (here through the batch engine, which gives its bits) on the
    // same quaternions of lengths 1e-150 … 1e150, against the double-double R(q/|q|).
    let wxyz = Representation::Quaternion(Layout::Wxyz);
    let got = batch::convert(wxyz, Representation::Matrix, &m.raw, &Default::default()).unwrap();
    let (mut raw_max, mut normalised_max): (f64, f64) = (0.0, 0.0);
    for (q, r) in m.raw.chunks_exact(4).zip(got.data.chunks_exact(9)) {
        let exact = reference_matrix_of(Quaternion::from_wxyz(q[0], q[1], q[2], q[3]));
        let r = [[r[0], r[1], r[2]], [r[3], r[4], r[5]], [r[6], r[7], r[8]]];
        raw_max = raw_max.max(max_diff_m(&r, &exact));
        let unit = Rotation::new(Quaternion::from_wxyz(q[0], q[1], q[2], q[3])).unwrap();
        normalised_max = normalised_max.max(max_diff_m(&unit.to_matrix(), &exact));
    }

    eprintln!("accuracy over {} rotations ({:.1?}):", m.count, start.elapsed());
    eprintln!("  quaternion → matrix, max |R − R_dd|            = {:.3e}", m.to_matrix);
    eprintln!("  to_matrix (any |q|), max |R − R_dd(q/|q|)|     = {raw_max:.3e}");
    eprintln!("    (normalising first instead: {normalised_max:.3e})");
    eprintln!("  matrix → quaternion, max |q − q_ref| (± sign)  = {:.3e}", m.from_matrix);
    eprintln!("  q → Euler → q, max |Δq| (± sign)               = {:.3e}", m.euler_round_trip);
    eprintln!(
        "  q → Euler → q near gimbal lock, max |Δq|       = {:.3e}",
        m.euler_round_trip_gimbal
    );
    eprintln!("  worst Euler case: {}", m.worst_euler);
    assert!(m.to_matrix <= BOUND, "to_matrix {:e}", m.to_matrix);
    assert!(raw_max <= BOUND, "to_matrix of any |q| {raw_max:e}");
    assert!(m.from_matrix <= BOUND, "from_matrix {:e}", m.from_matrix);
    assert!(m.euler_round_trip <= BOUND, "euler {:e}", m.euler_round_trip);
    assert!(m.euler_round_trip_gimbal <= BOUND, "euler gimbal {:e}", m.euler_round_trip_gimbal);
}

/// Angles → rotation → angles where the angles are determined (middle angle at least 0.1 rad
/// from a singular value): the angles themselves come back, to a bound that grows only with the
/// conditioning 1/sin(distance to the singularity) ≤ 10.
#[test]
fn euler_angles_round_trip_away_from_gimbal_lock() {
    let mut rng = SplitMix64(7);
    let mut worst: f64 = 0.0;
    for &s in &EulerSequence::all() {
        for _ in 0..20_000 {
            let a = (rng.uniform() * 2.0 - 1.0) * PI;
            let c = (rng.uniform() * 2.0 - 1.0) * PI;
            let b = if s.is_proper() {
                0.1 + rng.uniform() * (PI - 0.2)
            } else {
                (rng.uniform() * 2.0 - 1.0) * (FRAC_PI_2 - 0.1)
            };
            let e = Rotation::from_euler(s, [a, b, c]).unwrap().to_euler(s);
            for (k, want) in [a, b, c].into_iter().enumerate() {
                let d = (e.angles[k] - want).abs();
                worst = worst.max(d.min((d - 2.0 * PI).abs()));
            }
            assert!(!e.gimbal_lock);
        }
    }
    eprintln!("  angles → q → angles (|middle − singular| ≥ 0.1), max |Δangle| = {worst:.3e}");
    assert!(worst <= 2e-14, "{worst:e}");
}
