//! The gRPC front door through a real socket: the server of `versor::grpc::serve` on
//! `127.0.0.1:0`, driven by the generated tonic client, the health client and reflection.

use std::time::Duration;

use crate::common::Server;
use tokio_stream::StreamExt;
use tonic::Code;
use tonic_health::pb::HealthCheckRequest;
use tonic_health::pb::health_check_response::ServingStatus;
use tonic_health::pb::health_client::HealthClient;
use tonic_types::StatusExt;

use versor::grpc::{GrpcConfig, pb};

fn q(w: f64, x: f64, y: f64, z: f64) -> Option<pb::Quaternion> {
    Some(pb::Quaternion { w, x, y, z })
}

fn assert_close(got: &pb::Quaternion, want: [f64; 4]) {
    let got = [got.w, got.x, got.y, got.z];
    let d = got.iter().zip(want).map(|(g, w)| (g - w).abs()).fold(0.0, f64::max);
    assert!(d <= 1e-15, "got {got:?}, want {want:?}, max difference {d:e}");
}

#[tokio::test]
async fn lecture_multiply() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let s3 = 3f64.sqrt();
    let resp = client
        .multiply(pb::MultiplyRequest { a: q(1.0, 1.0, 0.0, 0.0), b: q(2.0, 0.0, -2.0 * s3, 0.0) })
        .await
        .unwrap()
        .into_inner();
    // (1 + i)(2 − 2√3 j) = 2 + 2i − 2√3 j − 2√3 k
    assert_close(&resp.quaternion.unwrap(), [2.0, 2.0, -2.0 * s3, -2.0 * s3]);
    server.stop().await;
}

#[tokio::test]
async fn lecture_from_axis_angle_about_x_by_90_degrees() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let resp = client
        .from_axis_angle(pb::FromAxisAngleRequest {
            axis: Some(pb::Vector3 { x: 1.0, y: 0.0, z: 0.0 }),
            angle: 90.0,
            degrees: Some(true),
        })
        .await
        .unwrap()
        .into_inner();
    assert_close(&resp.quaternion.unwrap(), [h, h, 0.0, 0.0]);
    // The same in radians, the default when `degrees` is absent.
    let resp = client
        .from_axis_angle(pb::FromAxisAngleRequest {
            axis: Some(pb::Vector3 { x: 1.0, y: 0.0, z: 0.0 }),
            angle: std::f64::consts::FRAC_PI_2,
            degrees: None,
        })
        .await
        .unwrap()
        .into_inner();
    assert_close(&resp.quaternion.unwrap(), [h, h, 0.0, 0.0]);
    server.stop().await;
}

#[tokio::test]
async fn zero_quaternion_is_invalid_argument_with_error_info() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let st = client
        .normalize(pb::NormalizeRequest { q: q(0.0, 0.0, 0.0, 0.0) })
        .await
        .expect_err("zero has no direction");
    assert_eq!(st.code(), Code::InvalidArgument, "{st:?}");
    let info = st.get_details_error_info().expect("ErrorInfo");
    assert_eq!(info.reason, "invalid_quaternion");
    assert_eq!(info.domain, "versor");
    let bad = st.get_details_bad_request().expect("BadRequest");
    assert_eq!(bad.field_violations[0].field, "q");
    server.stop().await;
}

#[tokio::test]
async fn absent_required_field_is_malformed_request() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let st = client
        .multiply(pb::MultiplyRequest { a: None, b: q(1.0, 0.0, 0.0, 0.0) })
        .await
        .expect_err("a is required");
    assert_eq!(st.code(), Code::InvalidArgument);
    assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
    assert_eq!(st.get_details_bad_request().unwrap().field_violations[0].field, "a");
    server.stop().await;
}

#[tokio::test]
async fn non_finite_input_is_refused() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let st = client
        .add(pb::AddRequest { a: q(f64::NAN, 0.0, 0.0, 0.0), b: q(1.0, 0.0, 0.0, 0.0) })
        .await
        .expect_err("NaN is refused");
    assert_eq!(st.get_details_error_info().unwrap().reason, "non_finite_input");
    server.stop().await;
}

#[tokio::test]
async fn message_over_the_limit_is_resource_exhausted() {
    let config = GrpcConfig { max_message_bytes: 1024, ..GrpcConfig::default() };
    let server = Server::grpc(config).await;
    let mut client = server.client().await;
    let quaternions = vec![pb::Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }; 100];
    let st = client
        .mean(pb::MeanRequest { quaternions, weights: vec![] })
        .await
        .expect_err("4 KiB is over 1 KiB");
    assert_eq!(st.code(), Code::ResourceExhausted, "{st:?}");
    assert_eq!(st.get_details_error_info().unwrap().reason, "batch_too_large");
    server.stop().await;
}

