//! Euler angles in scipy's conventions: a sequence of three axes from x, y, z with no two
//! adjacent equal; UPPERCASE = intrinsic (about the rotating axes), lowercase = extrinsic (about
//! the fixed axes). Angles are listed in sequence order. Intrinsic "XYZ" with angles (a, b, c)
//! is the same rotation as extrinsic "zyx" with (c, b, a): R = Rx(a) Ry(b) Rz(c).

use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::fmt;
use std::str::FromStr;

use crate::error::{Error, ErrorCode};
use crate::exact::{add2_lanes, mul2_round_lanes, sub2_lanes, twice_lanes};
use crate::lanes::{Lane, atan2};
use crate::quaternion::{Quaternion, hamilton};
use crate::rotation::{Rotation, Vec3};

/// Within this many radians of a singular middle angle (±π/2 Tait–Bryan, 0 or π proper), the
/// result is flagged `gimbal_lock` (the contract's threshold, as scipy's).
pub const GIMBAL_THRESHOLD: f64 = 1e-7;

/// One of the 24 Euler sequences. The fields are private so that every value is a valid
/// sequence: build one with [`str::parse`] (`"ZYX".parse()`) or take it from
/// [`EulerSequence::all`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EulerSequence {
    /// The three axes in sequence order, 0 = x, 1 = y, 2 = z; no two adjacent equal.
    axes: [usize; 3],
    /// true: about the rotating axes (UPPERCASE); false: about the fixed axes (lowercase).
    intrinsic: bool,
}

impl EulerSequence {
    /// All 24 sequences: the 6 Tait–Bryan then the 6 proper orders, intrinsic then extrinsic.
    ///
    /// ```
    /// use versor_core::EulerSequence;
    ///
    /// let all = EulerSequence::all();
    /// assert_eq!((all[0].to_string(), all[23].to_string()), ("XYZ".into(), "zyz".into()));
    /// assert_eq!(all.iter().filter(|s| s.is_proper()).count(), 12);
    /// assert!(all.contains(&"zyx".parse()?));
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub const fn all() -> [EulerSequence; 24] {
        const ORDERS: [[usize; 3]; 12] = [
            [0, 1, 2],
            [0, 2, 1],
            [1, 0, 2],
            [1, 2, 0],
            [2, 0, 1],
            [2, 1, 0],
            [0, 1, 0],
            [0, 2, 0],
            [1, 0, 1],
            [1, 2, 1],
            [2, 0, 2],
            [2, 1, 2],
        ];
        let mut out = [EulerSequence { axes: [0, 1, 2], intrinsic: true }; 24];
        let mut n = 0;
        while n < 24 {
            out[n] = EulerSequence { axes: ORDERS[n % 12], intrinsic: n < 12 };
            n += 1;
        }
        out
    }

    /// The axes in sequence order (0 = x, 1 = y, 2 = z).
    ///
    /// ```
    /// use versor_core::EulerSequence;
    ///
    /// let seq: EulerSequence = "ZYX".parse()?;
    /// assert_eq!(seq.axes(), [2, 1, 0]);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub const fn axes(self) -> [usize; 3] {
        self.axes
    }

    /// true for UPPERCASE (rotating axes), false for lowercase (fixed axes).
    ///
    /// ```
    /// use versor_core::EulerSequence;
    ///
    /// assert!("ZYX".parse::<EulerSequence>()?.is_intrinsic());
    /// assert!(!"zyx".parse::<EulerSequence>()?.is_intrinsic());
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub const fn is_intrinsic(self) -> bool {
        self.intrinsic
    }

    /// Proper Euler (first axis = third axis, e.g. "ZYZ") rather than Tait–Bryan ("ZYX").
    ///
    /// ```
    /// use versor_core::EulerSequence;
    ///
    /// assert!("ZYZ".parse::<EulerSequence>()?.is_proper());
    /// assert!(!"ZYX".parse::<EulerSequence>()?.is_proper());
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub const fn is_proper(self) -> bool {
        self.axes[0] == self.axes[2]
    }
}

