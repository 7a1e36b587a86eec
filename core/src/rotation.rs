//! Rotations: unit quaternions under the contract's conventions (active rotation of column
//! vectors, v' = q v q* = R v; R(a·b) = R(a) R(b)).

use crate::error::{Error, ErrorCode, Result};
use crate::exact::{
    PI, add2_lanes, atan2_2, cos_sinc_of_norm, div2, norm2_lanes, recip2_lanes, sqrt2, sub2_lanes,
    sum_sq2, twice_lanes, two_prod, two_sum, two_sum_lanes,
};
use crate::lanes::{Lane, finite};
use crate::motion::Frame;
use crate::quaternion::{Quaternion, conj, direction, hamilton, hamilton2, norm_of, split};
use crate::scale::{P20, P1001, P1023, PM1000, ldexp, pow2_scale};

/// A 3-vector [x, y, z]: a vector to rotate, an axis, a rotation vector, MRPs, Euler angles.
pub type Vec3 = [f64; 3];
/// Row-major: `m[row][col]`.
pub type Mat3 = [[f64; 3]; 3];

/// A unit quaternion. The only way in is [`Rotation::new`] (or a constructor that produces a
/// unit quaternion by construction), so every `Rotation` is finite and of norm 1 to rounding.
///
/// Beside the unit quaternion it keeps the quaternion it was made from (times a power of two,
/// which is exact), because normalising rounds: â = q/|q| is off by ~ε in each component, and
/// where two rotations are nearly equal that ~ε is all of the small difference between them.
/// [`Rotation::relative`] and everything built on it form the difference from these exact
/// inputs. Two `Rotation`s are equal when their unit quaternions are.
#[derive(Debug, Clone, Copy)]
pub struct Rotation {
    q: Quaternion,
    /// The rotation is `given`/|`given`|; its largest component is in [1/2, 2), so products of
    /// two of them neither overflow nor underflow. The unit `q` itself for rotations that are
    /// computed rather than given.
    given: Quaternion,
}

impl PartialEq for Rotation {
    fn eq(&self, other: &Rotation) -> bool {
        self.q == other.q
    }
}

impl Rotation {
    /// The rotation by 0: the quaternion 1.
    pub const IDENTITY: Rotation = Rotation::unit(Quaternion::IDENTITY);

    /// Normalises q. Zero, subnormal-only and non-finite quaternions are `invalid_quaternion`:
    /// they have no direction worth trusting. The scaling by a power of two is exact, so
    /// 1e-150 and 1e150 normalise as accurately as 1.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Quaternion, Rotation};
    ///
    /// let r = Rotation::new(Quaternion::from_wxyz(1e-150, 1e-150, 0.0, 0.0))?;
    /// let h = std::f64::consts::FRAC_1_SQRT_2;
    /// assert!(r.quaternion().sub(Quaternion::from_wxyz(h, h, 0.0, 0.0))?.max_abs() < 1e-15);
    /// let e = Rotation::new(Quaternion::ZERO).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidQuaternion);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn new(q: Quaternion) -> Result<Rotation> {
        let given = Rotation::scaled(q)?;
        let [w, x, y, z] = unit_lanes(given.to_wxyz());
        Ok(Rotation { q: Quaternion::from_wxyz(w, x, y, z), given })
    }

    /// A rotation computed as a unit quaternion: it is its own `given`.
    const fn unit(q: Quaternion) -> Rotation {
        Rotation { q, given: q }
    }

    /// `new`'s checks, then q·2^-e with e = floor(log2 max|qᵢ|): exact, with the largest
    /// component in [1, 2). The rotation is this over its norm.
    pub(crate) fn scaled(q: Quaternion) -> Result<Quaternion> {
        let ([w, x, y, z], ok) = scale_lanes(q.to_wxyz());
        if ok {
            return Ok(Quaternion::from_wxyz(w, x, y, z));
        }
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
        Ok(q.scale(pow2_scale(m)))
    }

    /// For constructors whose output is unit by construction (to rounding).
    #[must_use]
    pub(crate) const fn from_unit_unchecked(q: Quaternion) -> Rotation {
        Rotation::unit(q)
    }

    /// The unit quaternion, for its components or for [`Quaternion`]'s algebra.
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::{Quaternion, Rotation};
    ///
    /// assert_eq!(Rotation::IDENTITY.quaternion(), Quaternion::IDENTITY);
    /// // About x by 90°: [cos 45°, sin 45°, 0, 0] = [0.7071…, 0.7071…, 0, 0].
    /// let q = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2)?.quaternion();
    /// assert!((q.w - 0.5f64.sqrt()).abs() < 1e-15 && (q.x - 0.5f64.sqrt()).abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub const fn quaternion(self) -> Quaternion {
        self.q
    }
}

/// [`Rotation::scaled`] on lanes: q·2^-e (exact), and the mask of the lanes it is exact for
/// (finite, max|qᵢ| in [2^-1022, 2^1023)); the scalar code scales the others, or words their
/// error.
#[inline(always)]
pub(crate) fn scale_lanes<L: Lane>(q: [L; 4]) -> ([L; 4], L::Mask) {
    let [a, b, c, d] = q;
    let fin = L::and(L::and(finite(a), finite(b)), L::and(finite(c), finite(d)));
    let m = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
    let ok = L::and(fin, L::and(m.ge(a.splat(f64::MIN_POSITIVE)), m.lt(a.splat(P1023))));
    let s = m.pow2_neg_exponent(ok);
    ([a.mul(s), b.mul(s), c.mul(s), d.mul(s)], ok)
}

/// p/|p| for a scaled p (largest component in [1, 2)): the last step of [`Rotation::new`].
#[inline(always)]
pub(crate) fn unit_lanes<L: Lane>(p: [L; 4]) -> [L; 4] {
    let [a, b, c, d] = p;
    let n = a.mul(a).add(b.mul(b)).add(c.mul(c)).add(d.mul(d)).sqrt();
    [a.div(n), b.div(n), c.div(n), d.div(n)]
}

/// [`Rotation::new`] on lanes, with [`scale_lanes`]'s mask.
#[inline(always)]
pub(crate) fn normalize_lanes<L: Lane>(q: [L; 4]) -> ([L; 4], L::Mask) {
    let (p, ok) = scale_lanes(q);
    (unit_lanes(p), ok)
}

/// The rotation of a scaled vector p by g/|g|, for a scaled quaternion g = (w, u) (largest
/// component near 1, as [`Rotation`]'s `given`): p + c, c = 2(w·a + u × a)/|g|² with
/// a = u × p, the unit formula p + w·t + u × t (t = 2u × p) for a g of any length. a, c and
/// |g|² are carried to twice the precision from exact products, and each component is rounded
/// once, in the final p + c. From g rather than the unit quaternion: g/|g| would round each
/// component, and near a half turn, where |c| ≈ 2|p|, that ~ε in u is several ulps of the
/// answer.
#[inline(always)]
pub(crate) fn rotate_scaled_lanes<L: Lane>(g: [L; 4], p: [L; 3]) -> [L; 3] {
    let [w, x, y, z] = g;
    let u = [x, y, z];
    let (sh, sl) = twice_lanes(recip2_lanes(norm2_lanes(g).1));
    let mut a = [(w, w); 3];
    for (i, ai) in a.iter_mut().enumerate() {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        *ai = sub2_lanes(u[j].two_prod(p[k]), u[k].two_prod(p[j]));
    }
    let mut out = p;
    for (i, o) in out.iter_mut().enumerate() {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let uxa = sub2_lanes(u[j].two_prod(a[k].0), u[k].two_prod(a[j].0));
        let (dh, dl) = add2_lanes(w.two_prod(a[i].0), uxa);
        // The low parts of a enter once, to first order.
        let dl = dl.add(w.mul(a[i].1).add(u[j].mul(a[k].1).sub(u[k].mul(a[j].1))));
        let (ch, ce) = dh.two_prod(sh);
        let cl = ce.add(dh.mul(sl).add(dl.mul(sh)));
        let (t, te) = two_sum_lanes(p[i], ch);
        *o = t.add(te.add(cl));
    }
    out
}

