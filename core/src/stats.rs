//! Statistics of rotations: the weighted mean of unit quaternions (Markley et al. 2007) and
//! Wahba's problem, the rotation that best aligns two sets of vectors (as scipy's
//! `Rotation.align_vectors`).

use crate::error::{Error, ErrorCode, Result};
use crate::exact::{div2, sqrt2, sum_sq2, sum4, two_prod, two_sum, unit2_parts};
use crate::linalg::{det3, mul_abt, svd3, sym_eig4};
use crate::matrix::quaternion_from_matrix;
use crate::quaternion::Quaternion;
use crate::rotation::{Mat3, Rotation, Vec3};
use crate::scale::scale_for;

/// Two eigenvalues (or singular-value sums) closer than this, relative to the largest, are
/// treated as equal: the answer is then not determined by the data.
const DEGENERACY: f64 = 1e-12;

/// The result of [`Rotation::mean`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mean {
    /// The mean rotation, canonical.
    pub rotation: Rotation,
    /// false when the largest eigenvalue is repeated (to a relative 1e-12): then every unit
    /// quaternion in its eigenspace is an equally good mean and the one returned is arbitrary
    /// (e.g. the mean of two rotations 180° apart). The service warns `mean_not_unique`.
    pub unique: bool,
}

/// The result of [`Rotation::align_vectors`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// The R minimising Σ wᵢ‖aᵢ − R bᵢ‖², canonical.
    pub rotation: Rotation,
    /// √(Σ wᵢ‖aᵢ − R bᵢ‖²), from the residuals of the returned R.
    pub rssd: f64,
    /// false when the data do not determine R (the cross-covariance has rank < 2, or the
    /// reflection correction leaves two equal singular values); the service warns
    /// `rotation_not_unique`. A single pair is unique unless its vectors are anti-parallel.
    pub unique: bool,
    /// scipy's sensitivity matrix (`return_sensitivity=True`), when it was asked for.
    pub sensitivity: Option<Mat3>,
}

/// The options of [`Rotation::align_vectors_with`], beyond the vectors and weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct AlignOptions {
    /// The index of the primary pair: aligned exactly (scipy's infinite weight), the others
    /// fitted by a rotation about it. Its own weight is ignored.
    pub primary: Option<usize>,
    /// Also compute scipy's sensitivity matrix (two or more pairs, no primary).
    pub sensitivity: bool,
}

