//! The bytes form of the gRPC batch arrays (`data_le`, …) against the packed-double form, bit
//! for bit, through a real server and the generated tonic client; and its two refusals.

use crate::common::Server;
use tokio_stream::StreamExt;
use tonic::Code;
use tonic_types::StatusExt;

use versor::grpc::{GrpcConfig, pb};

fn le(v: &[f64]) -> bytes::Bytes {
    v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>().into()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Unnormalised quaternions, some of them far from unit, in a fixed pseudo-random order.
fn quaternions(n: usize) -> Vec<f64> {
    (0..4 * n).map(|i| ((i * 7919) % 2003) as f64 / 500.0 - 2.0).collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bytes_and_packed_doubles_give_the_same_bits() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut c = server.client().await;
    // 20,000 items: above the size at which work moves to the blocking pool.
    let q = quaternions(20_000);
    let convert = |data: Vec<f64>, data_le: bytes::Bytes| pb::ConvertRequest {
        from: pb::Representation::Quaternion.into(),
        to: pb::Representation::Euler.into(),
        seq: Some("ZYX".into()),
        data,
        data_le,
        ..Default::default()
    };
    let packed = c.convert(convert(q.clone(), bytes::Bytes::new())).await.unwrap().into_inner();
    let bytes = c.convert(convert(vec![], le(&q))).await.unwrap().into_inner();
    assert!(bytes.data.is_empty(), "a bytes request is answered in bytes");
    assert!(packed.data_le.is_empty());
    assert_eq!(bytes.data_le, le(&packed.data));
    assert_eq!(bytes.gimbal_lock, packed.gimbal_lock);

    let v: Vec<f64> = (0..60_000).map(|i| f64::from(i % 11) - 5.0).collect();
    let packed = c
        .rotate_vectors(pb::RotateVectorsRequest {
            quaternions: q.clone(),
            vectors: v.clone(),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    // One array as bytes is enough for a bytes answer; the other may stay packed.
    let bytes = c
        .rotate_vectors(pb::RotateVectorsRequest {
            quaternions: q.clone(),
            vectors_le: le(&v),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(bytes.vectors_le, le(&packed.vectors));

    let b = quaternions(20_000).into_iter().rev().collect::<Vec<_>>();
    let packed = c
        .compose(pb::ComposeRequest { a: q.clone(), b: b.clone(), ..Default::default() })
        .await
        .unwrap()
        .into_inner();
    let bytes = c
        .compose(pb::ComposeRequest { a_le: le(&q), b_le: le(&b), ..Default::default() })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(bytes.quaternions_le, le(&packed.quaternions));
    assert_eq!(bits(&packed.quaternions).len(), q.len());

    // ConvertStream: each chunk in the form it came in.
    let chunk = |bytes: bool| pb::ConvertStreamRequest {
        chunk: Some(if bytes {
            convert(vec![], le(&q[..400]))
        } else {
            convert(q[..400].to_vec(), bytes::Bytes::new())
        }),
    };
    let answers: Vec<_> = c
        .convert_stream(tokio_stream::iter([chunk(false), chunk(true)]))
        .await
        .unwrap()
        .into_inner()
        .collect::<Result<Vec<_>, _>>()
        .await
        .unwrap();
    let (first, second) = (answers[0].chunk.as_ref().unwrap(), answers[1].chunk.as_ref().unwrap());
    assert_eq!(second.data_le, le(&first.data));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn both_forms_or_a_ragged_byte_length_is_malformed_request() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut c = server.client().await;
    let one = [1.0, 0.0, 0.0, 0.0];
    for (req, field) in [
        (
            pb::ComposeRequest {
                a: one.to_vec(),
                a_le: le(&one),
                b: one.to_vec(),
                ..Default::default()
            },
            "a_le",
        ),
        (
            pb::ComposeRequest { a: one.to_vec(), b_le: vec![0; 31].into(), ..Default::default() },
            "b_le",
        ),
    ] {
        let st = c.compose(req).await.expect_err("refused");
        assert_eq!(st.code(), Code::InvalidArgument, "{st:?}");
        assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
        assert_eq!(st.get_details_bad_request().unwrap().field_violations[0].field, field);
    }
    // A length in bytes that is whole f64 but not whole quaternions is the packed form's error.
    let st = c
        .compose(pb::ComposeRequest { a_le: le(&[1.0; 5]), b: one.to_vec(), ..Default::default() })
        .await
        .expect_err("5 numbers");
    assert_eq!(st.get_details_error_info().unwrap().reason, "shape_mismatch");
    server.stop().await;
}

/// Unit quaternions (the rotation operations' input), `n` of them.
fn unit(n: usize) -> Vec<f64> {
    let mut q = quaternions(n);
    for c in q.chunks_exact_mut(4) {
        let norm = c.iter().map(|x| x * x).sum::<f64>().sqrt();
        c.iter_mut().for_each(|x| *x /= norm);
    }
    q
}

/// One call with the packed request and one with its bytes twin: the two answers.
macro_rules! both {
    ($c:expr, $method:ident, $packed:expr, $bytes:expr $(,)?) => {
        (
            $c.$method($packed).await.unwrap().into_inner(),
            $c.$method($bytes).await.unwrap().into_inner(),
        )
    };
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_batch_form_answers_bytes_with_the_bits_of_its_packed_answer() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut c = server.client().await;
    let n = 3_000;
    let (a, b) = (unit(n), unit(n + 1)[4..].to_vec());
    let t: Vec<f64> = (0..n).map(|i| i as f64 / n as f64 * 2.0 - 0.5).collect();
    let w: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();

    let (packed, bytes) = both!(
        c,
        inverse_batch,
        pb::InverseBatchRequest { quaternions: a.clone(), ..Default::default() },
        pb::InverseBatchRequest { quaternions_le: le(&a), ..Default::default() }
    );
    assert!(bytes.quaternions.is_empty() && packed.quaternions_le.is_empty());
    assert_eq!(packed.quaternions.len(), a.len());
    assert_eq!(bytes.quaternions_le, le(&packed.quaternions), "inverse_batch");

    // One array as bytes is enough for a bytes answer.
    let (packed, bytes) = both!(
        c,
        relative_batch,
        pb::RelativeBatchRequest { a: a.clone(), b: b.clone(), ..Default::default() },
        pb::RelativeBatchRequest { a: a.clone(), b_le: le(&b), ..Default::default() }
    );
    assert!(bytes.quaternions.is_empty());
    assert_eq!(bytes.quaternions_le, le(&packed.quaternions), "relative_batch");

    let (packed, bytes) = both!(
        c,
        angular_distance_batch,
        pb::AngularDistanceBatchRequest { a: a.clone(), b: b.clone(), ..Default::default() },
        pb::AngularDistanceBatchRequest { a_le: le(&a), b_le: le(&b), ..Default::default() }
    );
    assert_eq!(packed.angles.len(), n);
    assert_eq!(bytes.angles_le, le(&packed.angles), "angular_distance_batch");

    let (packed, bytes) = both!(
        c,
        magnitude_batch,
        pb::MagnitudeBatchRequest { quaternions: a.clone(), ..Default::default() },
        pb::MagnitudeBatchRequest { quaternions_le: le(&a), ..Default::default() }
    );
    assert_eq!(bytes.angles_le, le(&packed.angles), "magnitude_batch");

    let (packed, bytes) = both!(
        c,
        power_batch,
        pb::PowerBatchRequest { quaternions: a.clone(), t: t.clone(), ..Default::default() },
        pb::PowerBatchRequest { quaternions_le: le(&a), t_le: le(&t), ..Default::default() }
    );
    assert_eq!(bytes.quaternions_le, le(&packed.quaternions), "power_batch");

    let (packed, bytes) = both!(
        c,
        slerp_batch,
        pb::SlerpBatchRequest { q0: a.clone(), q1: b.clone(), t: t.clone(), ..Default::default() },
        pb::SlerpBatchRequest { q0_le: le(&a), q1_le: le(&b), t_le: le(&t), ..Default::default() }
    );
    assert_eq!(bytes.quaternions_le, le(&packed.quaternions), "slerp_batch");

    // `equal` stays booleans; the angles move to bytes.
    let close: Vec<f64> = a.iter().map(|x| x * (1.0 + 1e-9)).collect();
    let (packed, bytes) = both!(
        c,
        approx_equal_batch,
        pb::ApproxEqualBatchRequest { a: a.clone(), b: close.clone(), ..Default::default() },
        pb::ApproxEqualBatchRequest { a_le: le(&a), b_le: le(&close), ..Default::default() }
    );
    assert_eq!(packed.equal.len(), n);
    assert!(packed.equal.iter().all(|e| *e), "a rotation is approximately equal to itself");
    assert_eq!(bytes.equal, packed.equal);
    assert!(bytes.angles.is_empty());
    assert_eq!(bytes.angles_le, le(&packed.angles), "approx_equal_batch");

    let (packed, bytes) = both!(
        c,
        mean_batch,
        pb::MeanBatchRequest { quaternions: a.clone(), weights: w.clone(), ..Default::default() },
        pb::MeanBatchRequest { quaternions_le: le(&a), weights_le: le(&w), ..Default::default() }
    );
    let (p, q) = (packed.quaternion.unwrap(), bytes.quaternion.unwrap());
    assert_eq!(bits(&[p.w, p.x, p.y, p.z]), bits(&[q.w, q.x, q.y, q.z]), "mean_batch");
    assert_eq!(bytes.warnings, packed.warnings);

    // The refusals hold for the new twins too.
    let st = c
        .slerp_batch(pb::SlerpBatchRequest {
            q0: a[..4].to_vec(),
            q1: b[..4].to_vec(),
            t: vec![0.5],
            t_le: le(&[0.5]),
            ..Default::default()
        })
        .await
        .expect_err("both forms of t");
    assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
    assert_eq!(st.get_details_bad_request().unwrap().field_violations[0].field, "t_le");
    server.stop().await;
}
