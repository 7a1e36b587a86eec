//! Rotations over time: angular velocity from two orientations, the quaternion derivative,
//! integration of angular-velocity samples, and keyframe interpolation (piecewise slerp, as
//! scipy's `Slerp`).
//!
//! Frames. An angular velocity ω is either in the **body** frame (the rotating frame, what a
//! gyroscope strapped to the body measures) or in the **world** frame (the fixed frame). With
//! q(t) the active rotation from body to world coordinates:
//!
//! - body: q̇ = ½·q·ω, and over a step Δt of constant ω, q(t+Δt) = q(t)·exp(½ω Δt);
//! - world: q̇ = ½·ω·q, and q(t+Δt) = exp(½ω Δt)·q(t);
//!
//! where ω is the pure quaternion [0, ω]. The two are related by ω_world = R(q) ω_body.

use crate::error::{Error, ErrorCode, Result};
use crate::quaternion::Quaternion;
use crate::rotation::{Product2, Rotation, Vec3};

/// The frame an angular velocity is expressed in (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Frame {
    /// The rotating frame: q̇ = ½·q·ω. A strapped-down gyroscope measures this one.
    #[default]
    Body,
    /// The fixed frame: q̇ = ½·ω·q.
    World,
}

fn non_finite(field: &str) -> Error {
    Error::new(ErrorCode::NonFiniteInput, "input numbers must be finite").at(field)
}

fn check_vec(v: Vec3, field: &str) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) { Ok(()) } else { Err(non_finite(field)) }
}

fn overflow(what: &str) -> Error {
    Error::new(ErrorCode::Overflow, format!("the {what} is not representable as a finite number"))
}

/// The constant angular velocity that takes `q0` to `q1` in time `dt` along the shorter arc:
/// ω = 2·log(q0⁻¹·q1)/Δt in the body frame, 2·log(q1·q0⁻¹)/Δt in the world frame.
///
/// q and −q are the same orientation, so the relative rotation is taken with w ≥ 0 (its
/// rotation vector, angle in [0, π]): samples whose signs flip between steps, as the output
/// of many filters do, still give the slow rotation between them, not a turn of nearly 2π.
/// `dt` must be finite and positive (`invalid_times` otherwise).
///
/// ```
/// use versor_core::Rotation;
/// use versor_core::motion::{Frame, angular_velocity};
///
/// // A quarter turn about z in 2 s is 0.785… rad/s about z.
/// let q1 = Rotation::from_axis_angle([0.0, 0.0, 1.0], std::f64::consts::FRAC_PI_2)?;
/// let w = angular_velocity(Rotation::IDENTITY, q1, 2.0, Frame::Body)?;
/// assert!((w[2] - std::f64::consts::FRAC_PI_4).abs() < 1e-15 && w[0] == 0.0);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn angular_velocity(q0: Rotation, q1: Rotation, dt: f64, frame: Frame) -> Result<Vec3> {
    if !dt.is_finite() {
        return Err(non_finite("dt"));
    }
    if dt <= 0.0 {
        return Err(Error::new(
            ErrorCode::InvalidTimes,
            format!("the time step must be positive, not {dt}"),
        )
        .at("dt"));
    }
    let w = q0.rotation_vector_to(q1, frame, dt);
    if w.iter().all(|c| c.is_finite()) { Ok(w) } else { Err(overflow("angular velocity")) }
}

/// The time derivative of the orientation q under angular velocity ω: q̇ = ½·q·ω (body frame)
/// or ½·ω·q (world frame), as spatialmath's `UnitQuaternion.dotb` and `dot`.
///
/// ```
/// use versor_core::Rotation;
/// use versor_core::motion::{Frame, quaternion_derivative};
///
/// // At the identity both frames agree: q̇ = [0, ω/2].
/// let d = quaternion_derivative(Rotation::IDENTITY, [2.0, 0.0, 0.0], Frame::World)?;
/// assert_eq!(d.to_wxyz(), [0.0, 1.0, 0.0, 0.0]);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn quaternion_derivative(q: Rotation, omega: Vec3, frame: Frame) -> Result<Quaternion> {
    check_vec(omega, "angular_velocity")?;
    // Halving first is exact (barring subnormals) and keeps 1e308 rates from overflowing in ½.
    let h = Quaternion::from_wxyz(0.0, 0.5 * omega[0], 0.5 * omega[1], 0.5 * omega[2]);
    let d = match frame {
        Frame::Body => q.quaternion().mul(h),
        Frame::World => h.mul(q.quaternion()),
    };
    d.map_err(|e| if e.code == ErrorCode::Overflow { overflow("derivative") } else { e })
}

