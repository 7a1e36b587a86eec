//! Property tests of rotations: rotate is an isometry and a homomorphism, slerp is a geodesic
//! at constant speed, the conversions round-trip (tiny angles and angles near π included), the
//! seeded random rotations are reproducible and Haar-uniform; and, for arbitrary f64 input, no
//! public function panics or answers NaN or infinity.

mod common;

use proptest::prelude::*;
use std::f64::consts::PI;
use versor_core::{ErrorCode, Quaternion, Rotation, Vec3};

use common::wild;

const EPS: f64 = f64::EPSILON;

/// Asserts |expected − actual| ≤ tol component-wise, printing both and the difference.
#[track_caller]
fn assert_v<const N: usize>(actual: [f64; N], expected: [f64; N], tol: f64) {
    let diff: [f64; N] = std::array::from_fn(|i| actual[i] - expected[i]);
    assert!(
        diff.iter().all(|d| d.abs() <= tol),
        "\n expected {expected:?}\n   actual {actual:?}\n     diff {diff:?} (tol {tol:e})"
    );
}

/// Compares rotations up to sign (q and −q are the same rotation).
#[track_caller]
fn assert_rot(actual: Rotation, expected: Rotation, tol: f64) {
    let (a, e) = (actual.quaternion(), expected.quaternion());
    let e = if a.dot(e).unwrap() < 0.0 { e.scale(-1.0) } else { e };
    assert_v(a.to_wxyz(), e.to_wxyz(), tol);
}

fn len(v: Vec3) -> f64 {
    v.iter().map(|c| c * c).sum::<f64>().sqrt()
}

fn rotation() -> impl Strategy<Value = Rotation> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
        .prop_filter("non-zero", |c| c.iter().any(|x| x.abs() > 1e-3))
        .prop_map(|c| Rotation::new(Quaternion::from_wxyz(c[0], c[1], c[2], c[3])).unwrap())
}

fn unit_axis() -> impl Strategy<Value = Vec3> {
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
        .prop_filter("non-zero", |v| len(*v) > 1e-2)
        .prop_map(|v| v.map(|c| c / len(v)))
}

/// Angles in [0, π], with the hard cases often: 1e-12 … 1e-6, π − 1e-9 and π itself.
fn angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => 0.0..PI,
        2 => (-12.0..-6.0f64).prop_map(|e| 10f64.powf(e)),
        1 => Just(PI - 1e-9),
        1 => Just(PI),
        1 => Just(0.0),
    ]
}

fn vector() -> impl Strategy<Value = Vec3> {
    ([-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64], -100..=100i32)
        .prop_map(|(v, k)| v.map(|c| c * 10f64.powi(k)))
}

fn wild_v() -> impl Strategy<Value = Vec3> {
    [wild(), wild(), wild()]
}

/// A rotation from arbitrary numbers, where they make one; otherwise a random one.
fn wild_rotation() -> impl Strategy<Value = Rotation> {
    ([wild(), wild(), wild(), wild()], rotation()).prop_map(|(c, r)| {
        Rotation::new(Quaternion::from_wxyz(c[0], c[1], c[2], c[3])).unwrap_or(r)
    })
}

fn finite_rot(r: Rotation) {
    let q = r.quaternion();
    assert!(q.is_finite(), "non-finite rotation {q:?}");
    let n = q.norm().unwrap();
    assert!((n - 1.0).abs() <= 1e-14, "not unit: {q:?}");
}

fn finite_v(v: Vec3) {
    assert!(v.iter().all(|c| c.is_finite()), "non-finite vector {v:?}");
}

