//! Shared by the core's integration tests: comparisons up to sign and a wild-f64 strategy.
#![allow(dead_code)]

use proptest::prelude::*;
use versor_core::Quaternion;

/// max |a − b| over components, up to the sign of the quaternion (q and −q are one rotation).
pub fn diff_up_to_sign(a: Quaternion, b: Quaternion) -> f64 {
    let m = |s: f64| {
        (a.w - s * b.w)
            .abs()
            .max((a.x - s * b.x).abs())
            .max((a.y - s * b.y).abs())
            .max((a.z - s * b.z).abs())
    };
    m(1.0).min(m(-1.0))
}

/// The contract's canonical sign: w > 0, or where w = 0 the first non-zero of x, y, z positive.
pub fn is_canonical(q: Quaternion) -> bool {
    q.w > 0.0
        || (q.w == 0.0 && (q.x > 0.0 || (q.x == 0.0 && (q.y > 0.0 || (q.y == 0.0 && q.z > 0.0)))))
}

/// Any f64, weighted towards the troublesome ones.
pub fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => proptest::num::f64::ANY,
        1 => Just(1e308),
        1 => Just(-1e308),
        1 => Just(1e-310),
        1 => Just(f64::MAX),
        1 => Just(-0.0),
        1 => Just(f64::MIN_POSITIVE),
        2 => -10.0..10.0f64,
    ]
}
