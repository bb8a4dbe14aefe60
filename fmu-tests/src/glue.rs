//! A generic harness that drives lv-fmi2's public glue functions for any `Model` with the
//! recording logger, the XML validation through fmpy, and the reference integrator scheme the
//! FMUs use inside a step.

use lv_fmi2::glue as g;
use lv_fmi2::types::*;
use lv_fmu_core::lv_model_description::{check, check3, to_xml, to_xml3, token, ModelInfo};
use lv_fmu_core::Model;
use lv_reference::integrate::{Dopri5, Tolerances};
use std::ffi::CString;
use std::marker::PhantomData;

pub use crate::log::{callbacks, logger, Entry, Log};

pub use lv_fmi2::types::fmi2Status::{fmi2Error as ERROR, fmi2OK as OK};

/// One instance of model `M` behind the generic glue.
pub struct Fmu<M: Model> {
    pub c: fmi2Component,
    pub log: Box<Log>,
    _m: PhantomData<M>,
}

impl<M: Model> Fmu<M> {
    pub fn new() -> Self {
        Self::new_as(fmi2Type::fmi2CoSimulation)
    }

    /// An instance of `ty` (fmi2CoSimulation or fmi2ModelExchange).
    pub fn new_as(ty: fmi2Type) -> Self {
        let log = Box::<Log>::default();
        let cb = callbacks(&log);
        let guid = CString::new(token(M::info())).unwrap();
        let c = unsafe {
            g::instantiate::<M>(c"test".as_ptr(), ty, guid.as_ptr(), std::ptr::null(), &cb, fmi2False, fmi2False)
        };
        assert!(!c.is_null(), "instantiate failed: {:?}", log.0.lock().unwrap());
        Fmu { c, log, _m: PhantomData }
    }

    pub fn vr(name: &str) -> u32 {
        M::info().var_by_name(name).unwrap_or_else(|| panic!("no variable {name}")).vr
    }

    pub fn last_error(&self) -> String {
        self.log.0.lock().unwrap().iter().rev().find(|e| e.status >= 3).map(|e| e.message.clone()).unwrap_or_default()
    }

