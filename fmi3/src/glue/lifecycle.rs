//! Version, logging, instantiation, free, and the life cycle (initialization, event and step
//! modes, terminate, reset, configuration mode).

use super::{Abi, OK};
use crate::instance::{call_logger, masks, Fmi3Fields, Instance, Logger3, State};
use crate::types::*;
use lv_fmu_core::abi::lifecycle_glue::{self, check_name, check_token};
use lv_fmu_core::log::CAT_ERROR;
use lv_fmu_core::panic::guard;
use lv_fmu_core::ptr::{in_slice, opt_str};
use lv_fmu_core::{Interface, Model};
use std::ffi::{c_char, CString};

/// `fmi3GetVersion`: "3.0".
pub fn get_version() -> *const c_char {
    fmi3Version.as_ptr()
}

/// What the three Instantiate functions share: checks the name, the token and the table, then
/// creates the instance (NULL and a logged message, when a logger is given, on refusal).
///
/// # Safety
/// Module contract for the strings `name`, `token_arg`, `resource_path` and the callback
/// `logger`.
#[allow(clippy::too_many_arguments)]
unsafe fn instantiate_common<M: Model>(
    f: &str,
    name: fmi3String,
    token_arg: fmi3String,
    resource_path: fmi3String,
    logging_on: bool,
    env: fmi3InstanceEnvironment,
    logger: Option<fmi3LogMessageCallback>,
    interface: Option<Interface>,
    event_mode_used: bool,
) -> fmi3Instance {
    // SAFETY: the three are NULL or NUL-terminated and readable during the call (contract,
    // "strings"); `opt_str` maps NULL to `None` and copies the rest.
    let (name, tok_given, resources) = unsafe { (opt_str(name), opt_str(token_arg), opt_str(resource_path)) };
    let logger = Logger3 { callback: logger, env };
    let refuse = |msg: String| {
        call_logger(logger, fmi3Status::fmi3Error, CAT_ERROR, &msg);
        std::ptr::null_mut()
    };
    let name = match check_name(f, name) {
        Ok(name) => name,
        Err(msg) => return refuse(msg),
    };
    let info = M::info();
    let Some(interface) = interface else {
        return refuse(format!(
            "{f}: Scheduled Execution is not supported by {} (it has no clocks or model partitions; use Co-Simulation{})",
            info.model_identifier,
            if info.model_exchange { " or Model Exchange" } else { "" }
        ));
    };
    if interface == Interface::ModelExchange && !info.model_exchange {
        return refuse(format!(
            "{f}: Model Exchange is not supported by {} (Co-Simulation only)",
            info.model_identifier
        ));
    }
    let tok = match check_token(f, "instantiationToken", tok_given.as_deref(), info) {
        Ok(tok) => tok,
        Err(msg) => return refuse(msg),
    };
    let cname = CString::new(name.replace('\0', " ")).unwrap_or_default();
    let inst = Instance::<M>::new(cname, logger, logging_on, tok, interface, resources, Fmi3Fields { event_mode_used });
    inst.trace(|| format!("{f}: {} instance of {} created", interface.name(), info.model_identifier));
    inst.into_ptr()
}