impl FromStr for EulerSequence {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = |why: String| Error::new(ErrorCode::InvalidEulerSequence, why).at("seq");
        let chars: Vec<char> = s.chars().collect();
        if chars.len() != 3 {
            return Err(bad(format!(
                "an Euler sequence is 3 letters from x, y, z (e.g. \"ZYX\" or \"zyx\"), not {s:?}"
            )));
        }
        let mut axes = [0; 3];
        for (slot, c) in axes.iter_mut().zip(&chars) {
            *slot = match c.to_ascii_lowercase() {
                'x' => 0,
                'y' => 1,
                'z' => 2,
                _ => {
                    return Err(bad(format!(
                        "{s:?}: {c:?} is not an axis (the letters are x, y, z)"
                    )));
                }
            };
        }
        let upper = chars.iter().filter(|c| c.is_ascii_uppercase()).count();
        let intrinsic = match upper {
            3 => true,
            0 => false,
            _ => {
                return Err(bad(format!(
                    "{s:?} mixes cases: use all UPPERCASE (intrinsic, rotating axes) or all \
                     lowercase (extrinsic, fixed axes)"
                )));
            }
        };
        if axes[0] == axes[1] || axes[1] == axes[2] {
            return Err(bad(format!("{s:?}: two adjacent axes are equal")));
        }
        Ok(EulerSequence { axes, intrinsic })
    }
}

impl fmt::Display for EulerSequence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let letters = if self.intrinsic { ['X', 'Y', 'Z'] } else { ['x', 'y', 'z'] };
        for a in self.axes {
            write!(f, "{}", letters[a])?;
        }
        Ok(())
    }
}

/// Euler angles in sequence order, and whether the middle angle is within
/// [`GIMBAL_THRESHOLD`] of a singular value (then the first and third angles are not
/// individually determined; only their sum or difference is).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EulerAngles {
    /// Radians, in sequence order: first and third in [−π, π], second in [−π/2, π/2]
    /// (Tait–Bryan) or [0, π] (proper Euler).
    pub angles: Vec3,
    /// The middle angle is within 1e-7 rad of ±π/2 (Tait–Bryan) or of 0 or π (proper).
    pub gimbal_lock: bool,
}

