//! Rotations over time through both doors on real loopback servers: the item limit on every
//! list of integrate and interpolate (a server started with a limit of 4 items), and the
//! transport codes of the new error codes (`out_of_range` is 422 / INVALID_ARGUMENT,
//! `invalid_times` 422 / INVALID_ARGUMENT). The numbers themselves are the corpus's business
//! (vectors/{angular_velocity,quaternion_derivative,integrate,interpolate}.json).

use std::time::Duration;

use crate::common::Server;
use reqwest::StatusCode;
use serde_json::{Value, json};
use tonic::Code;
use tonic_types::StatusExt;
use versor::grpc::pb::versor_service_client::VersorServiceClient;
use versor::grpc::{GrpcConfig, pb};
use versor::http::HttpConfig;
use versor::ops::Limits;

const LIMITS: Limits = Limits { max_items: 4, max_response_bytes: 64 * 1024 * 1024 };

async fn http_server() -> Server {
    Server::http(HttpConfig { limits: LIMITS, ..HttpConfig::default() }).await
}

async fn grpc_client() -> (VersorServiceClient<tonic::transport::Channel>, Server) {
    let server = Server::grpc(GrpcConfig { limits: LIMITS, ..GrpcConfig::default() }).await;
    let channel = tonic::transport::Channel::from_shared(server.grpc_url())
        .unwrap()
        .connect_timeout(Duration::from_secs(5))
        .connect()
        .await
        .unwrap();
    (VersorServiceClient::new(channel), server)
}

fn jq() -> Value {
    json!({"w": 1.0, "x": 0.0, "y": 0.0, "z": 0.0})
}

fn pq() -> pb::Quaternion {
    pb::Quaternion { w: 1.0, x: 0.0, y: 0.0, z: 0.0 }
}

fn pv() -> pb::Vector3 {
    pb::Vector3 { x: 0.0, y: 0.0, z: 1.0 }
}