proptest! {
    #[test]
    fn rotate_preserves_length(r in rotation(), v in vector()) {
        let w = r.rotate(v).unwrap();
        prop_assert!((len(w) - len(v)).abs() <= 8.0 * EPS * len(v));
    }

    #[test]
    fn rotate_composes(a in rotation(), b in rotation(), v in vector()) {
        let l = a.compose(b).rotate(v).unwrap();
        let r = a.rotate(b.rotate(v).unwrap()).unwrap();
        assert_v(l, r, 16.0 * EPS * len(v));
        // And the inverse undoes it.
        assert_v(a.inverse().rotate(a.rotate(v).unwrap()).unwrap(), v, 16.0 * EPS * len(v));
    }

    #[test]
    fn relative_takes_a_to_b(a in rotation(), b in rotation()) {
        assert_rot(a.compose(a.relative(b)), b, 8.0 * EPS);
        let d = a.angle_to(b);
        prop_assert!((0.0..=PI).contains(&d));
        prop_assert!((d - b.angle_to(a)).abs() <= 8.0 * EPS);
    }

    #[test]
    fn slerp_endpoints_are_exact(a in rotation(), b in rotation()) {
        prop_assert_eq!(a.slerp(b, 0.0, true).unwrap(), a);
        prop_assert_eq!(a.slerp(b, 0.0, false).unwrap(), a);
        prop_assert_eq!(a.slerp(b, 1.0, false).unwrap(), b);
        let e = a.slerp(b, 1.0, true).unwrap().quaternion();
        let want = if a.quaternion().dot(b.quaternion()).unwrap() < 0.0 {
            b.quaternion().scale(-1.0)
        } else {
            b.quaternion()
        };
        prop_assert_eq!(e, want);
    }

    #[test]
    fn slerp_has_constant_angular_speed(
        a in rotation(), b in rotation(), t1 in -1.0..2.0f64, t2 in -1.0..2.0f64,
    ) {
        let theta = a.angle_to(b);
        let (s1, s2) = (a.slerp(b, t1, true).unwrap(), a.slerp(b, t2, true).unwrap());
        finite_rot(s1);
        // |t2 − t1|·θ, folded into [0, π] as an angle between rotations is.
        let e = ((t2 - t1).abs() * theta).rem_euclid(2.0 * PI);
        let e = e.min(2.0 * PI - e);
        let got = s1.angle_to(s2);
        prop_assert!((got - e).abs() <= 1e-12, "{got} vs {e}");
    }

    #[test]
    fn slerp_long_way_when_asked(a in rotation(), b in rotation(), t in 0.0..1.0f64) {
        // Without `shortest`, the path from a to b in S³ has angle 2·acos(a·b) ∈ [0, 2π].
        let s = a.slerp(b, t, false).unwrap();
        let d = a.quaternion().dot(b.quaternion()).unwrap().clamp(-1.0, 1.0);
        let half = d.acos();
        let got = a.quaternion().dot(s.quaternion()).unwrap().clamp(-1.0, 1.0);
        prop_assert!((got - (t * half).cos()).abs() <= 1e-12);
    }

    #[test]
    fn slerp_with_nearly_equal_ends(
        a in rotation(), axis in unit_axis(), e in -15.0..-6.0f64, t in -1.0..2.0f64,
    ) {
        let theta = 10f64.powf(e);
        let d = Rotation::from_rotation_vector(axis.map(|c| c * theta)).unwrap();
        let b = a.compose(d);
        let s = a.slerp(b, t, true).unwrap();
        finite_rot(s);
        let want = a.compose(Rotation::from_rotation_vector(axis.map(|c| c * theta * t)).unwrap());
        assert_rot(s, want, 4.0 * EPS);
    }

    #[test]
    fn axis_angle_round_trip(axis in unit_axis(), theta in angle(), s in -150..=150i32) {
        let r = Rotation::from_axis_angle(axis, theta).unwrap();
        finite_rot(r);
        let (h_s, h_c) = (0.5 * theta).sin_cos();
        assert_v(r.quaternion().to_wxyz(), [h_c, h_s * axis[0], h_s * axis[1], h_s * axis[2]], 2.0 * EPS);
        // The scale of the axis does not matter, down to 1e-150 and up to 1e150.
        let big = Rotation::from_axis_angle(axis.map(|c| c * 10f64.powi(s)), theta).unwrap();
        assert_rot(big, r, 2.0 * EPS);
        let (ax, an) = r.to_axis_angle();
        prop_assert!((an - theta).abs() <= 4.0 * EPS * theta.max(1e-300), "{an} vs {theta}");
        if theta > 0.0 {
            assert_v(ax, axis, 4.0 * EPS);
        } else {
            prop_assert_eq!(ax, [1.0, 0.0, 0.0]);
        }
    }

    #[test]
    fn rotation_vector_round_trip(axis in unit_axis(), theta in angle()) {
        let v = axis.map(|c| c * theta);
        let r = Rotation::from_rotation_vector(v).unwrap();
        finite_rot(r);
        let back = r.to_rotation_vector();
        // At θ = π exactly, ±π·â are the same rotation and rounding of |v| picks the sign.
        let want = if theta == PI && back[0] * v[0] + back[1] * v[1] + back[2] * v[2] < 0.0 {
            v.map(|c| -c)
        } else {
            v
        };
        assert_v(back, want, 4.0 * EPS * theta);
        // Through axis-angle, the same rotation.
        assert_rot(r, Rotation::from_axis_angle(axis, theta).unwrap(), 2.0 * EPS);
    }

    #[test]
    fn rotation_vector_from_any_rotation(r in rotation()) {
        let v = r.to_rotation_vector();
        prop_assert!(len(v) <= PI + 4.0 * EPS);
        assert_rot(Rotation::from_rotation_vector(v).unwrap(), r, 8.0 * EPS);
    }

    #[test]
    fn mrp_round_trip(axis in unit_axis(), theta in angle(), r in rotation()) {
        // p = tan(θ/4)·â; |p| ≤ 1 for θ ≤ π.
        let p = axis.map(|c| c * (0.25 * theta).tan());
        let q = Rotation::from_mrp(p).unwrap();
        finite_rot(q);
        prop_assert_eq!(q.quaternion(), q.quaternion().canonical());
        assert_rot(q, Rotation::from_axis_angle(axis, theta).unwrap(), 4.0 * EPS);
        if theta < PI - 1e-6 {
            assert_v(q.to_mrp(), p, 4.0 * EPS * len(p).max(1e-300));
        }
        let m = r.to_mrp();
        prop_assert!(len(m) <= 1.0 + 4.0 * EPS);
        assert_rot(Rotation::from_mrp(m).unwrap(), r, 8.0 * EPS);
    }

    #[test]
    fn mrp_shadow_set_is_the_same_rotation(axis in unit_axis(), theta in 0.01..PI) {
        // p and −p/|p|² (the shadow MRP) describe the same rotation; the shadow can be huge.
        let p = axis.map(|c| c * (0.25 * theta).tan());
        let n2 = p.iter().map(|c| c * c).sum::<f64>();
        let shadow = p.map(|c| -c / n2);
        assert_rot(Rotation::from_mrp(shadow).unwrap(), Rotation::from_mrp(p).unwrap(), 8.0 * EPS);
    }

    #[test]
    fn random_is_reproducible_and_unit(seed in any::<u64>(), count in 1..50usize) {
        let a = Rotation::random(seed, count);
        prop_assert_eq!(a.len(), count);
        prop_assert_eq!(&a, &Rotation::random(seed, count));
        for r in a {
            finite_rot(r);
            prop_assert_eq!(r.quaternion(), r.quaternion().canonical());
        }
    }

    /// Every public rotation function, fed anything: no panic; an error, or a finite result.
    #[test]
    fn arbitrary_input_never_yields_non_finite(
        a in wild_rotation(), b in wild_rotation(), v in wild_v(), x in wild(), seed in any::<u64>(),
    ) {
        finite_rot(a.canonical());
        finite_rot(a.inverse());
        finite_rot(a.compose(b));
        finite_rot(a.relative(b));
        prop_assert!(a.angle().is_finite() && b.angle_to(a).is_finite());
        if let Ok(w) = a.rotate(v) { finite_v(w) }
        for shortest in [true, false] {
            if let Ok(s) = a.slerp(b, x, shortest) { finite_rot(s) }
        }
        if let Ok(r) = Rotation::from_axis_angle(v, x) { finite_rot(r) }
        let (axis, an) = a.to_axis_angle();
        finite_v(axis);
        prop_assert!((0.0..=PI).contains(&an));
        if let Ok(r) = Rotation::from_rotation_vector(v) { finite_rot(r) }
        finite_v(a.to_rotation_vector());
        if let Ok(r) = Rotation::from_mrp(v) { finite_rot(r) }
        finite_v(a.to_mrp());
        for r in Rotation::random(seed, 3) { finite_rot(r) }
        if !x.is_finite() {
            prop_assert_eq!(a.slerp(b, x, true).unwrap_err().code, ErrorCode::NonFiniteInput);
        }
    }
}

