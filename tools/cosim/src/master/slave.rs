//! One FMU instance of the co-simulation, loaded with fmi-rs (FMI 2.0 or FMI 3.0, after the
//! archive's `fmiVersion`): value references by name, FMI calls timed, failures carrying the
//! FMU's log.

use crate::fmi_version::FmiVersion;
use anyhow::{anyhow, bail, Result};
use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::types::{fmi2FMUstate, fmi2Status};
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::fmi3::builder::FMU3Builder;
use fmi_rs::fmi3::types::fmi3Status;
use fmi_rs::fmi3::FMU3;
use fmi_rs::model_description::fmi2::{Causality, VariableType};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock, Weak};

pub use super::recorder::Recorder;
use std::time::{Duration, Instant};

/// The `fmiVersion` of an .fmu's modelDescription.xml.
pub fn fmi_version_of(path: &Path) -> Result<FmiVersion> {
    let file = std::fs::File::open(path).map_err(|e| anyhow!("{}: cannot open: {e}", path.display()))?;
    let mut z = zip::ZipArchive::new(file).map_err(|e| anyhow!("{}: not a zip archive: {e}", path.display()))?;
    let xml = crate::archive::read_entry(&mut z, crate::archive::MODEL_DESCRIPTION)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let head =
        crate::archive::read_head(&String::from_utf8_lossy(&xml)).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    let v = head.fmi_version.unwrap_or_default();
    FmiVersion::from_attribute(&v)
        .ok_or_else(|| anyhow!("{}: fmiVersion \"{v}\" (this master imports FMI 2.0 and FMI 3.0)", path.display()))
}

/// The host's binary of an unpacked FMI 3.0 FMU (`binaries/x86_64-linux/<id>.so` here), loaded,
/// and its `resources/` folder if it has one: what fmi-rs's FMU3 instantiation functions take.
pub(crate) fn fmi3_library(
    unzipdir: &Path,
    id: &str,
) -> Result<(Box<dyn fmi_rs::fmi3::Implementation>, Option<PathBuf>)> {
    let so = unzipdir.join(FmiVersion::V3.entry(crate::platform::Platform::host()?, id));
    let lib = fmi_rs::fmi3::native::NativeLibrary::load(&so)
        .map_err(|e| anyhow!("{id}: cannot load {}: {e}", so.display()))?;
    let resources = unzipdir.join("resources");
    Ok((Box::new(lib), resources.is_dir().then_some(resources)))
}

/// What fmi-rs unpacked and parsed, per FMI version.
enum Builder {
    V2(FMU2Builder),
    V3(FMU3Builder),
}

/// An .fmu unpacked once: its temporary directory (removed when the last [`Slave`] of it is
/// dropped) and its modelDescription. Every instance of the same .fmu in the process shares it,
/// and so shares one dlopen'ed library (the FMUs support several instances in one process:
/// the threads suite of lv-fmu-tests).
pub struct Unpacked {
    pub path: PathBuf,
    pub version: FmiVersion,
    builder: Builder,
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
        let cannot = |e: &dyn std::fmt::Display| anyhow!("{}: cannot load: {e}", path.display());
        let version = fmi_version_of(path)?;
        let builder = match version {
            FmiVersion::V2 => Builder::V2(FMU2Builder::new(&path).map_err(|e| cannot(&e))?),
            FmiVersion::V3 => Builder::V3(FMU3Builder::new(&path).map_err(|e| cannot(&e))?),
        };
        let u = Arc::new(Unpacked { path: path.to_path_buf(), version, builder });
        map.retain(|_, w| w.strong_count() > 0);
        map.insert(key, Arc::downgrade(&u));
        Ok(u)
    }
}

/// One FMI call in either version: `both!(self, f => FMI 2.0 call, f => FMI 3.0 call)`, its status
/// as a [`Status`] (one closure, so both arms may borrow the same buffers).
macro_rules! both {
    ($s:expr, $f:ident => $v2:expr, $g:ident => $v3:expr) => {
        $s.timed(|i| match i {
            Fmu::V2($f) => Status::from($v2),
            Fmu::V3($g) => Status::from($v3),
        })
    };
}

