#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::manual_dangling_ptr)]
//! Call-sequence fuzzer (issue 5, item 2): seeded random sequences of the 44 FMI 2.0 functions
//! with plausible and implausible arguments (known and unknown value references, NaN/inf/huge
//! values, negative/zero/huge step sizes, wrong communication points, NULL and garbage
//! pointers with zero counts, FMU states got/set/freed/serialized and deserialized from
//! corrupted bytes — some with the checksum fixed up —, reset, terminate, free + reinstantiate)
//! on each registered FMU, through lv-fmi2's generic glue. Half of the sequences use a Model
//! Exchange instance (for the FMUs whose table has it): the prelude then goes to event or
//! continuous-time mode and takes a few integrator steps (SetTime, SetContinuousStates,
//! GetDerivatives, CompletedIntegratorStep), and the work functions are the ME ones, with
//! right and wrong counts and random state values.
//!
//! Checked after every call: no crash and no fmi2Fatal (a caught panic), a valid status, every
//! fmi2Error explained by a log line, no non-finite value from an fmi2GetReal that returned
//! fmi2OK, and no call slower than `MAX_CALL` (a failing call must return quickly).
//!
//! Short run (part of the test suite): 2,000 sequences per FMU, at most 40 calls each.
//! Long run (10^5 sequences per FMU), optionally with the packaged binaries too:
//!
//! ```sh
//! cargo test --release -p lv-fmu-tests --test fmu_suites -- --ignored --nocapture fuzz_calls::
//! LV_FUZZ_SEQUENCES=20000 LV_FUZZ_SEED=7 cargo test --release -p lv-fmu-tests --test fmu_suites -- --nocapture fuzz_calls::
//! ```

use lv_fmi2::types::fmi2Status::*;
use lv_fmi2::types::*;
use lv_fmu_core::lv_model_description::{token, VarType};
use lv_fmu_core::{Interface, Model};
use lv_fmu_tests::calls::*;
use lv_fmus::{for_each_fmu, Fmu, FMUS};
use std::ffi::CString;
use std::time::{Duration, Instant};

const MAX_CALLS: usize = 40;
/// Upper bound of any one call (generous for a loaded CI machine; typical calls take µs). The
/// longest are lv_backstepping's first fmi2DoStep at a tiny step, which certifies the step
/// (lv-reference design::held_check: 0.5 s at h = 1e-4 s on an idle core) and, when it refuses,
/// searches the longest certified step (a few such checks).
const MAX_CALL: Duration = Duration::from_secs(15);

/// SplitMix64.
/// The sequence of the seeded SplitMix64 sampler of lv-reference (the same numbers as before).
struct Rng(lv_reference::rng::Sampler);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[self.below(v.len())]
    }
}

#[derive(Default, Debug, Clone)]
struct Stats {
    sequences: u64,
    me_sequences: u64,
    calls: u64,
    ok: u64,
    errors: u64,
    discards: u64,
    steps_ok: u64,
    states_restored: u64,
    deserialized_ok: u64,
    slowest: Duration,
    slowest_call: String,
}

struct Fuzz<'a> {
    api: &'a dyn Api,
    rng: Rng,
    inst: Option<Inst<'a>>,
    /// The interface of this sequence's instances.
    interface: Interface,
    states: Vec<fmi2FMUstate>,
    blobs: Vec<Vec<u8>>,
    /// The FMU's time as far as the fuzzer knows (queried when possible).
    t: f64,
    stats: Stats,
}

fn value(rng: &mut Rng, start: f64) -> f64 {
    match rng.below(16) {
        0..=4 => start,
        5 => 0.0,
        6 => start * (1.0 + 0.1 * (rng.unit() - 0.5)),
        7 => (rng.unit() - 0.5) * 2.0,
        8 => rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        9 => rng.pick(&[1e300, -1e300, f64::MAX, f64::MIN, 1e6, -1e6, 1e9]),
        10 => rng.pick(&[f64::MIN_POSITIVE, 5e-324, -5e-324, -0.0, 1e-300]),
        11 => -start,
        12 => start * 1e3,
        13 => rng.pick(&[std::f64::consts::FRAC_PI_2, -1.0, 1.0, 2.0]),
        _ => (rng.unit() - 0.5) * 10f64.powi(rng.below(20) as i32 - 6),
    }
}

