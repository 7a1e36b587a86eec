//! One connection: its [`ConnState`] (shared by its socket, its requests and the sweeper), the
//! [`RequestGuard`] of each request on it, the [`Conn`] socket wrapper that fails reads and
//! writes once it is killed, and [`Tracked`], a response body that holds its request's guard.

use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::task::{Context, Poll};

use atomic_waker::AtomicWaker;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpStream;
use tokio::sync::Notify;
use tokio::time::Instant;

use super::Registry;

pub(super) const KIND_UNKNOWN: u8 = 0;
pub(super) const KIND_H1: u8 = 1;
pub(super) const KIND_H2: u8 = 2;
const H2_PREFACE: &[u8] = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n";

/// What is known about one open connection; shared by its socket, its requests and the sweeper.
pub struct ConnState {
    pub(super) key: (SocketAddr, SocketAddr),
    pub(super) epoch: Instant,
    pub(super) accepted_ms: u64,
    /// When the last request began or ended (ms since `epoch`).
    pub(super) last_event_ms: AtomicU64,
    /// 1 + when the first byte arrived with no request in flight, 0 when none has.
    pub(super) pending_since: AtomicU64,
    pub(super) requests: AtomicU64,
    pub(super) in_flight: AtomicUsize,
    pub(super) kind: AtomicU8,
    pub(super) killed: AtomicBool,
    pub(super) read_waker: AtomicWaker,
    pub(super) write_waker: AtomicWaker,
    pub(super) kill_notify: Notify,
}

impl ConnState {
    fn now_ms(&self) -> u64 {
        u64::try_from(self.epoch.elapsed().as_millis()).unwrap_or(u64::MAX)
    }

    /// A request begins on this connection; the returned guard ends it when dropped (keep it
    /// until the response body is sent, so a streaming answer is not taken for idleness).
    #[must_use]
    pub fn begin(self: &Arc<Self>, http2: bool) -> RequestGuard {
        self.in_flight.fetch_add(1, Ordering::AcqRel);
        self.requests.fetch_add(1, Ordering::Relaxed);
        self.pending_since.store(0, Ordering::Relaxed);
        self.last_event_ms.store(self.now_ms(), Ordering::Relaxed);
        let kind = if http2 { KIND_H2 } else { KIND_H1 };
        self.kind.store(kind, Ordering::Relaxed);
        RequestGuard { conn: self.clone() }
    }

    /// Whether the connection speaks HTTP/2 (known from its preface or its first request).
    #[must_use]
    pub fn is_http2(&self) -> bool {
        self.kind.load(Ordering::Relaxed) == KIND_H2
    }

    /// Closes the connection: reads and writes fail from now on.
    pub fn kill(&self) {
        if !self.killed.swap(true, Ordering::AcqRel) {
            self.read_waker.wake();
            self.write_waker.wake();
            self.kill_notify.notify_waiters();
        }
    }

    /// Resolves once [`ConnState::kill`] has been called.
    pub async fn killed(&self) {
        loop {
            let notified = self.kill_notify.notified();
            if self.killed.load(Ordering::Acquire) {
                return;
            }
            notified.await;
        }
    }

    fn on_read(&self, bytes: &[u8], sniffed: &mut u8) {
        if bytes.is_empty() {
            return;
        }
        if usize::from(*sniffed) < H2_PREFACE.len() && self.kind.load(Ordering::Relaxed) == 0 {
            let start = usize::from(*sniffed);
            let n = bytes.len().min(H2_PREFACE.len() - start);
            if bytes[..n] == H2_PREFACE[start..start + n] {
                *sniffed = u8::try_from(start + n).unwrap_or(u8::MAX);
                if usize::from(*sniffed) == H2_PREFACE.len() {
                    self.kind.store(KIND_H2, Ordering::Relaxed);
                }
            } else {
                *sniffed = u8::MAX;
                self.kind.store(KIND_H1, Ordering::Relaxed);
            }
        }
        if self.in_flight.load(Ordering::Acquire) == 0
            && self.pending_since.load(Ordering::Relaxed) == 0
        {
            self.pending_since.store(self.now_ms() + 1, Ordering::Relaxed);
        }
    }
}

/// One request's place in its connection's in-flight count.
pub struct RequestGuard {
    conn: Arc<ConnState>,
}

impl Drop for RequestGuard {
    fn drop(&mut self) {
        self.conn.last_event_ms.store(self.conn.now_ms(), Ordering::Relaxed);
        self.conn.pending_since.store(0, Ordering::Relaxed);
        self.conn.in_flight.fetch_sub(1, Ordering::AcqRel);
    }
}

