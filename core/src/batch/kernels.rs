//! The structure-of-arrays kernels: one column (a contiguous slice) per component, so that
//! every loop below is straight-line arithmetic over slices that LLVM vectorises.
//!
//! Each kernel repeats the single-item code's arithmetic operation for operation (same
//! formulas, same order of additions, no fused multiply-adds: Rust never contracts), so a lane
//! gives the same bits as the scalar function. Where the scalar code would branch on something
//! rare (a non-finite or out-of-range number, a matrix that fails validation, a quaternion
//! whose scaling needs more than one power-of-two step), the kernel does not follow: it marks
//! the lane `slow`, and the caller recomputes that item with the scalar code of
//! [`super::item`], which also words the error. Branch-free decisions (Shepperd's case, the
//! canonical sign) are taken with selects.

use crate::matrix::{UNSCALED_END, UNSCALED_MIN, canonical_lanes};

/// 2^e for e in [-1022, 1023], from its bits (exact); as `quaternion::pow2`.
#[inline(always)]
fn pow2(e: i64) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// floor(log2 m) from the exponent bits (m normal, finite).
#[inline(always)]
fn exponent(m: f64) -> i64 {
    ((m.to_bits() >> 52) & 0x7ff) as i64 - 1023
}

/// `Rotation::new` on lanes: q / |q| in the frame scaled by 2^-e, e = exponent(max|qᵢ|).
/// Slow: non-finite, zero or subnormal-only, or max|qᵢ| ≥ 2^1023 (two scaling steps).
#[inline(always)]
pub(super) fn normalize(
    w: &mut [f64],
    x: &mut [f64],
    y: &mut [f64],
    z: &mut [f64],
    slow: &mut [bool],
) {
    let n = w.len();
    let (x, y, z, slow) = (&mut x[..n], &mut y[..n], &mut z[..n], &mut slow[..n]);
    for i in 0..n {
        let (a, b, c, d) = (w[i], x[i], y[i], z[i]);
        let finite = a.is_finite() & b.is_finite() & c.is_finite() & d.is_finite();
        let m = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
        let e = exponent(m);
        let ok = finite & (m >= f64::MIN_POSITIVE) & (e <= 1022);
        let s = pow2(if ok { -e } else { 0 });
        let (pa, pb, pc, pd) = (a * s, b * s, c * s, d * s);
        let norm = (pa * pa + pb * pb + pc * pc + pd * pd).sqrt();
        w[i] = pa / norm;
        x[i] = pb / norm;
        y[i] = pc / norm;
        z[i] = pd / norm;
        slow[i] |= !ok;
    }
}

