//! Rotation splines: scipy's `RotationSpline`, a C² cubic through key rotations.
//!
//! The definition (N. Mayorov, "Smooth attitude interpolation", the reference of scipy's
//! `RotationSpline`). On segment k, from key time tₖ to tₖ₊₁ (Δtₖ = tₖ₊₁ − tₖ), the rotation is
//! R(t) = Rₖ · exp(θ(t)), with θ a cubic rotation vector in τ = t − tₖ: θ(0) = 0,
//! θ(Δtₖ) = rₖ = log(Rₖ⁻¹ Rₖ₊₁) (the shorter arc, |rₖ| ≤ π), θ̇(0) = ωₖ and
//! θ̇(Δtₖ) = A(rₖ) ωₖ₊₁, where ωₖ is the angular rate at key k (body frame) and A(θ) the
//! matrix that turns an angular rate into the derivative of the rotation vector (the inverse
//! of the right Jacobian Jᵣ(θ)). The end rates are fixed as scipy's: ω₀ = r₀/Δt₀ and
//! ωₙ₋₁ = rₙ₋₂/Δtₙ₋₂. The inner rates make the angular acceleration continuous at every inner
//! key, a block-tridiagonal system in the ωₖ whose right side holds a term quadratic in them;
//! it is solved as scipy does, by fixed-point iteration on that term, but to convergence at
//! f64 precision rather than scipy's 10 iterations at 1e-9.
//!
//! Angular rate and acceleration are in the body frame, ω = Jᵣ(θ) θ̇ and
//! α = Jᵣ(θ) θ̈ + (the quadratic term), as scipy's `spline(t, 1)` and `spline(t, 2)`; the world
//! frame is R(t) ω and R(t) α.
//!
//! The coefficients that are 0/0 at θ = 0 are even power series; below |θ| = 1 versor sums
//! them (scipy switches at 1e-4 to a two-term series, and its closed forms lose up to half of
//! the digits just above the switch: (3 sin θ − θ cos θ − 2θ)/θ⁵ at 1e-4 cancels 17 digits).

use crate::error::{Error, ErrorCode, Result};
use crate::motion::{Frame, check_keys, locate};
use crate::rotation::{Mat3, Rotation, Vec3};
use crate::scale::scale_for;

/// (1 − (θ/2)·cot(θ/2))/θ² = Σ (−1)ⁿ⁺¹ B₂ₙ θ²ⁿ⁻²/(2n)!, n ≥ 1
const A_K: [f64; 13] = [
    0.08333333333333333,
    0.001388888888888889,
    3.306878306878307e-05,
    8.267195767195768e-07,
    2.08767569878681e-08,
    5.284190138687493e-10,
    1.3382536530684679e-11,
    3.3896802963225827e-13,
    8.586062056277845e-15,
    2.174868698558062e-16,
    5.5090028283602295e-18,
    1.3954464685812522e-19,
    3.534707039629467e-21,
];
/// (1 − cos θ)/θ² = Σ (−1)ⁿ θ²ⁿ/(2n+2)!
const JR_K1: [f64; 11] = [
    0.5,
    -0.041666666666666664,
    0.001388888888888889,
    -2.48015873015873e-05,
    2.755731922398589e-07,
    -2.08767569878681e-09,
    1.1470745597729725e-11,
    -4.779477332387385e-14,
    1.5619206968586225e-16,
    -4.110317623312165e-19,
    8.896791392450574e-22,
];
/// (θ − sin θ)/θ³ = Σ (−1)ⁿ θ²ⁿ/(2n+3)!
const JR_K2: [f64; 11] = [
    0.16666666666666666,
    -0.008333333333333333,
    0.0001984126984126984,
    -2.7557319223985893e-06,
    2.505210838544172e-08,
    -1.6059043836821613e-10,
    7.647163731819816e-13,
    -2.8114572543455206e-15,
    8.22063524662433e-18,
    -1.9572941063391263e-20,
    3.868170170630684e-23,
];
/// (2(1 − cos θ) − θ sin θ)/θ⁴ = Σ (−1)ᵐ⁺¹ (2 − 2m) θ²ᵐ⁻⁴/(2m)!, m ≥ 2
const NL_K1: [f64; 11] = [
    0.08333333333333333,
    -0.005555555555555556,
    0.00014880952380952382,
    -2.204585537918871e-06,
    2.08767569878681e-08,
    -1.376489471727567e-10,
    6.691268265342339e-13,
    -2.499073114973796e-15,
    7.398571721961897e-18,
    -1.7793582784901146e-20,
    3.54582265641146e-23,
];
/// (3 sin θ − θ cos θ − 2θ)/θ⁵ = Σ (−1)ᵐ (2 − 2m) θ²ᵐ⁻⁴/(2m+1)!, m ≥ 2
const NL_K2: [f64; 11] = [
    -0.016666666666666666,
    0.0007936507936507937,
    -1.6534391534391536e-05,
    2.0041686708353376e-07,
    -1.6059043836821615e-09,
    9.17659647818378e-12,
    -3.936040156083729e-14,
    1.3153016394598927e-16,
    -3.523129391410427e-19,
    7.736340341261368e-22,
    -1.4183290625645841e-24,
];

