#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::manual_dangling_ptr)]
//! Call-sequence fuzzer of the 75 FMI 3.0 functions: seeded random sequences on each registered
//! FMU through lv-fmi3's glue (and, with `LV_FUZZ_BINARIES=1` or in the long run, through each
//! packaged FMI 3.0 binary), on CS, CS+eventModeUsed and ME instances driven to a random state
//! first, with plausible and implausible arguments: known/unknown value references, wrong
//! nValues, NaN/inf/huge values, bad step sizes and communication points, NULL and misaligned
//! pointers (garbage ones with zero counts), FMU states got/set/freed/serialized and
//! deserialized from corrupted bytes, reset, terminate, free + reinstantiate.
//!
//! Checked after every call: no crash, a status of OK or Error only (no fmi3Fatal: a caught
//! panic), every fmi3Error explained by a log line (unless the instance pointer was NULL), no
//! non-finite value from a getter that returned OK, no call slower than 15 s. After every
//! fmi3Error of a live instance: the instance is in state terminated (FMI 3.0.2 section 2.3.1,
//! told by fmi3Terminate's refusal); six times in ten it is recovered there, by fmi3SetFMUState of
//! a state got earlier in the sequence or by fmi3Reset and a walk to a random state, and the
//! sequence goes on (the other calls in terminated are fuzzed as they come).
//!
//! Short run: 2,000 sequences per FMU, at most 40 calls each (`LV_FUZZ_SEQUENCES`,
//! `LV_FUZZ_SEED`); long run: `cargo test --release -p lv-fmu-tests --test fmu_suites -- --ignored fuzz_calls3::`.

use lv_fmi3::types::fmi3Status::*;
use lv_fmi3::types::*;
use lv_fmu_core::Model;
use lv_fmu_tests::calls::reseal;
use lv_fmu_tests::calls3::*;
use lv_fmus::{for_each_fmu, Fmu, FMUS};
use std::ptr::{null, null_mut};
use std::time::{Duration, Instant};

const MAX_CALLS: usize = 40;
const MAX_CALL: Duration = Duration::from_secs(15);

struct Rng(lv_reference::rng::Sampler);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0.next_u64()
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        ((self.next() >> 11) as f64 / (1u64 << 53) as f64) < p
    }
    fn pick<T: Copy>(&mut self, v: &[T]) -> T {
        v[self.below(v.len())]
    }
}

#[derive(Default, Debug)]
struct Stats {
    sequences: u64,
    calls: u64,
    ok: u64,
    errors: u64,
    steps_ok: u64,
    restored: u64,
    /// fmi3Errors after which the instance was checked to be terminated.
    terminated: u64,
    /// Recoveries from terminated: fmi3SetFMUState accepted, fmi3Reset + a walk to a state.
    recovered_by_state: u64,
    recovered_by_reset: u64,
}

fn value(rng: &mut Rng, start: f64) -> f64 {
    match rng.below(10) {
        0..=4 => start,
        5 => 0.0,
        6 => rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
        7 => rng.pick(&[1e300, -1e300, f64::MAX, 1e6, -1e6]),
        8 => -start,
        _ => start * 1.1 + 0.01,
    }
}

struct Fuzz<'a> {
    api: &'a dyn Api3,
    rng: Rng,
    inst: Option<Inst3<'a>>,
    kind: Kind,
    states: Vec<fmi3FMUState>,
    blobs: Vec<Vec<u8>>,
    t: f64,
    stats: Stats,
    /// The last call was given a NULL instance pointer.
    null_instance: bool,
}

impl<'a> Fuzz<'a> {
    /// After an fmi3Error: terminated (checked); now and then recovered from there.
    fn after_error(&mut self, f: &str) {
        let (api, inst) = (self.api, self.inst.as_ref().unwrap());
        inst.probe_terminated().unwrap_or_else(|e| panic!("{}: after {f}: {e}", api.label()));
        self.stats.terminated += 1;
        if !self.rng.chance(0.6) {
            return;
        }
        if !self.states.is_empty() && self.rng.chance(0.5) {
            // A state of this sequence (perhaps one taken in terminated, perhaps deserialized
            // from resealed garbage): accepted or refused, never a crash.
            let st = self.rng.pick(&self.states);
            let r = unsafe { api.set_fmu_state(inst.c, st) };
            self.stats.recovered_by_state += u64::from(r == fmi3OK);
        } else {
            assert_eq!(unsafe { api.reset(inst.c) }, fmi3OK, "{}: fmi3Reset in terminated", api.label());
            let states = self.kind.states();
            let s = states[self.rng.below(states.len())];
            self.t = enter_state3(inst, s);
            self.stats.recovered_by_reset += 1;
        }
    }

