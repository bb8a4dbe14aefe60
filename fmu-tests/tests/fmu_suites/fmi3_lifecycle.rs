//! Instantiation, the Co-Simulation and Model Exchange life cycles, doStep's out-values, event
//! mode in Co-Simulation, failures and panics, through lv-fmi3's generic glue.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use lv_fmi3::glue as g;
use lv_fmi3::lv_model_description::token;
use lv_fmi3::types::*;
use lv_fmi3::State;
use lv_fmu_tests::demo3::*;
use std::ffi::CString;
use std::ptr::{null, null_mut};

fn env(log: &Log) -> fmi3InstanceEnvironment {
    log as *const Log as *mut std::ffi::c_void
}

#[test]
fn instantiate_checks_token_interface_and_name() {
    let log = Log::default();
    let name = CString::new("i").unwrap();
    let bad = CString::new("{00000000-bad}").unwrap();
    let good = CString::new(token(&INFO)).unwrap();
    let c = unsafe {
        g::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            bad.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            env(&log),
            Some(logger),
            None,
        )
    };
    assert!(c.is_null());
    let msg = log.last();
    assert!(msg.contains("{00000000-bad}") && msg.contains(&token(&INFO)), "{msg}");
    // Model Exchange on a Co-Simulation-only table.
    let cs_tok = CString::new(token(&CS_INFO)).unwrap();
    let c = unsafe {
        g::instantiate_model_exchange::<CsOnly>(
            name.as_ptr(),
            cs_tok.as_ptr(),
            null(),
            false,
            false,
            env(&log),
            Some(logger),
        )
    };
    assert!(c.is_null());
    assert!(log.last().contains("Model Exchange is not supported by cs_only"), "{}", log.last());
    // Scheduled Execution: never.
    let c = unsafe {
        g::instantiate_scheduled_execution::<Lag>(
            name.as_ptr(),
            good.as_ptr(),
            null(),
            false,
            false,
            env(&log),
            Some(logger),
            None,
            None,
            None,
        )
    };
    assert!(c.is_null());
    assert!(log.last().contains("Scheduled Execution is not supported"), "{}", log.last());
    // NULL name; a NULL logger is allowed (no message).
    let c = unsafe {
        g::instantiate_co_simulation::<Lag>(
            null(),
            good.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            env(&log),
            Some(logger),
            None,
        )
    };
    assert!(c.is_null() && log.last().contains("instanceName is NULL"));
    let c = unsafe {
        g::instantiate_co_simulation::<Lag>(
            name.as_ptr(),
            good.as_ptr(),
            null(),
            false,
            false,
            false,
            false,
            null(),
            0,
            null_mut(),
            None,
            None,
        )
    };
    assert!(!c.is_null());
    assert_eq!(unsafe { g::terminate::<Lag>(c) }, ERR, "instantiated: terminate not allowed");
    unsafe { g::free_instance::<Lag>(c) };
    // NULL instance: fmi3Error, no crash; void functions do nothing.
    assert_eq!(unsafe { g::reset::<Lag>(null_mut()) }, ERR);
    unsafe { g::free_instance::<Lag>(null_mut()) };
    assert_eq!(unsafe { std::ffi::CStr::from_ptr(g::get_version()) }, c"3.0");
}

