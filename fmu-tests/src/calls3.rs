//! The 75 FMI 3.0 functions behind one trait ([`Api3`]), implemented twice from one list: in
//! process through lv-fmi3's generic glue for a `Model` ([`Glue3`]) and through the exported
//! C symbols of a packaged FMI 3.0 binary opened with dlopen ([`Lib3`]). Each method has the
//! glue function's name and the C function's arguments, unchanged. Plus an instance wrapper
//! with the recording logger ([`Inst3`]) and the states a test can reach ([`Kind`],
//! [`enter_state3`]). Shared by `conformance3.rs`, `fuzz_calls3.rs`, `state_blob_fuzz3.rs`, the
//! threads test and the valgrind driver.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::calls::{reseal, state_byte_offset};
use crate::log::{environment3, logger3, Entry, Log};
use lv_fmi3::glue as g;
use lv_fmi3::types::*;
use lv_fmi3::State;
use lv_fmu_core::lv_model_description::{token, ModelInfo, VarType};
use lv_fmu_core::Model;
use std::ffi::{c_char, CString};
use std::marker::PhantomData;

pub type I = fmi3Instance;
pub type St3 = fmi3Status;
type Vr = *const fmi3ValueReference;

/// All 75 functions, in the header's order.
pub const FUNCS3: [&str; 75] = lv_fmi3::FMI3_FUNCTIONS;

macro_rules! api3 {
    ($($m:ident : $sym:literal ($($a:ident : $t:ty),*) -> $r:ty;)*) => {
        /// The raw FMI 3.0 C API of one FMU (fmi3GetVersion apart: [`Api3::version`]).
        pub trait Api3: Sync {
            fn label(&self) -> String;
            fn info(&self) -> &'static ModelInfo;
            /// fmi3GetVersion.
            fn version(&self) -> *const c_char;
            $(unsafe fn $m(&self, $($a: $t),*) -> $r;)*
        }
        impl<M: Model> Api3 for Glue3<M> {
            fn label(&self) -> String {
                format!("{} (lv-fmi3 glue)", M::info().model_identifier)
            }
            fn info(&self) -> &'static ModelInfo {
                M::info()
            }
            fn version(&self) -> *const c_char {
                g::get_version()
            }
            $(unsafe fn $m(&self, $($a: $t),*) -> $r { unsafe { g::$m::<M>($($a),*) } })*
        }
        struct Fns3 { version: unsafe extern "C" fn() -> *const c_char, $($m: unsafe extern "C" fn($($t),*) -> $r,)* }
        impl Fns3 {
            /// Every symbol of the list, or the first missing one.
            unsafe fn load(lib: &libloading::Library) -> Result<Fns3, String> {
                let sym = |s: &str| format!("{s}: not exported");
                Ok(Fns3 {
                    version: unsafe { *lib.get(b"fmi3GetVersion\0").map_err(|_| sym("fmi3GetVersion"))? },
                    $($m: unsafe { *lib.get(concat!($sym, "\0").as_bytes()).map_err(|_| sym($sym))? },)*
                })
            }
        }
        impl Api3 for Lib3 {
            fn label(&self) -> String {
                format!("{} (dlopen {})", self.info.model_identifier, self.path.display())
            }
            fn info(&self) -> &'static ModelInfo {
                self.info
            }
            fn version(&self) -> *const c_char {
                unsafe { (self.f.version)() }
            }
            $(unsafe fn $m(&self, $($a: $t),*) -> $r { unsafe { (self.f.$m)($($a),*) } })*
        }
    };
}

