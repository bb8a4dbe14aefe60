//! Model Exchange (standard section 3.2) and the discrete-state functions. The continuous states,
//! derivatives, event indicators and nominals are lv-fmu-core's [`Core`](lv_fmu_core::Core) (the same
//! order, [`ModelInfo::states`](lv_model_description::ModelInfo::states), as FMI 2.0). These
//! FMUs have no discrete states and no time events: fmi3UpdateDiscreteStates reports nothing
//! to do.

use super::{null_arg, OK};
use crate::instance::{masks, Instance, State};
use crate::types::*;
use lv_fmu_core::ptr::{in_slice, out_ref, out_slice};
use lv_fmu_core::{CallError, Model};

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    let f = "fmi3EnterContinuousTimeMode";
    on_instance!(c, f, masks::ENTER_CONTINUOUS_TIME_MODE, |inst| {
        inst.state = State::ContinuousTimeMode;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        OK
    })
}

/// # Safety
/// Module contract for `c` and the out-pointers.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let f = "fmi3CompletedIntegratorStep";
    on_instance!(c, f, masks::COMPLETED_INTEGRATOR_STEP, |inst| {
        // SAFETY: both are NULL or writable during the call (contract, "out-pointers").
        let (a, b) = unsafe { (out_ref(enter_event_mode), out_ref(terminate_simulation)) };
        let Some(a) = a else { return inst.error(&format!("{f}: enterEventMode is NULL")) };
        let Some(b) = b else { return inst.error(&format!("{f}: terminateSimulation is NULL")) };
        a.write(false);
        b.write(false);
        inst.core.last_successful_time = inst.core.time;
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn set_time<M: Model>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    let f = "fmi3SetTime";
    on_instance!(c, f, masks::SET_TIME, |inst| {
        if !time.is_finite() {
            return inst.error(&format!("{f}: time = {time} is not finite"));
        }
        if time < inst.core.start_time {
            return inst.error(&format!("{f}: time = {time} is before startTime = {}", inst.core.start_time));
        }
        inst.core.time = time;
        inst.core.dirty = true;
        inst.core.sync_time();
        OK
    })
}

fn check_count<M: Model>(inst: &Instance<M>, f: &str, what: &str, n: usize, expected: usize) -> Result<(), fmi3Status> {
    inst.core.check_count(what, n, expected).map_err(|e| inst.error(&format!("{f}: {e}")))
}

/// # Safety
/// Module contract for `c` and `x` (an input array of `nx` elements).
pub unsafe fn set_continuous_states<M: Model>(c: fmi3Instance, x: *const fmi3Float64, nx: usize) -> fmi3Status {
    let f = "fmi3SetContinuousStates";
    on_instance!(c, f, masks::SET_CONTINUOUS_STATES, |inst| {
        if let Err(s) = check_count(inst, f, "nContinuousStates", nx, inst.core.n_states()) {
            return s;
        }
        // SAFETY: NULL or an array of `nx` elements readable during the call (contract, "arrays").
        let Some(xs) = (unsafe { in_slice(x, nx) }) else { return null_arg(inst, f, "continuousStates[]", nx) };
        match inst.core.set_continuous_states(xs) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `derivatives` (an output array of `nx` elements).
pub unsafe fn get_continuous_state_derivatives<M: Model>(
    c: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    let f = "fmi3GetContinuousStateDerivatives";
    on_instance!(c, f, masks::GET_DERIVATIVES, |inst| {
        if let Err(s) = check_count(inst, f, "nContinuousStates", nx, inst.core.n_states()) {
            return s;
        }
        // SAFETY: NULL or writable for `nx` elements during the call (contract, "arrays").
        let Some(out) = (unsafe { out_slice(derivatives, nx) }) else {
            return null_arg(inst, f, "derivatives[]", nx);
        };
        match inst.core.derivatives(inst.state == State::InitializationMode, out) {
            Ok(()) => OK,
            Err(CallError::Refused(e)) => inst.error(&format!("{f}: {e}")),
            Err(CallError::Failed(e)) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `indicators` (an output array of `ni` elements).
pub unsafe fn get_event_indicators<M: Model>(c: fmi3Instance, indicators: *mut fmi3Float64, ni: usize) -> fmi3Status {
    let f = "fmi3GetEventIndicators";
    on_instance!(c, f, masks::GET_EVENT_INDICATORS, |inst| {
        let n = M::info().event_indicators as usize;
        if let Err(s) = check_count(inst, f, "nEventIndicators", ni, n) {
            return s;
        }
        // SAFETY: NULL or writable for `ni` elements during the call (contract, "arrays").
        let Some(out) = (unsafe { out_slice(indicators, ni) }) else {
            return null_arg(inst, f, "eventIndicators[]", ni);
        };
        match inst.core.event_indicators(inst.state == State::InitializationMode, out) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `x` (an output array of `nx` elements).
pub unsafe fn get_continuous_states<M: Model>(c: fmi3Instance, x: *mut fmi3Float64, nx: usize) -> fmi3Status {
    let f = "fmi3GetContinuousStates";
    on_instance!(c, f, masks::GET_CONTINUOUS_STATES, |inst| {
        if let Err(s) = check_count(inst, f, "nContinuousStates", nx, inst.core.n_states()) {
            return s;
        }
        // SAFETY: NULL or writable for `nx` elements during the call (contract, "arrays").
        let Some(out) = (unsafe { out_slice(x, nx) }) else { return null_arg(inst, f, "continuousStates[]", nx) };
        if let Err(s) = inst.refresh(f) {
            return s;
        }
        inst.core.continuous_states(inst.state == State::InitializationMode, out);
        OK
    })
}

/// # Safety
/// Module contract for `c` and `nominals` (an output array of `nx` elements).
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    let f = "fmi3GetNominalsOfContinuousStates";
    on_instance!(c, f, masks::GET_NOMINALS, |inst| {
        if let Err(s) = check_count(inst, f, "nContinuousStates", nx, inst.core.n_states()) {
            return s;
        }
        // SAFETY: NULL or writable for `nx` elements during the call (contract, "arrays").
        let Some(out) = (unsafe { out_slice(nominals, nx) }) else { return null_arg(inst, f, "nominals[]", nx) };
        inst.core.nominals(out);
        OK
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `n`.
pub unsafe fn get_number_of_event_indicators<M: Model>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    let f = "fmi3GetNumberOfEventIndicators";
    on_instance!(c, f, masks::GET_NUMBER_OF, |inst| {
        // SAFETY: NULL or writable during the call (contract, "out-pointers").
        let Some(out) = (unsafe { out_ref(n) }) else { return inst.error(&format!("{f}: nEventIndicators is NULL")) };
        out.write(M::info().event_indicators as usize);
        OK
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `n`.
pub unsafe fn get_number_of_continuous_states<M: Model>(c: fmi3Instance, n: *mut usize) -> fmi3Status {
    let f = "fmi3GetNumberOfContinuousStates";
    on_instance!(c, f, masks::GET_NUMBER_OF, |inst| {
        // SAFETY: NULL or writable during the call (contract, "out-pointers").
        let Some(out) = (unsafe { out_ref(n) }) else { return inst.error(&format!("{f}: nContinuousStates is NULL")) };
        out.write(inst.core.n_states());
        OK
    })
}

/// `fmi3EvaluateDiscreteStates`: no discrete states, nothing to evaluate (fmi3OK).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn evaluate_discrete_states<M: Model>(c: fmi3Instance) -> fmi3Status {
    on_instance!(c, "fmi3EvaluateDiscreteStates", masks::EVALUATE_DISCRETE_STATES, |_| OK)
}

/// `fmi3UpdateDiscreteStates`: no discrete states, no time events: every flag false.
///
/// # Safety
/// Module contract for `c` and the six out-pointers.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Model>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_of_continuous_states_changed: *mut fmi3Boolean,
    values_of_continuous_states_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = "fmi3UpdateDiscreteStates";
    on_instance!(c, f, masks::UPDATE_DISCRETE_STATES, |inst| {
        // SAFETY: each is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let flags = unsafe {
            [
                ("discreteStatesNeedUpdate", out_ref(discrete_states_need_update)),
                ("terminateSimulation", out_ref(terminate_simulation)),
                ("nominalsOfContinuousStatesChanged", out_ref(nominals_of_continuous_states_changed)),
                ("valuesOfContinuousStatesChanged", out_ref(values_of_continuous_states_changed)),
                ("nextEventTimeDefined", out_ref(next_event_time_defined)),
            ]
        };
        // SAFETY: as above.
        let Some(t) = (unsafe { out_ref(next_event_time) }) else {
            return inst.error(&format!("{f}: nextEventTime is NULL"));
        };
        if let Some((name, _)) = flags.iter().find(|(_, p)| p.is_none()) {
            return inst.error(&format!("{f}: {name} is NULL"));
        }
        for (_, p) in flags {
            if let Some(p) = p {
                p.write(false);
            }
        }
        t.write(0.0);
        OK
    })
}
