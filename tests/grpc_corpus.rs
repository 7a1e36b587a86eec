//! Every vector of the corpus through the gRPC door: a real server on `127.0.0.1:0`, the
//! generated tonic client, and the corpus rules of `versor::corpus` judging the answers.
//!
//! A vector's `input` is a JSON body. It is read into the core's request type exactly as the
//! HTTP door reads it (`ops::json::from_value`), converted to the gRPC message, sent, and the
//! answer converted back to the core's response type and then to JSON for the rules; an error
//! answers with its `google.rpc.ErrorInfo.reason`.
//!
//! Some invalid vectors cannot be said in protobuf at all (an unknown field, a string where a
//! number goes, an array of the wrong length): the JSON reader refuses them before there is
//! anything to send. They are counted as "JSON-only", and only when the reader's refusal is the
//! very error the vector expects; any other refusal is a failure. Known gaps of the gRPC door
//! are listed by id in [`GRPC_GAPS`], and a listed vector that passes fails the test.

mod common;

use tokio::net::TcpListener;
use tokio::sync::oneshot;
use tonic::transport::Channel;
use tonic_types::StatusExt;

use versor::corpus::{self, Answer, Case};
use versor::grpc::pb::versor_service_client::VersorServiceClient;
use versor::grpc::{GrpcConfig, pb};
use versor::ops;

/// Vectors the gRPC door is known to answer differently, with the reason.
const GRPC_GAPS: &[(&str, &str)] = &[];

type Client = VersorServiceClient<Channel>;

enum Outcome {
    /// The vector cannot be expressed as a protobuf message; the JSON reader's error code.
    JsonOnly(String),
    Answer(Answer),
}

fn reason(st: &tonic::Status) -> String {
    match st.get_details_error_info() {
        Some(info) => info.reason,
        None => format!("grpc status {:?} without ErrorInfo: {}", st.code(), st.message()),
    }
}

fn to_json<T: serde::Serialize>(resp: T) -> Answer {
    serde_json::to_value(resp).map_err(|e| format!("response not serialisable: {e}"))
}

/// `(op: CoreRequest => PbRequest, CoreResponse)`: the op name is also the client method.
macro_rules! dispatch {
    ($($op:ident: $req:ident => $pb:ident, $resp:ident;)*) => {
        async fn answer(client: &mut Client, case: &Case) -> Outcome {
            match case.op.as_str() {
                $(stringify!($op) => {
                    let req: ops::$req = match ops::json::from_value(&case.test.input) {
                        Ok(req) => req,
                        Err(e) => return Outcome::JsonOnly(e.code.as_str().to_string()),
                    };
                    Outcome::Answer(match client.$op(pb::$pb::from(req)).await {
                        Ok(resp) => ops::$resp::try_from(resp.into_inner())
                            .map_err(|e| format!("bad response message: {e:?}"))
                            .and_then(to_json),
                        Err(st) => Err(reason(&st)),
                    })
                })*
                other => Outcome::Answer(Err(format!("no gRPC dispatch for op {other:?}"))),
            }
        }
    };
}

dispatch! {
    add: PairRequest => AddRequest, QuaternionResponse;
    subtract: PairRequest => SubtractRequest, QuaternionResponse;
    multiply: PairRequest => MultiplyRequest, QuaternionResponse;
    conjugate: QuaternionRequest => ConjugateRequest, QuaternionResponse;
    norm: QuaternionRequest => NormRequest, NormResponse;
    normalize: QuaternionRequest => NormalizeRequest, QuaternionResponse;
    inverse: QuaternionRequest => InverseRequest, QuaternionResponse;
    divide_left: PairRequest => DivideLeftRequest, QuaternionResponse;
    divide_right: PairRequest => DivideRightRequest, QuaternionResponse;
    dot: PairRequest => DotRequest, DotResponse;
    exp: QuaternionRequest => ExpRequest, QuaternionResponse;
    log: QuaternionRequest => LogRequest, QuaternionResponse;
    power: PowerRequest => PowerRequest, QuaternionResponse;
    rotate_vector: RotateVectorRequest => RotateVectorRequest, VectorResponse;
    relative: PairRequest => RelativeRequest, QuaternionResponse;
    angular_distance: AngularDistanceRequest => AngularDistanceRequest, AngleResponse;
    slerp: SlerpRequest => SlerpRequest, QuaternionResponse;
    mean: MeanRequest => MeanRequest, MeanResponse;
    align_vectors: AlignVectorsRequest => AlignVectorsRequest, AlignVectorsResponse;
    random: RandomRequest => RandomRequest, QuaternionsResponse;
    from_axis_angle: FromAxisAngleRequest => FromAxisAngleRequest, QuaternionResponse;
    to_axis_angle: QuaternionDegreesRequest => ToAxisAngleRequest, AxisAngleResponse;
    from_rotation_vector: FromRotationVectorRequest => FromRotationVectorRequest, QuaternionResponse;
    to_rotation_vector: QuaternionDegreesRequest => ToRotationVectorRequest, RotationVectorResponse;
    from_matrix: FromMatrixRequest => FromMatrixRequest, QuaternionResponse;
    to_matrix: QuaternionRequest => ToMatrixRequest, MatrixResponse;
    from_euler: FromEulerRequest => FromEulerRequest, QuaternionResponse;
    to_euler: ToEulerRequest => ToEulerRequest, EulerResponse;
    from_mrp: FromMrpRequest => FromMrpRequest, QuaternionResponse;
    to_mrp: QuaternionRequest => ToMrpRequest, MrpResponse;
}

#[tokio::test]
async fn every_vector_passes_through_grpc() {
    let cases = common::cases();
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let (stop, stopped) = oneshot::channel::<()>();
    let server = tokio::spawn(versor::grpc::serve(listener, GrpcConfig::default(), async {
        let _ = stopped.await;
    }));
    let mut client = Client::connect(format!("http://{addr}")).await.unwrap();

    let (mut failures, mut stale, mut json_only) = (Vec::new(), Vec::new(), Vec::new());
    for case in &cases {
        let id = case.test.id.as_str();
        let result = match answer(&mut client, case).await {
            Outcome::JsonOnly(code) => {
                let expected = case.test.error.as_deref();
                if case.test.result == "invalid" && expected == Some(code.as_str()) {
                    json_only.push(id);
                    continue;
                }
                Err(format!("the JSON reader refused the input ({code}), expected {expected:?}"))
            }
            Outcome::Answer(answer) => corpus::check(case, &answer),
        };
        match (result, GRPC_GAPS.iter().find(|(gap, _)| *gap == id)) {
            (Ok(()), Some(_)) => stale.push(id),
            (Err(why), None) => failures.push(format!("{id}: {why}")),
            _ => {}
        }
    }
    let sent = cases.len() - json_only.len();
    println!("{sent} vectors sent over gRPC; {} JSON-only: {json_only:?}", json_only.len());
    assert!(stale.is_empty(), "known gRPC gaps that now pass (remove them): {stale:?}");
    assert!(
        failures.is_empty(),
        "{} of {sent} vectors failed over gRPC:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(sent * 2 > cases.len(), "most vectors must reach the gRPC door");

    let _ = stop.send(());
    server.await.unwrap().unwrap();
}
