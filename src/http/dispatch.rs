//! The application inside the guard: `POST /v1/{op}` of an operation whose route has no layer
//! of its own goes straight to its handler; every other request goes through axum's router.
//!
//! Why: for a small operation, the router's share of the server's time was about 4 % (the path
//! match, the matched-path and URL-parameter extensions with their map, a boxed route cloned and
//! called per request), for a lookup whose answer is known from the operation table. The
//! router still has every route, so a method other than POST gets its 405, an unknown path its
//! 404, and an operation with compression its layer, exactly as before.

use std::convert::Infallible;
use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};

use axum::Router;
use axum::extract::Request;
use axum::http::Method;
use axum::response::Response;
use axum::routing::future::RouteFuture;
use tower::Service;

use super::AppState;

/// What a direct handler gives: the answer, boxed as axum boxes a handler's.
pub(crate) type DirectFuture = Pin<Box<dyn Future<Output = Result<Response, Infallible>> + Send>>;

/// The handler of one operation, called without the router.
pub(crate) type Direct = fn(AppState, Request) -> DirectFuture;

struct Inner {
    /// By path, sorted, for a binary search.
    direct: Vec<(&'static str, Direct)>,
    state: AppState,
    router: Router,
}

/// See the module's documentation. Clones share one table and one router.
#[derive(Clone)]
pub struct Dispatch(Arc<Inner>);

impl Dispatch {
    /// `router` must have a route for every path of `direct` too: it serves their other methods.
    #[must_use]
    pub fn new(mut direct: Vec<(&'static str, Direct)>, state: AppState, router: Router) -> Self {
        direct.sort_unstable_by_key(|(path, _)| *path);
        Dispatch(Arc::new(Inner { direct, state, router }))
    }

    fn direct(&self, request: &Request) -> Option<Direct> {
        if request.method() != Method::POST {
            return None;
        }
        let path = request.uri().path();
        let i = self.0.direct.binary_search_by(|(p, _)| (*p).cmp(path)).ok()?;
        Some(self.0.direct[i].1)
    }
}

pin_project_lite::pin_project! {
    #[project = DispatchProj]
    pub enum DispatchFuture {
        Direct { #[pin] future: DirectFuture },
        Routed { #[pin] future: RouteFuture<Infallible> },
    }
}

impl Future for DispatchFuture {
    type Output = Result<Response, Infallible>;

    fn poll(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<Self::Output> {
        match self.project() {
            DispatchProj::Direct { future } => future.poll(cx),
            DispatchProj::Routed { future } => future.poll(cx),
        }
    }
}

impl Service<Request> for Dispatch {
    type Response = Response;
    type Error = Infallible;
    type Future = DispatchFuture;

    fn poll_ready(&mut self, _cx: &mut Context<'_>) -> Poll<Result<(), Infallible>> {
        Poll::Ready(Ok(()))
    }

    fn call(&mut self, request: Request) -> DispatchFuture {
        match self.direct(&request) {
            Some(handler) => {
                DispatchFuture::Direct { future: handler(self.0.state.clone(), request) }
            }
            None => DispatchFuture::Routed { future: self.0.router.clone().call(request) },
        }
    }
}