impl Rotation {
    /// The rotation of Euler angles (radians, in sequence order), canonical. Extrinsic "xyz"
    /// (a, b, c) is R = Rz(c) Ry(b) Rx(a); intrinsic "XYZ" (a, b, c) is R = Rx(a) Ry(b) Rz(c).
    ///
    /// ```
    /// use versor_core::{ErrorCode, EulerSequence, Rotation};
    ///
    /// // Intrinsic "XYZ" (a, b, c) is extrinsic "zyx" (c, b, a).
    /// let r = Rotation::from_euler("XYZ".parse()?, [0.1, 0.2, 0.3])?;
    /// assert!(r.angle_to(Rotation::from_euler("zyx".parse()?, [0.3, 0.2, 0.1])?) < 1e-15);
    /// let e = Rotation::from_euler("XYZ".parse()?, [f64::NAN, 0.0, 0.0]).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::NonFiniteInput);
    /// let e = "XXY".parse::<EulerSequence>().unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidEulerSequence);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_euler(seq: EulerSequence, angles: Vec3) -> crate::error::Result<Rotation> {
        if !angles.iter().all(|a| a.is_finite()) {
            return Err(
                Error::new(ErrorCode::NonFiniteInput, "Euler angles must be finite").at("angles")
            );
        }
        let e = |k: usize| elementary(seq.axes[k], angles[k]);
        let q = if seq.intrinsic {
            hamilton(hamilton(e(0), e(1)), e(2))
        } else {
            hamilton(hamilton(e(2), e(1)), e(0))
        };
        // A product of unit quaternions is unit to rounding.
        Ok(Rotation::from_unit_unchecked(q.canonical()))
    }

    /// The Euler angles of the rotation in `seq`, by the method of E. Bernardes and S. Viollet,
    /// "Quaternion to Euler angles conversion: a direct, general and computationally efficient
    /// method", PLoS ONE 17(11): e0276302 (2022), as scipy implements it: the quaternion's
    /// components are permuted (and, for Tait–Bryan sequences, rotated by 45°) into (a, b, c, d)
    /// so that the middle angle is 2·atan2(|(c, d)|, |(a, b)|), and the half sum and half
    /// difference of the outer angles are atan2(b, a) and atan2(d, c).
    ///
    /// Unlike scipy, the outer angles are never zeroed inside the gimbal threshold: both half
    /// angles are computed whenever they are defined, so the angles reproduce the rotation to
    /// rounding error. Only at an exact singularity, where (a, b) or (c, d) is exactly zero and
    /// its atan2 undefined, is the third angle set to 0 and the first given the whole rotation.
    ///
    /// The service's `to_euler` takes the request's quaternion as given
    /// ([`quaternion_to_euler`]), without rounding q/|q| first, so it can differ from this in
    /// the last bit.
    ///
    /// ```
    /// use versor_core::{EulerSequence, Rotation};
    ///
    /// // A pitch of exactly 90° in intrinsic ZYX: gimbal lock, flagged, and the angles still
    /// // give back the rotation.
    /// let seq: EulerSequence = "ZYX".parse()?;
    /// let r = Rotation::from_euler(seq, [0.3, std::f64::consts::FRAC_PI_2, 0.2])?;
    /// let e = r.to_euler(seq);
    /// assert!(e.gimbal_lock);
    /// let back = Rotation::from_euler(seq, e.angles)?;
    /// assert!(r.angle_to(back) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_euler(self, seq: EulerSequence) -> EulerAngles {
        let q = self.quaternion();
        let (angles, gimbal_lock) = euler_angles([q.w, q.x, q.y, q.z], seq);
        EulerAngles { angles, gimbal_lock }
    }
}

/// The Euler angles of the rotation of `q`, which need not be unit: `Rotation::new(q)`'s
/// checks and errors, then [`euler_angles`] of q scaled by a power of two (exact) rather than
/// normalised. The angles do not depend on |q|, so the normalisation's rounding (and its
/// four divisions, in the batch engine) are skipped. This is the `to_euler` operation.
///
/// ```
/// use versor_core::euler::quaternion_to_euler;
/// use versor_core::{ErrorCode, Quaternion};
///
/// // A quarter turn about z, of length 2√2: yaw π/2 in "ZYX".
/// let e = quaternion_to_euler(Quaternion::from_wxyz(2.0, 0.0, 0.0, 2.0), "ZYX".parse()?)?;
/// assert!((e.angles[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15 && !e.gimbal_lock);
/// assert!(e.angles[1].abs() < 1e-15 && e.angles[2].abs() < 1e-15);
/// let e = quaternion_to_euler(Quaternion::ZERO, "ZYX".parse()?).unwrap_err();
/// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn quaternion_to_euler(q: Quaternion, seq: EulerSequence) -> crate::error::Result<EulerAngles> {
    let p = Rotation::scaled(q)?;
    let (angles, gimbal_lock) = euler_angles([p.w, p.x, p.y, p.z], seq);
    Ok(EulerAngles { angles, gimbal_lock })
}

