//! Co-Simulation: doStep (lv-fmu-core's step through [`Core`](lv_fmu_core::Core)), output derivatives
//! (not provided), and the functions of clocks and Scheduled Execution (no clocks, no model
//! partitions: refused, naming the function).

use super::OK;
use crate::instance::{masks, Instance};
use crate::types::*;
use lv_fmu_core::ptr::out_ref;
use lv_fmu_core::Model;

/// `fmi3DoStep`: the step logic and checks of fmi2DoStep (time mismatch, h ≤ 0, beyond the
/// stop time: fmi3Error, nothing changed; a model error: fmi3Error; both enter terminated).
/// The out-pointers (all required) are written whenever they are valid: no event handling, no
/// termination, no early return, `lastSuccessfulTime` = the FMU's time after the call (t + h
/// on success).
///
/// # Safety
/// Module contract for `c` and the four out-pointers.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Model>(
    c: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = "fmi3DoStep";
    let (t, h) = (current_communication_point, communication_step_size);
    on_instance!(c, f, masks::DO_STEP, |inst| {
        // SAFETY: each is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let (ev, term, early, last) = unsafe {
            (
                out_ref(event_handling_needed),
                out_ref(terminate_simulation),
                out_ref(early_return),
                out_ref(last_successful_time),
            )
        };
        let Some(ev) = ev else { return inst.error(&format!("{f}: eventHandlingNeeded is NULL")) };
        let Some(term) = term else { return inst.error(&format!("{f}: terminateSimulation is NULL")) };
        let Some(early) = early else { return inst.error(&format!("{f}: earlyReturn is NULL")) };
        let Some(last) = last else { return inst.error(&format!("{f}: lastSuccessfulTime is NULL")) };
        ev.write(false);
        term.write(false);
        early.write(false);
        let status = if let Err(e) = inst.core.check_step(t, h) {
            inst.error(&format!("{f}: {e}"))
        } else {
            inst.trace(|| format!("{f}: t = {t}, h = {h}"));
            match inst.core.advance(t, h) {
                Ok(()) => {
                    inst.flush_model_log();
                    OK
                }
                Err(e) => inst.fail(&format!("{f}: {e}")),
            }
        };
        last.write(inst.core.time);
        status
    })
}

/// `fmi3GetOutputDerivatives`: not provided (maxOutputDerivativeOrder 0).
///
/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn get_output_derivatives<M: Model>(
    c: fmi3Instance,
    _vr: *const fmi3ValueReference,
    _nvr: usize,
    _orders: *const fmi3Int32,
    _values: *mut fmi3Float64,
    _n_values: usize,
) -> fmi3Status {
    let f = "fmi3GetOutputDerivatives";
    on_instance!(c, f, masks::GET_OUTPUT_DERIVATIVES, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (maxOutputDerivativeOrder=\"0\")"))
    })
}

/// `fmi3ActivateModelPartition`: Scheduled Execution is not supported.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn activate_model_partition<M: Model>(
    c: fmi3Instance,
    _clock_reference: fmi3ValueReference,
    _activation_time: fmi3Float64,
) -> fmi3Status {
    let f = "fmi3ActivateModelPartition";
    on_instance!(c, f, masks::ACTIVATE_MODEL_PARTITION, |inst| {
        inst.error(&format!("{f}: not supported: this FMU provides no Scheduled Execution (no model partitions)"))
    })
}

fn no_clocks<M: Model>(inst: &Instance<M>, f: &str) -> fmi3Status {
    inst.error(&format!("{f}: not supported: {} has no clocks", M::info().model_identifier))
}

/// The interval and shift functions of clocks: not supported (no clocks); the arguments after
/// `c` are not read.
macro_rules! clock_function {
    ($(#[$doc:meta])* $name:ident, $c_name:literal, $mask:expr, ($($arg:ident : $ty:ty),*)) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// Module contract for `c` (the other arguments are not read).
        pub unsafe fn $name<M: Model>(c: fmi3Instance, $($arg: $ty),*) -> fmi3Status {
            let _ = ($($arg),*);
            on_instance!(c, $c_name, $mask, |inst| no_clocks(inst, $c_name))
        }
    };
}

clock_function!(
    /// `fmi3GetIntervalDecimal`: not supported (no clocks).
    get_interval_decimal, "fmi3GetIntervalDecimal", masks::GET_INTERVAL,
    (vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64, qualifiers: *mut fmi3IntervalQualifier)
);
clock_function!(
    /// `fmi3GetIntervalFraction`: not supported (no clocks).
    get_interval_fraction, "fmi3GetIntervalFraction", masks::GET_INTERVAL,
    (vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64,
     qualifiers: *mut fmi3IntervalQualifier)
);
clock_function!(
    /// `fmi3GetShiftDecimal`: not supported (no clocks).
    get_shift_decimal, "fmi3GetShiftDecimal", masks::GET_SHIFT,
    (vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64)
);
clock_function!(
    /// `fmi3GetShiftFraction`: not supported (no clocks).
    get_shift_fraction, "fmi3GetShiftFraction", masks::GET_SHIFT,
    (vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64, resolutions: *mut fmi3UInt64)
);
clock_function!(
    /// `fmi3SetIntervalDecimal`: not supported (no clocks).
    set_interval_decimal, "fmi3SetIntervalDecimal", masks::SET_INTERVAL,
    (vr: *const fmi3ValueReference, nvr: usize, intervals: *const fmi3Float64)
);
clock_function!(
    /// `fmi3SetIntervalFraction`: not supported (no clocks).
    set_interval_fraction, "fmi3SetIntervalFraction", masks::SET_INTERVAL,
    (vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64)
);
clock_function!(
    /// `fmi3SetShiftDecimal`: not supported (no clocks).
    set_shift_decimal, "fmi3SetShiftDecimal", masks::SET_SHIFT,
    (vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64)
);
clock_function!(
    /// `fmi3SetShiftFraction`: not supported (no clocks).
    set_shift_fraction, "fmi3SetShiftFraction", masks::SET_SHIFT,
    (vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64, resolutions: *const fmi3UInt64)
);
