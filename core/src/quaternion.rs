//! The quaternion q = w + x i + y j + z k (Hamilton: i² = j² = k² = ijk = −1, so ij = k) and its
//! algebra. Nothing here normalises except `normalize` and `powf` (which is defined on q/|q|): a
//! quaternion is four numbers until it is used as a rotation (see [`crate::rotation::Rotation`]).
//!
//! Every operation checks its inputs (non-finite → `non_finite_input`) and its result (not
//! finite → `overflow`), so no NaN or infinity ever leaves this module.

use crate::error::{Error, ErrorCode, Result};
use crate::exact::{
    Halves, cos_sinc_of_norm, div2, sum_sq2, sum3, sum3_2, sum4, two_prod, two_sum,
};
use crate::lanes::{Lane, finite as finite_lanes};
use crate::rotation::Rotation;
use crate::scale::{P20, exponent, ldexp};

/// A quaternion with named components, so scalar-first / scalar-last order cannot be confused.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Quaternion {
    /// The scalar (real) part; cos(θ/2) for a unit quaternion rotating by θ.
    pub w: f64,
    /// The coefficient of i; with y and z the vector part, sin(θ/2)·axis for a rotation.
    pub x: f64,
    /// The coefficient of j.
    pub y: f64,
    /// The coefficient of k.
    pub z: f64,
}

impl Quaternion {
    /// 1, the multiplicative identity: as a rotation, the rotation by 0.
    pub const IDENTITY: Quaternion = Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 };
    /// 0, the additive identity. Not a rotation: `invalid_quaternion` wherever one is needed.
    pub const ZERO: Quaternion = Quaternion { w: 0.0, x: 0.0, y: 0.0, z: 0.0 };

    /// Scalar-first order, the contract's (and the wire's default layout).
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
    /// assert_eq!((q.w, q.x, q.y, q.z), (1.0, 2.0, 3.0, 4.0));
    /// assert_eq!(q, Quaternion::from_xyzw(2.0, 3.0, 4.0, 1.0));
    /// ```
    #[must_use]
    pub const fn from_wxyz(w: f64, x: f64, y: f64, z: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// Scalar-last order, as scipy, ROS and Eigen's storage use.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// // k, written scalar-last.
    /// let k = Quaternion::from_xyzw(0.0, 0.0, 1.0, 0.0);
    /// assert_eq!(k.to_wxyz(), [0.0, 0.0, 0.0, 1.0]);
    /// ```
    #[must_use]
    pub const fn from_xyzw(x: f64, y: f64, z: f64, w: f64) -> Self {
        Quaternion { w, x, y, z }
    }

    /// The components scalar-first, `[w, x, y, z]`: [`Quaternion::from_wxyz`]'s inverse.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
    /// assert_eq!(q.to_wxyz(), [1.0, 2.0, 3.0, 4.0]);
    /// ```
    #[must_use]
    pub const fn to_wxyz(self) -> [f64; 4] {
        [self.w, self.x, self.y, self.z]
    }

    /// The components scalar-last, `[x, y, z, w]`, for scipy, ROS and Eigen.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
    /// assert_eq!(q.to_xyzw(), [2.0, 3.0, 4.0, 1.0]);
    /// let [x, y, z, w] = q.to_xyzw();
    /// assert_eq!(Quaternion::from_xyzw(x, y, z, w), q);
    /// ```
    #[must_use]
    pub const fn to_xyzw(self) -> [f64; 4] {
        [self.x, self.y, self.z, self.w]
    }

    /// No component is NaN or ±∞: what every operation checks its inputs for
    /// (`non_finite_input` otherwise).
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// assert!(Quaternion::from_wxyz(1e308, 0.0, -1e308, 0.0).is_finite());
    /// assert!(!Quaternion::from_wxyz(1.0, f64::NAN, 0.0, 0.0).is_finite());
    /// assert!(!Quaternion::from_wxyz(1.0, 0.0, 0.0, f64::NEG_INFINITY).is_finite());
    /// ```
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }

    /// The largest |component|: the magnitude the scaled algorithms bring into [1, 2) by a
    /// power of two, and 0 only for a zero quaternion.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// assert_eq!(Quaternion::from_wxyz(1.0, -3.0, 2.0, 0.0).max_abs(), 3.0);
    /// assert_eq!(Quaternion::ZERO.max_abs(), 0.0);
    /// ```
    #[must_use]
    pub fn max_abs(self) -> f64 {
        self.w.abs().max(self.x.abs()).max(self.y.abs()).max(self.z.abs())
    }

    /// q and −q are the same rotation; the canonical one has w > 0, or, where w = 0, the first
    /// non-zero of x, y, z positive. Negative zeros are turned into +0 so that the canonical
    /// form is unique to the bit.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let q = Quaternion::from_wxyz(-0.5, 0.5, -0.5, 0.5).canonical();
    /// assert_eq!(q.to_wxyz(), [0.5, -0.5, 0.5, -0.5]);
    /// // w = 0: the first non-zero of x, y, z decides, and no −0 is left.
    /// let q = Quaternion::from_wxyz(-0.0, 0.0, -1.0, 0.0).canonical();
    /// assert_eq!(q.to_wxyz(), [0.0, 0.0, 1.0, 0.0]);
    /// assert!(q.to_wxyz().iter().all(|c| c.is_sign_positive()));
    /// ```
    #[must_use]
    pub fn canonical(self) -> Self {
        let negate = if self.w != 0.0 {
            self.w < 0.0
        } else if self.x != 0.0 {
            self.x < 0.0
        } else if self.y != 0.0 {
            self.y < 0.0
        } else {
            self.z < 0.0
        };
        let q = if negate { self.scale(-1.0) } else { self };
        Quaternion { w: q.w + 0.0, x: q.x + 0.0, y: q.y + 0.0, z: q.z + 0.0 }
    }

    /// Every component times `s`, unchecked: the four products, which may overflow to ∞ (the
    /// checked operations then refuse the result). Scaling by a power of two is exact.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0).scale(0.5);
    /// assert_eq!(q.to_wxyz(), [0.5, 1.0, 1.5, 2.0]);
    /// ```
    #[must_use]
    pub fn scale(self, s: f64) -> Self {
        Quaternion { w: self.w * s, x: self.x * s, y: self.y * s, z: self.z * s }
    }
}

