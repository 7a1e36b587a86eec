//! cgmath: `Quaternion<f64>` (`Quaternion::new(w, x, y, z)`, scalar `s` and vector `v`),
//! `Matrix3<f64>` (column-major: `Matrix3::new` takes columns), `Euler<Rad<f64>>` (one
//! sequence: intrinsic XYZ, R = Rx(x)·Ry(y)·Rz(z), by cgmath's documentation), `Vector3`.
//! Quaternions used as rotations go through cgmath's own `normalize` first.

use cgmath::{Euler, InnerSpace, Matrix3, Quaternion, Rad, Rotation, Rotation3, Vector3};
use serde_json::json;

use crate::wire::{
    Args, Outcome, Seq, euler_body, gimbal_from_middle, matrix_value, n, no, quat_value,
    quaternion, radians, vec_value,
};

fn quat([w, x, y, z]: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(w, x, y, z)
}

fn rot(q: [f64; 4]) -> Quaternion<f64> {
    quat(q).normalize()
}

fn out(q: Quaternion<f64>) -> [f64; 4] {
    [q.s, q.v.x, q.v.y, q.v.z]
}

fn v3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn arr(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// cgmath's one Euler sequence is intrinsic XYZ; extrinsic zyx is the same rotation with the
/// angles in reverse order. Returns whether the angles are reversed.
fn xyz(s: &str) -> Result<bool, crate::Answer> {
    match s {
        "XYZ" => Ok(false),
        "zyx" => Ok(true),
        s if Seq::parse(s).is_some() => Err(crate::Answer::Unsupported(format!(
            "cgmath's Euler is intrinsic XYZ only (XYZ / zyx), not {s}"
        ))),
        s => Err(crate::Answer::Unsupported(format!("{s} is no sequence cgmath could be given"))),
    }
}

pub fn call(op: &str, a: &Args) -> Outcome {
    let deg = a.degrees();
    match op {
        "add" => quaternion(out(quat(a.q("a")) + quat(a.q("b")))),
        "subtract" => quaternion(out(quat(a.q("a")) - quat(a.q("b")))),
        "multiply" => quaternion(out(quat(a.q("a")) * quat(a.q("b")))),
        "conjugate" => quaternion(out(quat(a.q("q")).conjugate())),
        "norm" => Ok(json!({"norm": n(quat(a.q("q")).magnitude())})),
        "normalize" => quaternion(out(quat(a.q("q")).normalize())),
        // Rotation::invert on Quaternion is conjugate / |q|², the full inverse
        "inverse" => quaternion(out(quat(a.q("q")).invert())),
        "divide_left" => quaternion(out(quat(a.q("a")).invert() * quat(a.q("b")))),
        "divide_right" => quaternion(out(quat(a.q("a")) * quat(a.q("b")).invert())),
        "dot" => Ok(json!({"dot": n(quat(a.q("a")).dot(quat(a.q("b"))))})),
        "rotate_vector" => Ok(json!({
            "vector": vec_value(arr(rot(a.q("q")).rotate_vector(v3(a.v("v")))))
        })),
        "relative" => quaternion(out(rot(a.q("a")).invert() * rot(a.q("b")))),
        "slerp" => {
            if a.flag("shortest") == Some(false) {
                return no("cgmath's slerp always takes the shortest path");
            }
            quaternion(out(rot(a.q("q0")).slerp(rot(a.q("q1")), a.num("t"))))
        }
        "align_vectors" => {
            if a.has("weights") {
                return no("cgmath's from_arc takes no weights");
            }
            let (va, vb) = (a.vectors("a"), a.vectors("b"));
            if va.len() != 1 || vb.len() != 1 {
                return no("cgmath aligns one pair of vectors (Quaternion::from_arc), not a set");
            }
            let (ta, fb) = (v3(va[0]), v3(vb[0]));
            let q = Quaternion::from_arc(fb, ta, None);
            // the residual of cgmath's own rotation, |a − R b|
            Ok(json!({
                "quaternion": quat_value(out(q)),
                "rssd": n((ta - q.rotate_vector(fb)).magnitude()),
            }))
        }
        "from_axis_angle" => {
            let axis = v3(a.v("axis")).normalize();
            quaternion(out(Quaternion::from_axis_angle(axis, Rad(radians(a.num("angle"), deg)))))
        }
        "from_matrix" => {
            if a.flag("orthonormalize") == Some(true) {
                return no("cgmath has no orthonormalize");
            }
            if a.has("tolerance") {
                return no("cgmath has no tolerance: it never checks a matrix");
            }
            let m = a.m("matrix");
            #[rustfmt::skip]
            let cm = Matrix3::new(
                m[0][0], m[1][0], m[2][0],
                m[0][1], m[1][1], m[2][1],
                m[0][2], m[1][2], m[2][2],
            );
            quaternion(out(Quaternion::from(cm)))
        }
        "to_matrix" => {
            let m = Matrix3::from(rot(a.q("q")));
            // m.x, m.y, m.z are the columns
            let rows = [[m.x.x, m.y.x, m.z.x], [m.x.y, m.y.y, m.z.y], [m.x.z, m.y.z, m.z.z]];
            Ok(json!({"matrix": matrix_value(rows)}))
        }
        "from_euler" => {
            let reversed = xyz(a.seq("seq"))?;
            let mut ang = a.v("angles").map(|x| radians(x, deg));
            if reversed {
                ang.reverse();
            }
            let e = Euler { x: Rad(ang[0]), y: Rad(ang[1]), z: Rad(ang[2]) };
            quaternion(out(Quaternion::from(e)))
        }
        "to_euler" => {
            let seq_s = a.seq("seq");
            let reversed = xyz(seq_s)?;
            let e = Euler::from(rot(a.q("q")));
            let mut ang = [e.x.0, e.y.0, e.z.0];
            if reversed {
                ang.reverse();
            }
            let seq = Seq::parse(seq_s).expect("checked by xyz");
            euler_body(ang, gimbal_from_middle(&seq, ang[1]), deg)
        }
        "compose" => crate::wire::compose(a, |x, y| out(quat(x) * quat(y))),
        "rotate_vectors" => crate::wire::rotate_vectors(a, |q, v| arr(rot(q).rotate_vector(v3(v)))),
        _ => no(format!("cgmath has no {op}")),
    }
}
