//! FMI 3.0 Co-Simulation and Model Exchange glue over the same [`Model`] trait and variable
//! tables as the FMI 2.0 layer (`lv-fmi2`): an FMU crate is still "a [`Model`] + one variable
//! table", and `lv_fmi3::export_fmi3!(Model)` exports the 75 `fmi3*` functions for it (one FMI
//! version per binary: the FMU crates build fmi2 with feature `export`, fmi3 with `export3`).
//!
//! - [`types`]: hand-written `#[repr(C)]` FMI 3.0 types (`fmi3Boolean` is C `bool`).
//! - [`instance`]: the FMI 3.0 states, one allowed-state mask per function, the logger.
//! - [`glue`]: the functions, generic over the model; [`export_fmi3!`] forwards to them.
//!
//! Nothing of the model side is repeated here: the values (dense slots, parameter
//! generations, the set checks), the step, initialization, the continuous-state API, the
//! Jacobian products, the FMU-state snapshot and its byte format, the logging policy and the
//! panic guard are lv-fmi2's version-independent [`lv_fmu_core::Core`],
//! [`lv_fmu_core::fmu_state`], [`lv_fmu_core::log::LogSwitches`] and [`lv_fmu_core::panic::guard`].
//!
//! # Behaviour
//! - **States** (standard section 2.3): instantiated → initializationMode → stepMode (CS;
//!   eventMode first when instantiated with `eventModeUsed`) or eventMode ⇄ continuousTimeMode
//!   (ME, when the table says `model_exchange`) → terminated, plus fatal. The states of
//!   configuration, reconfiguration, clock activation and intermediate update exist in the
//!   masks but are never entered (no structural parameters, clocks or intermediate updates).
//!   Every function checks its mask ([`instance::masks`], FMI 3.0.2's allowed calls row by
//!   row); a wrong-state call returns fmi3Error and logs the function, the current state and
//!   the allowed ones.
//! - **fmi3Error enters terminated** (FMI 3.0.2 section 2.3.1): whatever the cause — a refused
//!   argument, a wrong-state call, a failed model callback — an instance that returns fmi3Error
//!   is in state terminated afterwards. The values from before the call stay readable there
//!   (getters, continuous states, derivatives, FMU state); fmi3Reset (back to instantiated,
//!   start values) or fmi3SetFMUState (any saved state) recover, fmi3FreeInstance ends it.
//!   Unlike FMI 2.0 there is no error state (lv-fmi2 keeps it for the 44 fmi2 functions).
//! - **Values**: Float64, Int32 and Boolean are the table's Real, Integer and Boolean; all
//!   variables are scalars, so `nValues` must equal `nValueReferences`. The other types
//!   (Float32, Int8 … UInt64, String, Binary, Clock) have no variables: a call naming a value
//!   reference is refused with its real type ("unknown value reference" for an unknown one), a
//!   0-length call is fmi3OK. Setters check as lv-fmi2's: type, settability in the state (FMI
//!   2.0's rules, stepMode/eventMode as stepComplete), finiteness, [min, max],
//!   [`Model::check_set`]; on a refusal nothing is stored.
//! - **Refused arguments** (NULL pointer — every pointer argument is checked —, wrong count,
//!   unknown vr, wrong type, not settable, DoStep time mismatch or h ≤ 0): fmi3Error and a log
//!   line; nothing was changed by the call, the state is terminated (above). **Errors of a
//!   model callback**: the same, the log line saying how to recover.
//! - **fmi3DoStep** sets all four out-values: no event handling, no termination, no early
//!   return, `lastSuccessfulTime` = the FMU's time after the call (t + h on success).
//! - **Panics** never cross the C boundary: state fatal, logged, fmi3Fatal (NULL from the
//!   Instantiate functions).
//! - **Logging**: `logMessage(env, status, category, message)`; errors always, warnings with
//!   `logStatusWarning`/`logAll`, the rest by category; SetDebugLogging as in FMI 2.0 (0
//!   categories = all; an unknown category is an fmi3Error naming it).
//! - **FMU state**: real get/set/free/serialize/deserialize (lv-fmi2's format, marked as
//!   written by FMI 3.0: an FMI 2.0 blob is refused with a message saying so, and vice versa).
//! - **Partial derivatives** from [`Model::jacobian`] when the table says
//!   `provides_directional_derivative` (the unknowns/knowns of FMI 2.0); adjoint = the
//!   transpose of the same Jacobian; not in initialization mode (allowed there by the standard,
//!   refused by the function: no partials with respect to parameters and start values).
//! - **Model Exchange in initialization mode**: the derivatives, event indicators and states
//!   of the initial unknowns (on an initialized copy: the instance initializes on
//!   fmi3ExitInitializationMode).
//! - **Variable dependencies** of outputs and state derivatives from the table
//!   (`outputs_depend_on`, `derivatives_depend_on`; kind fmi3Dependent, element index 0).
//! - **Unsupported** (fmi3Error, logged, naming the function): Scheduled Execution
//!   (fmi3InstantiateScheduledExecution → NULL; fmi3ActivateModelPartition), configuration
//!   mode, clock intervals and shifts, fmi3GetOutputDerivatives. fmi3UpdateDiscreteStates
//!   reports no discrete-state update and no next event; fmi3EvaluateDiscreteStates is fmi3OK.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]
#![deny(clippy::undocumented_unsafe_blocks, clippy::missing_safety_doc)]

