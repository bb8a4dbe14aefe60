//! Model Exchange (FMI 2.0 section 3.2) and fmi2GetDirectionalDerivative.
//!
//! The continuous states, derivatives and event indicators come from the [`Model`]'s
//! continuous-state API; outputs and the derivative variables are recomputed from (t, states,
//! inputs) when a getter needs them (`Instance::refresh_initial_values`). These FMUs have no
//! discrete states and no time events: fmi2NewDiscreteStates reports nothing to do, and an
//! event (a sign change of an event indicator) only restarts the importer's integrator.

use super::null_arg;
use super::OK;
use crate::instance::{masks, Instance, MachineState};
use crate::types::*;
use lv_fmu_core::ptr::{in_slice, out_ref, out_slice};
use lv_fmu_core::CallError;
use lv_fmu_core::Model;

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_event_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2EnterEventMode";
    on_instance!(c, f, masks::ENTER_EVENT_MODE, |inst| {
        inst.state = MachineState::EventMode;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        OK
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `event_info`.
pub unsafe fn new_discrete_states<M: Model>(c: fmi2Component, event_info: *mut fmi2EventInfo) -> fmi2Status {
    let f = "fmi2NewDiscreteStates";
    on_instance!(c, f, masks::NEW_DISCRETE_STATES, |inst| {
        // SAFETY: `event_info` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(event_info) }) else {
            return inst.error(&format!("{f}: fmi2eventInfo is NULL"));
        };
        // No discrete states, no time events: the event iteration ends at once.
        out.write(fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2False,
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2False,
            nextEventTime: 0.0,
        });
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2EnterContinuousTimeMode";
    on_instance!(c, f, masks::ENTER_CONTINUOUS_TIME_MODE, |inst| {
        inst.state = MachineState::ContinuousTimeMode;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        OK
    })
}

/// # Safety
/// Module contract for `c` and the out-pointers `enter_event_mode`, `terminate_simulation`.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2CompletedIntegratorStep";
    on_instance!(c, f, masks::COMPLETED_INTEGRATOR_STEP, |inst| {
        // SAFETY: both are NULL or writable during the call (contract, "out-pointers"); `out_ref`
        // refuses NULL and misalignment.
        let (a, b) = unsafe { (out_ref(enter_event_mode), out_ref(terminate_simulation)) };
        let Some(a) = a else { return inst.error(&format!("{f}: enterEventMode is NULL")) };
        let Some(b) = b else { return inst.error(&format!("{f}: terminateSimulation is NULL")) };
        a.write(fmi2False);
        b.write(fmi2False);
        inst.core.last_successful_time = inst.core.time;
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    let f = "fmi2SetTime";
    on_instance!(c, f, masks::SET_TIME, |inst| {
        if !time.is_finite() {
            return inst.error(&format!("{f}: time = {time} is not finite"));
        }
        if time < inst.core.start_time {
            return inst.error(&format!("{f}: time = {time} is before startTime = {}", inst.core.start_time));
        }
        inst.core.time = time;
        inst.core.dirty = true;
        inst.sync_time();
        OK
    })
}

/// Checks `n` against the number of states (or event indicators): `Err` with a logged message.
fn check_count<M: Model>(inst: &Instance<M>, f: &str, what: &str, n: usize, expected: usize) -> Result<(), fmi2Status> {
    inst.core.check_count(what, n, expected).map_err(|e| inst.error(&format!("{f}: {e}")))
}

/// # Safety
/// Module contract for `c` and `x` (an input array of `nx` elements).
pub unsafe fn set_continuous_states<M: Model>(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    let f = "fmi2SetContinuousStates";
    on_instance!(c, f, masks::SET_CONTINUOUS_STATES, |inst| {
        let n = inst.core.n_states();
        if let Err(s) = check_count(inst, f, "nx", nx, n) {
            return s;
        }
        // SAFETY: `x` is NULL or an array of `nx` elements readable during the call (contract,
        // "arrays"); `in_slice` refuses NULL and misalignment.
        let Some(xs) = (unsafe { in_slice(x, nx) }) else { return null_arg(inst, f, "x[]", nx) };
        match inst.core.set_continuous_states(xs) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `derivatives` (an output array of `nx` elements).
pub unsafe fn get_derivatives<M: Model>(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    let f = "fmi2GetDerivatives";
    on_instance!(c, f, masks::GET_DERIVATIVES, |inst| {
        let n = inst.core.n_states();
        if let Err(s) = check_count(inst, f, "nx", nx, n) {
            return s;
        }
        // SAFETY: `derivatives` is NULL or writable for `nx` elements during the call (contract,
        // "arrays"); `out_slice` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_slice(derivatives, nx) }) else {
            return null_arg(inst, f, "derivatives[]", nx);
        };
        match inst.core.derivatives(false, out) {
            Ok(()) => OK,
            Err(CallError::Refused(e)) => inst.error(&format!("{f}: {e}")),
            Err(CallError::Failed(e)) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `indicators` (an output array of `ni` elements).
pub unsafe fn get_event_indicators<M: Model>(c: fmi2Component, indicators: *mut fmi2Real, ni: usize) -> fmi2Status {
    let f = "fmi2GetEventIndicators";
    on_instance!(c, f, masks::GET_EVENT_INDICATORS, |inst| {
        let n = M::info().event_indicators as usize;
        if let Err(s) = check_count(inst, f, "ni", ni, n) {
            return s;
        }
        // SAFETY: `indicators` is NULL or writable for `ni` elements during the call (contract,
        // "arrays"); `out_slice` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_slice(indicators, ni) }) else {
            return null_arg(inst, f, "eventIndicators[]", ni);
        };
        let initializing = inst.state == MachineState::InitializationMode;
        match inst.core.event_indicators(initializing, out) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `x` (an output array of `nx` elements).
pub unsafe fn get_continuous_states<M: Model>(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    let f = "fmi2GetContinuousStates";
    on_instance!(c, f, masks::GET_CONTINUOUS_STATES, |inst| {
        let n = inst.core.n_states();
        if let Err(s) = check_count(inst, f, "nx", nx, n) {
            return s;
        }
        // SAFETY: `x` is NULL or writable for `nx` elements during the call (contract,
        // "arrays"); `out_slice` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_slice(x, nx) }) else { return null_arg(inst, f, "x[]", nx) };
        // Initial values (initializationMode) and states that follow the inputs until the first
        // fmi2SetContinuousStates are computed by the refresh; then the table's state variables
        // hold the states.
        if let Err(s) = inst.refresh_initial_values(f) {
            return s;
        }
        inst.core.continuous_states(inst.state == MachineState::InitializationMode, out);
        OK
    })
}

/// # Safety
/// Module contract for `c` and `x_nominal` (an output array of `nx` elements).
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let f = "fmi2GetNominalsOfContinuousStates";
    on_instance!(c, f, masks::GET_NOMINALS_OF_CONTINUOUS_STATES, |inst| {
        let n = inst.core.n_states();
        if let Err(s) = check_count(inst, f, "nx", nx, n) {
            return s;
        }
        // SAFETY: `x_nominal` is NULL or writable for `nx` elements during the call (contract,
        // "arrays"); `out_slice` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_slice(x_nominal, nx) }) else {
            return null_arg(inst, f, "x_nominal[]", nx);
        };
        inst.core.nominals(out);
        OK
    })
}

/// fmi2GetDirectionalDerivative from the model's analytic [`Model::jacobian`]:
/// dvUnknown = J · dvKnown. Unknowns: outputs and (Model Exchange) state derivatives; knowns:
/// inputs and (Model Exchange) continuous states. Not in initializationMode (the partials with
/// respect to the initial knowns, parameters and start values, are not provided).
///
/// # Safety
/// Module contract for `c`, the input arrays `v_unknown_ref` (`n_unknown` elements),
/// `v_known_ref` and `dv_known` (`n_known` elements) and the output array `dv_unknown`
/// (`n_unknown` elements).
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetDirectionalDerivative";
    on_instance!(c, f, masks::GET_DIRECTIONAL_DERIVATIVE, |inst| {
        if !M::info().provides_directional_derivative {
            return inst.error(&format!("{f}: not supported by this FMU (providesDirectionalDerivative=\"false\")"));
        }
        if inst.state == MachineState::InitializationMode {
            return inst.error(&format!(
                "{f}: not provided in state initializationMode (partial derivatives with respect to parameters and \
                 start values); call it after fmi2ExitInitializationMode"
            ));
        }
        // SAFETY: the three input arrays are NULL or readable for the announced counts and
        // `dv_unknown` is NULL or writable for `n_unknown` elements during the call (contract,
        // "arrays"); the helpers refuse NULL and misalignment.
        let (us, ks, dk, du) = unsafe {
            (
                in_slice(v_unknown_ref, n_unknown),
                in_slice(v_known_ref, n_known),
                in_slice(dv_known, n_known),
                out_slice(dv_unknown, n_unknown),
            )
        };
        let Some(us) = us else { return null_arg(inst, f, "vUnknown_ref[]", n_unknown) };
        let Some(ks) = ks else { return null_arg(inst, f, "vKnown_ref[]", n_known) };
        let Some(dk) = dk else { return null_arg(inst, f, "dvKnown[]", n_known) };
        let Some(du) = du else { return null_arg(inst, f, "dvUnknown[]", n_unknown) };
        match inst.core.directional(us, ks, dk, du, ("vUnknown_ref", "vKnown_ref", "dvKnown")) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}
