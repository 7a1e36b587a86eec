//! Connections, for both front doors: accepting them (optionally through TLS), bounding how many
//! are open, closing the idle and the slow ones, and the connection side of a drain.
//!
//! Both doors take their sockets from [`Endpoint::accept`], so a limit is enforced the same way on
//! the HTTP and the gRPC port. What a connection does is recorded in its [`ConnState`] by the
//! transport (bytes read, in [`Conn`]) and by the request layer of each door (a request began or
//! ended, [`ConnState::begin`]); one sweeper task per process looks at every connection a few
//! times a second and closes those past a limit. Closing is done from below: the socket wrapper
//! starts failing reads and writes, which ends the connection whatever protocol code holds it
//! (hyper's or tonic's), and the HTTP door's connection task also drops its connection at once.
//!
//! The rules, for a connection with no request in flight (one that has is never idle):
//! - the first request must arrive within `header_read_timeout` of the accept (this covers the
//!   TLS handshake, the HTTP/2 preface and a first header sent byte by byte); an HTTP/2
//!   connection that has sent its preface is only held to the idle rule;
//! - on HTTP/1, once a byte of a next request has arrived, its header must be complete within
//!   `header_read_timeout`;
//! - no request for `idle_timeout`: closed;
//! - while draining, an HTTP/1 connection idle for [`DRAIN_IDLE_GRACE`] is closed (its next
//!   answer would carry `Connection: close` anyway), and at the drain deadline every connection
//!   still open is closed.
//!
//! At `max_connections`, a new connection makes room by closing the connection idle the longest;
//! when none is idle, the new one is closed at once. So idle sockets cannot starve a health
//! probe, and the process never runs out of file descriptors (the limit is checked against
//! `RLIMIT_NOFILE` at start, see [`fd_budget`]).

use std::collections::HashMap;
use std::io;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, AtomicU8, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, Weak};
use std::time::Duration;

use atomic_waker::AtomicWaker;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Notify, mpsc, watch};
use tokio::time::Instant;

use crate::tls::TlsSource;

mod conn;

pub use conn::{Conn, ConnState, RequestGuard, Tracked};
use conn::{Io, KIND_H1, KIND_H2, KIND_UNKNOWN};

/// How long an HTTP/1 connection with nothing in flight may stay open once a drain has begun.
/// A client in a request loop sends its next request within microseconds of an answer, and that
/// request is answered with `Connection: close`; one quiet for this long is not in a loop.
pub const DRAIN_IDLE_GRACE: Duration = Duration::from_millis(500);

/// At most this many connections are taken from a listener's queue when the drain closes it
/// (Linux's default `somaxconn`), so clients that keep connecting cannot hold the close off.
const DRAIN_ACCEPT_MAX: usize = 4096;

/// File descriptors kept free for everything that is not a client connection (listeners, the
/// runtime's epoll and event fds, TLS files being reloaded, logs).
pub const FD_RESERVE: u64 = 64;

/// The connection limits of both doors. [`ConnConfig::default`] gives the documented defaults.
#[derive(Debug, Clone)]
pub struct ConnConfig {
    /// Time a client has to send a complete request header: from the accept for the first
    /// request (TLS handshake included), from its first byte for the next ones (default 10 s).
    pub header_read_timeout: Duration,
    /// A connection with no request in flight and none received for this long is closed
    /// (default 60 s).
    pub idle_timeout: Duration,
    /// Open client connections, both doors together (default 10,000). Lowered at start when the
    /// open-file limit cannot hold it (see [`fd_budget`]).
    pub max_connections: usize,
    /// HTTP/2 streams (requests) open at once on one connection (default 256).
    pub http2_max_concurrent_streams: u32,
    /// Largest HTTP/2 header list a client may send, in bytes (default 64 KiB).
    pub http2_max_header_list_size: u32,
    /// Interval of HTTP/2 keepalive pings to the client (default 30 s; `None`: no pings).
    pub http2_keepalive_interval: Option<Duration>,
    /// A ping not acknowledged within this closes the connection (default 20 s).
    pub http2_keepalive_timeout: Duration,
    /// After shutdown is asked for, how long requests in flight may take to finish before every
    /// connection still open is closed (default 25 s).
    pub drain_timeout: Duration,
}