/// [`Rotation::to_euler`] of a quaternion (w, x, y, z), unit or scaled as above, on one number
/// or on lanes: the angles in sequence order and whether they are in gimbal lock. The batch
/// engine runs this very function on AVX2 and AVX-512 lanes, so its angles are the single
/// operation's to the bit. Every decision is a select.
///
/// Bernardes and Viollet's a, b, c, d are sums of two components (Tait–Bryan), each rounded,
/// and their half angles cancel where an angle is small; here each angle is instead one atan2
/// of arguments expanded into products of the components, each argument formed in twice the
/// precision from exact products and rounded once. With (i, j, k) the extrinsic axes and v_k
/// negated for an odd permutation:
///
/// - an outer angle, atan2(b, a) ± atan2(d, c), is atan2(b·c ± a·d, a·c ∓ b·d) by the
///   addition formula: for Tait–Bryan about the first extrinsic axis atan2(2(w·v_i + v_j·v_k),
///   w² − v_i² − v_j² + v_k²), about the last atan2(2(w·v_k + v_i·v_j), w² + v_i² − v_j² − v_k²)
///   (rotation matrix entries, up to |q|²); for proper ones atan2(v_i·v_j ∓ w·v_k,
///   w·v_j ± v_i·v_k);
/// - the Tait–Bryan middle angle 2·atan2(P, Q) − π/2, P² = c² + d², Q² = a² + b², which
///   cancels where it is small, is 2·atan2(s, n + P·Q) (tan(x − π/4) = (tan x − 1)/(tan x + 1))
///   with s = (P² − Q²)/2 = 2(w·v_j − v_i·v_k) and n = (P² + Q²)/2 = |q|²; the proper middle
///   angle is atan2(2·P·Q, Q² − P²) with P² = v_j² + v_k², Q² = w² + v_i².
///
/// What is left is the lane atan2's error (within an ulp) and the rounding of its two
/// arguments: on the accuracy search (20,002 inputs against mpmath) the normwise error of the
/// three angles is at most about 1.3 ε. The components (largest in [1, 2) or unit) cannot
/// overflow, and only below 1e-146 would a product's rounding error underflow.
///
/// At an exact singularity, where (a, b) or (c, d) is exactly zero and both outer angles'
/// arguments vanish, only one combination of the outer angles is defined: the third angle (in
/// sequence order) is 0 and the first is twice the defined half angle, atan2(b, a) with a ≥ 0
/// (q and −q are one rotation) or ±atan2(d, c), as one atan2 of the double angle.
#[inline(always)]
pub(crate) fn euler_angles<L: Lane>(q: [L; 4], seq: EulerSequence) -> ([L; 3], L::Mask) {
    let [w, x, y, z] = q;
    let extrinsic = !seq.intrinsic;
    // Work in extrinsic order: intrinsic ABC is extrinsic cba with the angles reversed.
    let [i, j, third] = if extrinsic { seq.axes } else { [seq.axes[2], seq.axes[1], seq.axes[0]] };
    let proper = i == third;
    let k = if proper { 3 - i - j } else { third };
    // The parity of (i, j, k): cyclic or not.
    let odd = (j + 3 - i) % 3 != 1;
    let v = [x, y, z];
    let (vi, vj) = (v[i], v[j]);
    let vk = v[k].neg_where(w.splat_mask(odd));
    let (wj, ik, ij, wk) = (w.two_prod(vj), vi.two_prod(vk), vi.two_prod(vj), w.two_prod(vk));
    let (ww, ii, jj, kk) = (w.two_prod(w), vi.two_prod(vi), vj.two_prod(vj), vk.two_prod(vk));
    let zero = w.splat(0.0);
    // The (y, x) of the angles about the first and the last extrinsic axis, and the middle.
    let (yx_i, yx_k, mut middle);
    if proper {
        yx_i = (round(sub2_lanes(ij, wk)), round(add2_lanes(wj, ik)));
        yx_k = (round(add2_lanes(ij, wk)), round(sub2_lanes(wj, ik)));
        let (p2, q2) = (add2_lanes(jj, kk), add2_lanes(ww, ii));
        let pq = sqrt_of_product(p2, q2);
        middle = atan2(pq.add(pq), round(sub2_lanes(q2, p2)));
    } else {
        let (wi, jk) = (w.two_prod(vi), vj.two_prod(vk));
        let (ww_jj, kk_ii) = (sub2_lanes(ww, jj), sub2_lanes(kk, ii));
        yx_i = (round(twice_lanes(add2_lanes(wi, jk))), round(add2_lanes(ww_jj, kk_ii)));
        yx_k = (round(twice_lanes(add2_lanes(ij, wk))), round(sub2_lanes(ww_jj, kk_ii)));
        let n = add2_lanes(add2_lanes(ww, jj), add2_lanes(kk, ii));
        let s = twice_lanes(sub2_lanes(wj, ik));
        let pq = sqrt_of_product(add2_lanes(n, s), sub2_lanes(n, s));
        let half = atan2(round(s), round(add2_lanes(n, (pq, zero))));
        middle = half.add(half);
    }
    // The half angles' arguments, only for the exact singularities and their a ≥ 0 choice.
    let (a, b, c, d) =
        if proper { (w, vi, vj, vk) } else { (w.sub(vj), vi.add(vk), vj.add(w), vk.sub(vi)) };
    let negative = a.lt(zero);
    let (a, b, c, d) = (
        a.neg_where(negative),
        b.neg_where(negative),
        c.neg_where(negative),
        d.neg_where(negative),
    );
    let ab_undefined = L::and(a.eq(zero), b.eq(zero)); // middle angle exactly π (before the shift)
    let cd_undefined = L::and(c.eq(zero), d.eq(zero)); // middle angle exactly 0
    let singular = L::or(ab_undefined, cd_undefined);
    // There the angle that is not the third in sequence order (about the last extrinsic axis
    // for an intrinsic sequence) is twice the defined half angle: atan2(2·c·d, c² − d²) of
    // that half angle's (c, d), which at the singularity are exact (components, or twice them). Not
    // 2·atan2(d, c): near ±2π that doubled angle would be wrapped, losing the bits of 2π. A
    // −0 for c would turn the angle ±π into ∓π, which 2·atan2(d, −0) is not.
    let (c_s, d_s) = (L::select(cd_undefined, a, c).add(zero), L::select(cd_undefined, b, d));
    let y_s = c_s.mul(d_s);
    let x_s = round(sub2_lanes(c_s.two_prod(c_s), d_s.two_prod(d_s)));
    // An outer angle of exactly ±π (a zero y, x < 0) takes the sign that atan2(b, a) ±
    // atan2(d, c) would give it, as scipy's: the half difference's, d's (the half sum is
    // within ±π/2). The sign of a zero y is otherwise an accident of the sums' order.
    let signed_zero = zero.copysign(d);
    let yx_i =
        (L::select(yx_i.0.eq(zero), signed_zero.neg_where(w.splat_mask(true)), yx_i.0), yx_i.1);
    let yx_k = (L::select(yx_k.0.eq(zero), signed_zero, yx_k.0), yx_k.1);
    let (yx_first, yx_third) = if extrinsic { (yx_i, yx_k) } else { (yx_k, yx_i) };
    let lead =
        atan2(L::select(singular, y_s.add(y_s), yx_first.0), L::select(singular, x_s, yx_first.1));
    let lead = lead.neg_where(L::and(ab_undefined, w.splat_mask(extrinsic)));
    let trail = L::select(singular, zero, atan2(yx_third.0, yx_third.1));
    let (about_i, mut about_k) = if extrinsic { (lead, trail) } else { (trail, lead) };
    if !proper {
        about_k = about_k.neg_where(w.splat_mask(odd));
        // |s| ≤ n ≤ n + P·Q, but their roundings could tip the ratio past 1; and at the exact
        // singularities P² and Q², found from sums, need not come out exactly 0.
        let (up, down) = (w.splat(FRAC_PI_2), w.splat(-FRAC_PI_2));
        middle = middle.min(up).max(down);
        middle = L::select(ab_undefined, up, L::select(cd_undefined, down, middle));
    }
    let t = w.splat(GIMBAL_THRESHOLD);
    let gimbal_lock = if proper {
        L::or(middle.le(t), middle.ge(w.splat(PI).sub(t)))
    } else {
        middle.abs().ge(w.splat(FRAC_PI_2).sub(t))
    };
    let (first, last) = if extrinsic { (about_i, about_k) } else { (about_k, about_i) };
    ([wrap(first), middle.add(zero), wrap(last)], gimbal_lock)
}

