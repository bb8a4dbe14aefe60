//! Every mask: for each FMI 3.0 function with an instance and each state an instance of each
//! interface can reach, a call in a disallowed state returns fmi3Error and logs "not allowed",
//! and a call in an allowed state does not fail because of the state.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use lv_fmi3::glue as g;
use lv_fmi3::instance::masks;
use lv_fmi3::types::*;
use lv_fmi3::{Interface, State, FMI3_FUNCTIONS};
use lv_fmu_tests::demo3::*;
use std::ptr::{null, null_mut};

#[derive(Clone, Copy, Debug)]
enum Kind {
    Cs,
    CsEvents,
    Me,
}

fn fresh(kind: Kind) -> Fmu<Lag> {
    match kind {
        Kind::Cs => Fmu::cs(false),
        Kind::CsEvents => Fmu::cs(true),
        Kind::Me => Fmu::me(),
    }
}

/// A fresh instance of `kind` in state `s`, if that state is reachable for it.
fn in_state(kind: Kind, s: State) -> Option<Fmu<Lag>> {
    let f = fresh(kind);
    let me = matches!(kind, Kind::Me);
    let mut dx = [0.0];
    let mut fail = |f: &Fmu<Lag>| {
        if matches!(kind, Kind::CsEvents) {
            assert_eq!(unsafe { g::enter_step_mode::<Lag>(f.c) }, OK);
        }
        if me {
            unsafe { g::get_continuous_state_derivatives::<Lag>(f.c, dx.as_mut_ptr(), 1) }
        } else {
            f.step(0.0, 0.1).0
        }
    };
    match s {
        State::Instantiated => {}
        State::InitializationMode => {
            assert_eq!(unsafe { g::enter_initialization_mode::<Lag>(f.c, false, 0.0, 0.0, false, 0.0) }, OK);
        }
        State::EventMode if matches!(kind, Kind::Cs) => return None,
        State::EventMode => f.init(0.0),
        State::StepMode if me => return None,
        State::StepMode => {
            f.init(0.0);
            if matches!(kind, Kind::CsEvents) {
                assert_eq!(unsafe { g::enter_step_mode::<Lag>(f.c) }, OK);
            }
        }
        State::ContinuousTimeMode if !me => return None,
        State::ContinuousTimeMode => {
            f.init(0.0);
            assert_eq!(unsafe { g::enter_continuous_time_mode::<Lag>(f.c) }, OK);
        }
        // Entered after any fmi3Error (section 2.3.1): here a failed model callback.
        State::Terminated if me => {
            f.init(0.0);
            assert_eq!(f.set(VR_FAIL, 1.0), OK);
            assert_eq!(fail(&f), ERR);
        }
        State::Terminated => {
            f.init(0.0);
            assert_eq!(unsafe { g::terminate::<Lag>(f.c) }, OK);
        }
        State::Fatal => {
            f.init(0.0);
            assert_eq!(f.set_bool(VR_PANIC, true), OK);
            assert_eq!(fail(&f), fmi3Status::fmi3Fatal);
        }
        _ => return None,
    }
    assert_eq!(f.state(), s);
    Some(f)
}

/// A valid serialized state of an instance of `kind` (instantiated: restorable everywhere).
fn blob(kind: Kind) -> Vec<u8> {
    let f = fresh(kind);
    let s = f.get_state();
    let b = f.serialize(s);
    f.free_state(s);
    b
}