#[test]
fn co_simulation_life_cycle_and_do_step_out_values() {
    let f = Fmu::<Lag>::cs(false);
    assert_eq!(f.state(), State::Instantiated);
    assert_eq!(f.set(VR_U, 2.0), OK);
    assert_eq!(unsafe { g::enter_initialization_mode::<Lag>(f.c, true, 1e-6, 0.0, true, 1.0) }, OK);
    assert_eq!(f.get(VR_Y), (OK, 1.0 + 0.5 * 2.0), "initial unknowns computed in initialization mode");
    assert_eq!(unsafe { g::exit_initialization_mode::<Lag>(f.c) }, OK);
    assert_eq!(f.state(), State::StepMode);
    let (r, e, term, early, last) = f.step(0.0, 0.5);
    assert_eq!((r, e, term, early, last), (OK, false, false, false, 0.5));
    assert!((f.get(VR_X).1 - (1.0 + 0.5 * (-1.0 + 2.0))).abs() < 1e-15);
    // Direct feedthrough: y follows u at once.
    assert_eq!(f.set(VR_U, 0.0), OK);
    assert_eq!(f.get(VR_Y).1, f.get(VR_X).1);
    // Time mismatch and h <= 0: refused, nothing changed, lastSuccessfulTime = the FMU's time;
    // every fmi3Error enters terminated (FMI 3.0.2 section 2.3.1): fmi3SetFMUState recovers.
    let saved = f.get_state();
    let x = f.get(VR_X);
    let (r, .., last) = f.step(0.4, 0.1);
    assert_eq!((r, last, f.state()), (ERR, 0.5, State::Terminated));
    assert!(f.log.last().contains("does not match the FMU's time 0.5"), "{}", f.log.last());
    assert_eq!(f.get(VR_X), x, "the values before the call stay readable in terminated");
    assert_eq!(f.step(0.5, 0.1).0, ERR, "no step in terminated");
    assert!(f.log.last().contains("fmi3DoStep: not allowed in state terminated"), "{}", f.log.last());
    let restore = |f: &Fmu<Lag>| {
        assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, saved) }, OK);
        assert_eq!(f.state(), State::StepMode);
    };
    restore(&f);
    assert_eq!(f.step(0.5, 0.0).0, ERR);
    assert_eq!(f.state(), State::Terminated);
    restore(&f);
    assert_eq!(f.step(0.5, 1.0).0, ERR, "beyond stopTime");
    restore(&f);
    // NULL out-pointers are refused.
    let r = unsafe { g::do_step::<Lag>(f.c, 0.5, 0.1, false, null_mut(), null_mut(), null_mut(), null_mut()) };
    assert_eq!((r, f.state()), (ERR, State::Terminated));
    assert!(f.log.last().contains("eventHandlingNeeded is NULL"));
    restore(&f);
    // A model error: terminated, lastSuccessfulTime stays at the time reached, the values of
    // before the step readable.
    assert_eq!(f.set(VR_FAIL, 1.0), OK);
    let (r, .., last) = f.step(0.5, 0.1);
    assert_eq!((r, last, f.state()), (ERR, 0.5, State::Terminated));
    assert!(f.log.last().contains("fail > 0") && f.log.last().contains("now in state terminated"));
    assert_eq!(f.get(VR_X), x, "getters in terminated: the values before the call");
    assert_eq!(f.get(VR_FAIL), (OK, 1.0));
    f.free_state(saved);
    assert_eq!(unsafe { g::reset::<Lag>(f.c) }, OK);
    assert_eq!(f.state(), State::Instantiated);
    assert_eq!(f.get(VR_FAIL).0, ERR, "instantiated: no getters");
    assert_eq!(f.state(), State::Terminated, "a refused getter terminates too");
    assert_eq!(unsafe { g::reset::<Lag>(f.c) }, OK);
    f.init(0.0);
    assert_eq!(f.get(VR_FAIL), (OK, 0.0), "reset: start values");
    assert_eq!(unsafe { g::terminate::<Lag>(f.c) }, OK);
    assert_eq!(f.state(), State::Terminated);
}

#[test]
fn co_simulation_with_event_mode() {
    let f = Fmu::<Lag>::cs(true);
    f.init(0.0);
    assert_eq!(f.state(), State::EventMode, "eventModeUsed: eventMode after initialization");
    let mut b = [true; 5];
    let mut next = f64::NAN;
    let [b0, b1, b2, b3, b4] = &mut b;
    let r = unsafe { g::update_discrete_states::<Lag>(f.c, b0, b1, b2, b3, b4, &mut next) };
    assert_eq!((r, b, next), (OK, [false; 5], 0.0));
    assert_eq!(unsafe { g::evaluate_discrete_states::<Lag>(f.c) }, OK, "event mode (FMI 3.0 section 2.3.5)");
    let in_event_mode = f.get_state();
    assert_eq!(f.step(0.0, 0.1).0, ERR, "no doStep in event mode");
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, in_event_mode) }, OK);
    f.free_state(in_event_mode);
    assert_eq!(unsafe { g::enter_step_mode::<Lag>(f.c) }, OK);
    assert_eq!(f.step(0.0, 0.1).0, OK);
    let in_step_mode = f.get_state();
    assert_eq!(unsafe { g::evaluate_discrete_states::<Lag>(f.c) }, ERR, "not in step mode");
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, in_step_mode) }, OK);
    f.free_state(in_step_mode);
    assert_eq!(unsafe { g::enter_event_mode::<Lag>(f.c) }, OK);
    assert_eq!(f.state(), State::EventMode);
    // Without eventModeUsed a CS instance never enters event mode.
    let h = Fmu::<Lag>::cs(false);
    h.init(0.0);
    assert_eq!(unsafe { g::enter_event_mode::<Lag>(h.c) }, ERR);
    assert!(h.log.last().contains("eventModeUsed = false"), "{}", h.log.last());
}