#[tokio::test]
async fn convert_packed_doubles_both_ways() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // 90° about x, then the identity, as matrices → quaternions in xyzw order.
    let data = vec![
        1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0, //
        1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let resp = client
        .convert(pb::ConvertRequest {
            from: pb::Representation::Matrix.into(),
            to: pb::Representation::Quaternion.into(),
            data,
            to_layout: Some(pb::Layout::Xyzw.into()),
            ..Default::default()
        })
        .await
        .unwrap()
        .into_inner();
    let want = [h, 0.0, 0.0, h, 0.0, 0.0, 0.0, 1.0];
    for (g, w) in resp.data.iter().zip(want) {
        assert!((g - w).abs() <= 1e-15, "got {:?}, want {want:?}", resp.data);
    }
    assert_eq!(resp.data.len(), 8);
    assert!(resp.gimbal_lock.is_empty());
    server.stop().await;
}

#[tokio::test]
async fn convert_unspecified_representation_is_malformed_request() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let st = client.convert(pb::ConvertRequest::default()).await.expect_err("from is required");
    assert_eq!(st.code(), Code::InvalidArgument);
    assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
    assert_eq!(st.get_details_bad_request().unwrap().field_violations[0].field, "from");
    server.stop().await;
}

#[tokio::test]
async fn large_batches_go_through_the_blocking_pool_with_the_same_answer() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    // 40,000 products (1.25 MiB): above the blocking threshold and the parallel threshold.
    let n = 40_000;
    let a: Vec<f64> = (0..4 * n).map(|i| f64::from(i % 7) - 3.0).collect();
    let b = vec![0.0, 1.0, 0.0, 0.0];
    let resp = client
        .compose(pb::ComposeRequest { a: a.clone(), b: b.clone(), ..Default::default() })
        .await
        .unwrap()
        .into_inner();
    let want = versor::ops::compose(
        versor::ops::ComposeRequest { a, b, layout: Default::default() },
        &mut versor::ops::Call::new(&versor::ops::Limits::default()),
    )
    .unwrap();
    assert_eq!(resp.quaternions, want.quaternions);
    let st = client
        .rotate_vectors(pb::RotateVectorsRequest {
            quaternions: vec![1.0, 0.0, 0.0, 0.0, 0.0],
            vectors: vec![1.0, 2.0, 3.0],
            ..Default::default()
        })
        .await
        .expect_err("5 numbers are not whole quaternions");
    assert_eq!(st.get_details_error_info().unwrap().reason, "shape_mismatch");
    server.stop().await;
}

fn matrices_to_quaternions(data: Vec<f64>) -> pb::ConvertStreamRequest {
    pb::ConvertStreamRequest {
        chunk: Some(pb::ConvertRequest {
            from: pb::Representation::Matrix.into(),
            to: pb::Representation::Quaternion.into(),
            data,
            ..Default::default()
        }),
    }
}

/// Rotations about z by `k` degrees, k in `range`, as row-major matrices.
fn z_matrices(range: std::ops::Range<u32>) -> Vec<f64> {
    range
        .flat_map(|k| {
            let (s, c) = f64::from(k).to_radians().sin_cos();
            [c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]
        })
        .collect()
}

#[tokio::test]
async fn convert_stream_answers_each_chunk_in_order_as_convert_does() {
    // Each chunk (1,000 matrices, 72 KB) is under the 100 KB message limit; the stream is not.
    let config = GrpcConfig { max_message_bytes: 100_000, ..GrpcConfig::default() };
    let server = Server::grpc(config).await;
    let mut client = server.client().await;
    let chunks: Vec<Vec<f64>> = (0..5).map(|c| z_matrices(c * 1000..(c + 1) * 1000)).collect();
    let requests: Vec<_> = chunks.iter().cloned().map(matrices_to_quaternions).collect();
    let mut answers =
        client.convert_stream(tokio_stream::iter(requests)).await.unwrap().into_inner();
    for (i, data) in chunks.into_iter().enumerate() {
        let got = answers.next().await.unwrap().unwrap().chunk.unwrap();
        let want = client
            .convert(matrices_to_quaternions(data).chunk.unwrap())
            .await
            .unwrap()
            .into_inner();
        assert_eq!(got.data.len(), 4000, "chunk {i}");
        assert_eq!(got, want, "chunk {i}");
    }
    assert!(answers.next().await.is_none(), "one answer per chunk");
    server.stop().await;
}

