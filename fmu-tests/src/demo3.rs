//! lv-fmi3's physics-free demo models ("lag": one state, direct feedthrough, an event
//! indicator, switches that make the next call fail or panic; two stateless ones, CS only and
//! ME without states) and a harness that drives the generic FMI 3.0 glue functions for them with
//! a recording logger. Used by `tests/fmi3_*.rs` and the example `lag_fmu` (its exported
//! symbols: `tests/fmu_suites/fmi3_exports.rs`).

use lv_fmi3::glue as g;
use lv_fmi3::lv_model_description::{token, ModelInfo, VarDef, VarType};
use lv_fmi3::types::*;
use lv_fmi3::{Model, ModelError, State, Values};
use lv_fmu_core::Jacobian;
use std::cell::RefCell;
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

pub const VR_TIME: u32 = 0;
pub const VR_U: u32 = 1;
pub const VR_X: u32 = 2;
pub const VR_DER_X: u32 = 3;
pub const VR_A: u32 = 4;
pub const VR_Y: u32 = 5;
pub const VR_D: u32 = 6;
pub const VR_N: u32 = 7;
pub const VR_PANIC: u32 = 8;
pub const VR_FAIL: u32 = 9;
pub const VR_X0: u32 = 10;
pub const VR_FLAG: u32 = 11;

/// "lag": ẋ = −a·x + u, y = x + d·u (direct feedthrough), one event indicator z = x − 0.5.
pub static VARS: [VarDef; 12] = [
    VarDef::independent("time", VR_TIME, ""),
    VarDef::input("u", VR_U, 0.0, "input").range(-10.0, 10.0),
    VarDef::output("x", VR_X, "the state").nominal(2.0),
    VarDef::derivative("der_x", VR_DER_X, VR_X, "dx/dt"),
    VarDef::tunable("a", VR_A, 1.0, "decay rate").min(0.0),
    VarDef::output("y", VR_Y, "x + d*u"),
    VarDef::fixed("d", VR_D, 0.5, "feedthrough"),
    VarDef::fixed("n", VR_N, 1.0, "Euler substeps").of_type(VarType::Integer).range(1.0, 100.0),
    VarDef::tunable("do_panic", VR_PANIC, 0.0, "the next step / derivative panics").of_type(VarType::Boolean),
    VarDef::tunable("fail", VR_FAIL, 0.0, "> 0: the next step / derivative fails"),
    VarDef::fixed("x0", VR_X0, 1.0, "initial state"),
    VarDef::tunable("flag", VR_FLAG, 0.0, "a Boolean without effect").of_type(VarType::Boolean),
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "lag",
    model_identifier: "lag",
    variables: &VARS,
    outputs_depend_on: &[(VR_X, &[]), (VR_Y, &[VR_U])],
    derivatives_depend_on: &[(VR_DER_X, &[VR_U, VR_X])],
    model_exchange: true,
    event_indicators: 1,
    provides_directional_derivative: true,
    ..ModelInfo::DEFAULT
};

#[derive(Clone, Debug)]
pub struct Lag {
    pub x: f64,
}

fn p(v: &Values, vr: u32) -> Result<f64, ModelError> {
    Ok(v.real(vr)?)
}

impl Lag {
    fn check(v: &Values) -> Result<(), ModelError> {
        if v.boolean(VR_PANIC)? {
            panic!("do_panic is set");
        }
        if p(v, VR_FAIL)? > 0.0 {
            return Err("fail > 0".into());
        }
        Ok(())
    }
}

impl Model for Lag {
    fn info() -> &'static ModelInfo {
        &INFO
    }
    fn new(_: &Values) -> Self {
        Lag { x: 0.0 }
    }
    fn initialize(&mut self, v: &mut Values, _t0: f64, _tf: Option<f64>) -> Result<(), ModelError> {
        self.x = p(v, VR_X0)?;
        self.update_outputs(v, 0.0)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), ModelError> {
        Self::check(v)?;
        let n = v.integer(VR_N)?.max(1);
        let dt = h / f64::from(n);
        for _ in 0..n {
            self.x += dt * (-p(v, VR_A)? * self.x + p(v, VR_U)?);
        }
        self.update_outputs(v, 0.0)
    }
    fn update_outputs(&mut self, v: &mut Values, _t: f64) -> Result<(), ModelError> {
        let y = self.x + p(v, VR_D)? * p(v, VR_U)?;
        Ok(v.set_real(VR_Y, y)?)
    }
    fn state(&self) -> Vec<f64> {
        vec![self.x]
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        match s {
            [x] if x.is_finite() => {
                self.x = *x;
                Ok(())
            }
            _ => Err(format!("lag: expected one finite state value, got {s:?}").into()),
        }
    }
    fn continuous_states(&self, x: &mut [f64]) {
        if let Some(o) = x.first_mut() {
            *o = self.x;
        }
    }
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.set_state(x)
    }
    fn derivatives(&self, v: &Values, _t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        Self::check(v)?;
        if let Some(o) = dx.first_mut() {
            *o = -p(v, VR_A)? * self.x + p(v, VR_U)?;
        }
        Ok(())
    }
    fn event_indicators(&self, _v: &Values, _t: f64, z: &mut [f64]) -> Result<(), ModelError> {
        if let Some(o) = z.first_mut() {
            *o = self.x - 0.5;
        }
        Ok(())
    }
    fn jacobian(&self, v: &Values, _t: f64) -> Result<Option<Jacobian>, ModelError> {
        let mut j = Jacobian::new(vec![VR_X, VR_Y, VR_DER_X], vec![VR_U, VR_X]);
        j.set(VR_X, VR_X, 1.0);
        j.set(VR_Y, VR_U, p(v, VR_D)?);
        j.set(VR_Y, VR_X, 1.0);
        j.set(VR_DER_X, VR_U, 1.0);
        j.set(VR_DER_X, VR_X, -p(v, VR_A)?);
        Ok(Some(j))
    }
}

