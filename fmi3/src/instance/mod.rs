//! One FMI 3.0 instance: the shared [`Core`] (values, model, times) of lv-fmi2, plus the FMI
//! 3.0 machine state, the logger and the Co-Simulation options; the instance-level entry
//! `with_instance` (NULL check, mask check, panic containment).

mod machine;

pub use machine::{mask_states, masks, State};

use crate::types::*;
use lv_fmu_core::log::{LogSwitches, Severity, CAT_ALL, CAT_ERROR, CAT_WARNING};
use lv_fmu_core::panic::guard;
use lv_fmu_core::{Core, FmiVersion, Interface, Model};
use std::ffi::{c_void, CString};

/// First field of every [`Instance`] (best-effort refusal of foreign pointers).
const INSTANCE_MAGIC: u64 = 0x4c56_464d_5533_494e; // "LVFMU3IN"

/// One FMI 3.0 instance of model `M`, owned by the importer through an opaque `fmi3Instance`.
#[repr(C)]
pub struct Instance<M: Model> {
    magic: u64,
    pub(crate) name: CString,
    pub(crate) env: fmi3InstanceEnvironment,
    pub(crate) logger: Option<fmi3LogMessageCallback>,
    pub(crate) log_on: LogSwitches,
    pub(crate) state: State,
    pub(crate) core: Core<M>,
    /// Co-Simulation: the importer handles events in event mode (fmi3InstantiateCoSimulation's
    /// eventModeUsed).
    pub(crate) event_mode_used: bool,
    pub(crate) resource_path: Option<String>,
}

/// Sends one message to an FMI 3.0 logger (not variadic: no format string is involved).
pub(crate) fn call_logger(
    logger: Option<fmi3LogMessageCallback>,
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: &str,
    message: &str,
) {
    if let Some(logger) = logger {
        let cat = CString::new(category.replace('\0', " ")).unwrap_or_default();
        let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: `logger` is the importer's non-NULL `fmi3LogMessageCallback` (checked by the
        // `if let`), callable with this signature for the instance's lifetime (FMI contract),
        // with the importer's own `instanceEnvironment`; category and message are NUL-terminated
        // C strings that live until after the call.
        unsafe { logger(env, status, cat.as_ptr(), msg.as_ptr()) };
    }
}