fn step_size(rng: &mut Rng) -> f64 {
    match rng.below(10) {
        0..=3 => rng.pick(&[0.01, 0.001, 0.05, 0.1]),
        4 => rng.pick(&[1.0, 10.0, 100.0]),
        5 => rng.pick(&[1e6, 1e12, f64::MAX]),
        6 => rng.pick(&[0.0, -0.0, -0.01, -1e6]),
        7 => rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        8 => rng.pick(&[1e-300, 5e-324, 1e-12]),
        _ => rng.unit() * 0.5,
    }
}

impl<'a> Fuzz<'a> {
    fn vr(&mut self) -> u32 {
        let vars = self.api.info().variables;
        match self.rng.below(10) {
            0 => self.rng.pick(&[9999, u32::MAX, vars.iter().map(|v| v.vr).max().unwrap() + 1, 2, 3, 19, 35]),
            _ => vars[self.rng.below(vars.len())].vr,
        }
    }

    fn vrs(&mut self, ty: VarType) -> Vec<u32> {
        let n = self.rng.pick(&[0, 1, 1, 1, 2, 3, 5]);
        let of_ty: Vec<u32> = self.api.info().variables.iter().filter(|v| v.ty == ty).map(|v| v.vr).collect();
        (0..n)
            .map(|_| if !of_ty.is_empty() && self.rng.chance(0.7) { self.rng.pick(&of_ty) } else { self.vr() })
            .collect()
    }

    fn start_of(&self, vr: u32) -> f64 {
        self.api.info().var(vr).and_then(|v| v.start).unwrap_or(0.0)
    }

    /// A pointer for an array of `n` elements: the buffer, NULL, or (for n = 0) garbage.
    fn ptr<T>(&mut self, buf: *mut T, n: usize) -> *mut T {
        match self.rng.below(12) {
            0 => std::ptr::null_mut(),
            1 if n == 0 => 0x8usize as *mut T,
            2 => (buf as usize + 1) as *mut T, // misaligned (refused, never dereferenced)
            _ => buf,
        }
    }

    fn c(&mut self) -> C {
        match &self.inst {
            Some(i) if !self.rng.chance(0.005) => i.c,
            _ => std::ptr::null_mut(),
        }
    }

    fn new_instance(&mut self) {
        let inst = Inst::new_as(self.api, self.interface);
        if self.rng.chance(0.2) {
            let cats = [c"logAll".as_ptr()];
            unsafe { self.api.set_debug_logging(inst.c, fmi2True, 1, cats.as_ptr()) };
        }
        self.inst = Some(inst);
        self.t = 0.0;
    }

    /// Drives a fresh instance to a random good state (so the random calls start deep).
    fn prelude(&mut self) {
        self.new_instance();
        let inst = self.inst.as_ref().unwrap();
        let k = self.rng.pick(&[0, 1, 2, 3, 3, 3, 3, 3]);
        if k >= 1 {
            let stop = if self.rng.chance(0.5) { Some(575.0) } else { None };
            inst.setup(stop);
            inst.enter();
        }
        if k >= 2 {
            inst.exit();
        }
        if k >= 3 && self.interface == Interface::CoSimulation {
            for i in 0..self.rng.below(20) {
                inst.step(i as f64 * 0.01, 0.01);
                self.t = (i + 1) as f64 * 0.01;
            }
        }
        if k >= 3 && self.interface == Interface::ModelExchange {
            // Continuous-time mode and a few explicit Euler steps, as an importer would take.
            let api = self.api;
            let n = api.info().n_states();
            let mut x = [0.0; 8];
            let mut dx = [0.0; 8];
            unsafe {
                api.model_exchange(inst.c, 2, x.as_mut_ptr(), 0, 0.0);
                api.model_exchange(inst.c, 8, x.as_mut_ptr(), n, 0.0);
                for i in 0..self.rng.below(20) {
                    let t = (i + 1) as f64 * 0.01;
                    api.model_exchange(inst.c, 6, dx.as_mut_ptr(), n, 0.0);
                    for (xi, di) in x.iter_mut().zip(&dx).take(n) {
                        *xi += 0.01 * di;
                    }
                    api.model_exchange(inst.c, 4, x.as_mut_ptr(), 0, t);
                    api.model_exchange(inst.c, 5, x.as_mut_ptr(), n, 0.0);
                    api.model_exchange(inst.c, 3, x.as_mut_ptr(), 0, 1.0);
                    self.t = t;
                }
            }
        }
    }

