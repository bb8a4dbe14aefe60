//! The version-independent core of the FMUs: what an FMU is, whatever FMI version exports it.
//! An FMU crate is "a [`Model`] + one variable table"; the C interfaces of FMI 2.0 (`lv-fmi2`)
//! and FMI 3.0 (`lv-fmi3`) are thin crates over this one, each adding only its `#[repr(C)]`
//! types, its exported functions, its state machine (one allowed-state mask per function) and
//! its logger call.
//!
//! - [`Model`]: the physics-free trait an FMU implements. The core owns the variable values
//!   ([`Values`], one vector per base type, addressed by value reference through the table).
//! - [`variables!`]: each variable declared once (value-reference constants, the table, typed
//!   reads and writes); [`ParamCache`]: what a model derives from its parameters.
//! - [`core`]: one instance's version-independent part ([`Core`]: values, model, times,
//!   [`Interface`]; checked get/set, initialization, the step, the continuous-state API,
//!   directional and adjoint products), the setter rules of the states ([`settable`]), the
//!   FMU-state snapshot and its byte format ([`fmu_state`]), the logging policy ([`log`]), the
//!   panic guard ([`panic`]) and the pointer helpers of the C boundary ([`ptr`]).
//!
//! ```
//! use lv_fmu_core::{Model, ModelError, Values};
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
//! // In the cdylib crate of the FMU: `lv_fmi2::export_fmi2!(Integrator);` and/or
//! // `lv_fmi3::export_fmi3!(Integrator);`.
//! # fn main() {}
//! ```
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#![deny(clippy::undocumented_unsafe_blocks, clippy::missing_safety_doc)]

pub mod abi;
pub mod cache;
pub mod core;
pub mod error;
pub mod fmu_state;
pub mod jacobian;
pub mod log;
pub mod panic;
pub mod ptr;
pub mod settable;
pub mod values;
pub mod variables;

pub use cache::ParamCache;
pub use core::{CallError, Core, FmiVersion, Interface};
pub use error::{ModelError, ValueError};
pub use jacobian::Jacobian;
pub use lv_model_description;
pub use lv_model_description::ModelInfo;
pub use values::{Scalar, Values};

#[doc(hidden)]
pub use pastey;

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
