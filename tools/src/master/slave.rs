//! One FMU instance of the co-simulation, loaded with fmi-rs: value references by name, FMI
//! calls timed, failures carrying the FMU's log.

use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::log::Logger;
use fmi_rs::fmi2::types::{fmi2FMUstate, fmi2Status};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::{Causality, VariableType};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, Weak};
use std::time::{Duration, Instant};

/// The fmi-rs logger of the tool and its tests: keeps the last 64 messages an FMU logs, to
/// attach them to errors.
#[derive(Default)]
pub struct Recorder(Mutex<Vec<String>>);

impl Recorder {
    /// The kept messages, `Status [category] message`, oldest first.
    pub fn messages(&self) -> Vec<String> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Forgets the kept messages (a reused instance starts a new log).
    pub fn clear(&self) {
        if let Ok(mut v) = self.0.lock() {
            v.clear();
        }
    }

    /// `FMU log: m1 | m2 …`, or `(the FMU logged nothing)`.
    pub fn text(&self) -> String {
        let v = self.messages();
        if v.is_empty() {
            "(the FMU logged nothing)".into()
        } else {
            format!("FMU log: {}", v.join(" | "))
        }
    }
}

impl Logger for Recorder {
    fn log_call(&self, _status: fmi2Status, _message: &str) {}
    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        if let Ok(mut v) = self.0.lock() {
            if v.len() >= 64 {
                v.remove(0);
            }
            v.push(format!("{status:?} [{category}] {message}"));
        }
    }
}

/// An .fmu unpacked once: its temporary directory (removed when the last [`Slave`] of it is
/// dropped) and its modelDescription. Every instance of the same .fmu in the process shares it,
/// and so shares one dlopen'ed library (the FMUs support several instances in one process:
/// the threads suite of lv-fmu-tests).
pub struct Unpacked {
    pub path: PathBuf,
    builder: FMU2Builder,
}

impl Unpacked {
    /// The unpacked `path`: the one already in use in this process, or unpacked now.
    pub fn get(path: &Path) -> Result<Arc<Unpacked>> {
        static CACHE: OnceLock<Mutex<HashMap<PathBuf, Weak<Unpacked>>>> = OnceLock::new();
        let key = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
        let mut map = cache.lock().map_err(|_| anyhow!("the cache of unpacked FMUs is poisoned"))?;
        if let Some(u) = map.get(&key).and_then(Weak::upgrade) {
            return Ok(u);
        }
        let builder = FMU2Builder::new(&path).map_err(|e| anyhow!("{}: cannot load: {e}", path.display()))?;
        let u = Arc::new(Unpacked { path: path.to_path_buf(), builder });
        map.retain(|_, w| w.strong_count() > 0);
        map.insert(key, Arc::downgrade(&u));
        Ok(u)
    }
}

/// One Co-Simulation instance of one FMU, its value references by name, and the time spent in
/// its FMI calls.
pub struct Slave {
    pub id: String,
    fmu: Arc<FMU2<CS>>,
    log: Arc<Recorder>,
    vars: BTreeMap<String, (u32, bool, Causality)>,
    pub can_variable_step: bool,
    /// Time inside this instance's FMI calls while [`Slave::timing`] is on.
    pub calls: Duration,
    /// Whether each FMI call is timed into [`Slave::calls`] (on by default; the master turns it off
    /// and times its whole loop of communication steps at once: two clock reads per step were 3 %
    /// of the CPU of an I4 Monte Carlo, measured with perf).
    pub timing: bool,
    // Dropped after `fmu` (field order): holds the unpacked FMU.
    unpacked: Arc<Unpacked>,
}

impl Slave {
    /// Instantiates `path` (Co-Simulation), unpacking it unless this process already has it
    /// unpacked ([`Unpacked::get`]).
    pub fn load(path: &Path, instance: &str) -> Result<Slave> {
        Slave::instantiate(Unpacked::get(path)?, instance)
    }

    /// fmi2Instantiate (Co-Simulation) of an unpacked FMU.
    pub fn instantiate(unpacked: Arc<Unpacked>, instance: &str) -> Result<Slave> {
        let path = &unpacked.path;
        let b = &unpacked.builder;
        let md = &b.model_description;
        let cs = md.coSimulation.as_ref().ok_or_else(|| anyhow!("{}: no CoSimulation interface", path.display()))?;
        let log = Arc::new(Recorder::default());
        let fmu = FMU2::<CS>::new(
            b.unzipdir.path(),
            &cs.modelIdentifier,
            instance,
            &md.guid,
            false,
            false,
            false,
            log.clone(),
            !cs.canNotUseMemoryManagementFunctions,
        )
        .map_err(|e| anyhow!("{}: fmi2Instantiate failed: {e} {}", cs.modelIdentifier, log_text(&log)))?;
        let vars = md
            .modelVariables
            .iter()
            .map(|v| {
                (v.name.clone(), (v.valueReference, matches!(v.variableType, VariableType::Real { .. }), v.causality))
            })
            .collect();
        Ok(Slave {
            id: cs.modelIdentifier.clone(),
            fmu,
            log,
            vars,
            can_variable_step: cs.canHandleVariableCommunicationStepSize,
            calls: Duration::ZERO,
            timing: true,
            unpacked,
        })
    }

    /// The unpacked FMU of this instance.
    pub fn unpacked(&self) -> &Arc<Unpacked> {
        &self.unpacked
    }