pub(super) enum Io {
    Plain(TcpStream),
    Tls(Box<tokio_rustls::server::TlsStream<TcpStream>>),
}

/// An accepted connection: the socket (plain or TLS) with its [`ConnState`]. Reads and writes
/// fail once the connection is killed; dropping it removes it from the registry.
pub struct Conn {
    pub(super) io: Io,
    pub(super) state: Arc<ConnState>,
    pub(super) registry: Arc<Registry>,
    pub(super) sniffed: u8,
    pub(super) local: SocketAddr,
    pub(super) remote: SocketAddr,
    /// Whether a pending read or write is woken by a kill (see [`Conn::killed_by_its_task`]).
    pub(super) kill_wakes: bool,
}

impl Conn {
    /// This connection's state, for its door's request layer.
    #[must_use]
    pub fn state(&self) -> &Arc<ConnState> {
        &self.state
    }

    /// The client's address.
    #[must_use]
    pub fn remote_addr(&self) -> SocketAddr {
        self.remote
    }

    /// The address the client connected to.
    #[must_use]
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// For a door whose connection task itself waits for [`ConnState::killed`] and drops the
    /// connection then (HTTP's): its reads and writes need not register to be woken by the
    /// kill, which saves two atomic exchanges on every read and write. They still fail once
    /// the connection is killed.
    #[must_use]
    pub fn killed_by_its_task(mut self) -> Conn {
        self.kill_wakes = false;
        self
    }
}

impl Drop for Conn {
    fn drop(&mut self) {
        self.registry.remove(&self.state);
    }
}

fn killed_error() -> io::Error {
    io::Error::new(io::ErrorKind::ConnectionAborted, "connection closed by the server")
}

impl AsyncRead for Conn {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.kill_wakes {
            this.state.read_waker.register(cx.waker());
        }
        if this.state.killed.load(Ordering::Acquire) {
            return Poll::Ready(Err(killed_error()));
        }
        let before = buf.filled().len();
        let r = match &mut this.io {
            Io::Plain(s) => Pin::new(s).poll_read(cx, buf),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_read(cx, buf),
        };
        if let Poll::Ready(Ok(())) = r {
            this.state.on_read(&buf.filled()[before..], &mut this.sniffed);
        }
        r
    }
}

impl AsyncWrite for Conn {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        data: &[u8],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        if this.kill_wakes {
            this.state.write_waker.register(cx.waker());
        }
        if this.state.killed.load(Ordering::Acquire) {
            return Poll::Ready(Err(killed_error()));
        }
        match &mut this.io {
            Io::Plain(s) => Pin::new(s).poll_write(cx, data),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_write(cx, data),
        }
    }

    fn poll_write_vectored(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let this = self.get_mut();
        if this.kill_wakes {
            this.state.write_waker.register(cx.waker());
        }
        if this.state.killed.load(Ordering::Acquire) {
            return Poll::Ready(Err(killed_error()));
        }
        match &mut this.io {
            Io::Plain(s) => Pin::new(s).poll_write_vectored(cx, bufs),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_write_vectored(cx, bufs),
        }
    }

    fn is_write_vectored(&self) -> bool {
        match &self.io {
            Io::Plain(s) => s.is_write_vectored(),
            Io::Tls(s) => s.is_write_vectored(),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.state.killed.load(Ordering::Acquire) {
            return Poll::Ready(Err(killed_error()));
        }
        match &mut this.io {
            Io::Plain(s) => Pin::new(s).poll_flush(cx),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_flush(cx),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let this = self.get_mut();
        if this.state.killed.load(Ordering::Acquire) {
            return Poll::Ready(Ok(()));
        }
        match &mut this.io {
            Io::Plain(s) => Pin::new(s).poll_shutdown(cx),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_shutdown(cx),
        }
    }
}

/// A response body that holds its request's [`RequestGuard`] until it is sent (or dropped).
pub struct Tracked<B> {
    inner: B,
    _guard: Option<RequestGuard>,
}

impl<B> Tracked<B> {
    pub fn new(inner: B, guard: Option<RequestGuard>) -> Self {
        Tracked { inner, _guard: guard }
    }
}

impl<B: hyper::body::Body + Unpin> hyper::body::Body for Tracked<B> {
    type Data = B::Data;
    type Error = B::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<hyper::body::Frame<Self::Data>, Self::Error>>> {
        Pin::new(&mut self.get_mut().inner).poll_frame(cx)
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> hyper::body::SizeHint {
        self.inner.size_hint()
    }
}
