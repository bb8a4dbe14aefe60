//! [`Core`]: the FMI-version-independent part of an instance — the variable values, the model,
//! the times and the "outputs stale" flag — and the logic on them that the FMI 2.0 glue and the
//! FMI 3.0 glue (`lv-fmi3`) share: checked get/set, initialization, one step, the
//! continuous-state API, directional and adjoint derivatives. Its methods never log: they
//! return the message, and the caller (an FMI 2 or FMI 3 instance) logs it with its own status
//! type and decides on the state change ([`CallError`]).

use crate::values::{Values, VarIndex};
use crate::Model;
use lv_model_description::{Causality, VarDef, VarType};
use std::sync::Arc;

/// The interface an instance was created for (fmi2Instantiate's `fmuType`, or which of the
/// FMI 3.0 Instantiate functions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    pub const fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// Which FMI interface an instance (or a serialized FMU state) belongs to: the names used in
/// messages and the marker in the FMU-state format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    pub const fn name(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "FMI 2.0",
            FmiVersion::Fmi3 => "FMI 3.0",
        }
    }

    /// The type's name in this version's API (`Real` / `Float64`, `Integer` / `Int32`).
    pub const fn type_name(self, ty: VarType) -> &'static str {
        match (self, ty) {
            (FmiVersion::Fmi2, VarType::Real) => "Real",
            (FmiVersion::Fmi2, VarType::Integer) => "Integer",
            (FmiVersion::Fmi3, VarType::Real) => "Float64",
            (FmiVersion::Fmi3, VarType::Integer) => "Int32",
            (_, VarType::Boolean) => "Boolean",
        }
    }

    /// The getter/setter pair of `ty`, for messages.
    pub fn accessors(self, ty: VarType) -> String {
        let (p, t) = match self {
            FmiVersion::Fmi2 => ("fmi2", self.type_name(ty)),
            FmiVersion::Fmi3 => ("fmi3", self.type_name(ty)),
        };
        format!("{p}Get{t}/{p}Set{t}")
    }
}

/// A refused or failed call: [`CallError::Refused`] left everything unchanged (fmiError, the
/// state stays); [`CallError::Failed`] is a model error (fmiError and the state error).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CallError {
    Refused(String),
    Failed(String),
}

/// A value as given to a setter, before it is stored.
#[derive(Clone, Copy, Debug)]
pub enum Raw {
    R(f64),
    I(i32),
    B(bool),
}

impl Raw {
    fn as_f64(self) -> f64 {
        match self {
            Raw::R(x) => x,
            Raw::I(i) => f64::from(i),
            Raw::B(b) => f64::from(u8::from(b)),
        }
    }
}

/// Relative tolerance on the communication point against the FMU's own time (doStep).
pub const TIME_TOLERANCE: f64 = 1e-12;

/// The version-independent part of an FMU instance (see the module docs).
pub struct Core<M: Model> {
    pub values: Values,
    pub model: M,
    /// Co-Simulation or Model Exchange.
    pub interface: Interface,
    /// The API the instance serves (messages, FMU-state marker).
    pub version: FmiVersion,
    pub time: f64,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub last_successful_time: f64,
    /// Values (or, in Model Exchange, the time or the states) were set since the outputs were
    /// last computed.
    pub dirty: bool,
    /// The instantiation token (`lv_model_description::token`).
    pub token: String,
}

fn fmt_range(min: Option<f64>, max: Option<f64>) -> String {
    let a = min.map_or("-inf".to_string(), |x| format!("{x}"));
    let b = max.map_or("+inf".to_string(), |x| format!("{x}"));
    format!("[{a}, {b}]")
}

impl<M: Model> Core<M> {
    /// Every variable at its start value, a new model, time 0.
    pub fn new(token: String, interface: Interface, version: FmiVersion) -> Self {
        let values = Values::start_with(Arc::new(VarIndex::new(M::info())));
        let model = M::new(&values);
        Core {
            values,
            model,
            interface,
            version,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            last_successful_time: 0.0,
            dirty: true,
            token,
        }
    }

    /// Back to the state after instantiation (fmiReset).
    pub fn reset(&mut self) {
        self.values.reset_to_start();
        self.model = M::new(&self.values);
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.tolerance = None;
        self.last_successful_time = 0.0;
        self.dirty = true;
    }

    /// Keeps the independent variable (if the table has one) equal to the current time.
    pub fn sync_time(&mut self) {
        let t = self.time;
        self.values.set_time(t);
    }

