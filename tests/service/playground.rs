//! The playground's files as served by the app: `GET /` is the page, every file it loads (and
//! every module those import) is served with its media type and the policy that keeps the page
//! on its own origin, and no served file names another origin. What the page does in a browser
//! is checked by scripts/playground (headless Chromium, in CI).

use std::collections::BTreeSet;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use axum::body::Body;
use axum::http::{HeaderMap, Request, StatusCode, header};
use http_body_util::BodyExt as _;
use tower::ServiceExt as _;
use versor::http::{AppState, HttpConfig, app, playground};

async fn get(path: &str) -> (StatusCode, HeaderMap, String) {
    let state = AppState::new(HttpConfig::default(), Arc::new(AtomicBool::new(false)));
    let request = Request::get(path).body(Body::empty()).unwrap();
    let resp = app(state).oneshot(request).await.unwrap();
    let (parts, body) = resp.into_parts();
    let bytes = body.collect().await.unwrap().to_bytes();
    (parts.status, parts.headers, String::from_utf8(bytes.to_vec()).unwrap())
}

fn header(headers: &HeaderMap, name: header::HeaderName) -> &str {
    headers.get(name).and_then(|v| v.to_str().ok()).unwrap_or("")
}

/// The quoted strings after each `marker` in `text` (`src="` → the src values).
fn after<'a>(text: &'a str, marker: &str, close: char) -> Vec<&'a str> {
    text.match_indices(marker)
        .filter_map(|(i, _)| {
            let rest = &text[i + marker.len()..];
            rest.find(close).map(|end| &rest[..end])
        })
        .collect()
}

#[tokio::test]
async fn root_is_the_page() {
    let (status, headers, body) = get("/").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(header(&headers, header::CONTENT_TYPE), "text/html; charset=utf-8");
    assert!(header(&headers, header::CONTENT_SECURITY_POLICY).starts_with("default-src 'self'"));
    assert!(body.contains(r#"<script type="module" src="/play/main.js">"#), "{body}");
    for link in ["/docs", "/openapi.yaml", "/docs/conventions.html"] {
        assert!(body.contains(&format!(r#"href="{link}""#)), "no link to {link}");
    }
}

#[tokio::test]
async fn every_file_the_page_loads_is_served_with_its_type() {
    let (_, _, html) = get("/").await;
    let mut todo: Vec<String> =
        after(&html, "src=\"", '"').into_iter().map(str::to_owned).collect();
    todo.extend(after(&html, "href=\"/play/", '"').into_iter().map(|p| format!("/play/{p}")));
    let mut seen = BTreeSet::new();
    while let Some(path) = todo.pop() {
        if !seen.insert(path.clone()) {
            continue;
        }
        let (status, headers, body) = get(&path).await;
        assert_eq!(status, StatusCode::OK, "{path}");
        let (want, imports) = match path.rsplit('.').next() {
            Some("js") => ("text/javascript; charset=utf-8", true),
            Some("css") => ("text/css; charset=utf-8", false),
            other => panic!("{path}: unexpected kind {other:?}"),
        };
        assert_eq!(header(&headers, header::CONTENT_TYPE), want, "{path}");
        assert_eq!(header(&headers, header::X_CONTENT_TYPE_OPTIONS), "nosniff", "{path}");
        if imports {
            for module in after(&body, "from './", '\'') {
                todo.push(format!("/play/{module}"));
            }
        }
    }
    // Six modules and the stylesheet: a module missing from FILES would have failed above.
    assert_eq!(seen.len(), 7, "{seen:?}");
}

#[test]
fn every_page_file_is_embedded() {
    // A file added to web/ but not to FILES would be missing from the binary.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("web");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        let page_file = name.ends_with(".html") || name.ends_with(".css") || name.ends_with(".js");
        if !page_file || name == "eslint.config.js" {
            continue;
        }
        let path = if name == "index.html" { "/".to_owned() } else { format!("/play/{name}") };
        assert!(playground::FILES.iter().any(|(p, _, _)| *p == path), "{name} is not served");
    }
}

#[tokio::test]
async fn no_served_file_names_another_origin() {
    for (path, _, _) in playground::FILES {
        let (status, _, body) = get(path).await;
        assert_eq!(status, StatusCode::OK, "{path}");
        for needle in ["http://", "https://", "src=\"//", "href=\"//", "url(//", "url(http"] {
            assert!(!body.contains(needle), "{path} contains {needle}");
        }
    }
}