/// Calls `name` on `f` with arguments that are valid apart from the state.
fn call(name: &str, f: &Fmu<Lag>, bytes: &[u8]) -> fmi3Status {
    let c = f.c;
    let (mut n, mut b1, mut b2, mut b3, mut b4, mut b5) = (0usize, false, false, false, false, false);
    let (mut x, mut t) = ([0.0f64; 1], 0.0f64);
    let mut st: fmi3FMUState = null_mut();
    let now = f.time();
    unsafe {
        match name {
            "fmi3SetDebugLogging" => g::set_debug_logging::<Lag>(c, true, 0, null()),
            "fmi3EnterInitializationMode" => g::enter_initialization_mode::<Lag>(c, false, 0.0, 0.0, false, 0.0),
            "fmi3ExitInitializationMode" => g::exit_initialization_mode::<Lag>(c),
            "fmi3EnterEventMode" => g::enter_event_mode::<Lag>(c),
            "fmi3Terminate" => g::terminate::<Lag>(c),
            "fmi3Reset" => g::reset::<Lag>(c),
            "fmi3GetFloat32" => g::get_float32::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetFloat64" => g::get_float64::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetInt8" => g::get_int8::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt8" => g::get_uint8::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetInt16" => g::get_int16::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt16" => g::get_uint16::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetInt32" => g::get_int32::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt32" => g::get_uint32::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetInt64" => g::get_int64::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetUInt64" => g::get_uint64::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetBoolean" => g::get_boolean::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetString" => g::get_string::<Lag>(c, null(), 0, null_mut(), 0),
            "fmi3GetBinary" => g::get_binary::<Lag>(c, null(), 0, null_mut(), null_mut(), 0),
            "fmi3GetClock" => g::get_clock::<Lag>(c, null(), 0, null_mut()),
            "fmi3SetFloat32" => g::set_float32::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetFloat64" => g::set_float64::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetInt8" => g::set_int8::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetUInt8" => g::set_uint8::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetInt16" => g::set_int16::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetUInt16" => g::set_uint16::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetInt32" => g::set_int32::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetUInt32" => g::set_uint32::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetInt64" => g::set_int64::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetUInt64" => g::set_uint64::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetBoolean" => g::set_boolean::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetString" => g::set_string::<Lag>(c, null(), 0, null(), 0),
            "fmi3SetBinary" => g::set_binary::<Lag>(c, null(), 0, null(), null(), 0),
            "fmi3SetClock" => g::set_clock::<Lag>(c, null(), 0, null()),
            "fmi3GetNumberOfVariableDependencies" => g::get_number_of_variable_dependencies::<Lag>(c, VR_Y, &mut n),
            "fmi3GetVariableDependencies" => {
                g::get_variable_dependencies::<Lag>(c, VR_X, null_mut(), null_mut(), null_mut(), null_mut(), 0)
            }
            "fmi3GetFMUState" => g::get_fmu_state::<Lag>(c, &mut st),
            "fmi3SetFMUState" | "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" => {
                // A state of this instance, taken (where allowed) in the same state.
                g::get_fmu_state::<Lag>(c, &mut st);
                let mut buf = vec![0u8; 4096];
                match name {
                    "fmi3SetFMUState" => g::set_fmu_state::<Lag>(c, st),
                    "fmi3SerializedFMUStateSize" => g::serialized_fmu_state_size::<Lag>(c, st, &mut n),
                    _ => g::serialize_fmu_state::<Lag>(c, st, buf.as_mut_ptr(), buf.len()),
                }
            }
            "fmi3FreeFMUState" => g::free_fmu_state::<Lag>(c, &mut st),
            "fmi3DeserializeFMUState" => g::deserialize_fmu_state::<Lag>(c, bytes.as_ptr(), bytes.len(), &mut st),
            "fmi3GetDirectionalDerivative" => {
                g::get_directional_derivative::<Lag>(c, null(), 0, null(), 0, null(), 0, null_mut(), 0)
            }
            "fmi3GetAdjointDerivative" => {
                g::get_adjoint_derivative::<Lag>(c, null(), 0, null(), 0, null(), 0, null_mut(), 0)
            }
            "fmi3EnterConfigurationMode" => g::enter_configuration_mode::<Lag>(c),
            "fmi3ExitConfigurationMode" => g::exit_configuration_mode::<Lag>(c),
            "fmi3GetIntervalDecimal" => g::get_interval_decimal::<Lag>(c, null(), 0, null_mut(), null_mut()),
            "fmi3GetIntervalFraction" => {
                g::get_interval_fraction::<Lag>(c, null(), 0, null_mut(), null_mut(), null_mut())
            }
            "fmi3GetShiftDecimal" => g::get_shift_decimal::<Lag>(c, null(), 0, null_mut()),
            "fmi3GetShiftFraction" => g::get_shift_fraction::<Lag>(c, null(), 0, null_mut(), null_mut()),
            "fmi3SetIntervalDecimal" => g::set_interval_decimal::<Lag>(c, null(), 0, null()),
            "fmi3SetIntervalFraction" => g::set_interval_fraction::<Lag>(c, null(), 0, null(), null()),
            "fmi3SetShiftDecimal" => g::set_shift_decimal::<Lag>(c, null(), 0, null()),
            "fmi3SetShiftFraction" => g::set_shift_fraction::<Lag>(c, null(), 0, null(), null()),
            "fmi3EvaluateDiscreteStates" => g::evaluate_discrete_states::<Lag>(c),
            "fmi3UpdateDiscreteStates" => {
                g::update_discrete_states::<Lag>(c, &mut b1, &mut b2, &mut b3, &mut b4, &mut b5, &mut t)
            }
            "fmi3EnterContinuousTimeMode" => g::enter_continuous_time_mode::<Lag>(c),
            "fmi3CompletedIntegratorStep" => g::completed_integrator_step::<Lag>(c, false, &mut b1, &mut b2),
            "fmi3SetTime" => g::set_time::<Lag>(c, now),
            "fmi3SetContinuousStates" => g::set_continuous_states::<Lag>(c, [0.3].as_ptr(), 1),
            "fmi3GetContinuousStateDerivatives" => g::get_continuous_state_derivatives::<Lag>(c, x.as_mut_ptr(), 1),
            "fmi3GetEventIndicators" => g::get_event_indicators::<Lag>(c, x.as_mut_ptr(), 1),
            "fmi3GetContinuousStates" => g::get_continuous_states::<Lag>(c, x.as_mut_ptr(), 1),
            "fmi3GetNominalsOfContinuousStates" => g::get_nominals_of_continuous_states::<Lag>(c, x.as_mut_ptr(), 1),
            "fmi3GetNumberOfEventIndicators" => g::get_number_of_event_indicators::<Lag>(c, &mut n),
            "fmi3GetNumberOfContinuousStates" => g::get_number_of_continuous_states::<Lag>(c, &mut n),
            "fmi3EnterStepMode" => g::enter_step_mode::<Lag>(c),
            "fmi3GetOutputDerivatives" => g::get_output_derivatives::<Lag>(c, null(), 0, null(), null_mut(), 0),
            "fmi3DoStep" => g::do_step::<Lag>(c, now, 0.01, false, &mut b1, &mut b2, &mut b3, &mut t),
            "fmi3ActivateModelPartition" => g::activate_model_partition::<Lag>(c, 0, 0.0),
            other => panic!("no call for {other}"),
        }
    }
}