    /// The number of continuous states.
    pub fn n_states(&self) -> usize {
        self.values.var_index().states().len()
    }

    /// Before a getter: when something was set since the outputs were computed, recompute them
    /// — `running` (after initialization): the direct feedthrough and (ME) the state
    /// variables; `initializing`: the initial unknowns, on copies of the model and values.
    pub fn refresh(&mut self, running: bool, initializing: bool) -> Result<(), String> {
        if !self.dirty {
            return Ok(());
        }
        if running {
            let t = self.time;
            let r = self
                .model
                .update_outputs(&mut self.values, t)
                .and_then(|()| write_continuous(&self.model, &mut self.values, t));
            return match r {
                Ok(()) => {
                    self.dirty = false;
                    Ok(())
                }
                Err(e) => Err(format!("cannot compute the outputs: {e}")),
            };
        }
        if !initializing {
            return Ok(());
        }
        let mut model = self.model.clone();
        let mut values = self.values.clone();
        let start = self.start_time;
        match model
            .initialize(&mut values, start, self.stop_time)
            .and_then(|()| write_continuous(&model, &mut values, start))
        {
            Ok(()) => {
                self.values = values;
                self.dirty = false;
                Ok(())
            }
            Err(e) => Err(format!("cannot compute the initial values: {e}")),
        }
    }

    /// Start of initialization mode: the time is the start time, the initial values are stale.
    pub fn enter_initialization(&mut self) {
        self.time = self.start_time;
        self.dirty = true;
        self.sync_time();
    }

