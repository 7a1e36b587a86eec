//! Batch forms of the per-item rotation operations (issue 18): inverse, relative,
//! angular_distance, magnitude, power, slerp, approx_equal, and the mean of a flat array.
//!
//! Each item runs the single operation's own core function (`Quaternion::inverse`,
//! `Rotation::relative`, `Rotation::slerp`, …) with the single operation's checks, so every
//! item is the single answer to the bit by construction; large batches are split across cores
//! as `compose` is. These have no SIMD kernels: their cost is in `atan2`, `sin_cos`, `exp` and
//! `ln`, which the lanes do not vectorise, so a lane kernel would be a second definition of the
//! arithmetic for little gain (docs/api.md).

use crate::error::{Error, ErrorCode, Result};
use crate::quaternion::{Layout, Quaternion};
use crate::rotation::Rotation;
use crate::stats::Mean;

use super::{broadcast, item_error, run_pieces, shape};

fn read(data: &[f64], count: usize, i: usize, layout: Layout) -> Quaternion {
    let i = index(count, i);
    layout.read([data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]])
}

/// A quaternion used as four numbers (the algebra operations): finite, else `non_finite_input`.
fn algebraic(q: Quaternion) -> Result<Quaternion> {
    if q.is_finite() {
        Ok(q)
    } else {
        Err(Error::new(
            ErrorCode::NonFiniteInput,
            "every component of the quaternion must be finite",
        ))
    }
}

fn finite_t(t: f64) -> Result<f64> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(Error::new(ErrorCode::NonFiniteInput, format!("{t} is not a finite number")))
    }
}

/// The single operations' last guard, per item: a result that is not a finite f64 is
/// `overflow`.
fn finished<const N: usize>(c: [f64; N]) -> Result<[f64; N]> {
    if c.iter().all(|x| x.is_finite()) {
        Ok(c)
    } else {
        Err(Error::new(ErrorCode::Overflow, "the result is not representable as a finite number"))
    }
}

