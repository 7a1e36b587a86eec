//! Rotations: unit quaternions under the contract's conventions (active rotation of column
//! vectors, v' = q v q* = R v; R(a·b) = R(a) R(b)).

use crate::error::{Error, ErrorCode, Result};
use crate::quaternion::Quaternion;

pub type Vec3 = [f64; 3];
/// Row-major: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// A unit quaternion. The only way in is [`Rotation::new`] (or a constructor that produces a
/// unit quaternion by construction), so every `Rotation` is finite and of norm 1 to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    q: Quaternion,
}

impl Rotation {
    pub const IDENTITY: Rotation = Rotation { q: Quaternion::IDENTITY };

    /// Normalises q. Zero, subnormal-only and non-finite quaternions are `invalid_quaternion`:
    /// they have no direction worth trusting. The scaling by a power of two is exact, so
    /// 1e-150 and 1e150 normalise as accurately as 1.
    pub fn new(q: Quaternion) -> Result<Rotation> {
        if !q.is_finite() {
            return Err(Error::new(
                ErrorCode::InvalidQuaternion,
                "a quaternion used as a rotation must be finite",
            ));
        }
        let m = q.max_abs();
        if m < f64::MIN_POSITIVE {
            return Err(Error::new(
                ErrorCode::InvalidQuaternion,
                "a zero (or subnormal-only) quaternion has no rotation",
            ));
        }
        let s = pow2_scale(m);
        let p = q.scale(s);
        let n = (p.w * p.w + p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
        Ok(Rotation { q: Quaternion::from_wxyz(p.w / n, p.x / n, p.y / n, p.z / n) })
    }

    /// For constructors whose output is unit by construction (to rounding).
    #[must_use]
    pub(crate) const fn from_unit_unchecked(q: Quaternion) -> Rotation {
        Rotation { q }
    }

    #[must_use]
    pub const fn quaternion(self) -> Quaternion {
        self.q
    }
}

/// A power of two 2^k such that m·2^k lies in [1, 2): multiplying by it is exact, and squares of
/// the scaled components can neither overflow nor underflow.
#[must_use]
pub(crate) fn pow2_scale(m: f64) -> f64 {
    debug_assert!(m.is_finite() && m >= f64::MIN_POSITIVE);
    let exp = ((m.to_bits() >> 52) & 0x7ff) as i32 - 1023;
    // 2^-exp may itself be out of range for exp = -1022 ... 1023 only at the ends; split it.
    let half = -exp / 2;
    f64::powi(2.0, half) * f64::powi(2.0, -exp - half)
}
