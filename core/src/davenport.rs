//! Davenport angles: three rotations about arbitrary axes n₁, n₂, n₃ with n₁ ⊥ n₂ and n₂ ⊥ n₃,
//! as scipy's `Rotation.from_davenport` / `as_davenport`. Euler angles are the special case of
//! coordinate axes. Extrinsic (fixed axes) angles (a, b, c) are R = R(n₃, c) R(n₂, b) R(n₁, a);
//! intrinsic (rotating axes) ones are R = R(n₁, a) R(n₂, b) R(n₃, c), as for Euler angles.
//!
//! Back from a rotation, the method is the general one of Bernardes & Viollet (PLoS ONE
//! 17(11): e0276302, 2022), which scipy follows: n₃ lies in the plane of n₁ and e = n₁ × n₂
//! (it is orthogonal to n₂), at the angle λ = atan2(n₃·e, n₃·n₁) from n₁, so
//! R(n₃, c) = R(n₂, −λ) R(n₁, c) R(n₂, λ), and R(n₂, λ)·R is the proper Euler rotation
//! R(n₁, c) R(n₂, b + λ) R(n₁, a). Its angles are the existing proper-Euler code's, applied to
//! the quaternion's components in the orthonormal frame (n₁, n₂, e), so the gimbal-lock rule
//! and the exact-singularity choice are the Euler angles' to the letter.

use std::f64::consts::PI;

use crate::error::{Error, ErrorCode, Result};
use crate::euler::{EulerAngles, EulerSequence, euler_angles};
use crate::quaternion::{Quaternion, direction, hamilton};
use crate::rotation::{Rotation, Vec3};

/// The largest |n̂ᵢ·n̂ᵢ₊₁| accepted for adjacent axes, scipy's threshold. Axes this close to
/// orthogonal give angles that reproduce the rotation to about this error.
pub const ORTHOGONALITY_TOLERANCE: f64 = 1e-7;

/// Three unit axes with adjacent ones orthogonal, and their order. The fields are private so
/// that every value has been checked: build one with [`DavenportAxes::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DavenportAxes {
    /// n̂₁, n̂₂, n̂₃ in sequence order, each of norm 1 to rounding.
    axes: [Vec3; 3],
    /// true: about the rotating axes; false: about the fixed axes.
    intrinsic: bool,
}

impl DavenportAxes {
    /// Normalises the three axes (in the scaled frame, so 1e-200 and 1e200 are fine) and
    /// checks them: finite (`non_finite_input`), non-zero and adjacent ones orthogonal within
    /// [`ORTHOGONALITY_TOLERANCE`] (`invalid_axis`, naming `axes[i]`).
    pub fn new(axes: [Vec3; 3], intrinsic: bool) -> Result<DavenportAxes> {
        let mut unit = [[0.0; 3]; 3];
        for (i, a) in axes.iter().enumerate() {
            if !a.iter().all(|x| x.is_finite()) {
                return Err(Error::new(ErrorCode::NonFiniteInput, "axes must be finite")
                    .at(format!("axes[{i}]")));
            }
            let m = a.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let d = if m < f64::MIN_POSITIVE { None } else { direction(*a) };
            let Some((u, _, _)) = d else {
                return Err(Error::new(ErrorCode::InvalidAxis, "a zero axis has no direction")
                    .at(format!("axes[{i}]")));
            };
            unit[i] = u;
        }
        for i in 0..2 {
            let c = dot(unit[i], unit[i + 1]);
            if c.abs() > ORTHOGONALITY_TOLERANCE {
                return Err(Error::new(
                    ErrorCode::InvalidAxis,
                    format!(
                        "adjacent Davenport axes must be orthogonal: axes {i} and {} have \
                         cos = {c:e} (the limit is {ORTHOGONALITY_TOLERANCE:e})",
                        i + 1
                    ),
                )
                .at(format!("axes[{}]", i + 1)));
            }
        }
        Ok(DavenportAxes { axes: unit, intrinsic })
    }

    /// The unit axes, in sequence order.
    #[must_use]
    pub const fn axes(self) -> [Vec3; 3] {
        self.axes
    }