type Log3 = Option<fmi3LogMessageCallback>;
api3! {
    set_debug_logging: "fmi3SetDebugLogging" (c: I, on: bool, n: usize, cats: *const fmi3String) -> St3;
    instantiate_model_exchange: "fmi3InstantiateModelExchange" (name: fmi3String, tok: fmi3String, res: fmi3String,
        vis: bool, log_on: bool, env: *mut std::ffi::c_void, log: Log3) -> I;
    instantiate_co_simulation: "fmi3InstantiateCoSimulation" (name: fmi3String, tok: fmi3String, res: fmi3String,
        vis: bool, log_on: bool, event_mode_used: bool, early_return: bool, req: Vr, n_req: usize,
        env: *mut std::ffi::c_void, log: Log3, iu: Option<fmi3IntermediateUpdateCallback>) -> I;
    instantiate_scheduled_execution: "fmi3InstantiateScheduledExecution" (name: fmi3String, tok: fmi3String,
        res: fmi3String, vis: bool, log_on: bool, env: *mut std::ffi::c_void, log: Log3,
        cu: Option<fmi3ClockUpdateCallback>, lp: Option<fmi3LockPreemptionCallback>,
        up: Option<fmi3UnlockPreemptionCallback>) -> I;
    free_instance: "fmi3FreeInstance" (c: I) -> ();
    enter_initialization_mode: "fmi3EnterInitializationMode" (c: I, td: bool, tol: f64, start: f64, sd: bool,
        stop: f64) -> St3;
    exit_initialization_mode: "fmi3ExitInitializationMode" (c: I) -> St3;
    enter_event_mode: "fmi3EnterEventMode" (c: I) -> St3;
    terminate: "fmi3Terminate" (c: I) -> St3;
    reset: "fmi3Reset" (c: I) -> St3;
    get_float32: "fmi3GetFloat32" (c: I, vr: Vr, nvr: usize, v: *mut f32, n: usize) -> St3;
    get_float64: "fmi3GetFloat64" (c: I, vr: Vr, nvr: usize, v: *mut f64, n: usize) -> St3;
    get_int8: "fmi3GetInt8" (c: I, vr: Vr, nvr: usize, v: *mut i8, n: usize) -> St3;
    get_uint8: "fmi3GetUInt8" (c: I, vr: Vr, nvr: usize, v: *mut u8, n: usize) -> St3;
    get_int16: "fmi3GetInt16" (c: I, vr: Vr, nvr: usize, v: *mut i16, n: usize) -> St3;
    get_uint16: "fmi3GetUInt16" (c: I, vr: Vr, nvr: usize, v: *mut u16, n: usize) -> St3;
    get_int32: "fmi3GetInt32" (c: I, vr: Vr, nvr: usize, v: *mut i32, n: usize) -> St3;
    get_uint32: "fmi3GetUInt32" (c: I, vr: Vr, nvr: usize, v: *mut u32, n: usize) -> St3;
    get_int64: "fmi3GetInt64" (c: I, vr: Vr, nvr: usize, v: *mut i64, n: usize) -> St3;
    get_uint64: "fmi3GetUInt64" (c: I, vr: Vr, nvr: usize, v: *mut u64, n: usize) -> St3;
    get_boolean: "fmi3GetBoolean" (c: I, vr: Vr, nvr: usize, v: *mut bool, n: usize) -> St3;
    get_string: "fmi3GetString" (c: I, vr: Vr, nvr: usize, v: *mut fmi3String, n: usize) -> St3;
    get_binary: "fmi3GetBinary" (c: I, vr: Vr, nvr: usize, sizes: *mut usize, v: *mut fmi3Binary, n: usize) -> St3;
    get_clock: "fmi3GetClock" (c: I, vr: Vr, nvr: usize, v: *mut bool) -> St3;
    set_float32: "fmi3SetFloat32" (c: I, vr: Vr, nvr: usize, v: *const f32, n: usize) -> St3;
    set_float64: "fmi3SetFloat64" (c: I, vr: Vr, nvr: usize, v: *const f64, n: usize) -> St3;
    set_int8: "fmi3SetInt8" (c: I, vr: Vr, nvr: usize, v: *const i8, n: usize) -> St3;
    set_uint8: "fmi3SetUInt8" (c: I, vr: Vr, nvr: usize, v: *const u8, n: usize) -> St3;
    set_int16: "fmi3SetInt16" (c: I, vr: Vr, nvr: usize, v: *const i16, n: usize) -> St3;
    set_uint16: "fmi3SetUInt16" (c: I, vr: Vr, nvr: usize, v: *const u16, n: usize) -> St3;
    set_int32: "fmi3SetInt32" (c: I, vr: Vr, nvr: usize, v: *const i32, n: usize) -> St3;
    set_uint32: "fmi3SetUInt32" (c: I, vr: Vr, nvr: usize, v: *const u32, n: usize) -> St3;
    set_int64: "fmi3SetInt64" (c: I, vr: Vr, nvr: usize, v: *const i64, n: usize) -> St3;
    set_uint64: "fmi3SetUInt64" (c: I, vr: Vr, nvr: usize, v: *const u64, n: usize) -> St3;
    set_boolean: "fmi3SetBoolean" (c: I, vr: Vr, nvr: usize, v: *const bool, n: usize) -> St3;
    set_string: "fmi3SetString" (c: I, vr: Vr, nvr: usize, v: *const fmi3String, n: usize) -> St3;
    set_binary: "fmi3SetBinary" (c: I, vr: Vr, nvr: usize, sizes: *const usize, v: *const fmi3Binary, n: usize) -> St3;
    set_clock: "fmi3SetClock" (c: I, vr: Vr, nvr: usize, v: *const bool) -> St3;
    get_number_of_variable_dependencies: "fmi3GetNumberOfVariableDependencies" (c: I, vr: u32, n: *mut usize) -> St3;
    get_variable_dependencies: "fmi3GetVariableDependencies" (c: I, vr: u32, ei: *mut usize, ind: *mut u32,
        eii: *mut usize, kinds: *mut fmi3DependencyKind, n: usize) -> St3;
    get_fmu_state: "fmi3GetFMUState" (c: I, s: *mut fmi3FMUState) -> St3;
    set_fmu_state: "fmi3SetFMUState" (c: I, s: fmi3FMUState) -> St3;
    free_fmu_state: "fmi3FreeFMUState" (c: I, s: *mut fmi3FMUState) -> St3;
    serialized_fmu_state_size: "fmi3SerializedFMUStateSize" (c: I, s: fmi3FMUState, n: *mut usize) -> St3;
    serialize_fmu_state: "fmi3SerializeFMUState" (c: I, s: fmi3FMUState, b: *mut u8, n: usize) -> St3;
    deserialize_fmu_state: "fmi3DeserializeFMUState" (c: I, b: *const u8, n: usize, s: *mut fmi3FMUState) -> St3;
    get_directional_derivative: "fmi3GetDirectionalDerivative" (c: I, u: Vr, nu: usize, k: Vr, nk: usize,
        seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) -> St3;
    get_adjoint_derivative: "fmi3GetAdjointDerivative" (c: I, u: Vr, nu: usize, k: Vr, nk: usize,
        seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) -> St3;
    enter_configuration_mode: "fmi3EnterConfigurationMode" (c: I) -> St3;
    exit_configuration_mode: "fmi3ExitConfigurationMode" (c: I) -> St3;
    get_interval_decimal: "fmi3GetIntervalDecimal" (c: I, vr: Vr, nvr: usize, v: *mut f64,
        q: *mut fmi3IntervalQualifier) -> St3;
    get_interval_fraction: "fmi3GetIntervalFraction" (c: I, vr: Vr, nvr: usize, cnt: *mut u64, res: *mut u64,
        q: *mut fmi3IntervalQualifier) -> St3;
    get_shift_decimal: "fmi3GetShiftDecimal" (c: I, vr: Vr, nvr: usize, v: *mut f64) -> St3;
    get_shift_fraction: "fmi3GetShiftFraction" (c: I, vr: Vr, nvr: usize, cnt: *mut u64, res: *mut u64) -> St3;
    set_interval_decimal: "fmi3SetIntervalDecimal" (c: I, vr: Vr, nvr: usize, v: *const f64) -> St3;
    set_interval_fraction: "fmi3SetIntervalFraction" (c: I, vr: Vr, nvr: usize, cnt: *const u64,
        res: *const u64) -> St3;
    set_shift_decimal: "fmi3SetShiftDecimal" (c: I, vr: Vr, nvr: usize, v: *const f64) -> St3;
    set_shift_fraction: "fmi3SetShiftFraction" (c: I, vr: Vr, nvr: usize, cnt: *const u64, res: *const u64) -> St3;
    evaluate_discrete_states: "fmi3EvaluateDiscreteStates" (c: I) -> St3;
    update_discrete_states: "fmi3UpdateDiscreteStates" (c: I, a: *mut bool, b: *mut bool, d: *mut bool,
        e: *mut bool, f: *mut bool, t: *mut f64) -> St3;
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode" (c: I) -> St3;
    completed_integrator_step: "fmi3CompletedIntegratorStep" (c: I, nsp: bool, ev: *mut bool,
        term: *mut bool) -> St3;
    set_time: "fmi3SetTime" (c: I, t: f64) -> St3;
    set_continuous_states: "fmi3SetContinuousStates" (c: I, x: *const f64, n: usize) -> St3;
    get_continuous_state_derivatives: "fmi3GetContinuousStateDerivatives" (c: I, x: *mut f64, n: usize) -> St3;
    get_event_indicators: "fmi3GetEventIndicators" (c: I, x: *mut f64, n: usize) -> St3;
    get_continuous_states: "fmi3GetContinuousStates" (c: I, x: *mut f64, n: usize) -> St3;
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates" (c: I, x: *mut f64, n: usize) -> St3;
    get_number_of_event_indicators: "fmi3GetNumberOfEventIndicators" (c: I, n: *mut usize) -> St3;
    get_number_of_continuous_states: "fmi3GetNumberOfContinuousStates" (c: I, n: *mut usize) -> St3;
    enter_step_mode: "fmi3EnterStepMode" (c: I) -> St3;
    get_output_derivatives: "fmi3GetOutputDerivatives" (c: I, vr: Vr, nvr: usize, orders: *const i32,
        v: *mut f64, n: usize) -> St3;
    do_step: "fmi3DoStep" (c: I, t: f64, h: f64, nsp: bool, ev: *mut bool, term: *mut bool, early: *mut bool,
        last: *mut f64) -> St3;
    activate_model_partition: "fmi3ActivateModelPartition" (c: I, clock: u32, t: f64) -> St3;
}