/// E[q qᵀ] = I/4 for q uniform on S³ (and the canonical sign does not change q qᵀ).
#[test]
fn random_second_moment_is_isotropic() {
    for seed in [0, 1, 0xDEAD_BEEF] {
        let n = 100_000;
        let mut m = [[0.0f64; 4]; 4];
        for r in Rotation::random(seed, n) {
            let q = r.quaternion().to_wxyz();
            for i in 0..4 {
                for j in 0..4 {
                    m[i][j] += q[i] * q[j];
                }
            }
        }
        for (i, row) in m.iter().enumerate() {
            for (j, s) in row.iter().enumerate() {
                let want = if i == j { 0.25 } else { 0.0 };
                // The standard error of each mean is about 1e-3 here; 5e-3 is five of them.
                let got = s / n as f64;
                assert!((got - want).abs() < 5e-3, "seed {seed}: m[{i}][{j}] = {got}");
            }
        }
        // The angle of a Haar rotation has density (1 − cos θ)/π on [0, π], so
        // E[cos(θ/2)] = 4/(3π) (w ≥ 0 after the canonical sign) and E[θ] = π/2 + 2/π.
        let rs = Rotation::random(seed, n);
        let mean_w = rs.iter().map(|r| r.quaternion().w).sum::<f64>() / n as f64;
        let mean_angle = rs.iter().map(|r| r.angle()).sum::<f64>() / n as f64;
        assert!((mean_w - 4.0 / (3.0 * PI)).abs() < 5e-3, "seed {seed}: E[w] = {mean_w}");
        let want = PI / 2.0 + 2.0 / PI;
        assert!((mean_angle - want).abs() < 1e-2, "seed {seed}: E[θ] = {mean_angle}");
    }
}

#[test]
fn degenerate_inputs() {
    let a = Rotation::IDENTITY;
    // Antipodal ends without `shortest`: any great circle is a geodesic; the result is finite.
    let na = Rotation::new(Quaternion::from_wxyz(-1.0, 0.0, 0.0, 0.0)).unwrap();
    for t in [0.25, 0.5, 1e300] {
        finite_rot(a.slerp(na, t, false).unwrap());
    }
    assert_eq!(a.slerp(na, 0.5, true).unwrap(), a);
    let e = Rotation::from_axis_angle([0.0; 3], 1.0).unwrap_err();
    assert_eq!(e.code, ErrorCode::InvalidAxis);
    assert_eq!(Rotation::from_axis_angle([0.0; 3], 0.0).unwrap(), Rotation::IDENTITY);
}
