//! Platform and version, instantiation, logging and the life cycle (setup, initialization,
//! terminate, reset).

use super::{Abi, OK};
use crate::instance::{call_logger, Fmi2Fields, MachineState};
use crate::instance::{masks, Instance};
use crate::types::*;
use lv_fmu_core::abi::lifecycle_glue::{self, check_name, check_token};
use lv_fmu_core::panic::guard;
use lv_fmu_core::ptr::{in_slice, opt_str};
use lv_fmu_core::Interface;
use lv_fmu_core::Model;
use std::ffi::{c_char, CStr, CString};

pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr()
}

/// `fmi2Instantiate`. Returns NULL (after logging why, when a logger is available) on: NULL
/// callbacks or logger, NULL/empty instance name, fmuType neither fmi2CoSimulation nor (for a
/// table with `model_exchange`) fmi2ModelExchange, NULL or wrong
/// GUID (≠ [`token`]), or a table that fails [`check`].
///
/// # Safety
/// Module contract for the strings `instance_name`, `fmu_guid`, `fmu_resource_location` and for
/// `functions` (NULL or one readable `fmi2CallbackFunctions`).
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = guard(|| {
        let f = "fmi2Instantiate";
        // SAFETY: `functions` is NULL or points to one readable `fmi2CallbackFunctions` during
        // the call (contract, "arrays" of one element); `in_slice` refuses NULL and misaligned
        // pointers. Its fields (`Option<fn>`, a raw pointer) are valid for every bit pattern. The
        // struct is copied: the importer's need not outlive this call.
        let Some(callbacks) = unsafe { in_slice(functions, 1) }.and_then(|s| s.first().copied()) else {
            return std::ptr::null_mut();
        };
        if callbacks.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: the three are NULL or NUL-terminated and readable during the call (contract,
        // "strings"); `opt_str` maps NULL to `None` and copies the rest.
        let (name, guid, resources) =
            unsafe { (opt_str(instance_name), opt_str(fmu_guid), opt_str(fmu_resource_location)) };
        let cname = CString::new(name.clone().unwrap_or_default().replace('\0', " ")).unwrap_or_default();
        let refuse = |msg: String| {
            let shown: &CStr = if cname.as_bytes().is_empty() { c"?" } else { &cname };
            call_logger(&callbacks, shown, fmi2Status::fmi2Error, lv_fmu_core::log::CAT_ERROR, &msg);
            std::ptr::null_mut()
        };
        if let Err(msg) = check_name(f, name) {
            return refuse(msg);
        }
        let info = M::info();
        let interface = if fmu_type == fmi2Type::fmi2ModelExchange {
            if !info.model_exchange {
                return refuse(format!(
                    "{f}: fmuType fmi2ModelExchange is not supported by {} (Co-Simulation only)",
                    info.model_identifier
                ));
            }
            Interface::ModelExchange
        } else if fmu_type == fmi2Type::fmi2CoSimulation {
            Interface::CoSimulation
        } else {
            return refuse(format!(
                "{f}: invalid fmuType {} (expected fmi2ModelExchange = 0 or fmi2CoSimulation = 1)",
                fmu_type.0
            ));
        };
        let tok = match check_token(f, "fmuGUID", guid.as_deref(), info) {
            Ok(tok) => tok,
            Err(msg) => return refuse(msg),
        };
        let fields = Fmi2Fields { last_step_status: fmi2Status::fmi2OK };
        let inst =
            Instance::<M>::new(cname.clone(), callbacks, logging_on != fmi2False, tok, interface, resources, fields);
        inst.trace(|| format!("{f}: {} instance of {} created", interface.name(), info.model_identifier));
        inst.into_ptr()
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL or an invalid pointer is ignored.
///
/// # Safety
/// Module contract for `c`; the importer does not use `c` afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe { lifecycle_glue::free_instance::<Abi, M>(c, "fmi2FreeInstance", masks::FREE_INSTANCE) }
}

/// # Safety
/// Module contract for `c` and `categories` (an input array of `n_categories` strings).
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let (f, mask, on) = ("fmi2SetDebugLogging", masks::SET_DEBUG_LOGGING, logging_on != fmi2False);
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::set_debug_logging::<Abi, M>(c, f, mask, on, n_categories, categories) }
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

/// # Safety
/// Module contract for `c`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetupExperiment";
    on_instance!(c, f, masks::SETUP_EXPERIMENT, |inst| {
        let stop = (stop_time_defined != fmi2False).then_some(stop_time);
        let tol = (tolerance_defined != fmi2False).then_some(tolerance);
        if let Err(e) = inst.core.setup(tol, start_time, stop) {
            return inst.error(&format!("{f}: {e}"));
        }
        inst.trace(|| format!("{f}: startTime={start_time}, stopTime={stop:?}, tolerance={tol:?}"));
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2EnterInitializationMode";
    on_instance!(c, f, masks::ENTER_INITIALIZATION_MODE, |inst| {
        inst.state = MachineState::InitializationMode;
        inst.core.enter_initialization();
        inst.trace(|| f.to_string());
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2ExitInitializationMode";
    on_instance!(c, f, masks::EXIT_INITIALIZATION_MODE, |inst| {
        let start = inst.core.start_time;
        match inst.core.initialize() {
            Ok(()) => {
                inst.state = match inst.core.interface {
                    Interface::CoSimulation => MachineState::StepComplete,
                    Interface::ModelExchange => MachineState::EventMode,
                };
                inst.trace(|| format!("{f}: initialized at t = {start}"));
                inst.flush_model_log();
                OK
            }
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::terminate::<Abi, M>(c, "fmi2Terminate", masks::TERMINATE) }
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::reset::<Abi, M>(c, "fmi2Reset", masks::RESET) }
}