impl Default for ConnConfig {
    fn default() -> Self {
        ConnConfig {
            header_read_timeout: Duration::from_secs(10),
            idle_timeout: Duration::from_secs(60),
            max_connections: 10_000,
            http2_max_concurrent_streams: 256,
            http2_max_header_list_size: 64 * 1024,
            http2_keepalive_interval: Some(Duration::from_secs(30)),
            http2_keepalive_timeout: Duration::from_secs(20),
            drain_timeout: Duration::from_secs(25),
        }
    }
}

/// How many client connections the open-file limit allows, raising the soft limit to the hard
/// one first when that is needed (as Go and nginx do). Returns `wanted` when it fits, otherwise
/// the limit less [`FD_RESERVE`], and logs which.
#[must_use]
pub fn fd_budget(wanted: usize) -> usize {
    #[cfg(unix)]
    {
        let need = (wanted as u64).saturating_add(FD_RESERVE);
        let Some(mut lim) = crate::sys::open_file_limit() else {
            tracing::warn!("cannot read the open-file limit; keeping max-connections {wanted}");
            return wanted;
        };
        if lim.rlim_cur < need && lim.rlim_cur < lim.rlim_max {
            let raised = libc::rlimit { rlim_cur: need.min(lim.rlim_max), rlim_max: lim.rlim_max };
            if crate::sys::set_open_file_limit(raised) {
                lim.rlim_cur = raised.rlim_cur;
            }
        }
        if lim.rlim_cur >= need {
            tracing::info!(
                max_connections = wanted,
                open_file_limit = lim.rlim_cur,
                "connections: at most {wanted} open (open-file limit {})",
                lim.rlim_cur
            );
            wanted
        } else {
            let lowered = usize::try_from(lim.rlim_cur.saturating_sub(FD_RESERVE).max(1))
                .unwrap_or(usize::MAX);
            tracing::warn!(
                max_connections = lowered,
                open_file_limit = lim.rlim_cur,
                "connections: max-connections lowered from {wanted} to {lowered}: the open-file \
                 limit (ulimit -n) is {} and {FD_RESERVE} descriptors are kept for the process",
                lim.rlim_cur
            );
            lowered
        }
    }
    #[cfg(not(unix))]
    wanted
}

/// The open connections of the process (both doors), and the drain deadline.
pub struct Registry {
    conns: Mutex<HashMap<(SocketAddr, SocketAddr), Arc<ConnState>>>,
    max: usize,
    config: ConnConfig,
    epoch: Instant,
    /// 1 + the drain deadline (ms since `epoch`), 0 while not draining.
    drain_deadline: AtomicU64,
    drain_tx: watch::Sender<bool>,
    /// Listeners still open ([`Endpoint::accept`] counts them).
    listening: AtomicUsize,
    /// True once draining and every listener is closed: from then on clients are told to go.
    closed_tx: watch::Sender<bool>,
    /// The same, for the per-request check (a watch's value sits behind a lock).
    closed: AtomicBool,
}

impl Registry {
    /// A registry for `config`, with `max_connections` checked against the open-file limit,
    /// and its sweeper running.
    #[must_use]
    pub fn new(config: ConnConfig) -> Arc<Self> {
        let max = fd_budget(config.max_connections.max(1));
        let registry = Arc::new(Registry {
            conns: Mutex::new(HashMap::new()),
            max,
            config,
            epoch: Instant::now(),
            drain_deadline: AtomicU64::new(0),
            drain_tx: watch::channel(false).0,
            listening: AtomicUsize::new(0),
            closed_tx: watch::channel(false).0,
            closed: AtomicBool::new(false),
        });
        tokio::spawn(sweep(Arc::downgrade(&registry)));
        registry
    }

