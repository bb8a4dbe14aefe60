#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::manual_dangling_ptr, clippy::type_complexity)]
//! FMI 3.0 conformance of every registered FMU: every one of the 75 functions in every state an
//! instance reaches (Co-Simulation, Co-Simulation with eventModeUsed, Model Exchange) against
//! the standard's "Allowed Function Calls" of each state (FMI 3.0.2, sections 2.3, 3.2, 4.2,
//! written into [`standard`] independently of lv-fmi3's masks), argument refusals, in process
//! through lv-fmi3's glue and through the exported symbols of each packaged FMI 3.0 binary
//! (dlopen), whose statuses and logs must be identical.
//!
//! FMI 3.0 has no error state: "If any function called in super state FMU State Settable
//! returns fmi3Error, the FMU enters state Terminated" (section 2.3.1). lv-fmi3 does so for
//! every fmi3Error (a refused argument and an illegal call sequence too); the grid reads an
//! error state as Terminated, [`errors_enter_terminated`] checks the transition itself, the
//! values left readable and the recoveries. Where lv-fmi3 would differ from the standard's
//! table, the difference would be listed in [`DEVIATIONS`]; the grid asserts that they are
//! exactly those, and `no_deviation_from_the_standard` that there are none.

use lv_fmi3::types::fmi3Status::*;
use lv_fmi3::types::*;
use lv_fmi3::State;
use lv_fmu_core::lv_model_description::{token, Causality, VarType, Variability};
use lv_fmu_core::Model;
use lv_fmu_tests::calls::{reseal, state_byte_offset};
use lv_fmu_tests::calls3::*;
use lv_fmu_tests::log::{environment3, logger3, Log};
use lv_fmus::{for_each_fmu, Fmu, FMUS};
use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

fn glue<M: Model>(_: &Fmu) -> Box<dyn Api3> {
    Box::new(Glue3::<M>::default())
}

fn glues() -> Vec<Box<dyn Api3>> {
    for_each_fmu!(glue).into_iter().collect()
}

/// FMI 3.0.2's allowed calls of `f` in state `s` for an instance of `kind` (None: no instance
/// involved: GetVersion, the Instantiate functions). lv-fmi3's error state is looked up as
/// Terminated (see the module docs).
fn standard(f: &str, kind: Kind, s: State) -> Option<bool> {
    use State::*;
    let me = kind == Kind::Me;
    let s = if s == Error { Terminated } else { s };
    let g = f.strip_prefix("fmi3").unwrap();
    let getter = g.starts_with("Get") && FUNCS3[11..24].contains(&f);
    let setter = g.starts_with("Set") && FUNCS3[25..38].contains(&f);
    Some(match g {
        "GetVersion" | "InstantiateModelExchange" | "InstantiateCoSimulation" | "InstantiateScheduledExecution" => {
            return None
        }
        // Super state FMU State Settable (2.3.1): every state.
        "SetDebugLogging"
        | "Reset"
        | "FreeInstance"
        | "GetFMUState"
        | "SetFMUState"
        | "FreeFMUState"
        | "SerializedFMUStateSize"
        | "SerializeFMUState"
        | "DeserializeFMUState" => true,
        // Described in 2.2.10 without a state restriction.
        "GetNumberOfVariableDependencies" | "GetVariableDependencies" => true,
        _ if setter => matches!(s, Instantiated | InitializationMode | EventMode | StepMode | ContinuousTimeMode),
        _ if getter => matches!(s, InitializationMode | EventMode | StepMode | ContinuousTimeMode | Terminated),
        "GetClock" | "SetClock" | "UpdateDiscreteStates" | "EvaluateDiscreteStates" => s == EventMode,
        "EnterInitializationMode" => s == Instantiated,
        "ExitInitializationMode" => s == InitializationMode,
        "EnterConfigurationMode" => matches!(s, Instantiated | EventMode | StepMode),
        "ExitConfigurationMode" | "ActivateModelPartition" => false,
        "Terminate" => matches!(s, EventMode | StepMode | ContinuousTimeMode),
        "GetDirectionalDerivative" | "GetAdjointDerivative" => {
            matches!(s, InitializationMode | EventMode | StepMode | ContinuousTimeMode | Terminated)
        }
        "GetIntervalDecimal" | "GetIntervalFraction" => matches!(s, InitializationMode | EventMode),
        "GetShiftDecimal"
        | "GetShiftFraction"
        | "SetIntervalDecimal"
        | "SetIntervalFraction"
        | "SetShiftDecimal"
        | "SetShiftFraction" => s == InitializationMode,
        // Step mode (4.2.1) lists fmi3EnterEventMode for eventModeUsed = true only.
        "EnterEventMode" => (me && s == ContinuousTimeMode) || (kind == Kind::CsEvents && s == StepMode),
        "EnterStepMode" => !me && s == EventMode,
        "DoStep" => !me && s == StepMode,
        "GetOutputDerivatives" => !me && matches!(s, StepMode | Terminated),
        // Model Exchange only ("can only be called in Model Exchange", "Not allowed in
        // Co-Simulation and Scheduled Execution").
        _ if !me => false,
        "GetNumberOfContinuousStates" | "GetNumberOfEventIndicators" => matches!(s, Instantiated | EventMode),
        "GetContinuousStateDerivatives" | "GetEventIndicators" | "GetContinuousStates" => {
            matches!(s, InitializationMode | EventMode | ContinuousTimeMode | Terminated)
        }
        // Initialization mode, super state Initialized, Terminated.
        "GetNominalsOfContinuousStates" => {
            matches!(s, InitializationMode | EventMode | ContinuousTimeMode | Terminated)
        }
        "EnterContinuousTimeMode" => s == EventMode,
        "CompletedIntegratorStep" | "SetContinuousStates" | "SetTime" => s == ContinuousTimeMode,
        _ => panic!("unknown function {f}"),
    })
}

