//! One FMU instance: machine state, allowed-state masks, logging, panic containment.

use crate::types::*;
use crate::values::{Values, VarIndex};
use crate::Model;
use lv_model_description::{Causality, Initial, VarDef, Variability};
use std::cell::{Cell, RefCell};
use std::ffi::{c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Once};

/// First field of every [`Instance`]: lets the glue refuse a pointer that is not a live instance
/// of this library (best effort: a dangling pointer is still undefined behaviour).
pub(crate) const INSTANCE_MAGIC: u64 = 0x4c56_464d_5549_4e53; // "LVFMUINS"

/// The FMI 2.0 Co-Simulation states (standard, section 4.2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl MachineState {
    pub const ALL: [MachineState; 9] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepInProgress,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
    ];

    pub const fn bit(self) -> u32 {
        1 << (self as u32)
    }

    pub const fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "instantiated",
            MachineState::InitializationMode => "initializationMode",
            MachineState::StepComplete => "stepComplete",
            MachineState::StepInProgress => "stepInProgress",
            MachineState::StepFailed => "stepFailed",
            MachineState::StepCanceled => "stepCanceled",
            MachineState::Terminated => "terminated",
            MachineState::Error => "error",
            MachineState::Fatal => "fatal",
        }
    }

    pub(crate) fn to_u8(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_u8(x: u8) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.to_u8() == x)
    }
}

/// Allowed-state masks, one per FMI function (after the standard's tables and the
/// Reference-FMUs), as bit sets of [`MachineState::bit`].
pub mod masks {
    use super::MachineState as S;

    const fn b(s: S) -> u32 {
        s.bit()
    }
    pub const NONE: u32 = 0;
    pub const SET_DEBUG_LOGGING: u32 = b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepInProgress)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    /// FreeInstance is accepted in every state, fatal included, so memory is never leaked.
    pub const FREE_INSTANCE: u32 = SET_DEBUG_LOGGING | b(S::Fatal);
    pub const SETUP_EXPERIMENT: u32 = b(S::Instantiated);
    pub const ENTER_INITIALIZATION_MODE: u32 = b(S::Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = b(S::InitializationMode);
    pub const TERMINATE: u32 = b(S::StepComplete) | b(S::StepFailed);
    pub const RESET: u32 = b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    pub const GET: u32 = b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    pub const SET_REAL: u32 = b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete);
    pub const SET_OTHER: u32 = SET_REAL;
    pub const FMU_STATE: u32 = RESET;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete);
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        b(S::StepComplete) | b(S::StepFailed) | b(S::StepCanceled) | b(S::Terminated) | b(S::Error);
    pub const DO_STEP: u32 = b(S::StepComplete);
    pub const CANCEL_STEP: u32 = b(S::StepInProgress);
    pub const GET_STATUS: u32 = b(S::StepComplete) | b(S::StepInProgress) | b(S::StepFailed) | b(S::Terminated);
    /// Model Exchange functions: a Co-Simulation instance is never in an ME state.
    pub const MODEL_EXCHANGE: u32 = NONE;
}

