//! One Model Exchange instance of one FMU, loaded with fmi-rs (`FMU2<ME>`): value references by
//! name, the continuous states and derivatives in the modelDescription's order, every call's
//! fmi2Status checked (an error names the function, the FMU and its last log lines), FMI time
//! summed.
//!
//! The methods take `&self` (fmi-rs's `FMU2` does), so that the coupled system can be the
//! `&self` right-hand side of an [`lv_reference::integrate::OdeSystem`].

use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::types::{fmi2Boolean, fmi2FMUstate, fmi2Status, fmi2True};
use fmi_rs::fmi2::{FMU2, ME};
use fmi_rs::model_description::fmi2::{Causality, VariableType};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::master::Recorder;

/// What the event iteration (fmi2NewDiscreteStates until nothing is left) reported.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EventResult {
    /// valuesOfContinuousStatesChanged was set: the integrator must restart from the FMU's states.
    pub states_changed: bool,
}

/// One Model Exchange instance.
pub struct MeFmu {
    pub id: String,
    fmu: Arc<FMU2<ME>>,
    log: Arc<Recorder>,
    vars: BTreeMap<String, (u32, Causality, bool)>,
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
    /// The state saved by [`MeFmu::save_state`], for [`MeFmu::restore_state`].
    saved: Cell<fmi2FMUstate>,
    // Dropped after `fmu` (field order): holds the unpacked FMU.
    _builder: FMU2Builder,
}

