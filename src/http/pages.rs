//! The documentation pages, docs/*.md, as HTML at `GET /docs/{name}.html`, rendered at build
//! time (build/docs.rs) with their links between pages made to work on the server. The
//! Markdown paths (`/docs/{name}.md`, and the playground's old `/conventions.md`) redirect to
//! the pages, so a link to a `.md` file, as the sources write them, still lands.

use axum::Router;
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::get;

use super::AppState;

/// (name, title, body) of every page of docs/, in name order.
pub const PAGES: &[(&str, &str, &str)] = include!(concat!(env!("OUT_DIR"), "/docs_pages.rs"));

/// The pages' own style sheet is inline, and nothing else may load: they are text.
const CSP: &str = "default-src 'none'; style-src 'unsafe-inline'; base-uri 'none'; \
                   form-action 'none'; frame-ancestors 'none'";

const STYLE: &str = "body{font:16px/1.5 system-ui,sans-serif;max-width:52rem;margin:0 auto;\
padding:0 1rem 3rem;color:#1b1b1b}nav{font-size:.9rem;padding:.6rem 0;border-bottom:1px solid \
#ddd}nav a,nav strong{margin-right:.7rem}code,pre{font:.9em ui-monospace,monospace;background:#f4f4f4}\
pre{padding:.6rem;overflow-x:auto}table{border-collapse:collapse;display:block;overflow-x:auto}\
td,th{border:1px solid #ccc;padding:.2rem .5rem;vertical-align:top}a{color:#0645ad}";

/// The path a page is served at.
pub fn path_of(name: &str) -> String {
    format!("/docs/{name}.html")
}

pub(super) fn routes() -> Router<AppState> {
    let mut router = Router::new()
        .route("/conventions.md", get(|| async { Redirect::permanent(&path_of("conventions")) }));
    for &(name, title, body) in PAGES {
        let html = page(name, title, body);
        router = router.route(&path_of(name), get(move || async move { file(html) })).route(
            &format!("/docs/{name}.md"),
            get(move || async move { Redirect::permanent(&path_of(name)) }),
        );
    }
    router
}

/// A page: the navigation (the API reference and every page), then the rendered body.
fn page(name: &str, title: &str, body: &str) -> &'static str {
    let nav: String = std::iter::once(r#"<a href="/docs/">API (Swagger UI)</a>"#.to_owned())
        .chain(std::iter::once(r#"<a href="/">live playground</a>"#.to_owned()))
        .chain(PAGES.iter().map(|&(n, _, _)| {
            if n == name {
                format!("<strong>{n}</strong>")
            } else {
                format!(r#"<a href="{}">{n}</a>"#, path_of(n))
            }
        }))
        .collect::<Vec<_>>()
        .join(" ");
    let title = title.replace('&', "&amp;").replace('<', "&lt;");
    // Built once per page at start-up and kept for the process's life.
    Box::leak(
        format!(
            "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
             <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
             <title>{title} · versor</title><style>{STYLE}</style></head>\n<body><nav>{nav}</nav>\n\
             {body}</body></html>\n"
        )
        .into_boxed_str(),
    )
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
