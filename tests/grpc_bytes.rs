//! The bytes form of the gRPC batch arrays (`data_le`, …) against the packed-double form, bit
//! for bit, through a real server and the generated tonic client; and its two refusals.

use std::net::SocketAddr;

use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tokio_stream::StreamExt;
use tonic::Code;
use tonic::transport::Channel;
use tonic_types::StatusExt;

use versor::grpc::pb::versor_service_client::VersorServiceClient;
use versor::grpc::{GrpcConfig, pb};

type ServerResult = Result<(), Box<dyn std::error::Error + Send + Sync>>;

async fn start() -> (SocketAddr, oneshot::Sender<()>, tokio::task::JoinHandle<ServerResult>) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (tx, rx) = oneshot::channel::<()>();
    let task = tokio::spawn(versor::grpc::serve(listener, GrpcConfig::default(), async {
        let _ = rx.await;
    }));
    (addr, tx, task)
}

async fn client(addr: SocketAddr) -> VersorServiceClient<Channel> {
    let ch = Channel::from_shared(format!("http://{addr}")).unwrap().connect().await.unwrap();
    VersorServiceClient::new(ch)
}

fn le(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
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
    let (addr, stop, task) = start().await;
    let mut c = client(addr).await;
    // 20,000 items: above the size at which work moves to the blocking pool.
    let q = quaternions(20_000);
    let convert = |data: Vec<f64>, data_le: Vec<u8>| pb::ConvertRequest {
        from: pb::Representation::Quaternion.into(),
        to: pb::Representation::Euler.into(),
        seq: Some("ZYX".into()),
        data,
        data_le,
        ..Default::default()
    };
    let packed = c.convert(convert(q.clone(), vec![])).await.unwrap().into_inner();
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
            convert(q[..400].to_vec(), vec![])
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
    let _ = stop.send(());
    task.await.unwrap().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn both_forms_or_a_ragged_byte_length_is_malformed_request() {
    let (addr, stop, task) = start().await;
    let mut c = client(addr).await;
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
        (pb::ComposeRequest { a: one.to_vec(), b_le: vec![0; 31], ..Default::default() }, "b_le"),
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
    let _ = stop.send(());
    task.await.unwrap().unwrap();
}
