//! One item at a time: exactly the single operations' code paths (the checks of
//! `crate::ops::from_X` / `to_Y`, then the same `Rotation` functions). The fast kernels of
//! [`super::kernels`] hand every item they do not take to these functions, and the rarer
//! representations (axis-angle, rotation vector, MRP, Euler) use them for every item, so each
//! item of a batch gives the single operation's answer to the last bit.

use crate::error::{Error, ErrorCode, Result};
use crate::euler::quaternion_to_euler;
use crate::matrix::matrix_of_quaternion;
use crate::quaternion::Quaternion;
use crate::rotation::{Mat3, Rotation, Vec3};

use super::{ConvertOptions, Representation};

fn non_finite(x: f64) -> Error {
    Error::new(ErrorCode::NonFiniteInput, format!("{x} is not a finite number"))
}

fn finite3(c: &[f64]) -> Result<Vec3> {
    for x in &c[..3] {
        if !x.is_finite() {
            return Err(non_finite(*x));
        }
    }
    Ok([c[0], c[1], c[2]])
}

fn angle_out(x: f64, degrees: bool) -> f64 {
    if degrees { x.to_degrees() } else { x }
}

/// `from_X` of one item (`c` holds its `width()` numbers): the rotation, or the single
/// operation's error.
pub(crate) fn from_item(
    from: Representation,
    c: &[f64],
    opts: &ConvertOptions,
) -> Result<Rotation> {
    match from {
        Representation::Quaternion(layout) => Rotation::new(layout.read([c[0], c[1], c[2], c[3]])),
        Representation::Matrix => {
            if let Some(x) = c[..9].iter().find(|x| !x.is_finite()) {
                return Err(non_finite(*x));
            }
            let m: Mat3 = [[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]];
            Rotation::from_matrix(&m, opts.matrix)
        }
        Representation::AxisAngle => {
            let axis = finite3(c)?;
            if !c[3].is_finite() {
                return Err(non_finite(c[3]));
            }
            let angle = if opts.degrees { c[3].to_radians() } else { c[3] };
            Rotation::from_axis_angle(axis, angle)
        }
        Representation::RotationVector => {
            let v = finite3(c)?;
            let v = if opts.degrees { v.map(f64::to_radians) } else { v };
            Rotation::from_rotation_vector(v)
        }
        Representation::Euler(seq) => {
            let a = finite3(c)?;
            let a = if opts.degrees { a.map(f64::to_radians) } else { a };
            Rotation::from_euler(seq, a)
        }
        Representation::Mrp => Rotation::from_mrp(finite3(c)?),
    }
}

/// `to_Y` of one rotation into `out` (its `width()` numbers); true when the output is Euler
/// angles in gimbal lock.
pub(crate) fn to_item(to: Representation, r: Rotation, degrees: bool, out: &mut [f64]) -> bool {
    match to {
        Representation::Quaternion(layout) => {
            out[..4].copy_from_slice(&layout.write(r.quaternion()))
        }
        Representation::Matrix => {
            let m = r.to_matrix();
            for (i, row) in m.iter().enumerate() {
                out[3 * i..3 * i + 3].copy_from_slice(row);
            }
        }
        Representation::AxisAngle => {
            let (axis, angle) = r.to_axis_angle();
            out[..3].copy_from_slice(&axis);
            out[3] = angle_out(angle, degrees);
        }
        Representation::RotationVector => {
            let v = r.to_rotation_vector();
            out[..3].copy_from_slice(&v.map(|x| angle_out(x, degrees)));
        }
        Representation::Euler(seq) => {
            let e = r.to_euler(seq);
            out[..3].copy_from_slice(&e.angles.map(|x| angle_out(x, degrees)));
            return e.gimbal_lock;
        }
        Representation::Mrp => out[..3].copy_from_slice(&r.to_mrp()),
    }
    false
}

/// `convert` of one item: `to_Y(from_X(c))` into `out`, except that quaternion → Euler is the
/// `to_euler` operation's own function (angles from the scaled, not normalised, quaternion);
/// true when the output is Euler angles in gimbal lock. Every scalar path of the batch engine
/// goes through here.
pub(crate) fn convert_item(
    from: Representation,
    to: Representation,
    c: &[f64],
    opts: &ConvertOptions,
    out: &mut [f64],
) -> Result<bool> {
    // The `to_euler` and `to_matrix` operations' own paths: neither normalises first.
    match (from, to) {
        (Representation::Quaternion(layout), Representation::Euler(seq)) => {
            let e = quaternion_to_euler(layout.read([c[0], c[1], c[2], c[3]]), seq)?;
            out[..3].copy_from_slice(&e.angles.map(|x| angle_out(x, opts.degrees)));
            return Ok(e.gimbal_lock);
        }
        (Representation::Quaternion(layout), Representation::Matrix) => {
            let m = matrix_of_quaternion(layout.read([c[0], c[1], c[2], c[3]]))?;
            out[..9].copy_from_slice(m.as_flattened());
            return Ok(false);
        }
        _ => {}
    }
    Ok(to_item(to, from_item(from, c, opts)?, opts.degrees, out))
}

/// `rotate_vector` of one pair: the quaternion as a rotation, the vector finite, then
/// [`Rotation::rotate`].
pub(crate) fn rotate_item(
    q: Quaternion,
    v: &[f64],
) -> std::result::Result<Vec3, (Error, &'static str)> {
    let r = Rotation::new(q).map_err(|e| (e, "quaternions"))?;
    let v = finite3(v).map_err(|e| (e, "vectors"))?;
    r.rotate(v).map_err(|e| (e, "vectors"))
}

/// `multiply` of one pair: both finite, then the scaled Hamilton product.
pub(crate) fn compose_item(
    a: Quaternion,
    b: Quaternion,
) -> std::result::Result<Quaternion, (Error, &'static str)> {
    if !a.is_finite() {
        return Err((non_finite_q(), "a"));
    }
    if !b.is_finite() {
        return Err((non_finite_q(), "b"));
    }
    a.mul(b).map_err(|e| (e, ""))
}

fn non_finite_q() -> Error {
    Error::new(ErrorCode::NonFiniteInput, "every component of the quaternion must be finite")
}