#[tokio::test]
async fn convert_stream_error_names_the_chunk_and_item_and_ends_the_stream() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let mut bad = z_matrices(0..10);
    bad[7 * 9] = 2.0; // item 7 of chunk 1 is not orthogonal
    let requests = vec![
        matrices_to_quaternions(z_matrices(0..10)),
        matrices_to_quaternions(bad),
        matrices_to_quaternions(z_matrices(0..10)),
    ];
    let mut answers =
        client.convert_stream(tokio_stream::iter(requests)).await.unwrap().into_inner();
    assert_eq!(answers.next().await.unwrap().unwrap().chunk.unwrap().data.len(), 40);
    let st = answers.next().await.unwrap().expect_err("chunk 1 fails");
    assert_eq!(st.code(), Code::InvalidArgument, "{st:?}");
    let info = st.get_details_error_info().unwrap();
    assert_eq!(info.reason, "not_a_rotation");
    assert_eq!(info.metadata.get("chunk").map(String::as_str), Some("1"));
    assert_eq!(info.metadata.get("item").map(String::as_str), Some("7"));
    assert!(st.message().contains("chunk 1: item 7:"), "{}", st.message());
    assert!(answers.next().await.is_none(), "the error ends the stream");

    // A chunk without its ConvertRequest, or with no representations, is malformed_request.
    let requests = vec![pb::ConvertStreamRequest { chunk: None }];
    let mut answers =
        client.convert_stream(tokio_stream::iter(requests)).await.unwrap().into_inner();
    let st = answers.next().await.unwrap().expect_err("chunk is required");
    assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
    let requests = vec![pb::ConvertStreamRequest { chunk: Some(pb::ConvertRequest::default()) }];
    let mut answers =
        client.convert_stream(tokio_stream::iter(requests)).await.unwrap().into_inner();
    let st = answers.next().await.unwrap().expect_err("no options are inherited");
    assert_eq!(st.get_details_error_info().unwrap().reason, "malformed_request");
    server.stop().await;
}

#[tokio::test]
async fn convert_stream_chunk_over_the_limit_is_resource_exhausted() {
    let config = GrpcConfig { max_message_bytes: 10_000, ..GrpcConfig::default() };
    let server = Server::grpc(config).await;
    let mut client = server.client().await;
    let requests = vec![
        matrices_to_quaternions(z_matrices(0..10)),
        matrices_to_quaternions(z_matrices(0..200)),
    ];
    let mut answers =
        client.convert_stream(tokio_stream::iter(requests)).await.unwrap().into_inner();
    assert_eq!(answers.next().await.unwrap().unwrap().chunk.unwrap().data.len(), 40);
    let st = answers.next().await.unwrap().expect_err("14 KB is over 10 KB");
    assert_eq!(st.code(), Code::ResourceExhausted, "{st:?}");
    let info = st.get_details_error_info().unwrap();
    assert_eq!(info.reason, "batch_too_large");
    assert_eq!(info.metadata.get("chunk").map(String::as_str), Some("1"));
    server.stop().await;
}

#[tokio::test]
async fn convert_stream_of_nothing_answers_nothing() {
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = server.client().await;
    let none: Vec<pb::ConvertStreamRequest> = vec![];
    let mut answers = client.convert_stream(tokio_stream::iter(none)).await.unwrap().into_inner();
    assert!(answers.next().await.is_none());
    // An empty chunk is a valid conversion of zero items.
    let mut answers = client
        .convert_stream(tokio_stream::iter([matrices_to_quaternions(vec![])]))
        .await
        .unwrap()
        .into_inner();
    assert!(answers.next().await.unwrap().unwrap().chunk.unwrap().data.is_empty());
    assert!(answers.next().await.is_none());
    server.stop().await;
}

#[tokio::test]
async fn health_is_serving_then_not_serving_while_draining() {
    // Long enough that a busy machine still delivers the NOT_SERVING update on the stream
    // before the drain deadline closes its connection.
    let config = GrpcConfig { drain_timeout: Duration::from_secs(1), ..GrpcConfig::default() };
    let mut server = Server::grpc(config).await;
    let mut health = HealthClient::new(server.channel().await);
    for service in ["", "versor.v1.VersorService"] {
        let resp = health
            .check(HealthCheckRequest { service: service.into() })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(resp.status(), ServingStatus::Serving, "service {service:?}");
    }
    let mut watch = health
        .watch(HealthCheckRequest { service: "versor.v1.VersorService".into() })
        .await
        .unwrap()
        .into_inner();
    assert_eq!(watch.next().await.unwrap().unwrap().status(), ServingStatus::Serving);
    // The open Watch stream never ends by itself: the server must still stop, after the drain
    // timeout, and report NOT_SERVING first.
    assert!(server.signal_stop(), "the server was still running");
    let next = tokio::time::timeout(Duration::from_secs(5), watch.next()).await.unwrap();
    assert_eq!(next.unwrap().unwrap().status(), ServingStatus::NotServing);
    server.stop_within(Duration::from_secs(5)).await;
}

