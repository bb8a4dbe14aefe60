//! One FMI 2.0 instance: lv-fmu-core's [`Instance`](lv_fmu_core::abi::Instance) over [`Fmi2`]
//! (the FMI 2.0 status, machine state, logger call and error state).
//!
//! The state machine and masks are in `machine` (re-exported here,
//! `lv_fmi2::instance::<item>`), the logger call in `log`.

mod log;
mod machine;

pub(crate) use log::call_logger;
pub use machine::{masks, MachineState};

use crate::types::*;
use lv_fmu_core::abi::FmiAbi;
use std::ffi::CStr;

/// The FMI 2.0 C interface, for lv-fmu-core's shared instance and glue.
pub struct Fmi2;

/// FMI 2.0's own fields of an instance.
pub struct Fmi2Fields {
    /// The status of the last fmi2DoStep (fmi2GetStatus(fmi2DoStepStatus)).
    pub last_step_status: fmi2Status,
}

/// One instance of model `M`, owned by the importer through an opaque `fmi2Component`.
pub type Instance<M> = lv_fmu_core::abi::Instance<Fmi2, M>;

impl FmiAbi for Fmi2 {
    type Status = fmi2Status;
    type State = MachineState;
    type Logger = fmi2CallbackFunctions;
    type Extra = Fmi2Fields;
    const MAGIC: u64 = 0x4c56_464d_5549_4e53; // "LVFMUINS"
    const OK: fmi2Status = fmi2Status::fmi2OK;
    const WARNING: fmi2Status = fmi2Status::fmi2Warning;
    const ERROR: fmi2Status = fmi2Status::fmi2Error;
    const FATAL: fmi2Status = fmi2Status::fmi2Fatal;
    const PREFIX: &'static str = "fmi2";
    const FMU_STATE: &'static str = "FMUstate";
    const FAIL_NOTE: &'static str =
        "(the FMU is now in state error: call fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance)";

    fn call_logger(logger: &fmi2CallbackFunctions, name: &CStr, status: fmi2Status, category: &str, message: &str) {
        call_logger(logger, name, status, category, message);
    }

    /// Model callback failed: the standard's error state (only getters, FMU-state functions,
    /// Reset and FreeInstance remain allowed).
    fn failed(_: MachineState) -> MachineState {
        MachineState::Error
    }

    /// FMI 2.0: a refused call leaves the state as it was.
    fn after_error(state: MachineState) -> MachineState {
        state
    }

    fn reset_extra(extra: &mut Fmi2Fields) {
        extra.last_step_status = fmi2Status::fmi2OK;
    }
}
