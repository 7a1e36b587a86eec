//! Properties of the mean and of align_vectors, and robustness against arbitrary f64 input.

mod common;

use proptest::prelude::*;
use versor_core::{ErrorCode, Quaternion, Rotation, Vec3};

use common::{diff_up_to_sign, is_canonical};

fn unit_quaternion() -> impl Strategy<Value = Rotation> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
        .prop_filter("not too short", |c| c.iter().map(|x| x * x).sum::<f64>() > 1e-2)
        .prop_map(|[w, x, y, z]| Rotation::new(Quaternion::from_wxyz(w, x, y, z)).unwrap())
}

fn vector() -> impl Strategy<Value = Vec3> {
    [-10.0..10.0f64, -10.0..10.0f64, -10.0..10.0f64]
}

fn rotate(r: Rotation, v: Vec3) -> Vec3 {
    let m = r.to_matrix();
    std::array::from_fn(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn mean_of_equal_rotations_is_that_rotation(
        r in unit_quaternion(),
        scales in prop::collection::vec(prop_oneof![0.1..10.0f64, -10.0..-0.1f64], 1..20),
        weights in prop::collection::vec(0.0..5.0f64, 20),
    ) {
        let qs: Vec<Quaternion> = scales.iter().map(|&s| r.quaternion().scale(s)).collect();
        let mut w = weights[..qs.len()].to_vec();
        w[0] += 0.5;
        for weights in [None, Some(&w[..])] {
            let m = Rotation::mean(&qs, weights).unwrap();
            prop_assert!(m.unique);
            prop_assert!(is_canonical(m.rotation.quaternion()));
            let d = diff_up_to_sign(m.rotation.quaternion(), r.quaternion());
            prop_assert!(d <= 1e-14, "{:e}", d);
        }
    }

    #[test]
    fn mean_is_invariant_to_signs(
        rs in prop::collection::vec(unit_quaternion(), 1..12),
        flips in prop::collection::vec(any::<bool>(), 12),
        weights in prop::collection::vec(0.1..5.0f64, 12),
    ) {
        let qs: Vec<Quaternion> = rs.iter().map(|r| r.quaternion()).collect();
        let flipped: Vec<Quaternion> =
            qs.iter().zip(&flips).map(|(q, &f)| if f { q.scale(-1.0) } else { *q }).collect();
        let w = &weights[..qs.len()];
        let a = Rotation::mean(&qs, Some(w)).unwrap();
        let b = Rotation::mean(&flipped, Some(w)).unwrap();
        prop_assert!(is_canonical(a.rotation.quaternion()) && is_canonical(b.rotation.quaternion()));
        if a.unique {
            // The eigenvector's conditioning is 1/gap; skip nearly repeated eigenvalues.
            let d = diff_up_to_sign(a.rotation.quaternion(), b.rotation.quaternion());
            prop_assert!(d <= 1e-9 || !b.unique, "{:e} {:?} {:?}", d, a, b);
        }
    }

    #[test]
    fn align_recovers_a_known_rotation(
        r in unit_quaternion(),
        bs in prop::collection::vec(vector(), 3..12),
        weights in prop::collection::vec(0.5..2.0f64, 12),
    ) {
        let a: Vec<Vec3> = bs.iter().map(|&b| rotate(r, b)).collect();
        for w in [None, Some(&weights[..bs.len()])] {
            let al = Rotation::align_vectors(&a, &bs, w).unwrap();
            prop_assert!(is_canonical(al.rotation.quaternion()));
            prop_assert!(al.rssd.is_finite() && al.rssd >= 0.0);
            if al.unique {
                let d = diff_up_to_sign(al.rotation.quaternion(), r.quaternion());
                // random vectors may be nearly collinear: the bound is loose but meaningful
                prop_assert!(d <= 1e-9, "{:e} {:?}", d, al);
                prop_assert!(al.rssd <= 1e-12, "{:?}", al);
            }
        }
    }

    #[test]
    fn align_single_pair_is_the_shortest_arc(a in vector(), b in vector()) {
        prop_assume!(a.iter().any(|x| *x != 0.0) && b.iter().any(|x| *x != 0.0));
        let al = Rotation::align_vectors(&[a], &[b], None).unwrap();
        let rb = rotate(al.rotation, b);
        let (na, nb) = (a.iter().map(|x| x * x).sum::<f64>().sqrt(), b.iter().map(|x| x * x).sum::<f64>().sqrt());
        for k in 0..3 {
            prop_assert!((rb[k] / nb - a[k] / na).abs() <= 1e-9, "{:?} {:?}", rb, a);
        }
        // the rotation axis is perpendicular to both (shortest arc)
        let q = al.rotation.quaternion();
        let ax = [q.x, q.y, q.z];
        let dot = |u: &Vec3, v: &Vec3| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        prop_assert!(dot(&ax, &a).abs() / na <= 1e-9 && dot(&ax, &b).abs() / nb <= 1e-9);
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => proptest::num::f64::ANY,
        1 => prop::sample::select(vec![
            f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, 1e308, -1e308, f64::MAX,
            f64::MIN_POSITIVE, 5e-324, -5e-324, 1e-310, 1.0, -1.0,
        ]),
        2 => -2.0..2.0f64,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn arbitrary_input_never_panics_nor_yields_non_finite(
        qs in prop::collection::vec([any_f64(), any_f64(), any_f64(), any_f64()], 0..5),
        a in prop::collection::vec([any_f64(), any_f64(), any_f64()], 0..5),
        b in prop::collection::vec([any_f64(), any_f64(), any_f64()], 0..5),
        w in prop::collection::vec(any_f64(), 0..5),
        nice_w in prop::collection::vec(prop_oneof![Just(0.0), Just(1.0), Just(1e308), Just(5e-324), 0.0..10.0f64], 5),
    ) {
        let qs: Vec<Quaternion> = qs.iter().map(|c| Quaternion::from_wxyz(c[0], c[1], c[2], c[3])).collect();
        let n = qs.len();
        for weights in [None, Some(&w[..]), Some(&nice_w[..n])] {
            if let Ok(m) = Rotation::mean(&qs, weights) {
                prop_assert!(m.rotation.quaternion().is_finite() && is_canonical(m.rotation.quaternion()));
            }
        }
        let k = a.len().min(b.len());
        for (aa, bb) in [(&a[..], &b[..]), (&a[..k], &b[..k])] {
            for weights in [None, Some(&w[..]), Some(&nice_w[..aa.len().min(5)])] {
                match Rotation::align_vectors(aa, bb, weights) {
                    Ok(al) => {
                        prop_assert!(al.rotation.quaternion().is_finite());
                        prop_assert!(is_canonical(al.rotation.quaternion()));
                        prop_assert!(al.rssd.is_finite() && al.rssd >= 0.0);
                    }
                    Err(e) => prop_assert!(e.code != ErrorCode::MalformedRequest),
                }
            }
        }
    }
}
