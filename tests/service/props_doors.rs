//! The algebra's laws over random inputs, through both doors of one real server: every call goes
//! to `POST /v1/{op}` (reqwest) and to the RPC (versor's tonic client, `versor::grpc::client`),
//! the two answers must be the same to the bit, and the law must hold on them. Seeded (the same
//! cases every run, so a failure reproduces) and shrunk by proptest to the smallest input that
//! breaks a law. The core's own property tests (core/tests/*_props.rs) check the same laws
//! without the doors; here the point is that nothing between the wire and the core bends them.
//!
//! Tolerances are in units of ε = 2⁻⁵², stated per law: each law composes a few operations that
//! are each within about 1 ε (docs/accuracy.md), so the bounds are small multiples of that.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use serde_json::{Value, json};
use tokio::runtime::Runtime;

use crate::common::server::Server;
use versor::grpc::client::{self, GrpcAnswer};

const EPS: f64 = f64::EPSILON;

/// One server, an HTTP and a gRPC client, and the runtime that drives them.
struct Doors {
    rt: Runtime,
    server: Server,
    http: reqwest::Client,
    grpc: client::Client,
}

impl Doors {
    fn start() -> Doors {
        let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build();
        let rt = rt.expect("a runtime");
        let (server, grpc) = rt.block_on(async {
            let server = Server::both(versor::server::ServerConfig::default()).await;
            let grpc = client::connect(server.grpc_url()).await.expect("the gRPC door answers");
            (server, grpc)
        });
        Doors { rt, server, http: reqwest::Client::new(), grpc }
    }

    /// `op` on `body` through both doors: the HTTP answer, which the gRPC answer must equal.
    fn call(&self, op: &str, body: &Value) -> Value {
        let url = self.server.url(&format!("/v1/{op}"));
        let (http, grpc) = self.rt.block_on(async {
            let resp = self.http.post(&url).json(body).send().await.expect("HTTP answers");
            let status = resp.status();
            let http: Value = resp.json().await.expect("a JSON answer");
            assert!(status.is_success(), "{op} {body}: HTTP {status}: {http}");
            // A clone of the client shares its channel: one connection, as a real client.
            (http, client::call(&mut self.grpc.clone(), op, body).await)
        });
        match grpc {
            GrpcAnswer::Answer(Ok(grpc)) => {
                assert_eq!(http, grpc, "{op} {body}: the doors answered differently");
            }
            other => panic!("{op} {body}: HTTP {http}, gRPC {other:?}"),
        }
        http
    }

    fn stop(self) {
        let Doors { rt, server, .. } = self;
        rt.block_on(server.stop());
    }
}

fn runner(cases: u32) -> TestRunner {
    // A fixed seed: the same inputs every run (and on CI), so a failure is a reproducible one.
    let config = Config { cases, rng_seed: RngSeed::Fixed(0x7665_7273_6f72), ..Config::default() };
    TestRunner::new(config)
}

/// A quaternion away from zero (the contract refuses zero), of any norm from 1e-3 to 1e3.
fn quaternion() -> impl Strategy<Value = [f64; 4]> {
    (prop::array::uniform4(-1.0f64..1.0), -3.0f64..3.0).prop_filter_map(
        "too near zero to have a direction",
        |(v, log_scale)| {
            let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            (n > 1e-3).then(|| v.map(|x| x / n * 10f64.powf(log_scale)))
        },
    )
}

fn q_json(q: [f64; 4]) -> Value {
    json!({ "w": q[0], "x": q[1], "y": q[2], "z": q[3] })
}

fn q_of(v: &Value) -> [f64; 4] {
    let c = |k: &str| v[k].as_f64().expect("a quaternion component");
    [c("w"), c("x"), c("y"), c("z")]
}

fn unit(q: [f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|x| x * x).sum::<f64>().sqrt();
    q.map(|x| x / n)
}