/// [`Rotation::rotate`] on lanes, for a scaled q (the `given` of [`Rotation::new`], that is
/// [`scale_lanes`]'s): v scaled by 2^-e (e = floor(log2 max|vᵢ|)),
/// rotated, scaled back; the mask of the lanes this is exact for (v finite, max|vᵢ| in
/// [2^-1000, 2^1001), where each scaling is one step, and a finite result).
#[inline(always)]
pub(crate) fn rotate_lanes<L: Lane>(q: [L; 4], v: [L; 3]) -> ([L; 3], L::Mask) {
    let fin = L::and(L::and(finite(v[0]), finite(v[1])), finite(v[2]));
    let m = v[0].splat(0.0).max(v[0].abs()).max(v[1].abs()).max(v[2].abs());
    let mut ok = L::and(fin, L::and(m.ge(m.splat(PM1000)), m.lt(m.splat(P1001))));
    let (down, up) = (m.pow2_neg_exponent(ok), m.pow2_exponent(ok));
    let p = [v[0].mul(down), v[1].mul(down), v[2].mul(down)];
    let [r0, r1, r2] = rotate_scaled_lanes(q, p);
    let r = [r0.mul(up), r1.mul(up), r2.mul(up)];
    ok = L::and(ok, L::and(L::and(finite(r[0]), finite(r[1])), finite(r[2])));
    (r, ok)
}

fn non_finite(field: &str) -> Error {
    Error::new(ErrorCode::NonFiniteInput, "input numbers must be finite").at(field)
}

fn check_vec(v: Vec3, field: &str) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(non_finite(field)) }
}

/// The angle θ ∈ [0, π] of a unit quaternion as a rotation, with the sign of q already chosen
/// so that w ≥ 0. atan2(|v|, w) rather than acos(w): near θ = 0, w = cos(θ/2) ≈ 1 − θ²/8 keeps
/// only about half of θ's digits, and acos's slope is infinite there; |v| = sin(θ/2) keeps them
/// all. (Near θ = π the roles swap, and atan2 again uses the accurate one.)
fn half_angle(q: Quaternion) -> f64 {
    f64::atan2(norm_of(q.vector()), q.w)
}

/// The rotation vector of q/|q| for any finite non-zero q (neither the angle nor the direction
/// depends on |q|).
fn rotation_vector_of(q: Quaternion) -> Vec3 {
    let q = q.canonical();
    match direction(q.vector()) {
        None => [0.0; 3],
        Some((u, _, _)) => {
            let a = 2.0 * half_angle(q);
            u.map(|c| c * a)
        }
    }
}

/// a⁻¹·b (body frame) or b·a⁻¹ (world frame) of unnormalised a, b (largest components in
/// [1/2, 2)), unnormalised, as [`hamilton2`] of a's conjugate (negation is exact): each
/// component to twice the precision, so that its relative accuracy survives the cancellation
/// when a ≈ ±b.
#[inline(always)]
fn difference2<const F: bool>(a: Quaternion, b: Quaternion, frame: Frame) -> [(f64, f64); 4] {
    let a = conj(a);
    match frame {
        Frame::Body => hamilton2::<F>(a, b),
        Frame::World => hamilton2::<F>(b, a),
    }
}

/// 2^-480.
const PM480: f64 = f64::from_bits((1023 - 480) << 52);

/// r in twice the precision (as [`difference2`] gives it) in polar form: with `canonical`,
/// the sign that makes it canonical (w > 0, else the first non-zero of x, y, z positive, as
/// [`Quaternion::canonical`]; without, r as it is, for the principal branch of a power), its
/// vector part scaled by 2^-e (exact) so that squares neither under- nor overflow whatever the
/// angle, and |v|·2^-e, both in twice the precision. `None` when the vector part is zero
/// (hi = 0 implies lo = 0).
struct Polar {
    w: (f64, f64),
    v: [(f64, f64); 3],
    n: (f64, f64),
    e: i32,
}

#[inline(always)]
fn polar<const F: bool>(r: [(f64, f64); 4], canonical: bool) -> Option<Polar> {
    let [w, x, y, z] = r;
    let m = x.0.abs().max(y.0.abs()).max(z.0.abs());
    if m == 0.0 {
        return None;
    }
    // Squares of components above 2^-480 are normal: the scaling is needed only for angles
    // below ~1e-144, and is skipped (e = 0) otherwise.
    let e = if m >= PM480 { 0 } else { split([x.0, y.0, z.0])?.1 };
    let negate = canonical
        && if w.0 != 0.0 { w.0 < 0.0 } else { [x, y, z].iter().find(|c| c.0 != 0.0)?.0 < 0.0 };
    let sign = if negate { -1.0 } else { 1.0 };
    let v = if e == 0 {
        [x, y, z].map(|(h, l)| (sign * h, sign * l))
    } else {
        [x, y, z].map(|(h, l)| (sign * ldexp(h, -e), sign * ldexp(l, -e)))
    };
    let n = sqrt2::<F>(sum_sq2::<F, 3>(v));
    Some(Polar { w: (sign * w.0, sign * w.1), v, n, e })
}

impl Polar {
    /// atan2(|v|, w) ∈ [0, π] in twice the precision: half the rotation angle (of r as it
    /// is: above π/2 for w < 0 when the polar form is not canonical).
    #[inline(always)]
    fn half_angle<const F: bool>(&self) -> (f64, f64) {
        let n =
            if self.e == 0 { self.n } else { (ldexp(self.n.0, self.e), ldexp(self.n.1, self.e)) };
        atan2_2::<F>(n, self.w)
    }

    /// The rotation vector divided by `dt` (finite, > 0): v·(θ/(|v|·dt)) with θ/(|v|·dt) and
    /// each product to twice the precision, so each component is rounded once.
    #[inline(always)]
    fn rotation_vector<const F: bool>(&self, dt: f64) -> Vec3 {
        let (h, l) = self.half_angle::<F>();
        let (ah, al) = (2.0 * h, 2.0 * l);
        // In the scaled frame v/|v| is unchanged, and |v|·dt cannot overflow (|v| < 4).
        let (dh, dl) = two_prod::<F>(self.n.0, dt);
        let dl = dl + self.n.1 * dt;
        let (kh, kl) = div2::<F>((ah, al), (dh, dl));
        self.v.map(|(vh, vl)| {
            let (p, pl) = two_prod::<F>(vh, kh);
            p + (pl + vh * kl + vl * kh)
        })
    }

    /// r^t/|r|^t = [cos tφ, sin tφ · v/|v|] with φ = atan2(|v|, w) (the principal branch, as
    /// [`Quaternion::powf`]), each component rounded once but for the sine's and cosine's own
    /// rounding: tφ is carried to twice the precision, so a large |t| does not multiply the
    /// rounding of φ. `None` when tφ overflows.
    #[inline(always)]
    fn power<const F: bool>(&self, t: f64) -> Option<Quaternion> {
        let ((sh, sl), c) = sin_cos_of_product::<F>(t, self.half_angle::<F>())?;
        // v/|v| is the same in the scaled frame.
        let (kh, kl) = div2::<F>((sh, sl), self.n);
        let [x, y, z] = self.v.map(|(vh, vl)| {
            let (p, pl) = two_prod::<F>(vh, kh);
            p + (pl + vh * kl + vl * kh)
        });
        Some(Quaternion::from_wxyz(c, x, y, z))
    }
}