impl Quaternion {
    /// The vector part [x, y, z].
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// assert_eq!(Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0).vector(), [2.0, 3.0, 4.0]);
    /// ```
    #[must_use]
    pub const fn vector(self) -> [f64; 3] {
        [self.x, self.y, self.z]
    }

    /// a + b, component-wise. Overflow only when the exact sum is beyond f64::MAX.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// assert_eq!(qa.add(qb)?.to_wxyz(), [3.0, 1.0, -2.0 * 3f64.sqrt(), 0.0]);
    /// let big = Quaternion::from_wxyz(1e308, 0.0, 0.0, 0.0);
    /// assert_eq!(big.add(big).unwrap_err().code, ErrorCode::Overflow);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[allow(clippy::should_implement_trait)] // fallible: `std::ops` cannot return Result
    pub fn add(self, b: Quaternion) -> Result<Quaternion> {
        check(self, "a")?;
        check(b, "b")?;
        let r = Quaternion::from_wxyz(self.w + b.w, self.x + b.x, self.y + b.y, self.z + b.z);
        finite(r, "sum")
    }

    /// a − b, component-wise.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// assert_eq!(qa.sub(qb)?.to_wxyz(), [-1.0, 1.0, 2.0 * 3f64.sqrt(), 0.0]);
    /// assert_eq!(qa.sub(qa)?, Quaternion::ZERO);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[allow(clippy::should_implement_trait)] // fallible: `std::ops` cannot return Result
    pub fn sub(self, b: Quaternion) -> Result<Quaternion> {
        check(self, "a")?;
        check(b, "b")?;
        let r = Quaternion::from_wxyz(self.w - b.w, self.x - b.x, self.y - b.y, self.z - b.z);
        finite(r, "difference")
    }

    /// The Hamilton product self·b. Computed in the scaled frame: a single term a_i·b_j can
    /// overflow while the product is finite (|a_i b_j| ≤ |a||b| = |ab|, but the largest
    /// component of ab may be as small as |ab|/2), and tiny factors must not underflow to zero early.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// // The lecture's qa·qb, and Hamilton's ij = k.
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// let s = 2.0 * 3f64.sqrt();
    /// assert_eq!(qa.mul(qb)?.to_wxyz(), [2.0, 2.0, -s, -s]);
    /// let i = Quaternion::from_wxyz(0.0, 1.0, 0.0, 0.0);
    /// let j = Quaternion::from_wxyz(0.0, 0.0, 1.0, 0.0);
    /// assert_eq!(i.mul(j)?.to_wxyz(), [0.0, 0.0, 0.0, 1.0]);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[allow(clippy::should_implement_trait)] // fallible: `std::ops` cannot return Result
    pub fn mul(self, b: Quaternion) -> Result<Quaternion> {
        check(self, "a")?;
        check(b, "b")?;
        match (split_q(self), split_q(b)) {
            (Some((pa, ea)), Some((pb, eb))) => {
                finite(ldexp_q(hamilton(pa, pb), ea + eb), "product")
            }
            // One factor is zero: the plain product is exact (signed zeros).
            _ => Ok(hamilton(self, b)),
        }
    }

