//! The service's only unsafe code, each call audited here: two calls to libc for the open-file
//! limit and one to mimalloc's C API. The package denies `unsafe_code` (Cargo.toml); this
//! module alone is allowed it, so a new unsafe block anywhere else fails the build.
#![allow(unsafe_code)]

/// The process's open-file limit (`RLIMIT_NOFILE`), or `None` when it cannot be read.
#[cfg(unix)]
pub(crate) fn open_file_limit() -> Option<libc::rlimit> {
    let mut lim = libc::rlimit { rlim_cur: 0, rlim_max: 0 };
    // SAFETY: getrlimit writes one `rlimit` through the pointer, and `lim` is one, alive and
    // exclusively borrowed for the call.
    let rc = unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &raw mut lim) };
    (rc == 0).then_some(lim)
}

/// Sets the open-file limit; whether the kernel took it.
#[cfg(unix)]
pub(crate) fn set_open_file_limit(lim: libc::rlimit) -> bool {
    // SAFETY: setrlimit only reads one `rlimit` through the pointer, which points at `lim`.
    unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raw const lim) == 0 }
}

// Part of mimalloc's C API, linked in by libmimalloc-sys, which declares the function but not
// the option below.
unsafe extern "C" {
    fn mi_option_set(option: std::ffi::c_int, value: std::ffi::c_long);
}

/// `mi_option_purge_delay`: its place in `mi_option_e`, the same in the v2 and v3 headers of
/// the locked libmimalloc-sys (0.1.49).
const MI_OPTION_PURGE_DELAY: std::ffi::c_int = 15;

/// mimalloc gives freed memory back to the OS lazily: 10 ms after the free by default, but only
/// when the thread that owns the pages allocates or frees again. A compute or async worker that
/// goes idle after a burst of large batches then keeps its pages for good: 246 MiB resident 10 s
/// after a load that peaked at 252, against 66 idle (scripts/soak/memory.sh). Purging at once
/// returns them as they are freed (59 MiB after, the same load). `MIMALLOC_PURGE_DELAY` in the
/// environment, which mimalloc reads itself, still wins. Called by `main` before anything
/// allocates much.
pub fn return_freed_memory_at_once() {
    if std::env::var_os("MIMALLOC_PURGE_DELAY").is_none() {
        // SAFETY: sets one integer option; mimalloc allows it at any time, from any thread,
        // and both arguments are plain integers of the C signature.
        unsafe { mi_option_set(MI_OPTION_PURGE_DELAY, 0) };
    }
}
