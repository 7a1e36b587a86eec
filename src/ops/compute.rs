//! Where an operation's work runs, decided in one place for both doors from the table's
//! [`Work`](super::Work) column and the size of the message.
//!
//! Light work on small messages runs where it was read: a hop to another thread would cost
//! more than the work. Everything else goes to tokio's blocking pool, so that one large batch
//! or a `random` of many rotations cannot stall the async workers serving everyone else.

use super::{OpInfo, Work};
use crate::error::{Error, Result};

/// Messages (HTTP bodies, encoded gRPC requests) above this size are parsed and computed on the
/// blocking pool whatever the operation: parsing them alone takes longer than a thread hop.
pub const LARGE_MESSAGE_BYTES: usize = 64 * 1024;

/// Whether a request of `message_bytes` for `op` runs on the blocking pool.
#[must_use]
pub fn on_pool(op: &OpInfo, message_bytes: usize) -> bool {
    op.work == Work::Heavy || message_bytes > LARGE_MESSAGE_BYTES
}

/// Runs `work` where [`on_pool`] says. A panic inside it is a bug of versor, never the
/// client's fault: it is answered as such ([`panicked`]).
pub async fn run<T: Send + 'static>(
    op: &OpInfo,
    message_bytes: usize,
    work: impl FnOnce() -> Result<T> + Send + 'static,
) -> Result<T> {
    if !on_pool(op, message_bytes) {
        return work();
    }
    match tokio::task::spawn_blocking(work).await {
        Ok(result) => result,
        Err(e) => Err(panicked(op, &e)),
    }
}

/// The error for work that did not finish: it panicked or was cancelled, a bug of versor's
/// (`internal`: 500 / INTERNAL). Logged here, inside the request's span, so the line carries
/// the request id.
fn panicked(op: &OpInfo, e: &tokio::task::JoinError) -> Error {
    tracing::error!(op = op.name, error = %e, "operation did not complete");
    Error::internal(format!("the operation {} did not complete", op.name))
}
