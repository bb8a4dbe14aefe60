#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::manual_dangling_ptr, clippy::type_complexity)]
//! FMI 2.0 Co-Simulation conformance of every registered FMU (issue 5, items 1 and 4): every one of
//! the 44 functions in every reachable state against the standard's table (section 4.2.4),
//! argument refusals (NULL arrays, counts, unknown value references, fixed parameters, step
//! sizes, communication points), bad parameters and inputs; in-process through lv-fmi2's glue
//! and once through the exported symbols of the packaged binaries (dlopen).

use lv_fmi2::instance::masks;
use lv_fmi2::types::fmi2Status::*;
use lv_fmi2::types::*;
use lv_fmi2::{MachineState, MachineState as S};
use lv_fmu_core::lv_model_description::{token, Causality, VarType, Variability};
use lv_fmu_core::{Interface, Model};
use lv_fmu_tests::calls::*;
use lv_fmus::lv_plant::PlantFmu;
use lv_fmus::{for_each_fmu, Fmu, FMUS};
use std::ffi::{CStr, CString};

fn glue<M: Model>(_: &Fmu) -> Box<dyn Api> {
    Box::new(Glue::<M>::default())
}

/// Every registered FMU through the glue.
fn glues() -> Vec<Box<dyn Api>> {
    for_each_fmu!(glue).into_iter().collect()
}

#[test]
fn lv_fmi2_masks_equal_the_standard_table() {
    for interface in [Interface::CoSimulation, Interface::ModelExchange] {
        for f in FUNCS {
            let Some(states) = standard_states_of(f, interface) else { continue };
            let mask = masks::of(f).unwrap();
            for s in MachineState::of(interface) {
                let standard = states.contains(&s);
                let lv = mask & lv_fmu_core::abi::masks::of_interface(interface) != 0 && mask & s.bit() != 0;
                // Deviation (documented in lv-fmi2): FreeInstance is also accepted in fatal (no
                // leak) and in stepInProgress (unreachable: steps are synchronous).
                if f == "fmi2FreeInstance" && matches!(s, S::Fatal | S::StepInProgress) {
                    assert!(lv);
                    continue;
                }
                assert_eq!(
                    lv,
                    standard,
                    "{} {f} in state {}: lv-fmi2 allows = {lv}, FMI 2.0 table = {standard}",
                    interface.name(),
                    s.name()
                );
            }
        }
    }
}

/// A Real settable in every state where fmi2SetReal is allowed: the first input, or (an FMU
/// without inputs: lv_guidance) the first tunable Real parameter.
fn settable_real(info: &lv_fmu_core::ModelInfo) -> &'static lv_fmu_core::lv_model_description::VarDef {
    use lv_fmu_core::lv_model_description::{Causality, Variability};
    let vars = info.variables;
    vars.iter()
        .find(|v| v.causality == Causality::Input)
        .or_else(|| {
            vars.iter().find(|v| {
                v.causality == Causality::Parameter && v.variability == Variability::Tunable && v.ty == VarType::Real
            })
        })
        .unwrap()
}

