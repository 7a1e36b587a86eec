//! Where an operation's work runs and whether the service has room for it, decided in one place
//! for both doors from the table's [`Work`](super::Work) column and the size of the message.
//!
//! - **Admission** ([`Compute::admit`]): every operation call takes a [`Ticket`] before its
//!   work starts. A ticket holds one of `max_concurrency` slots and the request's bytes against
//!   a global budget of bytes in flight (`max_inflight_bytes`). The response the operation will
//!   produce is added to the same ticket once the request is parsed and before anything is
//!   computed (the ticket is the call's [`Budget`](crate::ops::Budget), charged by
//!   [`Call::check_response`](crate::ops::Call::check_response)).
//!   When a slot or the budget is missing the call is shed with `overloaded` (HTTP 503 with
//!   `Retry-After`, gRPC `UNAVAILABLE`) instead of growing memory without bound.
//! - **Scheduling** ([`Compute::run`]): light work on small messages runs where it was read,
//!   since a hop to another thread would cost more than the work. Everything else goes to a
//!   pool of `threads` OS threads (default: one per core) fed by a bounded queue; a full queue
//!   is shed as `overloaded` too. Unlike tokio's blocking pool (up to 512 threads, each with
//!   its own allocator heaps), this keeps the threads that hold large buffers few and fixed.

use std::fmt;
use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, OnceLock};

use crate::error::{Error, ErrorCode, Result};
use crate::ops::{OpInfo, Work};

/// Seconds a shed client is asked to wait, by both doors (HTTP `Retry-After`, gRPC `RetryInfo`).
pub(crate) const RETRY_AFTER_SECS: u32 = 1;

/// Messages (HTTP bodies, encoded gRPC requests) above this size are parsed and computed on the
/// pool whatever the operation: parsing them alone takes longer than a thread hop.
pub const LARGE_MESSAGE_BYTES: usize = 64 * 1024;

/// Whether a request of `message_bytes` for `op` runs on the pool.
#[must_use]
pub fn on_pool(op: &OpInfo, message_bytes: usize) -> bool {
    op.work == Work::Heavy || message_bytes > LARGE_MESSAGE_BYTES
}

/// The settings of [`Compute`]; [`ComputeConfig::default`] gives the documented defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ComputeConfig {
    /// Threads of the pool (default: the number of cores, `--compute-threads`).
    pub threads: usize,
    /// Pool jobs waiting for a thread before more are shed (default 256, `--compute-queue`).
    pub queue: usize,
    /// Bytes in flight (requests plus their estimated responses) before calls are shed
    /// (default 1 GiB, `--max-inflight-bytes`).
    pub max_inflight_bytes: usize,
    /// Operation calls in flight at once over both doors (default 512, `--max-concurrency`).
    pub max_concurrency: usize,
}

impl Default for ComputeConfig {
    fn default() -> Self {
        ComputeConfig {
            threads: std::thread::available_parallelism().map_or(2, std::num::NonZero::get),
            queue: 256,
            max_inflight_bytes: 1 << 30,
            max_concurrency: 512,
        }
    }
}

type Job = Box<dyn FnOnce() + Send>;

struct Inner {
    config: ComputeConfig,
    bytes: AtomicUsize,
    calls: AtomicUsize,
    // Started on first use: a configuration that is built and never served starts no threads.
    queue: OnceLock<SyncSender<Job>>,
}

/// The pool and the budget. Clones share them: `versor serve` gives one to both doors, so the
/// budget and the concurrency limit are global.
#[derive(Clone)]
pub struct Compute {
    inner: Arc<Inner>,
}

impl fmt::Debug for Compute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Compute")
            .field("config", &self.inner.config)
            .field("bytes_in_flight", &self.bytes_in_flight())
            .finish_non_exhaustive()
    }
}

impl Default for Compute {
    fn default() -> Self {
        Compute::new(ComputeConfig::default())
    }
}

/// One admitted call: a concurrency slot and bytes of the budget, given back when it is dropped
/// (when the answer has been handed over, or when the client went away).
pub struct Ticket {
    inner: Arc<Inner>,
    bytes: usize,
}

