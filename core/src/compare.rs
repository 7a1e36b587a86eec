//! Comparing rotations: scipy's `Rotation.approx_equal`, with the angle that decided it.

use crate::error::{Error, ErrorCode, Result};
use crate::rotation::Rotation;

/// scipy's default `atol` for `approx_equal`, in radians.
pub const DEFAULT_ATOL: f64 = 1e-8;

/// The verdict of [`Rotation::approx_equal`] and the angle it rests on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// angle < atol (strictly, as scipy).
    pub equal: bool,
    /// The angle of self⁻¹·b in [0, π]: what [`Rotation::angle_to`] gives.
    pub angle: f64,
}

impl Rotation {
    /// Whether self and b are the same rotation within `atol` radians (q and −q are equal):
    /// the angle of self⁻¹·b is below `atol`. scipy measures b·self⁻¹, which has the same
    /// angle exactly (conjugate rotations) and to rounding in f64. `atol` must be finite and
    /// ≥ 0 (`malformed_request`, naming `atol`); 0 makes nothing equal, as scipy's strict `<`.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([0.0, 0.0, 1.0], 0.5)?;
    /// let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], 0.5 + 1e-9)?;
    /// assert!(a.approx_equal(b, 1e-8)?.equal);
    /// assert!(!a.approx_equal(b, 1e-10)?.equal);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn approx_equal(self, b: Rotation, atol: f64) -> Result<Comparison> {
        check_atol(atol)?;
        let angle = self.angle_to(b);
        Ok(Comparison { equal: angle < atol, angle })
    }
}

/// `atol` is finite and ≥ 0.
pub fn check_atol(atol: f64) -> Result<()> {
    if atol.is_finite() && atol >= 0.0 {
        Ok(())
    } else {
        Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("atol must be a finite number >= 0, not {atol}"),
        )
        .at("atol"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quaternion::Quaternion;

    #[test]
    fn sign_does_not_matter_and_atol_is_strict() {
        let q = Quaternion::from_wxyz(0.5, 0.5, -0.5, 0.5);
        let a = Rotation::new(q).unwrap();
        let b = Rotation::new(q.scale(-3.0)).unwrap();
        let c = a.approx_equal(b, DEFAULT_ATOL).unwrap();
        assert!(c.equal && c.angle < 1e-15);
        assert!(!a.approx_equal(a, 0.0).unwrap().equal);
    }

    #[test]
    fn bad_atol_is_malformed() {
        let a = Rotation::IDENTITY;
        for atol in [-1e-9, f64::NAN, f64::INFINITY] {
            let e = a.approx_equal(a, atol).unwrap_err();
            assert_eq!((e.code, e.field.as_deref()), (ErrorCode::MalformedRequest, Some("atol")));
        }
    }
}