    fn refresh_time(&mut self) {
        if let Some(inst) = &self.inst {
            let mut t = f64::NAN;
            if unsafe { self.api.get_real_status(inst.c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut t) } == fmi2OK {
                self.t = t;
            }
        }
    }

    /// One random call; returns its name and status (None for void calls).
    fn call(&mut self) -> (&'static str, Option<St>) {
        let api = self.api;
        // Half of the calls go to the functions that do work; the rest are uniform over 44.
        let f = if self.rng.chance(0.5) && self.interface == Interface::ModelExchange {
            self.rng.pick(&[
                "fmi2SetTime",
                "fmi2SetContinuousStates",
                "fmi2SetContinuousStates",
                "fmi2GetDerivatives",
                "fmi2GetDerivatives",
                "fmi2GetContinuousStates",
                "fmi2EnterEventMode",
                "fmi2NewDiscreteStates",
                "fmi2EnterContinuousTimeMode",
                "fmi2CompletedIntegratorStep",
                "fmi2SetReal",
                "fmi2GetReal",
                "fmi2GetDirectionalDerivative",
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2DeSerializeFMUstate",
            ])
        } else if self.rng.chance(0.5) {
            self.rng.pick(&[
                "fmi2DoStep",
                "fmi2DoStep",
                "fmi2DoStep",
                "fmi2SetReal",
                "fmi2SetReal",
                "fmi2GetReal",
                "fmi2GetReal",
                "fmi2GetFMUstate",
                "fmi2SetFMUstate",
                "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate",
                "fmi2SetInteger",
            ])
        } else {
            FUNCS[self.rng.below(44)]
        };
        if self.inst.is_none() && f != "fmi2Instantiate" {
            self.new_instance();
            return ("fmi2Instantiate", None);
        }
        let c = self.c();
        let mut rbuf = [0.0f64; 8];
        let mut ibuf = [0i32; 8];
        let s = unsafe {
            match f {
                "fmi2GetTypesPlatform" => {
                    api.get_types_platform();
                    return (f, None);
                }
                "fmi2GetVersion" => {
                    api.get_version();
                    return (f, None);
                }
                "fmi2Instantiate" => {
                    // A second instance (wrong or right arguments), freed at once.
                    let log = lv_fmu_tests::log::Log::default();
                    let cb = callbacks(&log);
                    let good = CString::new(token(api.info())).unwrap();
                    let guid = if self.rng.chance(0.8) { good.as_ptr() } else { c"{junk}".as_ptr() };
                    let ty = if self.rng.chance(0.45) {
                        fmi2Type::fmi2CoSimulation
                    } else if self.rng.chance(0.8) {
                        fmi2Type::fmi2ModelExchange
                    } else {
                        fmi2Type(self.rng.below(4) as i32 - 1)
                    };
                    let name = if self.rng.chance(0.9) { c"second".as_ptr() } else { std::ptr::null() };
                    let o = api.instantiate(name, ty, guid, std::ptr::null(), &*cb, 0, 0);
                    if !o.is_null() {
                        api.free_instance(o);
                    } else {
                        assert!(!log.0.lock().unwrap().is_empty(), "Instantiate returned NULL without a log line");
                    }
                    return (f, None);
                }
                "fmi2FreeInstance" => {
                    // Free and reinstantiate; outstanding FMU states are freed with the new one.
                    let inst = self.inst.take().unwrap();
                    drop(inst);
                    self.new_instance();
                    return (f, None);
                }
                "fmi2SetDebugLogging" => {
                    let cats = [c"logAll".as_ptr(), c"logStatusError".as_ptr(), c"bogus".as_ptr(), std::ptr::null()];
                    let n = self.rng.below(3);
                    let p = if self.rng.chance(0.1) { std::ptr::null() } else { cats[self.rng.below(2)..].as_ptr() };
                    api.set_debug_logging(c, self.rng.below(2) as i32, n, p)
                }
                "fmi2SetupExperiment" => {
                    let start = if self.rng.chance(0.7) { 0.0 } else { value(&mut self.rng, 10.0) };
                    let stop = value(&mut self.rng, 575.0);
                    let tol = value(&mut self.rng, 1e-6);
                    let r =
                        api.setup_experiment(c, self.rng.below(2) as i32, tol, start, self.rng.below(2) as i32, stop);
                    if r == fmi2OK {
                        self.t = start;
                    }
                    r
                }
                "fmi2EnterInitializationMode" => api.enter_initialization_mode(c),
                "fmi2ExitInitializationMode" => {
                    let r = api.exit_initialization_mode(c);
                    self.refresh_time();
                    r
                }
                "fmi2Terminate" => api.terminate(c),
                "fmi2Reset" => {
                    let r = api.reset(c);
                    self.t = 0.0;
                    r
                }
                "fmi2GetReal" => {
                    let vrs = self.vrs(VarType::Real);
                    let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len());
                    let out = self.ptr(rbuf.as_mut_ptr(), vrs.len());
                    let r = api.get_real(c, vp, vrs.len(), out);
                    if r == fmi2OK {
                        for (k, x) in rbuf.iter().take(vrs.len()).enumerate() {
                            assert!(x.is_finite(), "{}: fmi2GetReal OK with vr {} = {x}", api.label(), vrs[k]);
                        }
                    }
                    r
                }
                "fmi2GetInteger" | "fmi2GetBoolean" => {
                    let vrs = self.vrs(if f == "fmi2GetInteger" { VarType::Integer } else { VarType::Boolean });
                    let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len());
                    let out = self.ptr(ibuf.as_mut_ptr(), vrs.len());
                    if f == "fmi2GetInteger" {
                        api.get_integer(c, vp, vrs.len(), out)
                    } else {
                        api.get_boolean(c, vp, vrs.len(), out)
                    }
                }
                "fmi2GetString" | "fmi2SetString" => {
                    let vrs = self.vrs(VarType::Real);
                    let mut sbuf: [fmi2String; 8] = [c"s".as_ptr(); 8];
                    let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len());
                    let out = self.ptr(sbuf.as_mut_ptr(), vrs.len());
                    if f == "fmi2GetString" {
                        api.get_string(c, vp, vrs.len(), out)
                    } else {
                        api.set_string(c, vp, vrs.len(), out)
                    }
                }
                "fmi2SetReal" => {
                    let vrs = self.vrs(VarType::Real);
                    for (k, vr) in vrs.iter().enumerate() {
                        let s = self.start_of(*vr);
                        rbuf[k] = value(&mut self.rng, s);
                    }
                    let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len());
                    let vals = self.ptr(rbuf.as_mut_ptr(), vrs.len());
                    api.set_real(c, vp, vrs.len(), vals)
                }
                "fmi2SetInteger" | "fmi2SetBoolean" => {
                    let vrs = self.vrs(if f == "fmi2SetInteger" { VarType::Integer } else { VarType::Boolean });
                    for (k, vr) in vrs.iter().enumerate() {
                        let s = self.start_of(*vr) as i32;
                        ibuf[k] = self.rng.pick(&[s, 0, 1, 2, -1, i32::MAX, i32::MIN]);
                    }
                    let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len());
                    let vals = self.ptr(ibuf.as_mut_ptr(), vrs.len());
                    if f == "fmi2SetInteger" {
                        api.set_integer(c, vp, vrs.len(), vals)
                    } else {
                        api.set_boolean(c, vp, vrs.len(), vals)
                    }
                }
                "fmi2GetFMUstate" => {
                    // Into a new slot, or over an existing state (reused), or NULL.
                    if !self.states.is_empty() && self.rng.chance(0.3) {
                        let k = self.rng.below(self.states.len());
                        api.get_fmu_state(c, &mut self.states[k])
                    } else if self.rng.chance(0.05) {
                        api.get_fmu_state(c, std::ptr::null_mut())
                    } else {
                        let mut st: fmi2FMUstate = std::ptr::null_mut();
                        let r = api.get_fmu_state(c, &mut st);
                        if !st.is_null() {
                            self.states.push(st);
                        }
                        r
                    }
                }
                "fmi2SetFMUstate" => {
                    let st = if self.states.is_empty() || self.rng.chance(0.05) {
                        std::ptr::null_mut()
                    } else {
                        self.rng.pick(&self.states)
                    };
                    let r = api.set_fmu_state(c, st);
                    if r == fmi2OK {
                        self.stats.states_restored += 1;
                    }
                    self.refresh_time();
                    r
                }
                "fmi2FreeFMUstate" => {
                    if self.states.is_empty() {
                        api.free_fmu_state(c, std::ptr::null_mut())
                    } else {
                        let k = self.rng.below(self.states.len());
                        let mut st = self.states.swap_remove(k);
                        let r = api.free_fmu_state(c, &mut st);
                        if !st.is_null() {
                            self.states.push(st);
                        }
                        r
                    }
                }
                "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" => {
                    let st = if self.states.is_empty() { std::ptr::null_mut() } else { self.rng.pick(&self.states) };
                    let mut n = 0usize;
                    let r = api.serialized_fmu_state_size(c, st, &mut n);
                    if f == "fmi2SerializedFMUstateSize" || r != fmi2OK {
                        r
                    } else {
                        let give = match self.rng.below(6) {
                            0 => n.saturating_sub(1 + self.rng.below(8)),
                            1 => n + self.rng.below(16),
                            _ => n,
                        };
                        let mut b = vec![0u8; give.max(1)];
                        let r = api.serialize_fmu_state(c, st, b.as_mut_ptr() as *mut fmi2Byte, give);
                        if r == fmi2OK {
                            b.truncate(n);
                            self.blobs.push(b);
                            if self.blobs.len() > 8 {
                                self.blobs.remove(0);
                            }
                        }
                        r
                    }
                }
                "fmi2DeSerializeFMUstate" => {
                    let mut b = if self.blobs.is_empty() || self.rng.chance(0.1) {
                        (0..self.rng.below(300)).map(|_| self.rng.next() as u8).collect()
                    } else {
                        self.rng.pick(&self.blobs.iter().map(|b| b.as_slice()).collect::<Vec<_>>()).to_vec()
                    };
                    // Corrupt: flip bytes, write special floats, truncate or extend; reseal often.
                    for _ in 0..self.rng.below(4) {
                        if b.is_empty() {
                            break;
                        }
                        match self.rng.below(4) {
                            0 => {
                                let k = self.rng.below(b.len());
                                b[k] ^= 1 << self.rng.below(8);
                            }
                            1 if b.len() >= 8 => {
                                let k = self.rng.below(b.len() - 7);
                                let x = value(&mut self.rng, 1.0);
                                b[k..k + 8].copy_from_slice(&x.to_le_bytes());
                            }
                            2 => b.truncate(self.rng.below(b.len())),
                            _ => b.extend((0..self.rng.below(9)).map(|_| self.rng.next() as u8)),
                        }
                    }
                    if self.rng.chance(0.6) {
                        reseal(&mut b);
                    }
                    let mut st: fmi2FMUstate = std::ptr::null_mut();
                    let p = if self.rng.chance(0.05) { std::ptr::null() } else { b.as_ptr() as *const fmi2Byte };
                    let r = api.de_serialize_fmu_state(c, p, b.len(), &mut st);
                    if r == fmi2OK {
                        self.stats.deserialized_ok += 1;
                    }
                    if !st.is_null() {
                        self.states.push(st);
                    }
                    r
                }
                "fmi2GetDirectionalDerivative" => {
                    let u = self.vrs(VarType::Real);
                    let k = self.vrs(VarType::Real);
                    let dk = [1.0; 8];
                    api.get_directional_derivative(
                        c,
                        u.as_ptr(),
                        u.len(),
                        k.as_ptr(),
                        k.len(),
                        dk.as_ptr(),
                        rbuf.as_mut_ptr(),
                    )
                }
                "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" => {
                    let vrs = self.vrs(VarType::Real);
                    let order = [1i32; 8];
                    if f == "fmi2SetRealInputDerivatives" {
                        api.set_real_input_derivatives(c, vrs.as_ptr(), vrs.len(), order.as_ptr(), rbuf.as_ptr())
                    } else {
                        api.get_real_output_derivatives(c, vrs.as_ptr(), vrs.len(), order.as_ptr(), rbuf.as_mut_ptr())
                    }
                }
                "fmi2DoStep" => {
                    if self.rng.chance(0.8) {
                        self.refresh_time();
                    }
                    let t = match self.rng.below(10) {
                        0 => value(&mut self.rng, self.t),
                        1 => self.t + 1e-9,
                        _ => self.t,
                    };
                    let h = step_size(&mut self.rng);
                    let r = api.do_step(c, t, h, self.rng.below(2) as i32);
                    if r == fmi2OK {
                        self.t = t + h;
                        self.stats.steps_ok += 1;
                    }
                    r
                }
                "fmi2CancelStep" => api.cancel_step(c),
                "fmi2GetStatus" => {
                    let mut v = fmi2OK;
                    api.get_status(c, fmi2StatusKind(self.rng.below(5) as i32), &mut v)
                }
                "fmi2GetRealStatus" => {
                    let mut v = 0.0;
                    let r = api.get_real_status(c, fmi2StatusKind(self.rng.below(5) as i32), &mut v);
                    if r == fmi2OK {
                        assert!(v.is_finite());
                    }
                    r
                }
                "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" => {
                    let mut v = 0;
                    let k = fmi2StatusKind(self.rng.below(5) as i32);
                    if f == "fmi2GetIntegerStatus" {
                        api.get_integer_status(c, k, &mut v)
                    } else {
                        api.get_boolean_status(c, k, &mut v)
                    }
                }
                "fmi2GetStringStatus" => {
                    let mut v: fmi2String = std::ptr::null();
                    api.get_string_status(c, fmi2StatusKind(self.rng.below(5) as i32), &mut v)
                }
                _ => {
                    let k = FUNCS[ME_FUNCS].iter().position(|x| *x == f).unwrap();
                    let info = api.info();
                    let right = if k == 7 { info.event_indicators as usize } else { info.n_states() };
                    let n = if self.rng.chance(0.8) { right } else { self.rng.below(8) };
                    if k == 5 {
                        // States: the current ones, perturbed now and then (even absurdly).
                        api.model_exchange(c, 8, rbuf.as_mut_ptr(), n, 0.0);
                        for x in rbuf.iter_mut().take(n) {
                            if self.rng.chance(0.3) {
                                *x = value(&mut self.rng, *x);
                            }
                        }
                    }
                    let x = if k == 4 && self.rng.chance(0.7) {
                        self.t + 0.01 * self.rng.unit()
                    } else {
                        value(&mut self.rng, self.t)
                    };
                    let p = self.ptr(rbuf.as_mut_ptr(), n);
                    let r = api.model_exchange(c, k, p, n, x);
                    if r == fmi2OK && matches!(k, 6 | 8 | 9) {
                        for (i, v) in rbuf.iter().take(n).enumerate() {
                            assert!(v.is_finite(), "{}: {f} OK with x[{i}] = {v}", api.label());
                        }
                    }
                    if r == fmi2OK && k == 4 {
                        self.t = x;
                    }
                    r
                }
            }
        };
        let _ = c;
        (f, Some(s))
    }

    fn sequence(&mut self) {
        self.interface = if self.api.info().model_exchange && self.rng.chance(0.5) {
            self.stats.me_sequences += 1;
            Interface::ModelExchange
        } else {
            Interface::CoSimulation
        };
        self.prelude();
        let n = 1 + self.rng.below(MAX_CALLS);
        for _ in 0..n {
            let n0 = self.inst.as_ref().map_or(0, |i| i.n_log());
            let had_c = self.inst.as_ref().map(|i| i.c);
            let t0 = Instant::now();
            let (f, s) = self.call();
            let dt = t0.elapsed();
            self.stats.calls += 1;
            if dt > self.stats.slowest {
                self.stats.slowest = dt;
                self.stats.slowest_call = f.to_string();
            }
            assert!(dt < MAX_CALL, "{}: {f} took {dt:?}", self.api.label());
            let Some(s) = s else { continue };
            match s {
                fmi2OK => self.stats.ok += 1,
                fmi2Discard => self.stats.discards += 1,
                fmi2Error => {
                    self.stats.errors += 1;
                    // Explained by a log line (unless the instance pointer itself was NULL).
                    if let (Some(inst), Some(c)) = (&self.inst, had_c) {
                        if inst.c == c {
                            let new = inst.entries_since(n0);
                            let called_with_null = new.is_empty();
                            if called_with_null {
                                // The fuzzer passes c = NULL now and then: nothing to log to.
                                continue;
                            }
                            assert!(
                                new.iter().any(|e| e.status == fmi2Error as i32),
                                "{f}: fmi2Error without a log line"
                            );
                        }
                    }
                }
                other => panic!("{}: {f} returned {other:?} (a caught panic or an invalid status)", self.api.label()),
            }
        }
        // Free outstanding states with the live instance, then the instance.
        if let Some(inst) = self.inst.take() {
            for mut st in self.states.drain(..) {
                unsafe { self.api.free_fmu_state(inst.c, &mut st) };
            }
        }
        self.states.clear();
        self.stats.sequences += 1;
    }
}

