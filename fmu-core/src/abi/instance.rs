//! One instance of an FMI version's C interface ([`Instance`]) and the boundary wrapper every
//! function with an instance runs through ([`with_instance`]).

use super::version::{masks, AbiState, FmiAbi};
use crate::fmu_state::SnapshotState;
use crate::log::{LogSwitches, CAT_ALL, CAT_ERROR, CAT_WARNING};
use crate::panic::guard;
use crate::{Core, Interface, Model, Values};
use std::ffi::{c_void, CString};

/// One instance of model `M` under the C interface `A`, owned by the importer through an
/// opaque pointer (`fmi2Component`, `fmi3Instance`).
#[repr(C)]
pub struct Instance<A: FmiAbi, M: Model> {
    /// First field: [`FmiAbi::MAGIC`] (see [`Instance::from_ptr`]).
    magic: u64,
    pub name: CString,
    pub logger: A::Logger,
    pub log_on: LogSwitches,
    pub state: A::State,
    /// Values, model, times, interface.
    pub core: Core<M>,
    /// The resource location (FMI 2.0) / path (FMI 3.0) given at instantiation.
    pub resources: Option<String>,
    pub extra: A::Extra,
}

impl<A: FmiAbi, M: Model> Instance<A, M> {
    /// A new instance in state instantiated (its [`Core`] for `token` and `interface`).
    pub fn new(
        name: CString,
        logger: A::Logger,
        logging_on: bool,
        token: String,
        interface: Interface,
        resources: Option<String>,
        extra: A::Extra,
    ) -> Self {
        Instance {
            magic: A::MAGIC,
            name,
            logger,
            log_on: LogSwitches::new(M::info(), logging_on),
            state: A::State::INSTANTIATED,
            core: Core::new(token, interface, <A::State as SnapshotState>::VERSION),
            resources,
            extra,
        }
    }

    /// The instance behind `c`, if `c` is non-NULL, aligned and starts with the magic number.
    /// The magic check refuses some wrong pointers (another struct, a freed instance whose memory
    /// was not reused) on a best-effort basis only: it does not replace the contract.
    ///
    /// # Safety
    /// `c` must be NULL or a live instance of `A` and `M` (from [`Instance::into_ptr`], not yet
    /// freed), not borrowed elsewhere while `'a` lasts (FMI: no concurrent calls on one instance).
    pub unsafe fn from_ptr<'a>(c: *mut c_void) -> Option<&'a mut Self> {
        let p = c as *mut Self;
        if p.is_null() || !p.is_aligned() {
            return None;
        }
        // SAFETY: non-NULL and aligned checked above; by the contract `p` is a live, unborrowed
        // `Instance`, so reading its first field (`magic`, first in the `repr(C)` struct) and
        // borrowing it mutably for `'a` are valid.
        unsafe {
            if std::ptr::read(p as *const u64) != A::MAGIC {
                return None;
            }
            Some(&mut *p)
        }
    }

    pub fn into_ptr(self) -> *mut c_void {
        Box::into_raw(Box::new(self)) as *mut c_void
    }

    /// Frees the instance behind a pointer obtained from [`Instance::into_ptr`].
    ///
    /// # Safety
    /// `c` must come from `into_ptr` for this `A` and `M` and not have been freed.
    pub unsafe fn free(c: *mut c_void) {
        let p = c as *mut Self;
        // SAFETY: by the contract `p` is the live `Box<Instance>` leaked by `into_ptr`, freed
        // here exactly once. Clearing the magic first makes a later `from_ptr` on the stale
        // pointer likely to refuse it (best effort).
        unsafe {
            (*p).magic = 0;
            drop(Box::from_raw(p));
        }
    }

    pub fn state(&self) -> A::State {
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

    pub fn resources(&self) -> Option<&str> {
        self.resources.as_deref()
    }

    /// Logging policy ([`LogSwitches::sends`]): errors and fatal errors are always reported
    /// (the standard requires the FMU to explain an error through the logger; SetDebugLogging
    /// only filters the rest); warnings when `logStatusWarning` or `logAll` is on; other
    /// messages when their category or `logAll` is on.
    pub fn log(&self, status: A::Status, category: &str, message: &str) {
        if self.log_on.sends(A::severity(status), category) {
            A::call_logger(&self.logger, &self.name, status, category, message);
        }
    }

    /// Logs the model's pending messages ([`Model::take_log`]) with the OK status.
    pub fn flush_model_log(&mut self) {
        for (category, message) in self.core.model.take_log() {
            self.log(A::OK, category, &message);
        }
    }

    /// Logs `message` as an error and returns the error status.
    pub fn error(&self, message: &str) -> A::Status {
        self.log(A::ERROR, CAT_ERROR, message);
        A::ERROR
    }

    pub fn warning(&self, message: &str) {
        self.log(A::WARNING, CAT_WARNING, message);
    }

    /// Debug trace (only built when `logAll` is on).
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.log_on.category_on(CAT_ALL) {
            A::call_logger(&self.logger, &self.name, A::OK, CAT_ALL, &message());
        }
    }