/// The fmi-rs instance, per FMI version.
enum Fmu {
    V2(Arc<FMU2<CS>>),
    V3(Arc<FMU3>),
}

/// One FMI call's status, either version's, as the master judges it.
#[derive(Debug, Clone, Copy)]
struct Status {
    ok: bool,
    shown: &'static str,
}

impl From<fmi2Status> for Status {
    fn from(s: fmi2Status) -> Status {
        let ok = matches!(s, fmi2Status::Ok | fmi2Status::Warning);
        let shown = match s {
            fmi2Status::Ok => "Ok",
            fmi2Status::Warning => "Warning",
            fmi2Status::Discard => "Discard",
            fmi2Status::Error => "Error",
            fmi2Status::Fatal => "Fatal",
            _ => "Pending",
        };
        Status { ok, shown }
    }
}

impl From<fmi3Status> for Status {
    fn from(s: fmi3Status) -> Status {
        let ok = matches!(s, fmi3Status::Ok | fmi3Status::Warning);
        let shown = match s {
            fmi3Status::Ok => "Ok",
            fmi3Status::Warning => "Warning",
            fmi3Status::Discard => "Discard",
            fmi3Status::Error => "Error",
            fmi3Status::Fatal => "Fatal",
        };
        Status { ok, shown }
    }
}

/// One Co-Simulation instance of one FMU (FMI 2.0 or 3.0), its value references by name, and
/// the time spent in its FMI calls.
pub struct Slave {
    pub id: String,
    fmu: Fmu,
    log: Arc<Recorder>,
    vars: BTreeMap<String, (u32, bool, Causality)>,
    /// FMI 3.0: the array elements by their FMI 2.0 scalar names ([`arrays`]).
    elements: BTreeMap<String, arrays::Element>,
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

mod arrays;
pub(crate) use arrays::{elements3, replace, Element};

/// An FMI 3.0 causality in FMI 2.0's terms (a structural parameter is a parameter here).
pub(crate) fn causality3(c: fmi_rs::model_description::fmi3::Causality) -> Causality {
    use fmi_rs::model_description::fmi3::Causality as C3;
    match c {
        C3::Parameter | C3::StructuralParameter => Causality::Parameter,
        C3::CalculatedParameter => Causality::CalculatedParameter,
        C3::Input => Causality::Input,
        C3::Output => Causality::Output,
        C3::Local => Causality::Local,
        C3::Independent => Causality::Independent,
    }
}

impl Slave {
    /// Instantiates `path` (Co-Simulation), unpacking it unless this process already has it
    /// unpacked ([`Unpacked::get`]).
    pub fn load(path: &Path, instance: &str) -> Result<Slave> {
        Slave::instantiate(Unpacked::get(path)?, instance)
    }

