//! The math in-process, without a server: the `versor-core` crate alone gives the same bits as
//! the service. The lecture's worked examples.
//!
//!     cargo run --example core

use std::f64::consts::PI;

use versor_core::{EulerSequence, MatrixOptions, Quaternion, Rotation};

fn main() -> Result<(), versor_core::Error> {
    // Rotations about an axis: q = [cos(θ/2), sin(θ/2)·v].
    let rx = Rotation::from_axis_angle([1.0, 0.0, 0.0], PI / 2.0)?;
    let ry = Rotation::from_axis_angle([0.0, 1.0, 0.0], -2.0 * PI / 3.0)?;
    println!("Rx(90°)   = {:?}", rx.quaternion().to_wxyz());
    println!("Ry(−120°) = {:?}", ry.quaternion().to_wxyz());

    // qa = 1 + i and qb = 2 − 2√3 j: the algebra does not normalise.
    let qa = Quaternion::from_wxyz(1.0, 1.0, 0.0, 0.0);
    let qb = Quaternion::from_wxyz(2.0, 0.0, -2.0 * 3f64.sqrt(), 0.0);
    println!("|qa| = {}, |qb| = {}", qa.norm()?, qb.norm()?);
    println!("qa + qb = {:?}", qa.add(qb)?.to_wxyz());
    println!("qa·qb = {:?}", qa.mul(qb)?.to_wxyz());
    println!("qb·qa = {:?}", qb.mul(qa)?.to_wxyz());
    println!("qa⁻¹·qb = {:?}", qa.divide_left(qb)?.to_wxyz());
    println!("qb·qa⁻¹ = {:?}", qb.divide_right(qa)?.to_wxyz());

    // As rotations they are normalised first.
    let (a, b) = (Rotation::new(qa)?, Rotation::new(qb)?);
    println!("relative(qa, qb) = {:?}", a.relative(b).quaternion().to_wxyz());
    let m = b.to_matrix();
    println!("R(qb) = {m:?}");
    let zyx: EulerSequence = "ZYX".parse()?;
    let e = b.to_euler(zyx);
    println!("qb as intrinsic ZYX Euler angles (degrees) = {:?}", e.angles.map(f64::to_degrees));

    // And back from the matrix, by Shepperd's method, in the canonical sign.
    let back = Rotation::from_matrix(&m, MatrixOptions::default())?;
    println!("from_matrix(R(qb)) = {:?}", back.quaternion().to_wxyz());

    // Bad input is a typed error, never NaN.
    let err = Rotation::new(Quaternion::from_wxyz(0.0, 0.0, 0.0, 0.0)).unwrap_err();
    println!("a zero quaternion as a rotation: {err}");
    Ok(())
}