impl fmt::Debug for Ticket {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Ticket").field("bytes", &self.bytes).finish()
    }
}

impl Drop for Ticket {
    fn drop(&mut self) {
        self.inner.bytes.fetch_sub(self.bytes, Ordering::AcqRel);
        self.inner.calls.fetch_sub(1, Ordering::AcqRel);
    }
}

fn overloaded(why: &str) -> Error {
    Error::new(ErrorCode::Overloaded, format!("{why}; retry shortly"))
}

impl Ticket {
    /// Adds `bytes` to what this call holds of the budget, or refuses: `batch_too_large` when
    /// the call alone would exceed the whole budget (it could never be served), `overloaded`
    /// when the budget is taken by other calls now.
    pub fn grow(&mut self, bytes: usize) -> Result<()> {
        let max = self.inner.config.max_inflight_bytes;
        if self.bytes.saturating_add(bytes) > max {
            return Err(Error::new(
                ErrorCode::BatchTooLarge,
                format!(
                    "the request and its answer exceed the server's memory budget of {max} bytes"
                ),
            ));
        }
        let counter = &self.inner.bytes;
        let mut now = counter.load(Ordering::Acquire);
        loop {
            let next = now.saturating_add(bytes);
            if next > max {
                return Err(overloaded("the server's memory budget is in use by other requests"));
            }
            match counter.compare_exchange_weak(now, next, Ordering::AcqRel, Ordering::Acquire) {
                Ok(_) => break,
                Err(seen) => now = seen,
            }
        }
        self.bytes += bytes;
        Ok(())
    }

    /// The bytes of the budget this call holds.
    #[must_use]
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}

impl crate::ops::Budget for Ticket {
    fn reserve(&mut self, bytes: usize) -> Result<()> {
        self.grow(bytes)
    }
}

impl Compute {
    #[must_use]
    pub fn new(config: ComputeConfig) -> Self {
        let config = ComputeConfig {
            threads: config.threads.max(1),
            max_concurrency: config.max_concurrency.max(1),
            ..config
        };
        Compute {
            inner: Arc::new(Inner {
                config,
                bytes: AtomicUsize::new(0),
                calls: AtomicUsize::new(0),
                queue: OnceLock::new(),
            }),
        }
    }

    #[must_use]
    pub fn config(&self) -> ComputeConfig {
        self.inner.config
    }

    /// Bytes of the budget held by the calls in flight now.
    #[must_use]
    pub fn bytes_in_flight(&self) -> usize {
        self.inner.bytes.load(Ordering::Acquire)
    }

    /// Admits a call whose request holds `request_bytes`: a concurrency slot and those bytes of
    /// the budget, or `overloaded` (or `batch_too_large` for a request larger than the whole
    /// budget).
    pub fn admit(&self, request_bytes: usize) -> Result<Ticket> {
        let before = self.inner.calls.fetch_add(1, Ordering::AcqRel);
        let mut ticket = Ticket { inner: self.inner.clone(), bytes: 0 };
        if before >= self.inner.config.max_concurrency {
            return Err(overloaded("too many requests in flight"));
        }
        ticket.grow(request_bytes)?;
        Ok(ticket)
    }

    fn queue(&self) -> &SyncSender<Job> {
        self.inner.queue.get_or_init(|| {
            let (tx, rx) = std::sync::mpsc::sync_channel::<Job>(self.inner.config.queue);
            let rx = Arc::new(Mutex::new(rx));
            for i in 0..self.inner.config.threads {
                let rx = rx.clone();
                let spawned = std::thread::Builder::new()
                    .name(format!("versor-compute-{i}"))
                    .spawn(move || worker(&rx));
                if let Err(e) = spawned {
                    tracing::error!(error = %e, "cannot start a compute thread");
                }
            }
            tx
        })
    }