    /// fmi2Instantiate / fmi3InstantiateCoSimulation (without event mode or early return) of an
    /// unpacked FMU.
    pub fn instantiate(unpacked: Arc<Unpacked>, instance: &str) -> Result<Slave> {
        let path = &unpacked.path;
        let log = Arc::new(Recorder::default());
        let no_cs = || anyhow!("{}: no CoSimulation interface", path.display());
        let mut elements = BTreeMap::new();
        let (id, fmu, vars, can_variable_step) = match &unpacked.builder {
            Builder::V2(b) => {
                let md = &b.model_description;
                let cs = md.coSimulation.as_ref().ok_or_else(no_cs)?;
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
                .map_err(|e| anyhow!("{}: fmi2Instantiate failed: {e} {}", cs.modelIdentifier, log.text()))?;
                let vars = md
                    .modelVariables
                    .iter()
                    .map(|v| {
                        let real = matches!(v.variableType, VariableType::Real { .. });
                        (v.name.clone(), (v.valueReference, real, v.causality))
                    })
                    .collect();
                (cs.modelIdentifier.clone(), Fmu::V2(fmu), vars, cs.canHandleVariableCommunicationStepSize)
            }
            Builder::V3(b) => {
                use fmi_rs::model_description::fmi3::VariableType as T3;
                let md = &b.model_description;
                let cs = md.coSimulation.as_ref().ok_or_else(no_cs)?;
                let id = &cs.modelIdentifier;
                let (lib, resources) = fmi3_library(b.unzipdir.path(), id)?;
                let fmu = FMU3::instantiateCoSimulation(
                    lib,
                    resources.as_deref(),
                    instance,
                    &md.instantiationToken,
                    false,
                    false,
                    false,
                    false,
                    log.clone(),
                    false,
                    None,
                )
                .map_err(|e| anyhow!("{id}: fmi3InstantiateCoSimulation failed: {e} {}", log.text()))?;
                let vars = md
                    .modelVariables
                    .iter()
                    .map(|v| {
                        let real = matches!(v.variableType, T3::Float64 { .. });
                        (v.name.clone(), (v.valueReference, real, causality3(v.causality)))
                    })
                    .collect();
                elements = arrays::elements3(md);
                (id.clone(), Fmu::V3(fmu), vars, cs.canHandleVariableCommunicationStepSize)
            }
        };
        Ok(Slave { id, fmu, log, vars, elements, can_variable_step, calls: Duration::ZERO, timing: true, unpacked })
    }

    /// The unpacked FMU of this instance.
    pub fn unpacked(&self) -> &Arc<Unpacked> {
        &self.unpacked
    }

    /// The FMI version of this instance.
    pub fn version(&self) -> FmiVersion {
        self.unpacked.version
    }

    /// The name of the version's function (`fmi2DoStep` / `fmi3DoStep`): `name` without prefix.
    fn f(&self, name: &str) -> String {
        format!("{}{name}", self.version().prefix())
    }

    /// fmi2Reset / fmi3Reset: back to the instantiated state with every variable at its start
    /// value; the kept log messages and the call time are cleared too.
    pub fn reset(&mut self) -> Result<()> {
        let s = both!(self, f => f.reset(), f => f.reset());
        self.check(&|| self.f("Reset"), s)?;
        self.log.clear();
        self.calls = Duration::ZERO;
        Ok(())
    }

    /// The variable `name`: (value reference, whether it is Real / Float64, causality).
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

    fn check(&self, what: &dyn Fn() -> String, s: Status) -> Result<()> {
        if s.ok {
            Ok(())
        } else {
            bail!("{}: {} returned {}: {}", self.id, what(), s.shown, self.log.text())
        }
    }

    /// One FMI call on the instance (either version), timed when [`Slave::timing`].
    fn timed<T>(&mut self, f: impl FnOnce(&Fmu) -> T) -> T {
        let t0 = self.timing.then(Instant::now);
        let r = f(&self.fmu);
        if let Some(t0) = t0 {
            self.calls += t0.elapsed();
        }
        r
    }

    pub fn set_reals(&mut self, vrs: &[u32], x: &[f64]) -> Result<()> {
        let s = both!(self, f => f.setReal(vrs, x), f => f.setFloat64(vrs, x));
        self.check(&|| format!("{}({vrs:?}, {x:?})", self.f(self.real_name("Set"))), s)
    }

    pub fn get_reals(&mut self, vrs: &[u32], x: &mut [f64]) -> Result<()> {
        let s = both!(self, f => f.getReal(vrs, x), f => f.getFloat64(vrs, x));
        self.check(&|| format!("{}({vrs:?})", self.f(self.real_name("Get"))), s)
    }

    /// `SetReal` / `SetFloat64` (`GetReal` / `GetFloat64`) after the version.
    fn real_name(&self, verb: &str) -> &'static str {
        match (self.version(), verb) {
            (FmiVersion::V2, "Set") => "SetReal",
            (FmiVersion::V2, _) => "GetReal",
            (FmiVersion::V3, "Set") => "SetFloat64",
            (FmiVersion::V3, _) => "GetFloat64",
        }
    }