/// Calls `f` on `inst` (in state `s`, entered by [`enter_state`], FMU time `t`) with valid
/// arguments; returns its status (fmi2OK for the void FreeInstance and for the three functions
/// without an instance, after checking what they return).
fn call_valid(inst: &mut Inst, f: &str, t: f64, s: S) -> St {
    let api = inst.api;
    let c = inst.c;
    let reals = inst.vrs_of(VarType::Real);
    let ints = inst.vrs_of(VarType::Integer);
    let bools = inst.vrs_of(VarType::Boolean);
    let input = settable_real(api.info());
    let mut rbuf = vec![0.0; reals.len()];
    let mut ibuf = vec![0; ints.len().max(1)];
    let mut bbuf = vec![0; bools.len().max(1)];
    let with_state = |g: &dyn Fn(fmi2FMUstate) -> St| -> St {
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(unsafe { api.get_fmu_state(c, &mut st) }, fmi2OK, "{f}: helper GetFMUstate");
        let r = g(st);
        assert_eq!(unsafe { api.free_fmu_state(c, &mut st) }, fmi2OK, "{f}: helper FreeFMUstate");
        r
    };
    let serialized = |st: fmi2FMUstate| -> Vec<u8> {
        let mut n = 0;
        assert_eq!(unsafe { api.serialized_fmu_state_size(c, st, &mut n) }, fmi2OK);
        let mut b = vec![0u8; n];
        assert_eq!(unsafe { api.serialize_fmu_state(c, st, b.as_mut_ptr() as *mut fmi2Byte, n) }, fmi2OK);
        b
    };
    unsafe {
        match f {
            "fmi2GetTypesPlatform" => {
                assert_eq!(CStr::from_ptr(api.get_types_platform()).to_str().unwrap(), "default");
                fmi2OK
            }
            "fmi2GetVersion" => {
                assert_eq!(CStr::from_ptr(api.get_version()).to_str().unwrap(), "2.0");
                fmi2OK
            }
            "fmi2Instantiate" => {
                let other = Inst::new(api); // asserts non-NULL; freed on drop
                assert_ne!(other.c, c);
                fmi2OK
            }
            "fmi2FreeInstance" => {
                api.free_instance(c);
                inst.c = std::ptr::null_mut();
                fmi2OK
            }
            "fmi2SetDebugLogging" => {
                let cats = [c"logStatusError".as_ptr()];
                api.set_debug_logging(c, fmi2True, 1, cats.as_ptr())
            }
            "fmi2SetupExperiment" => api.setup_experiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
            "fmi2EnterInitializationMode" => api.enter_initialization_mode(c),
            "fmi2ExitInitializationMode" => api.exit_initialization_mode(c),
            "fmi2Terminate" => api.terminate(c),
            "fmi2Reset" => api.reset(c),
            "fmi2GetReal" => {
                let r = api.get_real(c, reals.as_ptr(), reals.len(), rbuf.as_mut_ptr());
                if r == fmi2OK {
                    assert!(rbuf.iter().all(|x| x.is_finite()), "{}: non-finite output {rbuf:?}", api.label());
                }
                r
            }
            "fmi2GetInteger" => api.get_integer(c, ints.as_ptr(), ints.len(), ibuf.as_mut_ptr()),
            "fmi2GetBoolean" => api.get_boolean(c, bools.as_ptr(), bools.len(), bbuf.as_mut_ptr()),
            "fmi2GetString" => api.get_string(c, std::ptr::null(), 0, std::ptr::null_mut()),
            // In continuous-time mode only continuous inputs may be set: an FMU without inputs
            // (lv_guidance) gets the valid empty call there.
            "fmi2SetReal" if s == S::ContinuousTimeMode && input.causality != Causality::Input => {
                api.set_real(c, std::ptr::null(), 0, std::ptr::null())
            }
            "fmi2SetReal" => {
                let x = input.start.unwrap_or(0.0);
                api.set_real(c, &input.vr, 1, &x)
            }
            "fmi2SetInteger" => api.set_integer(c, std::ptr::null(), 0, std::ptr::null()),
            "fmi2SetBoolean" => api.set_boolean(c, std::ptr::null(), 0, std::ptr::null()),
            "fmi2SetString" => api.set_string(c, std::ptr::null(), 0, std::ptr::null()),
            "fmi2GetFMUstate" => {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                let r = api.get_fmu_state(c, &mut st);
                if r == fmi2OK {
                    assert_eq!(api.free_fmu_state(c, &mut st), fmi2OK);
                }
                r
            }
            "fmi2SetFMUstate" => with_state(&|st| api.set_fmu_state(c, st)),
            "fmi2FreeFMUstate" => {
                let mut st: fmi2FMUstate = std::ptr::null_mut();
                assert_eq!(api.get_fmu_state(c, &mut st), fmi2OK);
                let r = api.free_fmu_state(c, &mut st);
                assert!(st.is_null());
                r
            }
            "fmi2SerializedFMUstateSize" => with_state(&|st| {
                let mut n = 0;
                let r = api.serialized_fmu_state_size(c, st, &mut n);
                assert!(n > 0);
                r
            }),
            "fmi2SerializeFMUstate" => with_state(&|st| {
                let mut n = 0;
                assert_eq!(api.serialized_fmu_state_size(c, st, &mut n), fmi2OK);
                let mut b = vec![0u8; n];
                api.serialize_fmu_state(c, st, b.as_mut_ptr() as *mut fmi2Byte, n)
            }),
            "fmi2DeSerializeFMUstate" => with_state(&|st| {
                let b = serialized(st);
                let mut st2: fmi2FMUstate = std::ptr::null_mut();
                let r = api.de_serialize_fmu_state(c, b.as_ptr() as *const fmi2Byte, b.len(), &mut st2);
                if r == fmi2OK {
                    assert_eq!(serialized(st2), b, "round trip");
                    assert_eq!(api.free_fmu_state(c, &mut st2), fmi2OK);
                }
                r
            }),
            "fmi2GetDirectionalDerivative" => {
                let vars = api.info().variables;
                let u = vars.iter().find(|v| v.causality == Causality::Output).unwrap().vr;
                let k = input.vr;
                let dk = [1.0];
                let mut du = [0.0];
                api.get_directional_derivative(c, &u, 1, &k, 1, dk.as_ptr(), du.as_mut_ptr())
            }
            "fmi2SetRealInputDerivatives" => {
                let order = [1];
                let v = [0.0];
                api.set_real_input_derivatives(c, &input.vr, 1, order.as_ptr(), v.as_ptr())
            }
            "fmi2GetRealOutputDerivatives" => {
                let order = [1];
                let mut v = [0.0];
                api.get_real_output_derivatives(c, &reals[0], 1, order.as_ptr(), v.as_mut_ptr())
            }
            "fmi2DoStep" => api.do_step(c, t, 0.01, fmi2False),
            "fmi2CancelStep" => api.cancel_step(c),
            "fmi2GetStatus" => {
                let mut v = fmi2Fatal;
                let r = api.get_status(c, fmi2StatusKind::fmi2DoStepStatus, &mut v);
                if r == fmi2OK {
                    assert_eq!(v, fmi2OK, "last step status");
                }
                r
            }
            "fmi2GetRealStatus" => {
                let mut v = f64::NAN;
                let r = api.get_real_status(c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut v);
                if r == fmi2OK {
                    assert_eq!(v, t, "last successful time");
                }
                r
            }
            "fmi2GetIntegerStatus" => {
                let mut v = 0;
                api.get_integer_status(c, fmi2StatusKind::fmi2DoStepStatus, &mut v)
            }
            "fmi2GetBooleanStatus" => {
                let mut v = 7;
                let r = api.get_boolean_status(c, fmi2StatusKind::fmi2Terminated, &mut v);
                if r == fmi2OK {
                    assert_eq!(v, fmi2False);
                }
                r
            }
            "fmi2GetStringStatus" => {
                let mut v: fmi2String = std::ptr::null();
                api.get_string_status(c, fmi2StatusKind::fmi2PendingStatus, &mut v)
            }
            _ => {
                let k = FUNCS[ME_FUNCS].iter().position(|x| *x == f).unwrap();
                let info = api.info();
                let n = if k == 7 { info.event_indicators as usize } else { info.n_states() };
                let mut buf = [0.0; 8];
                if k == 5 {
                    // SetContinuousStates with the current states (read first where allowed).
                    let _ = api.model_exchange(c, 8, buf.as_mut_ptr(), n, 0.0);
                }
                let r = api.model_exchange(c, k, buf.as_mut_ptr(), n, t);
                if r == fmi2OK && matches!(k, 6..=9) {
                    assert!(buf[..n].iter().all(|x| x.is_finite()), "{}: {f}: non-finite {buf:?}", api.label());
                }
                r
            }
        }
    }
}

