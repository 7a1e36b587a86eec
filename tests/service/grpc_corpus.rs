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

use crate::common::{self, Server};
use versor::corpus;
use versor::grpc::GrpcConfig;
use versor::grpc::client::{GrpcAnswer, call, connect};

/// Vectors the gRPC door is known to answer differently, with the reason.
const GRPC_GAPS: &[(&str, &str)] = &[];

#[tokio::test]
async fn every_vector_passes_through_grpc() {
    let cases = common::cases();
    let server = Server::grpc(GrpcConfig::default()).await;
    let mut client = connect(server.grpc_url()).await.unwrap();

    let (mut failures, mut stale, mut json_only) = (Vec::new(), Vec::new(), Vec::new());
    for case in &cases {
        let id = case.test.id.as_str();
        let result = match call(&mut client, &case.op, &case.test.input).await {
            GrpcAnswer::JsonOnly(code) => {
                let expected = case.test.error.as_deref();
                if case.test.result == "invalid" && expected == Some(code.as_str()) {
                    json_only.push(id);
                    continue;
                }
                Err(format!("the JSON reader refused the input ({code}), expected {expected:?}"))
            }
            GrpcAnswer::Answer(answer) => corpus::check(case, &answer),
            GrpcAnswer::Broken(why) => Err(why),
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

    server.stop().await;
}