/// (op, body, expected status, code, field) over HTTP.
fn http_cases() -> Vec<(&'static str, Value, StatusCode, &'static str, &'static str)> {
    let too_many = StatusCode::PAYLOAD_TOO_LARGE;
    let w = json!([0.0, 0.0, 1.0]);
    vec![
        (
            "integrate",
            json!({"q0": jq(), "angular_velocities": vec![w.clone(); 5], "dt": [0.1]}),
            too_many,
            "batch_too_large",
            "angular_velocities",
        ),
        (
            "integrate",
            json!({"q0": jq(), "angular_velocities": [w], "dt": vec![0.1; 5]}),
            too_many,
            "batch_too_large",
            "dt",
        ),
        (
            "interpolate",
            json!({"times": [0.0, 1.0, 2.0, 3.0, 4.0], "quaternions": vec![jq(); 2],
                "query_times": [0.5]}),
            too_many,
            "batch_too_large",
            "times",
        ),
        (
            "interpolate",
            json!({"times": [0.0, 1.0], "quaternions": vec![jq(); 5], "query_times": [0.5]}),
            too_many,
            "batch_too_large",
            "quaternions",
        ),
        (
            "interpolate",
            json!({"times": [0.0, 1.0], "quaternions": vec![jq(); 2], "query_times": vec![0.5; 5]}),
            too_many,
            "batch_too_large",
            "query_times",
        ),
        (
            "interpolate",
            json!({"times": [0.0, 1.0], "quaternions": vec![jq(); 2], "query_times": [0.5, 2.0]}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "out_of_range",
            "query_times[1]",
        ),
        (
            "interpolate",
            json!({"times": [1.0, 0.0], "quaternions": vec![jq(); 2], "query_times": []}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_times",
            "times[1]",
        ),
        (
            "angular_velocity",
            json!({"q0": jq(), "q1": jq(), "dt": 0.0}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "invalid_times",
            "dt",
        ),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_and_time_errors_over_http() {
    let mut server = http_server().await;
    let client = reqwest::Client::new();
    for (op, body, status, code, field) in http_cases() {
        let resp = client.post(server.url(&format!("/v1/{op}"))).json(&body).send().await.unwrap();
        assert_eq!(resp.status(), status, "{op} {body}");
        let problem: Value = resp.json().await.unwrap();
        assert_eq!(problem["code"], code, "{op}: {problem}");
        assert_eq!(problem["field"], field, "{op}: {problem}");
    }
    // Within the limit the same shapes are answered.
    let ok =
        json!({"q0": jq(), "angular_velocities": vec![json!([0.0, 0.0, 1.0]); 4], "dt": [0.1]});
    let resp = client.post(server.url("/v1/integrate")).json(&ok).send().await.unwrap();
    assert_eq!(resp.status(), StatusCode::OK);
    let body: Value = resp.json().await.unwrap();
    assert_eq!(body["quaternions"].as_array().map(Vec::len), Some(4));
    server.signal_stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn limits_and_time_errors_over_grpc() {
    let (mut client, mut server) = grpc_client().await;
    let integrate = |ws: usize, dts: usize| pb::IntegrateRequest {
        q0: Some(pq()),
        angular_velocities: vec![pv(); ws],
        dt: vec![0.1; dts],
        frame: pb::Frame::World.into(),
    };
    let interpolate = |times: Vec<f64>, keys: usize, query: Vec<f64>| pb::InterpolateRequest {
        times,
        quaternions: vec![pq(); keys],
        query_times: query,
        extrapolate: None,
    };
    let mut statuses = vec![
        (
            client.integrate(integrate(5, 1)).await.unwrap_err(),
            Code::ResourceExhausted,
            "batch_too_large",
            "angular_velocities",
        ),
        (
            client.integrate(integrate(1, 5)).await.unwrap_err(),
            Code::ResourceExhausted,
            "batch_too_large",
            "dt",
        ),
        (
            client
                .interpolate(interpolate(vec![0.0, 1.0, 2.0, 3.0, 4.0], 2, vec![0.5]))
                .await
                .unwrap_err(),
            Code::ResourceExhausted,
            "batch_too_large",
            "times",
        ),
        (
            client.interpolate(interpolate(vec![0.0, 1.0], 5, vec![0.5])).await.unwrap_err(),
            Code::ResourceExhausted,
            "batch_too_large",
            "quaternions",
        ),
        (
            client.interpolate(interpolate(vec![0.0, 1.0], 2, vec![0.5; 5])).await.unwrap_err(),
            Code::ResourceExhausted,
            "batch_too_large",
            "query_times",
        ),
        (
            client.interpolate(interpolate(vec![0.0, 1.0], 2, vec![0.5, 2.0])).await.unwrap_err(),
            Code::InvalidArgument,
            "out_of_range",
            "query_times[1]",
        ),
        (
            client.interpolate(interpolate(vec![1.0, 0.0], 2, vec![])).await.unwrap_err(),
            Code::InvalidArgument,
            "invalid_times",
            "times[1]",
        ),
    ];
    let req = pb::AngularVelocityRequest { q0: Some(pq()), q1: Some(pq()), dt: 0.0, frame: 0 };
    statuses.push((
        client.angular_velocity(req).await.unwrap_err(),
        Code::InvalidArgument,
        "invalid_times",
        "dt",
    ));
    let req =
        pb::QuaternionDerivativeRequest { q: Some(pq()), angular_velocity: Some(pv()), frame: 7 };
    statuses.push((
        client.quaternion_derivative(req).await.unwrap_err(),
        Code::InvalidArgument,
        "malformed_request",
        "frame",
    ));
    for (st, code, reason, field) in statuses {
        assert_eq!(st.code(), code, "{st:?}");
        let info = st.get_details_error_info().expect("ErrorInfo");
        assert_eq!(info.reason, reason, "{st:?}");
        assert_eq!(info.metadata.get("field").map(String::as_str), Some(field), "{st:?}");
    }
    // Within the limit, and with extrapolation asked for, the same shapes are answered.
    let ok = client.integrate(integrate(4, 4)).await.unwrap().into_inner();
    assert_eq!(ok.quaternions.len(), 4);
    let mut req = interpolate(vec![0.0, 1.0], 2, vec![0.5, 2.0]);
    req.extrapolate = Some(true);
    assert_eq!(client.interpolate(req).await.unwrap().into_inner().quaternions.len(), 2);
    server.signal_stop();
}