    /// fmi2Reset: back to the instantiated state with every variable at its start value; the
    /// kept log messages and the call time are cleared too.
    pub fn reset(&mut self) -> Result<()> {
        let s = self.timed(|f| f.reset());
        self.check(&|| "fmi2Reset".into(), s)?;
        self.log.clear();
        self.calls = Duration::ZERO;
        Ok(())
    }

    /// The variable `name`: (value reference, whether it is Real, causality).
    pub fn variable(&self, name: &str) -> Option<(u32, bool, Causality)> {
        self.vars.get(name).copied()
    }

    /// Whether the FMU has a variable `name` of causality input.
    pub fn has_input(&self, name: &str) -> bool {
        self.vars.get(name).is_some_and(|v| v.2 == Causality::Input)
    }

    pub fn vr(&self, name: &str) -> Result<u32> {
        self.vars
            .get(name)
            .map(|v| v.0)
            .ok_or_else(|| anyhow!("{}: no variable `{name}` in its modelDescription", self.id))
    }

    fn check(&self, what: &dyn Fn() -> String, s: fmi2Status) -> Result<()> {
        match s {
            fmi2Status::Ok | fmi2Status::Warning => Ok(()),
            other => bail!("{}: {} returned {other:?}: {}", self.id, what(), log_text(&self.log)),
        }
    }

    fn timed<T>(&mut self, f: impl FnOnce(&FMU2<CS>) -> T) -> T {
        if !self.timing {
            return f(&self.fmu);
        }
        let t0 = Instant::now();
        let r = f(&self.fmu);
        self.calls += t0.elapsed();
        r
    }

    pub fn set_reals(&mut self, vrs: &[u32], x: &[f64]) -> Result<()> {
        let s = self.timed(|f| f.setReal(vrs, x));
        self.check(&|| format!("fmi2SetReal({vrs:?}, {x:?})"), s)
    }

    pub fn get_reals(&mut self, vrs: &[u32], x: &mut [f64]) -> Result<()> {
        let s = self.timed(|f| f.getReal(vrs, x));
        self.check(&|| format!("fmi2GetReal({vrs:?})"), s)
    }

    /// Sets a parameter by name, Real or Integer after the modelDescription.
    pub fn set_param(&mut self, name: &str, x: f64) -> Result<()> {
        let (vr, real, _) =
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

    /// Sets a Real variable by name.
    pub fn set(&mut self, name: &str, x: f64) -> Result<()> {
        let vr = self.vr(name)?;
        self.set_reals(&[vr], &[x])
    }

    /// Reads an Integer variable by name.
    pub fn get_integer(&mut self, name: &str) -> Result<i32> {
        let vr = self.vr(name)?;
        let mut x = [0i32];
        let s = self.timed(|f| f.getInteger(&[vr], &mut x));
        self.check(&|| format!("fmi2GetInteger({name})"), s)?;
        Ok(x[0])
    }

    pub fn get(&mut self, name: &str) -> Result<f64> {
        let vr = self.vr(name)?;
        let mut x = [f64::NAN];
        self.get_reals(&[vr], &mut x)?;
        Ok(x[0])
    }

    /// fmi2SetupExperiment(0, t_end) and fmi2EnterInitializationMode.
    pub fn enter_init(&mut self, t_end: f64) -> Result<()> {
        let s = self.timed(|f| f.setupExperiment(None, 0.0, Some(t_end)));
        self.check(&|| "fmi2SetupExperiment".into(), s)?;
        let s = self.timed(|f| f.enterInitializationMode());
        self.check(&|| "fmi2EnterInitializationMode".into(), s)
    }

    pub fn exit_init(&mut self) -> Result<()> {
        let s = self.timed(|f| f.exitInitializationMode());
        self.check(&|| "fmi2ExitInitializationMode".into(), s)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let s = self.timed(|f| f.doStep(t, h, 1));
        self.check(&|| format!("fmi2DoStep(t = {t}, h = {h})"), s)
    }

    /// The FMU state, serialized (fmi2GetFMUstate, fmi2SerializeFMUstate, fmi2FreeFMUstate).
    pub fn save_state(&mut self) -> Result<Vec<u8>> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let r = self.timed(|f| f.getFMUstate(&mut s));
        self.check(&|| "fmi2GetFMUstate".into(), r)?;
        let mut n = 0usize;
        let r = self.timed(|f| f.serializedFMUstateSize(s, &mut n));
        let mut bytes = vec![0u8; n];
        let saved = self.check(&|| "fmi2SerializedFMUstateSize".into(), r).and_then(|()| {
            let r = self.timed(|f| f.serializeFMUstate(s, &mut bytes));
            self.check(&|| "fmi2SerializeFMUstate".into(), r)
        });
        let r = self.timed(|f| f.freeFMUstate(&mut s));
        saved.and_then(|()| self.check(&|| "fmi2FreeFMUstate".into(), r)).map(|()| bytes)
    }

    /// Restores a state from [`Slave::save_state`]'s bytes (fmi2DeSerializeFMUstate,
    /// fmi2SetFMUstate, fmi2FreeFMUstate).
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let r = self.timed(|f| f.deSerializeFMUstate(bytes, &mut s));
        self.check(&|| "fmi2DeSerializeFMUstate".into(), r)?;
        let r = self.timed(|f| f.setFMUstate(s));
        let set = self.check(&|| "fmi2SetFMUstate".into(), r);
        let r = self.timed(|f| f.freeFMUstate(&mut s));
        set.and_then(|()| self.check(&|| "fmi2FreeFMUstate".into(), r))
    }
}

fn log_text(log: &Recorder) -> String {
    log.text()
}