/// (sin a as hi + lo, cos a) for a = t·(h + l), or `None` when a overflows. While |a| < 2^30
/// it is carried to twice the precision and enters to first order, sin(a + d) = sin a + d·cos a
/// (d < 2^-22, so d² is below ε² of the answer); beyond, the low part is not kept (an ulp of
/// such an angle is a good part of a turn's 2^-22).
#[inline(always)]
fn sin_cos_of_product<const F: bool>(t: f64, (h, l): (f64, f64)) -> Option<((f64, f64), f64)> {
    let a = t * h;
    if !a.is_finite() {
        return None;
    }
    if a.abs() >= P30 || t.abs() >= P900 {
        let (s, c) = a.sin_cos();
        return Some(((s, 0.0), c));
    }
    let (a, al) = two_prod::<F>(t, h);
    let d = al + t * l;
    let (s, c) = a.sin_cos();
    Some(((s, d * c), c - d * s))
}

/// 2^30 and 2^900.
const P30: f64 = f64::from_bits((1023 + 30) << 52);
const P900: f64 = f64::from_bits((1023 + 900) << 52);

/// q^t/|q|^t, the principal branch, for a finite q whose largest component is in [1/2, 2)
/// (see [`Quaternion::powf`]); `None` when tφ overflows. A real q has no axis: a positive one
/// gives the identity, a negative one (φ = π) the i axis, [cos tπ, sin tπ, 0, 0].
#[inline(always)]
pub(crate) fn power_of<const F: bool>(q: Quaternion, t: f64) -> Option<Quaternion> {
    power_of_parts::<F>(q.to_wxyz().map(|c| (c, 0.0)), t)
}

#[inline(always)]
fn power_of_parts<const F: bool>(r: [(f64, f64); 4], t: f64) -> Option<Quaternion> {
    match polar::<F>(r, false) {
        Some(p) => p.power::<F>(t),
        None if r[0].0 > 0.0 => Some(Quaternion::from_wxyz(1.0, 0.0, 0.0, 0.0)),
        None => {
            let ((s, sl), c) = sin_cos_of_product::<F>(t, PI)?;
            Some(Quaternion::from_wxyz(c, s + sl, 0.0, 0.0))
        }
    }
}

/// a·(a⁻¹b)^t for given a, b (largest components in [1/2, 2)), normalised to twice the
/// precision and rounded once: the difference a⁻¹b, its power and the final product all
/// without the rounding of a unit quaternion. `None` when t·φ overflows.
#[inline(always)]
pub(crate) fn slerp_of<const F: bool>(a: Quaternion, b: Quaternion, t: f64) -> Option<Quaternion> {
    let p = power_of_parts::<F>(difference2::<F>(a, b, Frame::Body), t)?;
    Some(unit2::<F>(hamilton2::<F>(a, p)))
}

/// [`crate::exact::unit2`] as a quaternion.
#[inline(always)]
fn unit2<const F: bool>(r: [(f64, f64); 4]) -> Quaternion {
    let [w, x, y, z] = crate::exact::unit2::<F>(r);
    Quaternion::from_wxyz(w, x, y, z)
}

/// A running product of rotations in twice the precision, for `integrate`: the product is
/// never rounded between steps, and each step's factor exp(½·ω·Δt) is formed from the exact
/// ω·Δt, so N steps add up their factors' own roundings (the sine and cosine of a quarter of
/// the step's angle, ~|ωΔt|·ε each) and not N roundings of a unit quaternion.
pub(crate) struct Product2 {
    p: [(f64, f64); 4],
}

impl Product2 {
    /// Starts from `r`'s given quaternion (exact).
    pub(crate) fn new(r: Rotation) -> Product2 {
        Product2 { p: r.given.to_wxyz().map(|c| (c, 0.0)) }
    }

    /// Multiplies by exp(½·ω·h) on the right (`Body`) or the left (`World`); ω·h is finite.
    pub(crate) fn step(&mut self, omega: Vec3, h: f64, frame: Frame) -> Result<()> {
        let f = step_factor(omega, h)?;
        self.p = match frame {
            Frame::Body => hamilton22(self.p, f),
            Frame::World => hamilton22(f, self.p),
        };
        Ok(())
    }

    /// The product so far, each unit component rounded once.
    pub(crate) fn rotation(&self) -> Rotation {
        let (given, _) = scale_lanes(self.p.map(|c| c.0));
        Rotation {
            q: unit2::<false>(self.p),
            given: Quaternion::from_wxyz(given[0], given[1], given[2], given[3]),
        }
    }
}

/// 2^-480 and 2^500.
const STEP_MIN: f64 = f64::from_bits((1023 - 480) << 52);
const FACTOR_END: f64 = f64::from_bits((1023 + 500) << 52);

/// exp(½·v) for v = ω·h in twice the precision: [cos(θ/2), sin(θ/2)·v/θ], θ = |v|. The sine and
/// cosine of θ/2 come from those of θ/4 (sin = 2·s·c, cos = 1 − 2s²), so that the cosine's
/// error is ~θ²·ε rather than half an ulp of 1; the low part of θ enters to first order.
fn step_factor(omega: Vec3, h: f64) -> Result<[(f64, f64); 4]> {
    let exact = omega.iter().all(|c| c.abs() < FACTOR_END) && h.abs() < FACTOR_END;
    let v: [(f64, f64); 3] =
        omega.map(|c| if exact { two_prod::<false>(c, h) } else { (c * h, 0.0) });
    let m = v.iter().fold(0.0_f64, |m, c| m.max(c.0.abs()));
    if m == 0.0 {
        return Ok([(1.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)]);
    }
    if m < STEP_MIN {
        // θ² is below 2^-958: cos(θ/2) = 1 and sin(θ/2)/θ = ½ to far beyond twice the precision.
        return Ok([(1.0, 0.0), (v[0].0 * 0.5, 0.0), (v[1].0 * 0.5, 0.0), (v[2].0 * 0.5, 0.0)]);
    }
    if m >= P30 || !exact {
        // An ulp of such an angle is a good part of a turn: nothing to carry.
        let q = Rotation::from_rotation_vector(v.map(|c| c.0))?.quaternion().to_wxyz();
        return Ok(q.map(|c| (c, 0.0)));
    }
    let n = sqrt2::<false>(sum_sq2::<false, 3>(v));
    let (sq, cq) = (0.25 * n.0).sin_cos();
    let (p, pl) = two_prod::<false>(sq, cq);
    let (s2, s2l) = two_prod::<false>(sq, sq);
    let (sin, sin_l) = (2.0 * p, 2.0 * pl);
    let (c, cl) = two_sum(1.0, -2.0 * s2);
    // θ/2 = n.0/2 + n.1/2: sin(x + d) = sin x + d·cos x, cos(x + d) = cos x − d·sin x.
    let d = 0.5 * n.1;
    let (sin, sin_l) = (sin, sin_l + d * c);
    let cos = two_sum(c, cl - 2.0 * s2l - d * sin);
    let (kh, kl) = div2::<false>((sin, sin_l), n);
    let [x, y, z] = v.map(|(vh, vl)| {
        let (q, ql) = two_prod::<false>(vh, kh);
        (q, ql + vh * kl + vl * kh)
    });
    Ok([cos, x, y, z])
}

