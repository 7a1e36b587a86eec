//! The handler of `POST /v1/{op}`, [`handle`]: the body read (whole, or a lone array into an
//! [`npy::Sink`] as it arrives), the request parsed, the operation run where [`compute`] says,
//! and the answer sent in a [`HeldBody`] that keeps its bytes charged until they are sent.

use axum::body::HttpBody as _;
use axum::body::{Body, Bytes};
use axum::extract::{Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use http_body_util::BodyExt as _;

use super::binary::{self, Kind};
use super::problem::Problem;
use super::{AppState, guard, npy};
use crate::error::{Error, ErrorCode, Result};
use crate::ops::{self, Operation};
use crate::serving::compute;

/// `POST /v1/{op}` for operation `O`: read the body, parse it with the core's parser, run the
/// operation where [`compute`] says, write the answer. Batch operations also take and give the
/// binary bodies of [`binary`]; the answer's type follows `Accept`, else the request's.
pub(super) async fn handle<O: Operation>(
    State(state): State<AppState>,
    request: Request,
) -> Response {
    let batch = O::INFO.is_batch();
    let kind = match content_kind(&request) {
        Some(Kind::Json) => Kind::Json,
        Some(kind) if batch => kind,
        _ => return guard::refuse_unread(request, unsupported_media_type(batch)).await,
    };
    let answer_kind = if batch {
        let accept = request.headers().get(header::ACCEPT).and_then(|v| v.to_str().ok());
        Kind::answer(accept, kind)
    } else {
        Kind::Json
    };
    let query = request.uri().query().map(str::to_owned);
    let limit = state.config.max_body_bytes;
    let declared = declared_length(&request);
    // Before the body is polled: hyper sends `100 Continue` only when it is, so a client that
    // asked first learns the answer without sending the body (`refuse_unread` reads none then).
    if let Some(len) = declared.filter(|len| *len > limit) {
        let e = Error::new(
            ErrorCode::BatchTooLarge,
            format!("the request body of {len} bytes exceeds the limit of {limit} bytes"),
        );
        let drain = (limit as u64).saturating_add(guard::DRAIN_BYTES);
        return guard::refuse_unread_up_to(request, Problem::from(e).into_response(), drain).await;
    }
    let compute = &state.config.compute;
    let ticket = match compute.admit(declared.unwrap_or(0)) {
        Ok(t) => t,
        Err(e) => {
            return guard::refuse_unread(request, Problem::from(e).into_response()).await;
        }
    };
    // A lone `.npy` or raw body is decoded as it arrives, into the vector the operation takes.
    let sink = match kind {
        Kind::Npy | Kind::Raw => binary::lone_array(&O::INFO).map(|field| {
            if kind == Kind::Npy {
                npy::Sink::npy(field, declared)
            } else {
                npy::Sink::raw(field, declared)
            }
        }),
        Kind::Json | Kind::Npz => None,
    };
    let read = async {
        match sink {
            Some(sink) => read_array(request.into_body(), limit, sink).await.map(Received::Array),
            None => read_body(request.into_body(), limit).await.map(Received::Bytes),
        }
    };
    // A small body is complete with its headers: read at once, it needs no timer.
    let mut read = std::pin::pin!(read);
    let first = std::future::poll_fn(|cx| std::task::Poll::Ready(read.as_mut().poll(cx))).await;
    let read = match first {
        std::task::Poll::Ready(r) => Ok(r),
        std::task::Poll::Pending => tokio::time::timeout(state.config.body_timeout, read).await,
    };
    let body = match read {
        Ok(Ok(b)) => b,
        Ok(Err(p)) => return closing(p.into_response()),
        Err(_) => return closing(guard::body_timed_out()),
    };
    let mut ticket = ticket;
    // A chunked body declared nothing: it is charged now that its size is known.
    if let Err(e) = ticket.grow(body.len().saturating_sub(declared.unwrap_or(0))) {
        return Problem::from(e).into_response();
    }
    let limits = state.config.limits;
    let size = body.len();
    let work =
        move |ticket: &mut compute::Ticket| -> Result<(Vec<Bytes>, Vec<&'static str>, usize)> {
            let (req, options): (O::Request, binary::Options) = match body {
                Received::Bytes(body) if kind == Kind::Json => {
                    let req = ops::parse_request::<O>(&body)?;
                    // Only a binary answer needs the options (its shape may depend on `to`).
                    let options = if answer_kind == Kind::Json {
                        Vec::new()
                    } else {
                        binary::json_options(&body)
                    };
                    (req, options)
                }
                Received::Bytes(body) => {
                    let options = binary::query_options(query.as_deref())?;
                    (binary::request(&O::INFO, kind, &options, &body)?, options)
                }
                Received::Array(sink) => {
                    let options = binary::query_options(query.as_deref())?;
                    let field = sink.name().to_owned();
                    let given = vec![(field, sink.finish()?)];
                    (binary::request_of(&O::INFO, kind, &options, given)?, options)
                }
            };
            let encoding =
                if answer_kind == Kind::Json { ops::Encoding::Json } else { ops::Encoding::Packed };
            let mut call = ops::Call::charged(&limits, ticket).answered_as(encoding);
            let resp = O::run(req, &mut call)?;
            let items = call.items();
            if answer_kind == Kind::Json {
                return Ok((vec![Bytes::from(ops::to_json(&resp)?)], Vec::new(), items));
            }
            let a = binary::answer(&O::INFO, answer_kind, &options, &resp)?;
            Ok((a.body, a.omitted, items))
        };
    match compute.run(ticket, &O::INFO, size, work).await {
        Ok(((bytes, omitted, items), ticket)) => {
            if items > 0 {
                crate::observe::batch_items(crate::observe::Door::Http, O::INFO.name, items);
            }
            let mut resp = held_response(bytes, answer_kind.media(), Some(ticket));
            if !omitted.is_empty()
                && let Ok(v) = HeaderValue::from_str(&omitted.join(", "))
            {
                resp.headers_mut().insert("versor-omitted-arrays", v);
            }
            resp
        }
        Err(e) => Problem::from(e).into_response(),
    }
}

/// The `Content-Length` of a request, when it sends a valid one.
fn declared_length(request: &Request) -> Option<usize> {
    request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse().ok())
}