    /// q* = [w, −v].
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// assert_eq!(qa.conjugate()?.to_wxyz(), [1.0, -1.0, 0.0, 0.0]);
    /// // q·q* = |q|², a real number.
    /// assert_eq!(qa.mul(qa.conjugate()?)?.to_wxyz(), [2.0, 0.0, 0.0, 0.0]);
    /// let nan = Quaternion::from_wxyz(f64::NAN, 0.0, 0.0, 0.0);
    /// assert_eq!(nan.conjugate().unwrap_err().code, ErrorCode::NonFiniteInput);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn conjugate(self) -> Result<Quaternion> {
        check(self, "q")?;
        Ok(Quaternion::from_wxyz(self.w, -self.x, -self.y, -self.z))
    }

    /// |q|, scaled: 1e300 components give 2e300, not infinity.
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// assert!((qb.norm()? - 4.0).abs() < 1e-15);
    /// let huge = Quaternion::from_wxyz(1e300, 1e300, 1e300, 1e300);
    /// assert!((huge.norm()? / 2e300 - 1.0).abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn norm(self) -> Result<f64> {
        check(self, "q")?;
        let n = norm_of(self.to_wxyz());
        if n.is_finite() { Ok(n) } else { Err(overflow("norm")) }
    }

    /// q / |q|, the sign kept. Zero and subnormal-only quaternions are `invalid_quaternion`,
    /// as for every quaternion used as a rotation.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let u = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0).normalize()?;
    /// let h = std::f64::consts::FRAC_1_SQRT_2;
    /// assert!((u.w - h).abs() < 1e-15 && (u.x - h).abs() < 1e-15);
    /// let e = Quaternion::ZERO.normalize().unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn normalize(self) -> Result<Quaternion> {
        check(self, "q")?;
        Rotation::new(self).map(Rotation::quaternion).map_err(|e| e.at("q"))
    }

    /// q⁻¹ = q*/|q|². With q = p·2^e: q⁻¹ = (p*/|p|²)·2^−e, so 1e-200 and 1e200 invert without
    /// their squares underflowing or overflowing.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// assert_eq!(qa.inverse()?.to_wxyz(), [0.5, -0.5, 0.0, 0.0]);
    /// assert_eq!(qa.mul(qa.inverse()?)?, Quaternion::IDENTITY);
    /// let e = Quaternion::ZERO.inverse().unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn inverse(self) -> Result<Quaternion> {
        check(self, "q")?;
        let (p, e) = split_q(self).ok_or_else(|| zero_quaternion("q"))?;
        let n2 = sum_sq(p.to_wxyz());
        let r = Quaternion::from_wxyz(p.w / n2, -p.x / n2, -p.y / n2, -p.z / n2);
        finite(ldexp_q(r, -e), "inverse")
    }

    /// self⁻¹·b = self*·b / |self|², all in the scaled frame, so that a⁻¹ need not be
    /// representable on its own for the quotient to be.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// // a·(a⁻¹·b) = b.
    /// let back = qa.mul(qa.divide_left(qb)?)?;
    /// assert!(back.sub(qb)?.max_abs() < 1e-15);
    /// let e = Quaternion::ZERO.divide_left(qb).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn divide_left(self, b: Quaternion) -> Result<Quaternion> {
        check(self, "a")?;
        check(b, "b")?;
        let (pa, ea) = split_q(self).ok_or_else(|| zero_quaternion("a"))?;
        let Some((pb, eb)) = split_q(b) else {
            return Ok(Quaternion::ZERO);
        };
        finite(ldexp_q(quotient(conj(pa), pb, pa), eb - ea), "quotient")
    }

    /// self·b⁻¹ = self·b* / |b|², scaled as [`Quaternion::divide_left`].
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// // (a·b⁻¹)·b = a.
    /// let back = qa.divide_right(qb)?.mul(qb)?;
    /// assert!(back.sub(qa)?.max_abs() < 1e-15);
    /// let e = qa.divide_right(Quaternion::ZERO).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn divide_right(self, b: Quaternion) -> Result<Quaternion> {
        check(self, "a")?;
        check(b, "b")?;
        let (pb, eb) = split_q(b).ok_or_else(|| zero_quaternion("b"))?;
        let Some((pa, ea)) = split_q(self) else {
            return Ok(Quaternion::ZERO);
        };
        finite(ldexp_q(quotient(pa, conj(pb), pb), ea - eb), "quotient")
    }

    /// The 4-D dot product, scaled like [`Quaternion::mul`], rounded once but for a term of
    /// order ε³·|a||b| (the products are exact and summed to three times the precision), so
    /// that it keeps its relative accuracy where it cancels (nearly orthogonal quaternions).
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// assert_eq!(qa.dot(qb)?, 2.0);
    /// assert_eq!(qa.dot(qa)?, 2.0); // |qa|²
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn dot(self, b: Quaternion) -> Result<f64> {
        check(self, "a")?;
        check(b, "b")?;
        let (Some((pa, ea)), Some((pb, eb))) = (split_q(self), split_q(b)) else {
            return Ok(0.0);
        };
        let (a, b) = (pa.to_wxyz(), pb.to_wxyz());
        let p = [0, 1, 2, 3].map(|i| two_prod::<false>(a[i], b[i]));
        let d = sum3([p[0].0, p[1].0, p[2].0, p[3].0, p[0].1, p[1].1, p[2].1, p[3].1]);
        let d = ldexp(d, ea + eb);
        if d.is_finite() { Ok(d) } else { Err(overflow("dot product")) }
    }

    /// e^q = e^w [cos|v|, sin|v|·v/|v|]. For |v| < 1 the vector part is v·sinc|v| (v is exact,
    /// sinc needs no division near 0); for |v| ≥ 1, |v| is carried to twice the precision
    /// (its rounding would be multiplied by |v| in cos and sin); beyond 2^20 the vector part is
    /// (v/|v|)·sin|v|, which avoids forming sin|v|/|v| when that would be subnormal.
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::{ErrorCode, Quaternion};
    ///
    /// // e^(iπ/2) = i.
    /// let q = Quaternion::from_wxyz(0.0, FRAC_PI_2, 0.0, 0.0).exp()?;
    /// assert!(q.sub(Quaternion::from_wxyz(0.0, 1.0, 0.0, 0.0))?.max_abs() < 1e-15);
    /// let e = Quaternion::from_wxyz(1000.0, 0.0, 0.0, 0.0).exp().unwrap_err();
    /// assert_eq!(e.code, ErrorCode::Overflow);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn exp(self) -> Result<Quaternion> {
        check(self, "q")?;
        let v = self.vector();
        let n = norm_of(v);
        if !n.is_finite() {
            return Err(overflow("angle |v|"));
        }
        let (c, s) = if n < 1.0 {
            let k = sinc(n);
            (n.cos(), v.map(|x| x * k))
        } else if n < P20 {
            let (c, k) = cos_sinc_of_norm(v, 1.0);
            (c, v.map(|x| x * k))
        } else {
            let sn = n.sin();
            (n.cos(), v.map(|x| x / n * sn))
        };
        // e^w overflows for w > 709.78, yet e^w·cos|v| may still be finite; e^w = (e^{w/2})².
        let ew = |x: f64| {
            if self.w > 709.0 {
                let h = (0.5 * self.w).exp();
                h * (h * x)
            } else {
                self.w.exp() * x
            }
        };
        finite(Quaternion::from_wxyz(ew(c), ew(s[0]), ew(s[1]), ew(s[2])), "exponential")
    }

    /// The principal logarithm [ln|q|, atan2(|v|, w)·v/|v|], so exp(ln q) = q. atan2 keeps the
    /// angle accurate both near 0 and near π, where acos(w/|q|) would lose half the digits.
    /// A negative real q has no unique axis; the i axis is used: [ln|w|, π, 0, 0].
    ///
    /// ```
    /// use versor_core::Quaternion;
    ///
    /// let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    /// assert!(qb.ln()?.exp()?.sub(qb)?.max_abs() < 1e-14);
    /// let l = Quaternion::from_wxyz(-1.0, 0.0, 0.0, 0.0).ln()?;
    /// assert_eq!(l.to_wxyz(), [0.0, std::f64::consts::PI, 0.0, 0.0]);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn ln(self) -> Result<Quaternion> {
        check(self, "q")?;
        if self.max_abs() == 0.0 {
            return Err(zero_quaternion("q"));
        }
        let lw = ln_norm(self);
        let Some((u, n, e)) = direction(self.vector()) else {
            return Ok(if self.w > 0.0 {
                Quaternion::from_wxyz(lw, 0.0, 0.0, 0.0)
            } else {
                Quaternion::from_wxyz(lw, std::f64::consts::PI, 0.0, 0.0)
            });
        };
        // atan2 is invariant under scaling both arguments by the same power of two, so the
        // angle can be taken in v's scaled frame even when |v| is not representable.
        let ex = exponent(self.w.abs().max(f64::MIN_POSITIVE)).max(e);
        let a = f64::atan2(ldexp(n, e - ex), ldexp(self.w, -ex));
        finite(Quaternion::from_wxyz(lw, a * u[0], a * u[1], a * u[2]), "logarithm")
    }

    /// q^t = exp(t·ln(q/|q|)) = [cos tφ, sin tφ · v/|v|] with φ = atan2(|v|, w) ∈ [0, π], the
    /// principal branch (so the power of q and of −q differ unless t is an even integer). No
    /// logarithm is rounded on the way: |v|, φ (an atan2 to twice the precision) and tφ are
    /// carried in two parts, so a large |t| multiplies no rounding, and each component is off
    /// by little more than the sine's or cosine's own rounding (0.81 ε up to |t| = 100:
    /// docs/accuracy.md). A negative real q has no axis; the i axis is used, as by
    /// [`Quaternion::ln`].
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_8;
    /// use versor_core::Quaternion;
    ///
    /// // The square root of a quarter turn about z is the eighth turn, whatever |q|.
    /// let q = Quaternion::from_wxyz(3.0, 0.0, 0.0, 3.0).powf(0.5)?;
    /// let want = Quaternion::from_wxyz(FRAC_PI_8.cos(), 0.0, 0.0, FRAC_PI_8.sin());
    /// assert!(q.sub(want)?.max_abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn powf(self, t: f64) -> Result<Quaternion> {
        check(self, "q")?;
        if !t.is_finite() {
            return Err(non_finite("t"));
        }
        if self.max_abs() == 0.0 {
            return Err(zero_quaternion("q"));
        }
        // Scaling by a power of two changes neither φ nor the direction.
        let p = Rotation::scaled(self).map_err(|e| e.at("q"))?;
        crate::rotation::power(p, t).ok_or_else(|| overflow("angle t·θ"))
    }
}