/// In-process: lv-fmi3's generic glue for model `M`.
pub struct Glue3<M: Model>(PhantomData<fn() -> M>);

impl<M: Model> Default for Glue3<M> {
    fn default() -> Self {
        Glue3(PhantomData)
    }
}

/// A packaged FMI 3.0 binary, opened with dlopen; every call goes through its exported symbol.
pub struct Lib3 {
    path: std::path::PathBuf,
    info: &'static ModelInfo,
    f: Fns3,
    _lib: libloading::Library,
}

impl Lib3 {
    /// Opens `path` (an FMI 3.0 binary of the model whose table is `info`); all 75 symbols
    /// must resolve.
    pub fn open(path: &std::path::Path, info: &'static ModelInfo) -> Result<Lib3, String> {
        // SAFETY: the library is an lvfmu FMU binary; its initializers are Rust's (none here).
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| format!("{}: {e}", path.display()))?;
        // SAFETY: the symbol types are the FMI 3.0 prototypes of lv-fmi3's export_fmi3!.
        let f = unsafe { Fns3::load(&lib) }?;
        Ok(Lib3 { path: path.to_path_buf(), info, f, _lib: lib })
    }
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }
}

/// `<workspace>/target/fmu-build/fmi3`, where `lvfmu build` keeps the FMI 3.0 cdylibs;
/// `LV_FMU3_BINARY_DIR` overrides.
pub fn fmi3_dir() -> std::path::PathBuf {
    match std::env::var_os("LV_FMU3_BINARY_DIR") {
        Some(d) => d.into(),
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu-build/fmi3"),
    }
}

