//! Model Exchange (FMI 2.0 section 3.2) and fmi2GetDirectionalDerivative.
//!
//! The continuous states, derivatives and event indicators come from the [`Model`]'s
//! continuous-state API; outputs and the derivative variables are recomputed from (t, states,
//! inputs) when a getter needs them (`Instance::refresh`). These FMUs have no
//! discrete states and no time events: fmi2NewDiscreteStates reports nothing to do, and an
//! event (a sign change of an event indicator) only restarts the importer's integrator.

use super::{Abi, OK};
use crate::instance::{masks, MachineState};
use crate::types::*;
use lv_fmu_core::abi::me_glue::{self, Vector};
use lv_fmu_core::ptr::{in_slice, out_ref, out_slice};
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
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe {
        me_glue::enter_continuous_time_mode::<Abi, M>(
            c,
            "fmi2EnterContinuousTimeMode",
            masks::ENTER_CONTINUOUS_TIME_MODE,
        )
    }
}

/// # Safety
/// Module contract for `c` and the out-pointers `enter_event_mode`, `terminate_simulation`.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi2Component,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let (f, mask) = ("fmi2CompletedIntegratorStep", masks::COMPLETED_INTEGRATOR_STEP);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe {
        me_glue::completed_integrator_step::<Abi, M, _>(c, f, mask, enter_event_mode, terminate_simulation, fmi2False)
    }
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn set_time<M: Model>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::set_time::<Abi, M>(c, "fmi2SetTime", masks::SET_TIME, time) }
}

/// # Safety
/// Module contract for `c` and `x` (an input array of `nx` elements).
pub unsafe fn set_continuous_states<M: Model>(c: fmi2Component, x: *const fmi2Real, nx: usize) -> fmi2Status {
    let (f, mask) = ("fmi2SetContinuousStates", masks::SET_CONTINUOUS_STATES);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::set_continuous_states::<Abi, M>(c, f, mask, ("nx", "x[]"), x, nx) }
}

/// # Safety
/// Module contract for `c` and `derivatives` (an output array of `nx` elements).
pub unsafe fn get_derivatives<M: Model>(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize) -> fmi2Status {
    let (f, mask, names) = ("fmi2GetDerivatives", masks::GET_DERIVATIVES, ("nx", "derivatives[]"));
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::Derivatives, names, derivatives, nx) }
}

/// # Safety
/// Module contract for `c` and `indicators` (an output array of `ni` elements).
pub unsafe fn get_event_indicators<M: Model>(c: fmi2Component, indicators: *mut fmi2Real, ni: usize) -> fmi2Status {
    let (f, mask, names) = ("fmi2GetEventIndicators", masks::GET_EVENT_INDICATORS, ("ni", "eventIndicators[]"));
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::EventIndicators, names, indicators, ni) }
}

/// # Safety
/// Module contract for `c` and `x` (an output array of `nx` elements).
pub unsafe fn get_continuous_states<M: Model>(c: fmi2Component, x: *mut fmi2Real, nx: usize) -> fmi2Status {
    let (f, mask) = ("fmi2GetContinuousStates", masks::GET_CONTINUOUS_STATES);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::States, ("nx", "x[]"), x, nx) }
}

/// # Safety
/// Module contract for `c` and `x_nominal` (an output array of `nx` elements).
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi2Component,
    x_nominal: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    let (f, mask) = ("fmi2GetNominalsOfContinuousStates", masks::GET_NOMINALS_OF_CONTINUOUS_STATES);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::Nominals, ("nx", "x_nominal[]"), x_nominal, nx) }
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
        let Some(us) = us else { return inst.null_arg(f, "vUnknown_ref[]", n_unknown) };
        let Some(ks) = ks else { return inst.null_arg(f, "vKnown_ref[]", n_known) };
        let Some(dk) = dk else { return inst.null_arg(f, "dvKnown[]", n_known) };
        let Some(du) = du else { return inst.null_arg(f, "dvUnknown[]", n_unknown) };
        match inst.core.directional(us, ks, dk, du, ("vUnknown_ref", "vKnown_ref", "dvKnown")) {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}