    /// The connection limit in force (after the open-file check).
    #[must_use]
    pub fn max_connections(&self) -> usize {
        self.max
    }

    /// The settings.
    #[must_use]
    pub fn config(&self) -> &ConnConfig {
        &self.config
    }

    /// Connections open now.
    #[must_use]
    pub fn open(&self) -> usize {
        self.lock().len()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<(SocketAddr, SocketAddr), Arc<ConnState>>> {
        self.conns.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn now_ms(&self) -> u64 {
        u64::try_from(self.epoch.elapsed().as_millis()).unwrap_or(u64::MAX)
    }

    /// Begins the drain: accept loops stop, HTTP/1 answers carry `Connection: close`, HTTP/2
    /// connections get GOAWAY, and after `drain_timeout` the sweeper closes what is left.
    ///
    /// Clients are told to go only once every listener is closed ([`Self::accepting_stopped`]):
    /// a client told earlier reconnects at once, the kernel completes that connection into a
    /// listener about to close, and the close resets it with the request already sent. Told
    /// later, the reconnect is refused, which every client takes as "go elsewhere".
    pub fn start_drain(&self) {
        let deadline = self.now_ms() + ms(self.config.drain_timeout);
        let _ = self.drain_deadline.compare_exchange(
            0,
            deadline + 1,
            Ordering::AcqRel,
            Ordering::Acquire,
        );
        self.drain_tx.send_replace(true);
        if self.listening.load(Ordering::Acquire) == 0 {
            self.mark_accepting_stopped();
        }
    }

    /// A listener has closed; the last one to close during a drain lets clients be told.
    fn listener_closed(&self) {
        if self.listening.fetch_sub(1, Ordering::AcqRel) == 1 && self.draining() {
            self.mark_accepting_stopped();
        }
    }

    fn mark_accepting_stopped(&self) {
        self.closed.store(true, Ordering::Release);
        self.closed_tx.send_replace(true);
    }

    /// Whether the drain has begun and no listener is open any more.
    #[must_use]
    pub fn accepting_stopped(&self) -> bool {
        self.closed.load(Ordering::Acquire)
    }

    /// Resolves once the drain has begun and every listener is closed.
    pub async fn wait_accepting_stopped(&self) {
        let mut rx = self.closed_tx.subscribe();
        let _ = rx.wait_for(|d| *d).await;
    }

    /// Whether the drain has begun.
    #[must_use]
    pub fn draining(&self) -> bool {
        self.drain_deadline.load(Ordering::Acquire) != 0
    }

    /// Resolves when the drain begins.
    pub async fn drain_started(&self) {
        let mut rx = self.drain_tx.subscribe();
        let _ = rx.wait_for(|d| *d).await;
    }

    /// The state of the connection `local` ← `remote`, for a door's request layer.
    #[must_use]
    pub fn find(&self, local: SocketAddr, remote: SocketAddr) -> Option<Arc<ConnState>> {
        self.lock().get(&(local, remote)).cloned()
    }

    /// Registers a new connection, closing the longest-idle one when at the limit. `None` when
    /// at the limit with every connection busy: the caller drops the socket.
    fn admit(&self, local: SocketAddr, remote: SocketAddr) -> Option<Arc<ConnState>> {
        let mut conns = self.lock();
        if conns.len() >= self.max && !Self::evict(&mut conns) {
            tracing::warn!(max = self.max, "connection limit reached and none idle: refused");
            return None;
        }
        let now = self.now_ms();
        let state = Arc::new(ConnState {
            key: (local, remote),
            epoch: self.epoch,
            accepted_ms: now,
            last_event_ms: AtomicU64::new(now),
            pending_since: AtomicU64::new(0),
            requests: AtomicU64::new(0),
            in_flight: AtomicUsize::new(0),
            kind: AtomicU8::new(KIND_UNKNOWN),
            killed: AtomicBool::new(false),
            read_waker: AtomicWaker::new(),
            write_waker: AtomicWaker::new(),
            kill_notify: Notify::new(),
        });
        conns.insert((local, remote), state.clone());
        Some(state)
    }

    /// Closes the connection idle the longest; false when every connection is busy.
    fn evict(conns: &mut HashMap<(SocketAddr, SocketAddr), Arc<ConnState>>) -> bool {
        let victim = conns
            .iter()
            .filter(|(_, c)| c.in_flight.load(Ordering::Acquire) == 0)
            .min_by_key(|(_, c)| c.last_event_ms.load(Ordering::Relaxed))
            .map(|(k, _)| *k);
        let Some(victim) = victim else { return false };
        if let Some(c) = conns.remove(&victim) {
            tracing::debug!(peer = %victim.1, "connection limit reached: closed the longest idle");
            c.kill();
        }
        true
    }

    fn remove(&self, state: &ConnState) {
        let mut conns = self.lock();
        if conns.get(&state.key).is_some_and(|c| std::ptr::eq(Arc::as_ptr(c), state)) {
            conns.remove(&state.key);
        }
    }

    /// Closes every connection past one of its limits; returns how many.
    fn sweep_once(&self) -> usize {
        let now = self.now_ms();
        let cfg = &self.config;
        let (header, idle) = (ms(cfg.header_read_timeout), ms(cfg.idle_timeout));
        let deadline = self.drain_deadline.load(Ordering::Acquire);
        let draining = deadline != 0;
        let past_deadline = draining && now + 1 >= deadline;
        let grace = ms(DRAIN_IDLE_GRACE).min(idle);
        let mut doomed = Vec::new();
        {
            let conns = self.lock();
            for (key, c) in conns.iter() {
                let busy = c.in_flight.load(Ordering::Acquire) > 0;
                let kind = c.kind.load(Ordering::Relaxed);
                let last = c.last_event_ms.load(Ordering::Relaxed);
                let pending = c.pending_since.load(Ordering::Relaxed);
                let why = if past_deadline {
                    Some("drain timeout")
                } else if busy {
                    None
                } else if c.requests.load(Ordering::Relaxed) == 0
                    && kind != KIND_H2
                    && now.saturating_sub(c.accepted_ms) >= header
                {
                    Some("no request header within the header-read timeout")
                } else if kind == KIND_H1
                    && pending != 0
                    && now.saturating_sub(pending - 1) >= header
                {
                    Some("request header not complete within the header-read timeout")
                } else if now.saturating_sub(last) >= idle {
                    Some("idle timeout")
                } else if draining
                    && kind != KIND_H2
                    && pending == 0
                    && now.saturating_sub(last) >= grace
                {
                    Some("idle while draining")
                } else {
                    None
                };
                if let Some(why) = why {
                    doomed.push((*key, c.clone(), why));
                }
            }
        }
        for (key, c, why) in &doomed {
            tracing::debug!(peer = %key.1, reason = why, "closing connection");
            c.kill();
            self.remove(c);
        }
        doomed.len()
    }
}

fn ms(d: Duration) -> u64 {
    u64::try_from(d.as_millis()).unwrap_or(u64::MAX)
}

/// The sweeper: a few times per shortest limit, at most every second, at least every 50 ms.
async fn sweep(registry: Weak<Registry>) {
    let period = {
        let Some(r) = registry.upgrade() else { return };
        let shortest =
            r.config.header_read_timeout.min(r.config.idle_timeout).min(DRAIN_IDLE_GRACE);
        (shortest / 4).clamp(Duration::from_millis(50), Duration::from_secs(1))
    };
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        let Some(r) = registry.upgrade() else { return };
        r.sweep_once();
    }
}

/// One door's source of connections: its listener, the shared registry, and TLS if any.
#[derive(Clone)]
pub struct Endpoint {
    pub registry: Arc<Registry>,
    pub tls: Option<TlsSource>,
    /// ALPN protocols offered on TLS (`h2`, `http/1.1` for HTTP; `h2` for gRPC).
    pub alpn: &'static [&'static [u8]],
}