/// The packaged FMI 3.0 binary of `identifier` in [`fmi3_dir`], or None.
pub fn fmu3_binary(identifier: &str) -> Option<std::path::PathBuf> {
    Some(fmi3_dir().join(format!("lib{identifier}.so"))).filter(|p| p.exists())
}

/// The instance variants a test drives: Co-Simulation, Co-Simulation with eventModeUsed, Model
/// Exchange.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Cs,
    CsEvents,
    Me,
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Cs, Kind::CsEvents, Kind::Me];
    pub fn name(self) -> &'static str {
        match self {
            Kind::Cs => "CS",
            Kind::CsEvents => "CS+eventModeUsed",
            Kind::Me => "ME",
        }
    }
    /// The states an instance of this kind reaches with these FMUs (no configuration, clocks
    /// or intermediate updates; fatal needs a panic; FMI 3.0 has no error state: an fmi3Error
    /// enters terminated).
    pub fn states(self) -> &'static [State] {
        use State::*;
        match self {
            Kind::Cs => &[Instantiated, InitializationMode, StepMode, Terminated],
            Kind::CsEvents => &[Instantiated, InitializationMode, EventMode, StepMode, Terminated],
            Kind::Me => &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated],
        }
    }
}

/// One instance with its own recording logger; freed on drop (unless `c` was set to NULL).
pub struct Inst3<'a> {
    pub api: &'a dyn Api3,
    pub c: I,
    pub kind: Kind,
    pub log: Box<Log>,
}