#[tokio::test]
async fn reflection_lists_the_services() {
    use tonic_reflection::pb::v1::ServerReflectionRequest;
    use tonic_reflection::pb::v1::server_reflection_client::ServerReflectionClient;
    use tonic_reflection::pb::v1::server_reflection_request::MessageRequest;
    use tonic_reflection::pb::v1::server_reflection_response::MessageResponse;

    let server = Server::grpc(GrpcConfig::default()).await;
    let mut reflection = ServerReflectionClient::new(server.channel().await);
    let request = ServerReflectionRequest {
        host: String::new(),
        message_request: Some(MessageRequest::ListServices(String::new())),
    };
    let mut answers = reflection
        .server_reflection_info(tokio_stream::iter([request]))
        .await
        .unwrap()
        .into_inner();
    let answer = answers.next().await.unwrap().unwrap();
    let Some(MessageResponse::ListServicesResponse(list)) = answer.message_response else {
        panic!("not a list of services: {answer:?}");
    };
    let names: Vec<_> = list.service.into_iter().map(|s| s.name).collect();
    for want in ["versor.v1.VersorService", "grpc.health.v1.Health"] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    server.stop().await;
}

#[test]
fn every_operation_has_its_rpc_with_request_and_response_messages() {
    use prost::Message as _;
    let fds = prost_types::FileDescriptorSet::decode(pb::FILE_DESCRIPTOR_SET).unwrap();
    let file = fds.file.iter().find(|f| f.package() == "versor.v1").expect("versor.v1");
    let service = file.service.iter().find(|s| s.name() == "VersorService").expect("service");
    for op in versor::ops::OPS {
        let rpc = service.method.iter().find(|m| m.name() == op.pascal);
        let rpc = rpc.unwrap_or_else(|| panic!("no RPC {} for op {}", op.pascal, op.name));
        assert_eq!(rpc.input_type(), format!(".versor.v1.{}Request", op.pascal));
        assert_eq!(rpc.output_type(), format!(".versor.v1.{}Response", op.pascal));
    }
    for batch in ["Convert", "ConvertStream", "RotateVectors", "Compose"] {
        assert!(service.method.iter().any(|m| m.name() == batch), "no RPC {batch}");
    }
}

/// One gRPC message frame by hand: the compressed flag, the length, then `payload`.
fn grpc_frame(flag: u8, payload: &[u8]) -> Vec<u8> {
    let mut frame = vec![flag];
    frame.extend_from_slice(&u32::try_from(payload.len()).unwrap().to_be_bytes());
    frame.extend_from_slice(payload);
    frame
}

/// `body` (raw gRPC frames) sent to `path` over `channel`, and the status of the answer: its
/// trailers', or its headers' for a trailers-only answer.
async fn raw_grpc_call(
    channel: &tonic::transport::Channel,
    url: &str,
    path: &str,
    body: Vec<u8>,
) -> tonic::Status {
    use http_body_util::BodyExt as _;
    use tower::ServiceExt as _;
    let request = tonic::codegen::http::Request::builder()
        .method("POST")
        .uri(format!("{url}{path}"))
        .header("content-type", "application/grpc")
        .header("te", "trailers")
        .body(tonic::body::Body::new(http_body_util::Full::new(bytes::Bytes::from(body))))
        .unwrap();
    let resp = channel.clone().oneshot(request).await.unwrap();
    let headers = resp.headers().clone();
    let trailers = resp.into_body().collect().await.unwrap().trailers().cloned();
    tonic::Status::from_header_map(trailers.as_ref().unwrap_or(&headers))
        .unwrap_or_else(|| panic!("{path}: no grpc-status"))
}

/// Every RPC the gRPC port serves, read off the descriptors the services are built from (the
/// service's own, tonic-health's, both of tonic-reflection's), with whether its request is a
/// stream.
fn served_rpcs() -> Vec<(String, bool)> {
    use prost::Message as _;
    let mut rpcs = Vec::new();
    for set in [
        pb::FILE_DESCRIPTOR_SET,
        tonic_health::pb::FILE_DESCRIPTOR_SET,
        tonic_reflection::pb::v1::FILE_DESCRIPTOR_SET,
        tonic_reflection::pb::v1alpha::FILE_DESCRIPTOR_SET,
    ] {
        let fds = prost_types::FileDescriptorSet::decode(set).unwrap();
        for file in &fds.file {
            for service in &file.service {
                for method in &service.method {
                    let path = format!("/{}.{}/{}", file.package(), service.name(), method.name());
                    rpcs.push((path, method.client_streaming()));
                }
            }
        }
    }
    rpcs.sort();
    rpcs.dedup();
    rpcs
}

