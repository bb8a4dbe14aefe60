//! lv-fmi2's physics-free demo model ("integrator": dy/dt = k*u, Euler) and a harness that
//! drives the generic glue functions for it through their public API with the recording
//! logger. Used by `tests/fmu_suites/fmi2_glue.rs`, `tests/fmu_suites/fmi2_abi.rs` and the examples
//! `integrator_fmu` / `integrator_xml` (fmi2/tests/fmpy_e2e.py).

use lv_fmi2::glue as g;
use lv_fmi2::types::*;
use lv_fmu_core::lv_model_description::{token, Causality, ModelInfo, VarDef, VarType, Variability};
use lv_fmu_core::{Model, ModelError, Values};
use std::ffi::CString;

pub use crate::log::{callbacks, logger, Entry, Log};

pub const VR_TIME: u32 = 0;
pub const VR_U: u32 = 1;
pub const VR_Y: u32 = 2;
pub const VR_K: u32 = 3;
pub const VR_Y0: u32 = 4;
pub const VR_N: u32 = 5;
pub const VR_SAT: u32 = 6;
pub const VR_GAIN2: u32 = 7;
pub const VR_FAIL: u32 = 8;
pub const VR_PANIC: u32 = 9;

pub static VARS: [VarDef; 10] = [
    VarDef { name: "time", vr: VR_TIME, causality: Causality::Independent, ..VarDef::DEFAULT },
    VarDef {
        name: "u",
        vr: VR_U,
        causality: Causality::Input,
        start: Some(0.0),
        min: Some(-10.0),
        max: Some(10.0),
        description: "input",
        ..VarDef::DEFAULT
    },
    VarDef { name: "y", vr: VR_Y, causality: Causality::Output, description: "output", ..VarDef::DEFAULT },
    VarDef {
        name: "k",
        vr: VR_K,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        start: Some(1.0),
        min: Some(0.0),
        description: "gain",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "y0",
        vr: VR_Y0,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start: Some(0.0),
        description: "initial output",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "n",
        vr: VR_N,
        ty: VarType::Integer,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start: Some(1.0),
        min: Some(1.0),
        max: Some(100.0),
        description: "Euler substeps",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "sat",
        vr: VR_SAT,
        ty: VarType::Boolean,
        causality: Causality::Output,
        variability: Variability::Discrete,
        description: "|y| > 100",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "gain2",
        vr: VR_GAIN2,
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        description: "2*k at initialization",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "fail",
        vr: VR_FAIL,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        start: Some(0.0),
        description: "> 0: the next step fails",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "do_panic",
        vr: VR_PANIC,
        ty: VarType::Boolean,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        start: Some(0.0),
        description: "the next step panics",
        ..VarDef::DEFAULT
    },
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "integrator",
    model_identifier: "integrator",
    description: "dy/dt = k*u",
    variables: &VARS,
    outputs_depend_on: &[(VR_Y, &[]), (VR_SAT, &[])],
    ..ModelInfo::DEFAULT
};

#[derive(Clone, Debug)]
pub struct Integrator {
    pub y: f64,
}