/// Validated matrix → canonical quaternion (`Rotation::from_matrix` without orthonormalize).
///
/// `m` holds the nine columns r00, r01, …, r22 (row-major order of the components), `q` the
/// four output columns w, x, y, z. The validation is fused: finiteness, every
/// |(RᵀR − I)ᵢⱼ| ≤ `tol` and det R > 0 are decided in the same pass, and a lane that fails is
/// only marked slow (the scalar path then reports the error with its figures).
///
/// Shepperd's case is selected without branches: the four candidates share their sums and
/// differences, and each output component is a select among them, so the comparison
/// tr ≥ r00, r11, r22 / r00 ≥ r11, r22 / r11 ≥ r22 decides exactly as the scalar `if` chain
/// does, half turns included (no copysign: near 180° the signs of the small components would
/// be rounding noise).
#[inline(always)]
pub(super) fn matrix_to_quaternion(
    m: [&[f64]; 9],
    tol: f64,
    q: [&mut [f64]; 4],
    slow: &mut [bool],
) {
    let [qw, qx, qy, qz] = q;
    let n = qw.len();
    let (qx, qy, qz, slow) = (&mut qx[..n], &mut qy[..n], &mut qz[..n], &mut slow[..n]);
    let [m00, m01, m02, m10, m11, m12, m20, m21, m22] = m.map(|c| &c[..n]);
    for i in 0..n {
        let r = [[m00[i], m01[i], m02[i]], [m10[i], m11[i], m12[i]], [m20[i], m21[i], m22[i]]];
        let mut finite = true;
        for row in &r {
            for v in row {
                finite &= v.is_finite();
            }
        }
        // max|RᵀR − I| ≤ tol, as `matrix::orthogonality_error` (a NaN fails the comparison).
        let mut orthogonal = true;
        for a in 0..3 {
            for b in a..3 {
                let g = r[0][a] * r[0][b] + r[1][a] * r[1][b] + r[2][a] * r[2][b];
                let d = (g - if a == b { 1.0 } else { 0.0 }).abs();
                orthogonal &= d <= tol;
            }
        }
        let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
        // Shepperd (see `matrix::quaternion_from_matrix`): the shared terms, then the case.
        let tr = r[0][0] + r[1][1] + r[2][2];
        let d21 = r[2][1] - r[1][2];
        let d02 = r[0][2] - r[2][0];
        let d10 = r[1][0] - r[0][1];
        let s01 = r[0][1] + r[1][0];
        let s02 = r[0][2] + r[2][0];
        let s12 = r[1][2] + r[2][1];
        let c0 = (tr >= r[0][0]) & (tr >= r[1][1]) & (tr >= r[2][2]);
        let c1 = !c0 & (r[0][0] >= r[1][1]) & (r[0][0] >= r[2][2]);
        let c2 = !c0 & !c1 & (r[1][1] >= r[2][2]);
        let pick = |a: f64, b: f64, c: f64, d: f64| {
            if c0 {
                a
            } else if c1 {
                b
            } else if c2 {
                c
            } else {
                d
            }
        };
        let t0 = 1.0 + tr;
        let t1 = 1.0 + r[0][0] - r[1][1] - r[2][2];
        let t2 = 1.0 - r[0][0] + r[1][1] - r[2][2];
        let t3 = 1.0 - r[0][0] - r[1][1] + r[2][2];
        let a = pick(t0, d21, d02, d10);
        let b = pick(d21, t1, s01, s02);
        let c = pick(d02, s01, t2, s12);
        let d = pick(d10, s02, s12, t3);
        // As `quaternion_from_matrix`: scaled only outside [UNSCALED_MIN, UNSCALED_END).
        let mx = a.abs().max(b.abs()).max(c.abs()).max(d.abs());
        let e = exponent(mx);
        let ok = finite
            & orthogonal
            & (det > 0.0)
            & (mx >= f64::MIN_POSITIVE)
            & (mx.is_finite())
            & (e <= 1022);
        let unscaled = (UNSCALED_MIN..UNSCALED_END).contains(&mx);
        let s = pow2(if ok && !unscaled { -e } else { 0 });
        let (pa, pb, pc, pd) = (a * s, b * s, c * s, d * s);
        let inv = 1.0 / (pa * pa + pb * pb + pc * pc + pd * pd).sqrt();
        let [w, x, y, z] = canonical_lanes([pa * inv, pb * inv, pc * inv, pd * inv]);
        qw[i] = w;
        qx[i] = x;
        qy[i] = y;
        qz[i] = z;
        slow[i] = !ok;
    }
}

/// Unit quaternion → matrix (`Rotation::to_matrix`), into nine row-major component columns.
#[inline(always)]
pub(super) fn quaternion_to_matrix(q: [&[f64]; 4], m: [&mut [f64]; 9]) {
    let [w, x, y, z] = q;
    let n = w.len();
    let (x, y, z) = (&x[..n], &y[..n], &z[..n]);
    let [m00, m01, m02, m10, m11, m12, m20, m21, m22] = m;
    let (m00, m01, m02) = (&mut m00[..n], &mut m01[..n], &mut m02[..n]);
    let (m10, m11, m12) = (&mut m10[..n], &mut m11[..n], &mut m12[..n]);
    let (m20, m21, m22) = (&mut m20[..n], &mut m21[..n], &mut m22[..n]);
    for i in 0..n {
        let (w, x, y, z) = (w[i], x[i], y[i], z[i]);
        let (xx, yy, zz) = (x * x, y * y, z * z);
        let (xy, xz, yz) = (x * y, x * z, y * z);
        let (wx, wy, wz) = (w * x, w * y, w * z);
        m00[i] = 1.0 - 2.0 * (yy + zz);
        m01[i] = 2.0 * (xy - wz);
        m02[i] = 2.0 * (xz + wy);
        m10[i] = 2.0 * (xy + wz);
        m11[i] = 1.0 - 2.0 * (xx + zz);
        m12[i] = 2.0 * (yz - wx);
        m20[i] = 2.0 * (xz - wy);
        m21[i] = 2.0 * (yz + wx);
        m22[i] = 1.0 - 2.0 * (xx + yy);
    }
}

