//! # lv-fmu-tests — the shared test harness of the FMU crates
//!
//! - [`log`]: the one recording logger (the FMI 2.0 logger callback, with its entries);
//! - [`glue`]: one instance of any `lv_fmu_core::Model` driven through lv-fmi2's public glue
//!   functions ([`glue::Fmu`]), the XML check through fmpy, the FMUs' integrator scheme;
//! - [`calls`]: the 44 FMI 2.0 functions behind one trait, implemented in-process
//!   ([`calls::Glue`]) and over a dlopen'ed binary ([`calls::Lib`]), the standard's state table;
//! - [`calls3`]: the 75 FMI 3.0 functions behind one trait, in-process ([`calls3::Glue3`])
//!   and over a dlopen'ed FMI 3.0 binary ([`calls3::Lib3`]), an instance wrapper, the states;
//! - [`so`]: the packaged FMU binaries loaded with libloading (threads test, valgrind driver);
//! - [`demo`]: lv-fmi2's physics-free demo model ("integrator") and its harness;
//! - [`demo3`]: lv-fmi3's demo models ("lag" and two stateless ones) and their harness.
//!
//! This lib depends on no FMU crate: every FMU crate uses it as a dev-dependency. The
//! cross-FMU suites in `tests/` reach the FMUs through the registry (`lv-fmus`).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
// The harness passes FMU states (`fmi2FMUstate`, opaque handles the FMU made) through to the
// FMU as a host does, and several tests pass invalid ones on purpose to check the refusals: the
// functions taking them are safe wrappers by design.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod calls;
pub mod calls3;
pub mod demo;
pub mod demo3;
pub mod glue;
pub mod log;
pub mod so;

/// Plausible values of the inputs of the workspace's FMUs, by name: an FMU gets those of its
/// inputs that appear here (the plant `delta_c`; an autopilot `theta`, `q`, `theta_c`).
pub const PLAUSIBLE_INPUTS: [(&str, f64); 4] = [("delta_c", 0.01), ("theta", 0.1), ("q", 0.02), ("theta_c", 0.3)];

/// The entries of [`PLAUSIBLE_INPUTS`] that are inputs of `info`.
pub fn plausible_inputs(info: &lv_fmu_core::lv_model_description::ModelInfo) -> Vec<(&'static str, f64)> {
    use lv_fmu_core::lv_model_description::Causality;
    PLAUSIBLE_INPUTS
        .into_iter()
        .filter(|(n, _)| info.var_by_name(n).is_some_and(|v| v.causality == Causality::Input))
        .collect()
}