/// The orientation after each step of a piecewise-constant angular velocity: from `q0`, step k
/// turns by exp(½·ωₖ·Δtₖ) on the right (body frame) or on the left (world frame). This is the
/// exact solution of q̇ = ½·q·ω for ω constant over each step, so the only error is rounding.
///
/// `dt` has one step per sample, or a single step for all of them. The running product is
/// kept in twice the precision and never rounded; each output is it normalised and rounded
/// once, so the error does not grow by a unit quaternion's rounding per step, and each step's
/// factor is formed from the exact product ω·Δt (`rotation::Product2`). Time steps may be zero
/// or negative (integrating backwards).
///
/// ```
/// use versor_core::Rotation;
/// use versor_core::motion::{Frame, integrate};
///
/// // 1000 steps of 1 ms at π/2 rad/s about x: a quarter turn about x.
/// let qs = integrate(Rotation::IDENTITY, &[[std::f64::consts::FRAC_PI_2, 0.0, 0.0]; 1000],
///                    &[1e-3], Frame::Body)?;
/// let (axis, angle) = qs[999].to_axis_angle();
/// assert!((angle - std::f64::consts::FRAC_PI_2).abs() < 1e-13 && axis == [1.0, 0.0, 0.0]);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn integrate(q0: Rotation, omega: &[Vec3], dt: &[f64], frame: Frame) -> Result<Vec<Rotation>> {
    if dt.len() != omega.len() && dt.len() != 1 {
        return Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!("{} time steps for {} angular velocities (give N or 1)", dt.len(), omega.len()),
        )
        .at("dt"));
    }
    for (i, &h) in dt.iter().enumerate() {
        if !h.is_finite() {
            return Err(non_finite(&format!("dt[{i}]")));
        }
    }
    let mut q = Product2::new(q0);
    let mut out = Vec::with_capacity(omega.len());
    for (k, w) in omega.iter().enumerate() {
        check_vec(*w, &format!("angular_velocities[{k}]"))?;
        let h = if dt.len() == 1 { dt[0] } else { dt[k] };
        if !w.iter().all(|c| (c * h).is_finite()) {
            return Err(overflow("rotation angle ω·Δt").at(format!("angular_velocities[{k}]")));
        }
        q.step(*w, h, frame).map_err(|e| e.at(format!("angular_velocities[{k}]")))?;
        out.push(q.rotation());
    }
    Ok(out)
}

/// Checks key times: finite and strictly increasing, as many as keys, at least two.
pub(crate) fn check_keys(times: &[f64], n_keys: usize) -> Result<()> {
    if times.len() != n_keys {
        return Err(Error::new(
            ErrorCode::ShapeMismatch,
            format!("{} times for {n_keys} key rotations", times.len()),
        )
        .at("times"));
    }
    if n_keys < 2 {
        return Err(
            Error::new(ErrorCode::ShapeMismatch, "at least two keys are needed").at("quaternions")
        );
    }
    for (i, t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(non_finite(&format!("times[{i}]")));
        }
        if i > 0 && times[i - 1] >= *t {
            return Err(Error::new(
                ErrorCode::InvalidTimes,
                format!(
                    "times must be strictly increasing: times[{i}] = {t} after {}",
                    times[i - 1]
                ),
            )
            .at(format!("times[{i}]")));
        }
    }
    Ok(())
}

/// The segment of a query time (keys i and i + 1) and its fraction u of that segment, as
/// scipy's `Slerp`: a time on key k < n − 1 starts segment k (u = 0), the last key ends the
/// last segment (u = 1). Outside the keys it is `out_of_range` unless `extrapolate`, which
/// continues the first or last segment (u < 0 or u > 1).
pub(crate) fn locate(times: &[f64], t: f64, extrapolate: bool, i: usize) -> Result<(usize, f64)> {
    if !t.is_finite() {
        return Err(non_finite(&format!("query_times[{i}]")));
    }
    let (first, last) = (times[0], times[times.len() - 1]);
    if !extrapolate && (t < first || t > last) {
        return Err(Error::new(
            ErrorCode::OutOfRange,
            format!(
                "query time {t} is outside the key times [{first}, {last}] (set extrapolate to \
                 continue the end segments)"
            ),
        )
        .at(format!("query_times[{i}]")));
    }
    let seg = times.partition_point(|&k| k <= t).clamp(1, times.len() - 1) - 1;
    let (a, b) = (times[seg], times[seg + 1]);
    // Halved when the span itself overflows (keys near ±1.7e308): a ratio is scale-free.
    let u = if (b - a).is_finite() {
        (t - a) / (b - a)
    } else {
        (0.5 * t - 0.5 * a) / (0.5 * b - 0.5 * a)
    };
    Ok((seg, u))
}