#[test]
fn model_exchange_life_cycle() {
    let f = Fmu::<Lag>::me();
    let mut n = 0usize;
    assert_eq!(unsafe { g::get_number_of_continuous_states::<Lag>(f.c, &mut n) }, OK);
    assert_eq!(n, 1);
    assert_eq!(unsafe { g::get_number_of_event_indicators::<Lag>(f.c, &mut n) }, OK);
    assert_eq!(n, 1);
    assert_eq!(f.set(VR_U, 3.0), OK);
    assert_eq!(unsafe { g::enter_initialization_mode::<Lag>(f.c, false, 0.0, 0.0, false, 0.0) }, OK);
    // FMI 3.0.2 lists the nominals, states and derivatives from initialization mode on.
    let mut nom = [0.0];
    assert_eq!(unsafe { g::get_nominals_of_continuous_states::<Lag>(f.c, nom.as_mut_ptr(), 1) }, OK);
    assert_eq!(nom, [2.0]);
    let (mut x, mut dx) = ([f64::NAN], [f64::NAN]);
    assert_eq!(unsafe { g::get_continuous_states::<Lag>(f.c, x.as_mut_ptr(), 1) }, OK);
    assert_eq!(x, [1.0], "x0 in initialization mode");
    assert_eq!(unsafe { g::get_continuous_state_derivatives::<Lag>(f.c, dx.as_mut_ptr(), 1) }, OK);
    assert_eq!(dx, [-1.0 + 3.0], "the initial derivative in initialization mode");
    assert_eq!(unsafe { g::exit_initialization_mode::<Lag>(f.c) }, OK);
    assert_eq!(f.state(), State::EventMode);
    assert_eq!(unsafe { g::enter_continuous_time_mode::<Lag>(f.c) }, OK);
    assert_eq!(unsafe { g::set_time::<Lag>(f.c, 0.25) }, OK);
    assert_eq!(unsafe { g::set_continuous_states::<Lag>(f.c, [2.0].as_ptr(), 1) }, OK);
    assert_eq!(unsafe { g::get_continuous_state_derivatives::<Lag>(f.c, dx.as_mut_ptr(), 1) }, OK);
    assert_eq!(dx, [-2.0 + 3.0]);
    assert_eq!(f.get(VR_DER_X), (OK, 1.0), "the derivative variable follows the states");
    assert_eq!(f.get(VR_Y), (OK, 2.0 + 0.5 * 3.0));
    assert_eq!(f.get(VR_TIME), (OK, 0.25));
    let mut z = [f64::NAN];
    assert_eq!(unsafe { g::get_event_indicators::<Lag>(f.c, z.as_mut_ptr(), 1) }, OK);
    assert_eq!(z, [1.5]);
    let in_ct_mode = f.get_state();
    assert_eq!(unsafe { g::get_continuous_states::<Lag>(f.c, x.as_mut_ptr(), 2) }, ERR, "wrong nx");
    assert!(f.log.last().contains("nContinuousStates = 2, but lag has 1"), "{}", f.log.last());
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, in_ct_mode) }, OK);
    f.free_state(in_ct_mode);
    let (mut e, mut t) = (true, true);
    assert_eq!(unsafe { g::completed_integrator_step::<Lag>(f.c, false, &mut e, &mut t) }, OK);
    assert_eq!((e, t), (false, false));
    assert_eq!(unsafe { g::enter_event_mode::<Lag>(f.c) }, OK);
    // SetTime belongs to continuous-time mode only (FMI 3.0.2 section 3.2.1): refused in event
    // mode, which enters terminated; fmi3SetFMUState of a saved event-mode state recovers.
    let saved = f.get_state();
    assert_eq!(unsafe { g::set_time::<Lag>(f.c, 0.5) }, ERR);
    assert!(f.log.last().contains("fmi3SetTime: not allowed in state eventMode"), "{}", f.log.last());
    assert_eq!(f.state(), State::Terminated);
    assert_eq!(unsafe { g::get_continuous_states::<Lag>(f.c, x.as_mut_ptr(), 1) }, OK);
    assert_eq!(x, [2.0], "terminated: the states before the call");
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, saved) }, OK);
    assert_eq!(f.state(), State::EventMode);
    f.free_state(saved);
    assert_eq!(unsafe { g::terminate::<Lag>(f.c) }, OK);
    // A model error in the derivatives: terminated; the states and values stay readable.
    let h = Fmu::<Lag>::me();
    h.init(0.0);
    assert_eq!(h.set(VR_FAIL, 1.0), OK);
    assert_eq!(unsafe { g::get_continuous_state_derivatives::<Lag>(h.c, dx.as_mut_ptr(), 1) }, ERR);
    assert_eq!(h.state(), State::Terminated);
    assert_eq!(unsafe { g::get_continuous_states::<Lag>(h.c, x.as_mut_ptr(), 1) }, OK);
    assert_eq!((x, h.get(VR_X)), ([1.0], (OK, 1.0)));
    let mut n = 0usize;
    assert_eq!(unsafe { g::get_number_of_continuous_states::<Lag>(h.c, &mut n) }, ERR, "instantiated, event mode only");
    assert_eq!(unsafe { g::reset::<Lag>(h.c) }, OK);
    assert_eq!(h.state(), State::Instantiated);
}

