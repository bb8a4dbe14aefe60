//! # lv_fmu_decl — variable declarations shared by several FMUs
//!
//! One function per variable that more than one FMU declares, returning the whole table entry
//! ([`lv_fmu_core::variables::Shared`]: start, unit, range, rule, description); each FMU's
//! `lv_fmu_core::variables!` block uses it with a `shared(…)` entry that gives only the name (the
//! function's), the type and the value reference:
//!
//! ```text
//! lc0: f64 = 20 => shared(lv_fmu_decl::plant),
//! tau_a: f64 = 28 => shared(lv_fmu_decl::plant, Actuator::LagRequired),
//! ```
//!
//! - [`plant`]: the plant's variables, used by `lv_plant` and `lv_pitch_loop`;
//! - [`backstepping`]: the backstepping command, design box and manual gains, used by
//!   `lv_backstepping` and `lv_pitch_loop`.
//!
//! A crate of its own (not a module of the plant FMU): an FMU crate is a `cdylib` whose
//! `export` feature defines the `fmi2*` symbols, and `lvfmu build` builds every FMU in one
//! `cargo build --features lv-plant-fmu/export,lv-pitch-loop-fmu/export,…`, so the closed loop
//! depending on the plant FMU would link the plant's `fmi2*` symbols into its own binary. Like an
//! FMU crate it depends on lv-reference (the start values) and lv-fmi2, and on no FMU crate.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

pub mod backstepping;
pub mod plant;