/// A stateless model, Co-Simulation only (`model_exchange` false).
static CS_VARS: [VarDef; 2] = [VarDef::input("u", 0, 0.0, ""), VarDef::output("y", 1, "")];
pub static CS_INFO: ModelInfo = ModelInfo {
    model_name: "cs_only",
    model_identifier: "cs_only",
    variables: &CS_VARS,
    outputs_depend_on: &[(1, &[0])],
    ..ModelInfo::DEFAULT
};
/// The same table with Model Exchange (no continuous states).
pub static ME0_INFO: ModelInfo =
    ModelInfo { model_name: "me0", model_identifier: "me0", model_exchange: true, ..CS_INFO };

macro_rules! stateless {
    ($t:ident, $info:ident) => {
        #[derive(Clone, Debug)]
        pub struct $t;
        impl Model for $t {
            fn info() -> &'static ModelInfo {
                &$info
            }
            fn new(_: &Values) -> Self {
                $t
            }
            fn initialize(&mut self, v: &mut Values, _: f64, _: Option<f64>) -> Result<(), ModelError> {
                self.update_outputs(v, 0.0)
            }
            fn do_step(&mut self, v: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
                self.update_outputs(v, 0.0)
            }
            fn update_outputs(&mut self, v: &mut Values, _: f64) -> Result<(), ModelError> {
                let u = v.real(0)?;
                Ok(v.set_real(1, 2.0 * u)?)
            }
        }
    };
}
stateless!(CsOnly, CS_INFO);
stateless!(Me0, ME0_INFO);

/// The messages an instance logged: (status, category, message).
#[derive(Default)]
pub struct Log(pub RefCell<Vec<(fmi3Status, String, String)>>);

impl Log {
    pub fn last(&self) -> String {
        self.0.borrow().last().map(|e| e.2.clone()).unwrap_or_default()
    }
    pub fn all(&self) -> String {
        self.0.borrow().iter().map(|e| e.2.clone()).collect::<Vec<_>>().join("\n")
    }
    pub fn len(&self) -> usize {
        self.0.borrow().len()
    }
    pub fn is_empty(&self) -> bool {
        self.0.borrow().is_empty()
    }
    pub fn clear(&self) {
        self.0.borrow_mut().clear();
    }
}

/// The recording logger: `env` is a `*const Log`.
///
/// # Safety
/// `env` is the [`Log`] of a live [`Fmu`] (the instance environment its instantiation passed);
/// `cat` and `msg` are NUL-terminated strings (as the glue passes them).
pub unsafe extern "C" fn logger(env: fmi3InstanceEnvironment, status: fmi3Status, cat: fmi3String, msg: fmi3String) {
    // SAFETY (test): `env` is the `Log` of the instance's `Fmu`, alive while the instance is.
    let log = unsafe { &*(env as *const Log) };
    // SAFETY (test): the glue passes NUL-terminated strings.
    let (c, m) = unsafe { (CStr::from_ptr(cat), CStr::from_ptr(msg)) };
    log.0.borrow_mut().push((status, c.to_string_lossy().into_owned(), m.to_string_lossy().into_owned()));
}

/// One instance of `M` and its log.
pub struct Fmu<M: Model> {
    pub c: fmi3Instance,
    pub log: Box<Log>,
    /// The FMU state [`Fmu::recover`] restores (taken by [`Fmu::checkpoint`]).
    saved: std::cell::Cell<fmi3FMUState>,
    _m: std::marker::PhantomData<M>,
}

pub const OK: fmi3Status = fmi3Status::fmi3OK;
pub const ERR: fmi3Status = fmi3Status::fmi3Error;

impl<M: Model> Fmu<M> {
    fn env(log: &Log) -> fmi3InstanceEnvironment {
        log as *const Log as *mut std::ffi::c_void
    }