    /// Sets a parameter by name, Real (Float64) or Integer (Int32) after the modelDescription.
    /// FMI 3.0: an array element by its FMI 2.0 name ([`arrays`]).
    pub fn set_param(&mut self, name: &str, x: f64) -> Result<()> {
        if let Some(e) = self.array_element(name) {
            return self.set_element(e, x);
        }
        let (vr, real, _) =
            *self.vars.get(name).ok_or_else(|| anyhow!("{}: no variable `{name}` in its modelDescription", self.id))?;
        if real {
            let s = both!(self, f => f.setReal(&[vr], &[x]), f => f.setFloat64(&[vr], &[x]));
            self.check(&|| format!("{}({name} = {x})", self.f(self.real_name("Set"))), s)
        } else {
            let i = x as i32;
            let s = both!(self, f => f.setInteger(&[vr], &[i]), f => f.setInt32(&[vr], &[i]));
            self.check(&|| format!("{}({name} = {i})", self.f("SetInteger/Int32")), s)
        }
    }

    /// Sets a Real variable by name.
    pub fn set(&mut self, name: &str, x: f64) -> Result<()> {
        if let Some(e) = self.array_element(name) {
            return self.set_element(e, x);
        }
        let vr = self.vr(name)?;
        self.set_reals(&[vr], &[x])
    }

    /// Reads an Integer (Int32) variable by name.
    pub fn get_integer(&mut self, name: &str) -> Result<i32> {
        let vr = self.vr(name)?;
        let mut x = [0i32];
        let s = both!(self, f => f.getInteger(&[vr], &mut x), f => f.getInt32(&[vr], &mut x));
        self.check(&|| format!("{}({name})", self.f("GetInteger/Int32")), s)?;
        Ok(x[0])
    }

    pub fn get(&mut self, name: &str) -> Result<f64> {
        if let Some(e) = self.array_element(name) {
            return self.get_element(e);
        }
        let vr = self.vr(name)?;
        let mut x = [f64::NAN];
        self.get_reals(&[vr], &mut x)?;
        Ok(x[0])
    }

    /// fmi2SetupExperiment(0, t_end) and fmi2EnterInitializationMode; FMI 3.0:
    /// fmi3EnterInitializationMode(no tolerance, 0, t_end).
    pub fn enter_init(&mut self, t_end: f64) -> Result<()> {
        if let Fmu::V2(_) = self.fmu {
            let s = both!(self, f => f.setupExperiment(None, 0.0, Some(t_end)), _f => fmi3Status::Error);
            self.check(&|| "fmi2SetupExperiment".into(), s)?;
        }
        let s = both!(self, f => f.enterInitializationMode(), f => f.enterInitializationMode(None, 0.0, Some(t_end)));
        self.check(&|| self.f("EnterInitializationMode"), s)
    }

    pub fn exit_init(&mut self) -> Result<()> {
        let s = both!(self, f => f.exitInitializationMode(), f => f.exitInitializationMode());
        self.check(&|| self.f("ExitInitializationMode"), s)
    }

