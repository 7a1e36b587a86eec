//! nalgebra: `Quaternion<f64>` for the algebra (`Quaternion::new(w, i, j, k)`), `UnitQuaternion`
//! for rotations (made with `UnitQuaternion::from_quaternion`, nalgebra's own normalising
//! constructor), `Rotation3` for matrices and Euler angles.

use nalgebra::{Matrix3, Quaternion, Rotation3, Unit, UnitQuaternion, Vector3};
use serde_json::json;

use crate::wire::{
    Answer, Args, Outcome, Seq, euler_body, matrix_value, n, no, quat_value, quaternion, radians,
    vec_value,
};

fn quat([w, x, y, z]: [f64; 4]) -> Quaternion<f64> {
    Quaternion::new(w, x, y, z)
}

fn rot(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(quat(q))
}

fn out(q: &Quaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn v3(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// nalgebra's `Option` answers: None is the library saying "not invertible".
fn invertible(q: Option<Quaternion<f64>>) -> Outcome {
    match q {
        Some(q) => quaternion(out(&q)),
        None => Err(Answer::Error(
            "invalid_quaternion",
            "nalgebra: try_inverse returned None (zero quaternion)".into(),
        )),
    }
}

pub fn call(op: &str, a: &Args) -> Outcome {
    let deg = a.degrees();
    match op {
        "add" => quaternion(out(&(quat(a.q("a")) + quat(a.q("b"))))),
        "subtract" => quaternion(out(&(quat(a.q("a")) - quat(a.q("b"))))),
        "multiply" => quaternion(out(&(quat(a.q("a")) * quat(a.q("b"))))),
        "conjugate" => quaternion(out(&quat(a.q("q")).conjugate())),
        "norm" => Ok(json!({"norm": n(quat(a.q("q")).norm())})),
        "normalize" => quaternion(out(&quat(a.q("q")).normalize())),
        "inverse" => invertible(quat(a.q("q")).try_inverse()),
        // left_div(self, other) = other⁻¹·self, so a⁻¹·b is b.left_div(a)
        "divide_left" => invertible(quat(a.q("b")).left_div(&quat(a.q("a")))),
        "divide_right" => invertible(quat(a.q("a")).right_div(&quat(a.q("b")))),
        "dot" => Ok(json!({"dot": n(quat(a.q("a")).dot(&quat(a.q("b"))))})),
        "exp" => quaternion(out(&quat(a.q("q")).exp())),
        "log" => quaternion(out(&quat(a.q("q")).ln())),
        "power" => quaternion(out(&quat(a.q("q")).powf(a.num("t")))),
        "rotate_vector" => Ok(json!({"vector": vec_value(arr(&(rot(a.q("q")) * v3(a.v("v")))))})),
        "relative" => quaternion(out(&(rot(a.q("a")).inverse() * rot(a.q("b"))).into_inner())),
        "angular_distance" => {
            let angle = rot(a.q("a")).angle_to(&rot(a.q("b")));
            Ok(json!({"angle": n(if deg { angle.to_degrees() } else { angle })}))
        }
        "slerp" => {
            if a.flag("shortest") == Some(false) {
                return no("nalgebra's UnitQuaternion::slerp always takes the shortest path");
            }
            // panics (by nalgebra's documentation) when the two are half a turn apart
            let q = rot(a.q("q0")).slerp(&rot(a.q("q1")), a.num("t"));
            quaternion(out(q.quaternion()))
        }
        "align_vectors" => {
            if a.has("weights") {
                return no("nalgebra's rotation_between takes no weights");
            }
            let (va, vb) = (a.vectors("a"), a.vectors("b"));
            if va.len() != 1 || vb.len() != 1 {
                return no("nalgebra aligns one pair of vectors (rotation_between), not a set");
            }
            let (ta, fb) = (v3(va[0]), v3(vb[0]));
            match UnitQuaternion::rotation_between(&fb, &ta) {
                // the residual of nalgebra's own rotation, |a − R b|
                Some(q) => Ok(json!({
                    "quaternion": quat_value(out(q.quaternion())),
                    "rssd": n((ta - q * fb).norm()),
                })),
                None => {
                    Err(Answer::Error("raised", "nalgebra: rotation_between returned None".into()))
                }
            }
        }
        "from_axis_angle" => {
            let axis = Unit::new_normalize(v3(a.v("axis")));
            let q = UnitQuaternion::from_axis_angle(&axis, radians(a.num("angle"), deg));
            quaternion(out(q.quaternion()))
        }
        "to_axis_angle" => match rot(a.q("q")).axis_angle() {
            Some((axis, angle)) => Ok(json!({
                "axis": vec_value(arr(&axis)),
                "angle": n(if deg { angle.to_degrees() } else { angle }),
            })),
            None => Err(Answer::Error(
                "raised",
                "nalgebra: axis_angle returned None (no rotation axis)".into(),
            )),
        },
        "from_rotation_vector" => {
            let v = v3(a.v("rotation_vector"));
            let v = if deg { v.map(f64::to_radians) } else { v };
            quaternion(out(UnitQuaternion::from_scaled_axis(v).quaternion()))
        }
        "to_rotation_vector" => {
            let v = rot(a.q("q")).scaled_axis();
            let v = if deg { v.map(f64::to_degrees) } else { v };
            Ok(json!({"rotation_vector": vec_value(arr(&v))}))
        }
        "from_matrix" => {
            if a.has("tolerance") {
                return no("nalgebra has no tolerance: it never checks a matrix");
            }
            let m = a.m("matrix");
            let m = Matrix3::from_fn(|r, c| m[r][c]);
            let q = if a.flag("orthonormalize") == Some(true) {
                // nalgebra's nearest-rotation extraction (iterative)
                UnitQuaternion::from_matrix(&m)
            } else {
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
            };
            quaternion(out(q.quaternion()))
        }
        "to_matrix" => {
            let m = rot(a.q("q")).to_rotation_matrix().into_inner();
            Ok(
                json!({"matrix": matrix_value(std::array::from_fn(|r| [m[(r, 0)], m[(r, 1)], m[(r, 2)]]))}),
            )
        }
        "from_euler" => {
            // nalgebra builds from one sequence only: roll, pitch, yaw about x, y, z, applied
            // in that order to fixed axes, i.e. extrinsic xyz = intrinsic ZYX reversed.
            let ang = a.v("angles").map(|x| radians(x, deg));
            let (roll, pitch, yaw) = match a.seq("seq") {
                "xyz" => (ang[0], ang[1], ang[2]),
                "ZYX" => (ang[2], ang[1], ang[0]),
                s if Seq::parse(s).is_some() => {
                    return no(format!(
                        "nalgebra builds from roll-pitch-yaw only (xyz / ZYX), not {s}"
                    ));
                }
                s => return no(format!("{s} is no sequence nalgebra could be given")),
            };
            quaternion(out(UnitQuaternion::from_euler_angles(roll, pitch, yaw).quaternion()))
        }
        "to_euler" => {
            let Some(seq) = Seq::parse(a.seq("seq")) else {
                return no("nalgebra's euler_angles_ordered takes three axes: no such sequence");
            };
            let axes = seq.axes.map(Vector3::ith_axis);
            let m = rot(a.q("q")).to_rotation_matrix();
            let (angles, observable) = m.euler_angles_ordered(axes, !seq.intrinsic);
            // nalgebra's own flag (its threshold is 1e-6 rad, not the contract's 1e-7)
            euler_body(angles, !observable, deg)
        }
        "compose" => crate::wire::compose(a, |x, y| out(&(quat(x) * quat(y)))),
        "rotate_vectors" => crate::wire::rotate_vectors(a, |q, v| arr(&(rot(q) * v3(v)))),
        _ => no(format!("nalgebra has no {op}")),
    }
}