    /// true: about the rotating axes (intrinsic); false: about the fixed axes (extrinsic).
    #[must_use]
    pub const fn is_intrinsic(self) -> bool {
        self.intrinsic
    }
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// [cos(θ/2), sin(θ/2)·n̂] for a unit axis.
fn about(n: Vec3, angle: f64) -> Quaternion {
    let (s, c) = (0.5 * angle).sin_cos();
    Quaternion::from_wxyz(c, s * n[0], s * n[1], s * n[2])
}

/// The proper Euler sequence the decomposition reduces to: "xyx" in the frame (n₁, n₂, e),
/// or "XYX" for intrinsic axes, so that the angles come back in sequence order and the
/// exact-singularity rule (the third angle is 0) is the Euler angles' in sequence order too.
fn xyx(intrinsic: bool) -> EulerSequence {
    EulerSequence::all()[if intrinsic { 6 } else { 18 }]
}

impl Rotation {
    /// The rotation of Davenport angles (radians, in sequence order), canonical.
    ///
    /// ```
    /// use versor_core::{DavenportAxes, EulerSequence, Rotation};
    ///
    /// // Coordinate axes give Euler angles: intrinsic z, y, x is "ZYX".
    /// let axes = DavenportAxes::new([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]], true)?;
    /// let d = Rotation::from_davenport(axes, [0.3, -0.2, 0.1])?;
    /// let e = Rotation::from_euler("ZYX".parse::<EulerSequence>()?, [0.3, -0.2, 0.1])?;
    /// assert!(d.angle_to(e) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_davenport(axes: DavenportAxes, angles: Vec3) -> Result<Rotation> {
        if !angles.iter().all(|a| a.is_finite()) {
            return Err(Error::new(ErrorCode::NonFiniteInput, "Davenport angles must be finite")
                .at("angles"));
        }
        let e = |k: usize| about(axes.axes[k], angles[k]);
        let q = if axes.intrinsic {
            hamilton(hamilton(e(0), e(1)), e(2))
        } else {
            hamilton(hamilton(e(2), e(1)), e(0))
        };
        // A product of unit quaternions is unit to rounding.
        Ok(Rotation::from_unit_unchecked(q.canonical()))
    }

    /// The Davenport angles of the rotation about `axes`: the first and third in [−π, π], the
    /// second in [−λ, π − λ] where λ = atan2(n₃·(n₁×n₂), n₃·n₁) ∈ [0, π] (n₂ is taken as −n₂
    /// when that angle is negative, and the middle angle negated back, as scipy does), so
    /// Tait–Bryan-like axes (λ = π/2) give [−π/2, π/2] and proper ones (λ = 0) [0, π].
    /// `gimbal_lock` when the middle angle is within 1e-7 rad of an end of that range.
    ///
    /// ```
    /// use versor_core::{DavenportAxes, Rotation};
    ///
    /// let s = std::f64::consts::FRAC_1_SQRT_2;
    /// let axes = DavenportAxes::new([[s, s, 0.0], [0.0, 0.0, 1.0], [s, -s, 0.0]], false)?;
    /// let r = Rotation::from_davenport(axes, [0.4, 0.5, -0.6])?;
    /// let d = r.to_davenport(axes);
    /// assert!(!d.gimbal_lock);
    /// assert!(Rotation::from_davenport(axes, d.angles)?.angle_to(r) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_davenport(self, axes: DavenportAxes) -> EulerAngles {
        // Work in extrinsic order: intrinsic (n₁, n₂, n₃) is extrinsic (n₃, n₂, n₁) reversed.
        let [n1, mut n2, n3] =
            if axes.intrinsic { [axes.axes[2], axes.axes[1], axes.axes[0]] } else { axes.axes };
        let mut e = cross(n1, n2);
        let mut lambda = f64::atan2(dot(n3, e), dot(n3, n1));
        let flipped = lambda < 0.0;
        if flipped {
            n2 = n2.map(|c| -c);
            e = e.map(|c| -c);
            lambda = -lambda;
        }
        let t = hamilton(about(n2, lambda), self.quaternion());
        let v = [t.x, t.y, t.z];
        let (ang, gimbal_lock) =
            euler_angles([t.w, dot(v, n1), dot(v, n2), dot(v, e)], xyx(axes.intrinsic));
        let mut middle = ang[1] - lambda;
        if flipped {
            middle = -middle;
        }
        // The middle angle is within [−π, π] by construction; +0 for −0.
        let middle = middle.clamp(-PI, PI) + 0.0;
        EulerAngles { angles: [ang[0], middle, ang[2]], gimbal_lock }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::tests::assert_close;