#[test]
fn model_without_states_answers_nx_zero() {
    let f = Fmu::<Me0>::me();
    f.init(0.0);
    let mut n = 7usize;
    assert_eq!(unsafe { g::get_number_of_continuous_states::<Me0>(f.c, &mut n) }, OK);
    assert_eq!(n, 0);
    assert_eq!(unsafe { g::get_continuous_states::<Me0>(f.c, null_mut(), 0) }, OK);
    assert_eq!(unsafe { g::get_nominals_of_continuous_states::<Me0>(f.c, null_mut(), 0) }, OK);
    assert_eq!(unsafe { g::get_continuous_state_derivatives::<Me0>(f.c, null_mut(), 0) }, OK);
    assert_eq!(unsafe { g::get_event_indicators::<Me0>(f.c, null_mut(), 0) }, OK);
    assert_eq!(unsafe { g::enter_continuous_time_mode::<Me0>(f.c) }, OK);
    assert_eq!(unsafe { g::set_continuous_states::<Me0>(f.c, null(), 0) }, OK);
    assert_eq!(f.set(0, 4.0), OK);
    assert_eq!(f.get(1), (OK, 8.0));
}

#[test]
fn a_panic_in_the_model_is_fatal_logged_and_contained() {
    let f = Fmu::<Lag>::cs(false);
    f.init(0.0);
    assert_eq!(f.set_bool(VR_PANIC, true), OK);
    let (r, ..) = f.step(0.0, 0.1);
    assert_eq!(r, fmi3Status::fmi3Fatal);
    assert_eq!(f.state(), State::Fatal);
    let last = f.log.0.borrow().last().cloned().unwrap();
    assert_eq!(last.0, fmi3Status::fmi3Fatal);
    assert!(
        last.2.contains("fmi3DoStep: internal error (panic caught at the FMI boundary): ")
            && last.2.contains("do_panic is set"),
        "{}",
        last.2
    );
    assert_eq!(f.get(VR_X).0, ERR, "nothing but FreeInstance after fatal");
    let m = Fmu::<Lag>::me();
    m.init(0.0);
    assert_eq!(m.set_bool(VR_PANIC, true), OK);
    let mut dx = [0.0];
    assert_eq!(unsafe { g::get_continuous_state_derivatives::<Lag>(m.c, dx.as_mut_ptr(), 1) }, fmi3Status::fmi3Fatal);
}

#[test]
fn set_debug_logging_filters_all_but_errors() {
    let f = Fmu::<Lag>::cs(false);
    let cat = CString::new("logAll").unwrap();
    let bad = CString::new("nope").unwrap();
    assert_eq!(unsafe { g::set_debug_logging::<Lag>(f.c, true, 1, [bad.as_ptr()].as_ptr()) }, ERR);
    assert!(f.log.last().contains("unknown log category \"nope\""), "{}", f.log.last());
    assert_eq!(f.state(), State::Terminated);
    assert_eq!(unsafe { g::set_debug_logging::<Lag>(f.c, false, 0, null()) }, OK);
    assert_eq!(unsafe { g::reset::<Lag>(f.c) }, OK);
    f.log.clear();
    f.init(0.0);
    assert_eq!(f.log.len(), 0, "trace off");
    let saved = f.get_state();
    assert_eq!(f.step(0.0, -1.0).0, ERR);
    assert_eq!(f.log.len(), 1, "errors are always logged");
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, saved) }, OK);
    f.free_state(saved);
    assert_eq!(unsafe { g::set_debug_logging::<Lag>(f.c, true, 1, [cat.as_ptr()].as_ptr()) }, OK);
    f.log.clear();
    assert_eq!(f.step(0.0, 0.1).0, OK);
    assert!(f.logged("fmi3DoStep: t = 0, h = 0.1"), "{}", f.log.all());
}