    /// Logs and returns the refusal of a NULL (or misaligned) array announced with `n` elements.
    pub fn null_arg(&self, function: &str, what: &str, n: usize) -> A::Status {
        self.error(&format!("{function}: {what} is NULL (or misaligned) although {n} element(s) were announced"))
    }

    /// Checks the state mask of `function`; logs and returns false when refused.
    pub fn allowed(&self, function: &str, mask: u32) -> bool {
        let interface = self.core.interface;
        if mask & masks::of_interface(interface) == 0 {
            let other = match interface {
                Interface::CoSimulation => Interface::ModelExchange,
                Interface::ModelExchange => Interface::CoSimulation,
            };
            self.error(&format!(
                "{function}: not allowed in state {}: a {} function, and this instance was instantiated for {}",
                self.state.name(),
                other.name(),
                interface.name()
            ));
            return false;
        }
        if mask & self.state.bit() != 0 {
            return true;
        }
        self.error(&format!(
            "{function}: not allowed in state {} (allowed in: {})",
            self.state.name(),
            masks::states::<A::State>(mask)
        ));
        false
    }

    /// A model callback failed: the version's state after a failure ([`FmiAbi::failed`]), the
    /// message logged with what the importer can do now, the error status.
    pub fn fail(&mut self, message: &str) -> A::Status {
        self.state = A::failed(self.state);
        self.error(&format!("{message} {}", A::FAIL_NOTE))
    }

    /// Before a getter: recomputes the outputs after inputs were set (running states) or, in
    /// initialization mode, the initial unknowns on copies ([`Core::refresh`]).
    pub fn refresh(&mut self, function: &str) -> Result<(), A::Status> {
        let (running, initializing) = (self.state.running(), self.state == A::State::INITIALIZATION_MODE);
        self.core.refresh(running, initializing).map_err(|e| self.error(&format!("{function}: {e}")))
    }

    pub fn reset(&mut self) {
        self.core.reset();
        self.state = A::State::INSTANTIATED;
        A::reset_extra(&mut self.extra);
    }
}

/// Runs an FMI function body for the instance behind `c`: NULL/invalid instance → error; state
/// not in `mask` → error + log; an error → the version's state after an error
/// ([`FmiAbi::after_error`]); a panic → the instance goes to state fatal, the panic is logged,
/// the fatal status is returned.
///
/// # Safety
/// `c` must be NULL or a live instance of `A` and `M`, not used by another call at the same
/// time (the contract of [`Instance::from_ptr`]).
pub unsafe fn with_instance<A: FmiAbi, M: Model>(
    c: *mut c_void,
    function: &'static str,
    mask: u32,
    body: impl FnOnce(&mut Instance<A, M>) -> A::Status,
) -> A::Status {
    let r = guard(|| {
        // SAFETY: this function's contract is `from_ptr`'s; the borrow ends with this closure.
        let Some(inst) = (unsafe { Instance::<A, M>::from_ptr(c) }) else {
            return A::ERROR;
        };
        let status = if inst.allowed(function, mask) { body(inst) } else { A::ERROR };
        if status == A::ERROR {
            inst.state = A::after_error(inst.state);
        }
        status
    });
    match r {
        Ok(s) => s,
        Err(panic) => {
            let _ = guard(|| {
                // SAFETY: the same `c` under the same contract; the borrow taken in the closure
                // above ended when the panic unwound out of it.
                if let Some(inst) = unsafe { Instance::<A, M>::from_ptr(c) } {
                    inst.state = A::State::FATAL;
                    inst.log(
                        A::FATAL,
                        CAT_ERROR,
                        &format!("{function}: internal error (panic caught at the FMI boundary): {panic}"),
                    );
                }
            });
            A::FATAL
        }
    }
}
