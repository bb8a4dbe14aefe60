//! The Model Exchange functions both versions have: continuous-time mode, the completed
//! integrator step, the time, and the continuous states, derivatives, event indicators and
//! nominals of the [`Core`](crate::Core). Each takes the C function's name `f`, its
//! allowed-state mask and, where a message names them, the C names of the count and the array.
//!
//! # Safety
//! The contract of [`crate::abi`] for every argument (its own `# Safety` names them).

use super::{AbiState, FmiAbi, Instance};
use crate::ptr::{in_slice, out_ref, out_slice};
use crate::{CallError, Model};
use std::ffi::c_void;

/// The C names a count check and a NULL refusal give: (count, array), e.g. `("nx", "x[]")`.
pub type Names = (&'static str, &'static str);

fn check_count<A: FmiAbi, M: Model>(
    inst: &Instance<A, M>,
    f: &str,
    what: &str,
    n: usize,
    expected: usize,
) -> Result<(), A::Status> {
    inst.core.check_count(what, n, expected).map_err(|e| inst.error(&format!("{f}: {e}")))
}

/// `EnterContinuousTimeMode`.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_continuous_time_mode<A: FmiAbi, M: Model>(c: *mut c_void, f: &'static str, mask: u32) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        inst.state = A::State::CONTINUOUS_TIME_MODE;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        A::OK
    })
}

/// `CompletedIntegratorStep`: never an event, never the end; `no` is the version's false.
///
/// # Safety
/// Module contract for `c` and the out-pointers `enter_event_mode`, `terminate_simulation`.
pub unsafe fn completed_integrator_step<A: FmiAbi, M: Model, B: Copy>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
    no: B,
) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        // SAFETY: both are NULL or writable during the call (contract, "out-pointers"); `out_ref`
        // refuses NULL and misalignment.
        let (a, b) = unsafe { (out_ref(enter_event_mode), out_ref(terminate_simulation)) };
        let Some(a) = a else { return inst.error(&format!("{f}: enterEventMode is NULL")) };
        let Some(b) = b else { return inst.error(&format!("{f}: terminateSimulation is NULL")) };
        a.write(no);
        b.write(no);
        inst.core.last_successful_time = inst.core.time;
        A::OK
    })
}

/// `SetTime`: finite and not before the start time.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn set_time<A: FmiAbi, M: Model>(c: *mut c_void, f: &'static str, mask: u32, time: f64) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        if !time.is_finite() {
            return inst.error(&format!("{f}: time = {time} is not finite"));
        }
        if time < inst.core.start_time {
            return inst.error(&format!("{f}: time = {time} is before startTime = {}", inst.core.start_time));
        }
        inst.core.time = time;
        inst.core.dirty = true;
        inst.core.sync_time();
        A::OK
    })
}

/// `SetContinuousStates`.
///
/// # Safety
/// Module contract for `c` and `x` (an input array of `nx` elements).
pub unsafe fn set_continuous_states<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    (what_n, what_x): Names,
    x: *const f64,
    nx: usize,
) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        if let Err(s) = check_count(inst, f, what_n, nx, inst.core.n_states()) {
            return s;
        }
        // SAFETY: `x` is NULL or an array of `nx` elements readable during the call (contract,
        // "arrays"); `in_slice` refuses NULL and misalignment.
        let Some(xs) = (unsafe { in_slice(x, nx) }) else { return inst.null_arg(f, what_x, nx) };
        match inst.core.set_continuous_states(xs) {
            Ok(()) => A::OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// Which of the [`Core`](crate::Core)'s vectors a getter of `nx` (or `ni`) values writes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Vector {
    /// The continuous states (initial values and states that follow the inputs are computed by
    /// the refresh first).
    States,
    Derivatives,
    EventIndicators,
    Nominals,
}

/// `GetContinuousStates`, `GetDerivatives` (FMI 3.0: `GetContinuousStateDerivatives`),
/// `GetEventIndicators`, `GetNominalsOfContinuousStates`: `which` says which.
///
/// # Safety
/// Module contract for `c` and `out` (an output array of `n` elements).
pub unsafe fn get_vector<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    which: Vector,
    (what_n, what_out): Names,
    out: *mut f64,
    n: usize,
) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        let expected = match which {
            Vector::EventIndicators => M::info().event_indicators as usize,
            _ => inst.core.n_states(),
        };
        if let Err(s) = check_count(inst, f, what_n, n, expected) {
            return s;
        }
        // SAFETY: `out` is NULL or writable for `n` elements during the call (contract,
        // "arrays"); `out_slice` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_slice(out, n) }) else { return inst.null_arg(f, what_out, n) };
        let initializing = inst.state == A::State::INITIALIZATION_MODE;
        match which {
            Vector::States => {
                if let Err(s) = inst.refresh(f) {
                    return s;
                }
                inst.core.continuous_states(initializing, out);
                A::OK
            }
            Vector::Derivatives => match inst.core.derivatives(initializing, out) {
                Ok(()) => A::OK,
                Err(CallError::Refused(e)) => inst.error(&format!("{f}: {e}")),
                Err(CallError::Failed(e)) => inst.fail(&format!("{f}: {e}")),
            },
            Vector::EventIndicators => match inst.core.event_indicators(initializing, out) {
                Ok(()) => A::OK,
                Err(e) => inst.error(&format!("{f}: {e}")),
            },
            Vector::Nominals => {
                inst.core.nominals(out);
                A::OK
            }
        }
    })
}