impl Rotation {
    /// The weighted mean of rotations, by F. L. Markley, Y. Cheng, J. L. Crassidis and
    /// Y. Oshman, "Averaging Quaternions", Journal of Guidance, Control, and Dynamics 30(4),
    /// 2007, pp. 1193–1197: the unit eigenvector of the largest eigenvalue of M = Σ wᵢ q̂ᵢ q̂ᵢᵀ,
    /// which maximises Σ wᵢ (q̂ᵢ · q)², the weighted sum of squared cosines of the half angles
    /// between q and the members.
    ///
    /// Because each member enters as the outer product q̂ᵢ q̂ᵢᵀ, q and −q (the same rotation)
    /// contribute identically: the mean is invariant to the sign of every member, and the
    /// eigenvector's own sign is then fixed by the canonical form. Members are normalised first
    /// ([`Rotation::new`]); weights default to 1, must be finite, ≥ 0 and not all zero, and are
    /// scaled by their maximum (which does not change the eigenvectors) so that M cannot
    /// overflow.
    ///
    /// ```
    /// use versor_core::{Quaternion, Rotation};
    ///
    /// // q and −q are one rotation: the mean does not care which sign each member has.
    /// let q = Quaternion::from_wxyz(0.5, 0.5, 0.5, 0.5);
    /// let minus_q = Quaternion::from_wxyz(-0.5, -0.5, -0.5, -0.5);
    /// let m = Rotation::mean(&[q, minus_q], None)?;
    /// assert!(m.rotation.angle_to(Rotation::new(q)?) < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn mean(quaternions: &[Quaternion], weights: Option<&[f64]>) -> Result<Mean> {
        if quaternions.is_empty() {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                "the mean of an empty list of quaternions is not defined",
            )
            .at("quaternions"));
        }
        let w = checked_weights(weights, quaternions.len(), "quaternions", false)?;
        let mut given = Vec::with_capacity(quaternions.len());
        for (i, q) in quaternions.iter().enumerate() {
            let field = format!("quaternions[{i}]");
            given
                .push(Rotation::scaled(*q).map_err(|e| {
                    Error::new(e.code, format!("{field}: {}", e.message)).at(field)
                })?);
        }
        let m2 = mean_matrix(&given, &w);
        let (vals, vecs) = sym_eig4(&m2.map(|row| row.map(|c| c.0)))?;
        let top = rounded(&refine_top(&m2, vals, vecs));
        let rotation = Rotation::from_unit_unchecked(top.canonical());
        let unique = vals[3] - vals[2] > DEGENERACY * vals[3];
        Ok(Mean { rotation, unique })
    }

    /// The rotation R minimising Σ wᵢ‖aᵢ − R bᵢ‖² (Wahba's problem), as scipy's
    /// `Rotation.align_vectors(a, b, weights)` (scipy ≥ 1.11), with the root sum of squared
    /// distances rssd = √(Σ wᵢ‖aᵢ − R bᵢ‖²).
    ///
    /// Two or more pairs: the Kabsch solution. With B = Σ wᵢ aᵢ bᵢᵀ = U Σ Vᵀ (SVD),
    /// R = U diag(1, 1, d) Vᵀ with d = det(U) det(V) = ±1, the correction that keeps R a
    /// rotation rather than a reflection. `unique` is false when σ₂ + d·σ₃ ≤ 1e-12 σ₁ (scipy's
    /// criterion for "not uniquely or poorly defined", with a tolerance that sees rounding):
    /// rank < 2, e.g. all vectors collinear.
    ///
    /// One pair: the shortest-arc rotation taking b̂ to â (the vectors' lengths are ignored,
    /// as in scipy). If b̂ = −â that arc is not unique: versor returns the 180° rotation about
    /// the unit axis e_k × â, where k is the index of the smallest |âₖ| (the first on ties),
    /// the axis scipy chooses, and reports `unique = false`. A zero vector in a single pair
    /// is `invalid_axis`.
    ///
    /// rssd is computed from the residuals aᵢ − R bᵢ of the returned R (not from the
    /// cancellation-prone Σ wᵢ(|aᵢ|² + |bᵢ|²) − 2 Σ σ), on inputs scaled by a power of two.
    pub fn align_vectors(a: &[Vec3], b: &[Vec3], weights: Option<&[f64]>) -> Result<Alignment> {
        Self::align_vectors_with(a, b, weights, AlignOptions::default())
    }

    /// [`Rotation::align_vectors`] with scipy's two extensions (scipy ≥ 1.11):
    ///
    /// - `primary: Some(k)`, scipy's infinite weight on pair k: R takes b̂ₖ exactly onto âₖ,
    ///   and among those rotations minimises Σᵢ≠ₖ wᵢ‖aᵢ − R bᵢ‖². Every such R is
    ///   R(âₖ, φ)·R₀, R₀ the shortest arc from b̂ₖ to âₖ, and the best φ is closed-form:
    ///   φ = atan2(Σ wᵢ âₖ·(cᵢ × aᵢ), Σ wᵢ (cᵢ·aᵢ − (cᵢ·âₖ)(aᵢ·âₖ))) with cᵢ = R₀ bᵢ. rssd
    ///   leaves the primary pair out (it is exact), as scipy. The other weights may all be 0;
    ///   then φ is not determined (0 is taken) and `unique` is false, as it is when every other
    ///   pair is parallel to âₖ. A zero primary vector is `invalid_axis`; k out of range is
    ///   `shape_mismatch`.
    /// - `sensitivity: true`, scipy's `return_sensitivity`: with B = Σ wᵢ aᵢ bᵢᵀ, its singular
    ///   values s₁ ≥ s₂ ≥ s₃ after the reflection correction (s₃ → d·s₃),
    ///   ζ = (s₁+s₂)(s₂+s₃)(s₃+s₁) and κ = s₁s₂ + s₂s₃ + s₃s₁, the matrix
    ///   mean(w)/ζ · (κ I + B Bᵀ). scipy refuses it with a primary pair or a single pair;
    ///   versor too (`malformed_request`, `shape_mismatch`). Where the rotation is not unique
    ///   ζ is 0 within rounding and the matrix unbounded: `overflow`.
    pub fn align_vectors_with(
        a: &[Vec3],
        b: &[Vec3],
        weights: Option<&[f64]>,
        opts: AlignOptions,
    ) -> Result<Alignment> {
        if a.len() != b.len() {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                format!("a has {} vectors and b has {}: they must pair up", a.len(), b.len()),
            )
            .at("b"));
        }
        if a.is_empty() {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                "at least one pair of vectors is needed",
            )
            .at("a"));
        }
        if let Some(k) = opts.primary {
            if k >= a.len() {
                return Err(Error::new(
                    ErrorCode::ShapeMismatch,
                    format!("primary is {k}, but there are {} pairs", a.len()),
                )
                .at("primary"));
            }
            if opts.sensitivity {
                return Err(Error::new(
                    ErrorCode::MalformedRequest,
                    "return_sensitivity cannot be combined with a primary pair (as scipy)",
                )
                .at("return_sensitivity"));
            }
        } else if opts.sensitivity && a.len() == 1 {
            return Err(Error::new(
                ErrorCode::ShapeMismatch,
                "the sensitivity matrix needs at least two pairs (as scipy)",
            )
            .at("return_sensitivity"));
        }
        let mut w = checked_weights(weights, a.len(), "a", opts.primary.is_some())?;
        // The primary's own weight is checked but ignored: scaled by the others' largest, so
        // a huge primary weight cannot push the others below the f64 range.
        let others: Option<Vec<f64>> = match (opts.primary, weights) {
            (Some(k), Some(ws)) => {
                let mut v = ws.to_vec();
                v[k] = 0.0;
                w = checked_weights(Some(&v), a.len(), "a", true)?;
                Some(v)
            }
            _ => None,
        };
        let weights = others.as_deref().or(weights);
        for (name, vs) in [("a", a), ("b", b)] {
            if let Some(i) = vs.iter().position(|v| !v.iter().all(|x| x.is_finite())) {
                return Err(Error::new(ErrorCode::NonFiniteInput, "vectors must be finite")
                    .at(format!("{name}[{i}]")));
            }
        }
        let mut sensitivity = None;
        let mut exact = None;
        let (rotation, unique) = if let Some(k) = opts.primary {
            let fit = about_primary(a, b, &w, k)?;
            // The primary pair is exact: it does not count in rssd (scipy zeroes its weight).
            w[k] = 0.0;
            fit
        } else if a.len() == 1 {
            shortest_arc(&a[0], &b[0])?
        } else {
            let k = kabsch(a, b, &w)?;
            if opts.sensitivity {
                sensitivity = Some(k.sensitivity(&w)?);
            }
            exact = k.exact;
            (k.rotation, k.unique)
        };
        let rssd = if opts.primary.is_none() && a.len() == 1 {
            single_rssd(&a[0], &b[0], weights)?
        } else {
            let q = exact.unwrap_or_else(|| rotation.quaternion().to_wxyz().map(|c| (c, 0.0)));
            rssd(a, b, &w, weights, &q)?
        };
        Ok(Alignment { rotation, rssd, unique, sensitivity })
    }
}

/// Weights checked and scaled by their maximum (so every one is in [0, 1] and the largest is
/// 1); ones when absent.
fn checked_weights(
    weights: Option<&[f64]>,
    n: usize,
    list: &str,
    allow_all_zero: bool,
) -> Result<Vec<f64>> {
    let Some(w) = weights else {
        return Ok(vec![1.0; n]);
    };
    if w.len() != n {
        return Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!("{} weights for {n} items of {list}: one weight per item is needed", w.len()),
        )
        .at("weights"));
    }
    for (i, &wi) in w.iter().enumerate() {
        let field = format!("weights[{i}]");
        if !wi.is_finite() {
            return Err(
                Error::new(ErrorCode::NonFiniteInput, format!("{field} is not finite")).at(field)
            );
        }
        if wi < 0.0 {
            return Err(Error::new(
                ErrorCode::InvalidWeights,
                format!("{field} = {wi} is negative"),
            )
            .at(field));
        }
    }
    let max = w.iter().fold(0.0_f64, |m, &x| m.max(x));
    if max == 0.0 {
        if allow_all_zero {
            return Ok(vec![0.0; n]);
        }
        return Err(Error::new(ErrorCode::InvalidWeights, "the weights are all zero").at("weights"));
    }
    Ok(w.iter().map(|x| x / max).collect())
}