// SAFETY: an instance is used by one thread at a time (FMI allows instances on different
// threads); the log is a Mutex.
unsafe impl Send for Inst3<'_> {}

impl<'a> Inst3<'a> {
    pub fn new(api: &'a dyn Api3, kind: Kind) -> Inst3<'a> {
        let log = Box::<Log>::default();
        let tok = CString::new(token(api.info())).unwrap();
        let (name, env, lg) = (c"conf".as_ptr(), environment3(&log), Some(logger3()));
        let n = std::ptr::null();
        let c = unsafe {
            match kind {
                Kind::Me => api.instantiate_model_exchange(name, tok.as_ptr(), n, false, false, env, lg),
                _ => api.instantiate_co_simulation(
                    name,
                    tok.as_ptr(),
                    n,
                    false,
                    false,
                    kind == Kind::CsEvents,
                    false,
                    std::ptr::null(),
                    0,
                    env,
                    lg,
                    None,
                ),
            }
        };
        assert!(!c.is_null(), "{}: instantiate failed: {:?}", api.label(), log.entries());
        Inst3 { api, c, kind, log }
    }
    pub fn n_log(&self) -> usize {
        self.log.0.lock().unwrap().len()
    }
    pub fn entries_since(&self, from: usize) -> Vec<Entry> {
        self.log.0.lock().unwrap().get(from..).map(<[Entry]>::to_vec).unwrap_or_default()
    }
    pub fn last_error(&self) -> String {
        self.log.0.lock().unwrap().iter().rev().find(|e| e.status >= 3).map(|e| e.message.clone()).unwrap_or_default()
    }
    pub fn vr(&self, name: &str) -> u32 {
        self.api.info().var_by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
    }
    /// The value references of type `ty` that FMI 3.0 has: an array (κ1..κ10) is the value
    /// reference of its first element, the others are not FMI 3.0 variables.
    pub fn vrs_of(&self, ty: VarType) -> Vec<u32> {
        fmi3_variables(self.api.info()).filter(|v| v.ty == ty).map(|v| v.vr).collect()
    }
    pub fn enter(&self, stop: Option<f64>) -> St3 {
        unsafe { self.api.enter_initialization_mode(self.c, false, 0.0, 0.0, stop.is_some(), stop.unwrap_or(0.0)) }
    }
    pub fn exit(&self) -> St3 {
        unsafe { self.api.exit_initialization_mode(self.c) }
    }
    /// Initialization (no stop time), then for CS with eventModeUsed stepMode.
    pub fn init(&self) {
        self.init_stop(None);
    }
    pub fn init_stop(&self, stop: Option<f64>) {
        assert_eq!(self.enter(stop), St3::fmi3OK, "{}: {}", self.api.label(), self.last_error());
        assert_eq!(self.exit(), St3::fmi3OK, "{}: {}", self.api.label(), self.last_error());
        if self.kind == Kind::CsEvents {
            assert_eq!(unsafe { self.api.enter_step_mode(self.c) }, St3::fmi3OK);
        }
    }
    /// fmi3DoStep; returns the status and lastSuccessfulTime.
    pub fn step(&self, t: f64, h: f64) -> (St3, f64) {
        let (mut a, mut b, mut e, mut last) = (true, true, true, f64::NAN);
        let r = unsafe { self.api.do_step(self.c, t, h, false, &mut a, &mut b, &mut e, &mut last) };
        if r == St3::fmi3OK {
            assert!(!a && !b && !e, "{}: DoStep out-flags {a} {b} {e}", self.api.label());
        }
        (r, last)
    }
    pub fn set(&self, name: &str, x: f64) -> St3 {
        let vr = self.vr(name);
        unsafe { self.api.set_float64(self.c, &vr, 1, &x, 1) }
    }
    pub fn get(&self, name: &str) -> (St3, f64) {
        let vr = self.vr(name);
        let mut x = f64::NAN;
        let r = unsafe { self.api.get_float64(self.c, &vr, 1, &mut x, 1) };
        (r, x)
    }
    /// All Float64 values (table order) as bits, or the status of a refused get.
    pub fn all_reals(&self) -> Result<Vec<u64>, St3> {
        let vrs = self.vrs_of(VarType::Real);
        // An array's value reference stands for all its elements (FMI 3.0: nValues is the sum).
        let n: usize = fmi3_variables(self.api.info()).filter(|v| v.ty == VarType::Real).map(fmi3_len).sum();
        let mut out = vec![0.0; n];
        match unsafe { self.api.get_float64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) } {
            St3::fmi3OK => Ok(out.iter().map(|x| x.to_bits()).collect()),
            s => Err(s),
        }
    }
    pub fn get_state(&self) -> fmi3FMUState {
        let mut st: fmi3FMUState = std::ptr::null_mut();
        assert_eq!(unsafe { self.api.get_fmu_state(self.c, &mut st) }, St3::fmi3OK, "{}", self.last_error());
        st
    }
    pub fn free_state(&self, mut st: fmi3FMUState) {
        assert_eq!(unsafe { self.api.free_fmu_state(self.c, &mut st) }, St3::fmi3OK, "{}", self.last_error());
        assert!(st.is_null());
    }
    pub fn serialize(&self, st: fmi3FMUState) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { self.api.serialized_fmu_state_size(self.c, st, &mut n) }, St3::fmi3OK);
        let mut buf = vec![0u8; n];
        assert_eq!(unsafe { self.api.serialize_fmu_state(self.c, st, buf.as_mut_ptr(), n) }, St3::fmi3OK);
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (St3, fmi3FMUState) {
        let mut st: fmi3FMUState = std::ptr::null_mut();
        let r = unsafe { self.api.deserialize_fmu_state(self.c, bytes.as_ptr(), bytes.len(), &mut st) };
        (r, st)
    }
    /// fmi3SetFMUState(`st`), asserted fmi3OK.
    pub fn restore(&self, st: fmi3FMUState) {
        assert_eq!(unsafe { self.api.set_fmu_state(self.c, st) }, St3::fmi3OK, "{}", self.last_error());
    }
    /// Whether the instance is in state terminated, told from outside: fmi3Terminate, allowed
    /// only in the states of the super state Initialized, is refused naming terminated (a
    /// refusal in terminated leaves it there). `Err` describes what happened instead.
    pub fn probe_terminated(&self) -> Result<(), String> {
        let n = self.n_log();
        let r = unsafe { self.api.terminate(self.c) };
        let m = self.entries_since(n).last().map(|e| e.message.clone()).unwrap_or_default();
        if r == St3::fmi3Error && m.contains("fmi3Terminate: not allowed in state terminated") {
            Ok(())
        } else {
            Err(format!("not terminated: fmi3Terminate returned {r:?}, logged {m:?}"))
        }
    }
    /// The current state serialized, relabelled `s` (resealed), restored: how the tests reach
    /// a state through a blob (e.g. one labelled with a state lv-fmi3 no longer enters).
    pub fn relabel(&self, s: State) {
        let st = self.get_state();
        let mut b = self.serialize(st);
        self.free_state(st);
        let k = state_byte_offset(&b);
        b[k] = s as u8;
        reseal(&mut b);
        let (r, st) = self.deserialize(&b);
        assert_eq!(r, St3::fmi3OK, "{}", self.last_error());
        assert_eq!(unsafe { self.api.set_fmu_state(self.c, st) }, St3::fmi3OK, "{}", self.last_error());
        self.free_state(st);
    }
    /// Explicit Euler in continuous-time mode (ME, from eventMode): `steps` steps of `h` from
    /// the FMU's time `t0` through SetTime, GetContinuousStateDerivatives, SetContinuousStates
    /// and CompletedIntegratorStep (plus the nominals, and a directional derivative per step
    /// when the FMU provides them); back to eventMode. Returns the states' bits.
    pub fn me_euler(&self, t0: f64, steps: usize, h: f64) -> Vec<u64> {
        let (api, c, ok) = (self.api, self.c, St3::fmi3OK);
        let info = api.info();
        let n = info.n_states();
        let (mut x, mut dx, mut nom) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let first = info.states().next().map(|(s, d)| (s.vr, d.vr));
        unsafe {
            let (mut a, mut b, mut d, mut e, mut f, mut t) = (true, true, true, true, true, 0.0);
            assert_eq!(api.update_discrete_states(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut t), ok);
            assert!(!a && !b && !f, "{}: no discrete-state update expected", api.label());
            assert_eq!(api.enter_continuous_time_mode(c), ok);
            assert_eq!(api.get_nominals_of_continuous_states(c, nom.as_mut_ptr(), n), ok);
            assert_eq!(api.get_continuous_states(c, x.as_mut_ptr(), n), ok);
            for j in 0..steps {
                assert_eq!(api.get_continuous_state_derivatives(c, dx.as_mut_ptr(), n), ok, "{}", self.last_error());
                for (xi, di) in x.iter_mut().zip(&dx) {
                    *xi += h * di;
                }
                assert_eq!(api.set_time(c, t0 + (j + 1) as f64 * h), ok);
                assert_eq!(api.set_continuous_states(c, x.as_ptr(), n), ok, "{}", self.last_error());
                if let (true, Some((xs, der))) = (info.provides_directional_derivative, first) {
                    let (seed, mut out) = ([1.0], [0.0]);
                    assert_eq!(
                        api.get_directional_derivative(c, &der, 1, &xs, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1),
                        ok
                    );
                    assert!(out[0].is_finite());
                }
                let (mut ev, mut term) = (true, true);
                assert_eq!(api.completed_integrator_step(c, true, &mut ev, &mut term), ok);
                assert!(!ev && !term);
            }
            assert_eq!(api.enter_event_mode(c), ok);
        }
        x.iter().map(|v| v.to_bits()).collect()
    }
}

