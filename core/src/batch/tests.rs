//! Every item of a batch is the single operation's answer, bit for bit: random rotations,
//! half turns, tiny and huge magnitudes, across chunk and piece boundaries.

use super::*;
use std::f64::consts::FRAC_PI_2;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64) * (1.0 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn quaternions(n: usize) -> Vec<f64> {
    let mut s = 7;
    let mut out = Vec::with_capacity(4 * n);
    for i in 0..n {
        let mut q = [lcg(&mut s), lcg(&mut s), lcg(&mut s), lcg(&mut s)];
        match i % 7 {
            0 => q[0] = 0.0,                 // half turns
            1 => q = q.map(|c| c * 1e-200),  // tiny
            2 => q = q.map(|c| c * 1e200),   // huge
            3 => q = [0.0, 0.0, q[2], q[3]], // w = x = 0
            _ => {}
        }
        out.extend_from_slice(&q);
    }
    out
}

#[test]
fn quaternion_to_every_representation_and_back() {
    let n = 3 * CHUNK + 17;
    let qs = quaternions(n);
    let seq: EulerSequence = "ZYX".parse().unwrap();
    let reps = [
        Representation::Quaternion(Layout::Wxyz),
        Representation::Quaternion(Layout::Xyzw),
        Representation::Matrix,
        Representation::AxisAngle,
        Representation::RotationVector,
        Representation::Euler(seq),
        Representation::Mrp,
    ];
    for degrees in [false, true] {
        let opts = ConvertOptions { degrees, ..Default::default() };
        for to in reps {
            let from = Representation::Quaternion(Layout::Wxyz);
            let got = convert(from, to, &qs, &opts).unwrap();
            let w = to.width();
            let mut expected = vec![0.0; n * w];
            let mut locks = vec![];
            for i in 0..n {
                let (c, o) = (&qs[4 * i..4 * i + 4], &mut expected[w * i..w * i + w]);
                if item::convert_item(from, to, c, &opts, o).unwrap() {
                    locks.push(i);
                }
            }
            assert_eq!(bits(&got.data), bits(&expected), "{to:?}");
            assert_eq!(got.gimbal_lock, locks);
            // and back to quaternions, as from_X of each item
            for back in reps {
                let b = convert(to, back, &got.data, &opts).unwrap();
                let wb = back.width();
                for i in (0..n).step_by(13) {
                    let mut e = vec![0.0; wb];
                    item::convert_item(to, back, &got.data[w * i..w * i + w], &opts, &mut e)
                        .unwrap();
                    assert_eq!(bits(&b.data[wb * i..wb * i + wb]), bits(&e), "{to:?} → {back:?}");
                }
            }
        }
    }
}

#[test]
fn matrices_validate_in_the_kernel_and_name_the_first_bad_item() {
    let n = 2 * CHUNK + 5;
    let qs = quaternions(n);
    let m = convert(
        Representation::Quaternion(Layout::Wxyz),
        Representation::Matrix,
        &qs,
        &ConvertOptions::default(),
    )
    .unwrap()
    .data;
    let to = Representation::Quaternion(Layout::Wxyz);
    let ok = convert(Representation::Matrix, to, &m, &ConvertOptions::default()).unwrap();
    for i in 0..n {
        let r = Rotation::from_matrix(
            &[
                [m[9 * i], m[9 * i + 1], m[9 * i + 2]],
                [m[9 * i + 3], m[9 * i + 4], m[9 * i + 5]],
                [m[9 * i + 6], m[9 * i + 7], m[9 * i + 8]],
            ],
            MatrixOptions::default(),
        )
        .unwrap();
        assert_eq!(bits(&ok.data[4 * i..4 * i + 4]), bits(&r.quaternion().to_wxyz()), "item {i}");
    }
    for (bad, code) in [
        (f64::NAN, ErrorCode::NonFiniteInput),
        (2.0, ErrorCode::NotARotation),
        (1e300, ErrorCode::NotARotation),
    ] {
        let mut m2 = m.clone();
        m2[9 * 300 + 4] = bad;
        m2[9 * 400 + 1] = bad;
        let e = convert(Representation::Matrix, to, &m2, &ConvertOptions::default()).unwrap_err();
        assert_eq!(e.code, code);
        assert!(e.message.starts_with("item 300: "), "{}", e.message);
        assert_eq!(e.field.as_deref(), Some("data"));
    }
    // a reflection
    let mut m3 = m.clone();
    for k in 0..3 {
        m3[9 * 7 + 6 + k] = -m3[9 * 7 + 6 + k];
    }
    let e = convert(Representation::Matrix, to, &m3, &ConvertOptions::default()).unwrap_err();
    assert!(e.message.starts_with("item 7: ") && e.message.contains("det"), "{}", e.message);
    // orthonormalize, per item through the SVD path
    let opts = ConvertOptions {
        matrix: MatrixOptions { orthonormalize: true, ..Default::default() },
        ..Default::default()
    };
    let orth = convert(Representation::Matrix, to, &m, &opts).unwrap();
    let r = item::from_item(Representation::Matrix, &m[9 * 5..9 * 6], &opts).unwrap();
    assert_eq!(bits(&orth.data[20..24]), bits(&r.quaternion().to_wxyz()));
}

#[test]
fn half_turns_stay_exact() {
    // 10,000 matrices within 1e-9 of a half turn about random axes: Shepperd's selected
    // candidate, not a copysign, so w ≥ 0 and the axis is right to rounding.
    let mut s = 3;
    let n = 10_000;
    let mut m = Vec::with_capacity(9 * n);
    let mut axes = Vec::new();
    for _ in 0..n {
        let a = [lcg(&mut s), lcg(&mut s), lcg(&mut s)];
        let angle = std::f64::consts::PI - 1e-9 * lcg(&mut s).abs();
        let r = Rotation::from_axis_angle(a, angle).unwrap();
        axes.push(r);
        for row in r.to_matrix() {
            m.extend_from_slice(&row);
        }
    }
    let q = convert(
        Representation::Matrix,
        Representation::Quaternion(Layout::Wxyz),
        &m,
        &ConvertOptions::default(),
    )
    .unwrap();
    for (i, r) in axes.iter().enumerate() {
        let e = r.quaternion().canonical().to_wxyz();
        let g = &q.data[4 * i..4 * i + 4];
        let d = (0..4).map(|k| (g[k] - e[k]).abs()).fold(0.0, f64::max);
        assert!(d < 1e-15, "item {i}: {g:?} vs {e:?}");
    }
}

#[test]
fn rotate_and_compose_match_the_single_operations_with_broadcast() {
    let n = 2 * CHUNK + 3;
    let qs = quaternions(n);
    let mut s = 11;
    let mut vs: Vec<f64> = (0..3 * n).map(|_| lcg(&mut s)).collect();
    vs[3 * 10..3 * 11].copy_from_slice(&[0.0, -0.0, 0.0]);
    vs[3 * 11..3 * 12].copy_from_slice(&[1e300, -1e300, 1e-310]);
    let got = rotate_vectors(&qs, Layout::Wxyz, &vs).unwrap();
    for i in 0..n {
        let r = item::rotate_item(
            Layout::Wxyz.read(qs[4 * i..4 * i + 4].try_into().unwrap()),
            &vs[3 * i..3 * i + 3],
        );
        assert_eq!(bits(&got[3 * i..3 * i + 3]), bits(&r.unwrap()), "item {i}");
    }
    let one = rotate_vectors(&qs[..4], Layout::Xyzw, &vs).unwrap();
    let q0 = Layout::Xyzw.read(qs[..4].try_into().unwrap());
    assert_eq!(bits(&one[30..33]), bits(&item::rotate_item(q0, &vs[30..33]).unwrap()));
    let c = compose(&qs, &qs[4..8], Layout::Wxyz).unwrap();
    let b = Quaternion::from_wxyz(qs[4], qs[5], qs[6], qs[7]);
    for i in 0..n {
        let a = Quaternion::from_wxyz(qs[4 * i], qs[4 * i + 1], qs[4 * i + 2], qs[4 * i + 3]);
        assert_eq!(bits(&c[4 * i..4 * i + 4]), bits(&a.mul(b).unwrap().to_wxyz()), "item {i}");
    }
    let e = compose(&qs[..8], &qs[..12], Layout::Wxyz).unwrap_err();
    assert_eq!(e.code, ErrorCode::ShapeMismatch);
    let mut bad = qs.clone();
    bad[4 * 9] = f64::INFINITY;
    let e = rotate_vectors(&bad, Layout::Wxyz, &vs).unwrap_err();
    assert_eq!((e.code, e.field.as_deref()), (ErrorCode::InvalidQuaternion, Some("quaternions")));
    assert!(e.message.starts_with("item 9: "));
}

#[test]
fn large_batches_split_across_cores_with_the_same_answer() {
    // Large enough that both directions stream their output (≥ STREAM_MIN_BYTES), in pieces.
    let n = 4 * PAR_MIN_ITEMS + 3 * CHUNK + 1;
    assert!(4 * 8 * n >= STREAM_MIN_BYTES);
    let qs = quaternions(n);
    let to = Representation::Matrix;
    let from = Representation::Quaternion(Layout::Wxyz);
    let opts = ConvertOptions::default();
    let par = convert(from, to, &qs, &opts).unwrap();
    let mut seq = vec![0.0; 9 * n];
    convert_into(from, to, &qs, &mut seq, &opts, false).unwrap();
    assert_eq!(bits(&par.data), bits(&seq));
    assert_eq!(bits(&par.data), bits(&one_by_one(from, to, &qs).unwrap()));
    let back = convert(to, from, &par.data, &opts).unwrap();
    assert_eq!(bits(&back.data), bits(&one_by_one(to, from, &par.data).unwrap()));
    let mut m = par.data.clone();
    m[9 * (n - 5)] = f64::NAN;
    m[9 * (n / 2)] = 7.0;
    let e = convert(to, from, &m, &opts).unwrap_err();
    assert!(e.message.starts_with(&format!("item {}: ", n / 2)), "{}", e.message);
}

/// Every item through the scalar code, as `expected` for `convert(from, to, data)`.
fn one_by_one(from: Representation, to: Representation, data: &[f64]) -> Result<Vec<f64>> {
    one_by_one_with(from, to, data, &ConvertOptions::default())
}

fn one_by_one_with(
    from: Representation,
    to: Representation,
    data: &[f64],
    opts: &ConvertOptions,
) -> Result<Vec<f64>> {
    let (wi, wo) = (from.width(), to.width());
    let mut out = vec![0.0; data.len() / wi * wo];
    for (i, (c, o)) in data.chunks_exact(wi).zip(out.chunks_exact_mut(wo)).enumerate() {
        item::convert_item(from, to, c, opts, o).map_err(|e| item_error(i, e, "data"))?;
    }
    Ok(out)
}

/// `convert` at `level` (capped at the detected one), on the calling thread.
fn at_level(
    level: SimdLevel,
    from: Representation,
    to: Representation,
    data: &[f64],
) -> Result<Vec<f64>> {
    let mut out = vec![0.0; data.len() / from.width() * to.width()];
    convert_into_at(level, from, to, data, &mut out, &ConvertOptions::default(), false)?;
    Ok(out)
}

/// `convert` on the four-lane AVX2 paths even where the CPU has AVX-512, and on the portable
/// path: both must give what the detected level gives.
fn four_lanes(from: Representation, to: Representation, data: &[f64]) -> Result<Vec<f64>> {
    let portable = at_level(SimdLevel::Portable, from, to, data);
    let avx2 = at_level(SimdLevel::Avx2, from, to, data);
    assert_eq!(
        portable.as_ref().map(|v| bits(v)),
        avx2.as_ref().map(|v| bits(v)),
        "{from:?} → {to:?}"
    );
    avx2
}

#[test]
fn fused_paths_agree_in_every_lane_and_tail() {
    // Shepperd's ties and half turns about the coordinate axes and diagonals, matrices just
    // inside and just outside the tolerance, and random rotations, in every lane position.
    let mut m: Vec<[f64; 9]> = vec![
        [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0],
        [-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0],
        [-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0],
        [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        [1.0 + 0.9e-6, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        [1.0 + 0.6e-6, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
    ];
    let mut s = 5;
    for i in 0..40 {
        let a = [lcg(&mut s), lcg(&mut s), lcg(&mut s)];
        let angle = if i % 2 == 0 { std::f64::consts::PI } else { 3.0 * lcg(&mut s) };
        let r = Rotation::from_axis_angle(a, angle).unwrap().to_matrix();
        m.push(std::array::from_fn(|k| r[k / 3][k % 3]));
    }
    let flat: Vec<f64> = m.iter().flatten().copied().collect();
    let qs = quaternions(57);
    for layout in [Layout::Wxyz, Layout::Xyzw] {
        let q = Representation::Quaternion(layout);
        for n in [1, 2, 3, 4, 5, 7, 8, 9, m.len()] {
            for (from, to, data) in [
                (Representation::Matrix, q, &flat[..9 * n]),
                (q, Representation::Matrix, &qs[..4 * n]),
                (q, Representation::Quaternion(Layout::Xyzw), &qs[..4 * n]),
            ] {
                let got = convert(from, to, data, &ConvertOptions::default());
                match one_by_one(from, to, data) {
                    Ok(e) => assert_eq!(bits(&got.unwrap().data), bits(&e), "{from:?} → {to:?}"),
                    Err(e) => assert_eq!(got.unwrap_err(), e, "{from:?} → {to:?}, n = {n}"),
                }
                assert_eq!(
                    four_lanes(from, to, data),
                    one_by_one(from, to, data),
                    "{from:?} → {to:?}"
                );
            }
        }
        // a bad item in each lane of a group, and in the tail: the first bad one is named
        for bad in 0..9 {
            let mut d = flat[..9 * 9].to_vec();
            d[9 * bad + 3] = f64::NAN;
            d[9 * 8 + 3] = 5.0;
            let e = convert(Representation::Matrix, q, &d, &ConvertOptions::default());
            assert_eq!(e.unwrap_err(), one_by_one(Representation::Matrix, q, &d).unwrap_err());
            assert_eq!(
                four_lanes(Representation::Matrix, q, &d).unwrap_err(),
                one_by_one(Representation::Matrix, q, &d).unwrap_err()
            );
        }
    }
}

#[test]
fn fused_rotate_agrees_in_every_lane_tail_and_broadcast() {
    let n = 23;
    let qs = quaternions(n);
    let mut s = 13;
    let mut vs: Vec<f64> = (0..3 * n).map(|_| lcg(&mut s)).collect();
    // the edges of the one-step scaling, a zero vector and an overflow
    let edges = [
        [2f64.powi(-1000), 0.0, 0.0],
        [2f64.powi(-1000) * 0.75, 0.0, 0.0],
        [0.0, 2f64.powi(1000) * 1.9, 1.0],
        [0.0, 0.0, 2f64.powi(1001)],
        [0.0, -0.0, 0.0],
        [1e308, 1e308, 1e308],
        [f64::MIN_POSITIVE / 2.0, 0.0, 1e-300],
    ];
    for (k, e) in edges.iter().enumerate() {
        vs[3 * (2 * k + 1)..3 * (2 * k + 2)].copy_from_slice(e);
    }
    let expect = |q: &[f64], nq: usize, v: &[f64], nv: usize, m: usize| -> Vec<u64> {
        (0..m)
            .flat_map(|i| {
                let c = operand(q, 4, nq, i);
                let r = item::rotate_item(
                    Layout::Wxyz.read(c.try_into().unwrap()),
                    operand(v, 3, nv, i),
                );
                r.unwrap()
            })
            .map(f64::to_bits)
            .collect()
    };
    for m in 1..=n {
        let got = rotate_vectors(&qs[..4 * m], Layout::Wxyz, &vs[..3 * m]).unwrap();
        assert_eq!(bits(&got), expect(&qs, m, &vs, m, m), "m = {m}");
        let got = rotate_vectors(&qs[..4 * m], Layout::Wxyz, &vs[..3]).unwrap();
        assert_eq!(bits(&got), expect(&qs, m, &vs, 1, m), "m = {m}, one vector");
        let got = rotate_vectors(&qs[4..8], Layout::Wxyz, &vs[..3 * m]).unwrap();
        assert_eq!(bits(&got), expect(&qs[4..8], 1, &vs, m, m), "m = {m}, one quaternion");
    }
}

#[test]
fn fused_euler_agrees_in_every_sequence_lane_and_tail() {
    // Random rotations, the quaternions of exact and near gimbal lock of each sequence (the
    // singular set differs per sequence, so every sequence sees locked and exactly singular
    // lanes), the coordinate half turns, and unnormalised and extreme-magnitude inputs.
    let mut base: Vec<[f64; 4]> =
        quaternions(41).chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
    base.extend([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    base.extend([[0.5, 0.5, 0.5, 0.5], [0.5, -0.5, 0.5, -0.5], [3.0, 0.0, 4.0, 0.0]]);
    let mut s = 11;
    for seq in EulerSequence::all() {
        let lock =
            if seq.is_proper() { [0.0, std::f64::consts::PI] } else { [FRAC_PI_2, -FRAC_PI_2] };
        for middle in lock {
            for eps in [0.0, 1e-9, -3e-8, 2e-7] {
                let a = [3.0 * lcg(&mut s), middle + eps, 3.0 * lcg(&mut s)];
                let q = Rotation::from_euler(seq, a).unwrap().quaternion();
                base.push([q.w, q.x, q.y, q.z]);
            }
        }
    }
    let flat: Vec<f64> = base.iter().flatten().copied().collect();
    let matrices: Vec<f64> = base
        .iter()
        .filter_map(|q| Rotation::new(Quaternion::from_wxyz(q[0], q[1], q[2], q[3])).ok())
        .flat_map(|r| r.to_matrix().into_iter().flatten())
        .collect();
    for seq in EulerSequence::all() {
        let to = Representation::Euler(seq);
        for degrees in [false, true] {
            let opts = ConvertOptions { degrees, ..Default::default() };
            for (from, data) in [
                (Representation::Quaternion(Layout::Wxyz), &flat[..]),
                (Representation::Quaternion(Layout::Xyzw), &flat[..]),
                (Representation::Matrix, &matrices[..]),
            ] {
                let (wi, wo) = (from.width(), to.width());
                let n = data.len() / wi;
                let mut expected = vec![0.0; n * wo];
                let mut locks = vec![];
                for i in 0..n {
                    let (c, o) = (&data[wi * i..wi * i + wi], &mut expected[wo * i..wo * i + wo]);
                    if item::convert_item(from, to, c, &opts, o).unwrap() {
                        locks.push(i);
                    }
                }
                assert!(locks.len() >= 8, "{seq}: only {} items in gimbal lock", locks.len());
                // every lane position and a tail: the batch shifted by 0..4 items
                for skip in 0..4 {
                    let got = convert(from, to, &data[wi * skip..], &opts).unwrap();
                    let want_locks: Vec<usize> =
                        locks.iter().filter(|&&i| i >= skip).map(|i| i - skip).collect();
                    assert_eq!(bits(&got.data), bits(&expected[wo * skip..]), "{from:?} → {seq}");
                    assert_eq!(got.gimbal_lock, want_locks, "{from:?} → {seq}, skip {skip}");
                    // `convert` takes eight lanes where the CPU has AVX-512: the four-lane
                    // path must agree too.
                    for level in [SimdLevel::Portable, SimdLevel::Avx2] {
                        let input = &data[wi * skip..];
                        let mut out = vec![0.0; input.len() / wi * wo];
                        let l = convert_into_at(level, from, to, input, &mut out, &opts, false)
                            .unwrap();
                        assert_eq!(bits(&out), bits(&expected[wo * skip..]), "{level:?} {seq}");
                        assert_eq!(l, want_locks, "{level:?} {from:?} → {seq}, skip {skip}");
                    }
                }
            }
        }
    }
}

/// The eight-lane matrix → quaternion loop with and without non-temporal stores, into outputs
/// at every offset from a 64-byte line (the streamed lines are spliced by that offset), with
/// bad and slow lanes at the ends of groups and in the last one.
#[cfg(target_arch = "x86_64")]
#[test]
fn streamed_matrix_to_quaternion_agrees_at_every_alignment() {
    // Where the CPU lacks AVX-512 this runs the detected level; tests/simd_levels.rs reports
    // the eight-lane trials there as ignored.
    let mut s = 11;
    let n = 8 * 6 + 5;
    let mut m: Vec<f64> = Vec::with_capacity(9 * n);
    for i in 0..n {
        let a = [lcg(&mut s), lcg(&mut s), lcg(&mut s)];
        let angle = if i % 3 == 0 { std::f64::consts::PI } else { 3.0 * lcg(&mut s) };
        let r = Rotation::from_axis_angle(a, angle).unwrap().to_matrix();
        m.extend(r.iter().flatten());
    }
    // A half turn whose quaternion has a subnormal component, and a matrix near the edge of
    // the tolerance.
    m[9 * 7..9 * 8].copy_from_slice(&[1.0, 0.0, 0.0, 0.0, -1.0, -1e-310, 0.0, 1e-310, -1.0]);
    m[9 * 15 + 4] *= 1.0 + 0.4e-6;
    // Under a tolerance of 1000, 10 R is accepted, and its candidate (max 31) is left to the
    // scalar code's scaled route: slow lanes in a valid batch, at the end of a group and in
    // the last one.
    let loose = ConvertOptions {
        matrix: MatrixOptions { tolerance: 1e3, ..MatrixOptions::default() },
        ..ConvertOptions::default()
    };
    let mut m_loose = m.clone();
    for i in [3, 8 * 2 + 7, 8 * 5 + 1] {
        m_loose[9 * i..9 * i + 9]
            .copy_from_slice(&[10.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 10.0]);
    }
    let opts = ConvertOptions::default();
    let mut buf = vec![0.0; 4 * n + 8];
    for layout in [Layout::Wxyz, Layout::Xyzw] {
        let q = Representation::Quaternion(layout);
        let expected = one_by_one(Representation::Matrix, q, &m).unwrap();
        for skew in 0..8 {
            for stream in [false, true] {
                for len in [n, 8 * 6, 8, 7] {
                    let out = &mut buf[skew..skew + 4 * len];
                    out.fill(f64::NAN);
                    let input = &m[..9 * len];
                    convert_with(
                        SimdLevel::Avx512,
                        Some(stream),
                        Representation::Matrix,
                        q,
                        input,
                        out,
                        &opts,
                        false,
                    )
                    .unwrap();
                    assert_eq!(
                        bits(out),
                        bits(&expected[..4 * len]),
                        "{layout:?}, skew {skew}, stream {stream}, {len} items"
                    );
                }
                let expected = one_by_one_with(Representation::Matrix, q, &m_loose, &loose);
                let out = &mut buf[skew..skew + 4 * n];
                let (mat, l) = (Representation::Matrix, &loose);
                convert_with(SimdLevel::Avx512, Some(stream), mat, q, &m_loose, out, l, false)
                    .unwrap();
                assert_eq!(bits(out), bits(&expected.unwrap()), "loose, skew {skew}, {stream}");
                // the first bad item is named, wherever it is
                for bad in [7, 8 * 5 + 7, 8 * 5 + 3] {
                    let mut d = m.clone();
                    d[9 * bad + 3] = f64::NAN;
                    let out = &mut buf[skew..skew + 4 * n];
                    let e = convert_with(
                        SimdLevel::Avx512,
                        Some(stream),
                        Representation::Matrix,
                        q,
                        &d,
                        out,
                        &opts,
                        false,
                    );
                    assert_eq!(
                        e.unwrap_err(),
                        one_by_one(Representation::Matrix, q, &d).unwrap_err()
                    );
                }
            }
        }
    }
}

/// Quaternion → matrix with non-temporal stores (eight items per block of 72 numbers) into
/// outputs at every offset from a 64-byte line, with a bad item at the end of a block, inside
/// one and in the tail.
#[cfg(target_arch = "x86_64")]
#[test]
fn streamed_quaternion_to_matrix_agrees_at_every_alignment() {
    // Where the CPU lacks AVX-512 this runs the detected level; tests/simd_levels.rs reports
    // the eight-lane trials there as ignored.
    let n = 8 * 5 + 3;
    let mut qs = quaternions(n);
    // valid, but left to the scalar code (max|qᵢ| ≥ 2^1023 takes two scaling steps)
    for i in [5, 8 * 2 + 7, 8 * 4] {
        qs[4 * i..4 * i + 4].copy_from_slice(&[1.7e308, -1e308, 3.0, 0.0]);
    }
    let opts = ConvertOptions::default();
    let mut buf = vec![0.0; 9 * n + 8];
    for layout in [Layout::Wxyz, Layout::Xyzw] {
        let q = Representation::Quaternion(layout);
        let expected = one_by_one(q, Representation::Matrix, &qs).unwrap();
        for skew in 0..8 {
            for len in [n, 8 * 5, 8, 7] {
                let out = &mut buf[skew..skew + 9 * len];
                out.fill(f64::NAN);
                let input = &qs[..4 * len];
                let m = Representation::Matrix;
                convert_with(SimdLevel::Avx512, Some(true), q, m, input, out, &opts, false)
                    .unwrap();
                assert_eq!(bits(out), bits(&expected[..9 * len]), "{layout:?}, skew {skew}, {len}");
            }
            for bad in [7, 8 * 3 + 2, 8 * 5 + 1] {
                let mut d = qs.clone();
                d[4 * bad..4 * bad + 4].fill(0.0);
                let out = &mut buf[skew..skew + 9 * n];
                let m = Representation::Matrix;
                let e = convert_with(SimdLevel::Avx512, Some(true), q, m, &d, out, &opts, false);
                assert_eq!(e.unwrap_err(), one_by_one(q, m, &d).unwrap_err());
            }
        }
    }
}

/// A half turn whose w is a subnormal that the normalisation rounds to zero: the canonical
/// sign must then come from x (the first non-zero of the unit quaternion), on every path.
#[test]
fn canonical_sign_survives_a_component_rounded_to_zero() {
    let r = [-0.28, -0.96, 5e-324, -0.96, 0.28, 0.0, 0.0, 0.0, -1.0];
    let m = Representation::Matrix;
    let q = Representation::Quaternion(Layout::Wxyz);
    let one = one_by_one(m, q, &r).unwrap();
    assert_eq!(one[0].to_bits(), 0, "w rounds to +0: {one:?}");
    assert!(one[1] > 0.0, "the first non-zero is positive: {one:?}");
    let data: Vec<f64> = r.iter().copied().cycle().take(9 * 19).collect();
    let want = one_by_one(m, q, &data).unwrap();
    assert_eq!(bits(&convert(m, q, &data, &ConvertOptions::default()).unwrap().data), bits(&want));
    assert_eq!(bits(&four_lanes(m, q, &data).unwrap()), bits(&want));
}

/// The levels a CPU runs are those up to the one it has: the portable code everywhere, the
/// detected level itself, nothing above it. (core/tests/simd_levels.rs skips a level this says
/// is not available, so a wrong answer here would silently skip every SIMD check.)
#[test]
fn the_available_levels_are_those_up_to_the_detected_one() {
    let top = SimdLevel::detected();
    assert!(SimdLevel::Portable.is_available());
    assert!(top.is_available());
    for level in SimdLevel::ALL {
        assert_eq!(level.is_available(), level <= top, "{level:?} on a {top:?} CPU");
    }
    if top < SimdLevel::Avx512 {
        assert!(!SimdLevel::Avx512.is_available(), "AVX-512 on a {top:?} CPU");
    }
}

/// A bad item is named by its index in the whole batch, whichever chunk of 256 and whichever
/// level's path it falls in (the SoA path numbers its chunks' items from the chunk's start).
#[test]
fn a_bad_item_is_named_by_its_index_in_the_whole_batch() {
    let wxyz = Representation::Quaternion(Layout::Wxyz);
    let seq: crate::EulerSequence = "ZYX".parse().unwrap();
    let n = 3 * CHUNK + 5;
    for bad in [0, CHUNK - 1, CHUNK, 2 * CHUNK + 7, n - 1] {
        let mut q: Vec<f64> = [0.5, -0.5, 0.5, 0.5].repeat(n);
        q[4 * bad..4 * bad + 4].fill(0.0);
        for to in [
            wxyz,
            Representation::Matrix,
            Representation::RotationVector,
            Representation::Euler(seq),
        ] {
            for level in SimdLevel::ALL.into_iter().filter(|l| l.is_available()) {
                let mut out = vec![0.0; n * to.width()];
                let e = convert_into_at(
                    level,
                    wxyz,
                    to,
                    &q,
                    &mut out,
                    &ConvertOptions::default(),
                    false,
                )
                .unwrap_err();
                assert_eq!(
                    e.item,
                    Some(bad),
                    "{level:?}, quaternion → {to:?}, zero item {bad}: {e:?}"
                );
            }
        }
    }
}

/// `tolerance` is a finite number above 0: 0, a negative, infinity and NaN are refused before
/// anything is converted.
#[test]
fn convert_refuses_a_tolerance_that_is_not_finite_and_positive() {
    let m = Representation::Matrix;
    let data = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    for tolerance in [0.0, -0.0, -1e-9, f64::INFINITY, f64::NAN] {
        let mut opts = ConvertOptions::default();
        opts.matrix.tolerance = tolerance;
        let e = convert(m, Representation::Quaternion(Layout::Wxyz), &data, &opts).unwrap_err();
        assert_eq!(
            (e.code, e.field.as_deref()),
            (ErrorCode::MalformedRequest, Some("tolerance")),
            "{tolerance}"
        );
    }
    let mut opts = ConvertOptions::default();
    opts.matrix.tolerance = 1e-300;
    assert!(convert(m, Representation::Quaternion(Layout::Wxyz), &data, &opts).is_ok());
}
