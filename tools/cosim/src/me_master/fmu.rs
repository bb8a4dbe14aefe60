//! One Model Exchange instance of one FMU, loaded with fmi-rs (`FMU2<ME>` for FMI 2.0, `FMU3`
//! for FMI 3.0, after the archive's fmiVersion): value references by name, the continuous states
//! and derivatives in the modelDescription's order, every call's status checked (an error names
//! the function, the FMU and its last log lines), FMI time summed.
//!
//! The methods take `&self` (fmi-rs's `FMU2` does), so that the coupled system can be the
//! `&self` right-hand side of an [`lv_reference::integrate::OdeSystem`].

use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::types::{fmi2Boolean, fmi2FMUstate, fmi2Status, fmi2True};
use fmi_rs::fmi2::{FMU2, ME};
use fmi_rs::fmi3::builder::FMU3Builder;
use fmi_rs::fmi3::types::fmi3Status;
use fmi_rs::fmi3::FMU3;
use fmi_rs::model_description::fmi2::Causality;
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::fmi_version::FmiVersion;
use crate::master::Recorder;

mod load;

/// The fmi-rs instance and what holds its unpacked archive, per FMI version.
/// (The builder is only kept, dropped after the instance: it holds the unpacked archive.)
enum Inner {
    V2(Arc<FMU2<ME>>, #[allow(dead_code)] FMU2Builder),
    V3(Arc<FMU3>, #[allow(dead_code)] FMU3Builder),
}

/// One FMI call in either version: `both!(self, f => FMI 2.0 call, f => FMI 3.0 call)`, its status
/// as `Result<(), String>` (one closure, so both arms may borrow the same buffers).
macro_rules! both {
    ($s:expr, $f:ident => $v2:expr, $g:ident => $v3:expr) => {
        $s.timed(|i| match i {
            Inner::V2($f, _) => status2($v2),
            Inner::V3($g, _) => status3($v3),
        })
    };
}

/// A status of either version: OK (or warning), or what to print.
fn status2(s: fmi2Status) -> Result<(), String> {
    match s {
        fmi2Status::Ok | fmi2Status::Warning => Ok(()),
        other => Err(format!("{other:?}")),
    }
}

fn status3(s: fmi3Status) -> Result<(), String> {
    match s {
        fmi3Status::Ok | fmi3Status::Warning => Ok(()),
        other => Err(format!("{other:?}")),
    }
}

/// What the event iteration (fmi2NewDiscreteStates until nothing is left) reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventResult {
    /// valuesOfContinuousStatesChanged was set: the integrator must restart from the FMU's states.
    pub states_changed: bool,
}

/// One Model Exchange instance.
pub struct MeFmu {
    pub id: String,
    pub version: FmiVersion,
    log: Arc<Recorder>,
    vars: BTreeMap<String, (u32, Causality, bool)>,
    /// FMI 3.0: the array elements by their FMI 2.0 scalar names (see `master::slave::arrays`).
    elements: BTreeMap<String, crate::master::Element>,
    /// Value references of the continuous states and of their derivatives, in the order of
    /// `<ModelStructure><Derivatives>` (the order of fmi2GetContinuousStates).
    pub state_vrs: Vec<u32>,
    pub derivative_vrs: Vec<u32>,
    pub n_event_indicators: usize,
    pub provides_directional_derivative: bool,
    pub can_get_and_set_state: bool,
    pub completed_step_needed: bool,
    calls: Cell<Duration>,
    n_calls: Cell<usize>,
    /// Whether each call is timed (two clock reads a call: about 15 % of a Monte Carlo sample's
    /// CPU, measured with perf; [`MeFmu::set_timing`]).
    timing: Cell<bool>,
    /// The state saved by [`MeFmu::save_state`], for [`MeFmu::restore_state`] (an
    /// `fmi2FMUstate` or an `fmi3FMUState`: both are opaque pointers).
    saved: Cell<fmi2FMUstate>,
    inner: Inner,
}

impl MeFmu {
    /// Unpacks `path` into a temporary directory and instantiates it for Model Exchange (FMI 2.0
    /// or FMI 3.0, after its modelDescription).
    pub fn load(path: &Path, instance: &str) -> Result<MeFmu> {
        match crate::master::fmi_version_of(path)? {
            FmiVersion::V2 => Self::load2(path, instance),
            FmiVersion::V3 => Self::load3(path, instance),
        }
    }

