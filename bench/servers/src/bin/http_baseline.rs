//! The peer of versor's HTTP benchmark (`bench/http.sh`): the smallest axum server that answers
//! `POST /v1/multiply` and `POST /v1/from_matrix` with the same JSON versor would, without
//! parsing, validating or computing anything. versor's requests/s divided by this one's is the
//! cost of everything versor does beyond moving bytes.

use axum::Router;

/// The same allocator as versor's binary, so the ratio compares the work, not the allocators.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use axum::body::Bytes;
use axum::http::header;
use axum::response::IntoResponse;
use axum::routing::post;

const MULTIPLY: &str =
    r#"{"quaternion":{"w":2.0,"x":2.0,"y":-3.4641016151377544,"z":-3.4641016151377544}}"#;
const FROM_MATRIX: &str =
    r#"{"quaternion":{"w":0.5000000000000001,"x":0.0,"y":-0.8660254037844386,"z":0.0}}"#;

async fn fixed(body: Bytes, answer: &'static str) -> impl IntoResponse {
    // Read the body like a real handler must; answer without looking at it.
    let _ = body.len();
    ([(header::CONTENT_TYPE, "application/json")], answer)
}

#[tokio::main]
async fn main() -> std::io::Result<()> {
    let addr = std::env::args().nth(1).unwrap_or_else(|| "127.0.0.1:18090".to_string());
    let app = Router::new()
        .route("/v1/multiply", post(|b: Bytes| fixed(b, MULTIPLY)))
        .route("/v1/from_matrix", post(|b: Bytes| fixed(b, FROM_MATRIX)));
    let listener = tokio::net::TcpListener::bind(&addr).await?;
    // Ctrl-C ends it cleanly, so profilers (callgrind) get to write their output.
    axum::serve(listener, app)
        .with_graceful_shutdown(async {
            let _ = tokio::signal::ctrl_c().await;
        })
        .await
}