    /// A Co-Simulation instance (`event_mode_used` as given), logging on.
    pub fn cs(event_mode_used: bool) -> Self {
        let log = Box::<Log>::default();
        let (name, tok) = (CString::new("inst").unwrap(), CString::new(token(M::info())).unwrap());
        let c = unsafe {
            g::instantiate_co_simulation::<M>(
                name.as_ptr(),
                tok.as_ptr(),
                null(),
                false,
                true,
                event_mode_used,
                false,
                null(),
                0,
                Self::env(&log),
                Some(logger),
                None,
            )
        };
        assert!(!c.is_null(), "instantiate: {}", log.all());
        Fmu { c, log, saved: std::cell::Cell::new(null_mut()), _m: std::marker::PhantomData }
    }

    /// A Model Exchange instance, logging on.
    pub fn me() -> Self {
        let log = Box::<Log>::default();
        let (name, tok) = (CString::new("inst").unwrap(), CString::new(token(M::info())).unwrap());
        let c = unsafe {
            g::instantiate_model_exchange::<M>(
                name.as_ptr(),
                tok.as_ptr(),
                null(),
                false,
                true,
                Self::env(&log),
                Some(logger),
            )
        };
        assert!(!c.is_null(), "instantiate: {}", log.all());
        Fmu { c, log, saved: std::cell::Cell::new(null_mut()), _m: std::marker::PhantomData }
    }

    pub fn state(&self) -> State {
        unsafe { g::instance::<M>(self.c) }.unwrap().state()
    }
    pub fn time(&self) -> f64 {
        unsafe { g::instance::<M>(self.c) }.unwrap().core().time
    }
    pub fn init(&self, start: f64) {
        assert_eq!(unsafe { g::enter_initialization_mode::<M>(self.c, false, 0.0, start, false, 0.0) }, OK);
        assert_eq!(unsafe { g::exit_initialization_mode::<M>(self.c) }, OK, "{}", self.log.all());
    }
    pub fn get(&self, vr: u32) -> (fmi3Status, f64) {
        let mut v = f64::NAN;
        let r = unsafe { g::get_float64::<M>(self.c, &vr, 1, &mut v, 1) };
        (r, v)
    }
    pub fn set(&self, vr: u32, x: f64) -> fmi3Status {
        unsafe { g::set_float64::<M>(self.c, &vr, 1, &x, 1) }
    }
    pub fn set_bool(&self, vr: u32, b: bool) -> fmi3Status {
        unsafe { g::set_boolean::<M>(self.c, &vr, 1, &b, 1) }
    }
    /// DoStep with all out-values: (status, eventHandlingNeeded, terminate, earlyReturn, lastSuccessfulTime).
    pub fn step(&self, t: f64, h: f64) -> (fmi3Status, bool, bool, bool, f64) {
        let (mut e, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        let r = unsafe { g::do_step::<M>(self.c, t, h, false, &mut e, &mut term, &mut early, &mut last) };
        (r, e, term, early, last)
    }
    pub fn get_state(&self) -> fmi3FMUState {
        let mut s = null_mut();
        assert_eq!(unsafe { g::get_fmu_state::<M>(self.c, &mut s) }, OK, "{}", self.log.last());
        s
    }
    pub fn serialize(&self, s: fmi3FMUState) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { g::serialized_fmu_state_size::<M>(self.c, s, &mut n) }, OK);
        let mut b = vec![0u8; n];
        assert_eq!(unsafe { g::serialize_fmu_state::<M>(self.c, s, b.as_mut_ptr(), n) }, OK);
        b
    }
    pub fn deserialize(&self, b: &[u8]) -> (fmi3Status, fmi3FMUState) {
        let mut s = null_mut();
        let r = unsafe { g::deserialize_fmu_state::<M>(self.c, b.as_ptr(), b.len(), &mut s) };
        (r, s)
    }
    pub fn free_state(&self, mut s: fmi3FMUState) {
        assert_eq!(unsafe { g::free_fmu_state::<M>(self.c, &mut s) }, OK);
    }
    /// Saves the current FMU state for [`Fmu::recover`].
    pub fn checkpoint(&self) {
        let s = self.get_state();
        let old = self.saved.replace(s);
        if !old.is_null() {
            self.free_state(old);
        }
    }
    /// After an fmi3Error (the instance is terminated, FMI 3.0.2 section 2.3.1): back to the
    /// checkpoint by fmi3SetFMUState; the restore's own log lines are dropped, so that
    /// `log.last()` is still the error's message.
    pub fn recover(&self) {
        assert_eq!(self.state(), State::Terminated, "{}", self.log.last());
        let n = self.log.len();
        assert_eq!(unsafe { g::set_fmu_state::<M>(self.c, self.saved.get()) }, OK, "{}", self.log.last());
        self.log.0.borrow_mut().truncate(n);
    }
    /// The last logged message contains `what`.
    pub fn logged(&self, what: &str) -> bool {
        self.log.0.borrow().iter().any(|e| e.2.contains(what))
    }
}

impl<M: Model> Drop for Fmu<M> {
    fn drop(&mut self) {
        let saved = self.saved.get();
        if !saved.is_null() {
            self.free_state(saved);
        }
        unsafe { g::free_instance::<M>(self.c) };
    }
}
