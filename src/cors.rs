//! Cross-origin requests from browsers (`versor serve --cors-allow-origin ORIGIN`, repeatable;
//! off by default). tower-http's `CorsLayer` answers preflights (`OPTIONS` with
//! `Access-Control-Request-Method`) itself and adds `Access-Control-Allow-Origin` to answers
//! for a listed origin only; a page on any other origin gets no CORS headers, so the browser
//! keeps the answer from it.

use std::time::Duration;

use axum::http::{HeaderName, HeaderValue, Method, header};
use tower_http::cors::{AllowOrigin, CorsLayer};

/// The layer for these origins, or `None` when there are none. An origin that is not a valid
/// header value is skipped (the command line checks them first: [`parse_origin`]).
#[must_use]
pub fn layer(origins: &[String]) -> Option<CorsLayer> {
    let origins: Vec<HeaderValue> = origins
        .iter()
        .filter_map(|o| HeaderValue::from_str(o.trim_end_matches('/')).ok())
        .collect();
    if origins.is_empty() {
        return None;
    }
    let allow = if origins.iter().any(|o| o == "*") {
        AllowOrigin::any()
    } else {
        AllowOrigin::list(origins)
    };
    Some(
        CorsLayer::new()
            .allow_origin(allow)
            .allow_methods([Method::GET, Method::POST])
            .allow_headers([
                header::CONTENT_TYPE,
                header::AUTHORIZATION,
                HeaderName::from_static("x-request-id"),
                HeaderName::from_static("traceparent"),
                HeaderName::from_static("tracestate"),
            ])
            .expose_headers([HeaderName::from_static("x-request-id"), header::RETRY_AFTER])
            .max_age(Duration::from_secs(600)),
    )
}

/// Checks one `--cors-allow-origin` value: `*`, or `scheme://host[:port]` without a path.
///
/// # Errors
/// When the value is not of that form.
pub fn parse_origin(s: &str) -> Result<String, String> {
    let s = s.trim_end_matches('/');
    if s == "*" {
        return Ok(s.to_owned());
    }
    let Some((scheme, rest)) = s.split_once("://") else {
        return Err(format!("{s:?} is not an origin: write scheme://host[:port]"));
    };
    if !matches!(scheme, "http" | "https") || rest.is_empty() || rest.contains('/') {
        return Err(format!("{s:?} is not an origin: write http(s)://host[:port]"));
    }
    HeaderValue::from_str(s).map_err(|_| format!("{s:?} is not a valid origin"))?;
    Ok(s.to_owned())
}