    fn new(id: String, version: FmiVersion, log: Arc<Recorder>, inner: Inner) -> MeFmu {
        MeFmu {
            id,
            version,
            log,
            vars: BTreeMap::new(),
            elements: BTreeMap::new(),
            state_vrs: Vec::new(),
            derivative_vrs: Vec::new(),
            n_event_indicators: 0,
            provides_directional_derivative: false,
            can_get_and_set_state: false,
            completed_step_needed: true,
            calls: Cell::new(Duration::ZERO),
            n_calls: Cell::new(0),
            timing: Cell::new(true),
            saved: Cell::new(std::ptr::null_mut()),
            inner,
        }
    }

    pub fn n_states(&self) -> usize {
        self.state_vrs.len()
    }

    /// Times every FMI call (the default) or none: with `false`, [`MeFmu::fmi_time`] stays
    /// where it is (calls are still counted).
    pub fn set_timing(&self, on: bool) {
        self.timing.set(on);
    }

    /// Time spent in this FMU's timed calls so far.
    pub fn fmi_time(&self) -> Duration {
        self.calls.get()
    }

    /// FMI calls made so far (after instantiation).
    pub fn fmi_calls(&self) -> usize {
        self.n_calls.get()
    }

    /// Whether the FMU has an input named `name`.
    pub fn has_input(&self, name: &str) -> bool {
        self.vars.get(name).is_some_and(|v| v.1 == Causality::Input)
    }

    pub fn vr(&self, name: &str) -> Result<u32> {
        self.vars
            .get(name)
            .map(|v| v.0)
            .ok_or_else(|| anyhow!("{}: no variable `{name}` in its modelDescription", self.id))
    }

    /// The FMU's recent log lines (for error messages).
    pub fn log_text(&self) -> String {
        self.log.text()
    }

    /// The version's name of a function given without its prefix (`SetTime` → `fmi3SetTime`).
    fn f(&self, name: &str) -> String {
        format!("{}{name}", self.version.prefix())
    }

    fn check(&self, what: &dyn Fn() -> String, s: Result<(), String>) -> Result<()> {
        match s {
            Ok(()) => Ok(()),
            Err(shown) => bail!("{}: {} returned {shown}: {}", self.id, what(), self.log.text()),
        }
    }

    /// One FMI call on the instance (either version), counted (and timed when on).
    fn timed<T>(&self, f: impl FnOnce(&Inner) -> T) -> T {
        self.n_calls.set(self.n_calls.get() + 1);
        let t0 = self.timing.get().then(Instant::now);
        let r = f(&self.inner);
        if let Some(t0) = t0 {
            self.calls.set(self.calls.get() + t0.elapsed());
        }
        r
    }

    pub fn set_reals(&self, vrs: &[u32], x: &[f64]) -> Result<()> {
        let s = both!(self, f => f.setReal(vrs, x), f => f.setFloat64(vrs, x));
        self.check(&|| format!("{}({vrs:?}, {x:?})", self.f(self.real("Set"))), s)
    }

    pub fn get_reals(&self, vrs: &[u32], x: &mut [f64]) -> Result<()> {
        let s = both!(self, f => f.getReal(vrs, x), f => f.getFloat64(vrs, x));
        self.check(&|| format!("{}({vrs:?})", self.f(self.real("Get"))), s)
    }

    /// `SetReal` / `SetFloat64` (`GetReal` / `GetFloat64`).
    fn real(&self, verb: &str) -> &'static str {
        match (self.version, verb) {
            (FmiVersion::V2, "Set") => "SetReal",
            (FmiVersion::V2, _) => "GetReal",
            (FmiVersion::V3, "Set") => "SetFloat64",
            (FmiVersion::V3, _) => "GetFloat64",
        }
    }

