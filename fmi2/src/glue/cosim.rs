//! Co-Simulation: input/output derivatives (not provided), doStep, cancelStep and the status
//! queries.

use super::ptr::out_ref;
use super::DISCARD;
use super::{ERR, OK};
use crate::instance::masks;
use crate::types::*;
use crate::Model;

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
pub const TIME_TOLERANCE: f64 = 1e-12;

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
        if !(h.is_finite() && h > 0.0) {
            return inst.error(&format!("{f}: communicationStepSize = {h} must be finite and > 0"));
        }
        let now = inst.time;
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return inst.error(&format!(
                    "{f}: currentCommunicationPoint = {t} does not match the FMU's time {now} (the previous communication point plus its step size)"
                ));
        }
        let end = t + h;
        if !end.is_finite() {
            return inst.error(&format!(
                    "{f}: currentCommunicationPoint + communicationStepSize = {t} + {h} overflows (the end time must be finite)"
                ));
        }
        if let Some(stop) = inst.stop_time {
            if end > stop + 1e-9 * stop.abs().max(1.0) {
                return inst.error(&format!("{f}: step to t = {end} goes beyond stopTime = {stop}"));
            }
        }
        inst.trace(|| format!("{f}: t = {t}, h = {h}"));
        let r = inst
            .model
            .do_step(&mut inst.values, t, h)
            .and_then(|()| crate::instance::write_continuous(&inst.model, &mut inst.values, end));
        match r {
            Ok(()) => {
                inst.time = end;
                inst.last_successful_time = end;
                inst.last_step_status = OK;
                inst.dirty = false;
                inst.sync_time();
                inst.flush_model_log();
                OK
            }
            Err(e) => {
                inst.last_step_status = ERR;
                inst.fail(&format!("{f}: step from t = {t} with h = {h} failed: {e}"))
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
            out.write(inst.last_step_status);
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
            out.write(inst.last_successful_time);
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
