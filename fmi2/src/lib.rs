//! FMI 2.0 Co-Simulation and Model Exchange glue: an FMU crate is "a [`Model`] + one variable
//! table".
//!
//! - [`types`]: hand-written `#[repr(C)]` FMI 2.0 types (no bindgen).
//! - [`Model`]: the physics-free trait an FMU implements. The glue owns the variable values
//!   ([`Values`], one vector per base type, addressed by value reference through the table).
//! - [`export_fmi2!`]: defines all 44 `fmi2*` C functions for a model. Each delegates to the
//!   generic function of the same name in [`glue`], so the logic is written and tested once.
//!
//! ```
//! use lv_fmi2::{export_fmi2, Model, ModelError, Values};
//! use lv_model_description::{ModelInfo, VarDef};
//!
//! static VARS: [VarDef; 3] = [
//!     VarDef::input("u", 0, 0.0, ""),
//!     VarDef::output("y", 1, ""),
//!     VarDef::fixed("k", 2, 1.0, "").min(0.0),
//! ];
//! static INFO: ModelInfo = ModelInfo { model_name: "integrator", model_identifier: "integrator",
//!     variables: &VARS, outputs_depend_on: &[(1, &[])], ..ModelInfo::DEFAULT };
//!
//! #[derive(Clone)]
//! struct Integrator { y: f64 }
//! impl Model for Integrator {
//!     fn info() -> &'static ModelInfo { &INFO }
//!     fn new(_: &Values) -> Self { Integrator { y: 0.0 } }
//!     fn initialize(&mut self, v: &mut Values, _t0: f64, _tf: Option<f64>) -> Result<(), ModelError> {
//!         self.y = 0.0;
//!         Ok(v.set_real(1, self.y)?)
//!     }
//!     fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), ModelError> {
//!         self.y += h * v.real(2)? * v.real(0)?;
//!         Ok(v.set_real(1, self.y)?)
//!     }
//!     fn state(&self) -> Vec<f64> { vec![self.y] }
//!     fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
//!         self.y = *s.first().ok_or("empty state")?;
//!         Ok(())
//!     }
//! }
//! export_fmi2!(Integrator);   // in the cdylib crate of the FMU
//! # fn main() {}
//! ```
//!
//! - [`core`]: the FMI-version-independent part of an instance ([`Core`]: values, model,
//!   times; checked get/set, initialization, the step, the continuous-state API, directional
//!   and adjoint products), with the logging policy ([`instance::LogSwitches`]), the setter
//!   rules ([`instance::SetPhase`]), the FMU-state snapshot ([`fmu_state::GenericSnapshot`])
//!   and the pointer helpers ([`glue::ptr`]): shared with the FMI 3.0 layer `lv-fmi3`, so that
//!   no logic exists twice.
//!
//! FMU crates declare their variables with [`variables!`] (value-reference constants, the
//! table and typed reads/writes from one entry per variable).
//!
//! # Behaviour
//! - **States** (Co-Simulation, standard 4.2.4): instantiated → initializationMode →
//!   stepComplete ⇄ (DoStep) → terminated, plus error and fatal. **Model Exchange** (3.2.3,
//!   when the table says `model_exchange`): instantiated → initializationMode → eventMode ⇄
//!   continuousTimeMode → terminated, error, fatal; the continuous states, derivatives, event
//!   indicators and nominals come from the [`Model`]'s continuous-state API, outputs and
//!   derivative variables are recomputed from (t, states, inputs) when read.
//!   → terminated, plus error and fatal. Every function checks its allowed-state mask
//!   ([`instance::masks`]); a wrong-state call returns fmi2Error and logs the function, the
//!   current state and the allowed ones.
//! - **Errors of a model callback** (`initialize`, `do_step`, `set_state`): fmi2Error, logged,
//!   and the instance goes to state *error* (only getters, FMU-state functions, Reset and
//!   FreeInstance are accepted then). **Refused arguments** (NULL pointer, unknown vr, wrong
//!   type, value not settable in this state, non-finite, outside [min, max], refused by
//!   [`Model::check_set`], DoStep time mismatch or h ≤ 0): fmi2Error and a log line, nothing is
//!   changed, the state stays as it was (the call can be corrected and repeated).
//! - **Panics** never cross the C boundary: each function body runs in `catch_unwind`; a panic
//!   puts the instance in state *fatal*, is logged, and fmi2Fatal (NULL from Instantiate) is
//!   returned. Panic messages are captured, not printed: nothing is written to stdout/stderr.
//! - **Logging** ([`instance::Instance::log`]): the logger is always called as
//!   `logger(env, name, status, category, "%s", message)`. Errors/fatal errors are always
//!   reported (category `logStatusError`); warnings when `logStatusWarning` or `logAll` is on;
//!   the call trace (`logAll`) only when `logAll` is on. `fmi2Instantiate`'s `loggingOn` turns
//!   all categories on/off; `fmi2SetDebugLogging` with 0 categories sets all, else the listed
//!   ones; an unknown category is an fmi2Error naming it.
//! - **FMU state**: get/set/free are real (a boxed [`fmu_state::Snapshot`] of the values, the
//!   model's [`Model::state`], the times and the machine state); serialization is a versioned,
//!   checksummed little-endian format tied to the FMU's token ([`fmu_state`]).
//! - **Directional derivatives** from [`Model::jacobian`] (analytic) when the table says
//!   `provides_directional_derivative`: unknowns are outputs and derivatives (ME) / outputs
//!   (CS), knowns are continuous states and inputs (ME) / inputs (CS); not in initializationMode.
//! - **Unsupported** (logged, fmi2Error): Model Exchange for a table without `model_exchange`
//!   (Instantiate with fmi2ModelExchange → NULL), fmi2SetRealInputDerivatives,
//!   fmi2GetRealOutputDerivatives, fmi2CancelStep (steps are synchronous: never in progress),
//!   String variables. fmi2GetStatus(fmi2DoStepStatus), fmi2GetRealStatus(
//!   fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated) (always false) work; the
//!   other status kinds return fmi2Discard.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#![deny(clippy::undocumented_unsafe_blocks, clippy::missing_safety_doc)]