    /// Checks and stores the experiment (fmi2SetupExperiment / fmi3EnterInitializationMode's
    /// arguments); `Err` (nothing changed) names the wrong one.
    pub fn setup(&mut self, tolerance: Option<f64>, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} is not finite"));
        }
        if let Some(s) = stop_time {
            if !s.is_finite() || s < start_time {
                return Err(format!("stopTime = {s} must be finite and ≥ startTime = {start_time}"));
            }
        }
        if let Some(t) = tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(format!("tolerance = {t} must be finite and > 0"));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        self.tolerance = tolerance;
        Ok(())
    }

    /// End of initialization mode: the model's `initialize`, the continuous states and
    /// derivatives written, the time at the start time. `Err`: the model refused.
    pub fn initialize(&mut self) -> Result<(), crate::ModelError> {
        let (start, stop) = (self.start_time, self.stop_time);
        self.model.initialize(&mut self.values, start, stop)?;
        write_continuous(&self.model, &mut self.values, start)?;
        self.time = start;
        self.last_successful_time = start;
        self.dirty = false;
        self.sync_time();
        Ok(())
    }

    /// One communication step from `t` (which must be the FMU's time) by `h` > 0, not beyond
    /// the stop time: [`Core::check_step`] (refusals), then [`Core::advance`] (model errors).
    pub fn step(&mut self, t: f64, h: f64) -> Result<(), CallError> {
        self.check_step(t, h).map_err(CallError::Refused)?;
        self.advance(t, h).map_err(CallError::Failed)
    }

    /// The arguments of a communication step: `h` finite and > 0, `t` the FMU's time, the end
    /// finite and not beyond the stop time.
    pub fn check_step(&self, t: f64, h: f64) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0) {
            return Err(format!("communicationStepSize = {h} must be finite and > 0"));
        }
        let now = self.time;
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return Err(format!(
                "currentCommunicationPoint = {t} does not match the FMU's time {now} (the previous communication point plus its step size)"
            ));
        }
        let end = t + h;
        if !end.is_finite() {
            return Err(format!(
                "currentCommunicationPoint + communicationStepSize = {t} + {h} overflows (the end time must be finite)"
            ));
        }
        if let Some(stop) = self.stop_time {
            if end > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(format!("step to t = {end} goes beyond stopTime = {stop}"));
            }
        }
        Ok(())
    }

    /// The step of a checked `(t, h)` ([`Core::check_step`]); `Err`: the model failed.
    pub fn advance(&mut self, t: f64, h: f64) -> Result<(), String> {
        let end = t + h;
        match self
            .model
            .do_step(&mut self.values, t, h)
            .and_then(|()| write_continuous(&self.model, &mut self.values, end))
        {
            Ok(()) => {
                self.time = end;
                self.last_successful_time = end;
                self.dirty = false;
                self.sync_time();
                Ok(())
            }
            Err(e) => Err(format!("step from t = {t} with h = {h} failed: {e}")),
        }
    }

    fn type_mismatch(&self, vr: u32, name: &str, actual: VarType, expected: &str) -> String {
        format!(
            "value reference {vr} (\"{name}\") is a {} variable, not {expected} (use {})",
            self.version.type_name(actual),
            self.version.accessors(actual)
        )
    }

    /// A getter's reads (after [`Core::refresh`]): `write(i, values, index)` for each `vrs[i]`
    /// of type `ty`; `Err` names an unknown vr or a type mismatch.
    pub fn get(
        &self,
        vrs: &[u32],
        ty: VarType,
        mut write: impl FnMut(usize, &Values, usize) -> bool,
    ) -> Result<(), String> {
        for (i, &vr) in vrs.iter().enumerate() {
            let Some(slot) = self.values.var_index().slot(vr).copied() else {
                return Err(format!("unknown value reference {vr}"));
            };
            if slot.ty != ty {
                return Err(self.type_mismatch(vr, slot.var.name, slot.ty, self.version.type_name(ty)));
            }
            if !write(i, &self.values, slot.index) {
                return Err(format!("internal error: no storage for value reference {vr}"));
            }
        }
        Ok(())
    }

    /// A get or set of a type no variable has (`type_name` in this version's terms, e.g.
    /// "String", "Float32"): `Err` naming the first vr and its real type, `Ok` for none.
    pub fn no_variable_of_type(&self, vrs: &[u32], type_name: &str) -> Result<(), String> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => match self.values.var_index().slot(vr) {
                None => Err(format!("unknown value reference {vr}")),
                Some(s) => Err(self.type_mismatch(vr, s.var.name, s.ty, type_name)),
            },
        }
    }

    /// A setter: validates every value first (type, `settable` in the caller's state, finite,
    /// within [min, max], the model's `check_set`), then stores all of them; on `Err` nothing
    /// is stored.
    pub fn set(
        &mut self,
        vrs: &[u32],
        ty: VarType,
        settable: impl Fn(&'static VarDef) -> Result<(), String>,
        raw: impl Fn(usize) -> Option<Raw>,
    ) -> Result<(), String> {
        // Two passes over `vrs` (validate all, then store all) instead of a list of the accepted
        // values: no allocation per call (the masters set inputs at every communication point).
        let mut parameter = false;
        for (i, &vr) in vrs.iter().enumerate() {
            let Some(slot) = self.values.var_index().slot(vr).copied() else {
                return Err(format!("unknown value reference {vr}"));
            };
            let var = slot.var;
            if slot.ty != ty {
                return Err(self.type_mismatch(vr, var.name, slot.ty, self.version.type_name(ty)));
            }
            settable(var)?;
            let Some(r) = raw(i) else {
                return Err(format!("internal error: value[{i}] unreadable"));
            };
            let x = r.as_f64();
            if !x.is_finite() {
                return Err(format!("\"{}\" (vr {vr}) = {x} is not finite", var.name));
            }
            if var.min.is_some_and(|lo| x < lo) || var.max.is_some_and(|hi| x > hi) {
                return Err(format!(
                    "\"{}\" (vr {vr}) = {x} is outside its range {}",
                    var.name,
                    fmt_range(var.min, var.max)
                ));
            }
            if let Err(e) = self.model.check_set(vr, x, &self.values) {
                return Err(format!("\"{}\" (vr {vr}) = {x} refused: {e}", var.name));
            }
            parameter |= matches!(var.causality, Causality::Parameter | Causality::CalculatedParameter);
        }
        if parameter {
            // The model's caches of what it derives from the parameters are now stale.
            self.values.parameters_changed();
        }
        for (i, &vr) in vrs.iter().enumerate() {
            // Every vr and value was found and accepted by the first pass.
            let (Some(k), Some(r)) = (self.values.var_index().slot(vr).map(|s| s.index), raw(i)) else {
                return Err(format!("internal error: value reference {vr} vanished"));
            };
            let stored = match r {
                Raw::R(x) => self.values.reals.get_mut(k).map(|v| *v = x),
                Raw::I(x) => self.values.integers.get_mut(k).map(|v| *v = x),
                Raw::B(x) => self.values.booleans.get_mut(k).map(|v| *v = x),
            };
            if stored.is_none() {
                return Err(format!("internal error: no storage for index {k}"));
            }
        }
        if !vrs.is_empty() {
            self.dirty = true;
        }
        Ok(())
    }
}

mod continuous;
use continuous::write_continuous;
pub use continuous::StateBuf;
