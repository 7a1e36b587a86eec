//! The documentation pages, docs/*.md, as HTML at `GET /docs/{name}.html`, rendered at build
//! time (build/docs.rs) with their links between pages made to work on the server. The
//! Markdown paths (`/docs/{name}.md`, and the playground's old `/conventions.md`) redirect to
//! the pages, so a link to a `.md` file, as the sources write them, still lands.

use axum::Router;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::get;

use super::AppState;

/// (name, page) of every page of docs/, in name order: each a whole HTML document.
pub const PAGES: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/docs_pages.rs"));

/// The pages' own style sheet is inline (build/docs.rs), and nothing else may load: they are
/// text.
const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; base-uri 'none'; \
                   form-action 'none'; frame-ancestors 'none'";

/// The path a page is served at.
pub fn path_of(name: &str) -> String {
    format!("/docs/{name}.html")
}

pub(super) fn routes() -> Router<AppState> {
    let mut router = Router::new()
        .route("/conventions.md", get(|| async { Redirect::permanent(&path_of("conventions")) }));
    for &(name, html) in PAGES {
        router = router.route(&path_of(name), get(move || async move { file(html) })).route(
            &format!("/docs/{name}.md"),
            get(move || async move { Redirect::permanent(&path_of(name)) }),
        );
    }
    router
}

fn file(html: &'static str) -> Response {
    let mut resp = html.into_response();
    let headers = resp.headers_mut();
    headers.insert(header::CONTENT_TYPE, HeaderValue::from_static("text/html; charset=utf-8"));
    headers.insert(header::CONTENT_SECURITY_POLICY, HeaderValue::from_static(CSP));
    headers.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    resp
}