/// An item's error and the request field it concerns (empty: no one field, e.g. `overflow`).
type ItemError = (&'static str, Error);

fn at(field: &'static str) -> impl Fn(Error) -> ItemError {
    move |e| (field, e)
}

/// Runs `item(i)` for every item, `W` numbers out each, in parallel when large; the first bad
/// item's error wins, with its index (`item`) and its field.
fn map_items<const W: usize>(
    n: usize,
    item: impl Fn(usize) -> std::result::Result<[f64; W], ItemError> + Sync,
) -> Result<Vec<f64>> {
    let mut out = vec![0.0; n * W];
    run_pieces(n, true, &mut out, W, |o, base| {
        for (k, slot) in o.chunks_exact_mut(W).enumerate() {
            let i = base + k;
            match item(i) {
                Ok(c) => slot.copy_from_slice(&c),
                Err((field, e)) => return Err(item_error(i, e, field)),
            }
        }
        Ok(())
    })?;
    Ok(out)
}

/// The item index into an operand of `count` items (broadcast when count = 1).
fn index(count: usize, i: usize) -> usize {
    if count == 1 { 0 } else { i }
}

/// Per item exactly `inverse` (q*/|q|², not normalised), in `layout`.
pub fn inverse(quaternions: &[f64], layout: Layout) -> Result<Vec<f64>> {
    let n = shape("quaternions", quaternions.len(), 4)?;
    map_items(n, |i| {
        let q = algebraic(read(quaternions, n, i, layout)).map_err(at("quaternions"))?;
        let r = q.inverse().map_err(at("quaternions"))?;
        finished(layout.write(r)).map_err(at(""))
    })
}

/// Runs `item` over pairs of rotations (N with N, or one with N), the failing operand named
/// `a` or `b` as the single operation names it.
fn map_pairs<const W: usize>(
    a: &[f64],
    b: &[f64],
    layout: Layout,
    item: impl Fn(Rotation, Rotation) -> Result<[f64; W]> + Sync,
) -> Result<Vec<f64>> {
    let na = shape("a", a.len(), 4)?;
    let nb = shape("b", b.len(), 4)?;
    let n = broadcast(na, nb, ("a", "b"))?;
    map_items(n, |i| {
        let ra = Rotation::new(read(a, na, i, layout)).map_err(at("a"))?;
        let rb = Rotation::new(read(b, nb, i, layout)).map_err(at("b"))?;
        item(ra, rb).map_err(at(""))
    })
}

/// Per item exactly `relative` (â⁻¹·b̂, sign as computed), in `layout`.
pub fn relative(a: &[f64], b: &[f64], layout: Layout) -> Result<Vec<f64>> {
    map_pairs(a, b, layout, |ra, rb| finished(layout.write(ra.relative(rb).quaternion())))
}

/// Per item exactly `angular_distance` in radians: the angle of â⁻¹·b̂, in [0, π].
pub fn angular_distance(a: &[f64], b: &[f64], layout: Layout) -> Result<Vec<f64>> {
    map_pairs(a, b, layout, |ra, rb| finished([ra.angle_to(rb)]))
}

/// Per item exactly `approx_equal`: whether the angle of â⁻¹·b̂ is below `atol` (radians,
/// finite and ≥ 0), and that angle in radians.
pub fn approx_equal(
    a: &[f64],
    b: &[f64],
    layout: Layout,
    atol: f64,
) -> Result<(Vec<bool>, Vec<f64>)> {
    crate::compare::check_atol(atol)?;
    let angles = map_pairs(a, b, layout, |ra, rb| Ok([ra.approx_equal(rb, atol)?.angle]))?;
    let equal = angles.iter().map(|&x| x < atol).collect();
    Ok((equal, angles))
}

/// Per item exactly `magnitude` in radians: the rotation angle, in [0, π].
pub fn magnitude(quaternions: &[f64], layout: Layout) -> Result<Vec<f64>> {
    let n = shape("quaternions", quaternions.len(), 4)?;
    map_items(n, |i| {
        let r = Rotation::new(read(quaternions, n, i, layout)).map_err(at("quaternions"))?;
        finished([r.angle()]).map_err(at(""))
    })
}

/// Per item exactly `power` (exp(t·log(q/|q|)), q used as four numbers): N quaternions with N
/// exponents, or one of either with N of the other.
pub fn power(quaternions: &[f64], t: &[f64], layout: Layout) -> Result<Vec<f64>> {
    let nq = shape("quaternions", quaternions.len(), 4)?;
    let n = broadcast(nq, t.len(), ("quaternions", "t"))?;
    map_items(n, |i| {
        let q = algebraic(read(quaternions, nq, i, layout)).map_err(at("quaternions"))?;
        let ti = finite_t(t[index(t.len(), i)]).map_err(at("t"))?;
        let p = q.powf(ti).map_err(|e| {
            let f = if e.code == ErrorCode::InvalidQuaternion { "quaternions" } else { "" };
            (f, e)
        })?;
        finished(layout.write(p)).map_err(at(""))
    })
}

/// Per item exactly `slerp(q0ᵢ, q1ᵢ, tᵢ, shortest)`: each of `q0`, `q1` and `t` has N items or
/// one (broadcast).
pub fn slerp(
    q0: &[f64],
    q1: &[f64],
    t: &[f64],
    layout: Layout,
    shortest: bool,
) -> Result<Vec<f64>> {
    let n0 = shape("q0", q0.len(), 4)?;
    let n1 = shape("q1", q1.len(), 4)?;
    let n = broadcast(n0, n1, ("q0", "q1"))?;
    let n = broadcast(n, t.len(), ("q1", "t"))?;
    map_items(n, |i| {
        let a = Rotation::new(read(q0, n0, i, layout)).map_err(at("q0"))?;
        let b = Rotation::new(read(q1, n1, i, layout)).map_err(at("q1"))?;
        let ti = finite_t(t[index(t.len(), i)]).map_err(at("t"))?;
        let s = a.slerp(b, ti, shortest).map_err(at(""))?;
        finished(layout.write(s.quaternion())).map_err(at(""))
    })
}

/// Exactly `mean` of the quaternions of a flat array (4 numbers each in `layout`), with
/// optional weights: the same [`Rotation::mean`] on the same numbers.
pub fn mean(quaternions: &[f64], weights: Option<&[f64]>, layout: Layout) -> Result<Mean> {
    let n = shape("quaternions", quaternions.len(), 4)?;
    let qs: Vec<Quaternion> = (0..n).map(|i| read(quaternions, n, i, layout)).collect();
    Rotation::mean(&qs, weights)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, PI};

    use super::*;

    const Q: [f64; 12] = [1.0, 2.0, -3.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.3, -0.1, 0.9, 0.2];

    #[test]
    fn each_item_is_the_single_function_and_the_first_bad_item_is_named() {
        let ok = [1.0, 2.0, -3.0, 0.5, 0.3, -0.1, 0.9, 0.2];
        let out = inverse(&ok, Layout::Wxyz).unwrap();
        let single = Quaternion::from_wxyz(0.3, -0.1, 0.9, 0.2).inverse().unwrap();
        assert_eq!(out[4..], single.to_wxyz());
        let e = inverse(&Q, Layout::Wxyz).unwrap_err();
        assert_eq!((e.code, e.item), (ErrorCode::InvalidQuaternion, Some(1)));
        let e = magnitude(&Q, Layout::Xyzw).unwrap_err();
        assert_eq!(
            (e.code, e.item, e.field.as_deref()),
            (ErrorCode::InvalidQuaternion, Some(1), Some("quaternions"))
        );
        let e = relative(&Q[..4], &Q, Layout::Wxyz).unwrap_err();
        assert_eq!((e.item, e.field.as_deref()), (Some(1), Some("b")));
    }

    #[test]
    fn angular_distance_per_item_in_both_layouts() {
        // From the identity: to the half turn about z, π; to 90° about z (unnormalised), π/2;
        // from 90° about x to the same rotation with the other sign and length, 0.
        let a = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0];
        let b = [0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 0.0, 2.0, -3.0, -3.0, 0.0, 0.0];
        let want = [PI, FRAC_PI_2, 0.0];
        let out = angular_distance(&a, &b, Layout::Wxyz).unwrap();
        assert_eq!(out.len(), 3);
        for (x, w) in out.iter().zip(want) {
            assert!((x - w).abs() <= 4.0 * f64::EPSILON, "{out:?}");
        }
        // The same in x, y, z, w order, with a broadcast from one identity.
        let xyzw =
            |v: &[f64]| v.chunks(4).flat_map(|c| [c[1], c[2], c[3], c[0]]).collect::<Vec<_>>();
        let out = angular_distance(&xyzw(&a[..4]), &xyzw(&b[..8]), Layout::Xyzw).unwrap();
        assert_eq!(out.len(), 2);
        for (x, w) in out.iter().zip(want) {
            assert!((x - w).abs() <= 4.0 * f64::EPSILON, "{out:?}");
        }
    }

    #[test]
    fn power_per_item_and_broadcast() {
        // (half turn about z)^½ = 90° about z: [√½, 0, 0, √½], whatever |q|; (90° about x)² is
        // the half turn about x; (any)^0 = 1.
        let qs = [0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 0.0, 0.0, 0.3, -0.1, 0.9, 0.2];
        let out = power(&qs, &[0.5, 2.0, 0.0], Layout::Wxyz).unwrap();
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let want = [h, 0.0, 0.0, h, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        assert_eq!(out.len(), 12);
        for (x, w) in out.iter().zip(want) {
            assert!((x - w).abs() <= 4.0 * f64::EPSILON, "{out:?}");
        }
        // One quaternion with three exponents: the half turn about z to the 1, 2 and 3.
        let out = power(&qs[..4], &[1.0, 2.0, 3.0], Layout::Wxyz).unwrap();
        let want = [0.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
        assert_eq!(out.len(), 12);
        for (x, w) in out.iter().zip(want) {
            assert!((x - w).abs() <= 4.0 * f64::EPSILON, "{out:?}");
        }
        let e = power(&Q, &[0.5], Layout::Wxyz).unwrap_err();
        assert_eq!((e.item, e.field.as_deref()), (Some(1), Some("quaternions")));
    }

    #[test]
    fn slerp_broadcasts_each_operand_and_checks_t() {
        let a = [1.0, 0.0, 0.0, 0.0];
        let b = [0.0, 0.0, 0.0, 1.0];
        let out = slerp(&a, &b, &[0.0, 0.5, 1.0], Layout::Wxyz, true).unwrap();
        assert_eq!(out.len(), 12);
        let ra = Rotation::new(Quaternion::from_wxyz(1.0, 0.0, 0.0, 0.0)).unwrap();
        let rb = Rotation::new(Quaternion::from_wxyz(0.0, 0.0, 0.0, 1.0)).unwrap();
        assert_eq!(out[4..8], ra.slerp(rb, 0.5, true).unwrap().quaternion().to_wxyz());
        let e = slerp(&a, &b, &[0.5, f64::NAN], Layout::Wxyz, true).unwrap_err();
        assert_eq!(
            (e.code, e.item, e.field.as_deref()),
            (ErrorCode::NonFiniteInput, Some(1), Some("t"))
        );
        let e =
            slerp(&[a, a].concat(), &[b, b, b].concat(), &[0.5], Layout::Wxyz, true).unwrap_err();
        assert_eq!(e.code, ErrorCode::ShapeMismatch);
    }
}