/// The distance, in ε, between two unit quaternions as rotations (q and −q are one rotation).
fn rotation_gap(a: [f64; 4], b: [f64; 4]) -> f64 {
    let (a, b) = (unit(a), unit(b));
    let same = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let flipped = a.iter().zip(&b).map(|(x, y)| (x + y).abs()).fold(0.0, f64::max);
    same.min(flipped) / EPS
}

/// The component-wise gap, in ε relative to the larger magnitude, of two quaternions.
fn gap(a: [f64; 4], b: [f64; 4]) -> f64 {
    let scale = a.iter().chain(&b).map(|x| x.abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale / EPS
}

#[test]
fn round_trips_through_every_representation_return_the_rotation() {
    let doors = Doors::start();
    let mut runner = runner(24);
    let result = runner.run(&(quaternion(), 0usize..6), |(q, seq)| {
        let body = json!({ "q": q_json(q) });
        let m = doors.call("to_matrix", &body)["matrix"].clone();
        let back = q_of(&doors.call("from_matrix", &json!({ "matrix": m }))["quaternion"]);
        prop_assert!(rotation_gap(back, q) <= 4.0, "matrix: {back:?} vs {q:?}");

        let seq = ["xyz", "ZYX", "zxz", "XYX", "yzx", "ZXY"][seq];
        let e = doors.call("to_euler", &json!({ "q": q_json(q), "seq": seq }));
        let back = doors.call("from_euler", &json!({ "seq": seq, "angles": e["angles"] }));
        let back = q_of(&back["quaternion"]);
        // Near gimbal lock the angles are ill-conditioned, and the rotation they give is not.
        prop_assert!(rotation_gap(back, q) <= 8.0, "euler {seq}: {back:?} vs {q:?}");

        for (to, from, field) in [
            ("to_rotation_vector", "from_rotation_vector", "rotation_vector"),
            ("to_mrp", "from_mrp", "mrp"),
        ] {
            let v = doors.call(to, &body)[field].clone();
            let back = q_of(&doors.call(from, &json!({ field: v }))["quaternion"]);
            prop_assert!(rotation_gap(back, q) <= 8.0, "{field}: {back:?} vs {q:?}");
        }
        let aa = doors.call("to_axis_angle", &body);
        let back =
            doors.call("from_axis_angle", &json!({ "axis": aa["axis"], "angle": aa["angle"] }));
        let back = q_of(&back["quaternion"]);
        prop_assert!(rotation_gap(back, q) <= 8.0, "axis-angle: {back:?} vs {q:?}");
        Ok(())
    });
    doors.stop();
    result.unwrap();
}

#[test]
fn products_associate_and_inverses_cancel() {
    let doors = Doors::start();
    let mut runner = runner(32);
    let result = runner.run(&(quaternion(), quaternion(), quaternion()), |(a, b, c)| {
        let mul = |d: &Doors, x: [f64; 4], y: [f64; 4]| {
            q_of(&d.call("multiply", &json!({ "a": q_json(x), "b": q_json(y) }))["quaternion"])
        };
        let left = mul(&doors, mul(&doors, a, b), c);
        let right = mul(&doors, a, mul(&doors, b, c));
        // Each product is exact to ~2 ε of its size (compensated sums); two of them, 8 ε.
        prop_assert!(gap(left, right) <= 8.0, "(ab)c {left:?} vs a(bc) {right:?}");

        let inv = q_of(&doors.call("inverse", &json!({ "q": q_json(a) }))["quaternion"]);
        let one = mul(&doors, a, inv);
        prop_assert!(gap(one, [1.0, 0.0, 0.0, 0.0]) <= 4.0, "a·a⁻¹ = {one:?}");
        let conj = q_of(&doors.call("conjugate", &json!({ "q": q_json(a) }))["quaternion"]);
        prop_assert_eq!(conj, [a[0], -a[1], -a[2], -a[3]]);
        Ok(())
    });
    doors.stop();
    result.unwrap();
}