#[test]
fn every_function_checks_its_mask() {
    let no_instance = [
        "fmi3GetVersion",
        "fmi3InstantiateModelExchange",
        "fmi3InstantiateCoSimulation",
        "fmi3InstantiateScheduledExecution",
    ];
    let (mut refused, mut accepted) = (0, 0);
    for kind in [Kind::Cs, Kind::CsEvents, Kind::Me] {
        let bytes = blob(kind);
        let interface = if matches!(kind, Kind::Me) { Interface::ModelExchange } else { Interface::CoSimulation };
        let bit = if matches!(kind, Kind::Me) { lv_fmu_core::abi::masks::ME } else { lv_fmu_core::abi::masks::CS };
        for name in FMI3_FUNCTIONS.iter().filter(|n| !no_instance.contains(n) && **n != "fmi3FreeInstance") {
            let mask = masks::of(name).unwrap_or_else(|| panic!("no mask for {name}"));
            for s in State::ALL {
                let Some(f) = in_state(kind, s) else { continue };
                assert!(State::reachable(interface).any(|r| r == s));
                f.log.clear();
                let r = call(name, &f, &bytes);
                let allowed = mask & bit != 0 && mask & s.bit() != 0;
                let said = f.logged(&format!("{name}: not allowed in state {}", s.name()));
                if allowed {
                    assert!(!said, "{kind:?} {name} in {}: refused although allowed: {}", s.name(), f.log.all());
                    accepted += 1;
                } else {
                    assert_eq!(r, ERR, "{kind:?} {name} in {}: {}", s.name(), f.log.all());
                    assert!(said, "{kind:?} {name} in {}: no message: {}", s.name(), f.log.all());
                    refused += 1;
                }
            }
        }
    }
    assert!(refused > 500 && accepted > 300, "refused {refused}, accepted {accepted}");
    assert!(no_instance.iter().all(|f| masks::of(f).is_none()));
}

#[test]
fn allowed_calls_succeed_where_the_function_is_supported() {
    // Spot checks that an allowed call is not only "not refused by the mask" but works.
    let f = in_state(Kind::Me, State::ContinuousTimeMode).unwrap();
    for name in
        ["fmi3SetContinuousStates", "fmi3GetContinuousStateDerivatives", "fmi3CompletedIntegratorStep", "fmi3SetTime"]
    {
        assert_eq!(call(name, &f, &[]), OK, "{name}: {}", f.log.all());
    }
    let f = in_state(Kind::Cs, State::StepMode).unwrap();
    for name in ["fmi3DoStep", "fmi3GetFloat64", "fmi3GetFMUState", "fmi3Terminate"] {
        assert_eq!(call(name, &f, &[]), OK, "{name}: {}", f.log.all());
    }
    // fmi3EvaluateDiscreteStates: event mode (FMI 3.0 section 2.3.5).
    let f = in_state(Kind::CsEvents, State::EventMode).unwrap();
    assert_eq!(call("fmi3EvaluateDiscreteStates", &f, &[]), OK, "{}", f.log.all());
    // Unsupported functions: fmi3Error naming the function, in an allowed state.
    for name in ["fmi3EnterConfigurationMode", "fmi3ActivateModelPartition", "fmi3GetOutputDerivatives"] {
        let f = in_state(Kind::Cs, State::StepMode).unwrap();
        assert_eq!(call(name, &f, &[]), ERR);
        assert!(f.log.last().starts_with(&format!("{name}: not supported")), "{}", f.log.last());
    }
    for name in ["fmi3GetIntervalDecimal", "fmi3GetShiftFraction", "fmi3SetIntervalDecimal", "fmi3SetShiftDecimal"] {
        let f = in_state(Kind::CsEvents, State::InitializationMode).unwrap();
        assert_eq!(call(name, &f, &[]), ERR);
        assert!(f.log.last().starts_with(&format!("{name}: not supported: lag has no clocks")), "{}", f.log.last());
    }
}