/// Bytes that are not the message's protobuf, or not gRPC frames, are the client's malformed
/// request: INVALID_ARGUMENT with ErrorInfo `malformed_request`, as every other bad request is,
/// never tonic's INTERNAL (which the error-rate alert counts as versor's fault), on every RPC
/// of the port (Health's too, whose codec is tonic's own), and counted so in the metrics.
/// Reflection, whose server ends its stream without a status on bytes it cannot read, is the one
/// known gap (docs/grpc.md): held to "not INTERNAL".
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bytes_that_are_not_protobuf_are_malformed_requests() {
    use crate::operate::{requests, scrape};
    use std::collections::BTreeMap;

    let server = Server::both(versor::server::ServerConfig::default()).await;
    let channel = server.channel().await;
    let rpcs = served_rpcs();
    let unary = rpcs.iter().filter(|(p, s)| p.starts_with("/versor.v1.") && !s).count();
    assert_eq!(unary, versor::ops::OPS.len(), "every operation's RPC is in the descriptor");
    for path in ["/versor.v1.VersorService/ConvertStream", "/grpc.health.v1.Health/Check"] {
        assert!(rpcs.iter().any(|(p, _)| p == path), "{path} is served");
    }
    // Each kind of bytes tonic cannot read, one per entry of the guard's list.
    let kinds: [(&str, Vec<u8>, bool); 5] = [
        ("a zero tag", grpc_frame(0, &[0x00]), true),
        ("a truncated varint", grpc_frame(0, &[0x08, 0xff]), true),
        ("a frame cut short", grpc_frame(0, &[0x08, 0x01, 0x10])[..7].to_vec(), true),
        ("a compressed flag of 2", grpc_frame(2, &[0x08, 0x01]), true),
        // An empty stream is a stream of no messages; only a unary request needs one.
        ("no message at all", Vec::new(), false),
    ];

    let before = scrape(&server).await;
    let mut sent: BTreeMap<&'static str, f64> = BTreeMap::new();
    for (path, streaming) in &rpcs {
        let reflection = path.starts_with("/grpc.reflection.");
        for (what, body, for_streams) in &kinds {
            if *streaming && !for_streams {
                continue;
            }
            let st = raw_grpc_call(&channel, &server.grpc_url(), path, body.clone()).await;
            *sent.entry(versor::observe::grpc_op(path)).or_default() += 1.0;
            if reflection {
                assert_ne!(st.code(), Code::Internal, "{path}, {what}: {st:?}");
                continue;
            }
            assert_eq!(st.code(), Code::InvalidArgument, "{path}, {what}: {st:?}");
            let info =
                st.get_details_error_info().unwrap_or_else(|| panic!("{path}: no ErrorInfo"));
            assert_eq!(info.reason, "malformed_request", "{path}, {what}");
            assert_eq!(info.domain, versor::grpc::ERROR_DOMAIN, "{path}, {what}");
            assert!(st.message().contains(": the request"), "{path}, {what}: {st:?}");
            if path.ends_with("/ConvertStream") {
                assert_eq!(info.metadata.get("chunk").map(String::as_str), Some("0"), "{what}");
            }
        }
    }

    // Counted as the client's error, never as `internal`: the guard reports a call when its
    // answer's body ends, which may be just after the client has read it, so the scrape is
    // repeated until every call is in (or 10 s have passed).
    let deadline = std::time::Instant::now() + Duration::from_secs(10);
    let after = loop {
        let after = scrape(&server).await;
        let missing: Vec<_> = sent
            .iter()
            .filter(|(op, _)| **op != "reflection")
            .filter(|(op, n)| {
                let count = |t: &str| requests(t, "grpc", op, "malformed_request");
                count(&after) < count(&before) + **n
            })
            .collect();
        if missing.is_empty() {
            break after;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "not counted as malformed_request: {missing:?}"
        );
        tokio::task::yield_now().await;
    };
    for op in sent.keys() {
        let internal = |t: &str| requests(t, "grpc", op, "internal");
        assert_eq!(internal(&after), internal(&before), "{op} counted as internal");
    }
    assert!(sent.contains_key("health") && sent.contains_key("convert_stream"), "{sent:?}");
    server.stop().await;
}