/// M = Σ wᵢ gᵢgᵢᵀ/|gᵢ|² of the given (scaled) members, each entry to twice the precision:
/// normalising each member first would round it by ~ε, an error of the input to the
/// eigenproblem that no solver can take back.
fn mean_matrix(given: &[Quaternion], w: &[f64]) -> [[(f64, f64); 4]; 4] {
    #[cfg(target_arch = "x86_64")]
    if let Some(t) = crate::batch::fma() {
        return crate::batch::fused::mean_matrix(t, given, w);
    }
    mean_matrix_of::<false>(given, w)
}

#[inline(always)]
pub(crate) fn mean_matrix_of<const F: bool>(
    given: &[Quaternion],
    w: &[f64],
) -> [[(f64, f64); 4]; 4] {
    let mut m = [[(0.0, 0.0); 4]; 4];
    for (g, &wi) in given.iter().zip(w) {
        let g = g.to_wxyz();
        let inv = div2::<F>((1.0, 0.0), sum_sq2::<F, 4>(g.map(|c| (c, 0.0))));
        let (sh, sl) = two_prod::<F>(inv.0, wi);
        let sl = sl + inv.1 * wi;
        for r in 0..4 {
            for c in r..4 {
                add_product::<F>(&mut m[r][c], g[r], g[c], (sh, sl));
            }
        }
    }
    std::array::from_fn(|r| std::array::from_fn(|c| m[r.min(c)][r.max(c)]))
}

/// cell += x·y·s in twice the precision, for a weight s = hi + lo: the products exact, the
/// sum by TwoSum, the low parts to first order.
#[inline(always)]
fn add_product<const F: bool>(cell: &mut (f64, f64), x: f64, y: f64, (sh, sl): (f64, f64)) {
    let (p, pl) = two_prod::<F>(x, y);
    let (e, el) = two_prod::<F>(p, sh);
    let (h, l) = two_sum(cell.0, e);
    *cell = (h, cell.1 + l + el + p * sl + pl * sh);
}

/// The top eigenvector of M (to twice the precision) from the f64 eigendecomposition of its
/// high parts, by one step of refinement: with the residual r = M v − λ v formed to twice the
/// precision, v + Σⱼ uⱼ·(uⱼᵀr)/(λ − λⱼ) over the other eigenvectors, then normalised and
/// rounded once. The solver's own error (a few ε) is squared by the step; the gap λ − λⱼ is
/// skipped where it is below 2^-20·λ (a mean that is not unique has no exact answer to
/// approach).
fn refine_top(m: &[[(f64, f64); 4]; 4], vals: [f64; 4], vecs: [[f64; 4]; 4]) -> [(f64, f64); 4] {
    let v: [f64; 4] = std::array::from_fn(|i| vecs[i][3]);
    let lambda = vals[3];
    let r: [f64; 4] = std::array::from_fn(|i| {
        let (mut h, mut l) = two_prod::<false>(-lambda, v[i]);
        for (j, &vj) in v.iter().enumerate() {
            let (p, pl) = two_prod::<false>(m[i][j].0, vj);
            let (s, e) = two_sum(h, p);
            h = s;
            l += e + pl + m[i][j].1 * vj;
        }
        h + l
    });
    let mut d = [0.0; 4];
    for k in 0..3 {
        let gap = lambda - vals[k];
        if gap <= lambda * 2f64.powi(-20) {
            continue;
        }
        let c = (0..4).map(|i| vecs[i][k] * r[i]).sum::<f64>() / gap;
        for (di, row) in d.iter_mut().zip(vecs) {
            *di += c * row[k];
        }
    }
    unit2_parts::<false>(std::array::from_fn(|i| two_sum(v[i], d[i])))
}

/// A quaternion's components as unevaluated sums hi + lo.
type Parts = [(f64, f64); 4];

/// A unit quaternion given as four unevaluated sums, each component rounded once.
fn rounded(q: &[(f64, f64); 4]) -> Quaternion {
    let [w, x, y, z] = q.map(|(h, l)| h + l);
    Quaternion::from_wxyz(w, x, y, z)
}

fn canonical_rotation(q: Quaternion) -> Result<Rotation> {
    Ok(Rotation::from_unit_unchecked(Rotation::new(q)?.quaternion().canonical()))
}

/// v scaled exactly by a power of two and then normalised; None for the zero vector.
fn unit(v: &Vec3) -> Option<Vec3> {
    let max = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if max == 0.0 {
        return None;
    }
    let s = scale_for(max);
    let p = v.map(|x| x * s);
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    Some(p.map(|x| x / n))
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The shortest-arc rotation taking b̂ to â: angle atan2(|b̂ × â|, â·b̂) (accurate at every
/// angle), about (b̂ × â)/|b̂ × â|.
fn shortest_arc(a: &Vec3, b: &Vec3) -> Result<(Rotation, bool)> {
    let zero = |name: &str| {
        Error::new(ErrorCode::InvalidAxis, "a single pair with a zero vector has no rotation")
            .at(format!("{name}[0]"))
    };
    let ua = unit(a).ok_or_else(|| zero("a"))?;
    let ub = unit(b).ok_or_else(|| zero("b"))?;
    let c = cross(&ub, &ua);
    let cn = dot(&c, &c).sqrt();
    let d = dot(&ua, &ub);
    if cn == 0.0 {
        if d > 0.0 {
            return Ok((Rotation::IDENTITY, true));
        }
        // Anti-parallel: 180° about e_k × â, k the index of the smallest |âₖ| (as scipy).
        let mut k = 0;
        for i in 1..3 {
            if ua[i].abs() < ua[k].abs() {
                k = i;
            }
        }
        let mut e = [0.0; 3];
        e[k] = 1.0;
        let axis = unit(&cross(&e, &ua)).ok_or_else(|| zero("a"))?;
        let q = Quaternion::from_wxyz(0.0, axis[0], axis[1], axis[2]);
        return Ok((canonical_rotation(q)?, false));
    }
    let (s, co) = (0.5 * cn.atan2(d)).sin_cos();
    let q = Quaternion::from_wxyz(co, s * c[0] / cn, s * c[1] / cn, s * c[2] / cn);
    Ok((canonical_rotation(q)?, true))
}

/// Kabsch's answer, with what scipy's sensitivity matrix is made of.
struct Kabsch {
    rotation: Rotation,
    /// The rotation's unit quaternion before its rounding, where the fit is unique.
    exact: Option<Parts>,
    unique: bool,
    /// B = Σ wᵢ aᵢ bᵢᵀ scaled: B_scaled = B · c, with `scale` = sa·sb·sm and c = scale / max w.
    b: Mat3,
    /// B_scaled's singular values after the reflection correction (s₃ → d·s₃).
    s: Vec3,
    scale: f64,
}

impl Kabsch {
    /// scipy's mean(w)/ζ · (κ I + B Bᵀ) (see [`Rotation::align_vectors_with`]), from the
    /// scaled B: ζ scales as c³ and κ, B Bᵀ as c², mean(w) is taken over the scaled weights
    /// (÷ max w), so the scaled matrix is the true one divided by sa·sb·sm, a power of two.
    fn sensitivity(&self, w: &[f64]) -> Result<Mat3> {
        let unbounded = || {
            Error::new(
                ErrorCode::Overflow,
                "the sensitivity matrix is unbounded: the pairs do not determine the rotation",
            )
            .at("return_sensitivity")
        };
        if !self.unique {
            return Err(unbounded());
        }
        let [s1, s2, s3] = self.s;
        let zeta = (s1 + s2) * (s2 + s3) * (s3 + s1);
        let kappa = s1 * s2 + s2 * s3 + s3 * s1;
        let mean_w = w.iter().sum::<f64>() / w.len() as f64;
        let bbt = mul_abt(&self.b, &self.b);
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, cell) in row.iter_mut().enumerate() {
                let k = if i == j { kappa } else { 0.0 };
                *cell = mean_w * ((k + bbt[i][j]) / zeta) * self.scale;
            }
        }
        if zeta > 0.0 && out.iter().flatten().all(|x| x.is_finite()) {
            Ok(out)
        } else {
            Err(unbounded())
        }
    }
}