/// hi + lo rounded (once but for the low part's own rounding, of order ε² of the sum).
#[inline(always)]
fn round<L: Lane>((hi, lo): (L, L)) -> L {
    hi.add(lo)
}

/// √(p·q) for p, q ≥ 0 given as unevaluated sums, rounded twice (the product, the root): a
/// Newton step to twice the precision cost 5% of the batch and moved no error on the search,
/// as P·Q enters the middle angle beside a term at least as large with its own rounding.
/// Clamped at 0: where p or q cancelled to nothing the rounded product may be a little
/// negative.
#[inline(always)]
fn sqrt_of_product<L: Lane>(p: (L, L), q: (L, L)) -> L {
    mul2_round_lanes(p, q).max(p.0.splat(0.0)).sqrt()
}

/// Into [−π, π] (the input is within [−2π, 2π]). +0 for −0, so that outputs are unique.
#[inline(always)]
fn wrap<L: Lane>(x: L) -> L {
    let (pi, tau) = (x.splat(PI), x.splat(TAU));
    let y = L::select(x.gt(pi), x.sub(tau), L::select(x.lt(x.splat(-PI)), x.add(tau), x));
    y.add(x.splat(0.0))
}

/// [cos(θ/2), sin(θ/2)·e_axis].
fn elementary(axis: usize, angle: f64) -> Quaternion {
    let (s, c) = (0.5 * angle).sin_cos();
    let mut v = [0.0; 3];
    v[axis] = s;
    Quaternion::from_wxyz(c, v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(s: &str) -> EulerSequence {
        s.parse().unwrap()
    }

    /// The outer angles are compared modulo 2π (π and −π are the same angle).
    fn assert_angles(got: Vec3, expected: Vec3, tol: f64) {
        for k in 0..3 {
            let mut d = (got[k] - expected[k]).abs();
            if k != 1 {
                d = d.min((d - TAU).abs());
            }
            assert!(d <= tol, "expected {expected:?}, got {got:?}");
        }
    }

    #[test]
    fn parse_and_display() {
        for s in EulerSequence::all() {
            let text = s.to_string();
            assert_eq!(text.parse::<EulerSequence>().unwrap(), s);
        }
        assert_eq!(EulerSequence::all().iter().filter(|s| s.is_proper()).count(), 12);
        assert!(seq("ZYZ").is_proper() && !seq("zyx").is_proper());
        assert!(seq("ZYX").is_intrinsic() && !seq("zyx").is_intrinsic());
        assert_eq!(seq("zyx").axes(), [2, 1, 0]);
        for bad in ["", "xy", "xyzx", "Zyx", "xxy", "xyy", "abc", "xé", "XY Z", "x\u{0}z"] {
            let e = bad.parse::<EulerSequence>().unwrap_err();
            assert_eq!(e.code, ErrorCode::InvalidEulerSequence, "{bad:?}");
        }
        assert!("Zyx".parse::<EulerSequence>().unwrap_err().message.contains("mixes cases"));
    }

    #[test]
    fn intrinsic_is_extrinsic_reversed() {
        let angles = [0.3, -1.1, 2.5];
        for s in EulerSequence::all().into_iter().filter(|s| s.is_intrinsic()) {
            let mut rev = s.to_string().to_lowercase().chars().collect::<Vec<_>>();
            rev.reverse();
            let ext: EulerSequence = rev.into_iter().collect::<String>().parse().unwrap();
            let a = Rotation::from_euler(s, angles).unwrap().quaternion();
            let b =
                Rotation::from_euler(ext, [angles[2], angles[1], angles[0]]).unwrap().quaternion();
            assert_eq!(a, b, "{s} vs {ext}");
        }
    }

    /// The active elementary rotation matrix about axis k.
    fn elementary_matrix(k: usize, t: f64) -> crate::rotation::Mat3 {
        let (s, c) = t.sin_cos();
        let mut m = [[0.0; 3]; 3];
        m[k][k] = 1.0;
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        m[i][i] = c;
        m[j][j] = c;
        m[i][j] = -s;
        m[j][i] = s;
        m
    }

    fn mat_mul(a: &crate::rotation::Mat3, b: &crate::rotation::Mat3) -> crate::rotation::Mat3 {
        std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
    }

    #[test]
    fn matches_products_of_elementary_matrices() {
        // scipy: extrinsic "xyz" (a, b, c) is Rz(c) Ry(b) Rx(a); intrinsic "XYZ" is Rx(a) Ry(b) Rz(c).
        let angles = [0.7, -0.4, 2.9];
        for s in EulerSequence::all() {
            let m: Vec<_> = (0..3).map(|k| elementary_matrix(s.axes()[k], angles[k])).collect();
            let expected = if s.is_intrinsic() {
                mat_mul(&mat_mul(&m[0], &m[1]), &m[2])
            } else {
                mat_mul(&mat_mul(&m[2], &m[1]), &m[0])
            };
            let got = Rotation::from_euler(s, angles).unwrap().to_matrix();
            for i in 0..3 {
                for j in 0..3 {
                    assert!(
                        (got[i][j] - expected[i][j]).abs() < 1e-15,
                        "{s}: {got:?} vs {expected:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn qb_euler_angles() {
        // qb = [2, 0, −2√3, 0]/4: a rotation of −120° about y.
        let s3 = 3.0_f64.sqrt();
        let qb = Rotation::new(Quaternion::from_wxyz(0.5, 0.0, -s3 / 2.0, 0.0)).unwrap();
        let zyx = qb.to_euler(seq("ZYX"));
        // Tait–Bryan middle angle in [−π/2, π/2]: −120° about y = (180°, −60°, 180°).
        assert_angles(zyx.angles, [PI, -PI / 3.0, PI], 1e-15);
        assert!(!zyx.gimbal_lock);
        let ext = qb.to_euler(seq("zyx"));
        assert_angles(ext.angles, [PI, -PI / 3.0, PI], 1e-15);
        let zyz = qb.to_euler(seq("ZYZ"));
        // proper: middle in [0, π]: (π, 2π/3, π) — or equivalently (0, −2π/3, 0) out of range.
        assert_angles(zyz.angles, [PI, 2.0 * PI / 3.0, PI], 1e-15);
        for s in ["ZYX", "zyx", "ZYZ"] {
            let back = Rotation::from_euler(seq(s), qb.to_euler(seq(s)).angles).unwrap();
            let d = back.quaternion();
            let e = qb.quaternion().canonical();
            assert!((d.w - e.w).abs() < 1e-15 && (d.y - e.y).abs() < 1e-15, "{s}: {d:?}");
        }
    }

    #[test]
    fn exact_gimbal_lock_puts_everything_in_the_first_angle() {
        // ZYZ with middle 0 exactly: a pure rotation about z.
        let r = Rotation::new(Quaternion::from_wxyz(0.8, 0.0, 0.0, 0.6)).unwrap();
        let e = r.to_euler(seq("ZYZ"));
        assert!(e.gimbal_lock);
        assert_angles(e.angles, [2.0 * 0.6_f64.atan2(0.8), 0.0, 0.0], 1e-15);
        let e = r.to_euler(seq("zyz"));
        assert_angles(e.angles, [2.0 * 0.6_f64.atan2(0.8), 0.0, 0.0], 1e-15);
        // ZYZ with middle π exactly: w = z = 0.
        let r = Rotation::new(Quaternion::from_wxyz(0.0, 0.6, 0.8, 0.0)).unwrap();
        for s in ["ZYZ", "zyz"] {
            let e = r.to_euler(seq(s));
            assert!(e.gimbal_lock && e.angles[2] == 0.0 && e.angles[1] == PI, "{s}: {e:?}");
            let back = Rotation::from_euler(seq(s), e.angles).unwrap().quaternion();
            let d = (back.x - 0.6).abs().max((back.y - 0.8).abs()).max(back.w.abs());
            assert!(d < 1e-15, "{s}: {back:?}");
        }
    }

    #[test]
    fn identity_and_non_finite() {
        for s in EulerSequence::all() {
            let e = Rotation::IDENTITY.to_euler(s);
            assert_eq!(e.angles, [0.0; 3], "{s}");
            assert_eq!(e.gimbal_lock, s.is_proper());
            let err = Rotation::from_euler(s, [0.0, f64::NAN, 0.0]).unwrap_err();
            assert_eq!(err.code, ErrorCode::NonFiniteInput);
        }
    }

    /// The search's old worst input (3.72 ε before the angles came from exact products) and
    /// others near and away from gimbal lock, against mpmath at 50 digits from these exact
    /// f64 inputs (scripts/accuracy/refs.py), each angle as hi + lo.
    #[test]
    fn angles_are_within_the_searched_bound_of_mpmath() {
        type Case = ([f64; 4], &'static str, [(f64, f64); 3]);
        let cases: [Case; 4] = [
            (
                [
                    0.015_051_036_498_752_302,
                    -0.001_414_590_095_989_548_6,
                    -0.001_504_199_663_694_181_1,
                    -0.000_324_581_701_141_559_47,
                ],
                "ZYX",
                [
                    (-0.024_379_518_254_169_16, 1.239_841_572_370_161_2e-18),
                    (-0.201_434_306_811_974_55, 9.354_591_046_946_837e-20),
                    (-0.184_957_992_007_845, -9.590_216_666_176_672e-19),
                ],
            ),
            // Tait–Bryan, 1e-6 from gimbal lock.
            (
                [
                    0.231_075_000_466_759_58,
                    0.072_992_600_102_986_89,
                    0.231_075_205_531_510_56,
                    0.072_992_729_223_396_68,
                ],
                "zyx",
                [
                    (2.885_615_440_577_173_5, 1.496_692_898_400_567_5e-16),
                    (1.570_795_326_794_896_6, -3.457_962_769_267_736_4e-17),
                    (-2.273_687_864_260_259, -1.635_113_871_631_013e-16),
                ],
            ),
            // Proper, 1e-6 from gimbal lock.
            (
                [
                    -0.534_314_838_045_645_8,
                    10.227_761_665_724_138,
                    2.178_215_363_926_863e-6,
                    -4.634_493_293_512_282e-6,
                ],
                "XZX",
                [
                    (-1.079_240_646_196_936_6, -4.625_526_581_617_219_5e-17),
                    (1e-6, -3.193_503_809_731_763_5e-23),
                    (-1.957_963_663_543_757_6, 4.025_408_407_985_769_4e-17),
                ],
            ),
            (
                [
                    79.696_601_085_068_55,
                    -31.060_219_744_295_434,
                    35.426_920_675_310_875,
                    -4.317_858_550_901_15,
                ],
                "XYX",
                [
                    (-0.492_904_920_666_327, -1.853_221_808_040_055_4e-17),
                    (0.790_565_833_082_217_4, -1.316_714_002_869_352_2e-17),
                    (-0.250_339_856_195_190_3, -4.800_022_975_828_056e-18),
                ],
            ),
        ];
        for ([w, x, y, z], s, exact) in cases {
            let e = quaternion_to_euler(Quaternion::from_wxyz(w, x, y, z), seq(s)).unwrap();
            // got − hi is exact (Sterbenz): the error to twice the precision.
            let err = (0..3).map(|k| ((e.angles[k] - exact[k].0) - exact[k].1).abs());
            let scale = exact.iter().map(|a| a.0.abs()).fold(0.0, f64::max);
            let eps = err.fold(0.0, f64::max) / scale / f64::EPSILON;
            println!("{s}: {eps:.3} ε");
            assert!(eps <= 1.1, "{s}: {:?} is {eps} ε from mpmath's {exact:?}", e.angles);
        }
    }
}