/// Where lv-fmi3 differs from [`standard`] (function, kind, lv-fmi3's state, lv-fmi3 allows):
/// none. (Until issue 28 there were 11: fmi3GetNominalsOfContinuousStates in instantiated,
/// fmi3GetNumberOfContinuousStates / ...EventIndicators in every state, fmi3SetTime in event
/// mode, and fmi3GetContinuousStateDerivatives refused in initialization mode. fmpy 0.3.32's
/// Model Exchange driver takes both numbers from the modelDescription.xml and calls SetTime and
/// the nominals in continuous-time mode; lv-cosim's fmi-rs master calls neither number.)
const DEVIATIONS: &[(&str, Kind, State, bool)] = &[];

/// Functions these FMUs do not support (documented in lv-fmi3): fmi3Error naming the function
/// wherever the state allows the call.
fn unsupported(f: &str) -> bool {
    matches!(
        f,
        "fmi3EnterConfigurationMode"
            | "fmi3ExitConfigurationMode"
            | "fmi3GetOutputDerivatives"
            | "fmi3ActivateModelPartition"
            | "fmi3GetIntervalDecimal"
            | "fmi3GetIntervalFraction"
            | "fmi3GetShiftDecimal"
            | "fmi3GetShiftFraction"
            | "fmi3SetIntervalDecimal"
            | "fmi3SetIntervalFraction"
            | "fmi3SetShiftDecimal"
            | "fmi3SetShiftFraction"
    )
}

/// Allowed by the standard, refused by the FMU's documented capabilities: partial derivatives
/// of an FMU without them, or in initialization mode (not provided there).
fn refused_by_design(api: &dyn Api3, f: &str, s: State) -> bool {
    matches!(f, "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative")
        && (!api.info().provides_directional_derivative || s == State::InitializationMode)
}

/// The Real set in every state where the standard allows a setter: the first input, or the
/// first tunable Real parameter (lv_guidance has no input).
fn settable_real(info: &lv_fmu_core::ModelInfo) -> &'static lv_fmu_core::lv_model_description::VarDef {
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

fn first_output(info: &lv_fmu_core::ModelInfo) -> u32 {
    info.variables.iter().find(|v| v.causality == Causality::Output).unwrap().vr
}

