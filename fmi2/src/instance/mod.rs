//! One FMI 2.0 instance: machine state, allowed-state masks, the logger call, panic
//! containment (lv-fmu-core's guard).
//!
//! The [`Instance`] and the instance-level entry `with_instance` live here; the state machine
//! and masks in `machine` (re-exported here, `lv_fmi2::instance::<item>`), the logger call in
//! `log`.

mod log;
mod machine;

pub(crate) use log::call_logger;
pub use machine::{mask_states, masks, settable, MachineState};

use crate::types::*;
use lv_fmu_core::log::{LogSwitches, Severity, CAT_ALL, CAT_ERROR, CAT_WARNING};
use lv_fmu_core::panic::guard;
use lv_fmu_core::Model;
use lv_fmu_core::Values;
use lv_fmu_core::{Core, FmiVersion, Interface};
use std::ffi::{c_void, CString};

/// First field of every [`Instance`]: lets the glue refuse a pointer that is not a live instance
/// of this library (best effort: a dangling pointer is still undefined behaviour).
pub(crate) const INSTANCE_MAGIC: u64 = 0x4c56_464d_5549_4e53; // "LVFMUINS"

/// One instance of model `M`, owned by the importer through an opaque `fmi2Component`.
#[repr(C)]
pub struct Instance<M: Model> {
    magic: u64,
    pub(crate) name: CString,
    pub(crate) callbacks: fmi2CallbackFunctions,
    pub(crate) log_on: LogSwitches,
    pub(crate) state: MachineState,
    /// Values, model, times, interface: shared with the FMI 3.0 glue.
    pub(crate) core: Core<M>,
    pub(crate) last_step_status: fmi2Status,
    pub(crate) resource_location: Option<String>,
}

impl<M: Model> Instance<M> {
    pub(crate) fn new(
        name: CString,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
        token: String,
        resource_location: Option<String>,
        interface: Interface,
    ) -> Self {
        Instance {
            magic: INSTANCE_MAGIC,
            name,
            callbacks,
            log_on: LogSwitches::new(M::info(), logging_on),
            state: MachineState::Instantiated,
            core: Core::new(token, interface, FmiVersion::Fmi2),
            last_step_status: fmi2Status::fmi2OK,
            resource_location,
        }
    }

