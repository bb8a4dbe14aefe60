//! Co-Simulation: input/output derivatives (not provided), doStep, cancelStep and the status
//! queries.

use super::DISCARD;
use super::{ERR, OK};
use crate::instance::masks;
use crate::types::*;
use lv_fmu_core::ptr::out_ref;
use lv_fmu_core::Model;

/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetRealInputDerivatives";
    on_instance!(c, f, masks::SET_REAL_INPUT_DERIVATIVES, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (canInterpolateInputs=\"false\")"))
    })
}

/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetRealOutputDerivatives";
    on_instance!(c, f, masks::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (maxOutputDerivativeOrder=\"0\")"))
    })
}

/// Relative tolerance on `currentCommunicationPoint` against the FMU's own time.
pub use lv_fmu_core::core::TIME_TOLERANCE;

/// # Safety
/// Module contract for `c`.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2DoStep";
    let (t, h) = (current_communication_point, communication_step_size);
    on_instance!(c, f, masks::DO_STEP, |inst| {
        if let Err(e) = inst.core.check_step(t, h) {
            return inst.error(&format!("{f}: {e}"));
        }
        inst.trace(|| format!("{f}: t = {t}, h = {h}"));
        match inst.core.advance(t, h) {
            Ok(()) => {
                inst.extra.last_step_status = OK;
                inst.flush_model_log();
                OK
            }
            Err(e) => {
                inst.extra.last_step_status = ERR;
                inst.fail(&format!("{f}: {e}"))
            }
        }
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // Steps are synchronous: the instance is never in stepInProgress, so the mask refuses it.
    on_instance!(c, "fmi2CancelStep", masks::CANCEL_STEP, |_| OK)
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    let f = "fmi2GetStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2DoStepStatus {
            out.write(inst.extra.last_step_status);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_real_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    let f = "fmi2GetRealStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2LastSuccessfulTime {
            out.write(inst.core.last_successful_time);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` (`value` is only compared with NULL).
pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    let f = "fmi2GetIntegerStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        if value.is_null() {
            return inst.error(&format!("{f}: value is NULL"));
        }
        inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
        DISCARD
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    let f = "fmi2GetBooleanStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2Terminated {
            // The FMU never asks the master to end the simulation.
            out.write(fmi2False);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` (`value` is only compared with NULL).
pub unsafe fn get_string_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    let f = "fmi2GetStringStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        if value.is_null() {
            return inst.error(&format!("{f}: value is NULL"));
        }
        inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
        DISCARD
    })
}
