//! Model Exchange (standard section 3.2) and the discrete-state functions. The continuous states,
//! derivatives, event indicators and nominals are lv-fmu-core's [`Core`](lv_fmu_core::Core) (the same
//! order, [`ModelInfo::states`](lv_model_description::ModelInfo::states), as FMI 2.0). These
//! FMUs have no discrete states and no time events: fmi3UpdateDiscreteStates reports nothing
//! to do.

use super::{Abi, OK};
use crate::instance::masks;
use crate::types::*;
use lv_fmu_core::abi::me_glue::{self, Vector};
use lv_fmu_core::ptr::out_ref;
use lv_fmu_core::Model;

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_continuous_time_mode<M: Model>(c: fmi3Instance) -> fmi3Status {
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe {
        me_glue::enter_continuous_time_mode::<Abi, M>(
            c,
            "fmi3EnterContinuousTimeMode",
            masks::ENTER_CONTINUOUS_TIME_MODE,
        )
    }
}

/// # Safety
/// Module contract for `c` and the out-pointers.
pub unsafe fn completed_integrator_step<M: Model>(
    c: fmi3Instance,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let (f, mask) = ("fmi3CompletedIntegratorStep", masks::COMPLETED_INTEGRATOR_STEP);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe {
        me_glue::completed_integrator_step::<Abi, M, _>(c, f, mask, enter_event_mode, terminate_simulation, false)
    }
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn set_time<M: Model>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::set_time::<Abi, M>(c, "fmi3SetTime", masks::SET_TIME, time) }
}

/// The C names of the state vector's count and array in messages.
const STATES: me_glue::Names = ("nContinuousStates", "continuousStates[]");

/// # Safety
/// Module contract for `c` and `x` (an input array of `nx` elements).
pub unsafe fn set_continuous_states<M: Model>(c: fmi3Instance, x: *const fmi3Float64, nx: usize) -> fmi3Status {
    let (f, mask) = ("fmi3SetContinuousStates", masks::SET_CONTINUOUS_STATES);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::set_continuous_states::<Abi, M>(c, f, mask, STATES, x, nx) }
}

/// # Safety
/// Module contract for `c` and `derivatives` (an output array of `nx` elements).
pub unsafe fn get_continuous_state_derivatives<M: Model>(
    c: fmi3Instance,
    derivatives: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    let (f, names) = ("fmi3GetContinuousStateDerivatives", ("nContinuousStates", "derivatives[]"));
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, masks::GET_DERIVATIVES, Vector::Derivatives, names, derivatives, nx) }
}

/// # Safety
/// Module contract for `c` and `indicators` (an output array of `ni` elements).
pub unsafe fn get_event_indicators<M: Model>(c: fmi3Instance, indicators: *mut fmi3Float64, ni: usize) -> fmi3Status {
    let (f, mask, names) =
        ("fmi3GetEventIndicators", masks::GET_EVENT_INDICATORS, ("nEventIndicators", "eventIndicators[]"));
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::EventIndicators, names, indicators, ni) }
}

/// # Safety
/// Module contract for `c` and `x` (an output array of `nx` elements).
pub unsafe fn get_continuous_states<M: Model>(c: fmi3Instance, x: *mut fmi3Float64, nx: usize) -> fmi3Status {
    let (f, mask) = ("fmi3GetContinuousStates", masks::GET_CONTINUOUS_STATES);
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, mask, Vector::States, STATES, x, nx) }
}

/// # Safety
/// Module contract for `c` and `nominals` (an output array of `nx` elements).
pub unsafe fn get_nominals_of_continuous_states<M: Model>(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    nx: usize,
) -> fmi3Status {
    let (f, names) = ("fmi3GetNominalsOfContinuousStates", ("nContinuousStates", "nominals[]"));
    // SAFETY: as `enter_continuous_time_mode`.
    unsafe { me_glue::get_vector::<Abi, M>(c, f, masks::GET_NOMINALS, Vector::Nominals, names, nominals, nx) }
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
