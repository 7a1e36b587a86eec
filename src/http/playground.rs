//! The rotation playground at `GET /`: a static page (HTML, one CSS file, plain ES modules)
//! embedded in the binary, so it works offline and is always the page for this build's API.
//! The page computes nothing itself: every number it shows is the answer of a `POST /v1/...`
//! request to the same server (docs/playground.md).

use axum::Router;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use super::AppState;

/// Where each served file lives, its media type and its contents. Listed one by one rather
/// than embedding `web/` whole, so the linter's `node_modules` there is never in the binary.
pub const FILES: &[(&str, &str, &str)] = &[
    ("/", HTML, include_str!("../../web/index.html")),
    ("/play/style.css", CSS, include_str!("../../web/style.css")),
    ("/play/main.js", JS, include_str!("../../web/main.js")),
    ("/play/api.js", JS, include_str!("../../web/api.js")),
    ("/play/forms.js", JS, include_str!("../../web/forms.js")),
    ("/play/view.js", JS, include_str!("../../web/view.js")),
    ("/play/slerp.js", JS, include_str!("../../web/slerp.js")),
    ("/play/examples.js", JS, include_str!("../../web/examples.js")),
];

const HTML: &str = "text/html; charset=utf-8";
const CSS: &str = "text/css; charset=utf-8";
const JS: &str = "text/javascript; charset=utf-8";

/// Only this origin may be reached, whatever the page's code tries: the playground must not
/// depend on (or leak to) anything outside the server that serves it.
const CSP: &str = "default-src 'self'; img-src 'self' data:; object-src 'none'; \
                   base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

pub(super) fn routes() -> Router<AppState> {
    FILES.iter().fold(Router::new(), |router, &(path, media_type, body)| {
        router.route(path, get(move || async move { file(media_type, body) }))
    })
}

fn file(media_type: &'static str, body: &'static str) -> Response {
    let mut resp = body.into_response();
    let headers = resp.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static(media_type));
    headers.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CSP));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    // The files change with the binary only; revalidating is cheap and never shows a stale page
    // after an upgrade.
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    resp
}
