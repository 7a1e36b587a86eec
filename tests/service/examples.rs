//! examples/core.rs says that the core alone gives the service's bits: this runs the example's
//! `run` in-process and sends the request of each of its lines to the real server, and every
//! number it printed must be the server's, bit for bit (−0.0 and 0.0 differ).

use serde_json::{Value, json};

use crate::common::Server;
use versor::http::HttpConfig;

#[allow(dead_code, reason = "the example's main is its binary's; the test calls run")]
#[path = "../../examples/core.rs"]
mod core_example;

/// The numbers of a printed value or an answer, in order: the example prints f64 with `{:?}`
/// (the shortest string that reads back as the same f64, as serde_json writes them).
fn numbers(text: &str) -> Vec<f64> {
    text.split(|c: char| !(c.is_ascii_digit() || "-.e+".contains(c)))
        .filter(|s| s.chars().any(|c| c.is_ascii_digit()))
        .map(|s| s.parse().unwrap_or_else(|_| panic!("{s:?} is not a number")))
        .collect()
}

#[tokio::test]
async fn the_core_example_prints_the_services_bits() {
    let mut out = Vec::new();
    core_example::run(&mut out).expect("the example runs");
    let printed = String::from_utf8(out).unwrap();

    let qa = json!({"w": 1, "x": 1, "y": 0, "z": 0});
    let qb = json!({"w": 2, "x": 0, "y": -2.0 * 3f64.sqrt(), "z": 0});
    // The example's label → the request of the same operation and the answer's field.
    let requests: Vec<(&str, &str, Value, &str)> = vec![
        (
            "from_axis_angle x 90°",
            "from_axis_angle",
            json!({"axis": [1, 0, 0], "angle": 90, "degrees": true}),
            "quaternion",
        ),
        (
            "from_axis_angle y -120°",
            "from_axis_angle",
            json!({"axis": [0, 1, 0], "angle": -120, "degrees": true}),
            "quaternion",
        ),
        ("norm qa", "norm", json!({"q": qa}), "norm"),
        ("norm qb", "norm", json!({"q": qb}), "norm"),
        ("add qa qb", "add", json!({"a": qa, "b": qb}), "quaternion"),
        ("multiply qa qb", "multiply", json!({"a": qa, "b": qb}), "quaternion"),
        ("multiply qb qa", "multiply", json!({"a": qb, "b": qa}), "quaternion"),
        ("divide_left qa qb", "divide_left", json!({"a": qa, "b": qb}), "quaternion"),
        ("divide_right qb qa", "divide_right", json!({"a": qb, "b": qa}), "quaternion"),
        ("relative qa qb", "relative", json!({"a": qa, "b": qb}), "quaternion"),
        ("to_matrix qb", "to_matrix", json!({"q": qb}), "matrix"),
        (
            "to_euler qb ZYX degrees",
            "to_euler",
            json!({"q": qb, "seq": "ZYX", "degrees": true}),
            "angles",
        ),
        // Its matrix is the service's answer to the line before.
        ("from_matrix to_matrix qb", "from_matrix", Value::Null, "quaternion"),
    ];

    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let mut matrix = Value::Null;
    for (label, op, body, field) in &requests {
        let body = if *op == "from_matrix" { &json!({"matrix": matrix}) } else { body };
        let line = printed
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{label} = ")))
            .unwrap_or_else(|| panic!("the example prints no line {label:?}:\n{printed}"));
        let answer: Value = client
            .post(server.url(&format!("/v1/{op}")))
            .json(body)
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap();
        if *op == "to_matrix" {
            matrix = answer["matrix"].clone();
        }
        let want = numbers(&answer[field].to_string());
        let got = numbers(line);
        assert!(!want.is_empty(), "{op}: no numbers in {answer}");
        let same = want.len() == got.len()
            && want.iter().zip(&got).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(
            same,
            "{label}: the example printed {line}, the service answered {}",
            answer[field]
        );
    }
    assert_eq!(
        printed.lines().filter(|l| l.contains(" = ")).count(),
        requests.len(),
        "a line of the example is not checked:\n{printed}"
    );
    server.stop().await;
}