/// Calls `f` on `inst` (state `s`, FMU time `t`) with valid arguments; its status (fmi3OK for
/// the void FreeInstance and the calls without an instance, after checking their results).
fn call_valid(inst: &mut Inst3, f: &str, t: f64, s: State) -> St3 {
    let (api, c) = (inst.api, inst.c);
    let info = api.info();
    let reals = inst.vrs_of(VarType::Real);
    let ints = inst.vrs_of(VarType::Integer);
    let bools = inst.vrs_of(VarType::Boolean);
    let input = settable_real(info);
    // FMI 3.0: an array's value reference stands for all its elements (nValues is the sum).
    let n_reals: usize = fmi3_variables(info).filter(|v| v.ty == VarType::Real).map(fmi3_len).sum();
    let (mut rb, mut ib, mut bb) = (vec![0.0; n_reals], vec![0; ints.len()], vec![false; bools.len()]);
    let (nx, nz) = (info.n_states(), info.event_indicators as usize);
    let mut buf = [0.0; 16];
    let with_state = |g: &dyn Fn(fmi3FMUState) -> St3| -> St3 {
        let mut st: fmi3FMUState = null_mut();
        assert_eq!(unsafe { api.get_fmu_state(c, &mut st) }, fmi3OK, "{f}: helper GetFMUState");
        let r = g(st);
        assert_eq!(unsafe { api.free_fmu_state(c, &mut st) }, fmi3OK, "{f}: helper FreeFMUState");
        r
    };
    let ser = |st: fmi3FMUState| -> Vec<u8> {
        let mut n = 0;
        assert_eq!(unsafe { api.serialized_fmu_state_size(c, st, &mut n) }, fmi3OK);
        let mut b = vec![0u8; n];
        assert_eq!(unsafe { api.serialize_fmu_state(c, st, b.as_mut_ptr(), n) }, fmi3OK);
        b
    };
    let (mut b1, mut b2, mut b3, mut b4, mut b5, mut x) = (true, true, true, true, true, f64::NAN);
    let n0 = || null::<u32>();
    unsafe {
        match f {
            "fmi3GetVersion" => {
                assert_eq!(CStr::from_ptr(api.version()), c"3.0");
                fmi3OK
            }
            "fmi3InstantiateModelExchange" | "fmi3InstantiateCoSimulation" => {
                let kind = if f.ends_with("Exchange") { Kind::Me } else { Kind::Cs };
                let other = Inst3::new(api, kind); // asserts non-NULL; freed on drop
                assert_ne!(other.c, c);
                fmi3OK
            }
            "fmi3InstantiateScheduledExecution" => {
                let log = Log::default();
                let tok = CString::new(token(info)).unwrap();
                let o = api.instantiate_scheduled_execution(
                    c"se".as_ptr(),
                    tok.as_ptr(),
                    null(),
                    false,
                    false,
                    environment3(&log),
                    Some(logger3()),
                    None,
                    None,
                    None,
                );
                assert!(o.is_null(), "Scheduled Execution is not supported");
                assert!(log.entries().last().unwrap().message.contains("Scheduled Execution is not supported"));
                fmi3OK
            }
            "fmi3FreeInstance" => {
                api.free_instance(c);
                inst.c = null_mut();
                fmi3OK
            }
            "fmi3SetDebugLogging" => api.set_debug_logging(c, true, 1, [c"logStatusError".as_ptr()].as_ptr()),
            "fmi3EnterInitializationMode" => api.enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0),
            "fmi3ExitInitializationMode" => api.exit_initialization_mode(c),
            "fmi3EnterEventMode" => api.enter_event_mode(c),
            "fmi3Terminate" => api.terminate(c),
            "fmi3Reset" => api.reset(c),
            "fmi3GetFloat64" => {
                let r = api.get_float64(c, reals.as_ptr(), reals.len(), rb.as_mut_ptr(), n_reals);
                if r == fmi3OK {
                    assert!(rb.iter().all(|x| x.is_finite()), "{}: non-finite output {rb:?}", api.label());
                }
                r
            }
            "fmi3GetInt32" => api.get_int32(c, ints.as_ptr(), ints.len(), ib.as_mut_ptr(), ints.len()),
            "fmi3GetBoolean" => api.get_boolean(c, bools.as_ptr(), bools.len(), bb.as_mut_ptr(), bools.len()),
            "fmi3GetFloat32" => api.get_float32(c, n0(), 0, null_mut(), 0),
            "fmi3GetInt8" => api.get_int8(c, n0(), 0, null_mut(), 0),
            "fmi3GetUInt8" => api.get_uint8(c, n0(), 0, null_mut(), 0),
            "fmi3GetInt16" => api.get_int16(c, n0(), 0, null_mut(), 0),
            "fmi3GetUInt16" => api.get_uint16(c, n0(), 0, null_mut(), 0),
            "fmi3GetUInt32" => api.get_uint32(c, n0(), 0, null_mut(), 0),
            "fmi3GetInt64" => api.get_int64(c, n0(), 0, null_mut(), 0),
            "fmi3GetUInt64" => api.get_uint64(c, n0(), 0, null_mut(), 0),
            "fmi3GetString" => api.get_string(c, n0(), 0, null_mut(), 0),
            "fmi3GetBinary" => api.get_binary(c, n0(), 0, null_mut(), null_mut(), 0),
            "fmi3GetClock" => api.get_clock(c, n0(), 0, null_mut()),
            // In continuous-time mode only continuous inputs may be set: an FMU without inputs
            // gets the valid empty call there.
            "fmi3SetFloat64" if s == State::ContinuousTimeMode && input.causality != Causality::Input => {
                api.set_float64(c, n0(), 0, null(), 0)
            }
            "fmi3SetFloat64" => api.set_float64(c, &input.vr, 1, &input.start.unwrap_or(0.0), 1),
            "fmi3SetInt32" => api.set_int32(c, n0(), 0, null(), 0),
            "fmi3SetBoolean" => api.set_boolean(c, n0(), 0, null(), 0),
            "fmi3SetFloat32" => api.set_float32(c, n0(), 0, null(), 0),
            "fmi3SetInt8" => api.set_int8(c, n0(), 0, null(), 0),
            "fmi3SetUInt8" => api.set_uint8(c, n0(), 0, null(), 0),
            "fmi3SetInt16" => api.set_int16(c, n0(), 0, null(), 0),
            "fmi3SetUInt16" => api.set_uint16(c, n0(), 0, null(), 0),
            "fmi3SetUInt32" => api.set_uint32(c, n0(), 0, null(), 0),
            "fmi3SetInt64" => api.set_int64(c, n0(), 0, null(), 0),
            "fmi3SetUInt64" => api.set_uint64(c, n0(), 0, null(), 0),
            "fmi3SetString" => api.set_string(c, n0(), 0, null(), 0),
            "fmi3SetBinary" => api.set_binary(c, n0(), 0, null(), null(), 0),
            "fmi3SetClock" => api.set_clock(c, n0(), 0, null()),
            "fmi3GetNumberOfVariableDependencies" => {
                let mut n = usize::MAX;
                let r = api.get_number_of_variable_dependencies(c, first_output(info), &mut n);
                if r == fmi3OK {
                    assert!(n <= info.variables.len());
                }
                r
            }
            "fmi3GetVariableDependencies" => {
                let vr = first_output(info);
                let mut n = 0;
                assert_eq!(api.get_number_of_variable_dependencies(c, vr, &mut n), fmi3OK);
                let (mut ei, mut ind, mut eii) = (vec![9; n], vec![u32::MAX; n], vec![9; n]);
                let mut kinds = vec![fmi3DependencyKind::fmi3Independent; n];
                let r = api.get_variable_dependencies(
                    c,
                    vr,
                    ei.as_mut_ptr(),
                    ind.as_mut_ptr(),
                    eii.as_mut_ptr(),
                    kinds.as_mut_ptr(),
                    n,
                );
                if r == fmi3OK {
                    assert!(ind.iter().all(|v| info.var(*v).is_some()) && ei.iter().all(|e| *e == 0));
                }
                r
            }
            "fmi3GetFMUState" => {
                let mut st: fmi3FMUState = null_mut();
                let r = api.get_fmu_state(c, &mut st);
                if r == fmi3OK {
                    assert_eq!(api.free_fmu_state(c, &mut st), fmi3OK);
                }
                r
            }
            "fmi3SetFMUState" => with_state(&|st| api.set_fmu_state(c, st)),
            "fmi3FreeFMUState" => {
                let mut st: fmi3FMUState = null_mut();
                assert_eq!(api.get_fmu_state(c, &mut st), fmi3OK);
                let r = api.free_fmu_state(c, &mut st);
                assert!(st.is_null());
                r
            }
            "fmi3SerializedFMUStateSize" => with_state(&|st| {
                let mut n = 0;
                let r = api.serialized_fmu_state_size(c, st, &mut n);
                assert!(n > 0);
                r
            }),
            "fmi3SerializeFMUState" => with_state(&|st| {
                let mut n = 0;
                assert_eq!(api.serialized_fmu_state_size(c, st, &mut n), fmi3OK);
                let mut b = vec![0u8; n];
                api.serialize_fmu_state(c, st, b.as_mut_ptr(), n)
            }),
            "fmi3DeserializeFMUState" => with_state(&|st| {
                let b = ser(st);
                let mut st2: fmi3FMUState = null_mut();
                let r = api.deserialize_fmu_state(c, b.as_ptr(), b.len(), &mut st2);
                if r == fmi3OK {
                    assert_eq!(ser(st2), b, "round trip");
                    assert_eq!(api.free_fmu_state(c, &mut st2), fmi3OK);
                }
                r
            }),
            "fmi3GetDirectionalDerivative" | "fmi3GetAdjointDerivative" => {
                let (u, k, seed, mut out) = (first_output(info), input.vr, [1.0], [f64::NAN]);
                let r = if f.contains("Directional") {
                    api.get_directional_derivative(c, &u, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1)
                } else {
                    api.get_adjoint_derivative(c, &u, 1, &k, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1)
                };
                if r == fmi3OK {
                    assert!(out[0].is_finite());
                }
                r
            }
            "fmi3EnterConfigurationMode" => api.enter_configuration_mode(c),
            "fmi3ExitConfigurationMode" => api.exit_configuration_mode(c),
            "fmi3GetIntervalDecimal" => {
                let mut q = fmi3IntervalQualifier::fmi3IntervalNotYetKnown;
                api.get_interval_decimal(c, &0, 1, &mut x, &mut q)
            }
            "fmi3GetIntervalFraction" => {
                let (mut a, mut b, mut q) = (0, 0, fmi3IntervalQualifier::fmi3IntervalNotYetKnown);
                api.get_interval_fraction(c, &0, 1, &mut a, &mut b, &mut q)
            }
            "fmi3GetShiftDecimal" => api.get_shift_decimal(c, &0, 1, &mut x),
            "fmi3GetShiftFraction" => api.get_shift_fraction(c, &0, 1, &mut 0, &mut 1),
            "fmi3SetIntervalDecimal" => api.set_interval_decimal(c, &0, 1, &0.1),
            "fmi3SetIntervalFraction" => api.set_interval_fraction(c, &0, 1, &1, &10),
            "fmi3SetShiftDecimal" => api.set_shift_decimal(c, &0, 1, &0.0),
            "fmi3SetShiftFraction" => api.set_shift_fraction(c, &0, 1, &0, &10),
            "fmi3EvaluateDiscreteStates" => api.evaluate_discrete_states(c),
            "fmi3UpdateDiscreteStates" => {
                let r = api.update_discrete_states(c, &mut b1, &mut b2, &mut b3, &mut b4, &mut b5, &mut x);
                if r == fmi3OK {
                    assert!(!b1 && !b2 && !b3 && !b4 && !b5, "no discrete states, no time events");
                }
                r
            }
            "fmi3EnterContinuousTimeMode" => api.enter_continuous_time_mode(c),
            "fmi3CompletedIntegratorStep" => {
                let r = api.completed_integrator_step(c, true, &mut b1, &mut b2);
                if r == fmi3OK {
                    assert!(!b1 && !b2);
                }
                r
            }
            "fmi3SetTime" => api.set_time(c, t),
            "fmi3SetContinuousStates" => {
                // The current states, read first where that is allowed (a refused read would
                // enter terminated before the call under test).
                if standard("fmi3GetContinuousStates", inst.kind, s) == Some(true) {
                    let _ = api.get_continuous_states(c, buf.as_mut_ptr(), nx);
                }
                api.set_continuous_states(c, buf.as_ptr(), nx)
            }
            "fmi3GetContinuousStateDerivatives"
            | "fmi3GetEventIndicators"
            | "fmi3GetContinuousStates"
            | "fmi3GetNominalsOfContinuousStates" => {
                let n = if f == "fmi3GetEventIndicators" { nz } else { nx };
                let r = match f {
                    "fmi3GetContinuousStateDerivatives" => api.get_continuous_state_derivatives(c, buf.as_mut_ptr(), n),
                    "fmi3GetEventIndicators" => api.get_event_indicators(c, buf.as_mut_ptr(), n),
                    "fmi3GetContinuousStates" => api.get_continuous_states(c, buf.as_mut_ptr(), n),
                    _ => api.get_nominals_of_continuous_states(c, buf.as_mut_ptr(), n),
                };
                if r == fmi3OK {
                    assert!(buf[..n].iter().all(|x| x.is_finite()), "{}: {f}: non-finite {buf:?}", api.label());
                }
                r
            }
            "fmi3GetNumberOfEventIndicators" | "fmi3GetNumberOfContinuousStates" => {
                let mut n = usize::MAX;
                let r = if f.ends_with("Indicators") {
                    api.get_number_of_event_indicators(c, &mut n)
                } else {
                    api.get_number_of_continuous_states(c, &mut n)
                };
                if r == fmi3OK {
                    assert_eq!(n, if f.ends_with("Indicators") { nz } else { nx });
                }
                r
            }
            "fmi3EnterStepMode" => api.enter_step_mode(c),
            "fmi3GetOutputDerivatives" => {
                api.get_output_derivatives(c, &first_output(info), 1, &1, buf.as_mut_ptr(), 1)
            }
            "fmi3DoStep" => {
                let r = api.do_step(c, t, 0.01, false, &mut b1, &mut b2, &mut b3, &mut x);
                if r == fmi3OK {
                    assert!(!b1 && !b2 && !b3 && x == t + 0.01, "{}: DoStep out-values", api.label());
                }
                r
            }
            "fmi3ActivateModelPartition" => api.activate_model_partition(c, 0, t),
            _ => panic!("unknown function {f}"),
        }
    }
}