impl MeFmu {
    /// Unpacks `path` into a temporary directory and instantiates it for Model Exchange.
    pub fn load(path: &Path, instance: &str) -> Result<MeFmu> {
        let b = FMU2Builder::new(&path).map_err(|e| anyhow!("{}: cannot load: {e}", path.display()))?;
        let md = &b.model_description;
        let me = md
            .modelExchange
            .as_ref()
            .ok_or_else(|| anyhow!("{}: no ModelExchange interface in its modelDescription.xml", path.display()))?;
        let id = me.modelIdentifier.clone();
        let var_at = |index: u32| {
            (index as usize).checked_sub(1).and_then(|i| md.modelVariables.get(i)).ok_or_else(|| {
                anyhow!("{id}: ModelStructure names variable index {index}, not in ModelVariables (1-based)")
            })
        };
        let mut state_vrs = Vec::new();
        let mut derivative_vrs = Vec::new();
        for d in &md.derivatives {
            let dv = var_at(d.index)?;
            let VariableType::Real { derivative: Some(s), .. } = &dv.variableType else {
                bail!("{id}: `{}` is listed in <Derivatives> but has no `derivative` attribute", dv.name);
            };
            derivative_vrs.push(dv.valueReference);
            state_vrs.push(var_at(*s)?.valueReference);
        }
        let log = Arc::new(Recorder::default());
        let fmu = FMU2::<ME>::new(
            b.unzipdir.path(),
            &id,
            instance,
            &md.guid,
            false,
            false,
            false,
            log.clone(),
            !me.canNotUseMemoryManagementFunctions,
        )
        .map_err(|e| anyhow!("{id}: fmi2Instantiate (ModelExchange) failed: {e} {}", log.text()))?;
        let vars = md
            .modelVariables
            .iter()
            .map(|v| {
                (v.name.clone(), (v.valueReference, v.causality, matches!(v.variableType, VariableType::Real { .. })))
            })
            .collect();
        Ok(MeFmu {
            provides_directional_derivative: me.providesDirectionalDerivative,
            can_get_and_set_state: me.canGetAndSetFMUstate,
            completed_step_needed: !me.completedIntegratorStepNotNeeded,
            n_event_indicators: md.numberOfEventIndicators as usize,
            id,
            fmu,
            log,
            vars,
            state_vrs,
            derivative_vrs,
            calls: Cell::new(Duration::ZERO),
            n_calls: Cell::new(0),
            timing: Cell::new(true),
            saved: Cell::new(std::ptr::null_mut()),
            _builder: b,
        })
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

    fn check(&self, what: &dyn Fn() -> String, s: fmi2Status) -> Result<()> {
        match s {
            fmi2Status::Ok | fmi2Status::Warning => Ok(()),
            other => bail!("{}: {} returned {other:?}: {}", self.id, what(), self.log.text()),
        }
    }

    fn timed<T>(&self, f: impl FnOnce(&FMU2<ME>) -> T) -> T {
        self.n_calls.set(self.n_calls.get() + 1);
        if !self.timing.get() {
            return f(&self.fmu);
        }
        let t0 = Instant::now();
        let r = f(&self.fmu);
        self.calls.set(self.calls.get() + t0.elapsed());
        r
    }

    pub fn set_reals(&self, vrs: &[u32], x: &[f64]) -> Result<()> {
        let s = self.timed(|f| f.setReal(vrs, x));
        self.check(&|| format!("fmi2SetReal({vrs:?}, {x:?})"), s)
    }

    pub fn get_reals(&self, vrs: &[u32], x: &mut [f64]) -> Result<()> {
        let s = self.timed(|f| f.getReal(vrs, x));
        self.check(&|| format!("fmi2GetReal({vrs:?})"), s)
    }

    /// Sets a parameter by name, Real or Integer after the modelDescription.
    pub fn set_param(&self, name: &str, x: f64) -> Result<()> {
        let (vr, _, real) =
            *self.vars.get(name).ok_or_else(|| anyhow!("{}: no variable `{name}` in its modelDescription", self.id))?;
        if real {
            let s = self.timed(|f| f.setReal(&[vr], &[x]));
            self.check(&|| format!("fmi2SetReal({name} = {x})"), s)
        } else {
            let i = x as i32;
            let s = self.timed(|f| f.setInteger(&[vr], &[i]));
            self.check(&|| format!("fmi2SetInteger({name} = {i})"), s)
        }
    }

    /// fmi2Reset: back to the instantiated state with every variable at its start value; the
    /// kept log lines and the FMI call time and count are cleared too (the saved FMU state is
    /// kept, overwritten by the next [`MeFmu::save_state`]).
    pub fn reset(&self) -> Result<()> {
        let s = self.timed(|f| f.reset());
        self.check(&|| "fmi2Reset".into(), s)?;
        self.log.clear();
        self.calls.set(Duration::ZERO);
        self.n_calls.set(0);
        Ok(())
    }

    /// fmi2SetupExperiment(tolerance, 0, t_end) and fmi2EnterInitializationMode.
    pub fn enter_init(&self, tolerance: f64, t_end: f64) -> Result<()> {
        let s = self.timed(|f| f.setupExperiment(Some(tolerance), 0.0, Some(t_end)));
        self.check(&|| "fmi2SetupExperiment".into(), s)?;
        let s = self.timed(|f| f.enterInitializationMode());
        self.check(&|| "fmi2EnterInitializationMode".into(), s)
    }

    /// fmi2ExitInitializationMode (the instance is then in event mode).
    pub fn exit_init(&self) -> Result<()> {
        let s = self.timed(|f| f.exitInitializationMode());
        self.check(&|| "fmi2ExitInitializationMode".into(), s)
    }

    /// In event mode: fmi2NewDiscreteStates until no new discrete states are needed (refusing
    /// terminateSimulation), then fmi2EnterContinuousTimeMode.
    pub fn event_iteration(&self) -> Result<EventResult> {
        let mut r = EventResult::default();
        for _ in 0..100 {
            let (mut again, mut terminate, mut nominals, mut values, mut next) = (false, false, false, false, None);
            let s =
                self.timed(|f| f.newDiscreteStates(&mut again, &mut terminate, &mut nominals, &mut values, &mut next));
            self.check(&|| "fmi2NewDiscreteStates".into(), s)?;
            if terminate {
                bail!("{}: fmi2NewDiscreteStates asked to terminate the simulation: {}", self.id, self.log.text());
            }
            r.states_changed |= values;
            if !again {
                let s = self.timed(|f| f.enterContinuousTimeMode());
                self.check(&|| "fmi2EnterContinuousTimeMode".into(), s)?;
                return Ok(r);
            }
        }
        bail!("{}: fmi2NewDiscreteStates still needs new discrete states after 100 iterations", self.id)
    }

    /// fmi2EnterEventMode, then [`MeFmu::event_iteration`].
    pub fn handle_event(&self) -> Result<EventResult> {
        let s = self.timed(|f| f.enterEventMode());
        self.check(&|| "fmi2EnterEventMode".into(), s)?;
        self.event_iteration()
    }

    pub fn set_time(&self, t: f64) -> Result<()> {
        let s = self.timed(|f| f.setTime(t));
        self.check(&|| format!("fmi2SetTime({t})"), s)
    }

    pub fn set_states(&self, x: &[f64]) -> Result<()> {
        let s = self.timed(|f| f.setContinuousStates(x));
        self.check(&|| format!("fmi2SetContinuousStates({x:?})"), s)
    }

    pub fn get_states(&self, x: &mut [f64]) -> Result<()> {
        let s = self.timed(|f| f.getContinuousStates(x));
        self.check(&|| "fmi2GetContinuousStates".into(), s)
    }

    pub fn get_derivatives(&self, dx: &mut [f64]) -> Result<()> {
        let s = self.timed(|f| f.getDerivatives(dx));
        self.check(&|| "fmi2GetDerivatives".into(), s)
    }

    pub fn get_event_indicators(&self, z: &mut [f64]) -> Result<()> {
        let s = self.timed(|f| f.getEventIndicators(z));
        self.check(&|| "fmi2GetEventIndicators".into(), s)
    }

    /// fmi2GetDirectionalDerivative: `out` = ∂unknowns/∂knowns · seed.
    pub fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let s = self.timed(|f| f.getDirectionalDerivative(unknowns, knowns, seed, out));
        self.check(&|| format!("fmi2GetDirectionalDerivative(unknowns {unknowns:?}, knowns {knowns:?})"), s)
    }