/// R(q) v for unit q (`Rotation::rotate`): v is scaled by 2^-e (e = exponent(max|vᵢ|)),
/// t = 2 u × p, r = (p + w t + u × t)·2^e. Slow: v non-finite, zero or below 2^-1000 or above
/// 2^1000 (where `ldexp` takes more than one step), or a result that overflows.
#[inline(always)]
pub(super) fn rotate(q: [&[f64]; 4], v: [&mut [f64]; 3], slow: &mut [bool]) {
    let [w, x, y, z] = q;
    let [v0, v1, v2] = v;
    let n = v0.len();
    let (w, x, y, z) = (&w[..n], &x[..n], &y[..n], &z[..n]);
    let (v1, v2, slow) = (&mut v1[..n], &mut v2[..n], &mut slow[..n]);
    for i in 0..n {
        let c = [v0[i], v1[i], v2[i]];
        let finite = c[0].is_finite() & c[1].is_finite() & c[2].is_finite();
        let m = 0.0_f64.max(c[0].abs()).max(c[1].abs()).max(c[2].abs());
        let e = exponent(m);
        let mut ok = finite & (m >= f64::MIN_POSITIVE) & (-1000..=1000).contains(&e);
        let e = if ok { e } else { 0 };
        let down = pow2(-e);
        let p = c.map(|v| v * down);
        let u = [x[i], y[i], z[i]];
        let t = [
            2.0 * (u[1] * p[2] - u[2] * p[1]),
            2.0 * (u[2] * p[0] - u[0] * p[2]),
            2.0 * (u[0] * p[1] - u[1] * p[0]),
        ];
        let ut = [u[1] * t[2] - u[2] * t[1], u[2] * t[0] - u[0] * t[2], u[0] * t[1] - u[1] * t[0]];
        let up = pow2(e);
        let r = [0, 1, 2].map(|k| (p[k] + w[i] * t[k] + ut[k]) * up);
        ok &= r[0].is_finite() & r[1].is_finite() & r[2].is_finite();
        v0[i] = r[0];
        v1[i] = r[1];
        v2[i] = r[2];
        slow[i] |= !ok;
    }
}

/// The scaled Hamilton product a·b (`Quaternion::mul`): a = pa·2^ea, b = pb·2^eb, result
/// (pa·pb)·2^(ea+eb). Slow: a non-finite or zero factor, a factor outside [2^-500, 2^500]
/// (so that every scaling is one exact multiplication), or an overflowing result.
#[inline(always)]
pub(super) fn compose(a: [&mut [f64]; 4], b: [&[f64]; 4], slow: &mut [bool]) {
    let [aw, ax, ay, az] = a;
    let n = aw.len();
    let (ax, ay, az, slow) = (&mut ax[..n], &mut ay[..n], &mut az[..n], &mut slow[..n]);
    let [bw, bx, by, bz] = b.map(|c| &c[..n]);
    for i in 0..n {
        let qa = [aw[i], ax[i], ay[i], az[i]];
        let qb = [bw[i], bx[i], by[i], bz[i]];
        let mut finite = true;
        for k in 0..4 {
            finite &= qa[k].is_finite() & qb[k].is_finite();
        }
        let ma = 0.0_f64.max(qa[0].abs()).max(qa[1].abs()).max(qa[2].abs()).max(qa[3].abs());
        let mb = 0.0_f64.max(qb[0].abs()).max(qb[1].abs()).max(qb[2].abs()).max(qb[3].abs());
        let (ea, eb) = (exponent(ma), exponent(mb));
        let mut ok = finite
            & (ma >= f64::MIN_POSITIVE)
            & (mb >= f64::MIN_POSITIVE)
            & (-500..=500).contains(&ea)
            & (-500..=500).contains(&eb);
        let (ea, eb) = if ok { (ea, eb) } else { (0, 0) };
        let (sa, sb) = (pow2(-ea), pow2(-eb));
        let p = qa.map(|c| c * sa);
        let r = qb.map(|c| c * sb);
        let h = [
            p[0] * r[0] - p[1] * r[1] - p[2] * r[2] - p[3] * r[3],
            p[0] * r[1] + p[1] * r[0] + p[2] * r[3] - p[3] * r[2],
            p[0] * r[2] - p[1] * r[3] + p[2] * r[0] + p[3] * r[1],
            p[0] * r[3] + p[1] * r[2] - p[2] * r[1] + p[3] * r[0],
        ];
        let up = pow2(ea + eb);
        let out = h.map(|c| c * up);
        ok &= out[0].is_finite() & out[1].is_finite() & out[2].is_finite() & out[3].is_finite();
        aw[i] = out[0];
        ax[i] = out[1];
        ay[i] = out[2];
        az[i] = out[3];
        slow[i] |= !ok;
    }
}
