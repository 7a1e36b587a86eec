//! glam: `DQuat` (stored x, y, z, w; built with `DQuat::from_xyzw`), `DMat3` (column-major),
//! `DVec3`, `EulerRot` (all 24 sequences, angles in sequence order). Built in release, as
//! programs ship it: glam's `glam_assert` checks (is the quaternion normalised?) are on only in
//! debug builds, so they are not part of what is judged. Quaternions used as rotations go
//! through glam's own `normalize` first.

use glam::{DMat3, DQuat, DVec3, EulerRot};
use serde_json::json;

use crate::wire::{
    Args, Outcome, Seq, euler_body, gimbal_from_middle, matrix_value, n, no, quat_value,
    quaternion, radians, vec_value,
};

fn quat([w, x, y, z]: [f64; 4]) -> DQuat {
    DQuat::from_xyzw(x, y, z, w)
}

fn rot(q: [f64; 4]) -> DQuat {
    quat(q).normalize()
}

fn out(q: DQuat) -> [f64; 4] {
    [q.w, q.x, q.y, q.z]
}

fn v3(v: [f64; 3]) -> DVec3 {
    DVec3::from_array(v)
}

/// versor's sequence as glam's EulerRot: the names agree letter for letter (intrinsic `ZYX` is
/// `EulerRot::ZYX`, extrinsic `zyx` is `EulerRot::ZYXEx`), angles in sequence order.
fn euler_rot(s: &str) -> Result<(EulerRot, Seq), String> {
    let seq = Seq::parse(s).ok_or_else(|| format!("{s} is no sequence EulerRot can name"))?;
    use EulerRot::*;
    // The first two axes and whether the third repeats the first name the sequence.
    let [a0, a1, a2] = seq.axes;
    let r = match (a0, a1, a2 == a0) {
        (0, 1, true) => XYX,
        (0, 2, true) => XZX,
        (1, 0, true) => YXY,
        (1, 2, true) => YZY,
        (2, 0, true) => ZXZ,
        (2, 1, true) => ZYZ,
        (0, 1, false) => XYZ,
        (0, 2, false) => XZY,
        (1, 0, false) => YXZ,
        (1, 2, false) => YZX,
        (2, 0, false) => ZXY,
        (2, 1, false) => ZYX,
        _ => unreachable!("Seq::parse has no adjacent equal axes"),
    };
    let r = if seq.intrinsic {
        r
    } else {
        match r {
            XYX => XYXEx,
            XZX => XZXEx,
            YXY => YXYEx,
            YZY => YZYEx,
            ZXZ => ZXZEx,
            ZYZ => ZYZEx,
            XYZ => XYZEx,
            XZY => XZYEx,
            YXZ => YXZEx,
            YZX => YZXEx,
            ZXY => ZXYEx,
            ZYX => ZYXEx,
            other => other,
        }
    };
    Ok((r, seq))
}

