//! The FMI 2.0 C ABI (Co-Simulation and Model Exchange) of the FMUs, over the version-independent
//! core `lv-fmu-core` (the [`Model`](lv_fmu_core::Model) trait, the variable tables and values,
//! the instance [`Core`](lv_fmu_core::Core), FMU-state snapshots, the logging policy, the panic
//! guard): what this crate adds is what FMI 2.0 alone has.
//!
//! - [`types`]: hand-written `#[repr(C)]` FMI 2.0 types (no bindgen).
//! - [`glue`]: the 44 functions, generic over the model; [`export_fmi2!`] defines the `fmi2*` C
//!   symbols for one model, each delegating to the generic function of the same name, so the
//!   logic is written and tested once. In the cdylib crate of an FMU:
//!   `lv_fmi2::export_fmi2!(MyModel);`
//! - [`instance`]: one FMI 2.0 instance (a [`Core`](lv_fmu_core::Core) plus the machine state,
//!   the callbacks, the log switches), the Co-Simulation and Model Exchange state machines (one
//!   allowed-state mask per function), the logger call.
//! - [`snapshot`]: the FMU state of this interface (the core's snapshot over the FMI 2.0
//!   machine states).
//!
//! # Behaviour
//! - **States** (Co-Simulation, standard 4.2.4): instantiated → initializationMode →
//!   stepComplete ⇄ (DoStep) → terminated, plus error and fatal. **Model Exchange** (3.2.3,
//!   when the table says `model_exchange`): instantiated → initializationMode → eventMode ⇄
//!   continuousTimeMode → terminated, error, fatal; the continuous states, derivatives, event
//!   indicators and nominals come from the [`Model`](lv_fmu_core::Model)'s continuous-state API, outputs and
//!   derivative variables are recomputed from (t, states, inputs) when read.
//!   → terminated, plus error and fatal. Every function checks its allowed-state mask
//!   ([`instance::masks`]); a wrong-state call returns fmi2Error and logs the function, the
//!   current state and the allowed ones.
//! - **Errors of a model callback** (`initialize`, `do_step`, `set_state`): fmi2Error, logged,
//!   and the instance goes to state *error* (only getters, FMU-state functions, Reset and
//!   FreeInstance are accepted then). **Refused arguments** (NULL pointer, unknown vr, wrong
//!   type, value not settable in this state, non-finite, outside [min, max], refused by
//!   [`Model::check_set`](lv_fmu_core::Model::check_set), DoStep time mismatch or h ≤ 0): fmi2Error and a log line, nothing is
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
//! - **FMU state**: get/set/free are real (a boxed [`snapshot::Snapshot`] of the values, the
//!   model's [`Model::state`](lv_fmu_core::Model::state), the times and the machine state);
//!   serialization is a versioned, checksummed little-endian format tied to the FMU's token
//!   ([`lv_fmu_core::fmu_state`]).
//! - **Directional derivatives** from [`Model::jacobian`](lv_fmu_core::Model::jacobian) (analytic) when the table says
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

pub mod glue;
pub mod instance;
mod macros;
pub mod snapshot;
pub mod types;

pub use instance::{Instance, MachineState};

#[doc(hidden)]
pub use lv_fmu_core as __core;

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
