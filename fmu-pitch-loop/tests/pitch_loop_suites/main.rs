//! The integration tests of fmu-pitch-loop, one module per suite, linked into one test binary
//! (`cargo test --test pitch_loop_suites`; one suite: `cargo test --test pitch_loop_suites -- <module>::`).

// Tests may unwrap and panic: a failure is the test's report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod pitch_loop;
mod shared_declarations;