/// Layouts of a flat batch of quaternions: `[w, x, y, z, ...]` by default, or scalar-last.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Layout {
    /// Scalar first, `[w, x, y, z]`: the contract's order.
    #[default]
    Wxyz,
    /// Scalar last, `[x, y, z, w]`: scipy's, ROS's and Eigen's storage order.
    Xyzw,
}

impl Layout {
    /// The layout's name as requests spell it, `"wxyz"` or `"xyzw"`.
    ///
    /// ```
    /// use versor_core::Layout;
    ///
    /// assert_eq!(Layout::default().as_str(), "wxyz");
    /// assert_eq!(Layout::Xyzw.as_str(), "xyzw");
    /// ```
    #[must_use]
    pub const fn as_str(self) -> &'static str {
        match self {
            Layout::Wxyz => "wxyz",
            Layout::Xyzw => "xyzw",
        }
    }

    /// The quaternion of one item's four numbers, `c`, in this layout.
    ///
    /// ```
    /// use versor_core::{Layout, Quaternion};
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
    /// assert_eq!(Layout::Wxyz.read([1.0, 2.0, 3.0, 4.0]), q);
    /// assert_eq!(Layout::Xyzw.read([2.0, 3.0, 4.0, 1.0]), q);
    /// ```
    #[must_use]
    pub const fn read(self, c: [f64; 4]) -> Quaternion {
        match self {
            Layout::Wxyz => Quaternion::from_wxyz(c[0], c[1], c[2], c[3]),
            Layout::Xyzw => Quaternion::from_xyzw(c[0], c[1], c[2], c[3]),
        }
    }

    /// The four numbers of `q` in this layout: [`Layout::read`]'s inverse.
    ///
    /// ```
    /// use versor_core::{Layout, Quaternion};
    ///
    /// let q = Quaternion::from_wxyz(1.0, 2.0, 3.0, 4.0);
    /// assert_eq!(Layout::Xyzw.write(q), [2.0, 3.0, 4.0, 1.0]);
    /// for layout in [Layout::Wxyz, Layout::Xyzw] {
    ///     assert_eq!(layout.read(layout.write(q)), q);
    /// }
    /// ```
    #[must_use]
    pub const fn write(self, q: Quaternion) -> [f64; 4] {
        match self {
            Layout::Wxyz => q.to_wxyz(),
            Layout::Xyzw => q.to_xyzw(),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Exact power-of-two scaling. Every routine below that squares or multiplies components first
// brings the largest one into [1, 2) by a power of two (an exact operation), so inputs from
// 1e-300 to 1e300 neither overflow nor underflow in intermediate steps, and only a result that
// truly is not representable is refused.
// ---------------------------------------------------------------------------------------------

/// Splits the finite, non-zero values `c` into `p · 2^e` with max |p_i| in [1, 2). `None` when
/// all are zero.
#[must_use]
pub(crate) fn split<const N: usize>(c: [f64; N]) -> Option<([f64; N], i32)> {
    let m = c.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return None;
    }
    let e = exponent(m);
    Some((c.map(|x| ldexp(x, -e)), e))
}

/// The Euclidean norm, scaled. May be +∞ only when the true norm exceeds f64::MAX.
#[must_use]
pub(crate) fn norm_of<const N: usize>(c: [f64; N]) -> f64 {
    match split(c) {
        None => 0.0,
        Some((p, e)) => ldexp(sum_sq(p).sqrt(), e),
    }
}

/// The unit vector c/|c| and |c| as (mantissa-part norm, exponent); `None` for the zero vector.
/// The direction is computed in the scaled frame, so it is accurate even when |c| itself would
/// underflow or overflow.
#[must_use]
pub(crate) fn direction<const N: usize>(c: [f64; N]) -> Option<([f64; N], f64, i32)> {
    let (p, e) = split(c)?;
    let n = sum_sq(p).sqrt();
    Some((p.map(|x| x / n), n, e))
}

fn sum_sq<const N: usize>(p: [f64; N]) -> f64 {
    p.iter().map(|x| x * x).sum()
}

fn non_finite(field: &str) -> Error {
    Error::new(ErrorCode::NonFiniteInput, "input numbers must be finite").at(field)
}

fn check(q: Quaternion, field: &str) -> Result<()> {
    if q.is_finite() { Ok(()) } else { Err(non_finite(field)) }
}

fn overflow(what: &str) -> Error {
    Error::new(ErrorCode::Overflow, format!("the {what} is not representable as a finite f64"))
}

fn finite(q: Quaternion, what: &str) -> Result<Quaternion> {
    if q.is_finite() { Ok(q) } else { Err(overflow(what)) }
}

fn zero_quaternion(field: &str) -> Error {
    Error::new(ErrorCode::InvalidQuaternion, "the quaternion is zero").at(field)
}

/// The Hamilton product without any checks (ij = k, so the cross product enters with +).
#[must_use]
pub(crate) fn hamilton(a: Quaternion, b: Quaternion) -> Quaternion {
    let [w, x, y, z] = hamilton_lanes(a.to_wxyz(), b.to_wxyz());
    Quaternion { w, x, y, z }
}

/// [`hamilton`] with each component's four products exact and summed to twice the precision
/// (unevaluated sums hi + lo); `F` as [`crate::exact::two_prod`]'s.
#[inline(always)]
pub(crate) fn hamilton2<const F: bool>(a: Quaternion, b: Quaternion) -> [(f64, f64); 4] {
    let (a, b) = (a.to_wxyz().map(Halves::new), b.to_wxyz().map(Halves::new));
    let p = |i: usize, j: usize| a[i].times::<F>(b[j]);
    let n = |(h, l): (f64, f64)| (-h, -l);
    // Each vector component sums a_w·b_v + a_v·b_w first, then the cross product's two terms:
    // for a⁻¹·a (a conjugated) both pairs cancel exactly, so the difference of a rotation
    // with itself is exactly the identity.
    [
        sum4_cancelling([p(0, 0), n(p(1, 1)), n(p(2, 2)), n(p(3, 3))]),
        sum4_cancelling([p(0, 1), p(1, 0), p(2, 3), n(p(3, 2))]),
        sum4_cancelling([p(0, 2), p(2, 0), p(3, 1), n(p(1, 3))]),
        sum4_cancelling([p(0, 3), p(3, 0), p(1, 2), n(p(2, 1))]),
    ]
}

/// 2^-40.
const PM40: f64 = f64::from_bits((1023 - 40) << 52);

/// [`sum4`], and where the sum has cancelled below 2^-40 of Σ|pᵢ| (rotations that differ by
/// less than ~1e-12), [`sum3_2`] of the eight parts: Dot2's error term 9ε²·Σ|pᵢ| is then no
/// longer far below an ulp of the sum (it is ~2 ε of a difference of 1e-16), SumK's ε³ is.
/// The rare branch costs nothing on other inputs but the sum of four magnitudes.
#[inline(always)]
fn sum4_cancelling(p: [(f64, f64); 4]) -> (f64, f64) {
    let s = sum4(p);
    let size = p[0].0.abs() + p[1].0.abs() + p[2].0.abs() + p[3].0.abs();
    if s.0.abs() >= size * PM40 {
        return s;
    }
    // Pairs side by side, so that pairs which cancel exactly leave exact zeros behind.
    sum3_2([p[0].0, p[1].0, p[0].1, p[1].1, p[2].0, p[3].0, p[2].1, p[3].1])
}

/// a·b / |n|² for the scaled quaternion n (one of a, b), to twice the precision and rounded
/// once: the quotients a⁻¹·b and a·b⁻¹.
fn quotient(a: Quaternion, b: Quaternion, n: Quaternion) -> Quaternion {
    let n2 = sum_sq2::<false, 4>(n.to_wxyz().map(|c| (c, 0.0)));
    let [w, x, y, z] = hamilton2::<false>(a, b).map(|c| {
        let (h, l) = div2::<false>(c, n2);
        h + l
    });
    Quaternion { w, x, y, z }
}

/// [`hamilton`] on lanes (w, x, y, z).
#[inline(always)]
pub(crate) fn hamilton_lanes<L: Lane>(a: [L; 4], b: [L; 4]) -> [L; 4] {
    let m = |i: usize, j: usize| a[i].mul(b[j]);
    [
        m(0, 0).sub(m(1, 1)).sub(m(2, 2)).sub(m(3, 3)),
        m(0, 1).add(m(1, 0)).add(m(2, 3)).sub(m(3, 2)),
        m(0, 2).sub(m(1, 3)).add(m(2, 0)).add(m(3, 1)),
        m(0, 3).add(m(1, 2)).sub(m(2, 1)).add(m(3, 0)),
    ]
}

/// [`Quaternion::mul`] on lanes: a = pa·2^ea, b = pb·2^eb, the product (pa·pb)·2^(ea+eb); the
/// mask of the lanes this is exact for (both finite and non-zero with exponents in
/// [-500, 500], so that every scaling is one multiplication, and a finite product).
#[inline(always)]
pub(crate) fn compose_lanes<L: Lane>(a: [L; 4], b: [L; 4]) -> ([L; 4], L::Mask) {
    let z = a[0].splat(0.0);
    let (lo, end) =
        (z.splat(f64::from_bits((1023 - 500) << 52)), z.splat(f64::from_bits((1023 + 501) << 52)));
    let mut ok = z.splat_mask(true);
    let mut scaled = [a, b];
    let mut up = z.splat(1.0);
    for q in &mut scaled {
        let m = z.max(q[0].abs()).max(q[1].abs()).max(q[2].abs()).max(q[3].abs());
        for c in *q {
            ok = L::and(ok, finite_lanes(c));
        }
        ok = L::and(ok, L::and(m.ge(lo), m.lt(end)));
        let down = m.pow2_neg_exponent(ok);
        up = up.mul(m.pow2_exponent(ok));
        *q = [q[0].mul(down), q[1].mul(down), q[2].mul(down), q[3].mul(down)];
    }
    let h = hamilton_lanes(scaled[0], scaled[1]);
    let r = [h[0].mul(up), h[1].mul(up), h[2].mul(up), h[3].mul(up)];
    for c in r {
        ok = L::and(ok, finite_lanes(c));
    }
    (r, ok)
}

fn ldexp_q(q: Quaternion, e: i32) -> Quaternion {
    Quaternion { w: ldexp(q.w, e), x: ldexp(q.x, e), y: ldexp(q.y, e), z: ldexp(q.z, e) }
}

fn split_q(q: Quaternion) -> Option<(Quaternion, i32)> {
    split(q.to_wxyz()).map(|(p, e)| (Quaternion::from_wxyz(p[0], p[1], p[2], p[3]), e))
}

/// sin(x)/x, with its Taylor series where the division would lose nothing but is not needed.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        // The next term, x⁶/5040, is below 2e-28: far under half an ulp of 1.
        let x2 = x * x;
        1.0 - x2 / 6.0 + x2 * x2 / 120.0
    } else {
        x.sin() / x
    }
}