pub mod glue;
pub mod instance;
mod macros;
pub mod types;

pub use instance::{Instance, State};
#[doc(hidden)]
pub use lv_fmu_core as __core;
pub use lv_fmu_core::{Interface, Model, ModelError, ModelInfo, Values};
pub use lv_model_description;

#[doc(hidden)]
pub use pastey;

/// All 75 functions of the FMI 3.0 C API, in the order of the standard's header
/// `fmi3Functions.h`.
pub const FMI3_FUNCTIONS: [&str; 75] = [
    // common
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    // Model Exchange
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    // Co-Simulation
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    // Scheduled Execution
    "fmi3ActivateModelPartition",
];

// With `panic = "abort"` the containment (catch_unwind) would silently do nothing;
// `export_fmi3!` repeats this check in each FMU crate (whose profile decides).
#[cfg(panic = "abort")]
compile_error!(
    "lv-fmi3 must be built with panic = \"unwind\": the FMI functions catch panics and turn them into fmi3Fatal."
);

/// Expands [`export_fmi3!`] inside this crate so that clippy checks the macro body (it does
/// not lint code expanded from another crate's macro).
#[cfg(test)]
mod export_tests {
    use crate::types::fmi3Status;
    use lv_fmu_core::abi::null_model::NullModel;
    use std::ptr::{null, null_mut};

    crate::export_fmi3!(NullModel);

    #[test]
    fn exported_functions_forward_to_the_glue() {
        // SAFETY: fmi3GetVersion returns a pointer to a static NUL-terminated string.
        assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) }, c"3.0");
        // SAFETY: NULL strings and a NULL logger are allowed by the contract (and refused).
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                null(),
                null(),
                null(),
                false,
                false,
                false,
                false,
                null(),
                0,
                null_mut(),
                None,
                None,
            )
        };
        assert!(c.is_null());
        // SAFETY: a NULL instance is allowed by the contract (and refused).
        let r = unsafe { fmi3DoStep(null_mut(), 0.0, 1.0, false, null_mut(), null_mut(), null_mut(), null_mut()) };
        assert_eq!(r, fmi3Status::fmi3Error);
        // SAFETY: as above.
        assert_eq!(unsafe { fmi3GetFloat32(null_mut(), null(), 0, null_mut(), 0) }, fmi3Status::fmi3Error);
    }
}