/// Kabsch: R = U diag(1, 1, d) Vᵀ from the SVD of B = Σ wᵢ aᵢ bᵢᵀ. a and b are scaled
/// separately by powers of two (which scales B and leaves U, V alone), so B cannot overflow.
fn kabsch(a: &[Vec3], b: &[Vec3], w: &[f64]) -> Result<Kabsch> {
    let max_abs = |vs: &[Vec3]| vs.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    let (sa, sb) = (scale_for(max_abs(a)), scale_for(max_abs(b)));
    let mut bm: Mat3 = [[0.0; 3]; 3];
    for ((ai, bi), wi) in a.iter().zip(b).zip(w) {
        for (row, x) in bm.iter_mut().zip(ai) {
            let wx = wi * (x * sa);
            for (cell, y) in row.iter_mut().zip(bi) {
                *cell += wx * (y * sb);
            }
        }
    }
    let max_b = bm.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    let sm = scale_for(max_b);
    let bm: Mat3 = bm.map(|row| row.map(|x| x * sm));
    let not_found = |e: Error| {
        Error::new(ErrorCode::NotARotation, format!("no rotation found: {}", e.message)).at("a")
    };
    let (mut u, s, v) = svd3(&bm).map_err(not_found)?;
    let d = if det3(&u) * det3(&v) < 0.0 { -1.0 } else { 1.0 };
    for row in &mut u {
        row[2] *= d;
    }
    let r = mul_abt(&u, &v);
    let unique = s[1] + d * s[2] > DEGENERACY * s[0];
    let mut rotation = quaternion_from_matrix(&r).map_err(not_found)?;
    let mut exact = None;
    if unique {
        (rotation, exact) = refined(rotation, a, b, w, [sa, sb, sm])?;
    }
    Ok(Kabsch { rotation, exact, unique, b: bm, s: [s[0], s[1], d * s[2]], scale: sa * sb * sm })
}

/// Kabsch's rotation made exact: the SVD in f64 leaves a few ε, though a well-conditioned
/// fit determines R to the last bit. R(q) maximises Σ wᵢ aᵢᵀR(q)bᵢ = qᵀKq (Davenport's K,
/// 4×4, whose entries are sums of entries of B = Σ wᵢ aᵢbᵢᵀ, read off the contract's matrix of
/// q); with B and K to twice the precision, [`refine_top`] takes K's top eigenvector to the last
/// bit. The sign is the SVD's.
fn refined(
    r: Rotation,
    a: &[Vec3],
    b: &[Vec3],
    w: &[f64],
    scales: Vec3,
) -> Result<(Rotation, Option<Parts>)> {
    let [sa, sb, sm] = scales;
    let mut bm = [[(0.0, 0.0); 3]; 3];
    for ((ai, bi), &wi) in a.iter().zip(b).zip(w) {
        for (row, x) in bm.iter_mut().zip(ai) {
            for (cell, y) in row.iter_mut().zip(bi) {
                add_product::<false>(cell, x * sa, y * sb, (wi, 0.0));
            }
        }
    }
    // a, b and B scaled by the powers of two the SVD's B was (exact), so that nothing
    // overflows and K's high parts are in the range of the f64 eigensolver.
    let bm = bm.map(|row| row.map(|(h, l)| (h * sm, l * sm)));
    let sum = |terms: &[(f64, (f64, f64))]| {
        let (mut h, mut l) = (0.0, 0.0);
        for &(sign, (th, tl)) in terms {
            let (s, e) = two_sum(h, sign * th);
            h = s;
            l += e + sign * tl;
        }
        two_sum(h, l)
    };
    let m = |i: usize, j: usize| bm[i][j];
    let (p, n) = (1.0, -1.0);
    let k_ww = sum(&[(p, m(0, 0)), (p, m(1, 1)), (p, m(2, 2))]);
    let k_xx = sum(&[(p, m(0, 0)), (n, m(1, 1)), (n, m(2, 2))]);
    let k_yy = sum(&[(n, m(0, 0)), (p, m(1, 1)), (n, m(2, 2))]);
    let k_zz = sum(&[(n, m(0, 0)), (n, m(1, 1)), (p, m(2, 2))]);
    let k_wx = sum(&[(p, m(2, 1)), (n, m(1, 2))]);
    let k_wy = sum(&[(p, m(0, 2)), (n, m(2, 0))]);
    let k_wz = sum(&[(p, m(1, 0)), (n, m(0, 1))]);
    let k_xy = sum(&[(p, m(0, 1)), (p, m(1, 0))]);
    let k_xz = sum(&[(p, m(0, 2)), (p, m(2, 0))]);
    let k_yz = sum(&[(p, m(1, 2)), (p, m(2, 1))]);
    let k = [
        [k_ww, k_wx, k_wy, k_wz],
        [k_wx, k_xx, k_xy, k_xz],
        [k_wy, k_xy, k_yy, k_yz],
        [k_wz, k_xz, k_yz, k_zz],
    ];
    let (vals, vecs) = sym_eig4(&k.map(|row| row.map(|c| c.0)))?;
    let mut parts = refine_top(&k, vals, vecs);
    let q = rounded(&parts);
    let svd = r.quaternion();
    let agree = q.w * svd.w + q.x * svd.x + q.y * svd.y + q.z * svd.z;
    // A unique fit has one top eigenvector: K's and the SVD's are the same rotation.
    if agree.abs() < 0.5 {
        return Ok((r, None));
    }
    // The contract's canonical sign, which the SVD's answer has, decided on the rounded
    // components (a w that rounds to ±0 leaves it to x, y, z).
    let q = rounded(&parts);
    let c = q.canonical();
    if c != q {
        parts = parts.map(|(h, l)| (-h, -l));
    }
    Ok((Rotation::from_unit_unchecked(c), Some(parts)))
}