/// What the standard (and the FMUs' documented capabilities) require of `f` in state `s` of
/// an `interface` instance.
fn expected(api: &dyn Api, f: &str, s: S, interface: Interface) -> St {
    let Some(states) = standard_states_of(f, interface) else { return fmi2OK };
    if unsupported(f) || !states.contains(&s) || refused_by_design(api, f, s, interface) {
        return fmi2Error;
    }
    match f {
        // Status kinds the FMUs do not provide (documented): fmi2Discard.
        "fmi2GetIntegerStatus" | "fmi2GetStringStatus" => fmi2Discard,
        // Since this state was restored from a snapshot, the master's last DoStep was OK.
        _ => fmi2OK,
    }
}

/// Allowed by the table but refused by the FMU's documented capabilities: directional
/// derivatives of an FMU without them, or in initializationMode (not provided there), or in the
/// Co-Simulation error state of an FMU in [`NO_PARTIALS_IN_ERROR_STATE`].
fn refused_by_design(api: &dyn Api, f: &str, s: S, interface: Interface) -> bool {
    f == "fmi2GetDirectionalDerivative"
        && (!api.info().provides_directional_derivative
            || s == S::InitializationMode
            || (s == S::Error
                && interface == Interface::CoSimulation
                && NO_PARTIALS_IN_ERROR_STATE.contains(&api.info().model_identifier)))
}

/// FMUs whose Co-Simulation error state (reached with the absurd attitude θ = 1e308,
/// θc = −1e308 of `calls::enter_state`) has no finite partial derivatives: lv_backstepping's
/// Δc = −κ(y) and ∂Δc/∂θ = −κ′(y)·∂y/∂θ overflow there (y = inf), so fmi2GetDirectionalDerivative
/// refuses them, naming the non-finite value.
const NO_PARTIALS_IN_ERROR_STATE: &[&str] = &["lv_backstepping"];