pub mod cache;
pub mod core;
pub mod error;
pub mod fmu_state;
pub mod glue;
pub mod instance;
pub mod jacobian;
mod macros;
pub mod types;
pub mod values;
pub mod variables;

pub use cache::ParamCache;
pub use core::{CallError, Core, FmiVersion, Interface};
pub use error::{ModelError, ValueError};
pub use instance::{Instance, MachineState};
pub use jacobian::Jacobian;
pub use lv_model_description;
pub use lv_model_description::ModelInfo;
pub use values::{Scalar, Values};

#[doc(hidden)]
pub use pastey;

/// All 44 functions of the FMI 2.0 C API (common, Model Exchange, Co-Simulation), in the
/// order of the standard's header `fmi2Functions.h`.
pub const FMI2_FUNCTIONS: [&str; 44] = [
    // common
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    // Model Exchange
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
    // Co-Simulation
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// A physics-free model behind the FMI glue. The glue owns the variable values and the FMI
/// state machine; the model owns its internal state (e.g. integrator states).
///
/// Parameters may be set between `new` and `initialize`, so `initialize` and `do_step` must
/// read parameters and inputs from `values` (not rely on what `new` saw). What a model derives
/// from its parameters alone (the checked parameters, a physics object built from them) can be
/// kept in a [`ParamCache`]: rebuilt only when [`Values::parameter_generation`] changed.
pub trait Model: Sized + Clone + Send + 'static {
    /// The variable table (a `static`).
    fn info() -> &'static ModelInfo;

    /// A new model; `values` holds every variable at its start value. Also used by fmi2Reset.
    fn new(values: &Values) -> Self;

    /// At fmi2ExitInitializationMode (and, on copies, when initial unknowns are read during
    /// initialization mode): check parameters and inputs together (`Err` naming the variable
    /// and the allowed range), set the internal state, and write the initial outputs and
    /// calculated parameters into `values`.
    fn initialize(&mut self, values: &mut Values, start_time: f64, stop_time: Option<f64>) -> Result<(), ModelError>;

    /// One communication step from `t` to `t + h`: read inputs and tunable parameters from
    /// `values`, advance, write outputs. `Err` puts the FMU into the error state.
    fn do_step(&mut self, values: &mut Values, t: f64, h: f64) -> Result<(), ModelError>;

    /// Recomputes the outputs that depend directly on inputs (direct feedthrough) after inputs
    /// were set at a communication point (state stepComplete), before a getter reads them.
    /// `t` is the current communication point. Default: nothing to do (outputs depend on
    /// states only and were written by `do_step`).
    fn update_outputs(&mut self, values: &mut Values, t: f64) -> Result<(), ModelError> {
        let _ = (values, t);
        Ok(())
    }

    /// Validates one value before fmi2SetXXX stores it (the glue has already checked type,
    /// settability, finiteness and the table's [min, max]); `values` are the current values.
    /// The error should name the variable and the allowed range. Default: the variable's
    /// [`Rule`](lv_model_description::Rule) from the table ([`ModelError::check`]).
    fn check_set(&self, vr: u32, value: f64, values: &Values) -> Result<(), ModelError> {
        ModelError::check(values.var(vr)?, value)
    }

    /// Messages the model wants logged after a successful `initialize` (at
    /// fmi2ExitInitializationMode) or `do_step`: `(category, text)`, logged with status fmi2OK
    /// when that category (or `logAll`) is on; the category must be one of
    /// [`ModelInfo::log_categories`]. Drained by the glue. Default: none.
    fn take_log(&mut self) -> Vec<(&'static str, String)> {
        Vec::new()
    }

    /// Internal state, for fmi2GetFMUstate and serialization (plain numbers). Default: none
    /// (a model without internal state).
    fn state(&self) -> Vec<f64> {
        Vec::new()
    }

    // ---- Model Exchange (used when `info().model_exchange`) and the continuous-state API --
    //
    // The state vector is the table's continuous states in the order of their derivative
    // variables ([`ModelInfo::states`]); its length is `info().n_states()`. The defaults are
    // those of a model without continuous states (outputs a direct feedthrough of the inputs,
    // computed by `update_outputs`). A future closed-loop model or ME master may call these
    // directly on plain slices.

    /// The continuous states into `x` (`x.len()` = n_states). Default: none.
    fn continuous_states(&self, x: &mut [f64]) {
        let _ = x;
    }

    /// Sets the continuous states (fmi2SetContinuousStates; the glue has checked the length and
    /// that every value is finite). Default: accepts only an empty slice.
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        if x.is_empty() {
            Ok(())
        } else {
            Err(format!("{} has no continuous states, got {}", Self::info().model_name, x.len()).into())
        }
    }

    /// The state derivatives ẋ at time `t` for the current states and the inputs and
    /// parameters in `values` (`dx.len()` = n_states). Default: none.
    fn derivatives(&self, values: &Values, t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        let _ = (values, t, dx);
        Ok(())
    }

    /// The event indicators at time `t` (`z.len()` = `info().event_indicators`; an event is a
    /// sign change). Default: none.
    fn event_indicators(&self, values: &Values, t: f64, z: &mut [f64]) -> Result<(), ModelError> {
        let _ = (values, t, z);
        Ok(())
    }

    /// The analytic partial derivatives of outputs and state derivatives with respect to
    /// continuous states and inputs at time `t` (for fmi2GetDirectionalDerivative when
    /// `info().provides_directional_derivative`). Default: `None` (not provided).
    fn jacobian(&self, values: &Values, t: f64) -> Result<Option<Jacobian>, ModelError> {
        let _ = (values, t);
        Ok(None)
    }

    /// Restores a state from [`Model::state`]; `Err` if the slice has the wrong length or
    /// invalid values. Default (no internal state): accepts only an empty slice.
    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        if s.is_empty() {
            Ok(())
        } else {
            Err(ModelError::Message(format!(
                "{} has no internal state, got {} values",
                Self::info().model_name,
                s.len()
            )))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lv_model_description::VarDef;

    static VARS: [VarDef; 2] =
        [VarDef::input("u", 0, 0.0, ""), VarDef::tunable("k", 1, 1.0, "").check(|x| x > 0.0, "{name} > 0")];
    static INFO: ModelInfo =
        ModelInfo { model_name: "stateless", model_identifier: "stateless", variables: &VARS, ..ModelInfo::DEFAULT };

    #[derive(Clone)]
    struct Stateless;
    impl Model for Stateless {
        fn info() -> &'static ModelInfo {
            &INFO
        }
        fn new(_: &Values) -> Self {
            Stateless
        }
        fn initialize(&mut self, _: &mut Values, _: f64, _: Option<f64>) -> Result<(), ModelError> {
            Ok(())
        }
        fn do_step(&mut self, _: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
    }

    #[test]
    fn defaults_for_a_stateless_model() {
        let v = Values::start(&INFO);
        let mut m = Stateless::new(&v);
        assert!(m.state().is_empty());
        assert_eq!(m.set_state(&[]), Ok(()));
        let e = m.set_state(&[1.0, 2.0]).map_err(|e| e.to_string());
        assert_eq!(e, Err("stateless has no internal state, got 2 values".to_string()));
        // check_set applies the table's rule.
        assert_eq!(m.check_set(1, 2.0, &v), Ok(()));
        let e = m.check_set(1, 0.0, &v).map_err(|e| e.to_string());
        assert_eq!(e, Err("parameter `k` = 0 is not allowed: expected k > 0".to_string()));
        assert_eq!(m.check_set(0, -5.0, &v), Ok(()));
    }
}