    fn axes(a: [Vec3; 3], intrinsic: bool) -> DavenportAxes {
        DavenportAxes::new(a, intrinsic).unwrap()
    }

    const X: Vec3 = [1.0, 0.0, 0.0];
    const Y: Vec3 = [0.0, 1.0, 0.0];
    const Z: Vec3 = [0.0, 0.0, 1.0];

    #[test]
    fn xyx_is_the_extrinsic_proper_sequence() {
        assert_eq!(xyx(false).to_string(), "xyx");
        assert_eq!(xyx(true).to_string(), "XYX");
    }

    #[test]
    fn coordinate_axes_agree_with_euler_angles() {
        let basis = [X, Y, Z];
        let angles = [0.7, -0.4, 2.9];
        for seq in EulerSequence::all() {
            let a = axes(seq.axes().map(|i| basis[i]), seq.is_intrinsic());
            let d = Rotation::from_davenport(a, angles).unwrap();
            let e = Rotation::from_euler(seq, angles).unwrap();
            assert!(d.angle_to(e) < 1e-15, "{seq}");
            let back = d.to_davenport(a);
            let want = e.to_euler(seq);
            assert_close(back.angles, want.angles, 1e-14);
            assert_eq!(back.gimbal_lock, want.gimbal_lock, "{seq}");
        }
    }

    #[test]
    fn oblique_axes_round_trip_in_both_orders() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for (a, intrinsic) in [
            ([[s, s, 0.0], Z, [s, -s, 0.0]], false),
            ([[0.0, 0.6, 0.8], X, [0.0, 0.8, -0.6]], true),
        ] {
            let a = axes(a, intrinsic);
            for angles in [[0.1, 0.2, 0.3], [-3.0, 1.2, 2.5], [2.0, -1.5, -0.1]] {
                let r = Rotation::from_davenport(a, angles).unwrap();
                let d = r.to_davenport(a);
                assert!(Rotation::from_davenport(a, d.angles).unwrap().angle_to(r) < 1e-14);
            }
        }
    }

    #[test]
    fn gimbal_lock_is_flagged_and_still_reproduces_the_rotation() {
        // n₃ at λ = π/3 from n₁: the middle angle's ends are −π/3 and 2π/3.
        let (c, s) = (0.5, 3f64.sqrt() / 2.0);
        let a = axes([X, Y, [c, 0.0, s]], false);
        for b in [-std::f64::consts::FRAC_PI_3, 2.0 * std::f64::consts::FRAC_PI_3] {
            let r = Rotation::from_davenport(a, [0.3, b, 0.2]).unwrap();
            let d = r.to_davenport(a);
            assert!(d.gimbal_lock);
            assert!(Rotation::from_davenport(a, d.angles).unwrap().angle_to(r) < 1e-7);
        }
    }

    #[test]
    fn bad_axes_are_typed_errors() {
        let e = DavenportAxes::new([X, [1.0, 1e-3, 0.0], Z], false).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidAxis, Some("axes[1]")));
        let e = DavenportAxes::new([X, Y, [0.0; 3]], false).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidAxis, Some("axes[2]")));
        let e = DavenportAxes::new([X, [f64::NAN, 0.0, 0.0], Z], true).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        // Large and tiny axes normalise without overflow.
        assert!(DavenportAxes::new([[1e300, 0.0, 0.0], [0.0, 1e-300, 0.0], Z], false).is_ok());
    }
}