    fn vrs(&mut self) -> Vec<u32> {
        let vars = self.api.info().variables;
        let n = self.rng.pick(&[0, 1, 1, 2, 3]);
        (0..n)
            .map(|_| {
                if self.rng.chance(0.85) {
                    vars[self.rng.below(vars.len())].vr
                } else {
                    self.rng.pick(&[9999, u32::MAX])
                }
            })
            .collect()
    }
    /// The buffer, NULL, or misaligned (never dereferenced: refused), garbage when n = 0.
    fn ptr<T>(&mut self, buf: *mut T, n: usize) -> *mut T {
        match self.rng.below(14) {
            0 => null_mut(),
            1 if n == 0 => 0x8usize as *mut T,
            2 if std::mem::align_of::<T>() > 1 => (buf as usize + 1) as *mut T,
            _ => buf,
        }
    }
    fn count(&mut self, n: usize) -> usize {
        if self.rng.chance(0.9) {
            n
        } else {
            self.rng.below(5)
        }
    }
    fn new_instance(&mut self) {
        let inst = Inst3::new(self.api, self.kind);
        if self.rng.chance(0.2) {
            unsafe { self.api.set_debug_logging(inst.c, true, 0, null()) };
        }
        self.inst = Some(inst);
        self.t = 0.0;
    }
    fn prelude(&mut self) {
        self.kind = self.rng.pick(&Kind::ALL);
        self.new_instance();
        let states = self.kind.states();
        let s = states[self.rng.below(states.len())];
        self.t = enter_state3(self.inst.as_ref().unwrap(), s);
    }
    /// One random call: its name and status (None for calls without a status).
    fn call(&mut self) -> (&'static str, Option<St3>) {
        let api = self.api;
        let f = if self.rng.chance(0.4) {
            self.rng.pick(&[
                "fmi3DoStep",
                "fmi3DoStep",
                "fmi3SetFloat64",
                "fmi3GetFloat64",
                "fmi3GetFMUState",
                "fmi3SetFMUState",
                "fmi3DeserializeFMUState",
                "fmi3SetTime",
                "fmi3SetContinuousStates",
                "fmi3GetContinuousStateDerivatives",
            ])
        } else {
            FUNCS3[self.rng.below(75)]
        };
        let c = match &self.inst {
            Some(i) if !self.rng.chance(0.01) => i.c,
            _ => null_mut(),
        };
        self.null_instance = c.is_null();
        let info = api.info();
        let (nx, nz) = (info.n_states(), info.event_indicators as usize);
        let mut rb = [0.0f64; 8];
        let mut ib = [0i32; 8];
        let mut bb = [false; 8];
        let (mut b1, mut b2, mut b3, mut b4, mut b5, mut x) = (false, false, false, false, false, 0.0);
        let vrs = self.vrs();
        let nv = self.count(vrs.len());
        let vp = self.ptr(vrs.as_ptr() as *mut u32, vrs.len()) as *const u32;
        let s = unsafe {
            match f {
                "fmi3GetVersion" => return (f, None),
                "fmi3InstantiateModelExchange"
                | "fmi3InstantiateCoSimulation"
                | "fmi3InstantiateScheduledExecution" => {
                    let k = if f.contains("Exchange") { Kind::Me } else { Kind::CsEvents };
                    drop(Inst3::new(api, k));
                    return (f, None);
                }
                "fmi3FreeInstance" => {
                    let inst = self.inst.take().unwrap();
                    for mut st in self.states.drain(..) {
                        api.free_fmu_state(inst.c, &mut st);
                    }
                    drop(inst);
                    self.new_instance();
                    return (f, None);
                }
                "fmi3SetDebugLogging" => {
                    let cats = [c"logAll".as_ptr(), c"bogus".as_ptr()];
                    let n = self.rng.below(3);
                    let p = if self.rng.chance(0.2) { null() } else { cats.as_ptr() };
                    api.set_debug_logging(c, self.rng.chance(0.5), n, p)
                }
                "fmi3EnterInitializationMode" => {
                    let stop = value(&mut self.rng, 575.0);
                    api.enter_initialization_mode(c, self.rng.chance(0.5), 1e-6, 0.0, self.rng.chance(0.5), stop)
                }
                "fmi3ExitInitializationMode" => api.exit_initialization_mode(c),
                "fmi3EnterEventMode" => api.enter_event_mode(c),
                "fmi3Terminate" => api.terminate(c),
                "fmi3Reset" => {
                    self.t = 0.0;
                    api.reset(c)
                }
                "fmi3GetFloat64" => {
                    let out = self.ptr(rb.as_mut_ptr(), vrs.len());
                    let r = api.get_float64(c, vp, vrs.len(), out, nv);
                    if r == fmi3OK {
                        assert!(
                            rb[..vrs.len()].iter().all(|x| x.is_finite()),
                            "{}: GetFloat64 OK non-finite",
                            api.label()
                        );
                    }
                    r
                }
                "fmi3SetFloat64" => {
                    for (k, vr) in vrs.iter().enumerate() {
                        let st = info.var(*vr).and_then(|v| v.start).unwrap_or(0.0);
                        rb[k] = value(&mut self.rng, st);
                    }
                    let p = self.ptr(rb.as_mut_ptr(), vrs.len());
                    api.set_float64(c, vp, vrs.len(), p, nv)
                }
                "fmi3GetInt32" => api.get_int32(c, vp, vrs.len(), self.ptr(ib.as_mut_ptr(), vrs.len()), nv),
                "fmi3SetInt32" => api.set_int32(c, vp, vrs.len(), ib.as_ptr(), nv),
                "fmi3GetBoolean" => api.get_boolean(c, vp, vrs.len(), bb.as_mut_ptr(), nv),
                "fmi3SetBoolean" => api.set_boolean(c, vp, vrs.len(), bb.as_ptr(), nv),
                "fmi3GetFloat32" => api.get_float32(c, vp, vrs.len(), [0f32; 8].as_mut_ptr(), nv),
                "fmi3SetFloat32" => api.set_float32(c, vp, vrs.len(), [0f32; 8].as_ptr(), nv),
                "fmi3GetInt8" => api.get_int8(c, vp, vrs.len(), [0i8; 8].as_mut_ptr(), nv),
                "fmi3SetInt8" => api.set_int8(c, vp, vrs.len(), [0i8; 8].as_ptr(), nv),
                "fmi3GetUInt8" => api.get_uint8(c, vp, vrs.len(), [0u8; 8].as_mut_ptr(), nv),
                "fmi3SetUInt8" => api.set_uint8(c, vp, vrs.len(), [0u8; 8].as_ptr(), nv),
                "fmi3GetInt16" => api.get_int16(c, vp, vrs.len(), [0i16; 8].as_mut_ptr(), nv),
                "fmi3SetInt16" => api.set_int16(c, vp, vrs.len(), [0i16; 8].as_ptr(), nv),
                "fmi3GetUInt16" => api.get_uint16(c, vp, vrs.len(), [0u16; 8].as_mut_ptr(), nv),
                "fmi3SetUInt16" => api.set_uint16(c, vp, vrs.len(), [0u16; 8].as_ptr(), nv),
                "fmi3GetUInt32" => api.get_uint32(c, vp, vrs.len(), [0u32; 8].as_mut_ptr(), nv),
                "fmi3SetUInt32" => api.set_uint32(c, vp, vrs.len(), [0u32; 8].as_ptr(), nv),
                "fmi3GetInt64" => api.get_int64(c, vp, vrs.len(), [0i64; 8].as_mut_ptr(), nv),
                "fmi3SetInt64" => api.set_int64(c, vp, vrs.len(), [0i64; 8].as_ptr(), nv),
                "fmi3GetUInt64" => api.get_uint64(c, vp, vrs.len(), [0u64; 8].as_mut_ptr(), nv),
                "fmi3SetUInt64" => api.set_uint64(c, vp, vrs.len(), [0u64; 8].as_ptr(), nv),
                "fmi3GetString" => api.get_string(c, vp, vrs.len(), [null(); 8].as_mut_ptr(), nv),
                "fmi3SetString" => api.set_string(c, vp, vrs.len(), [c"s".as_ptr(); 8].as_ptr(), nv),
                "fmi3GetBinary" => {
                    api.get_binary(c, vp, vrs.len(), [0usize; 8].as_mut_ptr(), [null(); 8].as_mut_ptr(), nv)
                }
                "fmi3SetBinary" => {
                    api.set_binary(c, vp, vrs.len(), [1usize; 8].as_ptr(), [c"b".as_ptr().cast(); 8].as_ptr(), nv)
                }
                "fmi3GetClock" => api.get_clock(c, vp, vrs.len(), bb.as_mut_ptr()),
                "fmi3SetClock" => api.set_clock(c, vp, vrs.len(), bb.as_ptr()),
                "fmi3GetNumberOfVariableDependencies" => {
                    let mut n = 0;
                    api.get_number_of_variable_dependencies(c, vrs.first().copied().unwrap_or(0), self.ptr(&mut n, 1))
                }
                "fmi3GetVariableDependencies" => {
                    let n = self.rng.below(4);
                    let mut kinds = [fmi3DependencyKind::fmi3Independent; 8];
                    let (mut a, mut b, mut d) = ([0usize; 8], [0u32; 8], [0usize; 8]);
                    let vr = vrs.first().copied().unwrap_or(0);
                    api.get_variable_dependencies(
                        c,
                        vr,
                        a.as_mut_ptr(),
                        b.as_mut_ptr(),
                        d.as_mut_ptr(),
                        kinds.as_mut_ptr(),
                        n,
                    )
                }
                "fmi3GetFMUState" => {
                    if !self.states.is_empty() && self.rng.chance(0.3) {
                        let k = self.rng.below(self.states.len());
                        api.get_fmu_state(c, &mut self.states[k])
                    } else {
                        let mut st: fmi3FMUState = null_mut();
                        let r = api.get_fmu_state(c, self.ptr(&mut st, 1));
                        if !st.is_null() {
                            self.states.push(st);
                        }
                        r
                    }
                }
                "fmi3SetFMUState" => {
                    let st = if self.states.is_empty() || self.rng.chance(0.05) {
                        null_mut()
                    } else {
                        self.rng.pick(&self.states)
                    };
                    let r = api.set_fmu_state(c, st);
                    self.stats.restored += u64::from(r == fmi3OK);
                    r
                }
                "fmi3FreeFMUState" => {
                    if self.states.is_empty() {
                        api.free_fmu_state(c, null_mut())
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
                "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" => {
                    let st = if self.states.is_empty() { null_mut() } else { self.rng.pick(&self.states) };
                    let mut n = 0usize;
                    let r = api.serialized_fmu_state_size(c, st, &mut n);
                    if f == "fmi3SerializedFMUStateSize" || r != fmi3OK {
                        r
                    } else {
                        let give = if self.rng.chance(0.2) { n.saturating_sub(1 + self.rng.below(8)) } else { n };
                        let mut b = vec![0u8; give.max(1)];
                        let r = api.serialize_fmu_state(c, st, b.as_mut_ptr(), give);
                        if r == fmi3OK {
                            b.truncate(n);
                            self.blobs.push(b);
                        }
                        r
                    }
                }
                "fmi3DeserializeFMUState" => {
                    let mut b = if self.blobs.is_empty() || self.rng.chance(0.1) {
                        (0..self.rng.below(300)).map(|_| self.rng.next() as u8).collect()
                    } else {
                        self.blobs[self.rng.below(self.blobs.len())].clone()
                    };
                    for _ in 0..self.rng.below(3) {
                        if !b.is_empty() {
                            let k = self.rng.below(b.len());
                            match self.rng.below(3) {
                                0 => b[k] ^= 1 << self.rng.below(8),
                                1 => b.truncate(k),
                                _ => b.push(self.rng.next() as u8),
                            }
                        }
                    }
                    if self.rng.chance(0.5) {
                        reseal(&mut b);
                    }
                    let mut st: fmi3FMUState = null_mut();
                    let p = if self.rng.chance(0.05) { null() } else { b.as_ptr() };
                    let r = api.deserialize_fmu_state(c, p, b.len(), &mut st);
                    if !st.is_null() {
                        self.states.push(st);
                    }
                    r
                }
                "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
                    let k = self.vrs();
                    let (ns, nsens) = (self.count(k.len()), self.count(vrs.len()));
                    let seed = [1.0; 8];
                    if f.contains("Directional") {
                        api.get_directional_derivative(
                            c,
                            vp,
                            vrs.len(),
                            k.as_ptr(),
                            k.len(),
                            seed.as_ptr(),
                            ns,
                            rb.as_mut_ptr(),
                            nsens,
                        )
                    } else {
                        api.get_adjoint_derivative(
                            c,
                            vp,
                            vrs.len(),
                            k.as_ptr(),
                            k.len(),
                            seed.as_ptr(),
                            nsens,
                            rb.as_mut_ptr(),
                            ns,
                        )
                    }
                }
                "fmi3EnterConfigurationMode" => api.enter_configuration_mode(c),
                "fmi3ExitConfigurationMode" => api.exit_configuration_mode(c),
                "fmi3GetIntervalDecimal" => api.get_interval_decimal(c, vp, vrs.len(), rb.as_mut_ptr(), null_mut()),
                "fmi3GetIntervalFraction" => {
                    api.get_interval_fraction(c, vp, vrs.len(), null_mut(), null_mut(), null_mut())
                }
                "fmi3GetShiftDecimal" => api.get_shift_decimal(c, vp, vrs.len(), rb.as_mut_ptr()),
                "fmi3GetShiftFraction" => api.get_shift_fraction(c, vp, vrs.len(), null_mut(), null_mut()),
                "fmi3SetIntervalDecimal" => api.set_interval_decimal(c, vp, vrs.len(), rb.as_ptr()),
                "fmi3SetIntervalFraction" => api.set_interval_fraction(c, vp, vrs.len(), null(), null()),
                "fmi3SetShiftDecimal" => api.set_shift_decimal(c, vp, vrs.len(), rb.as_ptr()),
                "fmi3SetShiftFraction" => api.set_shift_fraction(c, vp, vrs.len(), null(), null()),
                "fmi3EvaluateDiscreteStates" => api.evaluate_discrete_states(c),
                "fmi3UpdateDiscreteStates" => {
                    let p = self.ptr(&mut b5, 1);
                    api.update_discrete_states(c, &mut b1, &mut b2, &mut b3, &mut b4, p, &mut x)
                }
                "fmi3EnterContinuousTimeMode" => api.enter_continuous_time_mode(c),
                "fmi3CompletedIntegratorStep" => api.completed_integrator_step(c, true, self.ptr(&mut b1, 1), &mut b2),
                "fmi3SetTime" => {
                    let t = if self.rng.chance(0.7) { self.t + 0.01 } else { value(&mut self.rng, self.t) };
                    let r = api.set_time(c, t);
                    if r == fmi3OK {
                        self.t = t;
                    }
                    r
                }
                "fmi3SetContinuousStates" => {
                    let n = self.count(nx);
                    api.get_continuous_states(c, rb.as_mut_ptr(), n);
                    for v in rb.iter_mut().take(n) {
                        if self.rng.chance(0.3) {
                            *v = value(&mut self.rng, *v);
                        }
                    }
                    api.set_continuous_states(c, self.ptr(rb.as_mut_ptr(), n), n)
                }
                "fmi3GetContinuousStateDerivatives"
                | "fmi3GetEventIndicators"
                | "fmi3GetContinuousStates"
                | "fmi3GetNominalsOfContinuousStates" => {
                    let n = self.count(if f == "fmi3GetEventIndicators" { nz } else { nx });
                    let p = self.ptr(rb.as_mut_ptr(), n);
                    let r = match f {
                        "fmi3GetContinuousStateDerivatives" => api.get_continuous_state_derivatives(c, p, n),
                        "fmi3GetEventIndicators" => api.get_event_indicators(c, p, n),
                        "fmi3GetContinuousStates" => api.get_continuous_states(c, p, n),
                        _ => api.get_nominals_of_continuous_states(c, p, n),
                    };
                    if r == fmi3OK {
                        assert!(
                            rb[..n].iter().all(|x| x.is_finite()),
                            "{}: {f} OK with a non-finite value",
                            api.label()
                        );
                    }
                    r
                }
                "fmi3GetNumberOfEventIndicators" => api.get_number_of_event_indicators(c, self.ptr(&mut 0, 1)),
                "fmi3GetNumberOfContinuousStates" => api.get_number_of_continuous_states(c, self.ptr(&mut 0, 1)),
                "fmi3EnterStepMode" => api.enter_step_mode(c),
                "fmi3GetOutputDerivatives" => {
                    api.get_output_derivatives(c, vp, vrs.len(), [1; 8].as_ptr(), rb.as_mut_ptr(), nv)
                }
                "fmi3DoStep" => {
                    let t = if self.rng.chance(0.85) { self.t } else { value(&mut self.rng, self.t) };
                    let h = self.rng.pick(&[0.01, 0.01, 0.05, 1.0, 0.0, -0.01, f64::NAN, f64::INFINITY, 1e12, 1e-12]);
                    let p = self.ptr(&mut x, 1);
                    let r = api.do_step(c, t, h, false, &mut b1, &mut b2, &mut b3, p);
                    if r == fmi3OK {
                        self.t = x;
                        self.stats.steps_ok += 1;
                    }
                    r
                }
                "fmi3ActivateModelPartition" => api.activate_model_partition(c, 0, self.t),
                _ => panic!("{f}"),
            }
        };
        (f, Some(s))
    }

    fn sequence(&mut self) {
        self.prelude();
        for _ in 0..1 + self.rng.below(MAX_CALLS) {
            let inst = self.inst.as_ref().unwrap();
            let (n0, c0) = (inst.n_log(), inst.c);
            let t0 = Instant::now();
            let (f, s) = self.call();
            let dt = t0.elapsed();
            self.stats.calls += 1;
            assert!(dt < MAX_CALL, "{}: {f} took {dt:?}", self.api.label());
            let Some(s) = s else { continue };
            match s {
                fmi3OK => self.stats.ok += 1,
                fmi3Error => {
                    self.stats.errors += 1;
                    let inst = self.inst.as_ref().unwrap();
                    let new = inst.entries_since(n0);
                    // A NULL instance pointer (chosen now and then) has nothing to log to.
                    if inst.c == c0 && !new.is_empty() {
                        assert!(
                            new.iter().any(|e| e.status == fmi3Error as i32),
                            "{f}: fmi3Error without an error line"
                        );
                    }
                    if inst.c == c0 && !self.null_instance {
                        self.after_error(f);
                    }
                }
                other => panic!("{}: {f} returned {other:?}", self.api.label()),
            }
        }
        if let Some(inst) = self.inst.take() {
            for mut st in self.states.drain(..) {
                unsafe { self.api.free_fmu_state(inst.c, &mut st) };
            }
        }
        self.blobs.truncate(8);
        self.stats.sequences += 1;
    }
}

fn glue<M: Model>(_: &Fmu) -> Box<dyn Api3> {
    Box::new(Glue3::<M>::default())
}

fn env_u64(name: &str) -> Option<u64> {
    std::env::var(name).ok().and_then(|s| s.parse().ok())
}

fn fuzz_all(sequences: u64, seed: u64, with_binaries: bool) {
    let t_all = Instant::now();
    let mut targets: Vec<Box<dyn Api3>> = for_each_fmu!(glue).into_iter().collect();
    if with_binaries {
        for f in FMUS {
            match fmu3_binary(f.id) {
                Some(p) => targets.push(Box::new(Lib3::open(&p, (f.model_info)()).unwrap())),
                None => println!("SKIPPED: lib{}.so not found in {}", f.id, fmi3_dir().display()),
            }
        }
    }
    let (mut calls, mut seqs, mut errors) = (0, 0, 0);
    for (k, api) in targets.iter().enumerate() {
        let mut fz = Fuzz {
            api: &**api,
            rng: Rng(lv_reference::rng::Sampler::new(seed.wrapping_add((k % FMUS.len()) as u64))),
            inst: None,
            kind: Kind::Cs,
            states: vec![],
            blobs: vec![],
            t: 0.0,
            stats: Stats::default(),
            null_instance: false,
        };
        for _ in 0..sequences {
            fz.sequence();
        }
        println!("{}: {:?}", api.label(), fz.stats);
        calls += fz.stats.calls;
        seqs += fz.stats.sequences;
        errors += fz.stats.errors;
        assert!(fz.stats.steps_ok > 0 && fz.stats.ok > 0, "{}: the fuzzer never got deep", api.label());
        let s = &fz.stats;
        assert!(
            s.terminated > 0 && s.recovered_by_state > 0 && s.recovered_by_reset > 0,
            "{}: the Terminated paths were not reached: {s:?}",
            api.label()
        );
    }
    println!(
        "FMI 3.0 total: {} targets, {seqs} sequences, {calls} calls ({errors} fmi3Error, each logged), {:.2} s, no finding",
        targets.len(),
        t_all.elapsed().as_secs_f64()
    );
}

#[test]
fn short_seeded_fuzz3() {
    let n = env_u64("LV_FUZZ_SEQUENCES").unwrap_or(2000);
    fuzz_all(n, env_u64("LV_FUZZ_SEED").unwrap_or(1), env_u64("LV_FUZZ_BINARIES").is_some());
}

#[test]
#[ignore = "long run: 10^5 sequences per FMU, glue and packaged FMI 3.0 binaries"]
fn long_fuzz3() {
    fuzz_all(env_u64("LV_FUZZ_SEQUENCES").unwrap_or(100_000), env_u64("LV_FUZZ_SEED").unwrap_or(2), true);
}