/// ln|q| for a finite, non-zero q. Near |q| = 1 it is computed as ½·ln_1p(|q|² − 1), with
/// |q|² − 1 formed from exact squares (fma) and exact sums, so that ln|q| keeps its relative
/// accuracy where it is tiny; elsewhere in the scaled frame, ln|q| = ½ ln|p|² + e ln 2, which
/// is accurate for 1e±300.
fn ln_norm(q: Quaternion) -> f64 {
    let Some((p, e)) = split_q(q) else {
        return f64::NEG_INFINITY;
    };
    let m = q.max_abs();
    if (0.25..=2.0).contains(&m) {
        let (mut s, mut err) = (-1.0_f64, 0.0_f64);
        for c in q.to_wxyz() {
            let hi = c * c;
            let lo = c.mul_add(c, -hi);
            let (s2, e2) = two_sum(s, hi);
            s = s2;
            err += e2 + lo;
        }
        let d = s + err;
        if d.abs() < 0.5 {
            return 0.5 * d.ln_1p();
        }
    }
    0.5 * sum_sq(p.to_wxyz()).ln() + f64::from(e) * std::f64::consts::LN_2
}

pub(crate) fn conj(q: Quaternion) -> Quaternion {
    Quaternion::from_wxyz(q.w, -q.x, -q.y, -q.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::tests::{assert_close, assert_q};
    use std::f64::consts::{FRAC_1_SQRT_2, LN_2, PI};

    const EPS: f64 = 4.0 * f64::EPSILON;
    const S3: f64 = 1.732_050_807_568_877_2; // √3

    fn q(w: f64, x: f64, y: f64, z: f64) -> Quaternion {
        Quaternion::from_wxyz(w, x, y, z)
    }

    fn qa() -> Quaternion {
        q(1.0, 1.0, 0.0, 0.0)
    }

    fn qb() -> Quaternion {
        q(2.0, 0.0, -2.0 * S3, 0.0)
    }

    #[test]
    fn lecture_norms_and_units() {
        assert_close([qa().norm().unwrap()], [2f64.sqrt()], EPS);
        // |qb|² = 4 + 12 = 16.
        assert_close([qb().norm().unwrap()], [4.0], EPS);
        // The units are the lecture's rotations: 90° about x and −120° about y.
        let h = FRAC_1_SQRT_2;
        assert_q(qa().normalize().unwrap(), [h, h, 0.0, 0.0], EPS);
        assert_q(qb().normalize().unwrap(), [0.5, 0.0, -S3 / 2.0, 0.0], EPS);
        // The sign is kept.
        assert_q(qa().scale(-3.0).normalize().unwrap(), [-h, -h, 0.0, 0.0], EPS);
    }

    #[test]
    fn lecture_products() {
        // qa·qb: w = 1·2 − (1,0,0)·(0,−2√3,0) = 2;
        // v = 1·(0,−2√3,0) + 2·(1,0,0) + (1,0,0)×(0,−2√3,0) = (0,−2√3,0) + (2,0,0) + (0,0,−2√3).
        assert_q(qa().mul(qb()).unwrap(), [2.0, 2.0, -2.0 * S3, -2.0 * S3], EPS);
        // qb·qa: the cross product changes sign: (0,−2√3,0)×(1,0,0) = (0,0,2√3).
        assert_q(qb().mul(qa()).unwrap(), [2.0, 2.0, -2.0 * S3, 2.0 * S3], EPS);
        // qa⁻¹ = [1,−1,0,0]/2. qa⁻¹·qb = ([2, −2, −2√3, 0] + (−1,0,0)×(0,−2√3,0) = (0,0,2√3))/2.
        assert_q(qa().inverse().unwrap(), [0.5, -0.5, 0.0, 0.0], 0.0);
        assert_q(qa().divide_left(qb()).unwrap(), [1.0, -1.0, -S3, S3], EPS);
        // qb·qa⁻¹ = ([2, −2, −2√3, 0] + (0,−2√3,0)×(−1,0,0) = (0,0,−2√3))/2.
        assert_q(qb().divide_right(qa()).unwrap(), [1.0, -1.0, -S3, -S3], EPS);
        // Multiplying back recovers qb.
        assert_q(qa().mul(qa().divide_left(qb()).unwrap()).unwrap(), qb().to_wxyz(), 4.0 * EPS);
        // qa·qb = 2 + (0,0,0)...: dot = 1·2 + 1·0 + 0 + 0.
        assert_eq!(qa().dot(qb()).unwrap(), 2.0);
        assert_q(qb().conjugate().unwrap(), [2.0, 0.0, 2.0 * S3, 0.0], 0.0);
        assert_q(qa().add(qb()).unwrap(), [3.0, 1.0, -2.0 * S3, 0.0], 0.0);
        assert_q(qa().sub(qb()).unwrap(), [-1.0, 1.0, 2.0 * S3, 0.0], 0.0);
    }

    #[test]
    fn sums_and_differences_of_every_component() {
        // No component zero, and a ± b, a·b, a/b all different in each one (exact in binary):
        // a wrong operator on any component shows.
        let (a, b) = (q(3.0, 2.0, 3.0, 4.0), q(0.5, -0.25, 8.0, -16.0));
        assert_q(a.add(b).unwrap(), [3.5, 1.75, 11.0, -12.0], 0.0);
        assert_q(a.sub(b).unwrap(), [2.5, 2.25, -5.0, 20.0], 0.0);
        assert_q(b.sub(a).unwrap(), [-2.5, -2.25, 5.0, -20.0], 0.0);
    }

    #[test]
    fn hamilton_units() {
        let (i, j, k) = (q(0.0, 1.0, 0.0, 0.0), q(0.0, 0.0, 1.0, 0.0), q(0.0, 0.0, 0.0, 1.0));
        assert_q(i.mul(j).unwrap(), k.to_wxyz(), 0.0);
        assert_q(j.mul(k).unwrap(), i.to_wxyz(), 0.0);
        assert_q(k.mul(i).unwrap(), j.to_wxyz(), 0.0);
        assert_q(i.mul(j).unwrap().mul(k).unwrap(), [-1.0, 0.0, 0.0, 0.0], 0.0);
    }

    #[test]
    fn extreme_magnitudes() {
        let big = q(1e300, 1e300, 1e300, 1e300);
        assert_close([big.norm().unwrap()], [2e300], 2e300 * EPS);
        assert_q(q(1e-200, 0.0, 0.0, 0.0).inverse().unwrap(), [1e200, 0.0, 0.0, 0.0], 1e200 * EPS);
        assert_q(
            q(0.0, 1e200, 0.0, 0.0).inverse().unwrap(),
            [0.0, -1e-200, 0.0, 0.0],
            1e-200 * EPS,
        );
        // A finite inverse of a subnormal quaternion.
        let inv = q(1e-308, 0.0, 0.0, 0.0).inverse().unwrap();
        assert_close([inv.w / 1e308], [1.0], 1e-15);
        assert_eq!(q(1e-310, 0.0, 0.0, 0.0).inverse().unwrap_err().code, ErrorCode::Overflow);
        // a⁻¹ overflows on its own, yet a⁻¹·b is finite.
        let r = q(1e-310, 0.0, 0.0, 0.0).divide_left(q(1e-310, 0.0, 0.0, 0.0)).unwrap();
        assert_q(r, [1.0, 0.0, 0.0, 0.0], 1e-9);
        assert_q(big.mul(q(1e-300, 0.0, 0.0, 0.0)).unwrap(), [1.0; 4], EPS);
        assert_eq!(big.mul(big).unwrap_err().code, ErrorCode::Overflow);
        assert_eq!(
            q(f64::MAX, 0., 0., 0.).add(q(f64::MAX, 0., 0., 0.)).unwrap_err().code,
            ErrorCode::Overflow
        );
        assert_eq!(q(f64::MAX, f64::MAX, 0., 0.).norm().unwrap_err().code, ErrorCode::Overflow);
        assert_eq!(big.dot(big).unwrap_err().code, ErrorCode::Overflow);
        assert_eq!(q(1e-310, 0.0, 0.0, 0.0).norm().unwrap(), 1e-310);
        assert_eq!(Quaternion::ZERO.norm().unwrap(), 0.0);
    }

    #[test]
    fn hamilton2_is_the_product_rounded_once() {
        let hamilton_exact = |a, b| {
            let [w, x, y, z] = hamilton2::<false>(a, b).map(|c| c.0);
            Quaternion { w, x, y, z }
        };
        let a = Quaternion::from_wxyz(0.3, -1.1, 0.7, 2.0);
        let b = Quaternion::from_wxyz(-0.9, 0.25, 1.5, -0.4);
        let (e, p) = (hamilton_exact(a, b), hamilton(a, b));
        // The same product to rounding; and exact where the plain sum cancels to nothing.
        assert!(e.sub(p).unwrap().max_abs() < 1e-15);
        let x = 1.0 + 2f64.powi(-30);
        let (c, d) =
            (Quaternion::from_wxyz(x, 1.0, 0.0, 0.0), Quaternion::from_wxyz(x, 1.0, 0.0, 0.0));
        // w = x² − 1 = 2⁻²⁹ + 2⁻⁶⁰ exactly; the plain product loses the 2⁻⁶⁰.
        assert_eq!(hamilton_exact(c, d).w, 2f64.powi(-29) + 2f64.powi(-60));
        assert_eq!(hamilton(c, d).w, 2f64.powi(-29));
    }

    #[test]
    fn errors() {
        let nan = q(f64::NAN, 0.0, 0.0, 0.0);
        assert_eq!(nan.add(qa()).unwrap_err().code, ErrorCode::NonFiniteInput);
        assert_eq!(qa().mul(nan).unwrap_err().field.as_deref(), Some("b"));
        assert_eq!(nan.normalize().unwrap_err().code, ErrorCode::NonFiniteInput);
        let z = Quaternion::ZERO;
        for e in [
            z.normalize().unwrap_err(),
            q(1e-310, 0.0, 0.0, 0.0).normalize().unwrap_err(),
            z.inverse().unwrap_err(),
            z.ln().unwrap_err(),
            z.powf(0.5).unwrap_err(),
        ] {
            assert_eq!(e.code, ErrorCode::InvalidQuaternion);
        }
        let e = z.divide_left(qa()).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidQuaternion, Some("a")));
        let e = qa().divide_right(z).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidQuaternion, Some("b")));
        assert_eq!(qa().powf(f64::INFINITY).unwrap_err().code, ErrorCode::NonFiniteInput);
        assert_eq!(q(1000.0, 0.0, 0.0, 0.0).exp().unwrap_err().code, ErrorCode::Overflow);
    }

    #[test]
    fn exp_and_ln() {
        // exp of a pure quaternion [0, θ/2·â] is the rotation by θ about â.
        let e = q(0.0, PI / 4.0, 0.0, 0.0).exp().unwrap();
        assert_q(e, [FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0, 0.0], EPS);
        // e^(1 + 0) = e.
        assert_q(q(1.0, 0.0, 0.0, 0.0).exp().unwrap(), [std::f64::consts::E, 0.0, 0.0, 0.0], EPS);
        // ln qa = [ln √2, (π/4)·x̂].
        assert_q(qa().ln().unwrap(), [0.5 * LN_2, PI / 4.0, 0.0, 0.0], EPS);
        // ln(−2) = [ln 2, π, 0, 0], and exp gives −2 back.
        let l = q(-2.0, 0.0, 0.0, 0.0).ln().unwrap();
        assert_q(l, [LN_2, PI, 0.0, 0.0], EPS);
        assert_q(l.exp().unwrap(), [-2.0, 0.0, 0.0, 0.0], 2.0 * EPS);
        assert_q(q(3.0, 0.0, 0.0, 0.0).ln().unwrap(), [3f64.ln(), 0.0, 0.0, 0.0], EPS);
        // Near |q| = 1: ln|q| = ½ ln(1 + 2δ + δ²) ≈ δ, to relative accuracy.
        let d = 1e-12;
        let l = q(1.0 + d, 0.0, 0.0, 0.0).ln().unwrap();
        assert!((l.w - (1.0 + d).ln()).abs() <= 1e-12 * EPS, "{}", l.w);
        let l = q(0.6, 0.8, 0.0, 0.0).ln().unwrap();
        assert!(l.w.abs() <= 1e-16, "{}", l.w);
        // Far from 1: ln(1e150·√2) = 150 ln 10 + ½ ln 2.
        let l = q(1e150, 1e150, 0.0, 0.0).ln().unwrap();
        let want = 150.0 * std::f64::consts::LN_10 + 0.5 * LN_2;
        assert!((l.w - want).abs() <= want * EPS);
        assert_close([l.x], [PI / 4.0], EPS);
        let l = q(1e-150, 1e-150, 0.0, 0.0).ln().unwrap();
        assert!((l.w + want - LN_2).abs() <= want * EPS);
        // Tiny vector parts: atan2(|v|, w)·v/|v| ≈ v/w.
        let l = q(2.0, 1e-200, 0.0, 0.0).ln().unwrap();
        assert_close([l.x], [0.5e-200], 0.5e-200 * EPS);
        assert_q(q(0.0, 1e-200, 0.0, 0.0).exp().unwrap(), [1.0, 1e-200, 0.0, 0.0], 0.0);
    }

    #[test]
    fn sinc_and_exp_on_both_sides_of_the_series_switch() {
        // sin(x)/x from mpmath at 50 digits, rounded to f64 (scripts/mutants/references.py):
        // `mp.dps = 50; float(mp.sin(mpf(x)) / mpf(x))` for each x.
        for (x, want) in [
            (1e-5, 0.999_999_999_983_333_3),
            (5e-5, 0.999_999_999_583_333_3),
            (9.9e-5, 0.999_999_998_366_5),
            (-3e-5, 0.999_999_999_85),
            // Above the switch, sin(x)/x itself.
            (2e-4, 0.999_999_993_333_333_3),
            (0.5, 0.958_851_077_208_406),
        ] {
            assert_close([sinc(x)], [want], f64::EPSILON);
        }
        // e^[0, v] = [cos|v|, sin|v|·v/|v|] for |v| = 5.14e-5 (the series branch), mpmath at 50
        // digits: `v = [mpf(3e-5), mpf(-4e-5), mpf(1.2e-5)]; n = mp.sqrt(sum(c*c for c in v));
        // float(mp.cos(n)), [float(mp.sin(n)*c/n) for c in v]`.
        let e = q(0.0, 3e-5, -4e-5, 1.2e-5).exp().unwrap();
        let want = [
            0.999_999_998_678,
            2.999_999_998_678e-5,
            -3.999_999_998_237_333_6e-5,
            1.199_999_999_471_2e-5,
        ];
        for (got, want) in e.to_wxyz().iter().zip(want) {
            assert!((got - want).abs() <= want.abs() * f64::EPSILON, "want {want:e}, got {e:?}");
        }
        // The branch's edge: e^0 = 1 (sin x / x would be 0/0 there).
        assert_q(q(0.5, 0.0, 0.0, 0.0).exp().unwrap(), [0.5f64.exp(), 0.0, 0.0, 0.0], 0.0);
    }

    #[test]
    fn powers() {
        let r = qa().normalize().unwrap();
        // (90° about x)^½ = 45° about x.
        let h = r.powf(0.5).unwrap();
        assert_q(h, [(PI / 8.0).cos(), (PI / 8.0).sin(), 0.0, 0.0], EPS);
        assert_q(qa().powf(0.5).unwrap(), h.to_wxyz(), EPS);
        assert_q(r.powf(0.0).unwrap(), [1.0, 0.0, 0.0, 0.0], 0.0);
        assert_q(r.powf(1.0).unwrap(), r.to_wxyz(), EPS);
        assert_q(r.powf(2.0).unwrap(), [0.0, 1.0, 0.0, 0.0], EPS);
        // (−1)^½ = i with the principal logarithm's axis choice.
        assert_q(q(-1.0, 0.0, 0.0, 0.0).powf(0.5).unwrap(), [0.0, 1.0, 0.0, 0.0], EPS);
    }
}
