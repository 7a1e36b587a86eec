//! Calling versor's HTTP JSON API from Rust with reqwest. With no argument it starts a versor
//! server in this process on a free loopback port, so the example runs on its own; give a base
//! URL to call a running server instead.
//!
//!     cargo run --example http_call                          # an in-process server
//!     cargo run --example http_call -- http://127.0.0.1:8080  # `cargo run --release` elsewhere

use serde_json::{Value, json};

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let base = match std::env::args().nth(1) {
        Some(url) => url,
        None => start_server().await?,
    };
    let client = reqwest::Client::new();

    // The Hamilton product qa·qb of the lecture: qa = 1 + i, qb = 2 − 2√3 j.
    let body = json!({
        "a": {"w": 1, "x": 1, "y": 0, "z": 0},
        "b": {"w": 2, "x": 0, "y": -3.4641016151377544, "z": 0},
    });
    let resp = client.post(format!("{base}/v1/multiply")).json(&body).send().await?;
    println!("multiply → {} {}", resp.status(), resp.json::<Value>().await?);

    // A matrix that is not a rotation: a typed problem+json error, not a guess.
    let body = json!({"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]});
    let resp = client.post(format!("{base}/v1/from_matrix")).json(&body).send().await?;
    let status = resp.status();
    let problem: Value = resp.json().await?;
    println!("from_matrix (a reflection) → {status} code {}", problem["code"]);
    Ok(())
}

/// Starts versor on 127.0.0.1 with an OS-chosen port and returns its base URL.
async fn start_server() -> std::io::Result<String> {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
    let url = format!("http://{}", listener.local_addr()?);
    let config = versor::server::ServerConfig::default();
    tokio::spawn(versor::server::run(listener, None, config, std::future::pending()));
    Ok(url)
}