    /// Sets a parameter by name, Real (Float64) or Integer (Int32) after the modelDescription.
    /// FMI 3.0: an array element by its FMI 2.0 name (get, replace, set the array).
    pub fn set_param(&self, name: &str, x: f64) -> Result<()> {
        if let Some(e) = self.elements.get(name).copied() {
            return crate::master::replace(e, x, |a| self.get_reals(&[e.vr], a), |a| self.set_reals(&[e.vr], a));
        }
        let (vr, _, real) =
            *self.vars.get(name).ok_or_else(|| anyhow!("{}: no variable `{name}` in its modelDescription", self.id))?;
        if real {
            let s = both!(self, f => f.setReal(&[vr], &[x]), f => f.setFloat64(&[vr], &[x]));
            self.check(&|| format!("{}({name} = {x})", self.f(self.real("Set"))), s)
        } else {
            let i = x as i32;
            let s = both!(self, f => f.setInteger(&[vr], &[i]), f => f.setInt32(&[vr], &[i]));
            self.check(&|| format!("{}({name} = {i})", self.f("SetInteger/Int32")), s)
        }
    }

    /// Reset: back to the instantiated state with every variable at its start value; the
    /// kept log lines and the FMI call time and count are cleared too (the saved FMU state is
    /// kept, overwritten by the next [`MeFmu::save_state`]).
    pub fn reset(&self) -> Result<()> {
        let s = both!(self, f => f.reset(), f => f.reset());
        self.check(&|| self.f("Reset"), s)?;
        self.log.clear();
        self.calls.set(Duration::ZERO);
        self.n_calls.set(0);
        Ok(())
    }

    /// fmi2SetupExperiment(tolerance, 0, t_end) and fmi2EnterInitializationMode;
    /// fmi3EnterInitializationMode(tolerance, 0, t_end).
    pub fn enter_init(&self, tolerance: f64, t_end: f64) -> Result<()> {
        if self.version == FmiVersion::V2 {
            let s = both!(self, f => f.setupExperiment(Some(tolerance), 0.0, Some(t_end)), _f => fmi3Status::Error);
            self.check(&|| "fmi2SetupExperiment".into(), s)?;
        }
        let s = both!(self, f => f.enterInitializationMode(), f => f.enterInitializationMode(Some(tolerance), 0.0, Some(t_end)));
        self.check(&|| self.f("EnterInitializationMode"), s)
    }

    /// ExitInitializationMode (the instance is then in event mode).
    pub fn exit_init(&self) -> Result<()> {
        let s = both!(self, f => f.exitInitializationMode(), f => f.exitInitializationMode());
        self.check(&|| self.f("ExitInitializationMode"), s)
    }

    /// In event mode: fmi2NewDiscreteStates / fmi3UpdateDiscreteStates until no new discrete
    /// states are needed (refusing terminateSimulation), then EnterContinuousTimeMode.
    pub fn event_iteration(&self) -> Result<EventResult> {
        let mut r = EventResult::default();
        let name = self.f(if self.version == FmiVersion::V2 { "NewDiscreteStates" } else { "UpdateDiscreteStates" });
        for _ in 0..100 {
            let (mut again, mut terminate, mut nominals, mut values) = (false, false, false, false);
            let s = both!(self,
                f => f.newDiscreteStates(&mut again, &mut terminate, &mut nominals, &mut values, &mut None),
                f => f.updateDiscreteStates(&mut again, &mut terminate, &mut nominals, &mut values, &mut None)
            );
            self.check(&|| name.clone(), s)?;
            if terminate {
                bail!("{}: {name} asked to terminate the simulation: {}", self.id, self.log.text());
            }
            r.states_changed |= values;
            if !again {
                let s = both!(self, f => f.enterContinuousTimeMode(), f => f.enterContinuousTimeMode());
                self.check(&|| self.f("EnterContinuousTimeMode"), s)?;
                return Ok(r);
            }
        }
        bail!("{}: {name} still needs new discrete states after 100 iterations", self.id)
    }

