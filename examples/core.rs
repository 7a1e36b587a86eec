//! The math in-process, without a server: the lecture's worked examples with the `versor-core`
//! crate alone. Each line calls the function the service's operation calls (named in the
//! comment), so it prints the service's bits; `tests/service/examples.rs` runs `run` and
//! checks every line against the real server.
//!
//!     cargo run --example core

use std::io::Write;

use versor_core::euler::quaternion_to_euler;
use versor_core::matrix::matrix_of_quaternion;
use versor_core::{EulerSequence, MatrixOptions, Quaternion, Rotation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    run(&mut std::io::stdout().lock())
}

/// The example itself, written to `out` so that the test can read what it prints.
pub(crate) fn run(out: &mut impl Write) -> Result<(), Box<dyn std::error::Error>> {
    // Rotations about an axis: q = [cos(θ/2), sin(θ/2)·v] (from_axis_angle, with "degrees":
    // true: the service turns degrees into radians with f64::to_radians).
    let rx = Rotation::from_axis_angle([1.0, 0.0, 0.0], 90f64.to_radians())?;
    let ry = Rotation::from_axis_angle([0.0, 1.0, 0.0], (-120f64).to_radians())?;
    writeln!(out, "from_axis_angle x 90° = {:?}", rx.quaternion().to_wxyz())?;
    writeln!(out, "from_axis_angle y -120° = {:?}", ry.quaternion().to_wxyz())?;

    // qa = 1 + i and qb = 2 − 2√3 j: the algebra does not normalise (norm, add, multiply,
    // divide_left, divide_right).
    let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    writeln!(out, "norm qa = {:?}", qa.norm()?)?;
    writeln!(out, "norm qb = {:?}", qb.norm()?)?;
    writeln!(out, "add qa qb = {:?}", qa.add(qb)?.to_wxyz())?;
    writeln!(out, "multiply qa qb = {:?}", qa.mul(qb)?.to_wxyz())?;
    writeln!(out, "multiply qb qa = {:?}", qb.mul(qa)?.to_wxyz())?;
    writeln!(out, "divide_left qa qb = {:?}", qa.divide_left(qb)?.to_wxyz())?;
    writeln!(out, "divide_right qb qa = {:?}", qb.divide_right(qa)?.to_wxyz())?;

    // As rotations they are normalised first (relative).
    let (a, b) = (Rotation::new(qa)?, Rotation::new(qb)?);
    writeln!(out, "relative qa qb = {:?}", a.relative(b).quaternion().to_wxyz())?;

    // to_matrix and to_euler take the quaternion as it is given, of any length: the matrix of
    // q/|q| without rounding q/|q| first. `Rotation::new(qb)?.to_matrix()` is the matrix of the
    // rounded unit quaternion instead, and may differ in the last bit.
    let m = matrix_of_quaternion(qb)?;
    writeln!(out, "to_matrix qb = {m:?}")?;
    let zyx: EulerSequence = "ZYX".parse()?;
    let e = quaternion_to_euler(qb, zyx)?;
    writeln!(out, "to_euler qb ZYX degrees = {:?}", e.angles.map(f64::to_degrees))?;

    // And back from the matrix, by Shepperd's method, in the canonical sign (from_matrix).
    let back = Rotation::from_matrix(&m, MatrixOptions::default())?;
    writeln!(out, "from_matrix to_matrix qb = {:?}", back.quaternion().to_wxyz())?;

    // Bad input is a typed error, never NaN.
    let err = Rotation::new(Quaternion::from_wxyz(0.0, 0.0, 0.0, 0.0)).unwrap_err();
    writeln!(out, "a zero quaternion as a rotation: {err}")?;
    Ok(())
}