/// The primary-pair fit (see [`Rotation::align_vectors_with`]): R₀ the shortest arc taking
/// b̂ₖ to âₖ, then the closed-form angle φ about âₖ that best fits the other pairs. a and b are
/// scaled by powers of two first (φ does not depend on their scale), so the sums cannot
/// overflow.
fn about_primary(a: &[Vec3], b: &[Vec3], w: &[f64], k: usize) -> Result<(Rotation, bool)> {
    let zero = |name: &str| {
        Error::new(ErrorCode::InvalidAxis, "the primary pair has a zero vector: no direction")
            .at(format!("{name}[{k}]"))
    };
    let n = unit(&a[k]).ok_or_else(|| zero("a"))?;
    unit(&b[k]).ok_or_else(|| zero("b"))?;
    let (r0, arc_unique) = shortest_arc(&a[k], &b[k])?;
    if a.len() == 1 {
        return Ok((r0, arc_unique));
    }
    let max_abs = |vs: &[Vec3]| vs.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    let (sa, sb) = (scale_for(max_abs(a)), scale_for(max_abs(b)));
    let (mut sin_sum, mut cos_sum, mut size) = (0.0, 0.0, 0.0);
    for (i, ((ai, bi), wi)) in a.iter().zip(b).zip(w).enumerate() {
        if i == k || *wi == 0.0 {
            continue;
        }
        let ai = ai.map(|x| x * sa);
        let c = r0.rotate(bi.map(|x| x * sb))?;
        sin_sum += wi * dot(&cross(&c, &ai), &n);
        cos_sum += wi * (dot(&c, &ai) - dot(&c, &n) * dot(&ai, &n));
        size += wi * dot(&c, &c).sqrt() * dot(&ai, &ai).sqrt();
    }
    // Nothing to fit about the primary axis (no weight, or every pair along it, to rounding):
    // any φ is as good, and 0 keeps the shortest arc.
    let unique = sin_sum.hypot(cos_sum) > DEGENERACY * size;
    let phi = if unique { sin_sum.atan2(cos_sum) } else { 0.0 };
    let r = Rotation::from_axis_angle(n, phi)?.compose(r0);
    Ok((canonical_rotation(r.quaternion())?, unique))
}

/// √(Σ wᵢ‖aᵢ − R bᵢ‖²) from the residuals, with a and b scaled by one power of two and the
/// weights by their maximum, both undone at the end; `overflow` if the figure itself is not a
/// finite f64.
///
/// A good fit's residuals are differences of nearly equal vectors (a condition number of
/// |a|/rssd, 10⁴ for a fit to 1e-4), so each is formed to twice the precision, and so is the
/// sum of their squares. The rotation is that of the returned quaternion q exactly,
/// R(q/|q|) to twice the precision, not its rounded matrix: rssd is stationary at the optimum
/// under a small rotation (q's own rounding costs ~ε² of rssd), but not under the rounding of
/// nine matrix entries, which is no rotation (it cost ~ε·|b|/rssd, 10⁴ ε at a fit to 1e-4).
fn rssd(
    a: &[Vec3],
    b: &[Vec3],
    w: &[f64],
    raw: Option<&[f64]>,
    q: &[(f64, f64); 4],
) -> Result<f64> {
    let max = a.iter().chain(b).flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
    let s = scale_for(max);
    let r = rotation_matrix2(q);
    let (mut hi, mut lo) = (0.0, 0.0);
    for ((ai, bi), wi) in a.iter().zip(b).zip(w) {
        let bs = bi.map(|x| x * s);
        let e: [(f64, f64); 3] = std::array::from_fn(|k| {
            let p = |j: usize| {
                let ((h, l), rl) = (two_prod::<false>(r[k][j].0, bs[j]), r[k][j].1);
                (-h, -l - rl * bs[j])
            };
            sum4([(ai[k] * s, 0.0), p(0), p(1), p(2)])
        });
        let (eh, el) = sum_sq2::<false, 3>(e);
        let (ph, pl) = two_prod::<false>(eh, *wi);
        let (h, l) = two_sum(hi, ph);
        hi = h;
        lo += l + pl + el * wi;
    }
    let (h, l) = if hi > 0.0 { sqrt2::<false>(two_sum(hi, lo)) } else { (0.0, 0.0) };
    let wmax = raw.map_or(1.0, |ws| ws.iter().fold(0.0_f64, |m, &x| m.max(x)));
    let out = (h + l) * wmax.sqrt() / s;
    if out.is_finite() {
        Ok(out)
    } else {
        Err(Error::new(ErrorCode::Overflow, "the rssd is too large for an f64").at("a"))
    }
}