impl Endpoint {
    /// Accepts on `listener` until the drain begins, admitting each connection to the
    /// registry and completing its TLS handshake (each in its own task, so a slow handshake
    /// holds up no one), and sends the ready connections to the returned channel. When the
    /// drain begins it takes what the kernel has already queued, closes the listener and only
    /// then counts it closed ([`Registry::accepting_stopped`]). The channel closes when
    /// accepting has stopped and every handshake under way has ended.
    pub fn accept(&self, listener: TcpListener) -> mpsc::Receiver<io::Result<Conn>> {
        let (tx, rx) = mpsc::channel(64);
        let door = self.clone();
        door.registry.listening.fetch_add(1, Ordering::AcqRel);
        tokio::spawn(async move {
            let mut last_warn: Option<Instant> = None;
            loop {
                let accepted = tokio::select! {
                    biased;
                    () = door.registry.drain_started() => break,
                    a = listener.accept() => a,
                };
                match accepted {
                    Ok((tcp, remote)) => door.hand_over(tcp, remote, &tx),
                    Err(e) => {
                        // EMFILE and its kind leave the connection in the backlog: say so at
                        // most once a second, make room, and try again shortly.
                        if last_warn.is_none_or(|t| t.elapsed() >= Duration::from_secs(1)) {
                            tracing::warn!("accept error: {e}");
                            last_warn = Some(Instant::now());
                        }
                        Registry::evict(&mut door.registry.lock());
                        tokio::time::sleep(Duration::from_millis(10)).await;
                    }
                }
            }
            // Closing a listener resets the connections in its queue, whose clients may have
            // sent a request already: serve those (their answers say `Connection: close`).
            // The queue is read with plain non-blocking accepts, which see what the kernel
            // holds now rather than what the reactor last reported.
            if let Ok(std_listener) = listener.into_std() {
                let mut taken = 0usize;
                while taken < DRAIN_ACCEPT_MAX
                    && let Ok((tcp, remote)) = std_listener.accept()
                {
                    let tcp = tcp.set_nonblocking(true).and_then(|()| TcpStream::from_std(tcp));
                    if let Ok(tcp) = tcp {
                        door.hand_over(tcp, remote, &tx);
                        taken += 1;
                    }
                }
                drop(std_listener);
                if taken > 0 {
                    tracing::debug!(taken, "connections taken from the listen queue at the drain");
                }
            }
            door.registry.listener_closed();
        });
        rx
    }

    /// Admits one accepted socket and, in a task of its own, completes its TLS handshake and
    /// sends it on to the door's server.
    fn hand_over(&self, tcp: TcpStream, remote: SocketAddr, tx: &mpsc::Sender<io::Result<Conn>>) {
        let Ok(local) = tcp.local_addr() else { return };
        let Some(state) = self.registry.admit(local, remote) else { return };
        let _ = tcp.set_nodelay(true);
        let tx = tx.clone();
        let door = self.clone();
        tokio::spawn(async move {
            let io = match &door.tls {
                None => Io::Plain(tcp),
                Some(tls) => {
                    let handshake = tls.accept(tcp, door.alpn);
                    let done = tokio::select! {
                        r = handshake => r,
                        () = state.killed() => return,
                    };
                    match done {
                        Ok(s) => Io::Tls(Box::new(s)),
                        Err(e) => {
                            tracing::debug!(peer = %remote, "TLS handshake failed: {e}");
                            door.registry.remove(&state);
                            return;
                        }
                    }
                }
            };
            let conn = Conn {
                io,
                state,
                registry: door.registry.clone(),
                sniffed: 0,
                local,
                remote,
                kill_wakes: true,
            };
            let _ = tx.send(Ok(conn)).await;
        });
    }
}