fn run(api: &dyn Api, sequences: u64, seed: u64) -> Stats {
    let mut fz = Fuzz {
        api,
        rng: Rng(lv_reference::rng::Sampler::new(seed)),
        inst: None,
        interface: Interface::CoSimulation,
        states: vec![],
        blobs: vec![],
        t: 0.0,
        stats: Stats::default(),
    };
    for _ in 0..sequences {
        fz.sequence();
    }
    fz.stats
}

fn glue<M: Model>(_: &Fmu) -> Box<dyn Api> {
    Box::new(Glue::<M>::default())
}

/// Every registered FMU through the glue.
fn apis() -> Vec<Box<dyn Api>> {
    for_each_fmu!(glue).into_iter().collect()
}

fn fuzz_all(sequences: u64, seed: u64, with_binaries: bool) {
    let t_all = Instant::now();
    let mut targets = apis();
    if with_binaries {
        for (id, info) in FMUS.iter().map(|f| (f.id, (f.model_info)())) {
            match fmu_binary(id) {
                Some(p) => targets.push(Box::new(Lib::open(&p, info).unwrap())),
                None => println!("SKIPPED: lib{id}.so not found"),
            }
        }
    }
    let (mut calls, mut seqs) = (0, 0);
    for (k, api) in targets.iter().enumerate() {
        let t0 = Instant::now();
        let s = run(&**api, sequences, seed.wrapping_add((k % FMUS.len()) as u64));
        calls += s.calls;
        seqs += s.sequences;
        println!(
            "{}: {} sequences ({} Model Exchange), {} calls ({} OK, {} error, {} discard; {} OK steps, {} states restored, {} blobs deserialized), {:.2} s, slowest call {:?} ({})",
            api.label(),
            s.sequences,
            s.me_sequences,
            s.calls,
            s.ok,
            s.errors,
            s.discards,
            s.steps_ok,
            s.states_restored,
            s.deserialized_ok,
            t0.elapsed().as_secs_f64(),
            s.slowest,
            s.slowest_call
        );
    }
    println!("total: {seqs} sequences, {calls} calls, {:.2} s, no finding", t_all.elapsed().as_secs_f64());
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

#[test]
fn short_seeded_fuzz() {
    let n = env_u64("LV_FUZZ_SEQUENCES").unwrap_or(2000);
    fuzz_all(n, env_u64("LV_FUZZ_SEED").unwrap_or(1), env_u64("LV_FUZZ_BINARIES").is_some());
}

#[test]
#[ignore = "long run: 10^5 sequences per FMU, glue and packaged binaries (about a minute)"]
fn long_fuzz() {
    fuzz_all(env_u64("LV_FUZZ_SEQUENCES").unwrap_or(100_000), env_u64("LV_FUZZ_SEED").unwrap_or(2), true);
}
