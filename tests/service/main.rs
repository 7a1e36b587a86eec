//! The service's integration tests, as one test binary: each module was a test file (and a
//! binary linking the whole service) of its own. Run one module with `cargo test --test service
//! http::`, one test with its full name (`cargo test --test service grpc::lecture_multiply`).
//!
//! The tests of one process share its process-wide state, so none of them may depend on being
//! alone in it:
//! - the metrics registry: a scrape of `/metrics` holds every test's requests, so tests compare
//!   a scrape with an earlier one and ask for "at least" (operate.rs);
//! - the `tracing` subscriber: operate.rs installs one that captures access lines (every test's,
//!   from then on), and finds its own by request id;
//! - the OTLP exporter, installable once: operate.rs's receiver gets the spans of every test's
//!   requests while its test runs, and keeps those of its own trace; after that test the
//!   exporter is gone with its runtime, and spans are dropped;
//! - the environment, the working directory, rlimits and signals: no test here changes them for
//!   itself; those that need a file-descriptor limit or a signal run the `versor` binary.
//!
//! A test that does depend on it is a binary of its own: tests/metrics_memory.rs measures the
//! process's resident size and counts a metric exactly.

#[path = "../common/mod.rs"]
mod common;

mod batch_equivalence;
mod binary;
mod cli;
mod conformance;
mod conformance_exec;
mod connections;
mod corpus_core;
mod deploy;
mod docs_examples;
mod exact_cases;
mod examples;
mod fuzz_replay;
mod grpc;
mod grpc_bytes;
mod grpc_corpus;
mod hostile;
mod http;
mod motion;
mod operate;
mod pages;
mod playground;
mod props_doors;
mod retry;
mod tls;