    /// Runs `work` for a call admitted with `ticket`, where [`on_pool`] says, and gives the
    /// ticket back with the answer. The work is handed the ticket, to charge the answer it will
    /// produce to the budget before computing it. A panic inside the work is a bug of versor,
    /// never the client's fault: it is answered as such ([`panicked`]), and the ticket is
    /// released as the work unwinds.
    pub async fn run<T: Send + 'static>(
        &self,
        mut ticket: Ticket,
        op: &OpInfo,
        message_bytes: usize,
        work: impl FnOnce(&mut Ticket) -> Result<T> + Send + 'static,
    ) -> Result<(T, Ticket)> {
        if !on_pool(op, message_bytes) {
            return work(&mut ticket).map(|t| (t, ticket));
        }
        let (tx, rx) = tokio::sync::oneshot::channel();
        let job: Job = Box::new(move || {
            // The caller gave up (timed out, client gone) while this waited: skip the work.
            if tx.is_closed() {
                return;
            }
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(move || {
                let result = work(&mut ticket);
                (result, ticket)
            }));
            let _ = tx.send(outcome.map_err(|_| ()));
        });
        match self.queue().try_send(job) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => return Err(overloaded("the compute queue is full")),
            Err(TrySendError::Disconnected(_)) => {
                return Err(Error::internal("the compute pool is not running"));
            }
        }
        match rx.await {
            Ok(Ok((result, ticket))) => result.map(|t| (t, ticket)),
            Ok(Err(())) | Err(_) => Err(panicked(op)),
        }
    }
}

fn worker(rx: &Mutex<Receiver<Job>>) {
    loop {
        // The lock is held only while waiting for the next job, never while running one.
        let job = match rx.lock() {
            Ok(rx) => rx.recv(),
            Err(poisoned) => poisoned.into_inner().recv(),
        };
        match job {
            Ok(job) => job(),
            Err(_) => return,
        }
    }
}

/// The error for work that did not finish: it panicked, a bug of versor's (`internal`: 500 /
/// INTERNAL). Logged here, inside the request's span, so the line carries the request id.
fn panicked(op: &OpInfo) -> Error {
    tracing::error!(op = op.name, "operation did not complete");
    Error::internal(format!("the operation {} did not complete", op.name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compute(max_inflight_bytes: usize, max_concurrency: usize) -> Compute {
        Compute::new(ComputeConfig { threads: 1, queue: 1, max_inflight_bytes, max_concurrency })
    }

    #[test]
    fn the_budget_is_shared_and_given_back() {
        let c = compute(1000, 10);
        let a = c.admit(600).unwrap();
        assert_eq!(c.admit(500).unwrap_err().code, ErrorCode::Overloaded);
        assert_eq!(c.admit(1001).unwrap_err().code, ErrorCode::BatchTooLarge);
        let mut b = c.admit(300).unwrap();
        assert_eq!(b.grow(200).unwrap_err().code, ErrorCode::Overloaded);
        assert_eq!(c.bytes_in_flight(), 900);
        drop(a);
        b.grow(200).unwrap();
        assert_eq!(c.bytes_in_flight(), 500);
        drop(b);
        assert_eq!(c.bytes_in_flight(), 0);
    }

    #[test]
    fn concurrency_is_limited_and_given_back() {
        let c = compute(1000, 2);
        let a = c.admit(0).unwrap();
        let _b = c.admit(0).unwrap();
        assert_eq!(c.admit(0).unwrap_err().code, ErrorCode::Overloaded);
        drop(a);
        assert!(c.admit(0).is_ok());
    }

    #[test]
    fn answers_are_charged_to_their_own_call() {
        use crate::ops::{Call, ItemBytes, Limits};
        // One byte per item, plus the 1024 bytes every answer is allowed for its framing.
        let one = ItemBytes { json: 1, packed: 1 };
        let c = compute(3000, 10);
        let limits = Limits::default();
        assert!(Call::new(&limits).check_response(10_000, one, "x").is_ok(), "no call, no budget");
        let mut t = c.admit(100).unwrap();
        assert!(Call::charged(&limits, &mut t).check_response(376, one, "x").is_ok());
        assert_eq!(t.bytes(), 1500);
        let mut u = c.admit(0).unwrap();
        let e = Call::charged(&limits, &mut u).check_response(477, one, "x").unwrap_err();
        assert_eq!((e.code, e.field.as_deref()), (ErrorCode::Overloaded, Some("x")));
        drop(u);
        assert_eq!(c.bytes_in_flight(), 1500);
    }
}