impl Model for Integrator {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(values: &Values) -> Self {
        Integrator { y: values.real(VR_Y0).unwrap_or(0.0) }
    }
    fn initialize(&mut self, v: &mut Values, _start: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        let k = v.real(VR_K)?;
        if k > 1000.0 {
            return Err(format!("\"k\" = {k} must be in [0, 1000]").into());
        }
        self.y = v.real(VR_Y0)?;
        v.set_real(VR_Y, self.y)?;
        v.set_real(VR_GAIN2, 2.0 * k)?;
        Ok(v.set_boolean(VR_SAT, self.y.abs() > 100.0)?)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), ModelError> {
        if v.boolean(VR_PANIC)? {
            panic!("deliberate panic in do_step");
        }
        if v.real(VR_FAIL)? > 0.0 {
            return Err("\"fail\" > 0: step refused on purpose".into());
        }
        let n = v.integer(VR_N)?;
        let dt = h / f64::from(n);
        for _ in 0..n {
            self.y += dt * v.real(VR_K)? * v.real(VR_U)?;
        }
        v.set_real(VR_Y, self.y)?;
        Ok(v.set_boolean(VR_SAT, self.y.abs() > 100.0)?)
    }
    fn check_set(&self, vr: u32, value: f64, _v: &Values) -> Result<(), ModelError> {
        if vr == VR_K && value > 1000.0 {
            return Err(format!("\"k\" must be in [0, 1000], got {value}").into());
        }
        Ok(())
    }
    fn state(&self) -> Vec<f64> {
        vec![self.y]
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        match s {
            [y] => {
                self.y = *y;
                Ok(())
            }
            _ => Err(format!("expected 1 state value, got {}", s.len()).into()),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Harness
// ---------------------------------------------------------------------------------------------

pub type M = Integrator;

pub struct Fmu {
    pub c: fmi2Component,
    pub log: Box<Log>,
}

pub fn guid() -> String {
    token(&INFO)
}

/// Instantiates with the given arguments; returns the component (maybe NULL) and the log.
pub fn instantiate_with(
    name: Option<&str>,
    ty: fmi2Type,
    guid: Option<&str>,
    logging_on: bool,
) -> (fmi2Component, Box<Log>) {
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let name = name.map(|n| CString::new(n).unwrap());
    let guid = guid.map(|n| CString::new(n).unwrap());
    let c = unsafe {
        g::instantiate::<M>(
            name.as_ref().map_or(std::ptr::null(), |n| n.as_ptr()),
            ty,
            guid.as_ref().map_or(std::ptr::null(), |n| n.as_ptr()),
            c"file:///tmp/resources".as_ptr(),
            &cb,
            fmi2False,
            if logging_on { fmi2True } else { fmi2False },
        )
    };
    (c, log)
}

impl Fmu {
    pub fn new() -> Fmu {
        Self::with_logging(false)
    }

    pub fn with_logging(on: bool) -> Fmu {
        let (c, log) = instantiate_with(Some("inst1"), fmi2Type::fmi2CoSimulation, Some(&guid()), on);
        assert!(!c.is_null(), "instantiate failed: {:?}", log.0.lock().unwrap());
        Fmu { c, log }
    }

    pub fn logs(&self) -> Vec<Entry> {
        self.log.0.lock().unwrap().clone()
    }

    pub fn clear_log(&self) {
        self.log.0.lock().unwrap().clear();
    }

    pub fn last_error(&self) -> String {
        self.logs().iter().rev().find(|e| e.status >= 3).map(|e| e.message.clone()).unwrap_or_default()
    }

    /// Asserts the last logged error contains every needle.
    pub fn assert_error(&self, needles: &[&str]) {
        let m = self.last_error();
        for n in needles {
            assert!(m.contains(n), "last error {m:?} does not contain {n:?}");
        }
    }

    pub fn state(&self) -> lv_fmi2::MachineState {
        unsafe { g::instance::<M>(self.c) }.unwrap().state()
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe { g::setup_experiment::<M>(self.c, fmi2False, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0)) }
    }

    pub fn enter_init(&self) -> fmi2Status {
        unsafe { g::enter_initialization_mode::<M>(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        unsafe { g::exit_initialization_mode::<M>(self.c) }
    }

    /// setup(0) + enter + exit, asserting OK.
    pub fn init(&self) {
        assert_eq!(self.setup(0.0, None), fmi2Status::fmi2OK);
        assert_eq!(self.enter_init(), fmi2Status::fmi2OK);
        assert_eq!(self.exit_init(), fmi2Status::fmi2OK, "{:?}", self.logs());
    }

    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { g::do_step::<M>(self.c, t, h, fmi2False) }
    }

    pub fn set_real(&self, vr: &[u32], v: &[f64]) -> fmi2Status {
        assert_eq!(vr.len(), v.len());
        unsafe { g::set_real::<M>(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub fn set_integer(&self, vr: &[u32], v: &[i32]) -> fmi2Status {
        unsafe { g::set_integer::<M>(self.c, vr.as_ptr(), vr.len(), v.as_ptr()) }
    }

    pub fn set_boolean(&self, vr: &[u32], v: &[bool]) -> fmi2Status {
        let b: Vec<fmi2Boolean> = v.iter().map(|&x| x as fmi2Boolean).collect();
        unsafe { g::set_boolean::<M>(self.c, vr.as_ptr(), vr.len(), b.as_ptr()) }
    }

    pub fn get_real(&self, vr: u32) -> (fmi2Status, f64) {
        let mut x = f64::NAN;
        let s = unsafe { g::get_real::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    pub fn real(&self, vr: u32) -> f64 {
        let (s, x) = self.get_real(vr);
        assert_eq!(s, fmi2Status::fmi2OK, "get_real({vr}): {}", self.last_error());
        x
    }

    pub fn get_integer(&self, vr: u32) -> (fmi2Status, i32) {
        let mut x = -1;
        let s = unsafe { g::get_integer::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    pub fn get_boolean(&self, vr: u32) -> (fmi2Status, fmi2Boolean) {
        let mut x = -1;
        let s = unsafe { g::get_boolean::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    pub fn get_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { g::get_fmu_state::<M>(self.c, s) }
    }

    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        unsafe { g::set_fmu_state::<M>(self.c, s) }
    }

    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { g::free_fmu_state::<M>(self.c, s) }
    }

    /// Serializes `s` (size query + serialize).
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { g::serialized_fmu_state_size::<M>(self.c, s, &mut n) }, fmi2Status::fmi2OK);
        let mut buf = vec![0u8; n];
        let st = unsafe { g::serialize_fmu_state::<M>(self.c, s, buf.as_mut_ptr() as *mut fmi2Byte, n) };
        assert_eq!(st, fmi2Status::fmi2OK, "{}", self.last_error());
        buf
    }

    pub fn deserialize(&self, bytes: &[u8], out: &mut fmi2FMUstate) -> fmi2Status {
        unsafe { g::de_serialize_fmu_state::<M>(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), out) }
    }
}

impl Default for Fmu {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { g::free_instance::<M>(self.c) };
    }
}
