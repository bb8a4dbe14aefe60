//! The integration tests of reference, one module per suite, linked into one test binary
//! (`cargo test --test reference_suites`; one suite: `cargo test --test reference_suites -- <module>::`).

// Tests may unwrap and panic: a failure is the test's report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod case_study;
mod dd;
mod extremes;
mod integrators;
mod proof_elementary;
mod proof_interval;
mod proof_margin;
mod proof_matrix;
mod proof_phase_lyapunov;
mod proof_schur;
mod sampled;