    /// One communication step. FMI 3.0: the step must end where it was asked to (the instance
    /// runs without event mode and without early return) and not ask to terminate.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        let mut flags = (false, false, false, f64::NAN);
        let s = both!(self, f => f.doStep(t, h, 1), f => {
            let (ev, term, early, last) = &mut flags;
            f.doStep(t, h, true, ev, term, early, last)
        });
        self.check(&|| format!("{}(t = {t}, h = {h})", self.f("DoStep")), s)?;
        if let Fmu::V3(_) = self.fmu {
            let (ev, term, early, last) = flags;
            if term || early || ev || last != t + h {
                bail!(
                    "{}: fmi3DoStep(t = {t}, h = {h}) returned OK with terminateSimulation = {term}, earlyReturn = \
                     {early}, eventHandlingNeeded = {ev}, lastSuccessfulTime = {last} (expected {}): {}",
                    self.id,
                    t + h,
                    self.log.text()
                );
            }
        }
        Ok(())
    }

    /// The FMU state, serialized (Get, Serialize, Free FMU state).
    pub fn save_state(&mut self) -> Result<Vec<u8>> {
        match &self.fmu {
            Fmu::V2(_) => self.save_state2(),
            Fmu::V3(_) => self.save_state3(),
        }
    }

    /// Restores a state from [`Slave::save_state`]'s bytes (Deserialize, Set, Free FMU state).
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        match &self.fmu {
            Fmu::V2(_) => self.restore_state2(bytes),
            Fmu::V3(_) => self.restore_state3(bytes),
        }
    }

    fn fmu2(&self) -> Result<Arc<FMU2<CS>>> {
        match &self.fmu {
            Fmu::V2(f) => Ok(f.clone()),
            Fmu::V3(_) => bail!("{}: an FMI 3.0 instance", self.id),
        }
    }

    fn fmu3(&self) -> Result<Arc<FMU3>> {
        match &self.fmu {
            Fmu::V3(f) => Ok(f.clone()),
            Fmu::V2(_) => bail!("{}: an FMI 2.0 instance", self.id),
        }
    }

    fn save_state2(&mut self) -> Result<Vec<u8>> {
        let f = self.fmu2()?;
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        self.check(&|| "fmi2GetFMUstate".into(), f.getFMUstate(&mut s).into())?;
        let mut n = 0usize;
        let mut bytes = Vec::new();
        let saved = self
            .check(&|| "fmi2SerializedFMUstateSize".into(), f.serializedFMUstateSize(s, &mut n).into())
            .and_then(|()| {
                bytes = vec![0u8; n];
                self.check(&|| "fmi2SerializeFMUstate".into(), f.serializeFMUstate(s, &mut bytes).into())
            });
        let r = f.freeFMUstate(&mut s).into();
        saved.and_then(|()| self.check(&|| "fmi2FreeFMUstate".into(), r)).map(|()| bytes)
    }

    fn restore_state2(&mut self, bytes: &[u8]) -> Result<()> {
        let f = self.fmu2()?;
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        self.check(&|| "fmi2DeSerializeFMUstate".into(), f.deSerializeFMUstate(bytes, &mut s).into())?;
        let set = self.check(&|| "fmi2SetFMUstate".into(), f.setFMUstate(s).into());
        let r = f.freeFMUstate(&mut s).into();
        set.and_then(|()| self.check(&|| "fmi2FreeFMUstate".into(), r))
    }

    fn save_state3(&mut self) -> Result<Vec<u8>> {
        let f = self.fmu3()?;
        let mut s: fmi_rs::fmi3::types::fmi3FMUState = std::ptr::null_mut();
        self.check(&|| "fmi3GetFMUState".into(), f.getFMUState(&mut s).into())?;
        let mut n = 0usize;
        let mut bytes = Vec::new();
        let saved = self
            .check(&|| "fmi3SerializedFMUStateSize".into(), f.serializedFMUStateSize(s, &mut n).into())
            .and_then(|()| {
                bytes = vec![0u8; n];
                self.check(&|| "fmi3SerializeFMUState".into(), f.serializeFMUState(s, &mut bytes).into())
            });
        let r = f.freeFMUState(&mut s).into();
        saved.and_then(|()| self.check(&|| "fmi3FreeFMUState".into(), r)).map(|()| bytes)
    }

    fn restore_state3(&mut self, bytes: &[u8]) -> Result<()> {
        let f = self.fmu3()?;
        let mut s: fmi_rs::fmi3::types::fmi3FMUState = std::ptr::null_mut();
        self.check(&|| "fmi3DeserializeFMUState".into(), f.deserializeFMUState(bytes, &mut s).into())?;
        let set = self.check(&|| "fmi3SetFMUState".into(), f.setFMUState(s).into());
        let r = f.freeFMUState(&mut s).into();
        set.and_then(|()| self.check(&|| "fmi3FreeFMUState".into(), r))
    }
}