/// An answer given before the request body was read to its end: the connection cannot be
/// reused (the rest of the body would be read as the next request), so say so.
fn closing(mut resp: Response) -> Response {
    resp.headers_mut().insert(header::CONNECTION, HeaderValue::from_static("close"));
    resp
}

/// An answer whose bytes stay charged to the memory budget (the call's [`compute::Ticket`])
/// until the body has been sent or dropped.
fn held_response(
    mut pieces: Vec<Bytes>,
    media: &'static str,
    ticket: Option<compute::Ticket>,
) -> Response {
    let body = match (ticket, pieces.len()) {
        (None, 0 | 1) => Body::from(pieces.pop().unwrap_or_default()),
        (ticket, _) => {
            let left = pieces.iter().map(|b| b.len() as u64).sum();
            pieces.reverse();
            Body::new(HeldBody { pieces, left, _ticket: ticket })
        }
    };
    let mut resp = Response::new(body);
    resp.headers_mut().insert(header::CONTENT_TYPE, HeaderValue::from_static(media));
    resp
}

/// The pieces of an answer (last first) and the ticket that charges them. Its own type rather
/// than `Full::map_frame`: a mapped body cannot say its length, so hyper sent every such answer
/// chunked (and the access log had no `bytes_out` for it).
struct HeldBody {
    pieces: Vec<Bytes>,
    left: u64,
    _ticket: Option<compute::Ticket>,
}

impl http_body::Body for HeldBody {
    type Data = Bytes;
    type Error = std::convert::Infallible;