/// Below this |θ| the coefficients are summed as series (12 or 13 terms reach 1e-19 there).
const SERIES_BELOW: f64 = 1.0;
/// The most fixed-point iterations for the inner angular rates. Each contracts the error by the
/// size of the quadratic term's derivative; on keys a few tenths of a radian apart that is
/// ~0.1 and 15 iterations reach f64 precision.
pub const MAX_ITERATIONS: usize = 200;
/// The inner rates are accepted when the last iteration moved them by less than this,
/// relative to the largest mean rate |rₖ|/Δtₖ (scipy: 1e-9, after at most 10 iterations).
const CONVERGED: f64 = 1e-9;

fn series(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

fn norm(v: &Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// x + s·y
fn axpy(x: Vec3, s: f64, y: &Vec3) -> Vec3 {
    [x[0] + s * y[0], x[1] + s * y[1], x[2] + s * y[2]]
}

fn scaled(s: f64, v: &Vec3) -> Vec3 {
    v.map(|c| s * c)
}

/// Jᵣ(θ) v = v − k₁ θ×v + k₂ θ×(θ×v): a rotation vector's derivative to the body rate.
fn jr(theta: &Vec3, v: &Vec3) -> Vec3 {
    let t = norm(theta);
    let (k1, k2) = if t < SERIES_BELOW {
        (series(&JR_K1, t * t), series(&JR_K2, t * t))
    } else {
        ((1.0 - t.cos()) / (t * t), (t - t.sin()) / (t * t * t))
    };
    let c = cross(theta, v);
    axpy(axpy(*v, -k1, &c), k2, &cross(theta, &c))
}

/// A(θ) v = Jᵣ(θ)⁻¹ v = v + ½ θ×v + k θ×(θ×v): a body rate to the rotation vector's derivative.
fn jr_inv(theta: &Vec3, v: &Vec3) -> Vec3 {
    let t = norm(theta);
    let k = if t < SERIES_BELOW {
        series(&A_K, t * t)
    } else {
        (1.0 - 0.5 * t / (0.5 * t).tan()) / (t * t)
    };
    let c = cross(theta, v);
    axpy(axpy(*v, 0.5, &c), k, &cross(theta, &c))
}

/// The part of the body acceleration quadratic in θ̇: α = Jᵣ(θ) θ̈ + this.
fn quadratic(theta: &Vec3, rate: &Vec3) -> Vec3 {
    let t = norm(theta);
    let (k1, k2, k3) = if t < SERIES_BELOW {
        let x = t * t;
        (series(&NL_K1, x), series(&NL_K2, x), series(&JR_K2, x))
    } else {
        let (s, c) = t.sin_cos();
        let t2 = t * t;
        (
            (2.0 * (1.0 - c) - t * s) / (t2 * t2),
            (3.0 * s - t * c - 2.0 * t) / (t2 * t2 * t),
            (t - s) / (t2 * t),
        )
    };
    let cp = cross(theta, rate);
    let ccp = cross(theta, &cp);
    let dccp = cross(rate, &cp);
    let dp = dot(theta, rate);
    axpy(axpy(scaled(dp * k1, &cp), dp * k2, &ccp), k3, &dccp)
}

/// The matrix of a linear map of vectors, column by column.
fn matrix_of(f: impl Fn(&Vec3) -> Vec3) -> Mat3 {
    let cols = [f(&[1.0, 0.0, 0.0]), f(&[0.0, 1.0, 0.0]), f(&[0.0, 0.0, 1.0])];
    std::array::from_fn(|i| std::array::from_fn(|j| cols[j][i]))
}

fn mat_vec(m: &Mat3, v: &Vec3) -> Vec3 {
    std::array::from_fn(|i| dot(&m[i], v))
}

fn mat_mul(a: &Mat3, b: &Mat3) -> Mat3 {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// The inverse of a 3×3 by cofactors; the diagonal blocks of the spline's system are strictly
/// diagonally dominant (4(1/Δtₖ₋₁ + 1/Δtₖ) against at most 2/Δtₖ₋₁ + π/Δtₖ off the diagonal),
/// so they are far from singular.
///
/// The matrix is scaled by a power of two first (and the inverse by the same after), so the
/// determinant, a product of three entries, neither overflows nor underflows for entries far
/// from 1. The scaling is exact, so where nothing over- or underflowed it changes no bit.
fn inverse3(m: &Mat3) -> Mat3 {
    let c = scale_for(m.iter().flatten().fold(0.0_f64, |a, x| a.max(x.abs())));
    let m = &m.map(|row| row.map(|x| x * c));
    let cof = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
    };
    let det = m[0][0] * cof(0, 0) + m[0][1] * cof(0, 1) + m[0][2] * cof(0, 2);
    std::array::from_fn(|i| std::array::from_fn(|j| cof(j, i) / det * c))
}

/// One segment's cubic in u = τ/Δt ∈ [0, 1]: θ(u) = ((a₃u + a₂)u + a₁)u. Written in u, not τ,
/// so that no power of Δt is formed (Δt³ under- or overflows for steps of 1e-103 or 1e103).
#[derive(Debug, Clone, Copy)]
struct Segment {
    a1: Vec3,
    a2: Vec3,
    a3: Vec3,
    dt: f64,
}

/// A rotation spline through keys, as scipy's `RotationSpline(times, rotations)`.
#[derive(Debug, Clone)]
pub struct Spline {
    times: Vec<f64>,
    keys: Vec<Rotation>,
    segments: Vec<Segment>,
    /// The angular rate at each key, body frame (ω₀ and ωₙ₋₁ fixed, the rest solved).
    rates: Vec<Vec3>,
}

/// What [`Spline::at`] returns at one time: the rotation, and the angular rate and
/// acceleration (in the frame asked for) when `order` asked for them (else zero).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplinePoint {
    /// R(t), the spline's rotation at the time.
    pub rotation: Rotation,
    /// ω (rad per unit of time) for `order` ≥ 1, in the frame asked for; zero for `order` 0.
    pub angular_rate: Vec3,
    /// α (rad per unit of time²) for `order` 2, in the frame asked for; zero otherwise.
    pub angular_acceleration: Vec3,
}

fn overflow(what: &str) -> Error {
    Error::new(ErrorCode::Overflow, format!("the spline's {what} is beyond the f64 range"))
}

fn finite3(v: &Vec3) -> bool {
    v.iter().all(|c| c.is_finite())
}

impl Spline {
    /// The spline through `keys` at `times` (finite, strictly increasing, at least two, as many
    /// as keys: `shape_mismatch` / `invalid_times` / `non_finite_input` as `interpolate`).
    /// Key times so far apart that a step overflows, or so close that the system's
    /// coefficients do, are `overflow`; rates that do not converge in [`MAX_ITERATIONS`]
    /// (keys of near-half-turn steps with very uneven times) are `invalid_times`.
    ///
    /// ```
    /// use versor_core::Rotation;
    /// use versor_core::motion::Frame;
    /// use versor_core::spline::Spline;
    ///
    /// // Keys of a steady turn about z: the spline is that turn, at 0.5 rad/s.
    /// let z = |a: f64| Rotation::from_axis_angle([0.0, 0.0, 1.0], a);
    /// let s = Spline::new(&[0.0, 2.0, 4.0, 6.0], &[z(0.0)?, z(1.0)?, z(2.0)?, z(3.0)?])?;
    /// let p = s.at(3.0, 2, Frame::Body, false, 0)?;
    /// assert!((p.rotation.to_axis_angle().1 - 1.5).abs() < 1e-15);
    /// assert!((p.angular_rate[2] - 0.5).abs() < 1e-15 && p.angular_acceleration[2].abs() < 1e-15);
    /// # Ok::<(), versor_core::Error>(())
    /// ```
    pub fn new(times: &[f64], keys: &[Rotation]) -> Result<Spline> {
        check_keys(times, keys.len())?;
        let n = keys.len();
        let dt: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        if dt.iter().any(|h| !h.is_finite()) {
            return Err(overflow("time step").at("times"));
        }
        let r: Vec<Vec3> =
            keys.windows(2).map(|w| w[0].rotation_vector_to(w[1], Frame::Body, 1.0)).collect();
        // r/Δt, not r·(1/Δt): a zero step over a subnormal Δt is a zero rate, not 0·∞.
        let mean_rate = |k: usize| r[k].map(|c| c / dt[k]);
        let mut rates: Vec<Vec3> = Vec::with_capacity(n);
        rates.push(mean_rate(0));
        for k in 1..n - 1 {
            rates.push(mean_rate(k - 1));
        }
        rates.push(mean_rate(n - 2));
        if rates.iter().any(|w| !finite3(w)) {
            return Err(overflow("angular rate").at("times"));
        }
        if n > 2 {
            // The system in a unit of time whose longest step is in [1, 2): its coefficients
            // (1/Δt, 6/Δt², a 3×3 determinant of 1/Δt³) then overflow or underflow only for
            // steps very unequal in length, not for steps that are all tiny or all huge (1e-153
            // gave zero rates, 1e-160 overflow). The unit is a power of two, so the scaled steps
            // are exact and the rates convert back exactly: ω per second = ω per unit · s.
            let longest = dt.iter().fold(0.0_f64, |a, &h| a.max(h));
            let s = scale_for(longest);
            let dts: Vec<f64> = dt.iter().map(|h| h * s).collect();
            let mut per_unit: Vec<Vec3> = rates.iter().map(|w| w.map(|c| c / s)).collect();
            solve_inner_rates(&dts, &r, &mut per_unit)?;
            for (w, u) in rates.iter_mut().zip(&per_unit).skip(1).take(n - 2) {
                *w = u.map(|c| c * s);
            }
            if rates.iter().any(|w| !finite3(w)) {
                return Err(overflow("angular rate").at("times"));
            }
        }
        let segments = (0..n - 1)
            .map(|k| {
                let h = dt[k];
                let a1 = scaled(h, &rates[k]);
                let end = scaled(h, &jr_inv(&r[k], &rates[k + 1]));
                let a3 = axpy(axpy(scaled(-2.0, &r[k]), 1.0, &a1), 1.0, &end);
                let a2 = axpy(axpy(scaled(3.0, &r[k]), -2.0, &a1), -1.0, &end);
                Segment { a1, a2, a3, dt: h }
            })
            .collect();
        Ok(Spline { times: times.to_vec(), keys: keys.to_vec(), segments, rates })
    }

    /// The angular rate at each key, in the body frame.
    #[must_use]
    pub fn key_rates(&self) -> &[Vec3] {
        &self.rates
    }

    /// The spline at time `t`: its rotation and, for `order` 1 or 2, its angular rate and (2)
    /// acceleration in `frame`. Outside the keys it is `out_of_range` unless `extrapolate`
    /// (the end cubics continued, as scipy's `PPoly` does); `index` names the query in errors.
    pub fn at(
        &self,
        t: f64,
        order: u8,
        frame: Frame,
        extrapolate: bool,
        index: usize,
    ) -> Result<SplinePoint> {
        let (k, u) = locate(&self.times, t, extrapolate, index)?;
        let s = &self.segments[k];
        let field = || format!("query_times[{index}]");
        let inner = axpy(scaled(u, &s.a3), 1.0, &s.a2);
        let theta = scaled(u, &axpy(scaled(u, &inner), 1.0, &s.a1));
        if !finite3(&theta) {
            return Err(overflow("rotation vector").at(field()));
        }
        let step = Rotation::from_rotation_vector(theta).map_err(|e| e.at(field()))?;
        let rotation = Rotation::new(self.keys[k].compose(step).quaternion())?;
        let mut point =
            SplinePoint { rotation, angular_rate: [0.0; 3], angular_acceleration: [0.0; 3] };
        if order >= 1 {
            // θ' = (3a₃u² + 2a₂u + a₁)/Δt
            let d = axpy(scaled(3.0 * u, &s.a3), 2.0, &s.a2);
            let d = axpy(scaled(u, &d), 1.0, &s.a1).map(|c| c / s.dt);
            let w = jr(&theta, &d);
            point.angular_rate = w;
            if order >= 2 {
                let dd = axpy(scaled(6.0 * u, &s.a3), 2.0, &s.a2).map(|c| c / s.dt / s.dt);
                point.angular_acceleration = axpy(jr(&theta, &dd), 1.0, &quadratic(&theta, &d));
            }
            if frame == Frame::World {
                point.angular_rate = rotation.rotate(point.angular_rate)?;
                point.angular_acceleration = rotation.rotate(point.angular_acceleration)?;
            }
            if !finite3(&point.angular_rate) || !finite3(&point.angular_acceleration) {
                return Err(overflow("angular rate or acceleration").at(field()));
            }
        }
        Ok(point)
    }
}

/// The inner key rates ω₁ … ωₙ₋₂ that make the angular acceleration continuous: for each inner
/// key k,
///
/// 2/Δtₖ₋₁ Jᵣ(rₖ₋₁) ωₖ₋₁ + 4(1/Δtₖ₋₁ + 1/Δtₖ) ωₖ + 2/Δtₖ A(rₖ) ωₖ₊₁
///     = 6 rₖ₋₁/Δtₖ₋₁² + 6 rₖ/Δtₖ² − N(rₖ₋₁, A(rₖ₋₁) ωₖ),
///
/// N the quadratic term. The block-tridiagonal matrix is factored once (block Thomas: it is
/// strictly block diagonally dominant, so no pivoting is needed) and the right side iterated
/// until the rates stop moving.
fn solve_inner_rates(dt: &[f64], r: &[Vec3], rates: &mut [Vec3]) -> Result<()> {
    let n = rates.len();
    let m = n - 2;
    let lower: Vec<Mat3> =
        (0..m).map(|j| matrix_of(|v| scaled(2.0 / dt[j], &jr(&r[j], v)))).collect();
    let upper: Vec<Mat3> =
        (0..m).map(|j| matrix_of(|v| scaled(2.0 / dt[j + 1], &jr_inv(&r[j + 1], v)))).collect();
    let diag: Vec<f64> = (0..m).map(|j| 4.0 * (1.0 / dt[j] + 1.0 / dt[j + 1])).collect();
    let mut b0: Vec<Vec3> = (0..m)
        .map(|j| {
            let a = scaled(6.0 / dt[j] / dt[j], &r[j]);
            axpy(a, 6.0 / dt[j + 1] / dt[j + 1], &r[j + 1])
        })
        .collect();
    b0[0] = axpy(b0[0], -1.0, &mat_vec(&lower[0], &rates[0]));
    b0[m - 1] = axpy(b0[m - 1], -1.0, &mat_vec(&upper[m - 1], &rates[n - 1]));
    // Forward elimination of the block-tridiagonal matrix, once.
    let mut minv: Vec<Mat3> = Vec::with_capacity(m);
    let mut cprime: Vec<Mat3> = Vec::with_capacity(m);
    for j in 0..m {
        let mut mj: Mat3 = [[0.0; 3]; 3];
        for (i, row) in mj.iter_mut().enumerate() {
            row[i] = diag[j];
        }
        if j > 0 {
            let lc = mat_mul(&lower[j], &cprime[j - 1]);
            for (row, lrow) in mj.iter_mut().zip(lc) {
                for (x, y) in row.iter_mut().zip(lrow) {
                    *x -= y;
                }
            }
        }
        let inv = inverse3(&mj);
        cprime.push(mat_mul(&inv, &upper[j]));
        minv.push(inv);
    }
    let all_finite = |ms: &[Mat3]| ms.iter().flatten().flatten().all(|x| x.is_finite());
    if !all_finite(&minv) || !all_finite(&cprime) || b0.iter().any(|v| !finite3(v)) {
        return Err(overflow("system for the angular rates").at("times"));
    }
    let scale = (0..n - 1).map(|k| norm(&r[k]) / dt[k]).fold(0.0_f64, f64::max);
    if scale == 0.0 {
        return Ok(()); // every key the same rotation: every rate is 0
    }
    let mut dprime: Vec<Vec3> = vec![[0.0; 3]; m];
    let mut last = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        for j in 0..m {
            let k = j + 1;
            let nl = quadratic(&r[j], &jr_inv(&r[j], &rates[k]));
            let mut bj = axpy(b0[j], -1.0, &nl);
            if j > 0 {
                bj = axpy(bj, -1.0, &mat_vec(&lower[j], &dprime[j - 1]));
            }
            dprime[j] = mat_vec(&minv[j], &bj);
        }
        let mut moved = 0.0_f64;
        let mut next = dprime[m - 1];
        for j in (0..m).rev() {
            if j < m - 1 {
                next = axpy(dprime[j], -1.0, &mat_vec(&cprime[j], &rates[j + 2]));
            }
            for (x, y) in next.iter().zip(&rates[j + 1]) {
                moved = moved.max((x - y).abs());
            }
            rates[j + 1] = next;
        }
        if !moved.is_finite() {
            break;
        }
        let moved = moved / scale;
        // Done at rounding level, or when rounding stops further progress.
        if moved <= 4.0 * f64::EPSILON || (moved >= last && moved < CONVERGED) {
            return Ok(());
        }
        last = moved;
    }
    if last < CONVERGED {
        return Ok(());
    }
    Err(Error::new(
        ErrorCode::InvalidTimes,
        format!(
            "the spline's angular rates do not converge in {MAX_ITERATIONS} iterations (keys of \
             large steps at very uneven times)"
        ),
    )
    .at("times"))
}

