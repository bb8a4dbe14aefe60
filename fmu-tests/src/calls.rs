//! The 44 FMI 2.0 functions behind one trait ([`Api`]), implemented twice: in-process through
//! lv-fmi2's generic glue for a `Model` ([`Glue`]) and through the exported C symbols of a
//! packaged FMU binary opened with dlopen ([`Lib`]). Shared by `conformance.rs` and
//! `fuzz_calls.rs`, together with the FMI 2.0 Co-Simulation state table written from the
//! standard (section 4.2.4) and an instance wrapper with a recording logger.
#![allow(clippy::missing_safety_doc, clippy::too_many_arguments)]

use crate::log::{Entry, Log};
use lv_fmi2::glue as g;
use lv_fmi2::types::*;
use lv_fmi2::MachineState as S;
use lv_fmu_core::lv_model_description::{token, ModelInfo, VarType};
use lv_fmu_core::{Interface, Model};
use std::ffi::{c_char, CString};
use std::marker::PhantomData;

pub type C = fmi2Component;
pub type St = fmi2Status;

/// The 44 functions of FMI 2.0 (common, Model Exchange, Co-Simulation), in the header's order.
pub const FUNCS: [&str; 44] = lv_fmi2::FMI2_FUNCTIONS;

pub const ME_FUNCS: std::ops::Range<usize> = 25..35;

/// The states a test can reach through the API (stepInProgress needs an asynchronous step and
/// fatal a caught panic; neither is reachable with these FMUs).
pub const REACHABLE: [S; 7] =
    [S::Instantiated, S::InitializationMode, S::StepComplete, S::StepFailed, S::StepCanceled, S::Terminated, S::Error];

/// The Model Exchange states a test can reach (all but fatal).
pub const REACHABLE_ME: [S; 6] =
    [S::Instantiated, S::InitializationMode, S::EventMode, S::ContinuousTimeMode, S::Terminated, S::Error];

/// FMI 2.0 standard, section 4.2.4, table "Calling sequence of Co-Simulation C functions":
/// the states in which each function may be called (written from the standard's table, not
/// from lv-fmi2's masks). `None` for the functions outside the table (GetTypesPlatform,
/// GetVersion and Instantiate have no instance); Model Exchange functions are in no CS state.
pub fn standard_states(f: &str) -> Option<&'static [S]> {
    standard_states_of(f, Interface::CoSimulation)
}

/// The standard's table of `interface`: section 4.2.4 (Co-Simulation) or section 3.2.3,
/// "Calling sequence of Model Exchange C functions" (written from the standard's tables, not
/// from lv-fmi2's masks). Functions of the other interface are allowed in no state.
pub fn standard_states_of(f: &str, interface: Interface) -> Option<&'static [S]> {
    use S::*;
    if interface == Interface::ModelExchange {
        const ALL: &[S] = &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error];
        const GETTERS: &[S] = &[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error];
        return Some(match f {
            "fmi2GetTypesPlatform" | "fmi2GetVersion" | "fmi2Instantiate" => return None,
            "fmi2SetDebugLogging" | "fmi2FreeInstance" | "fmi2Reset" => ALL,
            "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
            "fmi2ExitInitializationMode" => &[InitializationMode],
            "fmi2Terminate" => &[EventMode, ContinuousTimeMode],
            "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => GETTERS,
            "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => {
                &[Instantiated, InitializationMode, EventMode, ContinuousTimeMode]
            }
            "fmi2GetFMUstate"
            | "fmi2SetFMUstate"
            | "fmi2FreeFMUstate"
            | "fmi2SerializedFMUstateSize"
            | "fmi2SerializeFMUstate"
            | "fmi2DeSerializeFMUstate" => ALL,
            "fmi2GetDirectionalDerivative" => GETTERS,
            "fmi2EnterEventMode" => &[EventMode, ContinuousTimeMode],
            "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => &[EventMode],
            "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => &[ContinuousTimeMode],
            "fmi2SetTime" => &[EventMode, ContinuousTimeMode],
            "fmi2GetEventIndicators" | "fmi2GetContinuousStates" => GETTERS,
            "fmi2GetDerivatives" => &[EventMode, ContinuousTimeMode, Terminated, Error],
            "fmi2GetNominalsOfContinuousStates" => &[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error],
            _ if FUNCS.contains(&f) => &[],
            _ => panic!("unknown function {f}"),
        });
    }
    const FMU_STATE: &[S] =
        &[Instantiated, InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error];
    const GETTERS: &[S] = &[InitializationMode, StepComplete, StepFailed, StepCanceled, Terminated, Error];
    const SETTERS: &[S] = &[Instantiated, InitializationMode, StepComplete];
    Some(match f {
        "fmi2GetTypesPlatform" | "fmi2GetVersion" | "fmi2Instantiate" => return None,
        "fmi2SetDebugLogging" => &[
            Instantiated,
            InitializationMode,
            StepComplete,
            StepInProgress,
            StepFailed,
            StepCanceled,
            Terminated,
            Error,
        ],
        "fmi2FreeInstance" | "fmi2Reset" => FMU_STATE,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[InitializationMode],
        "fmi2Terminate" => &[StepComplete, StepFailed],
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => GETTERS,
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => SETTERS,
        "fmi2GetFMUstate"
        | "fmi2SetFMUstate"
        | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize"
        | "fmi2SerializeFMUstate"
        | "fmi2DeSerializeFMUstate" => FMU_STATE,
        "fmi2GetDirectionalDerivative" => GETTERS,
        "fmi2SetRealInputDerivatives" => SETTERS,
        "fmi2GetRealOutputDerivatives" => &[StepComplete, StepFailed, StepCanceled, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        "fmi2CancelStep" => &[StepInProgress],
        "fmi2GetStatus"
        | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus"
        | "fmi2GetBooleanStatus"
        | "fmi2GetStringStatus" => &[StepComplete, StepInProgress, StepFailed, Terminated],
        _ if FUNCS[ME_FUNCS].contains(&f) => &[],
        _ => panic!("unknown function {f}"),
    })
}