impl Drop for Inst3<'_> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { self.api.free_instance(self.c) };
        }
    }
}

/// Puts `inst` into state `s` (one of `inst.kind.states()`); returns the FMU's time then.
/// stepMode: one step of 10 ms; eventMode (ME, CS with eventModeUsed): after initialization;
/// continuousTimeMode: entered from there; terminated: fmi3Terminate from stepMode (CS) or
/// eventMode (ME) ([`terminate_by_error`] reaches it by an fmi3Error).
pub fn enter_state3(inst: &Inst3, s: State) -> f64 {
    let ok = St3::fmi3OK;
    let running = |inst: &Inst3| -> f64 {
        inst.init();
        if inst.kind == Kind::Me {
            0.0
        } else {
            let (r, last) = inst.step(0.0, 0.01);
            assert_eq!(r, ok, "{}", inst.last_error());
            assert_eq!(last, 0.01);
            0.01
        }
    };
    match s {
        State::Instantiated => 0.0,
        State::InitializationMode => {
            assert_eq!(inst.enter(None), ok);
            0.0
        }
        State::StepMode | State::Terminated => {
            let t = running(inst);
            if s == State::Terminated {
                assert_eq!(unsafe { inst.api.terminate(inst.c) }, ok);
            }
            t
        }
        State::EventMode => {
            assert_eq!(inst.enter(None), ok);
            assert_eq!(inst.exit(), ok);
            0.0
        }
        State::ContinuousTimeMode => {
            inst.init();
            assert_eq!(unsafe { inst.api.enter_continuous_time_mode(inst.c) }, ok);
            0.0
        }
        _ => panic!("state {s:?} is not reachable"),
    }
}

/// The variables of the table that are FMI 3.0 variables: all but the elements of an array after
/// its first (whose value reference is the array's).
pub fn fmi3_variables(
    info: &lv_fmu_core::ModelInfo,
) -> impl Iterator<Item = &'static lv_fmu_core::lv_model_description::VarDef> + '_ {
    info.variables.iter().filter(|v| v.array.is_none_or(|a| a.index == 0))
}

/// How many values an FMI 3.0 variable of [`fmi3_variables`] has (an array: its length).
pub fn fmi3_len(v: &lv_fmu_core::lv_model_description::VarDef) -> usize {
    v.array.map_or(1, |a| a.array.len as usize)
}
