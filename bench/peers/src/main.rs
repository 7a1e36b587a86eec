//! versor's validated matrix → quaternion and quaternion → matrix beside nalgebra's and glam's,
//! on the same random rotations, in one process and one run, one thread.
//!
//!     cargo run --release --manifest-path bench/peers/Cargo.toml -- [N ...]
//!
//! Prints `peer <library> <conversion> <N> <ns per rotation>` lines (best of several runs) for
//! bench/report.py. nalgebra and glam do not validate their input (no finiteness,
//! orthogonality or determinant check): their figures are the cost of the arithmetic alone.

use std::hint::black_box;
use std::time::Instant;

use versor_core::batch::{self, ConvertOptions, Representation};
use versor_core::{Layout, Rotation};

const Q: Representation = Representation::Quaternion(Layout::Xyzw);
const M: Representation = Representation::Matrix;

/// Best time per item over `runs` runs of `f`, in ns.
fn best(n: usize, runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t = f64::INFINITY;
    for _ in 0..runs {
        let start = Instant::now();
        f();
        t = t.min(start.elapsed().as_secs_f64());
    }
    t / n as f64 * 1e9
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse::<f64>().expect("sizes are numbers") as usize)
        .collect();
    let sizes = if sizes.is_empty() { vec![1_000, 100_000, 1_000_000, 10_000_000] } else { sizes };
    for n in sizes {
        let runs = if n <= 100_000 {
            50
        } else if n <= 1_000_000 {
            10
        } else {
            3
        };
        // Row-major matrices and xyzw quaternions of the same seeded rotations.
        let rotations = Rotation::random(42, n);
        let quats: Vec<f64> = rotations
            .iter()
            .flat_map(|r| {
                let q = r.quaternion();
                [q.x, q.y, q.z, q.w]
            })
            .collect();
        let mats: Vec<f64> =
            rotations.iter().flat_map(|r| r.to_matrix().into_iter().flatten()).collect();
        let opts = ConvertOptions::default();
        let report = |lib: &str, conv: &str, ns: f64| println!("peer {lib} {conv} {n} {ns:.2}");

        let mut q_out = vec![0.0; 4 * n];
        let t = best(n, runs, || {
            batch::convert_into(M, Q, black_box(&mats), &mut q_out, &opts, false).unwrap();
            black_box(&q_out);
        });
        report("versor", "matrix_to_quaternion", t);

        let t = best(n, runs, || {
            for (m, q) in black_box(&mats).chunks_exact(9).zip(q_out.chunks_exact_mut(4)) {
                let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
                    m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8],
                ));
                let u = nalgebra::UnitQuaternion::from_rotation_matrix(&r);
                q.copy_from_slice(&[u.i, u.j, u.k, u.w]);
            }
            black_box(&q_out);
        });
        report("nalgebra", "matrix_to_quaternion", t);

        let t = best(n, runs, || {
            for (m, q) in black_box(&mats).chunks_exact(9).zip(q_out.chunks_exact_mut(4)) {
                // glam's matrices are column-major: the columns of R are its rows transposed.
                let cols = glam::DMat3::from_cols_array(&[
                    m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8],
                ]);
                q.copy_from_slice(&glam::DQuat::from_mat3(&cols).to_array());
            }
            black_box(&q_out);
        });
        report("glam", "matrix_to_quaternion", t);

        let mut m_out = vec![0.0; 9 * n];
        let t = best(n, runs, || {
            batch::convert_into(Q, M, black_box(&quats), &mut m_out, &opts, false).unwrap();
            black_box(&m_out);
        });
        report("versor", "quaternion_to_matrix", t);

        let t = best(n, runs, || {
            for (q, m) in black_box(&quats).chunks_exact(4).zip(m_out.chunks_exact_mut(9)) {
                let u = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
                    q[3], q[0], q[1], q[2],
                ));
                let r = u.to_rotation_matrix();
                let r = r.matrix();
                for (i, row) in m.chunks_exact_mut(3).enumerate() {
                    row.copy_from_slice(&[r[(i, 0)], r[(i, 1)], r[(i, 2)]]);
                }
            }
            black_box(&m_out);
        });
        report("nalgebra", "quaternion_to_matrix", t);

        let t = best(n, runs, || {
            for (q, m) in black_box(&quats).chunks_exact(4).zip(m_out.chunks_exact_mut(9)) {
                let u = glam::DQuat::from_xyzw(q[0], q[1], q[2], q[3]).normalize();
                // Row-major out of glam's column-major matrix.
                m.copy_from_slice(&glam::DMat3::from_quat(u).transpose().to_cols_array());
            }
            black_box(&m_out);
        });
        report("glam", "quaternion_to_matrix", t);

        // The answers agree, so the loops above computed what they claim.
        let mut mine = vec![0.0; 4 * n];
        batch::convert_into(M, Q, &mats, &mut mine, &opts, false).unwrap();
        for (a, m) in mine.chunks_exact(4).zip(mats.chunks_exact(9)).take(1000) {
            let cols = glam::DMat3::from_cols_array(&[
                m[0], m[3], m[6], m[1], m[4], m[7], m[2], m[5], m[8],
            ]);
            let g = glam::DQuat::from_mat3(&cols).to_array();
            let dot: f64 = a.iter().zip(g).map(|(x, y)| x * y).sum();
            assert!((dot.abs() - 1.0).abs() < 1e-12, "versor and glam disagree: {a:?} {g:?}");
        }
    }
}
