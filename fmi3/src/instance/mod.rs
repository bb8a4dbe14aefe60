//! One FMI 3.0 instance: lv-fmu-core's [`Instance`](lv_fmu_core::abi::Instance) over [`Fmi3`]
//! (the FMI 3.0 status, machine state and logger; every fmi3Error enters terminated, FMI 3.0.2
//! section 2.3.1) with the Co-Simulation option eventModeUsed.

mod machine;

pub use machine::{masks, State};

use crate::types::*;
use lv_fmu_core::abi::FmiAbi;
use std::ffi::{CStr, CString};

/// The FMI 3.0 C interface, for lv-fmu-core's shared instance and glue.
pub struct Fmi3;

/// The importer's logger and its instance environment.
#[derive(Clone, Copy)]
pub struct Logger3 {
    pub callback: Option<fmi3LogMessageCallback>,
    pub env: fmi3InstanceEnvironment,
}

/// FMI 3.0's own fields of an instance.
pub struct Fmi3Fields {
    /// Co-Simulation: the importer handles events in event mode (fmi3InstantiateCoSimulation's
    /// eventModeUsed).
    pub event_mode_used: bool,
}

/// One FMI 3.0 instance of model `M`, owned by the importer through an opaque `fmi3Instance`.
pub type Instance<M> = lv_fmu_core::abi::Instance<Fmi3, M>;

/// Sends one message to an FMI 3.0 logger (not variadic: no format string is involved).
pub(crate) fn call_logger(logger: Logger3, status: fmi3Status, category: &str, message: &str) {
    if let Some(callback) = logger.callback {
        let cat = CString::new(category.replace('\0', " ")).unwrap_or_default();
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: `callback` is the importer's non-NULL `fmi3LogMessageCallback` (checked by the
        // `if let`), callable with this signature for the instance's lifetime (FMI contract),
        // with the importer's own `instanceEnvironment`; category and message are NUL-terminated
        // C strings that live until after the call.
        unsafe { callback(logger.env, status, cat.as_ptr(), msg.as_ptr()) };
    }
}

impl FmiAbi for Fmi3 {
    type Status = fmi3Status;
    type State = State;
    type Logger = Logger3;
    type Extra = Fmi3Fields;
    const MAGIC: u64 = 0x4c56_464d_5533_494e; // "LVFMU3IN"
    const OK: fmi3Status = fmi3Status::fmi3OK;
    const WARNING: fmi3Status = fmi3Status::fmi3Warning;
    const ERROR: fmi3Status = fmi3Status::fmi3Error;
    const FATAL: fmi3Status = fmi3Status::fmi3Fatal;
    const PREFIX: &'static str = "fmi3";
    const FMU_STATE: &'static str = "FMUState";
    const FAIL_NOTE: &'static str = "(the FMU is now in state terminated: the values before the call stay readable; call fmi3Reset, fmi3SetFMUState or fmi3FreeInstance)";

    fn call_logger(logger: &Logger3, _name: &CStr, status: fmi3Status, category: &str, message: &str) {
        call_logger(*logger, status, category, message);
    }

    /// A model callback failed: the state becomes terminated, as after every fmi3Error
    /// ([`FmiAbi::after_error`]).
    fn failed(state: State) -> State {
        state
    }

    /// After a call returned fmi3Error: FMI 3.0.2 section 2.3.1, "If any function called in
    /// super state FMU State Settable returns fmi3Error, the FMU enters state Terminated" (a
    /// refused argument and an illegal call sequence too; fatal is outside that super state).
    fn after_error(state: State) -> State {
        if state != State::Fatal {
            State::Terminated
        } else {
            state
        }
    }

    fn reset_extra(_: &mut Fmi3Fields) {}
}