/// `fmi3InstantiateModelExchange` (only for a table with `model_exchange`).
///
/// # Safety
/// Module contract for the strings and the callback `log_message`.
pub unsafe fn instantiate_model_exchange<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
) -> fmi3Instance {
    let r = guard(|| {
        // SAFETY: this function's contract is `instantiate_common`'s.
        unsafe {
            instantiate_common::<M>(
                "fmi3InstantiateModelExchange",
                instance_name,
                instantiation_token,
                resource_path,
                logging_on,
                instance_environment,
                log_message,
                Some(Interface::ModelExchange),
                false,
            )
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateCoSimulation`. `earlyReturnAllowed` and the intermediate variables are
/// accepted and unused (steps never return early, there is no intermediate update).
///
/// # Safety
/// Module contract for the strings, the array `required_intermediate_variables` and the
/// callbacks.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    _early_return_allowed: fmi3Boolean,
    required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _intermediate_update: Option<fmi3IntermediateUpdateCallback>,
) -> fmi3Instance {
    let r = guard(|| {
        let f = "fmi3InstantiateCoSimulation";
        // SAFETY: NULL or an array of `n` value references readable during the call (contract,
        // "arrays"); `in_slice` refuses NULL and misalignment.
        if unsafe { in_slice(required_intermediate_variables, n_required_intermediate_variables) }.is_none() {
            let msg = format!(
                "{f}: requiredIntermediateVariables is NULL although {n_required_intermediate_variables} were announced"
            );
            call_logger(
                Logger3 { callback: log_message, env: instance_environment },
                fmi3Status::fmi3Error,
                CAT_ERROR,
                &msg,
            );
            return std::ptr::null_mut();
        }
        // SAFETY: this function's contract is `instantiate_common`'s.
        unsafe {
            instantiate_common::<M>(
                f,
                instance_name,
                instantiation_token,
                resource_path,
                logging_on,
                instance_environment,
                log_message,
                Some(Interface::CoSimulation),
                event_mode_used,
            )
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3InstantiateScheduledExecution`: not supported; logs why and returns NULL.
///
/// # Safety
/// Module contract for the strings and the callback `log_message`.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: Model>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: Option<fmi3LogMessageCallback>,
    _clock_update: Option<fmi3ClockUpdateCallback>,
    _lock_preemption: Option<fmi3LockPreemptionCallback>,
    _unlock_preemption: Option<fmi3UnlockPreemptionCallback>,
) -> fmi3Instance {
    let r = guard(|| {
        // SAFETY: this function's contract is `instantiate_common`'s.
        unsafe {
            instantiate_common::<M>(
                "fmi3InstantiateScheduledExecution",
                instance_name,
                instantiation_token,
                resource_path,
                logging_on,
                instance_environment,
                log_message,
                None,
                false,
            )
        }
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3FreeInstance`: NULL or an invalid pointer is ignored.
///
/// # Safety
/// Module contract for `c`; the importer does not use `c` afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi3Instance) {
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe { lifecycle_glue::free_instance::<Abi, M>(c, "fmi3FreeInstance", masks::FREE_INSTANCE) }
}

/// `fmi3SetDebugLogging`: 0 categories → all on/off, else the listed ones (lv-fmu-core's policy).
///
/// # Safety
/// Module contract for `c` and `categories` (an input array of `n_categories` strings).
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    let (f, mask) = ("fmi3SetDebugLogging", masks::SET_DEBUG_LOGGING);
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::set_debug_logging::<Abi, M>(c, f, mask, logging_on, n_categories, categories) }
}

/// `fmi3EnterInitializationMode`: the experiment (checked as fmi2SetupExperiment's), then
/// initialization mode.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_initialization_mode<M: Model>(
    c: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    let f = "fmi3EnterInitializationMode";
    on_instance!(c, f, masks::ENTER_INITIALIZATION_MODE, |inst| {
        let stop = stop_time_defined.then_some(stop_time);
        let tol = tolerance_defined.then_some(tolerance);
        if let Err(e) = inst.core.setup(tol, start_time, stop) {
            return inst.error(&format!("{f}: {e}"));
        }
        inst.state = State::InitializationMode;
        inst.core.enter_initialization();
        inst.trace(|| format!("{f}: startTime={start_time}, stopTime={stop:?}, tolerance={tol:?}"));
        OK
    })
}

/// `fmi3ExitInitializationMode`: the model's `initialize`; then Co-Simulation → stepMode (or
/// eventMode with eventModeUsed), Model Exchange → eventMode. A model error → fmi3Error (terminated).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3ExitInitializationMode";
    on_instance!(c, f, masks::EXIT_INITIALIZATION_MODE, |inst| {
        let start = inst.core.start_time;
        match inst.core.initialize() {
            Ok(()) => {
                inst.state = match inst.core.interface {
                    Interface::CoSimulation if !inst.extra.event_mode_used => State::StepMode,
                    _ => State::EventMode,
                };
                inst.trace(|| format!("{f}: initialized at t = {start}, now in {}", inst.state.name()));
                inst.flush_model_log();
                OK
            }
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// `fmi3EnterEventMode`: Model Exchange from continuousTimeMode; Co-Simulation from stepMode
/// when the instance was created with eventModeUsed.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_event_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3EnterEventMode";
    on_instance!(c, f, masks::ENTER_EVENT_MODE, |inst| {
        if inst.core.interface == Interface::CoSimulation && !inst.extra.event_mode_used {
            return inst.error(&format!(
                "{f}: this Co-Simulation instance was created with eventModeUsed = false (it never enters event mode)"
            ));
        }
        inst.state = State::EventMode;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        OK
    })
}

/// `fmi3EnterStepMode` (Co-Simulation with eventModeUsed): eventMode → stepMode.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_step_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3EnterStepMode";
    on_instance!(c, f, masks::ENTER_STEP_MODE, |inst| {
        inst.state = State::StepMode;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn terminate<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::terminate::<Abi, M>(c, "fmi3Terminate", masks::TERMINATE) }
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn reset<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: as `free_instance`.
    unsafe { lifecycle_glue::reset::<Abi, M>(c, "fmi3Reset", masks::RESET) }
}

/// `fmi3EnterConfigurationMode`: not supported (no structural parameters).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_configuration_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3EnterConfigurationMode";
    on_instance!(c, f, masks::ENTER_CONFIGURATION_MODE, |inst| {
        inst.error(&format!("{f}: not supported: {} has no structural parameters", M::info().model_identifier))
    })
}

/// `fmi3ExitConfigurationMode`: not supported (configuration mode is never entered).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn exit_configuration_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3ExitConfigurationMode";
    on_instance!(c, f, masks::EXIT_CONFIGURATION_MODE, |inst| {
        inst.error(&format!("{f}: not supported: {} has no structural parameters", M::info().model_identifier))
    })
}