impl<M: Model> Instance<M> {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        name: CString,
        env: fmi3InstanceEnvironment,
        logger: Option<fmi3LogMessageCallback>,
        logging_on: bool,
        token: String,
        resource_path: Option<String>,
        interface: Interface,
        event_mode_used: bool,
    ) -> Self {
        Instance {
            magic: INSTANCE_MAGIC,
            name,
            env,
            logger,
            log_on: LogSwitches::new(M::info(), logging_on),
            state: State::Instantiated,
            core: Core::new(token, interface, FmiVersion::Fmi3),
            event_mode_used,
            resource_path,
        }
    }

    /// The instance behind `c`, if `c` is non-NULL, aligned and starts with the magic number
    /// (best effort: it does not replace the contract).
    ///
    /// # Safety
    /// `c` must be NULL or a live instance of `M` (from [`Instance::into_ptr`], not yet freed),
    /// not borrowed elsewhere while `'a` lasts.
    pub(crate) unsafe fn from_ptr<'a>(c: fmi3Instance) -> Option<&'a mut Instance<M>> {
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

    pub(crate) fn into_ptr(self) -> fmi3Instance {
        Box::into_raw(Box::new(self)) as *mut c_void
    }

    /// Frees the instance behind a pointer obtained from [`Instance::into_ptr`].
    ///
    /// # Safety
    /// `c` must come from `into_ptr` for this `M` and not have been freed.
    pub(crate) unsafe fn free(c: fmi3Instance) {
        let p = c as *mut Instance<M>;
        // SAFETY: by the contract `p` is the live `Box<Instance<M>>` leaked by `into_ptr`, freed
        // here exactly once; the magic is cleared first (a stale pointer is likely refused).
        unsafe {
            (*p).magic = 0;
            drop(Box::from_raw(p));
        }
    }

    pub fn state(&self) -> State {
        self.state
    }

    pub fn interface(&self) -> Interface {
        self.core.interface
    }

    pub fn core(&self) -> &Core<M> {
        &self.core
    }

    pub fn model(&self) -> &M {
        &self.core.model
    }

    pub fn resource_path(&self) -> Option<&str> {
        self.resource_path.as_deref()
    }

    /// The logging policy of lv-fmi2 ([`LogSwitches::sends`]).
    pub fn log(&self, status: fmi3Status, category: &str, message: &str) {
        let severity = match status {
            fmi3Status::fmi3Error | fmi3Status::fmi3Fatal => Severity::Error,
            fmi3Status::fmi3Warning => Severity::Warning,
            _ => Severity::Info,
        };
        if self.log_on.sends(severity, category) {
            call_logger(self.logger, self.env, status, category, message);
        }
    }

    /// Logs `message` as an error and returns fmi3Error.
    pub fn error(&self, message: &str) -> fmi3Status {
        self.log(fmi3Status::fmi3Error, CAT_ERROR, message);
        fmi3Status::fmi3Error
    }

    pub fn warning(&self, message: &str) {
        self.log(fmi3Status::fmi3Warning, CAT_WARNING, message);
    }

    /// Debug trace (only built when `logAll` is on).
    pub fn trace(&self, message: impl FnOnce() -> String) {
        if self.log_on.category_on(CAT_ALL) {
            call_logger(self.logger, self.env, fmi3Status::fmi3OK, CAT_ALL, &message());
        }
    }

    /// Logs the model's pending messages ([`Model::take_log`]) with status fmi3OK.
    pub(crate) fn flush_model_log(&mut self) {
        for (category, message) in self.core.model.take_log() {
            self.log(fmi3Status::fmi3OK, category, &message);
        }
    }

    /// Checks the state mask of `function`; logs and returns false when refused.
    pub(crate) fn allowed(&self, function: &str, mask: u32) -> bool {
        let interface = self.core.interface;
        let bit = match interface {
            Interface::CoSimulation => masks::CS,
            Interface::ModelExchange => masks::ME,
        };
        if mask & bit == 0 {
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
            mask_states(mask)
        ));
        false
    }

    /// A model callback failed: logs `message` with what the importer can do now, fmi3Error
    /// (the state then becomes terminated, as after every fmi3Error: [`with_instance`]).
    pub(crate) fn fail(&mut self, message: &str) -> fmi3Status {
        self.error(&format!(
            "{message} (the FMU is now in state terminated: the values before the call stay readable; call fmi3Reset, fmi3SetFMUState or fmi3FreeInstance)"
        ))
    }

    /// After a call returned fmi3Error: FMI 3.0.2 section 2.3.1, "If any function called in
    /// super state FMU State Settable returns fmi3Error, the FMU enters state Terminated" (a
    /// refused argument and an illegal call sequence too; fatal is outside that super state).
    fn after_error(&mut self) {
        if self.state != State::Fatal {
            self.state = State::Terminated;
        }
    }

    /// Before a getter: outputs after inputs were set, or the initial unknowns (lv-fmu-core's
    /// [`Core::refresh`]).
    pub(crate) fn refresh(&mut self, function: &str) -> Result<(), fmi3Status> {
        let (running, initializing) = (self.state.running(), self.state == State::InitializationMode);
        self.core.refresh(running, initializing).map_err(|e| self.error(&format!("{function}: {e}")))
    }

    pub(crate) fn reset(&mut self) {
        self.core.reset();
        self.state = State::Instantiated;
    }
}

/// Runs an FMI 3.0 function body for the instance behind `c`: NULL/invalid instance →
/// fmi3Error; state not in `mask` → fmi3Error + log; every fmi3Error of an instance → state
/// terminated; a panic → state fatal, logged, fmi3Fatal.
///
/// # Safety
/// `c` must be NULL or a live instance of `M` created by this library, not used by another call
/// at the same time (the contract of [`Instance::from_ptr`]).
pub(crate) unsafe fn with_instance<M: Model>(
    c: fmi3Instance,
    function: &'static str,
    mask: u32,
    body: impl FnOnce(&mut Instance<M>) -> fmi3Status,
) -> fmi3Status {
    let r = guard(|| {
        // SAFETY: this function's contract is `from_ptr`'s; the borrow ends with this closure.
        let Some(inst) = (unsafe { Instance::<M>::from_ptr(c) }) else {
            return fmi3Status::fmi3Error;
        };
        let status = if inst.allowed(function, mask) { body(inst) } else { fmi3Status::fmi3Error };
        if status == fmi3Status::fmi3Error {
            inst.after_error();
        }
        status
    });
    match r {
        Ok(s) => s,
        Err(panic) => {
            let _ = guard(|| {
                // SAFETY: the same `c` under the same contract; the borrow taken in the closure
                // above ended when the panic unwound out of it.
                if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
                    inst.state = State::Fatal;
                    inst.log(
                        fmi3Status::fmi3Fatal,
                        CAT_ERROR,
                        &format!("{function}: internal error (panic caught at the FMI boundary): {panic}"),
                    );
                }
            });
            fmi3Status::fmi3Fatal
        }
    }
}