/// Names of the states in `mask`, for messages.
pub fn mask_states(mask: u32) -> String {
    let v: Vec<&str> = MachineState::ALL.iter().filter(|s| mask & s.bit() != 0).map(|s| s.name()).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

/// Why fmi2SetXXX may not set a variable ([`settable`]). The message names the variable, its
/// causality/variability/initial and the rule of the standard.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NotSettable {
    /// variability = constant: never settable.
    #[error("{} is a constant and can never be set", describe(.0))]
    Constant(&'static VarDef),
    /// causality = independent (time): never settable.
    #[error("{} is the independent variable and can never be set", describe(.0))]
    Independent(&'static VarDef),
    /// Not settable in this state (FMI 2.0 section 4.2.4).
    #[error("{} cannot be set in state {}: {}{}", describe(.var), .state.name(), state_rule(*.state), computed_hint(.var))]
    InState { var: &'static VarDef, state: MachineState },
}

fn describe(var: &VarDef) -> String {
    format!(
        "\"{}\" (vr {}, causality={}, variability={}{})",
        var.name,
        var.vr,
        var.causality.as_str(),
        var.variability.as_str(),
        var.effective_initial().map(|i| format!(", initial={}", i.as_str())).unwrap_or_default()
    )
}

fn state_rule(state: MachineState) -> &'static str {
    match state {
        MachineState::Instantiated => "only variables with initial=exact or approx can be set before initialization",
        MachineState::InitializationMode => {
            "only inputs and variables with initial=exact can be set in initialization mode"
        }
        MachineState::StepComplete => "only inputs and tunable parameters can be set after initialization",
        _ => "no variable can be set in this state",
    }
}

fn computed_hint(var: &VarDef) -> &'static str {
    match var.causality {
        Causality::Output | Causality::CalculatedParameter | Causality::Local
            if !matches!(var.effective_initial(), Some(Initial::Exact | Initial::Approx)) =>
        {
            " (its value is computed by the FMU)"
        }
        _ => "",
    }
}

/// Whether `var` may be set in `state` (FMI 2.0 section 4.2.4, conditions on fmi2SetXXX):
/// instantiated: variability ≠ constant and initial exact/approx (inputs count as exact);
/// initializationMode: variability ≠ constant and initial exact, or input;
/// stepComplete: inputs and tunable parameters. `Err` explains why not.
pub fn settable(var: &'static VarDef, state: MachineState) -> Result<(), NotSettable> {
    if var.variability == Variability::Constant {
        return Err(NotSettable::Constant(var));
    }
    if var.causality == Causality::Independent {
        return Err(NotSettable::Independent(var));
    }
    let ini = var.effective_initial();
    let ok = match state {
        MachineState::Instantiated => matches!(ini, Some(Initial::Exact | Initial::Approx)),
        MachineState::InitializationMode => var.causality == Causality::Input || matches!(ini, Some(Initial::Exact)),
        MachineState::StepComplete => {
            var.causality == Causality::Input
                || (var.causality == Causality::Parameter && var.variability == Variability::Tunable)
        }
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(NotSettable::InState { var, state })
    }
}

// ---------------------------------------------------------------------------------------------
// Panic containment
// ---------------------------------------------------------------------------------------------

// With `panic = "abort"` a panic ends the importer's whole process before `catch_unwind` (in
// `guard`) can turn it into fmi2Fatal: the containment below would compile but silently do
// nothing. `export_fmi2!` repeats this check in each FMU crate (whose profile decides).
#[cfg(panic = "abort")]
compile_error!(
    "lv-fmi2 must be built with panic = \"unwind\": the FMI functions catch panics with \
     catch_unwind and turn them into fmi2Fatal, which does nothing under panic = \"abort\" (a \
     panic would kill the simulation tool). Remove `panic = \"abort\"` from the profile / \
     `-C panic=abort` from RUSTFLAGS."
);

thread_local! {
    static IN_FMI_CALL: Cell<bool> = const { Cell::new(false) };
    static PANIC_MESSAGE: RefCell<Option<String>> = const { RefCell::new(None) };
}
static HOOK: Once = Once::new();

/// Installs (once) a panic hook that, inside an FMI call, records the panic message instead of
/// printing it to stderr (an FMU never prints); outside FMI calls it defers to the previous hook.
fn install_panic_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_FMI_CALL.with(Cell::get) {
                let msg = info.to_string();
                PANIC_MESSAGE.with(|m| {
                    if let Ok(mut m) = m.try_borrow_mut() {
                        *m = Some(msg);
                    }
                });
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f`, catching any panic; `Err` carries the panic message.
pub fn guard<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_panic_hook();
    let was = IN_FMI_CALL.with(|c| c.replace(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    IN_FMI_CALL.with(|c| c.set(was));
    r.map_err(|payload| {
        let recorded = PANIC_MESSAGE.with(|m| m.try_borrow_mut().ok().and_then(|mut m| m.take()));
        let msg = recorded.unwrap_or_else(|| {
            if let Some(s) = payload.downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = payload.downcast_ref::<String>() {
                s.clone()
            } else {
                "unknown panic payload".to_string()
            }
        });
        // Dropping a payload can itself panic; forget it instead.
        std::mem::forget(payload);
        msg
    })
}

// ---------------------------------------------------------------------------------------------
// Logging
// ---------------------------------------------------------------------------------------------

pub const CAT_ERROR: &str = "logStatusError";
pub const CAT_WARNING: &str = "logStatusWarning";
pub const CAT_ALL: &str = "logAll";

fn c_string(s: &str) -> CString {
    // Interior NULs would truncate the message; replace them.
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// Calls the importer's logger as `logger(env, name, status, category, "%s", message)`, so the
/// message never goes through printf formatting.
pub(crate) fn call_logger(
    callbacks: &fmi2CallbackFunctions,
    instance_name: &std::ffi::CStr,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    if let Some(logger) = callbacks.logger {
        let cat = c_string(category);
        let msg = c_string(message);
        // SAFETY: `logger` is the importer's non-NULL `fmi2CallbackLogger` (checked by the
        // `if let`), which the FMI contract requires to be callable with this signature for the
        // instance's lifetime, with the importer's own `componentEnvironment` as first argument.
        // The name, category, format and message are NUL-terminated C strings that live until
        // after the call, and the format "%s" consumes exactly the one variadic argument passed
        // (`msg`), so the message itself is never interpreted as a format.
        unsafe {
            logger(
                callbacks.componentEnvironment,
                instance_name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }
}

/// One instance of model `M`, owned by the importer through an opaque `fmi2Component`.
#[repr(C)]
pub struct Instance<M: Model> {
    magic: u64,
    pub(crate) name: CString,
    pub(crate) callbacks: fmi2CallbackFunctions,
    /// Parallel to `M::info().log_categories`.
    pub(crate) log_on: Vec<bool>,
    pub(crate) state: MachineState,
    pub(crate) values: Values,
    pub(crate) model: M,
    pub(crate) time: f64,
    pub(crate) start_time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) tolerance: Option<f64>,
    pub(crate) last_successful_time: f64,
    pub(crate) last_step_status: fmi2Status,
    /// Values were set since the last (preview) initialization.
    pub(crate) dirty: bool,
    pub(crate) token: String,
    pub(crate) resource_location: Option<String>,
}

impl<M: Model> Instance<M> {
    pub(crate) fn new(
        name: CString,
        callbacks: fmi2CallbackFunctions,
        logging_on: bool,
        token: String,
        resource_location: Option<String>,
    ) -> Self {
        let info = M::info();
        let values = Values::start_with(Arc::new(VarIndex::new(info)));
        let model = M::new(&values);
        Instance {
            magic: INSTANCE_MAGIC,
            name,
            callbacks,
            log_on: vec![logging_on; info.log_categories.len()],
            state: MachineState::Instantiated,
            values,
            model,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            last_step_status: fmi2Status::fmi2OK,
            dirty: true,
            token,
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

    pub fn values(&self) -> &Values {
        &self.values
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    pub fn resource_location(&self) -> Option<&str> {
        self.resource_location.as_deref()
    }

    fn category_on(&self, name: &str) -> bool {
        M::info().log_categories.iter().zip(&self.log_on).any(|(c, on)| *on && c.name == name)
    }

    /// Logging policy: errors and fatal errors are always reported (the standard requires the
    /// FMU to explain an fmi2Error/fmi2Fatal through the logger; fmi2SetDebugLogging only
    /// filters the rest); warnings when `logStatusWarning` or `logAll` is on; other messages
    /// when their category or `logAll` is on.
    pub fn log(&self, status: fmi2Status, category: &str, message: &str) {
        let send = match status {
            fmi2Status::fmi2Error | fmi2Status::fmi2Fatal => true,
            fmi2Status::fmi2Warning => self.category_on(CAT_WARNING) || self.category_on(CAT_ALL),
            _ => self.category_on(category) || self.category_on(CAT_ALL),
        };
        if send {
            call_logger(&self.callbacks, &self.name, status, category, message);
        }
    }

    /// Logs the model's pending messages ([`Model::take_log`]) with status fmi2OK.
    pub(crate) fn flush_model_log(&mut self) {
        for (category, message) in self.model.take_log() {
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
        let t = self.time;
        let idx = self.values.var_index_arc();
        for s in idx.slots() {
            if s.var.causality == Causality::Independent {
                if let Some(r) = self.values.reals.get_mut(s.index) {
                    *r = t;
                }
            }
        }
    }

    /// In initialization mode, computes the initial unknowns on copies of the model and values
    /// (so getters see consistent values) when something was set since the last computation.
    pub(crate) fn refresh_initial_values(&mut self, function: &str) -> Result<(), fmi2Status> {
        if self.state == MachineState::StepComplete && self.dirty {
            // Direct feedthrough: inputs were set since the outputs were last computed.
            let t = self.time;
            return match self.model.update_outputs(&mut self.values, t) {
                Ok(()) => {
                    self.dirty = false;
                    Ok(())
                }
                Err(e) => Err(self.error(&format!("{function}: cannot compute the outputs: {e}"))),
            };
        }
        if self.state != MachineState::InitializationMode || !self.dirty {
            return Ok(());
        }
        let mut model = self.model.clone();
        let mut values = self.values.clone();
        match model.initialize(&mut values, self.start_time, self.stop_time) {
            Ok(()) => {
                self.values = values;
                self.dirty = false;
                Ok(())
            }
            Err(e) => Err(self.error(&format!("{function}: cannot compute the initial values: {e}"))),
        }
    }

    pub(crate) fn reset(&mut self) {
        self.values.reset_to_start();
        self.model = M::new(&self.values);
        self.state = MachineState::Instantiated;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.last_successful_time = 0.0;
        self.last_step_status = fmi2Status::fmi2OK;
        self.dirty = true;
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

#[cfg(test)]
mod tests {
    use super::*;

    static Y: VarDef = VarDef { name: "y", vr: 1, causality: Causality::Output, ..VarDef::DEFAULT };
    static K: VarDef = VarDef {
        name: "k",
        vr: 2,
        causality: Causality::Parameter,
        variability: Variability::Constant,
        start: Some(1.0),
        ..VarDef::DEFAULT
    };
    static T: VarDef = VarDef { name: "time", vr: 0, causality: Causality::Independent, ..VarDef::DEFAULT };

    #[test]
    fn not_settable_says_which_variable_and_which_rule() {
        let e = settable(&Y, MachineState::StepComplete).unwrap_err();
        assert_eq!(e, NotSettable::InState { var: &Y, state: MachineState::StepComplete });
        assert_eq!(
            e.to_string(),
            format!(
                "{} cannot be set in state stepComplete: only inputs and tunable parameters can be set after \
                 initialization (its value is computed by the FMU)",
                describe(&Y)
            )
        );
        assert!(describe(&Y).starts_with("\"y\" (vr 1, causality=output, variability="), "{}", describe(&Y));
        let e = settable(&K, MachineState::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is a constant and can never be set", describe(&K)));
        let e = settable(&T, MachineState::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is the independent variable and can never be set", describe(&T)));
        assert_eq!(
            settable(&Y, MachineState::Terminated).unwrap_err().to_string().split(": ").nth(1),
            Some("no variable can be set in this state (its value is computed by the FMU)")
        );
    }
}