/// The spline through the keys at each query time: rotations, and for `order` ≥ 1 the
/// angular rates, for 2 also the accelerations (empty otherwise), in `frame`. `order` > 2 is
/// `malformed_request`.
pub fn spline(
    times: &[f64],
    keys: &[Rotation],
    query_times: &[f64],
    order: u8,
    frame: Frame,
    extrapolate: bool,
) -> Result<(Vec<Rotation>, Vec<Vec3>, Vec<Vec3>)> {
    if order > 2 {
        return Err(Error::new(
            ErrorCode::MalformedRequest,
            format!("order is 0 (rotations), 1 (and rates) or 2 (and accelerations), not {order}"),
        )
        .at("order"));
    }
    let s = Spline::new(times, keys)?;
    let (mut rs, mut ws, mut als) = (Vec::with_capacity(query_times.len()), vec![], vec![]);
    for (i, &t) in query_times.iter().enumerate() {
        let p = s.at(t, order, frame, extrapolate, i)?;
        rs.push(p.rotation);
        if order >= 1 {
            ws.push(p.angular_rate);
        }
        if order >= 2 {
            als.push(p.angular_acceleration);
        }
    }
    Ok((rs, ws, als))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::interpolate;

    fn keys() -> (Vec<f64>, Vec<Rotation>) {
        let r = |axis: Vec3, a: f64| Rotation::from_axis_angle(axis, a).unwrap();
        let k1 = r([1.0, 2.0, 3.0], 0.7);
        let k2 = k1.compose(r([1.0, -1.0, 0.0], 0.9));
        (
            vec![0.0, 1.0, 2.5, 3.0, 4.2],
            vec![Rotation::IDENTITY, k1, k2, r([0.0, 1.0, 1.0], -0.6), k1],
        )
    }

    /// A spline's key rates are rates per unit of time: with every time multiplied by s, the
    /// same keys give the rates divided by s. For s a power of two that is exact to the bit
    /// (the rates solve a system whose coefficients all scale by powers of s), at any s
    /// within rounding. Tiny or huge steps used to break it: 1e-153 solved every inner rate to
    /// zero (the 3×3 determinant of 1/Δt³ overflowed and its inverse came out 0) and 1e-160
    /// was refused as overflow.
    #[test]
    fn key_rates_scale_with_the_unit_of_time() {
        let (times, ks) = keys();
        let base = Spline::new(&times, &ks).unwrap();
        for e in [-1000, -600, -508, -200, -2, 3, 200, 600, 1000] {
            let s = crate::scale::ldexp(1.0, e);
            let t: Vec<f64> = times.iter().map(|x| x * s).collect();
            let got = Spline::new(&t, &ks).unwrap();
            for (w, b) in got.key_rates().iter().zip(base.key_rates()) {
                let want = b.map(|c| c / s);
                assert_eq!(w.map(f64::to_bits), want.map(f64::to_bits), "times × 2^{e}");
            }
        }
        for s in [1e-153, 1e-160, 1e-300, 1e150, 1e300] {
            let t: Vec<f64> = times.iter().map(|x| x * s).collect();
            let got = Spline::new(&t, &ks).unwrap();
            for (w, b) in got.key_rates().iter().zip(base.key_rates()) {
                let want = b.map(|c| c / s);
                let size = want.iter().fold(0.0_f64, |a, c| a.max(c.abs()));
                assert!(diff(w, &want) <= 1e-14 * size, "times × {s:e}: {w:?}, want {want:?}");
            }
        }
    }

    fn diff(a: &Vec3, b: &Vec3) -> f64 {
        (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
    }

    fn sign_free(a: Rotation, b: Rotation) -> f64 {
        let (p, q) = (a.quaternion().to_wxyz(), b.quaternion().to_wxyz());
        let d = |s: f64| (0..4).map(|i| (p[i] - s * q[i]).abs()).fold(0.0, f64::max);
        d(1.0).min(d(-1.0))
    }

    /// The segment's own end values, body frame: rate and acceleration at u.
    fn ends(s: &Spline, k: usize, u: f64) -> (Vec3, Vec3) {
        let g = &s.segments[k];
        let th = scaled(u, &axpy(scaled(u, &axpy(scaled(u, &g.a3), 1.0, &g.a2)), 1.0, &g.a1));
        let d = axpy(scaled(u, &axpy(scaled(3.0 * u, &g.a3), 2.0, &g.a2)), 1.0, &g.a1)
            .map(|c| c / g.dt);
        let dd = axpy(scaled(6.0 * u, &g.a3), 2.0, &g.a2).map(|c| c / g.dt / g.dt);
        (jr(&th, &d), axpy(jr(&th, &dd), 1.0, &quadratic(&th, &d)))
    }

    #[test]
    fn rate_and_acceleration_are_continuous_at_inner_keys() {
        let (t, k) = keys();
        let s = Spline::new(&t, &k).unwrap();
        for key in 1..t.len() - 1 {
            let (w0, a0) = ends(&s, key - 1, 1.0);
            let (w1, a1) = ends(&s, key, 0.0);
            assert!(diff(&w0, &w1) < 1e-13, "rate at key {key}: {w0:?} {w1:?}");
            assert!(diff(&a0, &a1) < 1e-12, "acceleration at key {key}: {a0:?} {a1:?}");
            assert!(diff(&w1, &s.key_rates()[key]) < 1e-15);
        }
    }

    #[test]
    fn passes_through_the_keys() {
        let (t, k) = keys();
        let s = Spline::new(&t, &k).unwrap();
        for (ti, ki) in t.iter().zip(&k) {
            let p = s.at(*ti, 0, Frame::Body, false, 0).unwrap();
            assert!(sign_free(p.rotation, *ki) < 1e-15, "{ti}");
        }
    }

    #[test]
    fn two_keys_are_the_slerp() {
        let (t, k) = keys();
        let s = Spline::new(&t[..2], &k[..2]).unwrap();
        let want = interpolate(&t[..2], &k[..2], &[0.3, 0.8], false).unwrap();
        for (u, w) in [0.3, 0.8].iter().zip(want) {
            let p = s.at(*u, 2, Frame::Body, false, 0).unwrap();
            assert!(sign_free(p.rotation, w) < 1e-15);
            assert!(p.angular_acceleration.iter().all(|c| c.abs() < 1e-14));
        }
    }

    #[test]
    fn world_frame_is_the_body_frame_rotated() {
        let (t, k) = keys();
        let s = Spline::new(&t, &k).unwrap();
        let b = s.at(1.7, 2, Frame::Body, false, 0).unwrap();
        let w = s.at(1.7, 2, Frame::World, false, 0).unwrap();
        assert!(diff(&w.angular_rate, &b.rotation.rotate(b.angular_rate).unwrap()) < 1e-15);
    }

    #[test]
    fn matches_scipy_iterated_to_convergence() {
        // scipy 1.17.1's RotationSpline on the keys() fixture, its fixed-point iteration run to
        // f64 precision (MAX_ITER = 200, TOL = 1e-16; its own 10 iterations at 1e-9 are 2e-10
        // off here): scripts/mutants/references.py. An independent implementation of the
        // same definition, so the rate and acceleration are checked against something other
        // than the spline's own formulas.
        let (t, k) = keys();
        let s = Spline::new(&t, &k).unwrap();
        #[rustfmt::skip]
        let want: [(f64, Vec3, Vec3, Vec3); 4] = [
            (0.4, [0.019634421804950276, 0.4228836432657225, 0.5495492180717795],
                [0.20340057765403358, -0.07825322504764765, 0.028108105062031923],
                [0.2173347680013617, -0.03148866576354163, -0.007712997909814813]),
            (1.7, [0.7838710198729902, -0.4987828327172009, 0.4625984982159561],
                [-1.3330003458231703, -0.692147368846493, -1.1954972496121468],
                [-1.2405705106573912, -0.5872889554783705, -1.3421058329567033]),
            (2.75, [-2.268863140489324, -1.1814726791901238, -1.1197854848956235],
                [0.42188527135884124, 1.3247525498257517, 0.9783921774946268],
                [0.12811591786867615, 0.6784106889227429, 1.5535613931177834]),
            (3.9, [0.6648184012586158, 0.902137242296614, 1.3384760346302451],
                [-0.7635046906802175, -0.23664948598715996, -0.6923019594939392],
                [-0.7754629206994202, -0.37439297518180104, -0.6137683225637128]),
        ];
        for (u, rate, acc, world) in want {
            let p = s.at(u, 2, Frame::Body, false, 0).unwrap();
            assert!(diff(&p.angular_rate, &rate) < 1e-13, "rate at {u}: {p:?} vs {rate:?}");
            assert!(diff(&p.angular_acceleration, &acc) < 1e-12, "at {u}: {p:?} vs {acc:?}");
            let p = s.at(u, 2, Frame::World, false, 0).unwrap();
            assert!(diff(&p.angular_acceleration, &world) < 1e-12, "at {u}: {p:?} vs {world:?}");
        }
    }

    #[test]
    fn series_meet_the_closed_forms_at_the_switch() {
        let t: f64 = SERIES_BELOW;
        let x = t * t;
        let (s, c) = t.sin_cos();
        let pairs = [
            (series(&JR_K1, x), (1.0 - c) / x),
            (series(&JR_K2, x), (t - s) / (x * t)),
            (series(&A_K, x), (1.0 - 0.5 * t / (0.5 * t).tan()) / x),
            (series(&NL_K1, x), (2.0 * (1.0 - c) - t * s) / (x * x)),
            (series(&NL_K2, x), (3.0 * s - t * c - 2.0 * t) / (x * x * t)),
        ];
        for (i, (a, b)) in pairs.iter().enumerate() {
            assert!(((a - b) / b).abs() < 1e-13, "coefficient {i}: {a} vs {b}");
        }
    }

    #[test]
    fn errors() {
        let (t, k) = keys();
        let code = |r: Result<(Vec<Rotation>, Vec<Vec3>, Vec<Vec3>)>| r.unwrap_err().code;
        assert_eq!(
            code(spline(&t, &k, &[0.5], 3, Frame::Body, false)),
            ErrorCode::MalformedRequest
        );
        assert_eq!(code(spline(&t, &k, &[5.0], 0, Frame::Body, false)), ErrorCode::OutOfRange);
        assert!(spline(&t, &k, &[5.0], 0, Frame::Body, true).is_ok());
        assert_eq!(
            code(spline(&t[..1], &k[..1], &[], 0, Frame::Body, false)),
            ErrorCode::ShapeMismatch
        );
        assert_eq!(
            code(spline(&[0.0, 1e-310], &k[..2], &[], 0, Frame::Body, false)),
            ErrorCode::Overflow
        );
    }
}