/// One cell of the grid: (kind, state, function, status, the messages it logged).
type Cell = (Kind, State, &'static str, St3, Vec<String>);

/// The whole (kind × state × function) grid on `api`: the cells, and where lv-fmi3 departs
/// from [`standard`] (function, kind, state, lv-fmi3 allows). Every other check is asserted.
fn grid(api: &dyn Api3) -> (Vec<Cell>, Vec<(&'static str, Kind, State, bool)>) {
    let (mut cells, mut departures) = (vec![], vec![]);
    let kinds: Vec<Kind> = Kind::ALL.into_iter().filter(|k| *k != Kind::Me || api.info().model_exchange).collect();
    for kind in kinds {
        for &s in kind.states() {
            for f in FUNCS3 {
                let mut inst = Inst3::new(api, kind);
                let t = enter_state3(&inst, s);
                let n0 = inst.n_log();
                let r = call_valid(&mut inst, f, t, s);
                let new = inst.entries_since(n0);
                let ctx =
                    format!("{} ({}): {f} in state {}: got {r:?}; log {new:?}", api.label(), kind.name(), s.name());
                let errors: Vec<_> = new.iter().filter(|e| e.status == fmi3Error as i32).collect();
                assert!(r == fmi3OK || r == fmi3Error, "{ctx}");
                assert_eq!(r == fmi3Error, !errors.is_empty(), "every fmi3Error and only those logged: {ctx}");
                let msg = errors.last().map(|e| e.message.clone()).unwrap_or_default();
                let refused_by_mask = msg.contains("not allowed in state");
                if r == fmi3Error {
                    assert!(msg.starts_with(f), "the message does not start with {f}: {ctx}");
                }
                if refused_by_mask {
                    assert!(msg.contains(s.name()), "the refusal does not name the state: {ctx}");
                }
                match standard(f, kind, s) {
                    None => assert_eq!(r, fmi3OK, "{ctx}"),
                    Some(true) if unsupported(f) || refused_by_design(api, f, s) => assert_eq!(r, fmi3Error, "{ctx}"),
                    Some(true) if r == fmi3OK => {}
                    Some(true) => {
                        assert!(refused_by_mask, "{ctx}");
                        departures.push((f, kind, s, false));
                    }
                    // Refused (by the mask, or as unsupported / eventModeUsed = false).
                    Some(false) if r == fmi3Error => {}
                    Some(false) => departures.push((f, kind, s, true)),
                }
                cells.push((kind, s, f, r, new.into_iter().map(|e| e.message).collect()));
            }
        }
    }
    (cells, departures)
}

fn assert_deviations(api: &dyn Api3, mut found: Vec<(&'static str, Kind, State, bool)>) {
    let mut listed: Vec<_> =
        DEVIATIONS.iter().copied().filter(|d| d.1 != Kind::Me || api.info().model_exchange).collect();
    let key = |d: &(&str, Kind, State, bool)| format!("{} {:?} {:?}", d.0, d.1, d.2);
    found.sort_by_key(key);
    listed.sort_by_key(key);
    assert_eq!(found, listed, "{}: lv-fmi3's departures from the FMI 3.0 table", api.label());
}

#[test]
fn every_function_in_every_state_follows_the_standard() {
    let mut n = 0;
    for api in glues() {
        let (cells, found) = grid(&*api);
        assert_deviations(&*api, found);
        n += cells.len();
    }
    let states: usize = Kind::ALL.iter().map(|k| k.states().len()).sum();
    assert!(glues().iter().all(|g| g.info().model_exchange), "every registered FMU has Model Exchange");
    assert_eq!(n, FMUS.len() * states * 75);
    println!("{n} (FMU, interface, state, function) FMI 3.0 calls checked, {} documented deviations", DEVIATIONS.len());
}

#[test]
fn no_deviation_from_the_standard() {
    for api in glues() {
        let (_, found) = grid(&*api);
        assert!(found.is_empty(), "{}: {found:?}", api.label());
    }
}

/// The blob of the instance's current FMU state (GetFMUState, serialized, freed).
fn current_blob(inst: &Inst3) -> Vec<u8> {
    let st = inst.get_state();
    let b = inst.serialize(st);
    inst.free_state(st);
    b
}

/// FMI 3.0.2 section 2.3.1 in every state each interface reaches: an fmi3Error of a wrong-state
/// call, of a refused argument and of a refused value enters terminated; the values of before
/// the call are readable there; fmi3SetFMUState gives back the very state of before (the same
/// blob), fmi3Reset gives instantiated. Returns the number of errors checked.
fn errors_terminate(api: &dyn Api3) -> usize {
    let mut n = 0;
    let kinds: Vec<Kind> = Kind::ALL.into_iter().filter(|k| *k != Kind::Me || api.info().model_exchange).collect();
    for kind in kinds {
        for &s in kind.states() {
            for cause in ["wrong state", "NULL argument", "unknown value reference"] {
                let inst = Inst3::new(api, kind);
                enter_state3(&inst, s);
                let ctx = format!("{} ({}) in {}: {cause}", api.label(), kind.name(), s.name());
                let getters = s != State::Instantiated;
                let setters = !matches!(s, State::Terminated);
                if cause == "unknown value reference" && !setters {
                    continue;
                }
                let before =
                    if getters { Some(inst.all_reals().unwrap_or_else(|e| panic!("{ctx}: {e:?}"))) } else { None };
                let blob = current_blob(&inst);
                let saved = inst.get_state();
                let (c, x) = (inst.c, 0.5);
                let r = unsafe {
                    match cause {
                        "wrong state" if s == State::InitializationMode => {
                            api.enter_initialization_mode(c, false, 0.0, 0.0, false, 0.0)
                        }
                        "wrong state" => api.exit_initialization_mode(c),
                        "NULL argument" => api.get_fmu_state(c, null_mut()),
                        _ => api.set_float64(c, &9999, 1, &x, 1),
                    }
                };
                assert_eq!(r, fmi3Error, "{ctx}");
                inst.probe_terminated().unwrap_or_else(|e| panic!("{ctx}: {e}"));
                let after = inst.all_reals().unwrap_or_else(|e| panic!("{ctx}: no getter in terminated: {e:?}"));
                if let Some(b) = before {
                    assert_eq!(after, b, "{ctx}: the values of before the call");
                }
                // Recovery: fmi3SetFMUState (every state), then fmi3Reset after a second error.
                inst.restore(saved);
                assert_eq!(current_blob(&inst), blob, "{ctx}: fmi3SetFMUState restores the state of before");
                inst.free_state(saved);
                assert_eq!(unsafe { api.get_fmu_state(c, null_mut()) }, fmi3Error);
                inst.probe_terminated().unwrap_or_else(|e| panic!("{ctx}: {e}"));
                assert_eq!(unsafe { api.reset(c) }, fmi3OK, "{ctx}");
                assert_eq!(inst.enter(None), fmi3OK, "{ctx}: fmi3Reset gives instantiated");
                n += 1;
            }
        }
    }
    n
}

#[test]
fn errors_enter_terminated() {
    let n: usize = glues().iter().map(|g| errors_terminate(&**g)).sum();
    // Per FMU: CS 4 states × 3 causes, CS with eventModeUsed and ME 5 × 3 each, but no set in
    // terminated.
    assert_eq!(n, FMUS.len() * (11 + 14 + 14));
    println!("{n} fmi3Errors entered terminated, values kept, recovered by SetFMUState and Reset");
}

/// A blob labelled with the error state lv-fmi3 entered before it followed section 2.3.1 is
/// restored as terminated.
#[test]
fn a_blob_of_the_former_error_state_restores_as_terminated() {
    for api in glues() {
        let inst = Inst3::new(&*api, Kind::Cs);
        enter_state3(&inst, State::StepMode);
        let before = inst.all_reals().unwrap();
        inst.relabel(State::Error);
        inst.probe_terminated().unwrap_or_else(|e| panic!("{}: {e}", api.label()));
        assert_eq!(inst.all_reals().unwrap(), before);
    }
}

#[test]
fn packaged_fmi3_binaries_behave_as_the_glue() {
    for (glue, id) in glues().into_iter().zip(FMUS.iter().map(|f| f.id)) {
        let Some(path) = fmu3_binary(id) else {
            println!(
                "SKIPPED: {}/lib{id}.so not found (run `lvfmu build` or set LV_FMU3_BINARY_DIR)",
                fmi3_dir().display()
            );
            continue;
        };
        let lib = Lib3::open(&path, glue.info()).unwrap();
        let (a, da) = grid(&lib);
        let (b, db) = grid(&*glue);
        assert_eq!(da, db);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x, y, "{id}: the exported fmi3 symbols differ from the glue");
        }
        let (ra, rb) = (argument_refusals(&lib), argument_refusals(&*glue));
        assert_eq!(ra, rb, "{id}: the refusals' messages differ");
        println!("{id}: {} FMI 3.0 calls through {} identical to the glue", a.len() + ra.len(), path.display());
    }
}

#[test]
fn argument_refusals_name_the_argument() {
    for api in glues() {
        let msgs = argument_refusals(&*api);
        assert!(msgs.len() > 30, "{}", msgs.len());
    }
}

/// `r` is fmi3Error and the new log lines' last error contains every needle; returns it.
fn refused(inst: &Inst3, n0: usize, r: St3, needles: &[&str]) -> String {
    let new = inst.entries_since(n0);
    assert_eq!(r, fmi3Error, "{}: expected a refusal naming {needles:?}; log {new:?}", inst.api.label());
    let m = new.iter().rev().find(|e| e.status == fmi3Error as i32).map(|e| e.message.clone()).unwrap_or_default();
    for n in needles {
        assert!(m.contains(n), "{}: message {m:?} does not contain {n:?}", inst.api.label());
    }
    m
}

/// Refused arguments (each fmi3Error with a message naming the problem, nothing changed; the
/// instance terminated, recovered by fmi3SetFMUState); returns the messages (the binaries must
/// give the same).
fn argument_refusals(api: &dyn Api3) -> Vec<String> {
    let mut out = vec![];
    let info = api.info();
    // Out of range parameters, in instantiated: named with their range.
    let a = Inst3::new(api, Kind::Cs);
    let instantiated = a.get_state();
    // Scalars (an array's out-of-range element is refused the same way: tests/fmi3_arrays.rs).
    for v in info
        .variables
        .iter()
        .filter(|v| v.ty == VarType::Real && v.causality == Causality::Parameter && v.array.is_none())
    {
        if let Some(max) = v.max {
            let n = a.n_log();
            let r = a.set(v.name, max + 1.0 + max.abs());
            out.push(refused(&a, n, r, &["fmi3SetFloat64", v.name, "outside its range"]));
            a.probe_terminated().unwrap_or_else(|e| panic!("{}: {e}", api.label()));
            a.restore(instantiated);
        }
    }
    a.free_state(instantiated);
    drop(a);
    let inst = Inst3::new(api, Kind::Cs);
    let t = enter_state3(&inst, State::StepMode);
    let c = inst.c;
    let before = inst.all_reals().unwrap();
    let reals = inst.vrs_of(VarType::Real);
    let input = settable_real(info);
    let (vr, mut x) = (reals[0], 0.0);
    let saved = inst.get_state();
    // Each refusal: the message; terminated (FMI 3.0.2 section 2.3.1) with the values of before
    // readable; fmi3SetFMUState back to step mode.
    let mut chk = |n: usize, r: St3, needles: &[&str]| {
        out.push(refused(&inst, n, r, needles));
        inst.probe_terminated().unwrap_or_else(|e| panic!("{}: {needles:?}: {e}", api.label()));
        assert_eq!(inst.all_reals().unwrap(), before, "{}: {needles:?}: a refused call changed a value", api.label());
        inst.restore(saved);
    };
    unsafe {
        let n = inst.n_log();
        chk(n, api.get_float64(c, null(), 1, &mut x, 1), &["fmi3GetFloat64", "valueReferences[]", "NULL"]);
        let n = inst.n_log();
        chk(n, api.get_float64(c, &vr, 1, null_mut(), 1), &["fmi3GetFloat64", "values[]", "NULL"]);
        let n = inst.n_log();
        chk(n, api.set_float64(c, &input.vr, 1, null(), 1), &["fmi3SetFloat64", "values[]", "NULL"]);
        let n = inst.n_log();
        chk(n, api.set_boolean(c, null(), 2, [true; 2].as_ptr(), 2), &["fmi3SetBoolean", "NULL"]);
        let n = inst.n_log();
        chk(n, api.get_int8(c, null(), 1, [0i8].as_mut_ptr(), 1), &["fmi3GetInt8", "NULL"]);
        // nValues ≠ nValueReferences.
        for (nv, f) in [(2usize, "fmi3GetFloat64"), (0, "fmi3SetFloat64"), (3, "fmi3GetUInt64")] {
            let n = inst.n_log();
            let mut b = [0.0f64; 4];
            let r = match f {
                "fmi3GetFloat64" => api.get_float64(c, &vr, 1, b.as_mut_ptr(), nv),
                "fmi3SetFloat64" => api.set_float64(c, &input.vr, 1, b.as_ptr(), nv),
                _ => api.get_uint64(c, &vr, 1, [0u64; 4].as_mut_ptr(), nv),
            };
            chk(n, r, &[f, &format!("nValues = {nv}"), "nValueReferences = 1"]);
        }
        // Unknown value references (alone, or after a valid one: nothing stored).
        for bad in [9999u32, u32::MAX, reals.iter().max().unwrap() + 1] {
            let n = inst.n_log();
            chk(
                n,
                api.get_float64(c, &bad, 1, &mut x, 1),
                &["fmi3GetFloat64", "unknown value reference", &bad.to_string()],
            );
            let n = inst.n_log();
            chk(n, api.set_int32(c, &bad, 1, &1, 1), &["fmi3SetInt32", "unknown value reference"]);
            let n = inst.n_log();
            chk(
                n,
                api.get_string(c, &bad, 1, [null(); 1].as_mut_ptr(), 1),
                &["fmi3GetString", "unknown value reference"],
            );
        }
        let n = inst.n_log();
        let r = api.set_float64(c, [input.vr, 9999].as_ptr(), 2, [0.125, 1.0].as_ptr(), 2);
        chk(n, r, &["unknown value reference 9999"]);
        // Wrong type.
        let n = inst.n_log();
        chk(n, api.get_int32(c, &input.vr, 1, &mut 0, 1), &["fmi3GetInt32", input.name]);
        let n = inst.n_log();
        chk(n, api.set_float32(c, &input.vr, 1, &1.0, 1), &["fmi3SetFloat32", input.name]);
        // A fixed parameter after initialization.
        let fixed = info.variables.iter().find(|v| {
            v.causality == Causality::Parameter && v.variability == Variability::Fixed && v.ty == VarType::Real
        });
        if let Some(p) = fixed {
            let n = inst.n_log();
            chk(n, api.set_float64(c, &p.vr, 1, &p.start.unwrap(), 1), &[p.name, "cannot be set in state stepMode"]);
        }
        // Step sizes and communication points; NULL out-pointers of DoStep.
        let (mut a, mut b, mut e, mut l) = (false, false, false, 0.0);
        for h in [0.0, -0.01, -1e300, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let n = inst.n_log();
            let r = api.do_step(c, t, h, false, &mut a, &mut b, &mut e, &mut l);
            chk(n, r, &["fmi3DoStep", "communicationStepSize", "> 0"]);
        }
        for tt in [0.0, t + 0.01, t - 1e-6, -1.0, f64::NAN, 1e300] {
            let n = inst.n_log();
            let r = api.do_step(c, tt, 0.01, false, &mut a, &mut b, &mut e, &mut l);
            chk(n, r, &["fmi3DoStep", "currentCommunicationPoint", "does not match"]);
        }
        let n = inst.n_log();
        chk(n, api.do_step(c, t, 0.01, false, null_mut(), &mut b, &mut e, &mut l), &["eventHandlingNeeded is NULL"]);
        let n = inst.n_log();
        chk(n, api.do_step(c, t, 0.01, false, &mut a, &mut b, &mut e, null_mut()), &["lastSuccessfulTime is NULL"]);
        // Partial derivatives: counts.
        let (u, k) = (first_output(info), input.vr);
        let n = inst.n_log();
        let r = api.get_directional_derivative(c, &u, 1, &k, 1, [1.0; 2].as_ptr(), 2, &mut x, 1);
        chk(n, r, &["fmi3GetDirectionalDerivative", "nSeed = 2"]);
        // FMU states.
        let n = inst.n_log();
        chk(n, api.get_fmu_state(c, null_mut()), &["fmi3GetFMUState", "NULL"]);
        let n = inst.n_log();
        chk(n, api.set_fmu_state(c, null_mut()), &["fmi3SetFMUState", "NULL"]);
        let n = inst.n_log();
        chk(n, api.free_fmu_state(c, null_mut()), &["fmi3FreeFMUState", "NULL"]);
        let mut not_a_state = [0u64; 16];
        let n = inst.n_log();
        chk(n, api.set_fmu_state(c, not_a_state.as_mut_ptr().cast()), &["fmi3SetFMUState", "not an FMU state"]);
        let st = inst.get_state();
        let blob = inst.serialize(st);
        let n = inst.n_log();
        let mut small = vec![0u8; blob.len() - 1];
        chk(n, api.serialize_fmu_state(c, st, small.as_mut_ptr(), small.len()), &["too small"]);
        let n = inst.n_log();
        chk(n, api.serialized_fmu_state_size(c, st, null_mut()), &["size is NULL"]);
        inst.free_state(st);
        let mut s2: fmi3FMUState = null_mut();
        let n = inst.n_log();
        chk(n, api.deserialize_fmu_state(c, null(), 10, &mut s2), &["serializedState[]", "NULL"]);
        let n = inst.n_log();
        chk(n, api.deserialize_fmu_state(c, blob.as_ptr(), blob.len() - 3, &mut s2), &["fmi3DeserializeFMUState"]);
        let mut flipped = blob.clone();
        flipped[20] ^= 0x40;
        let n = inst.n_log();
        chk(n, api.deserialize_fmu_state(c, flipped.as_ptr(), flipped.len(), &mut s2), &["checksum"]);
        // The same blob marked as written by the FMI 2.0 interface (flag bit 4 cleared).
        let mut v2 = blob.clone();
        v2[state_byte_offset(&blob) + 1] &= !0x10;
        reseal(&mut v2);
        let n = inst.n_log();
        chk(n, api.deserialize_fmu_state(c, v2.as_ptr(), v2.len(), &mut s2), &["fmi3DeserializeFMUState", "FMI 2.0"]);
        assert!(s2.is_null());
        // Everything above was refused without changing anything: stepping continues.
        inst.free_state(saved);
        assert_eq!(inst.all_reals().unwrap(), before, "a refused call changed a value");
        assert_eq!(inst.step(t, 0.01).0, fmi3OK, "{}", inst.last_error());
    }
    drop(inst);
    // Instantiate refusals, NULL and foreign instances.
    let log = Log::default();
    let tok = CString::new(token(info)).unwrap();
    let (env, lg) = (environment3(&log), Some(logger3()));
    unsafe {
        for (name, t, needle) in [
            (null(), tok.as_ptr(), "instanceName is NULL"),
            (c"".as_ptr(), tok.as_ptr(), "instanceName is empty"),
            (c"x".as_ptr(), null(), "instantiationToken is NULL"),
            (c"x".as_ptr(), c"{bad}".as_ptr(), "does not match"),
        ] {
            let c =
                api.instantiate_co_simulation(name, t, null(), false, false, false, false, null(), 0, env, lg, None);
            assert!(c.is_null());
            let m = log.entries().last().unwrap().message.clone();
            assert!(m.contains(needle), "{m}");
            out.push(m);
        }
        let c = api.instantiate_co_simulation(
            c"x".as_ptr(),
            tok.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            2,
            env,
            lg,
            None,
        );
        assert!(c.is_null());
        out.push(log.entries().last().unwrap().message.clone());
        assert!(out.last().unwrap().contains("requiredIntermediateVariables is NULL"));
        api.free_instance(null_mut());
        let (mut a, mut l) = (false, 0.0);
        assert_eq!(
            api.do_step(null_mut(), 0.0, 0.01, false, &mut a, &mut a.clone(), &mut a.clone(), &mut l),
            fmi3Error
        );
        let mut junk = [0u64; 64];
        assert_eq!(api.reset(junk.as_mut_ptr().cast()), fmi3Error);
        assert_eq!(api.get_float64(null_mut(), null(), 0, null_mut(), 0), fmi3Error);
    }
    out
}
