//! The integration tests of tools, one module per suite, linked into one test binary
//! (`cargo test --test lvfmu_suites`; one suite: `cargo test --test lvfmu_suites -- <module>::`).

// Tests may unwrap and panic: a failure is the test's report.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod certify;
mod certify_prove;
mod common;
mod design_cli;
mod docs;
mod docs_links;
mod fmi_rs_loops;
mod fmu;
mod gain_study;
mod house;
mod installed;
mod master;
mod me_master;
mod monte_carlo;
mod monte_carlo_me;
mod platforms;
mod platforms_common;
mod platforms_zig;
mod readme_cli;
mod report_paths;
mod ssp;