/// The Hamilton product of two quaternions in twice the precision: the products of the high
/// parts exact and summed as [`hamilton2`]'s, the cross terms with the low parts added in f64.
fn hamilton22(a: [(f64, f64); 4], b: [(f64, f64); 4]) -> [(f64, f64); 4] {
    let ah = Quaternion::from_wxyz(a[0].0, a[1].0, a[2].0, a[3].0);
    let bh = Quaternion::from_wxyz(b[0].0, b[1].0, b[2].0, b[3].0);
    let al = Quaternion::from_wxyz(a[0].1, a[1].1, a[2].1, a[3].1);
    let bl = Quaternion::from_wxyz(b[0].1, b[1].1, b[2].1, b[3].1);
    let cross = hamilton(ah, bl).to_wxyz();
    let cross2 = hamilton(al, bh).to_wxyz();
    let mut r = hamilton2::<false>(ah, bh);
    for ((c, x), y) in r.iter_mut().zip(cross).zip(cross2) {
        *c = two_sum(c.0, c.1 + x + y);
    }
    r
}

/// The angle of a⁻¹·b in [0, π] for given quaternions a, b.
#[inline(always)]
pub(crate) fn angle_between<const F: bool>(a: Quaternion, b: Quaternion) -> f64 {
    polar::<F>(difference2::<F>(a, b, Frame::Body), true).map_or(0.0, |p| {
        let (h, l) = p.half_angle::<F>();
        2.0 * (h + l)
    })
}

/// a⁻¹·b or b·a⁻¹ (by `frame`) for given quaternions a, b, normalised to twice the
/// precision, so that each component, the small ones of nearly equal rotations included, is
/// rounded once.
#[inline(always)]
pub(crate) fn relative_of<const F: bool>(a: Quaternion, b: Quaternion, frame: Frame) -> Rotation {
    let r = difference2::<F>(a, b, frame);
    // |r| = |a|·|b| ≥ 1/4 and each component is below 16: in range.
    let q = unit2::<F>(r);
    let (given, _) = scale_lanes(r.map(|c| c.0));
    let given = Quaternion::from_wxyz(given[0], given[1], given[2], given[3]);
    Rotation { q, given }
}

/// The rotation vector of a⁻¹·b or b·a⁻¹ (by `frame`) over `dt`, for given a, b.
#[inline(always)]
pub(crate) fn rotation_vector_between<const F: bool>(
    a: Quaternion,
    b: Quaternion,
    frame: Frame,
    dt: f64,
) -> Vec3 {
    polar::<F>(difference2::<F>(a, b, frame), true).map_or([0.0; 3], |p| p.rotation_vector::<F>(dt))
}

/// The exact products by the fused multiply-add where the CPU has it (the same bits, faster),
/// else by Dekker's product; see [`crate::exact::two_prod`].
macro_rules! fused_or_not {
    ($name:ident($($arg:expr),*)) => {{
        #[cfg(target_arch = "x86_64")]
        let r = match crate::batch::fma() {
            Some(t) => crate::batch::fused::$name(t, $($arg),*),
            None => $name::<false>($($arg),*),
        };
        #[cfg(not(target_arch = "x86_64"))]
        let r = $name::<false>($($arg),*);
        r
    }};
}

/// [`power_of`] with the products of the CPU (see [`fused_or_not`]).
pub(crate) fn power(q: Quaternion, t: f64) -> Option<Quaternion> {
    fused_or_not!(power_of(q, t))
}

