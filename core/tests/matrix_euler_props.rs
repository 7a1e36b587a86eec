//! Properties of the matrix and Euler conversions, and robustness against arbitrary f64 input.

mod common;

use std::f64::consts::{FRAC_PI_2, PI};

use proptest::prelude::*;
use versor_core::{ErrorCode, EulerSequence, Mat3, MatrixOptions, Quaternion, Rotation};

use common::{diff_up_to_sign, is_canonical};

const TOL: f64 = 4e-15;

fn unit_quaternion() -> impl Strategy<Value = Rotation> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
        .prop_filter("not too short", |c| c.iter().map(|x| x * x).sum::<f64>() > 1e-2)
        .prop_map(|[w, x, y, z]| Rotation::new(Quaternion::from_wxyz(w, x, y, z)).unwrap())
}

fn sequence() -> impl Strategy<Value = EulerSequence> {
    (0..24usize).prop_map(|i| EulerSequence::all()[i])
}

fn hamilton(a: Quaternion, b: Quaternion) -> Quaternion {
    Quaternion::from_wxyz(
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    )
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

fn max_diff_m(a: &Mat3, b: &Mat3) -> f64 {
    (0..9).map(|n| (a[n / 3][n % 3] - b[n / 3][n % 3]).abs()).fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn matrix_is_orthogonal_with_det_one(r in unit_quaternion()) {
        let m = r.to_matrix();
        let mut mt = m;
        for i in 0..3 { for j in 0..3 { mt[i][j] = m[j][i]; } }
        let id = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        prop_assert!(max_diff_m(&mat_mul(&mt, &m), &id) <= TOL);
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        prop_assert!((det - 1.0).abs() <= TOL);
    }

    #[test]
    fn matrix_round_trip(r in unit_quaternion(), orthonormalize in any::<bool>()) {
        let m = r.to_matrix();
        let back = Rotation::from_matrix(&m, MatrixOptions { orthonormalize, ..Default::default() }).unwrap();
        prop_assert!(is_canonical(back.quaternion()));
        prop_assert!(diff_up_to_sign(back.quaternion(), r.quaternion()) <= TOL);
        prop_assert!(max_diff_m(&back.to_matrix(), &m) <= TOL);
    }

    #[test]
    fn matrix_of_product_is_product_of_matrices(a in unit_quaternion(), b in unit_quaternion()) {
        let ab = Rotation::new(hamilton(a.quaternion(), b.quaternion())).unwrap();
        prop_assert!(max_diff_m(&ab.to_matrix(), &mat_mul(&a.to_matrix(), &b.to_matrix())) <= TOL);
    }

    #[test]
    fn euler_round_trip_all_sequences(r in unit_quaternion()) {
        for s in EulerSequence::all() {
            let e = r.to_euler(s);
            prop_assert!(e.angles.iter().all(|a| a.is_finite()));
            let back = Rotation::from_euler(s, e.angles).unwrap();
            prop_assert!(is_canonical(back.quaternion()));
            let d = diff_up_to_sign(back.quaternion(), r.quaternion());
            prop_assert!(d <= TOL, "{} {:?}: {:e}", s, e, d);
        }
    }

    #[test]
    fn euler_round_trip_at_and_near_gimbal_lock(
        s in sequence(),
        a in -PI..PI,
        c in -PI..PI,
        high in any::<bool>(),
        off in prop::sample::select(vec![0.0, 1e-7, -1e-7, 1e-6, -1e-6, 1e-7 * (1.0 - 1e-6), 1e-300]),
    ) {
        let mid = match (s.is_proper(), high) {
            (true, false) => 0.0,
            (true, true) => PI,
            (false, false) => -FRAC_PI_2,
            (false, true) => FRAC_PI_2,
        };
        let q = Rotation::from_euler(s, [a, mid + off, c]).unwrap();
        let e = q.to_euler(s);
        let back = Rotation::from_euler(s, e.angles).unwrap();
        let d = diff_up_to_sign(back.quaternion(), q.quaternion());
        prop_assert!(d <= TOL, "{} {:?}: {:e}", s, e, d);
        if off.abs() < 1e-7 {
            prop_assert!(e.gimbal_lock, "{} {:?}", s, e);
        }
        if off.abs() >= 1e-6 {
            prop_assert!(!e.gimbal_lock, "{} {:?}", s, e);
        }
    }

    #[test]
    fn parse_never_panics(text in "\\PC{0,5}") {
        match text.parse::<EulerSequence>() {
            Ok(s) => prop_assert_eq!(s.to_string(), text),
            Err(e) => prop_assert_eq!(e.code, ErrorCode::InvalidEulerSequence),
        }
    }
}

/// Arbitrary doubles, with the special values made frequent.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => proptest::num::f64::ANY,
        1 => prop::sample::select(vec![
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e308, -1e308, f64::MAX,
            f64::MIN_POSITIVE, 5e-324, -5e-324, 1e-310, 1.0, -1.0, 0.5,
        ]),
        2 => -2.0..2.0f64,
    ]
}

fn all_finite_q(q: Quaternion) -> bool {
    q.is_finite()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn arbitrary_input_never_panics_nor_yields_non_finite(
        m in [[any_f64(), any_f64(), any_f64()], [any_f64(), any_f64(), any_f64()], [any_f64(), any_f64(), any_f64()]],
        tolerance in any_f64(),
        orthonormalize in any::<bool>(),
        q in [any_f64(), any_f64(), any_f64(), any_f64()],
        angles in [any_f64(), any_f64(), any_f64()],
        s in sequence(),
    ) {
        for opts in [MatrixOptions { tolerance, orthonormalize }, MatrixOptions { tolerance: 1e-6, orthonormalize }] {
            if let Ok(r) = Rotation::from_matrix(&m, opts) {
                prop_assert!(all_finite_q(r.quaternion()) && is_canonical(r.quaternion()));
                prop_assert!(r.to_matrix().iter().flatten().all(|x| x.is_finite()));
            }
        }
        if let Ok(r) = Rotation::new(Quaternion::from_wxyz(q[0], q[1], q[2], q[3])) {
            prop_assert!(r.to_matrix().iter().flatten().all(|x| x.is_finite()));
            for t in EulerSequence::all() {
                prop_assert!(r.to_euler(t).angles.iter().all(|x| x.is_finite()));
            }
        }
        match Rotation::from_euler(s, angles) {
            Ok(r) => prop_assert!(all_finite_q(r.quaternion()) && is_canonical(r.quaternion())),
            Err(e) => prop_assert_eq!(e.code, ErrorCode::NonFiniteInput),
        }
    }
}