/// Functions these FMUs do not support (documented in lv-fmi2 and the modelDescription): they
/// return fmi2Error with a log line in every state. fmi2GetDirectionalDerivative is supported
/// by the FMUs whose table says so, outside initializationMode.
pub fn unsupported(f: &str) -> bool {
    matches!(f, "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" | "fmi2CancelStep")
}

/// The raw FMI 2.0 C API of one FMU.
pub trait Api {
    fn label(&self) -> String;
    fn info(&self) -> &'static ModelInfo;
    unsafe fn get_types_platform(&self) -> *const c_char;
    unsafe fn get_version(&self) -> *const c_char;
    unsafe fn set_debug_logging(&self, c: C, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> St;
    unsafe fn instantiate(
        &self,
        name: fmi2String,
        ty: fmi2Type,
        guid: fmi2String,
        res: fmi2String,
        cb: *const fmi2CallbackFunctions,
        vis: fmi2Boolean,
        log: fmi2Boolean,
    ) -> C;
    unsafe fn free_instance(&self, c: C);
    unsafe fn setup_experiment(&self, c: C, td: fmi2Boolean, tol: f64, start: f64, sd: fmi2Boolean, stop: f64) -> St;
    unsafe fn enter_initialization_mode(&self, c: C) -> St;
    unsafe fn exit_initialization_mode(&self, c: C) -> St;
    unsafe fn terminate(&self, c: C) -> St;
    unsafe fn reset(&self, c: C) -> St;
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> St;
    unsafe fn get_integer(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St;
    unsafe fn get_boolean(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St;
    unsafe fn get_string(&self, c: C, vr: *const u32, n: usize, v: *mut fmi2String) -> St;
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> St;
    unsafe fn set_integer(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St;
    unsafe fn set_boolean(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St;
    unsafe fn set_string(&self, c: C, vr: *const u32, n: usize, v: *const fmi2String) -> St;
    unsafe fn get_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St;
    unsafe fn set_fmu_state(&self, c: C, s: fmi2FMUstate) -> St;
    unsafe fn free_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St;
    unsafe fn serialized_fmu_state_size(&self, c: C, s: fmi2FMUstate, n: *mut usize) -> St;
    unsafe fn serialize_fmu_state(&self, c: C, s: fmi2FMUstate, b: *mut fmi2Byte, n: usize) -> St;
    unsafe fn de_serialize_fmu_state(&self, c: C, b: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> St;
    unsafe fn get_directional_derivative(
        &self,
        c: C,
        u: *const u32,
        nu: usize,
        k: *const u32,
        nk: usize,
        dk: *const f64,
        du: *mut f64,
    ) -> St;
    /// Model Exchange function `FUNCS[ME_FUNCS.start + k]`, with `buf`/`n` as its array argument
    /// (and `x` as its real or boolean scalar).
    unsafe fn model_exchange(&self, c: C, k: usize, buf: *mut f64, n: usize, x: f64) -> St;
    unsafe fn set_real_input_derivatives(&self, c: C, vr: *const u32, n: usize, order: *const i32, v: *const f64)
        -> St;
    unsafe fn get_real_output_derivatives(&self, c: C, vr: *const u32, n: usize, order: *const i32, v: *mut f64) -> St;
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_prior: fmi2Boolean) -> St;
    unsafe fn cancel_step(&self, c: C) -> St;
    unsafe fn get_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2Status) -> St;
    unsafe fn get_real_status(&self, c: C, k: fmi2StatusKind, v: *mut f64) -> St;
    unsafe fn get_integer_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St;
    unsafe fn get_boolean_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St;
    unsafe fn get_string_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2String) -> St;
}

/// In-process: lv-fmi2's generic glue for model `M`.
pub struct Glue<M: Model>(PhantomData<M>);

impl<M: Model> Default for Glue<M> {
    fn default() -> Self {
        Glue(PhantomData)
    }
}

impl<M: Model> Api for Glue<M> {
    fn label(&self) -> String {
        format!("{} (glue)", M::info().model_identifier)
    }
    fn info(&self) -> &'static ModelInfo {
        M::info()
    }
    unsafe fn get_types_platform(&self) -> *const c_char {
        g::get_types_platform()
    }
    unsafe fn get_version(&self) -> *const c_char {
        g::get_version()
    }
    unsafe fn set_debug_logging(&self, c: C, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> St {
        unsafe { g::set_debug_logging::<M>(c, on, n, cats) }
    }
    unsafe fn instantiate(
        &self,
        name: fmi2String,
        ty: fmi2Type,
        guid: fmi2String,
        res: fmi2String,
        cb: *const fmi2CallbackFunctions,
        vis: fmi2Boolean,
        log: fmi2Boolean,
    ) -> C {
        unsafe { g::instantiate::<M>(name, ty, guid, res, cb, vis, log) }
    }
    unsafe fn free_instance(&self, c: C) {
        unsafe { g::free_instance::<M>(c) }
    }
    unsafe fn setup_experiment(&self, c: C, td: fmi2Boolean, tol: f64, start: f64, sd: fmi2Boolean, stop: f64) -> St {
        unsafe { g::setup_experiment::<M>(c, td, tol, start, sd, stop) }
    }
    unsafe fn enter_initialization_mode(&self, c: C) -> St {
        unsafe { g::enter_initialization_mode::<M>(c) }
    }
    unsafe fn exit_initialization_mode(&self, c: C) -> St {
        unsafe { g::exit_initialization_mode::<M>(c) }
    }
    unsafe fn terminate(&self, c: C) -> St {
        unsafe { g::terminate::<M>(c) }
    }
    unsafe fn reset(&self, c: C) -> St {
        unsafe { g::reset::<M>(c) }
    }
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> St {
        unsafe { g::get_real::<M>(c, vr, n, v) }
    }
    unsafe fn get_integer(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St {
        unsafe { g::get_integer::<M>(c, vr, n, v) }
    }
    unsafe fn get_boolean(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St {
        unsafe { g::get_boolean::<M>(c, vr, n, v) }
    }
    unsafe fn get_string(&self, c: C, vr: *const u32, n: usize, v: *mut fmi2String) -> St {
        unsafe { g::get_string::<M>(c, vr, n, v) }
    }
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> St {
        unsafe { g::set_real::<M>(c, vr, n, v) }
    }
    unsafe fn set_integer(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St {
        unsafe { g::set_integer::<M>(c, vr, n, v) }
    }
    unsafe fn set_boolean(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St {
        unsafe { g::set_boolean::<M>(c, vr, n, v) }
    }
    unsafe fn set_string(&self, c: C, vr: *const u32, n: usize, v: *const fmi2String) -> St {
        unsafe { g::set_string::<M>(c, vr, n, v) }
    }
    unsafe fn get_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St {
        unsafe { g::get_fmu_state::<M>(c, s) }
    }
    unsafe fn set_fmu_state(&self, c: C, s: fmi2FMUstate) -> St {
        unsafe { g::set_fmu_state::<M>(c, s) }
    }
    unsafe fn free_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St {
        unsafe { g::free_fmu_state::<M>(c, s) }
    }
    unsafe fn serialized_fmu_state_size(&self, c: C, s: fmi2FMUstate, n: *mut usize) -> St {
        unsafe { g::serialized_fmu_state_size::<M>(c, s, n) }
    }
    unsafe fn serialize_fmu_state(&self, c: C, s: fmi2FMUstate, b: *mut fmi2Byte, n: usize) -> St {
        unsafe { g::serialize_fmu_state::<M>(c, s, b, n) }
    }
    unsafe fn de_serialize_fmu_state(&self, c: C, b: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> St {
        unsafe { g::de_serialize_fmu_state::<M>(c, b, n, s) }
    }
    unsafe fn get_directional_derivative(
        &self,
        c: C,
        u: *const u32,
        nu: usize,
        k: *const u32,
        nk: usize,
        dk: *const f64,
        du: *mut f64,
    ) -> St {
        unsafe { g::get_directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
    }
    unsafe fn model_exchange(&self, c: C, k: usize, buf: *mut f64, n: usize, x: f64) -> St {
        let mut ev = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        let (mut a, mut b) = (0, 0);
        unsafe {
            match k {
                0 => g::enter_event_mode::<M>(c),
                1 => g::new_discrete_states::<M>(c, &mut ev),
                2 => g::enter_continuous_time_mode::<M>(c),
                3 => g::completed_integrator_step::<M>(c, i32::from(x != 0.0), &mut a, &mut b),
                4 => g::set_time::<M>(c, x),
                5 => g::set_continuous_states::<M>(c, buf, n),
                6 => g::get_derivatives::<M>(c, buf, n),
                7 => g::get_event_indicators::<M>(c, buf, n),
                8 => g::get_continuous_states::<M>(c, buf, n),
                9 => g::get_nominals_of_continuous_states::<M>(c, buf, n),
                _ => panic!("ME function {k}"),
            }
        }
    }
    unsafe fn set_real_input_derivatives(
        &self,
        c: C,
        vr: *const u32,
        n: usize,
        order: *const i32,
        v: *const f64,
    ) -> St {
        unsafe { g::set_real_input_derivatives::<M>(c, vr, n, order, v) }
    }
    unsafe fn get_real_output_derivatives(&self, c: C, vr: *const u32, n: usize, order: *const i32, v: *mut f64) -> St {
        unsafe { g::get_real_output_derivatives::<M>(c, vr, n, order, v) }
    }
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_prior: fmi2Boolean) -> St {
        unsafe { g::do_step::<M>(c, t, h, no_prior) }
    }
    unsafe fn cancel_step(&self, c: C) -> St {
        unsafe { g::cancel_step::<M>(c) }
    }
    unsafe fn get_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2Status) -> St {
        unsafe { g::get_status::<M>(c, k, v) }
    }
    unsafe fn get_real_status(&self, c: C, k: fmi2StatusKind, v: *mut f64) -> St {
        unsafe { g::get_real_status::<M>(c, k, v) }
    }
    unsafe fn get_integer_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St {
        unsafe { g::get_integer_status::<M>(c, k, v) }
    }
    unsafe fn get_boolean_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St {
        unsafe { g::get_boolean_status::<M>(c, k, v) }
    }
    unsafe fn get_string_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2String) -> St {
        unsafe { g::get_string_status::<M>(c, k, v) }
    }
}

/// A packaged FMU binary, opened with dlopen; every call goes through its exported symbol.
pub struct Lib {
    path: std::path::PathBuf,
    info: &'static ModelInfo,
    f: LibFns,
    _lib: libloading::Library,
}

macro_rules! lib_fns {
    ($($field:ident : $sym:literal => $ty:ty,)*) => {
        struct LibFns { $($field: $ty,)* }
        impl LibFns {
            unsafe fn load(lib: &libloading::Library) -> Result<LibFns, String> {
                Ok(LibFns { $($field: unsafe { *lib.get::<$ty>(concat!($sym, "\0").as_bytes()).map_err(|e| format!("{}: {e}", $sym))? },)* })
            }
        }
    };
}

type Vr = *const u32;
lib_fns! {
    get_types_platform: "fmi2GetTypesPlatform" => unsafe extern "C" fn() -> *const c_char,
    get_version: "fmi2GetVersion" => unsafe extern "C" fn() -> *const c_char,
    set_debug_logging: "fmi2SetDebugLogging" => unsafe extern "C" fn(C, fmi2Boolean, usize, *const fmi2String) -> St,
    instantiate: "fmi2Instantiate" => unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> C,
    free_instance: "fmi2FreeInstance" => unsafe extern "C" fn(C),
    setup_experiment: "fmi2SetupExperiment" => unsafe extern "C" fn(C, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> St,
    enter_init: "fmi2EnterInitializationMode" => unsafe extern "C" fn(C) -> St,
    exit_init: "fmi2ExitInitializationMode" => unsafe extern "C" fn(C) -> St,
    terminate: "fmi2Terminate" => unsafe extern "C" fn(C) -> St,
    reset: "fmi2Reset" => unsafe extern "C" fn(C) -> St,
    get_real: "fmi2GetReal" => unsafe extern "C" fn(C, Vr, usize, *mut f64) -> St,
    get_integer: "fmi2GetInteger" => unsafe extern "C" fn(C, Vr, usize, *mut i32) -> St,
    get_boolean: "fmi2GetBoolean" => unsafe extern "C" fn(C, Vr, usize, *mut i32) -> St,
    get_string: "fmi2GetString" => unsafe extern "C" fn(C, Vr, usize, *mut fmi2String) -> St,
    set_real: "fmi2SetReal" => unsafe extern "C" fn(C, Vr, usize, *const f64) -> St,
    set_integer: "fmi2SetInteger" => unsafe extern "C" fn(C, Vr, usize, *const i32) -> St,
    set_boolean: "fmi2SetBoolean" => unsafe extern "C" fn(C, Vr, usize, *const i32) -> St,
    set_string: "fmi2SetString" => unsafe extern "C" fn(C, Vr, usize, *const fmi2String) -> St,
    get_fmu_state: "fmi2GetFMUstate" => unsafe extern "C" fn(C, *mut fmi2FMUstate) -> St,
    set_fmu_state: "fmi2SetFMUstate" => unsafe extern "C" fn(C, fmi2FMUstate) -> St,
    free_fmu_state: "fmi2FreeFMUstate" => unsafe extern "C" fn(C, *mut fmi2FMUstate) -> St,
    ser_size: "fmi2SerializedFMUstateSize" => unsafe extern "C" fn(C, fmi2FMUstate, *mut usize) -> St,
    ser: "fmi2SerializeFMUstate" => unsafe extern "C" fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> St,
    de_ser: "fmi2DeSerializeFMUstate" => unsafe extern "C" fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> St,
    dir_der: "fmi2GetDirectionalDerivative" => unsafe extern "C" fn(C, Vr, usize, Vr, usize, *const f64, *mut f64) -> St,
    enter_event_mode: "fmi2EnterEventMode" => unsafe extern "C" fn(C) -> St,
    new_discrete_states: "fmi2NewDiscreteStates" => unsafe extern "C" fn(C, *mut fmi2EventInfo) -> St,
    enter_ct_mode: "fmi2EnterContinuousTimeMode" => unsafe extern "C" fn(C) -> St,
    completed_integrator_step: "fmi2CompletedIntegratorStep" => unsafe extern "C" fn(C, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> St,
    set_time: "fmi2SetTime" => unsafe extern "C" fn(C, f64) -> St,
    set_continuous_states: "fmi2SetContinuousStates" => unsafe extern "C" fn(C, *const f64, usize) -> St,
    get_derivatives: "fmi2GetDerivatives" => unsafe extern "C" fn(C, *mut f64, usize) -> St,
    get_event_indicators: "fmi2GetEventIndicators" => unsafe extern "C" fn(C, *mut f64, usize) -> St,
    get_continuous_states: "fmi2GetContinuousStates" => unsafe extern "C" fn(C, *mut f64, usize) -> St,
    get_nominals: "fmi2GetNominalsOfContinuousStates" => unsafe extern "C" fn(C, *mut f64, usize) -> St,
    set_rid: "fmi2SetRealInputDerivatives" => unsafe extern "C" fn(C, Vr, usize, *const i32, *const f64) -> St,
    get_rod: "fmi2GetRealOutputDerivatives" => unsafe extern "C" fn(C, Vr, usize, *const i32, *mut f64) -> St,
    do_step: "fmi2DoStep" => unsafe extern "C" fn(C, f64, f64, fmi2Boolean) -> St,
    cancel_step: "fmi2CancelStep" => unsafe extern "C" fn(C) -> St,
    get_status: "fmi2GetStatus" => unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Status) -> St,
    get_real_status: "fmi2GetRealStatus" => unsafe extern "C" fn(C, fmi2StatusKind, *mut f64) -> St,
    get_integer_status: "fmi2GetIntegerStatus" => unsafe extern "C" fn(C, fmi2StatusKind, *mut i32) -> St,
    get_boolean_status: "fmi2GetBooleanStatus" => unsafe extern "C" fn(C, fmi2StatusKind, *mut i32) -> St,
    get_string_status: "fmi2GetStringStatus" => unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2String) -> St,
}

impl Lib {
    /// Opens `path` (an FMU binary of the model whose table is `info`); all 44 symbols must
    /// resolve.
    pub fn open(path: &std::path::Path, info: &'static ModelInfo) -> Result<Lib, String> {
        // SAFETY: the library is an lvfmu FMU binary; its initializers are Rust's (none here).
        let lib = unsafe { libloading::Library::new(path) }.map_err(|e| format!("{}: {e}", path.display()))?;
        // SAFETY: the symbol types are the FMI 2.0 prototypes (checked by lv-fmi2's abi test).
        let f = unsafe { LibFns::load(&lib) }?;
        Ok(Lib { path: path.to_path_buf(), info, f, _lib: lib })
    }
}

impl Api for Lib {
    fn label(&self) -> String {
        format!("{} (dlopen {})", self.info.model_identifier, self.path.display())
    }
    fn info(&self) -> &'static ModelInfo {
        self.info
    }
    unsafe fn get_types_platform(&self) -> *const c_char {
        unsafe { (self.f.get_types_platform)() }
    }
    unsafe fn get_version(&self) -> *const c_char {
        unsafe { (self.f.get_version)() }
    }
    unsafe fn set_debug_logging(&self, c: C, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> St {
        unsafe { (self.f.set_debug_logging)(c, on, n, cats) }
    }
    unsafe fn instantiate(
        &self,
        name: fmi2String,
        ty: fmi2Type,
        guid: fmi2String,
        res: fmi2String,
        cb: *const fmi2CallbackFunctions,
        vis: fmi2Boolean,
        log: fmi2Boolean,
    ) -> C {
        unsafe { (self.f.instantiate)(name, ty, guid, res, cb, vis, log) }
    }
    unsafe fn free_instance(&self, c: C) {
        unsafe { (self.f.free_instance)(c) }
    }
    unsafe fn setup_experiment(&self, c: C, td: fmi2Boolean, tol: f64, start: f64, sd: fmi2Boolean, stop: f64) -> St {
        unsafe { (self.f.setup_experiment)(c, td, tol, start, sd, stop) }
    }
    unsafe fn enter_initialization_mode(&self, c: C) -> St {
        unsafe { (self.f.enter_init)(c) }
    }
    unsafe fn exit_initialization_mode(&self, c: C) -> St {
        unsafe { (self.f.exit_init)(c) }
    }
    unsafe fn terminate(&self, c: C) -> St {
        unsafe { (self.f.terminate)(c) }
    }
    unsafe fn reset(&self, c: C) -> St {
        unsafe { (self.f.reset)(c) }
    }
    unsafe fn get_real(&self, c: C, vr: *const u32, n: usize, v: *mut f64) -> St {
        unsafe { (self.f.get_real)(c, vr, n, v) }
    }
    unsafe fn get_integer(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St {
        unsafe { (self.f.get_integer)(c, vr, n, v) }
    }
    unsafe fn get_boolean(&self, c: C, vr: *const u32, n: usize, v: *mut i32) -> St {
        unsafe { (self.f.get_boolean)(c, vr, n, v) }
    }
    unsafe fn get_string(&self, c: C, vr: *const u32, n: usize, v: *mut fmi2String) -> St {
        unsafe { (self.f.get_string)(c, vr, n, v) }
    }
    unsafe fn set_real(&self, c: C, vr: *const u32, n: usize, v: *const f64) -> St {
        unsafe { (self.f.set_real)(c, vr, n, v) }
    }
    unsafe fn set_integer(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St {
        unsafe { (self.f.set_integer)(c, vr, n, v) }
    }
    unsafe fn set_boolean(&self, c: C, vr: *const u32, n: usize, v: *const i32) -> St {
        unsafe { (self.f.set_boolean)(c, vr, n, v) }
    }
    unsafe fn set_string(&self, c: C, vr: *const u32, n: usize, v: *const fmi2String) -> St {
        unsafe { (self.f.set_string)(c, vr, n, v) }
    }
    unsafe fn get_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St {
        unsafe { (self.f.get_fmu_state)(c, s) }
    }
    unsafe fn set_fmu_state(&self, c: C, s: fmi2FMUstate) -> St {
        unsafe { (self.f.set_fmu_state)(c, s) }
    }
    unsafe fn free_fmu_state(&self, c: C, s: *mut fmi2FMUstate) -> St {
        unsafe { (self.f.free_fmu_state)(c, s) }
    }
    unsafe fn serialized_fmu_state_size(&self, c: C, s: fmi2FMUstate, n: *mut usize) -> St {
        unsafe { (self.f.ser_size)(c, s, n) }
    }
    unsafe fn serialize_fmu_state(&self, c: C, s: fmi2FMUstate, b: *mut fmi2Byte, n: usize) -> St {
        unsafe { (self.f.ser)(c, s, b, n) }
    }
    unsafe fn de_serialize_fmu_state(&self, c: C, b: *const fmi2Byte, n: usize, s: *mut fmi2FMUstate) -> St {
        unsafe { (self.f.de_ser)(c, b, n, s) }
    }
    unsafe fn get_directional_derivative(
        &self,
        c: C,
        u: *const u32,
        nu: usize,
        k: *const u32,
        nk: usize,
        dk: *const f64,
        du: *mut f64,
    ) -> St {
        unsafe { (self.f.dir_der)(c, u, nu, k, nk, dk, du) }
    }
    unsafe fn model_exchange(&self, c: C, k: usize, buf: *mut f64, n: usize, x: f64) -> St {
        let mut ev = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        let (mut a, mut b) = (0, 0);
        unsafe {
            match k {
                0 => (self.f.enter_event_mode)(c),
                1 => (self.f.new_discrete_states)(c, &mut ev),
                2 => (self.f.enter_ct_mode)(c),
                3 => (self.f.completed_integrator_step)(c, i32::from(x != 0.0), &mut a, &mut b),
                4 => (self.f.set_time)(c, x),
                5 => (self.f.set_continuous_states)(c, buf, n),
                6 => (self.f.get_derivatives)(c, buf, n),
                7 => (self.f.get_event_indicators)(c, buf, n),
                8 => (self.f.get_continuous_states)(c, buf, n),
                9 => (self.f.get_nominals)(c, buf, n),
                _ => panic!("ME function {k}"),
            }
        }
    }
    unsafe fn set_real_input_derivatives(
        &self,
        c: C,
        vr: *const u32,
        n: usize,
        order: *const i32,
        v: *const f64,
    ) -> St {
        unsafe { (self.f.set_rid)(c, vr, n, order, v) }
    }
    unsafe fn get_real_output_derivatives(&self, c: C, vr: *const u32, n: usize, order: *const i32, v: *mut f64) -> St {
        unsafe { (self.f.get_rod)(c, vr, n, order, v) }
    }
    unsafe fn do_step(&self, c: C, t: f64, h: f64, no_prior: fmi2Boolean) -> St {
        unsafe { (self.f.do_step)(c, t, h, no_prior) }
    }
    unsafe fn cancel_step(&self, c: C) -> St {
        unsafe { (self.f.cancel_step)(c) }
    }
    unsafe fn get_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2Status) -> St {
        unsafe { (self.f.get_status)(c, k, v) }
    }
    unsafe fn get_real_status(&self, c: C, k: fmi2StatusKind, v: *mut f64) -> St {
        unsafe { (self.f.get_real_status)(c, k, v) }
    }
    unsafe fn get_integer_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St {
        unsafe { (self.f.get_integer_status)(c, k, v) }
    }
    unsafe fn get_boolean_status(&self, c: C, k: fmi2StatusKind, v: *mut i32) -> St {
        unsafe { (self.f.get_boolean_status)(c, k, v) }
    }
    unsafe fn get_string_status(&self, c: C, k: fmi2StatusKind, v: *mut fmi2String) -> St {
        unsafe { (self.f.get_string_status)(c, k, v) }
    }
}

/// The directory of the packaged FMU binaries (`lvfmu build`), or None.
pub fn fmu_binary(identifier: &str) -> Option<std::path::PathBuf> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut dirs = vec![];
    if let Ok(d) = std::env::var("LV_FMU_BINARY_DIR") {
        dirs.push(std::path::PathBuf::from(d));
    }
    dirs.push(root.join("target/fmu-build/release"));
    dirs.into_iter().map(|d| d.join(format!("lib{identifier}.so"))).find(|p| p.exists())
}

// ---------------------------------------------------------------------------------------------
// An instance with a recording logger
// ---------------------------------------------------------------------------------------------

pub struct Inst<'a> {
    pub api: &'a dyn Api,
    pub c: C,
    pub log: Box<Log>,
    pub cb: Box<fmi2CallbackFunctions>,
}

/// [`crate::log::callbacks`], boxed (its address stays put while the instance lives).
pub fn callbacks(log: &Log) -> Box<fmi2CallbackFunctions> {
    Box::new(crate::log::callbacks(log))
}

impl<'a> Inst<'a> {
    pub fn new(api: &'a dyn Api) -> Inst<'a> {
        Inst::new_as(api, Interface::CoSimulation)
    }

    /// An instance for `interface` (fmi2Instantiate's fmuType).
    pub fn new_as(api: &'a dyn Api, interface: Interface) -> Inst<'a> {
        let ty = match interface {
            Interface::CoSimulation => fmi2Type::fmi2CoSimulation,
            Interface::ModelExchange => fmi2Type::fmi2ModelExchange,
        };
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let guid = CString::new(token(api.info())).unwrap();
        let c = unsafe {
            api.instantiate(c"conf".as_ptr(), ty, guid.as_ptr(), std::ptr::null(), &*cb, fmi2False, fmi2False)
        };
        assert!(!c.is_null(), "{}: instantiate failed: {:?}", api.label(), log.0.lock().unwrap());
        Inst { api, c, log, cb }
    }

    pub fn n_log(&self) -> usize {
        self.log.0.lock().unwrap().len()
    }

    /// Log entries from index `from` on.
    pub fn entries_since(&self, from: usize) -> Vec<Entry> {
        self.log.0.lock().unwrap().get(from..).map(<[Entry]>::to_vec).unwrap_or_default()
    }

    pub fn last_error(&self) -> String {
        self.log.0.lock().unwrap().iter().rev().find(|e| e.status >= 3).map(|e| e.message.clone()).unwrap_or_default()
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.api.info().var_by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
    }

    pub fn vrs_of(&self, ty: VarType) -> Vec<u32> {
        self.api.info().variables.iter().filter(|v| v.ty == ty).map(|v| v.vr).collect()
    }

    pub fn setup(&self, stop: Option<f64>) -> St {
        unsafe { self.api.setup_experiment(self.c, 0, 0.0, 0.0, i32::from(stop.is_some()), stop.unwrap_or(0.0)) }
    }
    pub fn enter(&self) -> St {
        unsafe { self.api.enter_initialization_mode(self.c) }
    }
    pub fn exit(&self) -> St {
        unsafe { self.api.exit_initialization_mode(self.c) }
    }
    pub fn init(&self) {
        assert_eq!(self.setup(None), St::fmi2OK, "{}", self.last_error());
        assert_eq!(self.enter(), St::fmi2OK, "{}", self.last_error());
        assert_eq!(self.exit(), St::fmi2OK, "{}: {}", self.api.label(), self.last_error());
    }
    pub fn step(&self, t: f64, h: f64) -> St {
        unsafe { self.api.do_step(self.c, t, h, 0) }
    }
    pub fn set(&self, name: &str, x: f64) -> St {
        let vr = self.vr(name);
        unsafe { self.api.set_real(self.c, &vr, 1, &x) }
    }
    pub fn get(&self, name: &str) -> (St, f64) {
        let vr = self.vr(name);
        let mut x = f64::NAN;
        let s = unsafe { self.api.get_real(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    /// All Real values (by table order) as bits, or the status of a refused get.
    pub fn all_reals(&self) -> Result<Vec<u64>, St> {
        let vrs = self.vrs_of(VarType::Real);
        let mut out = vec![0.0; vrs.len()];
        match unsafe { self.api.get_real(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) } {
            St::fmi2OK => Ok(out.iter().map(|x| x.to_bits()).collect()),
            s => Err(s),
        }
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { self.api.get_fmu_state(self.c, &mut st) }, St::fmi2OK, "{}", self.last_error());
        st
    }
    pub fn free_state(&self, mut st: fmi2FMUstate) {
        assert_eq!(unsafe { self.api.free_fmu_state(self.c, &mut st) }, St::fmi2OK, "{}", self.last_error());
    }
    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { self.api.serialized_fmu_state_size(self.c, st, &mut n) }, St::fmi2OK);
        let mut buf = vec![0u8; n];
        assert_eq!(
            unsafe { self.api.serialize_fmu_state(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n) },
            St::fmi2OK
        );
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (St, fmi2FMUstate) {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        let r =
            unsafe { self.api.de_serialize_fmu_state(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut st) };
        (r, st)
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { self.api.free_instance(self.c) };
        }
    }
}

/// FNV-1a over `b[..len-8]` written into the last 8 bytes (the serialized state's checksum), so
/// that a deliberate change of the payload is parsed instead of refused as corrupted.
pub fn reseal(b: &mut [u8]) {
    if b.len() < 8 {
        return;
    }
    let n = b.len() - 8;
    let mut h = lv_fmu_core::lv_model_description::Fnv1a::new();
    h.write(&b[..n]);
    b[n..].copy_from_slice(&h.finish().to_le_bytes());
}

/// Offset of the machine-state byte in a serialized state (after magic, version, token).
pub fn state_byte_offset(b: &[u8]) -> usize {
    let tlen = u16::from_le_bytes([b[7], b[8]]) as usize;
    9 + tlen
}

/// Puts `inst` into state `s` (one of [`REACHABLE`]) and returns the FMU's time then.
/// stepFailed/stepCanceled are entered by restoring a stepComplete state re-labelled (the
/// FMUs never return fmi2Discard from fmi2DoStep, the only way into stepFailed); error by a
/// doStep that fails (plant: m(t) ≤ 0 without a stop time; autopilots: a non-finite command).
pub fn enter_state(inst: &Inst, s: S) -> f64 {
    let ok = St::fmi2OK;
    match s {
        S::Instantiated => 0.0,
        S::InitializationMode => {
            assert_eq!(inst.setup(None), ok);
            assert_eq!(inst.enter(), ok);
            0.0
        }
        S::StepComplete => {
            inst.init();
            assert_eq!(inst.step(0.0, 0.01), ok, "{}", inst.last_error());
            0.01
        }
        S::Terminated => {
            let t = enter_state(inst, S::StepComplete);
            assert_eq!(unsafe { inst.api.terminate(inst.c) }, ok);
            t
        }
        S::StepFailed | S::StepCanceled => {
            let t = enter_state(inst, S::StepComplete);
            let st = inst.get_state();
            let mut b = inst.serialize(st);
            inst.free_state(st);
            let k = state_byte_offset(&b);
            b[k] = s as u8;
            reseal(&mut b);
            let (r, st) = inst.deserialize(&b);
            assert_eq!(r, ok, "{}", inst.last_error());
            assert_eq!(unsafe { inst.api.set_fmu_state(inst.c, st) }, ok, "{}", inst.last_error());
            inst.free_state(st);
            t
        }
        S::Error => {
            let id = inst.api.info().model_identifier;
            if inst.api.info().var_by_name("m_rate").is_some() {
                // m(t) = 4700 - 10 t reaches 0 at t = 470 s: with no stop time the step fails.
                assert_eq!(inst.set("m_rate", -10.0), ok);
                inst.init();
                assert_eq!(inst.step(0.0, 10.0), ok);
                assert_eq!(inst.step(10.0, 500.0), St::fmi2Error);
                assert!(inst.last_error().contains("m(t) > 0"), "{}", inst.last_error());
                10.0
            } else if inst.api.info().var_by_name("theta_end").is_some() {
                // lv_guidance (no inputs): an absurd blend, θend − θstart overflows, the step fails.
                inst.init();
                assert_eq!(inst.step(0.0, 0.01), ok);
                assert_eq!(inst.set("theta_start", -1e308), ok, "{}", inst.last_error());
                assert_eq!(inst.set("theta_end", 1e308), ok, "{}", inst.last_error());
                assert_eq!(inst.step(0.01, 0.01), St::fmi2Error, "{}", id);
                assert!(inst.last_error().contains("finite"), "{}", inst.last_error());
                0.01
            } else {
                // An absurd measured attitude: the command is not finite, the step fails.
                inst.init();
                assert_eq!(inst.step(0.0, 0.01), ok);
                assert_eq!(inst.set("theta", 1e308), ok, "{}", inst.last_error());
                assert_eq!(inst.set("theta_c", -1e308), ok, "{}", inst.last_error());
                assert_eq!(inst.step(0.01, 0.01), St::fmi2Error, "{}", id);
                assert!(inst.last_error().contains("finite"), "{}", inst.last_error());
                0.01
            }
        }
        S::EventMode => {
            inst.init();
            0.0
        }
        S::ContinuousTimeMode => {
            inst.init();
            assert_eq!(unsafe { inst.api.model_exchange(inst.c, 2, std::ptr::null_mut(), 0, 0.0) }, ok);
            0.0
        }
        S::StepInProgress | S::Fatal => panic!("state {s:?} is not reachable"),
    }
}

/// Puts a Model Exchange instance into state `s` (one of [`REACHABLE_ME`]); returns its time.
/// terminated: from eventMode; error: a restored eventMode state re-labelled error (as
/// [`enter_state`] does for stepFailed).
pub fn enter_state_me(inst: &Inst, s: S) -> f64 {
    let ok = St::fmi2OK;
    match s {
        S::Instantiated | S::InitializationMode | S::EventMode | S::ContinuousTimeMode => enter_state(inst, s),
        S::Terminated => {
            inst.init();
            assert_eq!(unsafe { inst.api.terminate(inst.c) }, ok);
            0.0
        }
        S::Error => {
            inst.init();
            let st = inst.get_state();
            let mut b = inst.serialize(st);
            inst.free_state(st);
            let k = state_byte_offset(&b);
            b[k] = S::Error as u8;
            reseal(&mut b);
            let (r, st) = inst.deserialize(&b);
            assert_eq!(r, ok, "{}", inst.last_error());
            assert_eq!(unsafe { inst.api.set_fmu_state(inst.c, st) }, ok, "{}", inst.last_error());
            inst.free_state(st);
            0.0
        }
        _ => panic!("state {s:?} is not a reachable Model Exchange state"),
    }
}