impl Rotation {
    /// The same rotation with the canonical sign ([`Quaternion::canonical`]).
    ///
    /// ```
    /// use versor_core::{Quaternion, Rotation};
    ///
    /// // −1 is the identity rotation too; its canonical sign is +1.
    /// let r = Rotation::new(Quaternion::from_wxyz(-1.0, 0.0, 0.0, 0.0))?;
    /// assert_eq!(r.quaternion().w, -1.0);
    /// assert_eq!(r.canonical(), Rotation::IDENTITY);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn canonical(self) -> Rotation {
        let q = self.q.canonical();
        // q ≠ 0, so the canonical form differs in value from q exactly when it negated q.
        let given = if q == self.q { self.given } else { self.given.scale(-1.0) };
        Rotation { q, given }
    }

    /// For a unit quaternion the inverse is the conjugate.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let r = Rotation::from_axis_angle([1.0, 2.0, 3.0], 0.7)?;
    /// let q = r.quaternion();
    /// assert_eq!(r.inverse().quaternion().to_wxyz(), [q.w, -q.x, -q.y, -q.z]);
    /// assert!(r.compose(r.inverse()).angle() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn inverse(self) -> Rotation {
        Rotation { q: conj(self.q), given: conj(self.given) }
    }

    /// self·b: b is applied first, R(self·b) = R(self) R(b). Not renormalised: the product of
    /// two unit quaternions is unit to a few ulps, and callers of `multiply` expect the plain
    /// Hamilton product.
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2)?;
    /// let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2)?;
    /// // b first: x goes to y (b), then y to z (a).
    /// let v = a.compose(b).rotate([1.0, 0.0, 0.0])?;
    /// assert!((v[2] - 1.0).abs() < 1e-15 && v[0].abs() < 1e-15 && v[1].abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn compose(self, b: Rotation) -> Rotation {
        Rotation::unit(hamilton(self.q, b.q))
    }

    /// self⁻¹·b, the rotation taking frame self to frame b; the sign is left as computed.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([1.0, 0.0, 0.0], 0.4)?;
    /// let b = Rotation::from_axis_angle([0.0, 1.0, 1.0], -1.3)?;
    /// // a·(a⁻¹·b) = b.
    /// assert!(a.compose(a.relative(b)).angle_to(b) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    ///
    /// Formed from the quaternions self and b were made from, with each component's four
    /// products summed as if in twice the precision ([`crate::exact::dot4`]): where b is close
    /// to self the small vector part keeps its relative accuracy, not just ε of absolute.
    #[must_use]
    pub fn relative(self, b: Rotation) -> Rotation {
        fused_or_not!(relative_of(self.given, b.given, Frame::Body))
    }

    /// b·self⁻¹: the rotation taking self to b expressed in the world (fixed) frame rather
    /// than in self's (the conjugate of [`Rotation::relative`] by self), formed as accurately.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([1.0, 0.0, 0.0], 0.4)?;
    /// let b = Rotation::from_axis_angle([0.0, 1.0, 1.0], -1.3)?;
    /// // (b·a⁻¹)·a = b.
    /// assert!(a.relative_world(b).compose(a).angle_to(b) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn relative_world(self, b: Rotation) -> Rotation {
        fused_or_not!(relative_of(self.given, b.given, Frame::World))
    }

    /// The rotation vector of self⁻¹·b (`Frame::Body`) or b·self⁻¹ (`Frame::World`), divided
    /// by `dt` (finite, > 0; 1 for the vector itself), from the unnormalised difference in twice
    /// the precision: the angle and direction of a quaternion do not depend on its norm, so
    /// nothing is rounded by normalising it first, and each component is rounded once.
    #[must_use]
    pub(crate) fn rotation_vector_to(self, b: Rotation, frame: Frame, dt: f64) -> Vec3 {
        fused_or_not!(rotation_vector_between(self.given, b.given, frame, dt))
    }

    /// The rotation angle in [0, π]. |w| makes q and −q give the same angle.
    ///
    /// ```
    /// use std::f64::consts::TAU;
    /// use versor_core::Rotation;
    ///
    /// let r = Rotation::from_axis_angle([0.0, 0.0, 1.0], 1.0)?;
    /// assert!((r.angle() - 1.0).abs() < 1e-15);
    /// // 4 rad one way is 2π − 4 the other.
    /// let r = Rotation::from_axis_angle([0.0, 0.0, 1.0], 4.0)?;
    /// assert!((r.angle() - (TAU - 4.0)).abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn angle(self) -> f64 {
        2.0 * f64::atan2(norm_of(self.q.vector()), self.q.w.abs())
    }

    /// The angle of self⁻¹·b, in [0, π].
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([0.0, 0.0, 1.0], 0.25)?;
    /// let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], 1.0)?;
    /// assert!((a.angle_to(b) - 0.75).abs() < 1e-15);
    /// assert_eq!(a.angle_to(a), 0.0);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn angle_to(self, b: Rotation) -> f64 {
        fused_or_not!(angle_between(self.given, b.given))
    }

    /// v' = q v q*, as v + w·t + u × t with t = 2 u × v (u the vector part), formed from the
    /// quaternion as given (scaled by a power of two, not normalised) as v + 2(w·a + u × a)/|q|²
    /// with a = u × v: the products exact, the sums, |q|² and its reciprocal to twice the
    /// precision, and each component rounded once, at the end. Within half an ulp of the largest
    /// component of the exact answer, but for a term of order ε² (0.50 ε measured on the
    /// accuracy search, half turns included, where the unit-quaternion formula reached 6.1 ε).
    /// v is first brought to the scaled frame, so 1e300 vectors do not overflow and subnormal
    /// ones keep their digits.
    ///
    /// ```
    /// use versor_core::{ErrorCode, Rotation};
    ///
    /// // A quarter turn about x takes y to z.
    /// let r = Rotation::from_axis_angle([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2)?;
    /// let v = r.rotate([0.0, 1.0, 0.0])?;
    /// assert!(v[0] == 0.0 && v[1].abs() < 1e-15 && (v[2] - 1.0).abs() < 1e-15);
    /// let e = r.rotate([f64::NAN, 0.0, 0.0]).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::NonFiniteInput);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn rotate(self, v: Vec3) -> Result<Vec3> {
        check_vec(v, "v")?;
        let Some((p, e)) = split(v) else {
            return Ok(v);
        };
        let r = rotate_scaled_lanes(self.given.to_wxyz(), p).map(|c| ldexp(c, e));
        if r.iter().all(|x| x.is_finite()) {
            Ok(r)
        } else {
            Err(Error::new(ErrorCode::Overflow, "the rotated vector is not representable"))
        }
    }

    /// Spherical linear interpolation self·(self⁻¹·b)^t, for any real t.
    ///
    /// q and −q are the same rotation (S³ double-covers SO(3)), but the great arcs on S³ from
    /// self to b and from self to −b are different paths: if the first spans φ = acos(self·b),
    /// the second spans π − φ, and as rotations they sweep 2φ and 2π − 2φ about opposite
    /// senses of the same axis. With `shortest`, b is negated when self·b < 0, which picks the
    /// arc that sweeps at most π; without it the arc to b as given is followed.
    ///
    /// The textbook form (sin((1−t)θ)·q0 + sin(tθ)·q1)/sin θ divides by sin θ ≈ 0 when the ends
    /// are close. Here the power of the relative rotation r = exp(t·ln r) is used instead: ln r
    /// is [0, atan2(|v|, w)·v/|v|] and exp uses sinc, so nothing is divided by a small number.
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::Rotation;
    ///
    /// let a = Rotation::from_axis_angle([0.0, 0.0, 1.0], 0.0)?;
    /// let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2)?;
    /// let half = a.slerp(b, 0.5, true)?;
    /// let (_, angle) = half.to_axis_angle();
    /// assert!((angle - FRAC_PI_2 / 2.0).abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn slerp(self, b: Rotation, t: f64, shortest: bool) -> Result<Rotation> {
        if !t.is_finite() {
            return Err(non_finite("t"));
        }
        let d = self.q.w * b.q.w + self.q.x * b.q.x + self.q.y * b.q.y + self.q.z * b.q.z;
        let b = if shortest && d < 0.0 {
            Rotation { q: b.q.scale(-1.0), given: b.given.scale(-1.0) }
        } else {
            b
        };
        // The endpoints exactly, rather than to the rounding of self·(self⁻¹·b).
        if t == 0.0 {
            return Ok(self);
        }
        if t == 1.0 {
            return Ok(b);
        }
        let q = fused_or_not!(slerp_of(self.given, b.given, t));
        q.map(Rotation::unit).ok_or_else(|| {
            Error::new(ErrorCode::Overflow, "the angle t·θ is not representable as a finite f64")
                .at("t")
        })
    }

    /// Exactly [cos(θ/2), sin(θ/2)·â], not canonicalised. The axis is normalised in the scaled
    /// frame (1e-200 and 1e200 axes are fine). A zero axis has no direction: an error unless
    /// θ = 0, which is the identity whatever the axis. A subnormal-only axis is treated as zero,
    /// as a subnormal-only quaternion is by [`Rotation::new`]: its digits are not worth trusting.
    ///
    /// ```
    /// use std::f64::consts::{FRAC_1_SQRT_2 as H, FRAC_PI_2};
    /// use versor_core::{ErrorCode, Rotation};
    ///
    /// // The lecture's rotation about x by 90°: [0.7071…, 0.7071…, 0, 0].
    /// let q = Rotation::from_axis_angle([2.0, 0.0, 0.0], FRAC_PI_2)?.quaternion();
    /// assert!((q.w - H).abs() < 1e-15 && (q.x - H).abs() < 1e-15 && q.y == 0.0 && q.z == 0.0);
    /// let e = Rotation::from_axis_angle([0.0; 3], 1.0).unwrap_err();
    /// assert_eq!(e.code, ErrorCode::InvalidAxis);
    /// assert_eq!(Rotation::from_axis_angle([0.0; 3], 0.0)?, Rotation::IDENTITY);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_axis_angle(axis: Vec3, angle: f64) -> Result<Rotation> {
        check_vec(axis, "axis")?;
        if !angle.is_finite() {
            return Err(non_finite("angle"));
        }
        let m = axis.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        if m < f64::MIN_POSITIVE {
            if angle == 0.0 {
                return Ok(Rotation::IDENTITY);
            }
            return Err(Error::new(
                ErrorCode::InvalidAxis,
                "a zero (or subnormal-only) axis has no direction",
            )
            .at("axis"));
        }
        let (u, _, _) = direction(axis).ok_or_else(|| non_finite("axis"))?;
        let (s, c) = (0.5 * angle).sin_cos();
        Ok(Rotation::unit(Quaternion::from_wxyz(c, s * u[0], s * u[1], s * u[2])))
    }

    /// The axis and the angle θ ∈ [0, π]. The canonical sign is taken first (w ≥ 0, so θ ≤ π;
    /// where w = 0, θ = π and the axis has its first non-zero component positive). The
    /// identity has no axis; [1, 0, 0] is returned with angle 0.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let (axis, angle) = Rotation::from_axis_angle([0.0, 0.0, 2.0], 1.0)?.to_axis_angle();
    /// assert_eq!(axis, [0.0, 0.0, 1.0]);
    /// assert!((angle - 1.0).abs() < 1e-15);
    /// assert_eq!(Rotation::IDENTITY.to_axis_angle(), ([1.0, 0.0, 0.0], 0.0));
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_axis_angle(self) -> (Vec3, f64) {
        let q = self.q.canonical();
        match direction(q.vector()) {
            None => ([1.0, 0.0, 0.0], 0.0),
            Some((u, _, _)) => (u, 2.0 * half_angle(q)),
        }
    }

    /// θ = |v|, q = [cos(θ/2), sin(θ/2)·v/θ]. Not canonicalised: θ > π gives w < 0, as scipy.
    /// For θ < 1 the vector part is v·(sin(θ/2)/θ), with the Taylor series of that factor near
    /// 0 (no 0/0). For θ ≥ 1 the rounding of θ would matter (it is multiplied by θ/2 in cos and
    /// sin), so θ is carried to twice the precision; beyond 2^20 the vector part is
    /// (v/θ)·sin(θ/2), so that the factor is never subnormal (and the rounding of θ is no longer a
    /// small correction).
    ///
    /// ```
    /// use std::f64::consts::FRAC_PI_2;
    /// use versor_core::Rotation;
    ///
    /// let r = Rotation::from_rotation_vector([FRAC_PI_2, 0.0, 0.0])?;
    /// let a = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2)?;
    /// assert!(r.angle_to(a) < 1e-15);
    /// assert_eq!(Rotation::from_rotation_vector([0.0; 3])?, Rotation::IDENTITY);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_rotation_vector(v: Vec3) -> Result<Rotation> {
        check_vec(v, "rotation_vector")?;
        let theta = norm_of(v);
        if !theta.is_finite() {
            return Err(Error::new(ErrorCode::Overflow, "the angle |v| is not representable")
                .at("rotation_vector"));
        }
        let h = 0.5 * theta;
        if (1.0..P20).contains(&theta) {
            let (cos, k) = cos_sinc_of_norm(v, 0.5);
            return Ok(Rotation::unit(Quaternion::from_wxyz(cos, k * v[0], k * v[1], k * v[2])));
        }
        let x = if theta < 1e-4 {
            // sin(θ/2)/θ = ½ − θ²/48 + θ⁴/3840 − …; the next term is below 1e-28.
            let t2 = theta * theta;
            v.map(|c| c * (0.5 - t2 / 48.0 + t2 * t2 / 3840.0))
        } else if theta < 1.0 {
            let k = h.sin() / theta;
            v.map(|c| c * k)
        } else {
            let s = h.sin();
            v.map(|c| c / theta * s)
        };
        Ok(Rotation::unit(Quaternion::from_wxyz(h.cos(), x[0], x[1], x[2])))
    }

    /// axis·angle with angle ∈ [0, π] (see [`Rotation::to_axis_angle`]). The direction is taken
    /// in the scaled frame, so tiny angles keep their relative accuracy.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// let v = [0.1, -0.2, 0.3];
    /// let back = Rotation::from_rotation_vector(v)?.to_rotation_vector();
    /// assert!(v.iter().zip(back).all(|(a, b)| (a - b).abs() < 1e-15));
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_rotation_vector(self) -> Vec3 {
        rotation_vector_of(self.q)
    }

    /// Modified Rodrigues parameters to a rotation: q = [1 − |p|², 2p]/(1 + |p|²), canonical.
    /// With s = |p| and û = p/s this is [(1 − s)(1 + s), 2s·û]/(1 + s²) for s ≤ 1 (the factored
    /// 1 − s² keeps w accurate near s = 1) and, dividing through by s², [r² − 1, 2r·û]/(r² + 1)
    /// with r = 1/s for s > 1, which cannot overflow: |p| → ∞ tends to q = −1, the identity.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// // |p| = tan(θ/4) = 1: the half turn about x, exactly.
    /// let r = Rotation::from_mrp([1.0, 0.0, 0.0])?;
    /// assert_eq!(r.quaternion().to_wxyz(), [0.0, 1.0, 0.0, 0.0]);
    /// assert_eq!(Rotation::from_mrp([0.0; 3])?, Rotation::IDENTITY);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn from_mrp(p: Vec3) -> Result<Rotation> {
        check_vec(p, "mrp")?;
        let Some((u, n, e)) = direction(p) else {
            return Ok(Rotation::IDENTITY);
        };
        let s = ldexp(n, e);
        let q = if s <= 1.0 {
            let d = 1.0 + s * s;
            let w = (1.0 - s) * (1.0 + s) / d;
            let k = 2.0 * s / d;
            Quaternion::from_wxyz(w, k * u[0], k * u[1], k * u[2])
        } else {
            let r = ldexp(1.0 / n, -e);
            let d = r * r + 1.0;
            let w = (r * r - 1.0) / d;
            let k = 2.0 * r / d;
            Quaternion::from_wxyz(w, k * u[0], k * u[1], k * u[2])
        };
        Ok(Rotation::unit(q.canonical()))
    }

    /// p = v/(1 + w) after negating q when w < 0, so |p| ≤ 1 (tan(θ/4) with θ ≤ π), as scipy's
    /// `as_mrp`. At w = 0 the sign is kept, again as scipy.
    ///
    /// ```
    /// use versor_core::Rotation;
    ///
    /// // A quarter turn about x: p = tan(π/8)·x = (√2 − 1)·x.
    /// let p = Rotation::from_axis_angle([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2)?.to_mrp();
    /// assert!((p[0] - (2f64.sqrt() - 1.0)).abs() < 1e-15 && p[1] == 0.0 && p[2] == 0.0);
    /// let back = Rotation::from_mrp(p)?.to_mrp();
    /// assert!((back[0] - p[0]).abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    #[must_use]
    pub fn to_mrp(self) -> Vec3 {
        let q = if self.q.w < 0.0 { self.q.scale(-1.0) } else { self.q };
        let d = 1.0 + q.w;
        q.vector().map(|c| c / d)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_2, PI};

    /// Asserts |expected − actual| ≤ tol component-wise, printing both and the difference.
    #[track_caller]
    pub(crate) fn assert_close<const N: usize>(actual: [f64; N], expected: [f64; N], tol: f64) {
        let diff: [f64; N] = std::array::from_fn(|i| actual[i] - expected[i]);
        assert!(
            diff.iter().all(|d| d.abs() <= tol),
            "\n expected {expected:?}\n   actual {actual:?}\n     diff {diff:?} (tol {tol:e})"
        );
    }

    #[track_caller]
    pub(crate) fn assert_q(actual: Quaternion, expected: [f64; 4], tol: f64) {
        assert_close(actual.to_wxyz(), expected, tol);
    }

    /// Compares rotations up to sign, where the sign is not part of the contract.
    #[track_caller]
    pub(crate) fn assert_rot(actual: Rotation, expected: [f64; 4], tol: f64) {
        let a = actual.quaternion().to_wxyz();
        let d: f64 = (0..4).map(|i| a[i] * expected[i]).sum();
        let e = if d < 0.0 { expected.map(|c| -c) } else { expected };
        assert_close(a, e, tol);
    }

    fn rot(w: f64, x: f64, y: f64, z: f64) -> Rotation {
        Rotation::new(Quaternion::from_wxyz(w, x, y, z)).unwrap()
    }

    const EPS: f64 = 4.0 * f64::EPSILON;

    #[test]
    fn lecture_axis_angle_examples() {
        let h = FRAC_1_SQRT_2;
        let r = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2).unwrap();
        assert_q(r.quaternion(), [h, h, 0.0, 0.0], EPS);
        // cos(−60°) = ½, sin(−60°) = −√¾.
        let r = Rotation::from_axis_angle([0.0, 1.0, 0.0], -120f64.to_radians()).unwrap();
        assert_q(r.quaternion(), [0.5, 0.0, -0.75f64.sqrt(), 0.0], EPS);
        // The axis is normalised first; an unnormalised one gives the same quaternion.
        let r2 = Rotation::from_axis_angle([0.0, 7.0, 0.0], -120f64.to_radians()).unwrap();
        assert_eq!(r, r2);
    }

    #[test]
    fn axis_angle_edge_cases() {
        assert_eq!(Rotation::from_axis_angle([0.0; 3], 0.0).unwrap(), Rotation::IDENTITY);
        let e = Rotation::from_axis_angle([0.0; 3], 1.0).unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidAxis);
        let e = Rotation::from_axis_angle([1e-310, 0.0, 0.0], 1.0).unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidAxis);
        let e = Rotation::from_axis_angle([f64::NAN, 0.0, 0.0], 1.0).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        let e = Rotation::from_axis_angle([1.0, 0.0, 0.0], f64::INFINITY).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        for s in [1e-200, 1e-150, 1e150, 1e300] {
            let r = Rotation::from_axis_angle([3.0 * s, 4.0 * s, 0.0], 2.0).unwrap();
            let (sn, c) = 1f64.sin_cos();
            assert_q(r.quaternion(), [c, 0.6 * sn, 0.8 * sn, 0.0], EPS);
        }
        // Half a turn about z, and back.
        let r = Rotation::from_axis_angle([0.0, 0.0, 1.0], PI).unwrap();
        let (axis, angle) = r.to_axis_angle();
        assert_close(axis, [0.0, 0.0, 1.0], 0.0);
        assert_eq!(angle, PI);
        assert_eq!(Rotation::IDENTITY.to_axis_angle(), ([1.0, 0.0, 0.0], 0.0));
    }

    #[test]
    fn to_axis_angle_negates_when_w_negative() {
        // −[cos 0.5, sin 0.5·z] is the same rotation by 1 rad about z.
        let r = rot(-0.5f64.cos(), 0.0, 0.0, -0.5f64.sin());
        let (axis, angle) = r.to_axis_angle();
        assert_close(axis, [0.0, 0.0, 1.0], EPS);
        assert_close([angle], [1.0], EPS);
        assert_close([r.angle()], [1.0], EPS);
    }

    #[test]
    fn tiny_angles_keep_relative_accuracy() {
        for theta in [1e-12, 1e-9, 1e-6, 1e-300] {
            let r = Rotation::from_axis_angle([0.0, 1.0, 0.0], theta).unwrap();
            let (_, a) = r.to_axis_angle();
            assert!((a - theta).abs() <= 2.0 * f64::EPSILON * theta, "{a} vs {theta}");
            assert!((r.angle() - theta).abs() <= 2.0 * f64::EPSILON * theta);
            let v = r.to_rotation_vector();
            assert!((v[1] - theta).abs() <= 2.0 * f64::EPSILON * theta);
            let back = Rotation::from_rotation_vector(v).unwrap();
            assert_q(back.quaternion(), r.quaternion().to_wxyz(), EPS * theta);
        }
    }

    #[test]
    fn rotation_vector_is_not_canonicalised() {
        // θ = 3π/2 about x: w = cos(3π/4) < 0, as scipy's from_rotvec.
        let r = Rotation::from_rotation_vector([1.5 * PI, 0.0, 0.0]).unwrap();
        let h = FRAC_1_SQRT_2;
        assert_q(r.quaternion(), [-h, h, 0.0, 0.0], EPS);
        // Its rotation vector is the same rotation by π/2 about −x.
        assert_close(r.to_rotation_vector(), [-FRAC_PI_2, 0.0, 0.0], 2.0 * EPS);
        assert_eq!(Rotation::from_rotation_vector([0.0; 3]).unwrap(), Rotation::IDENTITY);
        let e = Rotation::from_rotation_vector([f64::MAX; 3]).unwrap_err();
        assert_eq!(e.code, ErrorCode::Overflow);
    }

    #[test]
    fn rotate_lecture_example() {
        // 90° about x takes y to z and z to −y.
        let r = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2).unwrap();
        assert_close(r.rotate([0.0, 1.0, 0.0]).unwrap(), [0.0, 0.0, 1.0], EPS);
        assert_close(r.rotate([0.0, 0.0, 1.0]).unwrap(), [0.0, -1.0, 0.0], EPS);
        assert_close(r.rotate([1e300, 0.0, 0.0]).unwrap(), [1e300, 0.0, 0.0], 0.0);
        let big = r.rotate([0.0, 1e300, 0.0]).unwrap();
        assert_close(big.map(|c| c / 1e300), [0.0, 0.0, 1.0], EPS);
        let e = r.rotate([0.0, f64::NAN, 0.0]).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        // 45° about z takes [MAX, MAX, 0] to [0, √2·MAX, 0], which does not exist.
        let r = Rotation::from_axis_angle([0.0, 0.0, 1.0], PI / 4.0).unwrap();
        let e = r.rotate([f64::MAX, f64::MAX, 0.0]).unwrap_err();
        assert_eq!(e.code, ErrorCode::Overflow);
    }

    #[test]
    fn compose_relative_inverse() {
        let a = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2).unwrap();
        let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2).unwrap();
        // b first (x → y), then a (y → z): x → z.
        let ab = a.compose(b);
        assert_close(ab.rotate([1.0, 0.0, 0.0]).unwrap(), [0.0, 0.0, 1.0], EPS);
        assert_rot(a.compose(a.relative(ab)), ab.quaternion().to_wxyz(), EPS);
        assert_rot(a.compose(a.inverse()), [1.0, 0.0, 0.0, 0.0], EPS);
        assert_close([a.angle_to(b)], [2.0 * PI / 3.0], 2.0 * EPS);
        assert_eq!(a.angle_to(a), 0.0);
        // The sign does not matter to the angle.
        let na = Rotation::new(a.quaternion().scale(-1.0)).unwrap();
        assert_close([na.angle_to(a)], [0.0], EPS);
        assert_eq!(na.canonical(), a);
    }

    #[test]
    fn slerp_examples() {
        let a = Rotation::IDENTITY;
        let b = Rotation::from_axis_angle([0.0, 0.0, 1.0], FRAC_PI_2).unwrap();
        let m = a.slerp(b, 0.5, true).unwrap();
        assert_rot(m, [(PI / 8.0).cos(), 0.0, 0.0, (PI / 8.0).sin()], EPS);
        assert_eq!(a.slerp(b, 0.0, true).unwrap(), a);
        assert_eq!(a.slerp(b, 1.0, true).unwrap(), b);
        // Extrapolation: t = 2 is 180°.
        let e = a.slerp(b, 2.0, true).unwrap();
        assert_rot(e, [0.0, 0.0, 0.0, 1.0], EPS);
        // −b: the shortest path still goes through +45°, the long one through −135°.
        let nb = Rotation::new(b.quaternion().scale(-1.0)).unwrap();
        let s = a.slerp(nb, 0.5, true).unwrap();
        assert_rot(s, m.quaternion().to_wxyz(), EPS);
        let l = a.slerp(nb, 0.5, false).unwrap();
        assert_close([l.angle()], [3.0 * PI / 4.0], 2.0 * EPS);
        let err = a.slerp(b, f64::NAN, true).unwrap_err();
        assert_eq!(err.code, ErrorCode::NonFiniteInput);
        // Nearly equal ends.
        let c = Rotation::from_axis_angle([0.0, 0.0, 1.0], 1e-15).unwrap();
        let h = a.slerp(c, 0.5, true).unwrap();
        assert_close([h.quaternion().z], [0.25e-15], 1e-31);
    }

    #[test]
    fn mrp_examples() {
        // 90° about x: p = tan(θ/4)·x̂ = tan(π/8)·x̂.
        let r = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2).unwrap();
        assert_close(r.to_mrp(), [(PI / 8.0).tan(), 0.0, 0.0], EPS);
        assert_rot(Rotation::from_mrp(r.to_mrp()).unwrap(), r.quaternion().to_wxyz(), EPS);
        // |p| = 1 is half a turn; |p| → ∞ is the identity, canonical.
        assert_rot(Rotation::from_mrp([0.0, 1.0, 0.0]).unwrap(), [0.0, 0.0, 1.0, 0.0], EPS);
        assert_q(
            Rotation::from_mrp([f64::MAX; 3]).unwrap().quaternion(),
            [1.0, 0.0, 0.0, 0.0],
            EPS,
        );
        let q = Rotation::from_mrp([0.0, 0.0, -1e200]).unwrap().quaternion();
        assert_q(q, [1.0, 0.0, 0.0, 2e-200], EPS);
        assert_eq!(Rotation::from_mrp([0.0; 3]).unwrap(), Rotation::IDENTITY);
        // w < 0 is negated first, so |p| ≤ 1.
        let n = rot(-0.5f64.cos(), 0.0, -0.5f64.sin(), 0.0);
        assert_close(n.to_mrp(), [0.0, 0.25f64.tan(), 0.0], EPS);
    }

    /// Pairs b = a·Exp(δ) with |δ| from 1 down to 1e-15 and non-unit given quaternions: the
    /// inputs where the exact products matter.
    fn close_pairs() -> Vec<(Quaternion, Quaternion)> {
        let (a, d) = (Rotation::random(3, 64), Rotation::random(4, 64));
        let mut out = vec![];
        for (k, (a, d)) in a.into_iter().zip(d).enumerate() {
            let size = 10f64.powi(-((k % 16) as i32));
            let delta = d.to_rotation_vector().map(|c| c * size);
            let b = a.compose(Rotation::from_rotation_vector(delta).unwrap());
            out.push((
                a.quaternion().scale(0.3 + k as f64),
                b.quaternion().scale(7.0 / (1.0 + k as f64)),
            ));
        }
        out
    }

    #[test]
    fn fused_and_dekker_products_give_the_same_bits() {
        // Both find the exact error of a product, so every answer built on them is the same.
        for (a, b) in close_pairs() {
            let (ga, gb) = (Rotation::new(a).unwrap().given, Rotation::new(b).unwrap().given);
            let bits = |x: f64| x.to_bits();
            assert_eq!(bits(angle_between::<true>(ga, gb)), bits(angle_between::<false>(ga, gb)));
            for frame in [Frame::Body, Frame::World] {
                let (r, s) =
                    (relative_of::<true>(ga, gb, frame), relative_of::<false>(ga, gb, frame));
                assert_eq!(r.q.to_wxyz().map(bits), s.q.to_wxyz().map(bits));
                assert_eq!(r.given.to_wxyz().map(bits), s.given.to_wxyz().map(bits));
                let (u, v) = (
                    rotation_vector_between::<true>(ga, gb, frame, 0.01),
                    rotation_vector_between::<false>(ga, gb, frame, 0.01),
                );
                assert_eq!(u.map(bits), v.map(bits));
            }
            // The public methods are one of the two.
            let (ra, rb) = (Rotation::new(a).unwrap(), Rotation::new(b).unwrap());
            assert_eq!(bits(ra.angle_to(rb)), bits(angle_between::<false>(ga, gb)));
        }
    }

    #[test]
    fn the_given_quaternion_follows_sign_changes() {
        let q = Quaternion::from_wxyz(-0.1, 0.7, -0.3, 0.2);
        let (a, n) = (Rotation::new(q).unwrap(), Rotation::new(q.scale(-2.0)).unwrap());
        // canonical and inverse negate or conjugate the given quaternion with the unit one,
        // so the differences formed from it stay those of the unit quaternions.
        for r in [a.canonical(), n.canonical(), n, a.inverse().inverse()] {
            assert_eq!(r.angle_to(a), 0.0);
            assert_eq!(r.relative(a).quaternion().vector().map(f64::abs), [0.0; 3]);
        }
        assert_eq!(a.inverse().relative(a.inverse().canonical()).angle(), 0.0);
        // relative is normalised: of norm 1 to rounding, whatever the norms given.
        for (a, b) in close_pairs() {
            let r = Rotation::new(a).unwrap().relative(Rotation::new(b).unwrap()).quaternion();
            assert!((r.norm().unwrap() - 1.0).abs() <= 2.0 * f64::EPSILON);
        }
    }

    #[test]
    fn large_rotation_vectors_stay_unit() {
        // The twice-precise angle is a first-order correction only while its low part is small
        // in absolute terms; for these the low part alone is ~1e124 (a proptest found it).
        for v in [[1e140, 0.0, 3e139], [1e6, -2e6, 5e5], [3e5, 0.0, 0.0], [1.5, 2.0, 20.0]] {
            let q = Rotation::from_rotation_vector(v).unwrap().quaternion();
            assert!((q.norm().unwrap() - 1.0).abs() <= 2.0 * f64::EPSILON, "{v:?}: {q:?}");
            let e = Quaternion::from_wxyz(0.0, v[0], v[1], v[2]).exp().unwrap();
            assert!((e.norm().unwrap() - 1.0).abs() <= 2.0 * f64::EPSILON, "{v:?}: {e:?}");
        }
    }

    // Exact answers from mpmath at 50 digits, from these very f64 inputs, as hi + lo: the old
    // formula's worst input on the search (6.1 ε, 1e-7 from a half turn), an ordinary one, and
    // one 1e-9 from a half turn with a component that is scaled with the vector. Each
    // component is rounded once: half an ulp of the largest, and a term of order ε².
    #[test]
    fn rotate_is_within_half_an_ulp_of_the_exact_vector() {
        use crate::matrix::tests::{Exact, normwise_eps};
        #[rustfmt::skip]
        let cases: [([f64; 4], Vec3, [Exact; 3]); 3] = [
            ([-1.0745903485279601e-07, 19.761184832047416, -1.421505627089436, 8.32902531185908],
             [23.613911368073065, -109.75205025451021, -303.2176616722676],
             [(-186.43210695802225, 1.05621699991661e-14), (121.46424896112659, 2.896000571441649e-15),
              (234.5923814079807, 5.215983493409802e-15)]),
            ([0.3, -0.5, 0.7, 0.1], [0.001, 2.0, -3.0],
             [(-2.9525714285714284, -1.3340235945381152e-16), (-0.8102857142857145, 2.3940600069276646e-17),
              (1.9041428571428571, -1.9043015463835196e-17)]),
            ([1e-09, 0.6, -0.8, 0.0], [5.0, 1e-300, 3.0],
             [(-1.4000000048000005, 1.1045490194715014e-16), (-4.8000000036, 2.49374630487203e-16),
              (-2.999999992, -2.118337575635898e-16)]),
        ];
        for (q, v, exact) in cases {
            let r = Rotation::new(Quaternion::from_wxyz(q[0], q[1], q[2], q[3])).unwrap();
            let got = r.rotate(v).unwrap();
            let e = normwise_eps(&got, &exact);
            assert!(e <= 0.5 + 1e-9, "{q:?} {v:?}: {e} ε from the exact vector, got {got:?}");
        }
    }
}