    /// EnterEventMode, then [`MeFmu::event_iteration`].
    pub fn handle_event(&self) -> Result<EventResult> {
        let s = both!(self, f => f.enterEventMode(), f => f.enterEventMode());
        self.check(&|| self.f("EnterEventMode"), s)?;
        self.event_iteration()
    }

    pub fn set_time(&self, t: f64) -> Result<()> {
        let s = both!(self, f => f.setTime(t), f => f.setTime(t));
        self.check(&|| format!("{}({t})", self.f("SetTime")), s)
    }

    pub fn set_states(&self, x: &[f64]) -> Result<()> {
        let s = both!(self, f => f.setContinuousStates(x), f => f.setContinuousStates(x));
        self.check(&|| format!("{}({x:?})", self.f("SetContinuousStates")), s)
    }

    pub fn get_states(&self, x: &mut [f64]) -> Result<()> {
        let s = both!(self, f => f.getContinuousStates(x), f => f.getContinuousStates(x));
        self.check(&|| self.f("GetContinuousStates"), s)
    }

    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<()> {
        let s = both!(self, f => f.getDerivatives(dx), f => f.getContinuousStateDerivatives(dx));
        self.check(
            &|| self.f(if self.version == FmiVersion::V2 { "GetDerivatives" } else { "GetContinuousStateDerivatives" }),
            s,
        )
    }

    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<()> {
        let s = both!(self, f => f.getEventIndicators(z), f => f.getEventIndicators(z));
        self.check(&|| self.f("GetEventIndicators"), s)
    }

    /// GetDirectionalDerivative: `out` = ∂unknowns/∂knowns · seed.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let s = both!(self,
            f => f.getDirectionalDerivative(unknowns, knowns, seed, out),
            f => f.getDirectionalDerivative(unknowns, knowns, seed, out)
        );
        self.check(&|| format!("{}(unknowns {unknowns:?}, knowns {knowns:?})", self.f("GetDirectionalDerivative")), s)
    }

    /// CompletedIntegratorStep (noSetFMUStatePriorToCurrentPoint = true): whether the FMU asks
    /// for event mode; terminateSimulation is refused.
    pub fn completed_integrator_step(&self) -> Result<bool> {
        let (mut enter, mut terminate) = (false, false);
        let s = both!(self,
            f => {
                let (mut e, mut t): (fmi2Boolean, fmi2Boolean) = (0, 0);
                let s = f.completedIntegratorStep(fmi2True, &mut e, &mut t);
                (enter, terminate) = (e != 0, t != 0);
                s
            },
            f => f.completedIntegratorStep(true, &mut enter, &mut terminate)
        );
        self.check(&|| self.f("CompletedIntegratorStep"), s)?;
        if terminate {
            bail!(
                "{}: {} asked to terminate the simulation: {}",
                self.id,
                self.f("CompletedIntegratorStep"),
                self.log.text()
            );
        }
        Ok(enter)
    }

    /// GetFMUstate into the slot [`MeFmu::restore_state`] restores (a previous one is freed).
    pub fn save_state(&self) -> Result<()> {
        let mut s = self.saved.get();
        let r = both!(self, f => f.getFMUstate(&mut s), f => f.getFMUState(&mut s));
        self.saved.set(s);
        self.check(&|| self.f("GetFMUstate"), r)
    }

    /// SetFMUstate of the saved state (the way back after an error, FMI 2.0 §2.1.3).
    pub fn restore_state(&self) -> Result<()> {
        let s = self.saved.get();
        if s.is_null() {
            bail!("{}: no FMU state saved to restore", self.id);
        }
        let r = both!(self, f => f.setFMUstate(s), f => f.setFMUState(s));
        self.check(&|| self.f("SetFMUstate"), r)
    }
}

impl Drop for MeFmu {
    fn drop(&mut self) {
        let mut s = self.saved.get();
        if !s.is_null() {
            // Nothing to do about a failure while dropping: the instance is freed next.
            match &self.inner {
                Inner::V2(f, _) => {
                    let _ = f.freeFMUstate(&mut s);
                }
                Inner::V3(f, _) => {
                    let _ = f.freeFMUState(&mut s);
                }
            }
        }
    }
}