pub fn call(op: &str, a: &Args) -> Outcome {
    let deg = a.degrees();
    match op {
        "add" => quaternion(out(quat(a.q("a")) + quat(a.q("b")))),
        "subtract" => quaternion(out(quat(a.q("a")) - quat(a.q("b")))),
        "multiply" => quaternion(out(quat(a.q("a")) * quat(a.q("b")))),
        "conjugate" => quaternion(out(quat(a.q("q")).conjugate())),
        "norm" => Ok(json!({"norm": n(quat(a.q("q")).length())})),
        "normalize" => quaternion(out(quat(a.q("q")).normalize())),
        // glam's inverse is documented for normalised quaternions (it is the conjugate)
        "inverse" => quaternion(out(quat(a.q("q")).inverse())),
        "divide_left" => quaternion(out(quat(a.q("a")).inverse() * quat(a.q("b")))),
        "divide_right" => quaternion(out(quat(a.q("a")) * quat(a.q("b")).inverse())),
        "dot" => Ok(json!({"dot": n(quat(a.q("a")).dot(quat(a.q("b"))))})),
        "rotate_vector" => Ok(json!({
            "vector": vec_value(rot(a.q("q")).mul_vec3(v3(a.v("v"))).to_array())
        })),
        "relative" => quaternion(out(rot(a.q("a")).inverse() * rot(a.q("b")))),
        "angular_distance" => {
            let angle = rot(a.q("a")).angle_between(rot(a.q("b")));
            Ok(json!({"angle": n(if deg { angle.to_degrees() } else { angle })}))
        }
        "slerp" => {
            if a.flag("shortest") == Some(false) {
                return no("glam's slerp always takes the shortest path");
            }
            quaternion(out(rot(a.q("q0")).slerp(rot(a.q("q1")), a.num("t"))))
        }
        "align_vectors" => {
            if a.has("weights") {
                return no("glam's from_rotation_arc takes no weights");
            }
            let (va, vb) = (a.vectors("a"), a.vectors("b"));
            if va.len() != 1 || vb.len() != 1 {
                return no("glam aligns one pair of unit vectors (from_rotation_arc), not a set");
            }
            let (ta, fb) = (v3(va[0]), v3(vb[0]));
            let q = DQuat::from_rotation_arc(fb.normalize(), ta.normalize());
            // the residual of glam's own rotation, |a − R b|
            Ok(json!({
                "quaternion": quat_value(out(q)),
                "rssd": n((ta - q.mul_vec3(fb)).length()),
            }))
        }
        "from_axis_angle" => {
            let q =
                DQuat::from_axis_angle(v3(a.v("axis")).normalize(), radians(a.num("angle"), deg));
            quaternion(out(q))
        }
        "to_axis_angle" => {
            let (axis, angle) = rot(a.q("q")).to_axis_angle();
            Ok(json!({
                "axis": vec_value(axis.to_array()),
                "angle": n(if deg { angle.to_degrees() } else { angle }),
            }))
        }
        "from_rotation_vector" => {
            let v = v3(a.v("rotation_vector"));
            let v = if deg { v * (std::f64::consts::PI / 180.0) } else { v };
            quaternion(out(DQuat::from_scaled_axis(v)))
        }
        "to_rotation_vector" => {
            let v = rot(a.q("q")).to_scaled_axis();
            let v = if deg { v * (180.0 / std::f64::consts::PI) } else { v };
            Ok(json!({"rotation_vector": vec_value(v.to_array())}))
        }
        "from_matrix" => {
            if a.flag("orthonormalize") == Some(true) {
                return no("glam has no orthonormalize");
            }
            if a.has("tolerance") {
                return no("glam has no tolerance: it never checks a matrix");
            }
            let m = a.m("matrix");
            // row-major in, glam wants columns: the columns are the transposed rows
            let cols = DMat3::from_cols_array_2d(&m).transpose();
            quaternion(out(DQuat::from_mat3(&cols)))
        }
        "to_matrix" => {
            let m = DMat3::from_quat(rot(a.q("q"))).transpose().to_cols_array_2d();
            Ok(json!({"matrix": matrix_value(m)}))
        }
        "from_euler" => {
            let (r, _) = euler_rot(a.seq("seq")).map_err(crate::Answer::Unsupported)?;
            let [x, y, z] = a.v("angles").map(|x| radians(x, deg));
            quaternion(out(DQuat::from_euler(r, x, y, z)))
        }
        "to_euler" => {
            let (r, seq) = euler_rot(a.seq("seq")).map_err(crate::Answer::Unsupported)?;
            let (x, y, z) = rot(a.q("q")).to_euler(r);
            euler_body([x, y, z], gimbal_from_middle(&seq, y), deg)
        }
        "compose" => crate::wire::compose(a, |x, y| out(quat(x) * quat(y))),
        "rotate_vectors" => {
            crate::wire::rotate_vectors(a, |q, v| rot(q).mul_vec3(v3(v)).to_array())
        }
        _ => no(format!("glam has no {op}")),
    }
}
