//! Property tests of the quaternion algebra: the identities of the Hamilton algebra, to
//! rounding, across magnitudes from 1e-150 to 1e150; and, for arbitrary f64 input (NaN, ±∞,
//! subnormals, ±0, 1e308), no panic and never a non-finite result.

mod common;

use proptest::prelude::*;
use versor_core::{ErrorCode, Quaternion, Result};

use common::wild;

const EPS: f64 = f64::EPSILON;

/// Asserts |expected − actual| ≤ tol component-wise, printing both and the difference.
#[track_caller]
fn assert_q(actual: Quaternion, expected: Quaternion, tol: f64) {
    let (a, e) = (actual.to_wxyz(), expected.to_wxyz());
    let diff: [f64; 4] = std::array::from_fn(|i| a[i] - e[i]);
    assert!(
        diff.iter().all(|d| d.abs() <= tol),
        "\n expected {e:?}\n   actual {a:?}\n     diff {diff:?} (tol {tol:e})"
    );
}

fn norm(q: Quaternion) -> f64 {
    q.norm().unwrap()
}

/// A non-zero quaternion of moderate magnitude.
fn moderate() -> impl Strategy<Value = Quaternion> {
    [-4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64, -4.0..4.0f64]
        .prop_map(|c| Quaternion::from_wxyz(c[0], c[1], c[2], c[3]))
        .prop_filter("non-zero", |q| q.max_abs() > 1e-3)
}

/// A non-zero quaternion scaled by 10^k, k ∈ [-150, 150].
fn scaled() -> impl Strategy<Value = Quaternion> {
    (moderate(), -150..=150i32).prop_map(|(q, k)| q.scale(10f64.powi(k)))
}

fn unit() -> impl Strategy<Value = Quaternion> {
    moderate().prop_map(|q| q.normalize().unwrap())
}

fn wild_q() -> impl Strategy<Value = Quaternion> {
    [wild(), wild(), wild(), wild()].prop_map(|c| Quaternion::from_wxyz(c[0], c[1], c[2], c[3]))
}

fn ok_q(r: Result<Quaternion>) {
    if let Ok(q) = r {
        assert!(q.is_finite(), "non-finite result {q:?}");
    }
}

fn ok_f(r: Result<f64>) {
    if let Ok(x) = r {
        assert!(x.is_finite(), "non-finite result {x}");
    }
}

proptest! {
    #[test]
    fn times_inverse_is_one(q in scaled()) {
        let inv = q.inverse().unwrap();
        assert_q(q.mul(inv).unwrap(), Quaternion::IDENTITY, 8.0 * EPS);
        assert_q(inv.mul(q).unwrap(), Quaternion::IDENTITY, 8.0 * EPS);
    }

    #[test]
    fn multiplication_is_associative(a in scaled(), b in moderate(), c in scaled()) {
        let l = a.mul(b).unwrap().mul(c).unwrap();
        let r = a.mul(b.mul(c).unwrap()).unwrap();
        assert_q(l, r, 16.0 * EPS * norm(a) * norm(b) * norm(c));
    }

    #[test]
    fn norm_is_multiplicative(a in scaled(), b in scaled()) {
        let (na, nb, nab) = (norm(a), norm(b), norm(a.mul(b).unwrap()));
        prop_assert!((nab - na * nb).abs() <= 8.0 * EPS * na * nb, "{nab} vs {}", na * nb);
    }

    #[test]
    fn divisions_undo_products(a in scaled(), b in scaled()) {
        let tol = 16.0 * EPS * norm(b);
        assert_q(a.mul(a.divide_left(b).unwrap()).unwrap(), b, tol);
        assert_q(b.divide_right(a).unwrap().mul(a).unwrap(), b, tol);
        let tol = 16.0 * EPS * norm(b) / norm(a);
        assert_q(a.divide_left(b).unwrap(), a.inverse().unwrap().mul(b).unwrap(), tol);
    }

    #[test]
    fn conjugate_dot_and_norm_agree(a in scaled()) {
        let n = norm(a);
        let d = a.dot(a).unwrap();
        prop_assert!((d.sqrt() - n).abs() <= 4.0 * EPS * n);
        let p = a.mul(a.conjugate().unwrap()).unwrap();
        assert_q(p, Quaternion::from_wxyz(d, 0.0, 0.0, 0.0), 8.0 * EPS * d);
    }

    #[test]
    fn exp_inverts_ln(q in scaled()) {
        let l = q.ln().unwrap();
        // e^{ln|q|}: the absolute error of ln|q| (up to ~345 for 1e150) becomes relative.
        let tol = (8.0 + 2.0 * l.w.abs()) * EPS * norm(q);
        assert_q(l.exp().unwrap(), q, tol);
    }

    #[test]
    fn ln_inverts_exp(v in [-3.0..3.0f64, -1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]) {
        // The principal branch: |v| < π.
        let q = Quaternion::from_wxyz(v[0], v[1], v[2], v[3]);
        assert_q(q.exp().unwrap().ln().unwrap(), q, 16.0 * EPS);
    }

    #[test]
    fn power_zero_one_and_half(q in unit(), s in -150..=150i32) {
        assert_eq!(q.powf(0.0).unwrap(), Quaternion::IDENTITY);
        assert_q(q.powf(1.0).unwrap(), q, 8.0 * EPS);
        // The scale of q does not matter to the power (q/|q| is taken first).
        let big = q.scale(10f64.powi(s));
        assert_q(big.powf(1.0).unwrap(), q, 8.0 * EPS);
        let h = q.powf(0.5).unwrap();
        assert_q(h.mul(h).unwrap(), q, 16.0 * EPS);
    }

    #[test]
    fn normalize_keeps_sign_and_direction(q in scaled()) {
        let u = q.normalize().unwrap();
        prop_assert!((norm(u) - 1.0).abs() <= 2.0 * EPS);
        prop_assert!(u.dot(q).unwrap() > 0.0);
    }

    /// Every public algebra function, fed anything: no panic; an error, or a finite result.
    #[test]
    fn arbitrary_input_never_yields_non_finite(a in wild_q(), b in wild_q(), t in wild()) {
        ok_q(a.add(b));
        ok_q(a.sub(b));
        ok_q(a.mul(b));
        ok_q(a.conjugate());
        ok_f(a.norm());
        ok_q(a.normalize());
        ok_q(a.inverse());
        ok_q(a.divide_left(b));
        ok_q(a.divide_right(b));
        ok_f(a.dot(b));
        ok_q(a.exp());
        ok_q(a.ln());
        ok_q(a.powf(t));
        if !a.is_finite() {
            prop_assert_eq!(a.conjugate().unwrap_err().code, ErrorCode::NonFiniteInput);
            prop_assert_eq!(a.ln().unwrap_err().code, ErrorCode::NonFiniteInput);
        }
    }
}
