//! The packaged FMU binaries (`target/fmu-build/release/lib<id>.so`, as `lvfmu build` makes
//! them) loaded with libloading and driven through their exported `fmi2*` C symbols, as a host
//! does. Shared by `tests/fmu_suites/threads_so.rs` and `examples/lifecycle_so.rs` (the valgrind driver).

use lv_fmi2::types::*;
use lv_fmu_core::lv_model_description::{token, ModelInfo};
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::{Path, PathBuf};

pub const OK: fmi2Status = fmi2Status::fmi2OK;

/// `<workspace>/target/fmu-build/release`, after `cargo build --release --features <pkg>/export
/// -p <pkg>… --target-dir target/fmu-build` for the given packages (what `lvfmu build` runs; a
/// no-op when up to date). `LVFMU_SO_DIR` overrides (then nothing is built).
pub fn so_dir(packages: &[&str]) -> PathBuf {
    if let Some(d) = std::env::var_os("LVFMU_SO_DIR") {
        return PathBuf::from(d);
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf();
    let target = root.join("target").join("fmu-build");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = std::process::Command::new(cargo);
    cmd.current_dir(&root).args(["build", "--release", "--quiet", "--target-dir"]).arg(&target);
    for p in packages {
        cmd.arg("-p").arg(p);
    }
    cmd.arg("--features").arg(packages.iter().map(|p| format!("{p}/export")).collect::<Vec<_>>().join(","));
    let st = cmd.status().expect("cannot run cargo");
    assert!(st.success(), "{cmd:?} failed");
    target.join("release")
}

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type C0 = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Vr = *const fmi2ValueReference;

/// The exported functions of one loaded FMU binary.
pub struct Lib {
    _lib: libloading::Library,
    pub info: &'static ModelInfo,
    guid: CString,
    instantiate: Instantiate,
    free_instance: unsafe extern "C" fn(fmi2Component),
    setup: unsafe extern "C" fn(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> fmi2Status,
    enter_init: C0,
    exit_init: C0,
    terminate: C0,
    do_step: unsafe extern "C" fn(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean) -> fmi2Status,
    get_real: unsafe extern "C" fn(fmi2Component, Vr, usize, *mut fmi2Real) -> fmi2Status,
    set_real: unsafe extern "C" fn(fmi2Component, Vr, usize, *const fmi2Real) -> fmi2Status,
    get_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    set_state: unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status,
    free_state: unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status,
    state_size: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status,
    serialize: unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status,
    deserialize: unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status,
    // Model Exchange.
    enter_event_mode: C0,
    new_discrete_states: unsafe extern "C" fn(fmi2Component, *mut fmi2EventInfo) -> fmi2Status,
    enter_ct_mode: C0,
    completed_integrator_step:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> fmi2Status,
    set_time: unsafe extern "C" fn(fmi2Component, fmi2Real) -> fmi2Status,
    set_states: unsafe extern "C" fn(fmi2Component, *const fmi2Real, usize) -> fmi2Status,
    get_states: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    get_derivatives: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    get_nominals: unsafe extern "C" fn(fmi2Component, *mut fmi2Real, usize) -> fmi2Status,
    get_directional_derivative:
        unsafe extern "C" fn(fmi2Component, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> fmi2Status,
}

unsafe extern "C" fn quiet_logger(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    _format: *const c_char,
) {
}

fn logger() -> fmi2CallbackLogger {
    type Fixed = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);
    // SAFETY: a fixed-arity function used through the variadic type; it reads no variadic
    // argument (x86-64 System V / AAPCS64 pass the fixed ones alike).
    unsafe { std::mem::transmute::<Fixed, fmi2CallbackLogger>(quiet_logger as Fixed) }
}

impl Lib {
    pub fn load(dir: &Path, id: &str, info: &'static ModelInfo) -> Lib {
        let path = dir.join(format!("lib{id}.so"));
        // SAFETY: our own FMU binary; its initializers are Rust statics.
        unsafe {
            let lib = libloading::Library::new(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            macro_rules! sym {
                ($n:literal) => {
                    *lib.get(concat!($n, "\0").as_bytes()).unwrap_or_else(|e| panic!("{id}: {}: {e}", $n))
                };
            }
            Lib {
                info,
                guid: CString::new(token(info)).unwrap(),
                instantiate: sym!("fmi2Instantiate"),
                free_instance: sym!("fmi2FreeInstance"),
                setup: sym!("fmi2SetupExperiment"),
                enter_init: sym!("fmi2EnterInitializationMode"),
                exit_init: sym!("fmi2ExitInitializationMode"),
                terminate: sym!("fmi2Terminate"),
                do_step: sym!("fmi2DoStep"),
                get_real: sym!("fmi2GetReal"),
                set_real: sym!("fmi2SetReal"),
                get_state: sym!("fmi2GetFMUstate"),
                set_state: sym!("fmi2SetFMUstate"),
                free_state: sym!("fmi2FreeFMUstate"),
                state_size: sym!("fmi2SerializedFMUstateSize"),
                serialize: sym!("fmi2SerializeFMUstate"),
                deserialize: sym!("fmi2DeSerializeFMUstate"),
                enter_event_mode: sym!("fmi2EnterEventMode"),
                new_discrete_states: sym!("fmi2NewDiscreteStates"),
                enter_ct_mode: sym!("fmi2EnterContinuousTimeMode"),
                completed_integrator_step: sym!("fmi2CompletedIntegratorStep"),
                set_time: sym!("fmi2SetTime"),
                set_states: sym!("fmi2SetContinuousStates"),
                get_states: sym!("fmi2GetContinuousStates"),
                get_derivatives: sym!("fmi2GetDerivatives"),
                get_nominals: sym!("fmi2GetNominalsOfContinuousStates"),
                get_directional_derivative: sym!("fmi2GetDirectionalDerivative"),
                _lib: lib,
            }
        }
    }

    pub fn get_state_fn(&self) -> unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status {
        self.get_state
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.info.var_by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
    }

    pub fn instantiate(&self, name: &str) -> Inst<'_> {
        self.instantiate_as(name, fmi2Type::fmi2CoSimulation)
    }

    /// An instance of `ty` (fmi2CoSimulation or fmi2ModelExchange).
    pub fn instantiate_as(&self, name: &str, ty: fmi2Type) -> Inst<'_> {
        let cb = fmi2CallbackFunctions {
            logger: Some(logger()),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        };
        let name = CString::new(name).unwrap();
        // SAFETY: valid strings and callbacks (copied by the FMU).
        let c = unsafe {
            (self.instantiate)(name.as_ptr(), ty, self.guid.as_ptr(), std::ptr::null(), &cb, fmi2False, fmi2False)
        };
        assert!(!c.is_null(), "{}: fmi2Instantiate returned NULL", self.info.model_identifier);
        Inst { lib: self, c }
    }
}

/// One instance; freed on drop.
pub struct Inst<'a> {
    pub lib: &'a Lib,
    pub c: fmi2Component,
}

