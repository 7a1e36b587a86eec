//! The docs pages at `/docs/{name}.html` (src/http/pages.rs): every page is served, and every
//! link on every page lands on something the server serves, its `#fragment` included, so a
//! newcomer who reads the docs from the server never meets a 404.

use std::collections::BTreeMap;

use reqwest::{StatusCode, redirect};

use crate::common::Server;
use versor::http::HttpConfig;
use versor::http::pages::{PAGES, path_of};

/// The values of `attr="…"` in `html`.
fn attrs<'a>(html: &'a str, attr: &str) -> Vec<&'a str> {
    let key = format!("{attr}=\"");
    html.split(&key).skip(1).filter_map(|rest| rest.split('"').next()).collect()
}

#[tokio::test]
async fn every_page_and_every_link_on_it_is_served() {
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::new();
    let mut bodies = BTreeMap::new();
    for &(name, _) in PAGES {
        let resp = client.get(server.url(&path_of(name))).send().await.unwrap();
        assert_eq!(resp.status(), StatusCode::OK, "{name}");
        assert_eq!(resp.headers()["content-type"], "text/html; charset=utf-8");
        bodies.insert(path_of(name), resp.text().await.unwrap());
    }
    assert!(bodies.len() >= 10, "docs/ has more pages than {}", bodies.len());
    assert!(bodies["/docs/conventions.html"].contains(r#"href="api.html#errors""#));

    let mut checked = 0;
    for (path, body) in &bodies {
        for href in attrs(body, "href") {
            if href.starts_with("http://") || href.starts_with("https://") {
                continue;
            }
            let (target, frag) = href.split_once('#').map_or((href, None), |(t, f)| (t, Some(f)));
            let target = match target {
                "" => path.clone(),
                t if t.starts_with('/') => t.to_owned(),
                t => format!("/docs/{t}"),
            };
            let html = match bodies.get(&target) {
                Some(b) => b.clone(),
                None => {
                    let resp = client.get(server.url(&target)).send().await.unwrap();
                    assert_eq!(resp.status(), StatusCode::OK, "{path}: link {href}");
                    resp.text().await.unwrap()
                }
            };
            if let Some(frag) = frag {
                assert!(attrs(&html, "id").contains(&frag), "{path}: link {href}: no id {frag:?}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} links");
    server.stop().await;
}

#[tokio::test]
async fn markdown_paths_redirect_to_the_pages() {
    let server = Server::http(HttpConfig::default()).await;
    let client = reqwest::Client::builder().redirect(redirect::Policy::none()).build().unwrap();
    for (from, to) in [
        ("/docs/conventions.md", "/docs/conventions.html"),
        ("/conventions.md", "/docs/conventions.html"),
        ("/docs/api.md", "/docs/api.html"),
    ] {
        let resp = client.get(server.url(from)).send().await.unwrap();
        assert_eq!(resp.status(), StatusCode::PERMANENT_REDIRECT, "{from}");
        assert_eq!(resp.headers()["location"], to, "{from}");
    }
    // The OpenAPI document's link to the contract is one of them.
    let doc: serde_json::Value =
        client.get(server.url("/openapi.json")).send().await.unwrap().json().await.unwrap();
    assert_eq!(doc["externalDocs"]["url"], "/docs/conventions.html");
    server.stop().await;
}