    /// fmi2CompletedIntegratorStep (noSetFMUStatePriorToCurrentPoint = true): whether the FMU
    /// asks for event mode; terminateSimulation is refused.
    pub fn completed_integrator_step(&self) -> Result<bool> {
        let (mut enter, mut terminate): (fmi2Boolean, fmi2Boolean) = (0, 0);
        let s = self.timed(|f| f.completedIntegratorStep(fmi2True, &mut enter, &mut terminate));
        self.check(&|| "fmi2CompletedIntegratorStep".into(), s)?;
        if terminate != 0 {
            bail!("{}: fmi2CompletedIntegratorStep asked to terminate the simulation: {}", self.id, self.log.text());
        }
        Ok(enter != 0)
    }

    /// fmi2GetFMUstate into the slot [`MeFmu::restore_state`] restores (a previous one is freed).
    pub fn save_state(&self) -> Result<()> {
        let mut s = self.saved.get();
        let r = self.timed(|f| f.getFMUstate(&mut s));
        self.saved.set(s);
        self.check(&|| "fmi2GetFMUstate".into(), r)
    }

    /// fmi2SetFMUstate of the saved state (the way back after an fmi2Error, FMI 2.0 §2.1.3).
    pub fn restore_state(&self) -> Result<()> {
        let s = self.saved.get();
        if s.is_null() {
            bail!("{}: no FMU state saved to restore", self.id);
        }
        let r = self.timed(|f| f.setFMUstate(s));
        self.check(&|| "fmi2SetFMUstate".into(), r)
    }
}

impl Drop for MeFmu {
    fn drop(&mut self) {
        let mut s = self.saved.get();
        if !s.is_null() {
            // Nothing to do about a failure while dropping: the instance is freed next.
            let _ = self.fmu.freeFMUstate(&mut s);
        }
    }
}