// SAFETY: an instance is used by one thread at a time (FMI allows instances on different
// threads; the glue keeps no shared mutable state).
unsafe impl Send for Inst<'_> {}

impl Inst<'_> {
    pub fn init(&self, start: f64, stop: Option<f64>) {
        unsafe {
            assert_eq!((self.lib.setup)(self.c, fmi2False, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0)), OK);
            assert_eq!((self.lib.enter_init)(self.c), OK);
            assert_eq!((self.lib.exit_init)(self.c), OK);
        }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { (self.lib.do_step)(self.c, t, h, fmi2True) }
    }
    pub fn set(&self, name: &str, x: f64) {
        let vr = self.lib.vr(name);
        assert_eq!(unsafe { (self.lib.set_real)(self.c, &vr, 1, &x) }, OK, "set {name} = {x}");
    }
    pub fn get(&self, name: &str) -> f64 {
        let vr = self.lib.vr(name);
        let mut x = f64::NAN;
        assert_eq!(unsafe { (self.lib.get_real)(self.c, &vr, 1, &mut x) }, OK, "get {name}");
        x
    }
    /// Model Exchange: event iteration, continuous-time mode, then `steps` explicit Euler steps
    /// of size `h` through the exported symbols (SetTime, GetDerivatives, SetContinuousStates,
    /// CompletedIntegratorStep, plus nominals and one directional derivative per step when the
    /// FMU provides them). Returns the final states.
    pub fn me_euler(&self, steps: usize, h: f64) -> Vec<f64> {
        let n = self.lib.info.n_states();
        let (mut x, mut dx, mut nom) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut ev = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        let l = self.lib;
        let dd = l.info.provides_directional_derivative;
        let (u, k) = (
            l.info.states().next().map(|(_, d)| d.vr).unwrap_or(0),
            l.info.states().next().map(|(s, _)| s.vr).unwrap_or(0),
        );
        // SAFETY: a live ME instance; every array has the length passed with it.
        unsafe {
            assert_eq!((l.new_discrete_states)(self.c, &mut ev), OK);
            assert_eq!((l.enter_ct_mode)(self.c), OK);
            assert_eq!((l.get_nominals)(self.c, nom.as_mut_ptr(), n), OK);
            assert_eq!((l.get_states)(self.c, x.as_mut_ptr(), n), OK);
            for j in 0..steps {
                assert_eq!((l.get_derivatives)(self.c, dx.as_mut_ptr(), n), OK);
                for (xi, di) in x.iter_mut().zip(&dx) {
                    *xi += h * di;
                }
                assert_eq!((l.set_time)(self.c, (j + 1) as f64 * h), OK);
                assert_eq!((l.set_states)(self.c, x.as_ptr(), n), OK);
                if dd && n > 0 {
                    let (seed, mut out) = ([1.0], [0.0]);
                    assert_eq!(
                        (l.get_directional_derivative)(self.c, &u, 1, &k, 1, seed.as_ptr(), out.as_mut_ptr()),
                        OK
                    );
                }
                let (mut a, mut b) = (0, 0);
                assert_eq!((l.completed_integrator_step)(self.c, fmi2True, &mut a, &mut b), OK);
            }
            assert_eq!((l.enter_event_mode)(self.c), OK);
        }
        x
    }

    pub fn terminate(&self) -> fmi2Status {
        unsafe { (self.lib.terminate)(self.c) }
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { (self.lib.get_state)(self.c, &mut s) }, OK);
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { (self.lib.set_state)(self.c, s) }
    }
    pub fn free_state(&self, mut s: fmi2FMUstate) {
        assert_eq!(unsafe { (self.lib.free_state)(self.c, &mut s) }, OK);
        assert!(s.is_null());
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { (self.lib.state_size)(self.c, s, &mut n) }, OK);
        let mut b = vec![0u8; n];
        assert_eq!(unsafe { (self.lib.serialize)(self.c, s, b.as_mut_ptr() as *mut fmi2Byte, n) }, OK);
        b
    }
    pub fn deserialize(&self, b: &[u8]) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { (self.lib.deserialize)(self.c, b.as_ptr() as *const fmi2Byte, b.len(), &mut s) }, OK);
        s
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        unsafe { (self.lib.free_instance)(self.c) }
    }
}

/// A closed loop of one plant and one autopilot instance (Gauss-Seidel: autopilot reads the
/// plant outputs at t, the plant steps with the new delta_c), `steps` steps of `h` from 0 with
/// a constant command; returns the bits of (theta, q, delta, delta_c) after every step.
pub fn closed_loop(plant: &Lib, ap: &Lib, theta_c: f64, steps: usize, h: f64) -> Vec<[u64; 4]> {
    let p = plant.instantiate("plant");
    let a = ap.instantiate("autopilot");
    let stop = steps as f64 * h;
    p.init(0.0, Some(stop + 1.0));
    a.init(0.0, Some(stop + 1.0));
    let mut out = Vec::with_capacity(steps);
    for k in 0..steps {
        let t = k as f64 * h;
        a.set("theta", p.get("theta"));
        a.set("q", p.get("q"));
        a.set("theta_c", theta_c);
        let dc = a.get("delta_c");
        p.set("delta_c", dc);
        assert_eq!(p.step(t, h), OK, "plant step at t = {t}");
        assert_eq!(a.step(t, h), OK, "{} step at t = {t}", ap.info.model_identifier);
        out.push([p.get("theta"), p.get("q"), p.get("delta"), dc].map(f64::to_bits));
    }
    out
}