/// Keyframe interpolation: the rotation at each query time on the piecewise geodesic through
/// the keys, as scipy's `Slerp(times, rotations)(query_times)`. Within segment i the answer is
/// keys[i].slerp(keys[i+1], u, shortest = true), so each segment takes the shorter arc.
///
/// A query time outside [times[0], times[n−1]] is `out_of_range` (scipy raises too), unless
/// `extrapolate`: then the first or last segment is continued at constant angular velocity.
///
/// ```
/// use versor_core::Rotation;
/// use versor_core::motion::interpolate;
///
/// let z = |a: f64| Rotation::from_axis_angle([0.0, 0.0, 1.0], a);
/// let keys = [z(0.0)?, z(1.0)?, z(3.0)?];
/// let at = interpolate(&[0.0, 1.0, 2.0], &keys, &[0.5, 1.5], false)?;
/// assert!((at[0].to_axis_angle().1 - 0.5).abs() < 1e-15);
/// assert!((at[1].to_axis_angle().1 - 2.0).abs() < 1e-15);
/// # Ok::<(), versor_core::Error>(())
/// ```
pub fn interpolate(
    times: &[f64],
    keys: &[Rotation],
    query_times: &[f64],
    extrapolate: bool,
) -> Result<Vec<Rotation>> {
    check_keys(times, keys.len())?;
    query_times
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let (seg, u) = locate(times, t, extrapolate, i)?;
            keys[seg].slerp(keys[seg + 1], u, true).map_err(|e| e.at(format!("query_times[{i}]")))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn z(a: f64) -> Rotation {
        Rotation::from_axis_angle([0.0, 0.0, 1.0], a).unwrap()
    }

    fn close(a: Vec3, b: Vec3, tol: f64) {
        let d = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(d <= tol, "{a:?} vs {b:?}: diff {d:e} > {tol:e}");
    }

    #[test]
    fn angular_velocity_frames_differ_by_the_rotation() {
        let q0 = Rotation::from_axis_angle([1.0, 0.0, 0.0], FRAC_PI_2).unwrap();
        let q1 = q0.compose(z(0.3)); // a body-frame turn about the body's z
        let wb = angular_velocity(q0, q1, 0.1, Frame::Body).unwrap();
        close(wb, [0.0, 0.0, 3.0], 1e-14);
        // The body's z is the world's -y after a quarter turn about x.
        let ww = angular_velocity(q0, q1, 0.1, Frame::World).unwrap();
        close(ww, [0.0, -3.0, 0.0], 1e-14);
        close(q0.rotate(wb).unwrap(), ww, 1e-14);
    }

    #[test]
    fn angular_velocity_takes_the_short_arc_whatever_the_signs() {
        let q1 = Rotation::new(z(0.2).quaternion().scale(-1.0)).unwrap();
        close(angular_velocity(z(0.0), q1, 1.0, Frame::Body).unwrap(), [0.0, 0.0, 0.2], 1e-15);
    }

    #[test]
    fn angular_velocity_refuses_a_step_that_is_not_positive() {
        for dt in [0.0, -0.0, -1.0] {
            let e = angular_velocity(z(0.0), z(1.0), dt, Frame::Body).unwrap_err();
            assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidTimes, Some("dt")));
        }
        let e = angular_velocity(z(0.0), z(1.0), f64::NAN, Frame::Body).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        let e = angular_velocity(z(0.0), z(1.0), 1e-320, Frame::Body).unwrap_err();
        assert_eq!(e.code, ErrorCode::Overflow);
    }

    #[test]
    fn derivative_matches_a_finite_difference_of_integration() {
        let q = Rotation::from_axis_angle([1.0, 2.0, 3.0], 0.7).unwrap();
        let w = [0.3, -1.1, 0.4];
        for frame in [Frame::Body, Frame::World] {
            let d = quaternion_derivative(q, w, frame).unwrap().to_wxyz();
            let h = 1e-6;
            let fwd = integrate(q, &[w], &[h], frame).unwrap()[0].quaternion().to_wxyz();
            let bwd = integrate(q, &[w], &[-h], frame).unwrap()[0].quaternion().to_wxyz();
            for i in 0..4 {
                let fd = (fwd[i] - bwd[i]) / (2.0 * h);
                assert!((fd - d[i]).abs() < 1e-9, "{frame:?} {i}: {fd} vs {}", d[i]);
            }
        }
    }

    #[test]
    fn integrate_inverts_angular_velocity() {
        let q0 = Rotation::from_axis_angle([1.0, -2.0, 0.5], 2.0).unwrap();
        let q1 = Rotation::from_axis_angle([0.3, 1.0, 1.0], -1.0).unwrap();
        for frame in [Frame::Body, Frame::World] {
            let w = angular_velocity(q0, q1, 0.25, frame).unwrap();
            let q = integrate(q0, &[w], &[0.25], frame).unwrap()[0];
            assert!(q.angle_to(q1) < 1e-15, "{frame:?}: {}", q.angle_to(q1));
        }
    }

    #[test]
    fn integrate_checks_shapes_and_numbers() {
        let e = integrate(Rotation::IDENTITY, &[[0.0; 3]; 3], &[1.0, 1.0], Frame::Body);
        assert_eq!(e.unwrap_err().code, ErrorCode::ShapeMismatch);
        let e = integrate(Rotation::IDENTITY, &[[0.0, f64::NAN, 0.0]], &[1.0], Frame::Body);
        let e = e.unwrap_err();
        assert_eq!(
            (e.code, e.field.as_deref()),
            (ErrorCode::NonFiniteInput, Some("angular_velocities[0]"))
        );
        let e = integrate(Rotation::IDENTITY, &[[1e200, 0.0, 0.0]], &[1e200], Frame::Body);
        assert_eq!(e.unwrap_err().code, ErrorCode::Overflow);
        assert!(integrate(Rotation::IDENTITY, &[], &[], Frame::Body).unwrap().is_empty());
    }

    /// The gyro-integration case over 10⁶ steps: the norm stays at 1 to rounding at every
    /// step (each product is renormalised), and the attitude is the exact one to ~N ulps.
    #[test]
    fn a_million_steps_keep_the_norm_and_the_angle() {
        let n = 1_000_000;
        let w = [0.3, -0.2, 0.9];
        let qs = integrate(Rotation::IDENTITY, &vec![w; n], &[1e-4], Frame::Body).unwrap();
        let drift = qs
            .iter()
            .map(|q| {
                let [a, b, c, d] = q.quaternion().to_wxyz();
                ((a * a + b * b + c * c + d * d).sqrt() - 1.0).abs()
            })
            .fold(0.0, f64::max);
        assert!(drift <= 4.0 * f64::EPSILON, "norm drift {drift:e}");
        // A constant ω about a fixed axis: the exact answer is exp(½ ω T), T = 100 s.
        let exact = Rotation::from_rotation_vector(w.map(|c| c * 100.0)).unwrap();
        let err = qs[n - 1].angle_to(exact);
        assert!(err < 1e-9, "attitude error {err:e} rad after {n} steps");
    }

    #[test]
    fn interpolate_hits_keys_and_refuses_out_of_range() {
        let keys = [z(0.0), z(1.0), z(-2.0)];
        let times = [0.0, 1.0, 3.0];
        let at = interpolate(&times, &keys, &[0.0, 1.0, 3.0, 2.0], false).unwrap();
        assert_eq!(at[0], keys[0]);
        assert_eq!(at[1], keys[1]);
        assert_eq!(at[2], keys[2]);
        assert!((at[3].angle_to(z(-0.5))) < 1e-15);
        let e = interpolate(&times, &keys, &[0.5, 3.5], false).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::OutOfRange, Some("query_times[1]")));
        let at = interpolate(&times, &keys, &[-1.0, 4.0], true).unwrap();
        assert!(at[0].angle_to(z(-1.0)) < 1e-15);
        assert!(at[1].angle_to(z(-3.5)) < 1e-15);
    }

    #[test]
    fn interpolate_checks_the_keys() {
        let keys = [z(0.0), z(PI - 1e-3)];
        let e = interpolate(&[0.0, 0.0], &keys, &[], false).unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidTimes, Some("times[1]")));
        let e = interpolate(&[0.0], &keys, &[], false).unwrap_err();
        assert_eq!(e.code, ErrorCode::ShapeMismatch);
        let e = interpolate(&[0.0], &keys[..1], &[], false).unwrap_err();
        assert_eq!(e.code, ErrorCode::ShapeMismatch);
        let e = interpolate(&[0.0, f64::INFINITY], &keys, &[], false).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
        let e = interpolate(&[0.0, 1.0], &keys, &[f64::NAN], true).unwrap_err();
        assert_eq!(e.code, ErrorCode::NonFiniteInput);
    }
}
