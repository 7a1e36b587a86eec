//! Every SIMD level against the single operations, bit for bit, with a trial per level and
//! conversion.
//!
//! Why a harness of its own (`harness = false`, libtest-mimic): whether a level can run is
//! known only at run time, and libtest can only pass or fail a test then. A trial for a
//! level this CPU lacks is listed as *ignored* (its kind names what is missing), so the output
//! never shows a test as passed that did not run; the portable level runs on every CPU.

use libtest_mimic::{Arguments, Failed, Trial};
use versor_core::batch::{
    self, ConvertOptions, Representation, SimdLevel, compose_into_at, convert_into_at,
    rotate_vectors_into_at,
};
use versor_core::{EulerSequence, Layout, Quaternion, Rotation};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) * (1.0 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// Quaternions with half turns, tiny, huge and zero-component cases mixed in.
fn quaternions(n: usize) -> Vec<f64> {
    let mut s = 3;
    (0..n)
        .flat_map(|i| {
            let q = [lcg(&mut s), lcg(&mut s), lcg(&mut s), lcg(&mut s)];
            match i % 6 {
                0 => [0.0, q[1], q[2], q[3]],
                1 => q.map(|c| c * 1e-200),
                2 => q.map(|c| c * 1e200),
                3 => [0.0, 0.0, q[2], q[3]],
                _ => q,
            }
        })
        .collect()
}

fn check(what: &str, got: &[f64], want: &[f64]) -> Result<(), Failed> {
    match got.iter().zip(want).position(|(a, b)| a.to_bits() != b.to_bits()) {
        None if got.len() == want.len() => Ok(()),
        None => Err(format!("{what}: {} numbers, want {}", got.len(), want.len()).into()),
        Some(i) => Err(format!("{what}: number {i} is {}, want {}", got[i], want[i]).into()),
    }
}

/// Matrix → quaternion and quaternion → matrix and Euler angles, at `level`, against the
/// single operations; the outputs of more than `batch::STREAM_MIN_BYTES` take the streamed
/// eight-lane loops where the level has them.
fn conversions(level: SimdLevel) -> Result<(), Failed> {
    let opts = ConvertOptions::default();
    let wxyz = Representation::Quaternion(Layout::Wxyz);
    let seq: EulerSequence = "ZYX".parse().unwrap();
    for n in [1, 7, 8, 9, 37, batch::STREAM_MIN_BYTES / 32 + 5] {
        let q = quaternions(n);
        let rots: Vec<Rotation> = q
            .chunks_exact(4)
            .map(|c| Rotation::new(Quaternion::from_wxyz(c[0], c[1], c[2], c[3])).unwrap())
            .collect();
        let m: Vec<f64> = rots.iter().flat_map(|r| r.to_matrix().into_iter().flatten()).collect();
        let from_m: Vec<f64> = rots
            .iter()
            .flat_map(|r| {
                let mm = r.to_matrix();
                Rotation::from_matrix(&mm, Default::default()).unwrap().quaternion().to_wxyz()
            })
            .collect();
        let mut out = vec![0.0; 4 * n];
        convert_into_at(level, Representation::Matrix, wxyz, &m, &mut out, &opts, false)?;
        check(&format!("matrix → quaternion, {n}"), &out, &from_m)?;
        let to_m: Vec<f64> = q
            .chunks_exact(4)
            .flat_map(|c| {
                let qq = Quaternion::from_wxyz(c[0], c[1], c[2], c[3]);
                versor_core::matrix::matrix_of_quaternion(qq).unwrap().into_iter().flatten()
            })
            .collect();
        let mut out = vec![0.0; 9 * n];
        convert_into_at(level, wxyz, Representation::Matrix, &q, &mut out, &opts, false)?;
        check(&format!("quaternion → matrix, {n}"), &out, &to_m)?;
        let euler: Vec<f64> = rots.iter().flat_map(|r| r.to_euler(seq).angles).collect();
        let mut out = vec![0.0; 3 * n];
        let units: Vec<f64> = rots.iter().flat_map(|r| r.quaternion().to_wxyz()).collect();
        let e = Representation::Euler(seq);
        convert_into_at(level, wxyz, e, &units, &mut out, &opts, false)?;
        check(&format!("quaternion → Euler, {n}"), &out, &euler)?;
    }
    Ok(())
}

/// rotate_vectors and compose at `level` against `rotate_vector` and `multiply`.
fn rotate_and_compose(level: SimdLevel) -> Result<(), Failed> {
    let n = 45;
    let (q, b) = (quaternions(n), quaternions(n + 3));
    let b = &b[12..];
    let v: Vec<f64> = b.chunks_exact(4).flat_map(|c| [c[1], c[2], c[3]]).collect();
    let mut out = vec![0.0; 3 * n];
    rotate_vectors_into_at(level, &q, Layout::Wxyz, &v, &mut out, false)?;
    let want: Vec<f64> = (0..n)
        .flat_map(|i| {
            let c = &q[4 * i..4 * i + 4];
            let r = Rotation::new(Quaternion::from_wxyz(c[0], c[1], c[2], c[3])).unwrap();
            r.rotate([v[3 * i], v[3 * i + 1], v[3 * i + 2]]).unwrap()
        })
        .collect();
    check("rotate_vectors", &out, &want)?;
    let mut out = vec![0.0; 4 * n];
    compose_into_at(level, &q, b, Layout::Wxyz, &mut out, false)?;
    let want: Vec<f64> = (0..n)
        .flat_map(|i| {
            let (x, y) = (&q[4 * i..4 * i + 4], &b[4 * i..4 * i + 4]);
            let x = Quaternion::from_wxyz(x[0], x[1], x[2], x[3]);
            x.mul(Quaternion::from_wxyz(y[0], y[1], y[2], y[3])).unwrap().to_wxyz()
        })
        .collect();
    check("compose", &out, &want)
}

/// One family of checks, run at one level.
type Check = fn(SimdLevel) -> Result<(), Failed>;

fn main() {
    let args = Arguments::from_args();
    let mut trials = Vec::new();
    for level in SimdLevel::ALL {
        let missing = match level {
            SimdLevel::Portable => "",
            SimdLevel::Avx2 => "needs AVX2",
            SimdLevel::Avx512 => "needs AVX-512 F+DQ",
        };
        let cases: [(&str, Check); 2] =
            [("conversions", conversions), ("rotate_and_compose", rotate_and_compose)];
        for (name, f) in cases {
            let trial = Trial::test(format!("{level:?}::{name}"), move || f(level));
            trials.push(if level.is_available() {
                trial
            } else {
                trial.with_kind(missing).with_ignored_flag(true)
            });
        }
    }
    libtest_mimic::run(&args, trials).exit();
}