/// The rssd of one pair, √w·| |a| − |b| |: the shortest arc takes b̂ onto â exactly, so the
/// residual is the difference of the lengths, here to twice the precision (as the residual of
/// a rounded rotation it would be ~ε·|a| however equal the lengths).
fn single_rssd(a: &Vec3, b: &Vec3, raw: Option<&[f64]>) -> Result<f64> {
    let max = a.iter().chain(b).fold(0.0_f64, |m, x| m.max(x.abs()));
    let s = scale_for(max);
    let len = |v: &Vec3| sqrt2::<false>(sum_sq2::<false, 3>(v.map(|x| (x * s, 0.0))));
    let (na, nb) = (len(a), len(b));
    let (h, l) = two_sum(na.0, -nb.0);
    let d = (h + (l + na.1 - nb.1)).abs();
    let wmax = raw.map_or(1.0, |ws| ws[0]);
    let out = d * wmax.sqrt() / s;
    if out.is_finite() {
        Ok(out)
    } else {
        Err(Error::new(ErrorCode::Overflow, "the rssd is too large for an f64").at("a"))
    }
}

/// R(q/|q|) for a unit (or nearly unit) q given as unevaluated sums, each entry to twice the
/// precision: the quadratic forms of q from exact products, divided by |q|² in twice the
/// precision.
fn rotation_matrix2(q: &[(f64, f64); 4]) -> [[(f64, f64); 3]; 3] {
    let [w, x, y, z] = *q;
    let p = |a: (f64, f64), b: (f64, f64)| {
        let (h, l) = two_prod::<false>(a.0, b.0);
        (h, l + a.0 * b.1 + a.1 * b.0)
    };
    let n = |(h, l): (f64, f64)| (-h, -l);
    let n2 = sum4([p(w, w), p(x, x), p(y, y), p(z, z)]);
    let twice = |(h, l): (f64, f64)| (2.0 * h, 2.0 * l);
    let entry = |terms: [(f64, f64); 4], doubled: bool| {
        let e = sum4(terms);
        div2::<false>(if doubled { twice(e) } else { e }, n2)
    };
    let zero = (0.0, 0.0);
    [
        [
            entry([p(w, w), p(x, x), n(p(y, y)), n(p(z, z))], false),
            entry([p(x, y), n(p(w, z)), zero, zero], true),
            entry([p(x, z), p(w, y), zero, zero], true),
        ],
        [
            entry([p(x, y), p(w, z), zero, zero], true),
            entry([p(w, w), n(p(x, x)), p(y, y), n(p(z, z))], false),
            entry([p(y, z), n(p(w, x)), zero, zero], true),
        ],
        [
            entry([p(x, z), n(p(w, y)), zero, zero], true),
            entry([p(y, z), p(w, x), zero, zero], true),
            entry([p(w, w), n(p(x, x)), n(p(y, y)), p(z, z)], false),
        ],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::mul_vec;

    fn q(w: f64, x: f64, y: f64, z: f64) -> Quaternion {
        Quaternion::from_wxyz(w, x, y, z)
    }

    fn close(a: Quaternion, b: Quaternion, tol: f64) -> bool {
        (a.w - b.w).abs().max((a.x - b.x).abs()).max((a.y - b.y).abs()).max((a.z - b.z).abs())
            <= tol
    }

    #[test]
    fn mean_of_opposite_signs_is_the_rotation() {
        let p = Rotation::new(q(0.3, -0.5, 0.1, 0.8)).unwrap().quaternion();
        let m = Rotation::mean(&[p, p.scale(-1.0)], None).unwrap();
        assert!(m.unique);
        assert!(close(m.rotation.quaternion(), p.canonical(), 1e-15), "{m:?}");
        let m = Rotation::mean(&[p.scale(-3.0)], Some(&[2.5])).unwrap();
        assert!(close(m.rotation.quaternion(), p.canonical(), 1e-15), "{m:?}");
    }

    #[test]
    fn mean_of_half_turn_apart_is_not_unique() {
        // identity and 180° about z: M = diag(1, 0, 0, 1).
        let m = Rotation::mean(&[Quaternion::IDENTITY, q(0.0, 0.0, 0.0, 1.0)], None).unwrap();
        assert!(!m.unique);
        let r = m.rotation.quaternion();
        assert!((r.w * r.w + r.z * r.z - 1.0).abs() < 1e-15, "{r:?}");
    }

    #[test]
    fn mean_of_two_small_rotations() {
        // ±θ about x: the mean is the identity.
        let t: f64 = 0.4;
        let a = q((t / 2.0).cos(), (t / 2.0).sin(), 0.0, 0.0);
        let b = q((t / 2.0).cos(), -(t / 2.0).sin(), 0.0, 0.0);
        let m = Rotation::mean(&[a, b], Some(&[1e300, 1e300])).unwrap();
        assert!(close(m.rotation.quaternion(), Quaternion::IDENTITY, 1e-15), "{m:?}");
    }

    #[test]
    fn mean_errors() {
        let id = Quaternion::IDENTITY;
        let code = |r: Result<Mean>| {
            let e = r.unwrap_err();
            (e.code, e.field)
        };
        assert_eq!(code(Rotation::mean(&[], None)).0, ErrorCode::ShapeMismatch);
        assert_eq!(code(Rotation::mean(&[id], Some(&[1.0, 2.0]))).0, ErrorCode::ShapeMismatch);
        assert_eq!(
            code(Rotation::mean(&[id, id], Some(&[1.0, -2.0]))),
            (ErrorCode::InvalidWeights, Some("weights[1]".into()))
        );
        assert_eq!(
            code(Rotation::mean(&[id, id], Some(&[0.0, 0.0]))),
            (ErrorCode::InvalidWeights, Some("weights".into()))
        );
        assert_eq!(code(Rotation::mean(&[id], Some(&[f64::NAN]))).0, ErrorCode::NonFiniteInput);
        let e = Rotation::mean(&[id, Quaternion::ZERO], None).unwrap_err();
        assert_eq!(
            (e.code, e.field.as_deref()),
            (ErrorCode::InvalidQuaternion, Some("quaternions[1]"))
        );
        assert!(e.message.contains("quaternions[1]"));
    }

    #[test]
    fn align_recovers_a_rotation() {
        let r = Rotation::new(q(0.7, 0.2, -0.4, 0.5)).unwrap();
        let m = r.to_matrix();
        let b = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.3, -0.2, 5.0], [1.0, 1.0, 1.0]];
        let a: Vec<Vec3> = b.iter().map(|v| mul_vec(&m, v)).collect();
        let al = Rotation::align_vectors(&a, &b, None).unwrap();
        assert!(al.unique);
        assert!(close(al.rotation.quaternion(), r.quaternion().canonical(), 1e-15), "{al:?}");
        assert!(al.rssd < 1e-14, "{al:?}");
    }

    #[test]
    fn align_takes_the_reflection_out_of_a_mirror_image() {
        // b = the axes, a = 3 e_x, 2 e_y, −e_z: B = diag(3, 2, −1) has det < 0, so the best
        // orthogonal fit (a reflection) is not allowed and Kabsch's d = det(U)·det(V) = −1
        // flips the smallest singular value: R = I exactly, rssd = √(2² + 1² + 2²) = 3, and
        // scipy's sensitivity (s = 3, 2, −1: ζ = 5·1·2, κ = 6 − 2 − 3) is diag(1, ½, ⅕).
        // (scipy 1.17.1, Rotation.align_vectors(diag(3, 2, −1), eye(3),
        // return_sensitivity=True), gives the same three answers.)
        let b = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mirror = [[3.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, -1.0]];
        let opts = AlignOptions { primary: None, sensitivity: true };
        let al = Rotation::align_vectors_with(&mirror, &b, None, opts).unwrap();
        assert!(al.unique, "{al:?}");
        assert_eq!(al.rotation, Rotation::IDENTITY, "{al:?}");
        assert!((al.rssd - 3.0).abs() < 1e-15, "{al:?}");
        let s = al.sensitivity.unwrap();
        for (i, row) in s.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                let want = if i == j { [1.0, 0.5, 0.2][i] } else { 0.0 };
                assert!((x - want).abs() < 1e-15, "{s:?}");
            }
        }
        // Twice the pairs, b a quarter as long: B = diag(1.5, 1, −0.5) after scalings of a,
        // b and B by 1/2, 4 and 1/2 (which the matrix must undo), s = 1.5, 1, −0.5,
        // ζ = 2.5·0.5·1, κ = 1.5 − 0.5 − 0.75: (κ I + B Bᵀ)/ζ = diag(2, 1, 0.4); rssd =
        // √(2·(2.75² + 1.75² + 1.25²)) (scipy 1.17.1: the same diag(2, 1, 0.4), rssd
        // 4.937104414532874; scripts/mutants/references.py).
        let twice: Vec<Vec3> = mirror.iter().chain(&mirror).copied().collect();
        let quarter: Vec<Vec3> = b.iter().chain(&b).map(|v| v.map(|x| 0.25 * x)).collect();
        let al = Rotation::align_vectors_with(&twice, &quarter, None, opts).unwrap();
        assert_eq!(al.rotation, Rotation::IDENTITY, "{al:?}");
        assert!((al.rssd - 24.375f64.sqrt()).abs() < 1e-15, "{al:?}");
        let s = al.sensitivity.unwrap();
        for (i, row) in s.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                let want = if i == j { [2.0, 1.0, 0.4][i] } else { 0.0 };
                assert!((x - want).abs() < 1e-15, "{s:?}");
            }
        }
        // The same mirror image seen through a rotation R₀ (aᵢ = R₀ M bᵢ): the answer is R₀.
        let r0 = Rotation::new(q(0.7, 0.2, -0.4, 0.5)).unwrap();
        let a: Vec<Vec3> = mirror.iter().map(|v| r0.rotate(*v).unwrap()).collect();
        let al = Rotation::align_vectors(&a, &b, None).unwrap();
        assert!(al.unique, "{al:?}");
        assert!(close(al.rotation.quaternion(), r0.quaternion().canonical(), 1e-15), "{al:?}");
        assert!((al.rssd - 3.0).abs() < 1e-14, "{al:?}");
        // diag(3, 1, −1): after the correction s = 3, 1, −1 and s₂ + d·s₃ = 0: every turn about
        // x fits equally well (trace(Rᵀ B) = 3 + cos φ − cos φ), so R is not unique, and each
        // of them leaves rssd = √(4 + (2 − 2 cos φ) + (2 + 2 cos φ)) = 2√2 (scipy: the same
        // 2.8284271247461903 with its "not uniquely or poorly defined" warning).
        let flat = [[3.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]];
        let al = Rotation::align_vectors(&flat, &b, None).unwrap();
        assert!(!al.unique, "{al:?}");
        let r = al.rotation.quaternion();
        assert!(r.y.abs() < 1e-15 && r.z.abs() < 1e-15, "not a turn about x: {al:?}");
        assert!((al.rssd - 8f64.sqrt()).abs() < 1e-15, "{al:?}");
    }

    #[test]
    fn align_rssd_is_the_residual() {
        // b = e_x, e_y; a = 2 e_x, 2 e_y: R = I, residual 1 + 1.
        let al = Rotation::align_vectors(
            &[[2.0, 0.0, 0.0], [0.0, 2.0, 0.0]],
            &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            Some(&[1.0, 3.0]),
        )
        .unwrap();
        assert!(close(al.rotation.quaternion(), Quaternion::IDENTITY, 1e-16));
        assert!((al.rssd - 2.0).abs() < 1e-15, "{al:?}");
        assert!(al.unique);
    }

    #[test]
    fn align_collinear_is_not_unique() {
        let al = Rotation::align_vectors(
            &[[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]],
            &[[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            None,
        )
        .unwrap();
        assert!(!al.unique);
        // still takes b to a
        let m = al.rotation.to_matrix();
        let v = mul_vec(&m, &[1.0, 0.0, 0.0]);
        assert!((v[2] - 1.0).abs() < 1e-15, "{v:?}");
        assert!(al.rssd < 1e-15);
    }

    #[test]
    fn align_without_correlation_is_not_unique() {
        // a = e_x, −e_x against b = e_y, e_y: B = Σ aᵢbᵢᵀ = 0, so every R fits equally well
        // and leaves rssd = √(|e_x − R e_y|² + |−e_x − R e_y|²) = √(2 + 2) = 2. (scipy 1.17.1
        // gives rssd 2.0 but no warning: its test s₂ + s₃ < 1e-16·s₁ is false when s₁ = 0.)
        let al = Rotation::align_vectors(
            &[[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]],
            &[[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
            None,
        )
        .unwrap();
        assert!(!al.unique, "{al:?}");
        assert!((al.rssd - 2.0).abs() < 1e-15, "{al:?}");
    }

    #[test]
    fn align_uniqueness_switches_at_its_tolerance() {
        // B = diag(1.75, t, 0): σ₂ + d·σ₃ = t against the tolerance 1e-12·σ₁ = 1.75e-12,
        // on either side of it (the vectors are already in [1, 2), so no scaling moves it).
        let a = |t: f64| [[1.75, 0.0, 0.0], [0.0, t, 0.0]];
        let b = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let below = Rotation::align_vectors(&a(1e-12), &b, None).unwrap();
        assert!(!below.unique, "{below:?}");
        let above = Rotation::align_vectors(&a(3e-12), &b, None).unwrap();
        assert!(above.unique, "{above:?}");
        assert_eq!(above.rotation, Rotation::IDENTITY, "{above:?}");
    }

    #[test]
    fn single_pair() {
        let al = Rotation::align_vectors(&[[0.0, 3.0, 0.0]], &[[1.0, 0.0, 0.0]], None).unwrap();
        let h = 0.5_f64.sqrt();
        assert!(close(al.rotation.quaternion(), q(h, 0.0, 0.0, h), 2e-16), "{al:?}");
        assert!(al.unique);
        assert!((al.rssd - 2.0).abs() < 1e-15, "{al:?}");
        // anti-parallel: axis e_k × â with k = argmin |âₖ|: â = (1, 0, 0), k = 1: e_y × e_x = −e_z.
        let al = Rotation::align_vectors(&[[1.0, 0.0, 0.0]], &[[-1.0, 0.0, 0.0]], None).unwrap();
        assert!(!al.unique);
        assert!(close(al.rotation.quaternion(), q(0.0, 0.0, 0.0, 1.0), 0.0), "{al:?}");
        let al = Rotation::align_vectors(&[[1.0, 2.0, 3.0]], &[[1.0, 2.0, 3.0]], None).unwrap();
        assert_eq!(al.rotation, Rotation::IDENTITY);
        let e = Rotation::align_vectors(&[[0.0; 3]], &[[1.0, 0.0, 0.0]], None).unwrap_err();
        assert_eq!(e.code, ErrorCode::InvalidAxis);
    }

    #[test]
    fn align_primary_is_exact_and_fits_the_rest_about_it() {
        let r = Rotation::from_axis_angle([0.3, -0.2, 0.9], 1.1).unwrap();
        let b = [[1.0, 0.2, -0.5], [0.0, 1.0, 0.3], [-0.7, 0.1, 0.4], [0.2, -0.3, 1.0]];
        let mut a: Vec<Vec3> = b.iter().map(|v| r.rotate(*v).unwrap()).collect();
        a[2][0] += 0.05; // noise off the primary pair
        let opts = AlignOptions { primary: Some(1), sensitivity: false };
        let al = Rotation::align_vectors_with(&a, &b, None, opts).unwrap();
        let rb = al.rotation.rotate(b[1]).unwrap();
        let (na, nb) = (dot(&a[1], &a[1]).sqrt(), dot(&b[1], &b[1]).sqrt());
        for (x, y) in rb.iter().zip(&a[1]) {
            assert!((x / nb - y / na).abs() < 1e-15, "{rb:?}");
        }
        // No other roll about the primary axis does better.
        let n = unit(&a[1]).unwrap();
        let cost = |rot: Rotation| -> f64 {
            (0..4)
                .filter(|&i| i != 1)
                .map(|i| {
                    let e = rot.rotate(b[i]).unwrap();
                    (0..3).map(|k| (a[i][k] - e[k]).powi(2)).sum::<f64>()
                })
                .sum()
        };
        let best = cost(al.rotation);
        for d in [-1e-4, 1e-4] {
            let other = Rotation::from_axis_angle(n, d).unwrap().compose(al.rotation);
            assert!(cost(other) > best);
        }
        assert!((al.rssd - best.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn align_sensitivity_of_a_triad_is_half_the_identity() {
        let r = Rotation::from_axis_angle([0.3, -0.2, 0.9], 1.1).unwrap();
        let b = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let a: Vec<Vec3> = b.iter().map(|v| r.rotate(*v).unwrap()).collect();
        let opts = AlignOptions { primary: None, sensitivity: true };
        // Weights scale out of scipy's formula: 4.0 each gives the same matrix.
        let al = Rotation::align_vectors_with(&a, &b, Some(&[4.0; 3]), opts).unwrap();
        let s = al.sensitivity.unwrap();
        for (i, row) in s.iter().enumerate() {
            for (j, x) in row.iter().enumerate() {
                let want = if i == j { 0.5 } else { 0.0 };
                assert!((x - want).abs() < 1e-14, "{s:?}");
            }
        }
    }

    #[test]
    fn align_extension_errors() {
        let v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let w = [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0]];
        let run = |a: &[Vec3], b: &[Vec3], p: Option<usize>, s: bool| {
            let opts = AlignOptions { primary: p, sensitivity: s };
            Rotation::align_vectors_with(a, b, None, opts).unwrap_err().code
        };
        assert_eq!(run(&v, &w, Some(2), false), ErrorCode::ShapeMismatch);
        assert_eq!(run(&v, &w, Some(0), true), ErrorCode::MalformedRequest);
        assert_eq!(run(&v[..1], &w[..1], None, true), ErrorCode::ShapeMismatch);
        assert_eq!(run(&[[0.0; 3], v[1]], &w, Some(0), false), ErrorCode::InvalidAxis);
        let collinear = [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(run(&collinear, &w, None, true), ErrorCode::Overflow);
    }

    #[test]
    fn align_errors() {
        let v = [1.0, 0.0, 0.0];
        let code = |r: Result<Alignment>| r.unwrap_err().code;
        assert_eq!(code(Rotation::align_vectors(&[v], &[v, v], None)), ErrorCode::ShapeMismatch);
        assert_eq!(code(Rotation::align_vectors(&[], &[], None)), ErrorCode::ShapeMismatch);
        assert_eq!(code(Rotation::align_vectors(&[v], &[v], Some(&[]))), ErrorCode::ShapeMismatch);
        assert_eq!(
            code(Rotation::align_vectors(&[v], &[v], Some(&[-1.0]))),
            ErrorCode::InvalidWeights
        );
        assert_eq!(
            code(Rotation::align_vectors(&[v], &[v], Some(&[0.0]))),
            ErrorCode::InvalidWeights
        );
        assert_eq!(
            code(Rotation::align_vectors(&[[f64::NAN, 0.0, 0.0]], &[v], None)),
            ErrorCode::NonFiniteInput
        );
        assert_eq!(
            code(Rotation::align_vectors(
                &[v, v],
                &[v, [1e308, -1e308, 0.0]],
                Some(&[1e308, 1e308])
            )),
            ErrorCode::Overflow
        );
    }
}