    fn poll_frame(
        mut self: std::pin::Pin<&mut Self>,
        _cx: &mut std::task::Context<'_>,
    ) -> std::task::Poll<Option<std::result::Result<http_body::Frame<Bytes>, Self::Error>>> {
        let piece = self.pieces.pop();
        self.left -= piece.as_ref().map_or(0, |b| b.len() as u64);
        std::task::Poll::Ready(piece.map(|b| Ok(http_body::Frame::data(b))))
    }

    fn is_end_stream(&self) -> bool {
        self.pieces.is_empty()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        http_body::SizeHint::with_exact(self.left)
    }
}

fn unsupported_media_type(batch: bool) -> Response {
    let detail = if batch {
        "send Content-Type: application/json, application/x-npy, application/x-npz or \
         application/octet-stream"
    } else {
        "send Content-Type: application/json"
    };
    Problem::new(
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
        "unsupported_media_type",
        "The request body must be JSON, or for a batch operation NumPy or raw f64",
        detail,
    )
    .into_response()
}

/// The body's type: JSON, or one of the binary kinds; anything else is 415, so a form post is
/// not mistaken for a request.
fn content_kind(request: &Request) -> Option<Kind> {
    request
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(Kind::of_media)
}

/// A request body as read: its bytes, or the array a [`npy::Sink`] decoded as it came.
enum Received {
    Bytes(Bytes),
    Array(npy::Sink),
}

impl Received {
    fn len(&self) -> usize {
        match self {
            Received::Bytes(b) => b.len(),
            Received::Array(sink) => sink.received(),
        }
    }
}

fn unreadable_body(e: impl std::fmt::Display) -> Problem {
    Problem::from(Error::new(
        ErrorCode::MalformedRequest,
        format!("the request body could not be read: {e}"),
    ))
}

fn body_too_large(limit: usize) -> Problem {
    Problem::from(Error::new(
        ErrorCode::BatchTooLarge,
        format!("the request body exceeds the limit of {limit} bytes"),
    ))
}

/// A lone `.npy` or raw body, into `sink` as it arrives; past `limit` bytes, 413
/// `batch_too_large`, as [`read_body`].
async fn read_array(
    mut body: Body,
    limit: usize,
    mut sink: npy::Sink,
) -> std::result::Result<npy::Sink, Problem> {
    while let Some(frame) = body.frame().await {
        let Ok(data) = frame.map_err(unreadable_body)?.into_data() else { continue };
        if sink.received() + data.len() > limit {
            return Err(body_too_large(limit));
        }
        sink.push(&data);
    }
    Ok(sink)
}

/// The whole request body; past `limit` bytes, 413 `batch_too_large`. A body that arrives in
/// one piece, as a small request's does, is passed on as it came: `axum::body::to_bytes` would
/// queue the frame and copy it out again, a measurable share of a small request.
async fn read_body(mut body: Body, limit: usize) -> std::result::Result<Bytes, Problem> {
    let mut first: Option<Bytes> = None;
    let mut more = Vec::new();
    while let Some(frame) = body.frame().await {
        let Ok(data) = frame.map_err(unreadable_body)?.into_data() else { continue };
        if first.as_ref().map_or(0, Bytes::len) + more.len() + data.len() > limit {
            return Err(body_too_large(limit));
        }
        if first.is_none() && more.is_empty() {
            first = Some(data);
        } else {
            if let Some(f) = first.take() {
                // What is still to come (hyper knows it from Content-Length), so that a long
                // body is gathered without reallocating as it grows.
                let rest = usize::try_from(body.size_hint().lower()).unwrap_or(usize::MAX);
                more.reserve((f.len() + data.len()).saturating_add(rest).min(limit));
                more.extend_from_slice(&f);
            }
            more.extend_from_slice(&data);
        }
    }
    Ok(first.unwrap_or_else(|| Bytes::from(more)))
}
