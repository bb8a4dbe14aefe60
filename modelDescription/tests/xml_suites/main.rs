//! The integration tests of modelDescription, one module per suite, linked into one test binary
//! (`cargo test --test xml_suites`; one suite: `cargo test --test xml_suites -- <module>::`).

// Tests may unwrap and panic: a failure is the test's report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod check;
mod common;
mod xml;
mod xml3;