    /// The step named by the last error's "the longest step certified there is H s" (the step
    /// rule's refusal of lv_backstepping); panics when the error does not name one.
    pub fn longest_certified_step(&self) -> f64 {
        let e = self.last_error();
        e.split("the longest step certified there is ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|x| x.parse().ok())
            .unwrap_or_else(|| panic!("no longest certified step in {e}"))
    }

    pub fn assert_error(&self, needles: &[&str]) {
        let m = self.last_error();
        for n in needles {
            assert!(m.contains(n), "last error {m:?} does not contain {n:?}");
        }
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
    /// setup + enter + exit, asserting OK.
    pub fn init(&self, start: f64, stop: Option<f64>) {
        assert_eq!(self.setup(start, stop), OK, "{}", self.last_error());
        assert_eq!(self.enter_init(), OK, "{}", self.last_error());
        assert_eq!(self.exit_init(), OK, "{}", self.last_error());
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { g::do_step::<M>(self.c, t, h, fmi2False) }
    }
    pub fn set(&self, name: &str, x: f64) -> fmi2Status {
        let vr = Self::vr(name);
        unsafe { g::set_real::<M>(self.c, &vr, 1, &x) }
    }
    pub fn set_ok(&self, name: &str, x: f64) {
        assert_eq!(self.set(name, x), OK, "set {name} = {x}: {}", self.last_error());
    }
    pub fn set_int(&self, name: &str, x: i32) -> fmi2Status {
        let vr = Self::vr(name);
        unsafe { g::set_integer::<M>(self.c, &vr, 1, &x) }
    }
    pub fn get(&self, name: &str) -> (fmi2Status, f64) {
        let vr = Self::vr(name);
        let mut x = f64::NAN;
        let s = unsafe { g::get_real::<M>(self.c, &vr, 1, &mut x) };
        (s, x)
    }
    pub fn real(&self, name: &str) -> f64 {
        let (s, x) = self.get(name);
        assert_eq!(s, OK, "get {name}: {}", self.last_error());
        x
    }
    pub fn int(&self, name: &str) -> i32 {
        let vr = Self::vr(name);
        let mut x = -7;
        assert_eq!(unsafe { g::get_integer::<M>(self.c, &vr, 1, &mut x) }, OK, "{}", self.last_error());
        x
    }
    /// All Real variables, in table order (bits compared by the bit-for-bit tests).
    pub fn all_reals(&self) -> Vec<u64> {
        M::info()
            .variables
            .iter()
            .filter(|v| v.ty == lv_fmu_core::lv_model_description::VarType::Real)
            .map(|v| self.real(v.name).to_bits())
            .collect()
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { g::get_fmu_state::<M>(self.c, &mut st) }, OK, "{}", self.last_error());
        st
    }
    pub fn set_state(&self, st: fmi2FMUstate) -> fmi2Status {
        unsafe { g::set_fmu_state::<M>(self.c, st) }
    }
    pub fn free_state(&self, mut st: fmi2FMUstate) {
        assert_eq!(unsafe { g::free_fmu_state::<M>(self.c, &mut st) }, OK);
    }
    pub fn serialize(&self, st: fmi2FMUstate) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(unsafe { g::serialized_fmu_state_size::<M>(self.c, st, &mut n) }, OK);
        let mut buf = vec![0u8; n];
        assert_eq!(unsafe { g::serialize_fmu_state::<M>(self.c, st, buf.as_mut_ptr() as *mut fmi2Byte, n) }, OK);
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> fmi2FMUstate {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        let r =
            unsafe { g::de_serialize_fmu_state::<M>(self.c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut st) };
        assert_eq!(r, OK, "{}", self.last_error());
        st
    }
}

impl<M: Model> Default for Fmu<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Model> Drop for Fmu<M> {
    fn drop(&mut self) {
        unsafe { g::free_instance::<M>(self.c) };
    }
}

/// `check(info)` is empty and the XML passes `modelDescription/tests/validate_xml.py` (fmpy);
/// prints SKIPPED (and passes) only when python3 or fmpy is not available.
pub fn check_and_validate_xml(info: &ModelInfo) {
    let problems = check(info);
    assert!(problems.is_empty(), "{problems:#?}");
    let xml = to_xml(info, "2024-01-01T00:00:00Z");
    assert!(xml.contains(&token(info)));
    validate_with_fmpy(info, "xml", &xml);
}

/// The FMI 3.0 counterpart of [`check_and_validate_xml`]: `check3(info)` is empty and the
/// `to_xml3` XML passes `validate_xml.py` (fmpy, FMI 3.0 XSD and rules), with the same policy
/// (SKIPPED only when python3 or fmpy is not available).
pub fn check_and_validate_xml3(info: &ModelInfo) {
    let problems = check3(info);
    assert!(problems.is_empty(), "{problems:#?}");
    let xml = to_xml3(info, "2024-01-01T00:00:00Z");
    assert!(xml.contains(&format!("instantiationToken=\"{}\"", token(info))));
    validate_with_fmpy(info, "xml3", &xml);
}

fn validate_with_fmpy(info: &ModelInfo, what: &str, xml: &str) {
    let dir = std::env::temp_dir().join(format!("lv-fmu-{what}-{}-{}", info.model_identifier, std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("modelDescription.xml");
    std::fs::write(&file, xml).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../modelDescription/tests/validate_xml.py");
    match std::process::Command::new("python3").arg(script).arg(&file).output() {
        Err(e) => println!("SKIPPED: python3 not available ({e}); the XML was not validated by fmpy"),
        Ok(out) => {
            let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            match out.status.code() {
                Some(0) => println!("{text}"),
                Some(2) if text.contains("SKIPPED") => println!("{text}"),
                _ => panic!("validate_xml.py failed for {}:\n{text}", file.display()),
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The FMUs' integrator scheme: Dormand–Prince at the FMU's tolerances; `simulate_sampled`
/// restarts it at every communication step, as each `doStep` starts a fresh one seeded with the
/// last proposed step size.
pub fn fresh_dopri5(rtol: f64, atol: f64) -> Dopri5 {
    Dopri5::new(Tolerances { rtol, atol, h_max: 0.0, h_init: 0.0, max_steps: 10_000_000 })
}