/// Runs the whole (state × function) grid on `api` for `interface`; returns the statuses.
fn grid_of(api: &dyn Api, interface: Interface) -> Vec<(S, &'static str, St)> {
    let mut out = vec![];
    let states: &[S] = match interface {
        Interface::CoSimulation => &REACHABLE,
        Interface::ModelExchange => &REACHABLE_ME,
    };
    for &s in states {
        for f in FUNCS {
            let mut inst = Inst::new_as(api, interface);
            let t = match interface {
                Interface::CoSimulation => enter_state(&inst, s),
                Interface::ModelExchange => enter_state_me(&inst, s),
            };
            let n0 = inst.n_log();
            let r = call_valid(&mut inst, f, t, s);
            let want = expected(api, f, s, interface);
            let new = inst.entries_since(n0);
            let ctx = format!(
                "{} ({}): {f} in state {}: got {r:?}, expected {want:?}; log {new:?}",
                api.label(),
                interface.name(),
                s.name()
            );
            assert_eq!(r, want, "{ctx}");
            let errors: Vec<_> = new.iter().filter(|e| e.status == fmi2Error as i32).collect();
            if r == fmi2Error {
                assert!(!errors.is_empty(), "no log line for an fmi2Error: {ctx}");
                let m = &errors.last().unwrap().message;
                assert!(m.contains(f), "the message does not name {f}: {ctx}");
                if !unsupported(f) && !refused_by_design(api, f, s, interface) {
                    assert!(m.contains("not allowed in state") && m.contains(s.name()), "{ctx}");
                }
            } else {
                assert!(errors.is_empty(), "error logged for a {r:?} call: {ctx}");
            }
            out.push((s, f, r));
        }
    }
    out
}

/// Both grids (Co-Simulation, then Model Exchange).
fn grid(api: &dyn Api) -> Vec<(S, &'static str, St)> {
    let mut g = grid_of(api, Interface::CoSimulation);
    g.extend(grid_of(api, Interface::ModelExchange));
    g
}

#[test]
fn every_function_in_every_state_follows_the_standard() {
    let mut n = 0;
    for api in glues() {
        n += grid(&*api).len();
    }
    assert!(glues().iter().all(|g| g.info().model_exchange), "every registered FMU has Model Exchange");
    assert_eq!(n, FMUS.len() * (REACHABLE.len() + REACHABLE_ME.len()) * 44);
    println!("{n} (FMU, state, function) calls checked");
}

#[test]
fn packaged_binaries_behave_as_the_glue() {
    for (glue, id) in glues().into_iter().zip(FMUS.iter().map(|f| f.id)) {
        let Some(path) = fmu_binary(id) else {
            println!("SKIPPED: lib{id}.so not found (run `lvfmu build` or set LV_FMU_BINARY_DIR)");
            continue;
        };
        let lib = Lib::open(&path, glue.info()).unwrap();
        let a = grid(&lib);
        let b = grid(&*glue);
        assert_eq!(a, b, "{id}: the exported symbols differ from the glue");
        // And the argument checks.
        argument_refusals(&lib);
        println!("{id}: {} calls through {} identical to the glue", a.len(), path.display());
    }
}

fn ok(inst: &Inst, r: St, what: &str) {
    assert_eq!(r, fmi2OK, "{}: {what}: {}", inst.api.label(), inst.last_error());
}

/// `r` is fmi2Error and the new log lines contain every needle.
fn refused(inst: &Inst, n0: usize, r: St, needles: &[&str]) {
    let new = inst.entries_since(n0);
    assert_eq!(r, fmi2Error, "{}: expected a refusal naming {needles:?}; log {new:?}", inst.api.label());
    let m = new.iter().rev().find(|e| e.status == fmi2Error as i32).map(|e| e.message.clone()).unwrap_or_default();
    for n in needles {
        assert!(m.contains(n), "{}: message {m:?} does not contain {n:?}", inst.api.label());
    }
}

