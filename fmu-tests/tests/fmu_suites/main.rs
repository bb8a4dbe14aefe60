//! The integration tests of fmu-tests, one module per suite, linked into one test binary
//! (`cargo test --test fmu_suites`; one suite: `cargo test --test fmu_suites -- <module>::`).

// Tests may unwrap and panic: a failure is the test's report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod closed_loop;
mod conformance;
mod conformance3;
mod design_box;
mod fmi2_abi;
mod fmi2_glue;
mod fmi3_arrays;
mod fmi3_exports;
mod fmi3_lifecycle;
mod fmi3_masks;
mod fmi3_values_state;
mod fuzz_calls;
mod fuzz_calls3;
mod model_exchange;
mod state_blob_fuzz;
mod state_blob_fuzz3;
mod threads_so;
mod xml3;