    /// The instance behind `c`, if `c` is non-NULL, aligned and starts with the magic number.
    /// The magic check refuses some wrong pointers (another struct, a freed instance whose memory
    /// was not reused) on a best-effort basis only: it does not replace the contract.
    ///
    /// # Safety
    /// `c` must be NULL or a live instance of `M` (from [`Instance::into_ptr`], not yet freed),
    /// not borrowed elsewhere while `'a` lasts (FMI: no concurrent calls on one instance).
    pub(crate) unsafe fn from_ptr<'a>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
        let p = c as *mut Instance<M>;
        if p.is_null() || !p.is_aligned() {
            return None;
        }
        // SAFETY: non-NULL and aligned checked above; by the contract `p` is a live, unborrowed
        // `Instance<M>`, so reading its first field (`magic`, first in the `repr(C)` struct) and
        // borrowing it mutably for `'a` are valid.
        unsafe {
            if std::ptr::read(p as *const u64) != INSTANCE_MAGIC {
                return None;
            }
            Some(&mut *p)
        }
    }

    pub(crate) fn into_ptr(self) -> fmi2Component {
        Box::into_raw(Box::new(self)) as *mut c_void
    }

    /// Frees the instance behind a pointer obtained from [`Instance::into_ptr`].
    ///
    /// # Safety
    /// `c` must come from `into_ptr` for this `M` and not have been freed.
    pub(crate) unsafe fn free(c: fmi2Component) {
        let p = c as *mut Instance<M>;
        // SAFETY: by the contract `p` is the live `Box<Instance<M>>` leaked by `into_ptr`, freed
        // here exactly once. Clearing the magic first makes a later `from_ptr` on the stale
        // pointer likely to refuse it (best effort).
        unsafe {
            (*p).magic = 0;
            drop(Box::from_raw(p));
        }
    }

    pub fn state(&self) -> MachineState {
        self.state
    }

    pub fn interface(&self) -> Interface {
        self.core.interface
    }

    pub fn values(&self) -> &Values {
        &self.core.values
    }

    pub fn model(&self) -> &M {
        &self.core.model
    }

    /// The version-independent part (values, model, times).
    pub fn core(&self) -> &Core<M> {
        &self.core
    }

    pub fn resource_location(&self) -> Option<&str> {
        self.resource_location.as_deref()
    }

    fn category_on(&self, name: &str) -> bool {
        self.log_on.category_on(name)
    }

    /// Logging policy ([`LogSwitches::sends`]): errors and fatal errors are always reported
    /// (the standard requires the FMU to explain an fmi2Error/fmi2Fatal through the logger;
    /// fmi2SetDebugLogging only filters the rest); warnings when `logStatusWarning` or `logAll`
    /// is on; other messages when their category or `logAll` is on.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let severity = match status {
            fmi2Status::fmi2Error | fmi2Status::fmi2Fatal => Severity::Error,
            fmi2Status::fmi2Warning => Severity::Warning,
            _ => Severity::Info,
        };
        if self.log_on.sends(severity, category) {
            call_logger(&self.callbacks, &self.name, status, category, message);
        }
    }

    /// Logs the model's pending messages ([`Model::take_log`]) with status fmi2OK.
    pub(crate) fn flush_model_log(&mut self) {
        for (category, message) in self.core.model.take_log() {
            self.log(fmi2Status::fmi2OK, category, &message);
        }
    }

    /// Logs `message` as an error and returns fmi2Error.
    pub fn error(&self, message: &str) -> fmi2Status {
        self.log(fmi2Status::fmi2Error, CAT_ERROR, message);
        fmi2Status::fmi2Error
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi2Status::fmi2Warning, CAT_WARNING, message);
    }

    /// Debug trace (only built when `logAll` is on).
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.category_on(CAT_ALL) {
            call_logger(&self.callbacks, &self.name, fmi2Status::fmi2OK, CAT_ALL, &message());
        }
    }

    /// Checks the state mask of `function`; logs and returns false when refused.
    pub(crate) fn allowed(&self, function: &str, mask: u32) -> bool {
        if mask & masks::of_interface(self.core.interface) == 0 {
            let other = match self.core.interface {
                Interface::CoSimulation => Interface::ModelExchange,
                Interface::ModelExchange => Interface::CoSimulation,
            };
            self.error(&format!(
                "{function}: not allowed in state {}: a {} function, and this instance was instantiated for {}",
                self.state.name(),
                other.name(),
                self.core.interface.name()
            ));
            return false;
        }
        if mask & self.state.bit() != 0 {
            return true;
        }
        self.error(&format!(
            "{function}: not allowed in state {} (allowed in: {})",
            self.state.name(),
            mask_states(mask)
        ));
        false
    }

    /// Model callback failed: the standard's error state (only getters, FMU-state functions,
    /// Reset and FreeInstance remain allowed).
    pub(crate) fn fail(&mut self, message: &str) -> fmi2Status {
        self.state = MachineState::Error;
        self.error(&format!(
            "{message} (the FMU is now in state error: call fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance)"
        ))
    }

    /// Keeps the independent variable (if the table has one) equal to the current time.
    pub(crate) fn sync_time(&mut self) {
        self.core.sync_time();
    }

    /// Before a getter: recomputes the outputs after inputs were set (running states) or, in
    /// initialization mode, the initial unknowns on copies ([`Core::refresh`]).
    pub(crate) fn refresh_initial_values(&mut self, function: &str) -> Result<(), fmi2Status> {
        let running = matches!(
            self.state,
            MachineState::StepComplete | MachineState::EventMode | MachineState::ContinuousTimeMode
        );
        let initializing = self.state == MachineState::InitializationMode;
        self.core.refresh(running, initializing).map_err(|e| self.error(&format!("{function}: {e}")))
    }

    pub(crate) fn reset(&mut self) {
        self.core.reset();
        self.state = MachineState::Instantiated;
        self.last_step_status = fmi2Status::fmi2OK;
    }
}

/// Runs an FMI function body for the instance behind `c`: NULL/invalid instance → fmi2Error;
/// state not in `mask` → fmi2Error + log; a panic → the instance goes to state fatal, the
/// panic is logged, fmi2Fatal is returned.
///
/// # Safety
/// `c` must be NULL or a live instance of `M` created by this library, not used by another call
/// at the same time (the contract of [`Instance::from_ptr`]).
pub(crate) unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    function: &'static str,
    mask: u32,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let r = guard(|| {
        // SAFETY: this function's contract is `from_ptr`'s; the borrow ends with this closure.
        let Some(inst) = (unsafe { Instance::<M>::from_ptr(c) }) else {
            return fmi2Status::fmi2Error;
        };
        if !inst.allowed(function, mask) {
            return fmi2Status::fmi2Error;
        }
        body(inst)
    });
    match r {
        Ok(s) => s,
        // SAFETY: the same `c` under the same contract; the borrow taken in the closure above
        // ended when the panic unwound out of it.
        Err(panic) => unsafe { on_panic::<M>(c, function, &panic) },
    }
}

/// After a caught panic: state fatal and a logged message, if the instance is still readable.
///
/// # Safety
/// As [`with_instance`].
pub(crate) unsafe fn on_panic<M: Model>(c: fmi2Component, function: &str, panic: &str) -> fmi2Status {
    let _ = guard(|| {
        // SAFETY: this function's contract is `from_ptr`'s (no other borrow of the instance is
        // alive: the panicking one was dropped by unwinding).
        if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
            inst.state = MachineState::Fatal;
            inst.log(
                fmi2Status::fmi2Fatal,
                CAT_ERROR,
                &format!("{function}: internal error (panic caught at the FMI boundary): {panic}"),
            );
        }
    });
    fmi2Status::fmi2Fatal
}