fn argument_refusals(api: &dyn Api) {
    let inst = Inst::new(api);
    enter_state(&inst, S::StepComplete);
    let c = inst.c;
    let t = 0.01;
    let reals = inst.vrs_of(VarType::Real);
    let before = inst.all_reals().unwrap();
    // A dangling, misaligned pointer: never dereferenced when the count is 0.
    let garbage = 0x1usize as *mut f64;
    let garbage_i = 0x3usize as *mut i32;
    let garbage_u = 0x5usize as *const u32;
    unsafe {
        // nvr = 0 with garbage pointers: OK, nothing touched.
        for r in [
            api.get_real(c, garbage_u, 0, garbage),
            api.set_real(c, garbage_u, 0, garbage),
            api.get_integer(c, garbage_u, 0, garbage_i),
            api.set_integer(c, garbage_u, 0, garbage_i),
            api.get_boolean(c, garbage_u, 0, garbage_i),
            api.set_boolean(c, garbage_u, 0, garbage_i),
            api.get_string(c, garbage_u, 0, 0x9usize as *mut fmi2String),
            api.set_string(c, garbage_u, 0, 0x9usize as *const fmi2String),
            api.set_debug_logging(c, fmi2True, 0, 0x9usize as *const fmi2String),
        ] {
            ok(&inst, r, "nvr = 0 with garbage pointers");
        }
        assert_eq!(inst.all_reals().unwrap(), before, "nvr = 0 changed a value");
        // NULL arrays with nvr > 0.
        let vr = reals[0];
        let mut x = 0.0;
        let mut i = 0;
        let n = inst.n_log();
        refused(&inst, n, api.get_real(c, std::ptr::null(), 1, &mut x), &["fmi2GetReal", "vr[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.get_real(c, &vr, 1, std::ptr::null_mut()), &["fmi2GetReal", "value[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.set_real(c, std::ptr::null(), 2, &x), &["fmi2SetReal", "vr[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.set_real(c, &vr, 1, std::ptr::null()), &["fmi2SetReal", "value[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.get_integer(c, &vr, 1, std::ptr::null_mut()), &["fmi2GetInteger", "value[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.set_integer(c, std::ptr::null(), 1, &i), &["fmi2SetInteger", "vr[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.get_boolean(c, std::ptr::null(), 1, &mut i), &["fmi2GetBoolean", "vr[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.set_boolean(c, &vr, 1, std::ptr::null()), &["fmi2SetBoolean", "value[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.get_string(c, &vr, 1, std::ptr::null_mut()), &["fmi2GetString", "value[]", "NULL"]);
        let n = inst.n_log();
        refused(&inst, n, api.set_string(c, std::ptr::null(), 1, std::ptr::null()), &["fmi2SetString", "vr[]", "NULL"]);
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.set_debug_logging(c, fmi2True, 1, std::ptr::null()),
            &["fmi2SetDebugLogging", "categories[]", "NULL"],
        );
        let cats = [c"logNoSuchThing".as_ptr()];
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.set_debug_logging(c, fmi2True, 1, cats.as_ptr()),
            &["unknown log category", "logNoSuchThing"],
        );
        // Unknown value references, alone and after a valid one in the same call (nothing stored).
        for bad in [9999u32, u32::MAX, reals.iter().max().unwrap() + 1] {
            let n = inst.n_log();
            refused(
                &inst,
                n,
                api.get_real(c, &bad, 1, &mut x),
                &["fmi2GetReal", "unknown value reference", &bad.to_string()],
            );
            let n = inst.n_log();
            refused(
                &inst,
                n,
                api.set_real(c, &bad, 1, &x),
                &["fmi2SetReal", "unknown value reference", &bad.to_string()],
            );
            let n = inst.n_log();
            refused(&inst, n, api.get_integer(c, &bad, 1, &mut i), &["unknown value reference", &bad.to_string()]);
            let n = inst.n_log();
            refused(&inst, n, api.set_boolean(c, &bad, 1, &i), &["unknown value reference", &bad.to_string()]);
        }
        let input = settable_real(api.info());
        let vrs = [input.vr, 9999];
        let vals = [0.125, 1.0];
        let n = inst.n_log();
        refused(&inst, n, api.set_real(c, vrs.as_ptr(), 2, vals.as_ptr()), &["unknown value reference 9999"]);
        assert_eq!(inst.get(input.name).1, input.start.unwrap(), "a refused batch stored its first value");
        // Type mismatch.
        let n = inst.n_log();
        refused(&inst, n, api.get_integer(c, &input.vr, 1, &mut i), &["fmi2GetInteger", input.name, "Real"]);
        // A fixed parameter after initialization.
        if let Some(p) = api.info().variables.iter().find(|v| {
            v.causality == lv_fmu_core::lv_model_description::Causality::Parameter
                && v.variability == lv_fmu_core::lv_model_description::Variability::Fixed
                && v.ty == VarType::Real
        }) {
            let x = p.start.unwrap();
            let n = inst.n_log();
            refused(&inst, n, api.set_real(c, &p.vr, 1, &x), &[p.name, "cannot be set in state stepComplete"]);
        }
        assert_eq!(inst.all_reals().unwrap(), before, "a refused call changed a value");
        // Step sizes and communication points: refused, the state stays stepComplete.
        for h in [0.0, -0.01, -1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let n = inst.n_log();
            refused(&inst, n, api.do_step(c, t, h, 0), &["fmi2DoStep", "communicationStepSize", "> 0"]);
        }
        for tt in [0.0, t + 0.01, t - 1e-6, -1.0, f64::NAN, 1e300] {
            let n = inst.n_log();
            refused(
                &inst,
                n,
                api.do_step(c, tt, 0.01, 0),
                &["fmi2DoStep", "currentCommunicationPoint", "does not match"],
            );
        }
        assert_eq!(inst.all_reals().unwrap(), before, "a refused DoStep changed a value");
        // NULL out-pointers of the status and FMU-state functions.
        let calls: [(&dyn Fn() -> St, &str); 8] = [
            (&|| api.get_status(c, fmi2StatusKind::fmi2DoStepStatus, std::ptr::null_mut()), "fmi2GetStatus"),
            (
                &|| api.get_real_status(c, fmi2StatusKind::fmi2LastSuccessfulTime, std::ptr::null_mut()),
                "fmi2GetRealStatus",
            ),
            (
                &|| api.get_integer_status(c, fmi2StatusKind::fmi2DoStepStatus, std::ptr::null_mut()),
                "fmi2GetIntegerStatus",
            ),
            (
                &|| api.get_boolean_status(c, fmi2StatusKind::fmi2Terminated, std::ptr::null_mut()),
                "fmi2GetBooleanStatus",
            ),
            (
                &|| api.get_string_status(c, fmi2StatusKind::fmi2DoStepStatus, std::ptr::null_mut()),
                "fmi2GetStringStatus",
            ),
            (&|| api.get_fmu_state(c, std::ptr::null_mut()), "fmi2GetFMUstate"),
            (&|| api.set_fmu_state(c, std::ptr::null_mut()), "fmi2SetFMUstate"),
            (&|| api.free_fmu_state(c, std::ptr::null_mut()), "fmi2FreeFMUstate"),
        ];
        for (call, needle) in calls {
            let n = inst.n_log();
            refused(&inst, n, call(), &[needle, "NULL"]);
        }
        let mut not_a_state = [0u64; 16];
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.set_fmu_state(c, not_a_state.as_mut_ptr() as fmi2FMUstate),
            &["fmi2SetFMUstate", "not an FMU state"],
        );
        let st = inst.get_state();
        let b = inst.serialize(st);
        let mut small = vec![0u8; b.len() - 1];
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.serialize_fmu_state(c, st, small.as_mut_ptr() as *mut fmi2Byte, small.len()),
            &["too small"],
        );
        let n = inst.n_log();
        refused(&inst, n, api.serialized_fmu_state_size(c, st, std::ptr::null_mut()), &["size is NULL"]);
        let mut out: fmi2FMUstate = std::ptr::null_mut();
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.de_serialize_fmu_state(c, std::ptr::null(), 10, &mut out),
            &["serializedState[]", "NULL"],
        );
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.de_serialize_fmu_state(c, b.as_ptr() as *const fmi2Byte, b.len() - 3, &mut out),
            &["fmi2DeSerializeFMUstate"],
        );
        let mut flipped = b.clone();
        flipped[20] ^= 0x40;
        let n = inst.n_log();
        refused(
            &inst,
            n,
            api.de_serialize_fmu_state(c, flipped.as_ptr() as *const fmi2Byte, b.len(), &mut out),
            &["checksum"],
        );
        inst.free_state(st);
        // Everything above was refused without changing the state: stepping continues.
        ok(&inst, api.do_step(c, t, 0.01, 0), "DoStep after the refusals");
        // Resealed states (valid checksum) carrying a non-finite time or value: such a state
        // cannot come from this FMU and is refused at deserialization, naming the problem.
        let st = inst.get_state();
        let b = inst.serialize(st);
        inst.free_state(st);
        let k = state_byte_offset(&b) + 2; // time, start, stop, tolerance, last successful time
        let first_real = k + 40 + 16;
        for (at, x) in
            [(k, f64::NAN), (k + 32, f64::INFINITY), (first_real, f64::NAN), (first_real + 8, f64::NEG_INFINITY)]
        {
            let mut bad = b.clone();
            bad[at..at + 8].copy_from_slice(&x.to_le_bytes());
            reseal(&mut bad);
            let mut out: fmi2FMUstate = std::ptr::null_mut();
            let n = inst.n_log();
            refused(
                &inst,
                n,
                api.de_serialize_fmu_state(c, bad.as_ptr() as *const fmi2Byte, bad.len(), &mut out),
                &["fmi2DeSerializeFMUstate"],
            );
            let m = inst.last_error();
            assert!(m.contains("non-finite") || m.contains("invalid"), "{m}");
            assert!(out.is_null());
        }
        ok(&inst, api.do_step(c, t + 0.01, 0.01, 0), "DoStep after the refused states");
    }
    // Instantiate refusals.
    let log = lv_fmu_tests::log::Log::default();
    let cb = callbacks(&log);
    let guid = CString::new(token(api.info())).unwrap();
    unsafe {
        for (name, ty, g, needle) in [
            (std::ptr::null(), fmi2Type::fmi2CoSimulation, guid.as_ptr(), "instanceName is NULL"),
            (c"x".as_ptr(), fmi2Type(5), guid.as_ptr(), "invalid fmuType"),
            (c"x".as_ptr(), fmi2Type::fmi2CoSimulation, std::ptr::null(), "fmuGUID is NULL"),
            (c"x".as_ptr(), fmi2Type::fmi2CoSimulation, c"{bad}".as_ptr(), "does not match"),
        ] {
            let c = api.instantiate(name, ty, g, std::ptr::null(), &*cb, 0, 0);
            assert!(c.is_null());
            let m = log.0.lock().unwrap().last().unwrap().message.clone();
            assert!(m.contains(needle), "{m}");
        }
        assert!(api
            .instantiate(
                c"x".as_ptr(),
                fmi2Type::fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0
            )
            .is_null());
        // NULL and foreign pointers are refused, not dereferenced past the magic check.
        api.free_instance(std::ptr::null_mut());
        assert_eq!(api.do_step(std::ptr::null_mut(), 0.0, 0.01, 0), fmi2Error);
        let mut junk = [0u64; 64];
        assert_eq!(api.reset(junk.as_mut_ptr() as C), fmi2Error);
    }
}

#[test]
fn argument_refusals_name_the_argument() {
    for api in glues() {
        argument_refusals(&*api);
    }
}

/// Bad values of parameters, by name, set in state instantiated (to the FMUs that have a
/// parameter of that name).
const BAD_PARAMETERS: &[(&str, &[f64])] = &[
    ("tau_a", &[-1e-9, -2.5, f64::NAN]),
    ("delta_max", &[0.0, -0.1, -1.0, std::f64::consts::FRAC_PI_2, 3.0, f64::INFINITY, f64::NAN]),
    ("I0", &[0.0, -1.0, f64::NEG_INFINITY]),
    ("m0", &[0.0, -4700.0, f64::NAN]),
    ("m_rate", &[f64::NAN, f64::INFINITY]),
    ("I_rate", &[f64::NAN]),
    ("lc_rate", &[f64::INFINITY]),
    ("theta0", &[f64::NAN]),
    ("omega_m", &[0.0, -1.0, f64::NAN]),
    ("zeta_m", &[0.0]),
    ("gamma_k", &[-1.0, f64::INFINITY]),
    ("g0", &[0.0, f64::NAN]),
    ("gamma_l", &[0.0]),
];

/// Bad values of inputs and tunable parameters, by name, set mid-run (to the FMUs that have an
/// input or a tunable parameter of that name).
const BAD_MID_RUN: &[(&str, &[f64])] = &[
    ("delta_c", &[f64::NAN, f64::INFINITY, -f64::INFINITY, 1.0000001e6, -1e300]),
    ("theta", &[f64::NAN, f64::INFINITY]),
    ("q", &[f64::INFINITY, f64::NEG_INFINITY]),
    ("delta", &[f64::NEG_INFINITY]),
    ("theta_c", &[f64::NAN, f64::NEG_INFINITY]),
    ("kp", &[0.0, -1.0, f64::NAN]),
    ("kd", &[0.0, f64::INFINITY]),
];

/// Item 4: a refused set (bad parameter before init, bad input mid-run) leaves the instance
/// exactly as it was: it continues bit for bit like a twin that never saw the call.
#[test]
fn refused_sets_leave_the_state_unchanged() {
    // Every registered FMU, on those of its variables named in the two tables.
    let cases = glues().into_iter().map(|api| {
        let has = |name: &str, mid_run: bool| {
            api.info().var_by_name(name).is_some_and(|v| match v.causality {
                Causality::Parameter => !mid_run || v.variability == Variability::Tunable,
                Causality::Input => mid_run,
                _ => false,
            })
        };
        let pick = |table: &[(&'static str, &'static [f64])], mid_run: bool| -> Vec<(&'static str, Vec<f64>)> {
            table.iter().filter(|(n, _)| has(n, mid_run)).map(|(n, v)| (*n, v.to_vec())).collect()
        };
        let (params, inputs) = (pick(BAD_PARAMETERS, false), pick(BAD_MID_RUN, true));
        (api, params, inputs)
    });
    for (api, params, inputs) in cases {
        let a = Inst::new(&*api);
        let b = Inst::new(&*api);
        for (name, bad) in &params {
            for &x in bad {
                let n = a.n_log();
                let r = a.set(name, x);
                refused(&a, n, r, &[name]);
                let m = a.last_error();
                assert!(
                    m.contains("not finite") || m.contains("range") || m.contains("expected"),
                    "{m}: no allowed range"
                );
            }
        }
        a.init();
        b.init();
        let mut t = 0.0;
        for k in 0..20 {
            if k == 5 {
                for (name, bad) in &inputs {
                    for &x in bad {
                        let n = a.n_log();
                        let r = a.set(name, x);
                        refused(&a, n, r, &[name]);
                    }
                }
            }
            assert_eq!(a.step(t, 0.05), fmi2OK, "{}", a.last_error());
            assert_eq!(b.step(t, 0.05), fmi2OK);
            t += 0.05;
            assert_eq!(
                a.all_reals().unwrap(),
                b.all_reals().unwrap(),
                "{}: a refused set changed the run",
                api.label()
            );
        }
    }
}

/// Item 4: m(t) ≤ 0 before the stop time, with the time-varying data of Eq 56, for every
/// combination of where it happens; absurd inputs to the autopilots end cleanly in error.
#[test]
fn mass_inertia_lever_reaching_zero_and_absurd_inputs() {
    let api = Glue::<PlantFmu>::default();
    // m(stop) < 0 by a hair: refused at exitInitializationMode, the instance is in error and
    // can be reset and reused.
    let a = Inst::new(&api);
    assert_eq!(a.set("m_rate", -4700.0 / 575.0 - 1e-9), fmi2OK);
    assert_eq!(a.setup(Some(575.0)), fmi2OK);
    assert_eq!(a.enter(), fmi2OK);
    let n = a.n_log();
    let r = a.exit();
    refused(&a, n, r, &["m_rate", "m(t) > 0 kg", "stopTime = 575"]);
    assert_eq!(a.step(0.0, 0.01), fmi2Error);
    assert!(a.last_error().contains("not allowed in state error"));
    assert_eq!(unsafe { api.reset(a.c) }, fmi2OK);
    a.init();
    assert_eq!(a.step(0.0, 0.01), fmi2OK);
    // m(start) ≤ 0 (start time after burnout), with and without a stop time.
    for stop in [None, Some(2000.0)] {
        let a = Inst::new(&api);
        assert_eq!(
            unsafe { api.setup_experiment(a.c, 0, 0.0, 1300.0, i32::from(stop.is_some()), stop.unwrap_or(0.0)) },
            fmi2OK
        );
        assert_eq!(a.enter(), fmi2OK);
        let n = a.n_log();
        let r = a.exit();
        refused(&a, n, r, &["(t) > 0", "t = 1300"]);
    }
    // I(t) reaching 0 inside a step without a stop time: the step fails cleanly (error state,
    // the outputs still finite and from the last good point).
    let a = Inst::new(&api);
    let i0 = lv_fmus::lv_plant::model_info().var_by_name("I0").unwrap().start.unwrap();
    assert_eq!(a.set("I_rate", -i0 / 100.0), fmi2OK);
    a.init();
    assert_eq!(a.step(0.0, 60.0), fmi2OK);
    let before = a.all_reals().unwrap();
    let n = a.n_log();
    let r = a.step(60.0, 60.0);
    refused(&a, n, r, &["I(t) > 0", "I_rate"]);
    assert_eq!(a.all_reals().unwrap(), before, "a failed step changed the outputs");
    // A huge step: refused quickly (Eq 56 at its end), not integrated for minutes.
    let a = Inst::new(&api);
    a.init();
    let t0 = std::time::Instant::now();
    let n = a.n_log();
    let r = a.step(0.0, 1e6);
    refused(&a, n, r, &["(t) > 0", "t = 1000000"]);
    assert!(t0.elapsed().as_secs_f64() < 0.5);
}
