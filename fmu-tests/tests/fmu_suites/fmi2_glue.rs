//! The generic glue driven through its public API with a physics-free test model.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::glue as g;
use lv_fmi2::types::fmi2Status::*;
use lv_fmi2::types::*;
use lv_fmi2::MachineState as S;
use lv_fmu_tests::demo::*;
use std::ffi::CString;

#[test]
fn instantiate_refusals_are_logged() {
    let (c, log) =
        instantiate_with(Some("a"), fmi2Type::fmi2CoSimulation, Some("{00000000-0000-0000-0000-000000000000}"), false);
    assert!(c.is_null());
    let msgs = log.0.lock().unwrap().clone();
    assert_eq!(msgs.len(), 1);
    assert!(msgs[0].message.contains("{00000000-0000-0000-0000-000000000000}"), "{msgs:?}");
    assert!(msgs[0].message.contains(&guid()), "{msgs:?}");
    assert_eq!(msgs[0].status, fmi2Error as i32);
    assert_eq!(msgs[0].category, "logStatusError");
    assert_eq!(msgs[0].instance, "a");

    let (c, log) = instantiate_with(Some("a"), fmi2Type::fmi2ModelExchange, Some(&guid()), false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].message.contains("ModelExchange is not supported"));

    let (c, log) = instantiate_with(Some("a"), fmi2Type(7), Some(&guid()), false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].message.contains("invalid fmuType 7"));

    let (c, log) = instantiate_with(None, fmi2Type::fmi2CoSimulation, Some(&guid()), false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].message.contains("instanceName is NULL"));

    let (c, log) = instantiate_with(Some(""), fmi2Type::fmi2CoSimulation, Some(&guid()), false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].message.contains("instanceName is empty"));

    let (c, log) = instantiate_with(Some("a"), fmi2Type::fmi2CoSimulation, None, false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].message.contains("fmuGUID is NULL"));

    // NULL callbacks / NULL logger: nothing to log to, NULL returned.
    let guid_c = CString::new(guid()).unwrap();
    let c = unsafe {
        g::instantiate::<M>(
            c"a".as_ptr(),
            fmi2Type::fmi2CoSimulation,
            guid_c.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
    let log = Log::default();
    let mut cb = callbacks(&log);
    cb.logger = None;
    let c = unsafe {
        g::instantiate::<M>(c"a".as_ptr(), fmi2Type::fmi2CoSimulation, guid_c.as_ptr(), std::ptr::null(), &cb, 0, 0)
    };
    assert!(c.is_null());

    // The right guid works; the resource location is kept.
    let f = Fmu::new();
    assert_eq!(f.state(), S::Instantiated);
    let inst = unsafe { g::instance::<M>(f.c) }.unwrap();
    assert_eq!(inst.resources(), Some("file:///tmp/resources"));
}

#[test]
fn platform_and_version() {
    let p = unsafe { std::ffi::CStr::from_ptr(g::get_types_platform()) };
    let v = unsafe { std::ffi::CStr::from_ptr(g::get_version()) };
    assert_eq!(p.to_str().unwrap(), "default");
    assert_eq!(v.to_str().unwrap(), "2.0");
}

#[test]
fn state_machine_allowed_and_refused_calls() {
    let f = Fmu::new();
    // instantiated
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    f.assert_error(&["fmi2DoStep", "not allowed in state instantiated", "stepComplete"]);
    assert_eq!(f.get_real(VR_Y).0, fmi2Error);
    f.assert_error(&["fmi2GetReal", "instantiated"]);
    assert_eq!(f.exit_init(), fmi2Error);
    f.assert_error(&["fmi2ExitInitializationMode", "instantiated"]);
    assert_eq!(unsafe { g::terminate::<M>(f.c) }, fmi2Error);
    assert_eq!(f.state(), S::Instantiated, "refused calls leave the state unchanged");

    assert_eq!(f.setup(0.0, Some(10.0)), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.state(), S::InitializationMode);
    assert_eq!(f.setup(0.0, None), fmi2Error);
    f.assert_error(&["fmi2SetupExperiment", "initializationMode"]);
    assert_eq!(f.enter_init(), fmi2Error);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.state(), S::StepComplete);

    assert_eq!(f.enter_init(), fmi2Error);
    f.assert_error(&["fmi2EnterInitializationMode", "stepComplete"]);
    assert_eq!(unsafe { g::cancel_step::<M>(f.c) }, fmi2Error);
    f.assert_error(&["fmi2CancelStep", "stepComplete", "stepInProgress"]);
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    assert_eq!(unsafe { g::terminate::<M>(f.c) }, fmi2OK);
    assert_eq!(f.state(), S::Terminated);
    assert_eq!(f.step(0.5, 0.5), fmi2Error);
    f.assert_error(&["fmi2DoStep", "terminated"]);
    assert_eq!(f.set_real(&[VR_U], &[1.0]), fmi2Error);
    f.assert_error(&["fmi2SetReal", "terminated"]);
    assert_eq!(f.get_real(VR_Y).0, fmi2OK, "getters allowed after Terminate");
    assert_eq!(unsafe { g::reset::<M>(f.c) }, fmi2OK);
    assert_eq!(f.state(), S::Instantiated);
    f.init();
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
}

#[test]
fn integrates_and_reports_status() {
    let f = Fmu::new();
    assert_eq!(f.set_real(&[VR_K, VR_Y0], &[2.0, 1.0]), fmi2OK);
    assert_eq!(f.set_integer(&[VR_N], &[4]), fmi2OK);
    f.init();
    assert_eq!(f.real(VR_Y), 1.0);
    assert_eq!(f.real(VR_GAIN2), 4.0);
    assert_eq!(f.set_real(&[VR_U], &[3.0]), fmi2OK);
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(f.step(t, 0.1), fmi2OK, "{}", f.last_error());
        t += 0.1;
    }
    assert!((f.real(VR_Y) - (1.0 + 2.0 * 3.0 * 1.0)).abs() < 1e-12);
    assert!((f.real(VR_TIME) - 1.0).abs() < 1e-12, "independent variable follows time");
    assert_eq!(f.get_boolean(VR_SAT), (fmi2OK, fmi2False));
    assert_eq!(f.get_integer(VR_N), (fmi2OK, 4));

    let mut x = 0.0;
    assert_eq!(unsafe { g::get_real_status::<M>(f.c, fmi2StatusKind::fmi2LastSuccessfulTime, &mut x) }, fmi2OK);
    assert!((x - 1.0).abs() < 1e-12);
    let mut b = 7;
    assert_eq!(unsafe { g::get_boolean_status::<M>(f.c, fmi2StatusKind::fmi2Terminated, &mut b) }, fmi2OK);
    assert_eq!(b, fmi2False);
    let mut st = fmi2Fatal;
    assert_eq!(unsafe { g::get_status::<M>(f.c, fmi2StatusKind::fmi2DoStepStatus, &mut st) }, fmi2OK);
    assert_eq!(st, fmi2OK);
    assert_eq!(unsafe { g::get_status::<M>(f.c, fmi2StatusKind::fmi2PendingStatus, &mut st) }, fmi2Discard);
    let mut i = 0;
    assert_eq!(unsafe { g::get_integer_status::<M>(f.c, fmi2StatusKind::fmi2DoStepStatus, &mut i) }, fmi2Discard);
    let mut sp: fmi2String = std::ptr::null();
    assert_eq!(unsafe { g::get_string_status::<M>(f.c, fmi2StatusKind::fmi2PendingStatus, &mut sp) }, fmi2Discard);
    assert_eq!(unsafe { g::get_real_status::<M>(f.c, fmi2StatusKind::fmi2DoStepStatus, &mut x) }, fmi2Discard);
    assert_eq!(
        unsafe { g::get_real_status::<M>(f.c, fmi2StatusKind::fmi2LastSuccessfulTime, std::ptr::null_mut()) },
        fmi2Error
    );
}

#[test]
fn do_step_argument_checks() {
    let f = Fmu::new();
    assert_eq!(f.setup(0.0, Some(1.0)), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.step(0.1, 0.1), fmi2Error);
    f.assert_error(&["fmi2DoStep", "currentCommunicationPoint = 0.1", "FMU's time 0"]);
    assert_eq!(f.step(0.0, 0.0), fmi2Error);
    f.assert_error(&["communicationStepSize = 0", "> 0"]);
    assert_eq!(f.step(0.0, -1.0), fmi2Error);
    assert_eq!(f.step(0.0, f64::NAN), fmi2Error);
    assert_eq!(f.step(f64::NAN, 0.1), fmi2Error);
    assert_eq!(f.state(), S::StepComplete, "argument errors do not change the state");
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    // within 1e-12 relative is accepted
    assert_eq!(f.step(0.5 + 1e-14, 0.25), fmi2OK);
    assert_eq!(f.step(0.75, 0.5), fmi2Error);
    f.assert_error(&["beyond stopTime = 1"]);
    assert_eq!(f.step(0.75, 0.25), fmi2OK);
    // noSetFMUStatePriorToCurrentPoint = true is accepted
    assert_eq!(unsafe { g::do_step::<M>(f.c, 1.0, 1e-12, fmi2True) }, fmi2OK);
}

#[test]
fn setup_experiment_checks() {
    let f = Fmu::new();
    assert_eq!(f.setup(1.0, Some(0.5)), fmi2Error);
    f.assert_error(&["stopTime = 0.5", "startTime = 1"]);
    assert_eq!(unsafe { g::setup_experiment::<M>(f.c, fmi2True, -1.0, 0.0, fmi2False, 0.0) }, fmi2Error);
    f.assert_error(&["tolerance = -1"]);
    assert_eq!(f.setup(2.0, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Error, "time starts at startTime");
    assert_eq!(f.step(2.0, 0.1), fmi2OK);
}

#[test]
fn model_error_goes_to_error_state() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.set_real(&[VR_U, VR_FAIL], &[1.0, 1.0]), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    f.assert_error(&["fmi2DoStep", "\"fail\" > 0", "state error"]);
    assert_eq!(f.state(), S::Error);
    assert_eq!(f.step(0.0, 0.1), fmi2Error);
    f.assert_error(&["fmi2DoStep", "not allowed in state error"]);
    assert_eq!(f.set_real(&[VR_FAIL], &[0.0]), fmi2Error);
    assert_eq!(unsafe { g::terminate::<M>(f.c) }, fmi2Error);
    assert_eq!(f.get_real(VR_Y).0, fmi2OK, "getters allowed in error");
    assert_eq!(unsafe { g::reset::<M>(f.c) }, fmi2OK);
    assert_eq!(f.state(), S::Instantiated);
    f.init();
    assert_eq!(f.real(VR_FAIL), 0.0, "reset restores start values");
    assert_eq!(f.real(VR_U), 0.0);
    assert_eq!(f.step(0.0, 0.1), fmi2OK);
}

#[test]
fn initialize_error_goes_to_error_state() {
    let f = Fmu::new();
    assert_eq!(f.setup(0.0, None), fmi2OK);
    // check_set refuses k > 1000 before it is stored.
    assert_eq!(f.set_real(&[VR_K], &[2000.0]), fmi2Error);
    f.assert_error(&["fmi2SetReal", "\"k\"", "[0, 1000]", "2000"]);
    assert_eq!(f.state(), S::Instantiated);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
}

#[test]
fn null_pointers_and_counts() {
    let f = Fmu::new();
    f.init();
    let vr = [VR_Y];
    let mut x = [0.0];
    unsafe {
        assert_eq!(g::get_real::<M>(f.c, std::ptr::null(), 1, x.as_mut_ptr()), fmi2Error);
        f.assert_error(&["fmi2GetReal", "vr[] is NULL", "1 element"]);
        assert_eq!(g::get_real::<M>(f.c, vr.as_ptr(), 1, std::ptr::null_mut()), fmi2Error);
        f.assert_error(&["fmi2GetReal", "value[] is NULL"]);
        assert_eq!(g::get_real::<M>(f.c, std::ptr::null(), 0, std::ptr::null_mut()), fmi2OK, "nvr = 0 needs no arrays");
        assert_eq!(g::set_real::<M>(f.c, vr.as_ptr(), 1, std::ptr::null()), fmi2Error);
        assert_eq!(g::set_integer::<M>(f.c, std::ptr::null(), 2, std::ptr::null()), fmi2Error);
        assert_eq!(g::set_boolean::<M>(f.c, std::ptr::null(), 0, std::ptr::null()), fmi2OK);
        assert_eq!(g::get_boolean::<M>(f.c, std::ptr::null(), 3, std::ptr::null_mut()), fmi2Error);
        assert_eq!(g::get_integer::<M>(f.c, vr.as_ptr(), 1, std::ptr::null_mut()), fmi2Error);
        assert_eq!(g::set_debug_logging::<M>(f.c, 1, 2, std::ptr::null()), fmi2Error);
        let mut size = 0;
        assert_eq!(g::serialized_fmu_state_size::<M>(f.c, std::ptr::null_mut(), &mut size), fmi2Error);
        assert_eq!(g::get_fmu_state::<M>(f.c, std::ptr::null_mut()), fmi2Error);
        assert_eq!(g::free_fmu_state::<M>(f.c, std::ptr::null_mut()), fmi2Error);
        // NULL instance: fmi2Error, nothing to log to; misaligned instance pointer too.
        let null = std::ptr::null_mut();
        assert_eq!(g::get_real::<M>(null, vr.as_ptr(), 1, x.as_mut_ptr()), fmi2Error);
        assert_eq!(g::do_step::<M>(null, 0.0, 0.1, 0), fmi2Error);
        assert_eq!(g::reset::<M>(null), fmi2Error);
        assert_eq!(g::set_fmu_state::<M>(null, null), fmi2Error);
        g::free_instance::<M>(null);
        // A pointer to something that is not an instance is refused by its magic number.
        let mut junk = [0u64; 64];
        let jp = junk.as_mut_ptr() as fmi2Component;
        assert_eq!(g::do_step::<M>(jp, 0.0, 0.1, 0), fmi2Error);
        g::free_instance::<M>(jp);
    }
}

#[test]
fn unknown_vr_and_type_mismatch() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.get_real(99).0, fmi2Error);
    f.assert_error(&["fmi2GetReal", "unknown value reference 99"]);
    assert_eq!(f.set_real(&[VR_U, 1234], &[1.0, 1.0]), fmi2Error);
    f.assert_error(&["fmi2SetReal", "unknown value reference 1234"]);
    assert_eq!(f.real(VR_U), 0.0, "a refused multi-set stores nothing");
    assert_eq!(f.get_integer(VR_Y).0, fmi2Error);
    f.assert_error(&["fmi2GetInteger", "value reference 2", "\"y\"", "Real", "fmi2GetReal"]);
    assert_eq!(f.set_boolean(&[VR_N], &[true]), fmi2Error);
    f.assert_error(&["fmi2SetBoolean", "\"n\"", "Integer"]);
    // No String variables: any vr is refused, named.
    let vr = [VR_Y];
    let mut s: [fmi2String; 1] = [std::ptr::null()];
    assert_eq!(unsafe { g::get_string::<M>(f.c, vr.as_ptr(), 1, s.as_mut_ptr()) }, fmi2Error);
    f.assert_error(&["fmi2GetString", "\"y\"", "not String"]);
    let vr = [77];
    let v: [fmi2String; 1] = [c"x".as_ptr()];
    assert_eq!(unsafe { g::set_string::<M>(f.c, vr.as_ptr(), 1, v.as_ptr()) }, fmi2Error);
    f.assert_error(&["fmi2SetString", "unknown value reference 77"]);
    assert_eq!(unsafe { g::get_string::<M>(f.c, std::ptr::null(), 0, std::ptr::null_mut()) }, fmi2OK);
}

#[test]
fn settability_ranges_and_finiteness() {
    let f = Fmu::new();
    // instantiated: outputs are never settable, parameters are.
    assert_eq!(f.set_real(&[VR_Y], &[1.0]), fmi2Error);
    f.assert_error(&[
        "fmi2SetReal",
        "\"y\"",
        "causality=output",
        "cannot be set in state instantiated",
        "computed by the FMU",
    ]);
    assert_eq!(f.set_real(&[VR_GAIN2], &[1.0]), fmi2Error);
    f.assert_error(&["\"gain2\"", "calculatedParameter"]);
    assert_eq!(f.set_real(&[VR_TIME], &[1.0]), fmi2Error);
    f.assert_error(&["\"time\"", "independent"]);
    assert_eq!(f.set_real(&[VR_Y0], &[5.0]), fmi2OK);
    // ranges and finiteness
    assert_eq!(f.set_real(&[VR_U], &[11.0]), fmi2Error);
    f.assert_error(&["\"u\"", "= 11", "outside its range [-10, 10]"]);
    assert_eq!(f.set_real(&[VR_K], &[-1.0]), fmi2Error);
    f.assert_error(&["\"k\"", "[0, +inf]"]);
    assert_eq!(f.set_real(&[VR_U], &[f64::NAN]), fmi2Error);
    f.assert_error(&["\"u\"", "NaN is not finite"]);
    assert_eq!(f.set_real(&[VR_U], &[f64::INFINITY]), fmi2Error);
    assert_eq!(f.set_integer(&[VR_N], &[0]), fmi2Error);
    f.assert_error(&["fmi2SetInteger", "\"n\"", "[1, 100]"]);

    assert_eq!(f.setup(0.0, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.set_real(&[VR_Y0], &[6.0]), fmi2OK, "exact parameter settable in init mode");
    assert_eq!(f.set_real(&[VR_Y], &[1.0]), fmi2Error);
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.real(VR_Y), 6.0);

    // stepComplete: inputs and tunable parameters only.
    assert_eq!(f.set_real(&[VR_Y0], &[1.0]), fmi2Error);
    f.assert_error(&["\"y0\"", "variability=fixed", "stepComplete", "only inputs and tunable parameters"]);
    assert_eq!(f.set_integer(&[VR_N], &[2]), fmi2Error);
    assert_eq!(f.set_real(&[VR_K, VR_U], &[3.0, 2.0]), fmi2OK);
    assert_eq!(f.set_real(&[VR_Y], &[1.0]), fmi2Error);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    assert_eq!(f.real(VR_Y), 12.0);
}

#[test]
fn initial_unknowns_readable_in_initialization_mode() {
    let f = Fmu::new();
    assert_eq!(f.setup(0.0, None), fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    assert_eq!(f.set_real(&[VR_K, VR_Y0], &[3.0, 2.0]), fmi2OK);
    assert_eq!(f.real(VR_GAIN2), 6.0);
    assert_eq!(f.real(VR_Y), 2.0);
    assert_eq!(f.set_real(&[VR_K], &[4.0]), fmi2OK);
    assert_eq!(f.real(VR_GAIN2), 8.0, "recomputed after a set");
    assert_eq!(f.exit_init(), fmi2OK);
    assert_eq!(f.real(VR_GAIN2), 8.0);
}

#[test]
fn logger_gets_preformatted_messages_and_categories() {
    let f = Fmu::new(); // logging off
    f.clear_log();
    assert_eq!(f.setup(0.0, None), fmi2OK);
    assert!(f.logs().is_empty(), "no trace when logging is off: {:?}", f.logs());
    // errors are always reported, even with logging off; '%' is passed through verbatim
    let weird = CString::new("%s%n%d").unwrap();
    let cats = [weird.as_ptr()];
    assert_eq!(unsafe { g::set_debug_logging::<M>(f.c, fmi2True, 1, cats.as_ptr()) }, fmi2Error);
    let logs = f.logs();
    assert_eq!(logs.len(), 1);
    assert_eq!(logs[0].format, "%s");
    assert!(logs[0].message.contains("unknown log category \"%s%n%d\""), "{logs:?}");
    assert!(logs[0].message.contains("logStatusError, logStatusWarning, logAll"));
    assert_eq!(logs[0].instance, "inst1");
    assert_eq!(logs[0].category, "logStatusError");

    // logAll on: the call trace appears (status OK, category logAll)
    f.clear_log();
    let all = [c"logAll".as_ptr()];
    assert_eq!(unsafe { g::set_debug_logging::<M>(f.c, fmi2True, 1, all.as_ptr()) }, fmi2OK);
    assert_eq!(f.enter_init(), fmi2OK);
    let logs = f.logs();
    assert!(
        logs.iter()
            .any(|e| e.category == "logAll" && e.status == 0 && e.message.contains("fmi2EnterInitializationMode")),
        "{logs:?}"
    );
    assert!(logs.iter().all(|e| e.format == "%s"));

    // 0 categories: all off
    f.clear_log();
    assert_eq!(unsafe { g::set_debug_logging::<M>(f.c, fmi2False, 0, std::ptr::null()) }, fmi2OK);
    assert_eq!(f.exit_init(), fmi2OK);
    assert!(f.logs().is_empty(), "{:?}", f.logs());

    // loggingOn at instantiation turns the trace on
    let f2 = Fmu::with_logging(true);
    assert_eq!(f2.setup(0.0, None), fmi2OK);
    assert!(f2.logs().iter().any(|e| e.message.contains("fmi2SetupExperiment")));
    // a NULL category entry is refused
    let cats = [std::ptr::null()];
    assert_eq!(unsafe { g::set_debug_logging::<M>(f2.c, fmi2True, 1, cats.as_ptr()) }, fmi2Error);
    f2.assert_error(&["categories[0] is NULL"]);
}

#[test]
fn fmu_state_get_set_rollback() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.set_real(&[VR_U], &[1.0]), fmi2OK);
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    assert!(!s.is_null());
    let y1 = f.real(VR_Y);
    assert_eq!(f.set_real(&[VR_U], &[5.0]), fmi2OK);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    assert_eq!(f.real(VR_Y), y1 + 5.0);
    // roll back: time, model state, values
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.real(VR_Y), y1);
    assert_eq!(f.real(VR_U), 1.0);
    assert_eq!(f.step(2.0, 1.0), fmi2Error, "time was rolled back to 1");
    assert_eq!(f.step(1.0, 1.0), fmi2OK);
    assert_eq!(f.real(VR_Y), y1 + 1.0);

    // rollback out of the error state
    assert_eq!(f.set_real(&[VR_FAIL], &[1.0]), fmi2OK);
    assert_eq!(f.step(2.0, 1.0), fmi2Error);
    assert_eq!(f.state(), S::Error);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.state(), S::StepComplete);
    assert_eq!(f.real(VR_FAIL), 0.0);
    assert_eq!(f.step(1.0, 1.0), fmi2OK);

    // get into an existing state reuses it
    let before = s;
    assert_eq!(f.get_state(&mut s), fmi2OK);
    assert_eq!(s, before);
    assert_eq!(f.free_state(&mut s), fmi2OK);
    assert!(s.is_null());
    assert_eq!(f.free_state(&mut s), fmi2OK, "freeing NULL is fine");

    // a pointer that is not an FMU state
    let mut junk = [0u64; 32];
    assert_eq!(f.set_state(junk.as_mut_ptr() as fmi2FMUstate), fmi2Error);
    f.assert_error(&["fmi2SetFMUstate", "not an FMU state"]);
    assert_eq!(f.set_state(std::ptr::null_mut()), fmi2Error);
    let mut jp = junk.as_mut_ptr() as fmi2FMUstate;
    assert_eq!(f.get_state(&mut jp), fmi2Error, "*FMUstate must be NULL or ours");
}

#[test]
fn fmu_state_of_instantiated_and_reset() {
    let f = Fmu::new();
    assert_eq!(f.set_real(&[VR_Y0], &[3.0]), fmi2OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    f.init();
    assert_eq!(f.step(0.0, 1.0), fmi2OK);
    assert_eq!(f.set_state(s), fmi2OK);
    assert_eq!(f.state(), S::Instantiated);
    assert_eq!(f.get_real(VR_Y).0, fmi2Error, "instantiated again: getters refused");
    f.init();
    assert_eq!(f.real(VR_Y), 3.0);
    assert_eq!(f.free_state(&mut s), fmi2OK);
}

#[test]
fn serialize_round_trip_across_instances() {
    let f = Fmu::new();
    assert_eq!(f.set_real(&[VR_K], &[2.5]), fmi2OK);
    assert_eq!(f.set_integer(&[VR_N], &[3]), fmi2OK);
    f.init();
    assert_eq!(f.set_real(&[VR_U], &[1.5]), fmi2OK);
    assert_eq!(f.step(0.0, 0.4), fmi2OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    let bytes = f.serialize(s);
    assert_eq!(&bytes[..5], b"LVFMU");
    assert_eq!(u16::from_le_bytes([bytes[5], bytes[6]]), 2);
    // A Co-Simulation state of format version 1 (no Model Exchange flag) is still read.
    let mut v1 = bytes.clone();
    v1[5..7].copy_from_slice(&1u16.to_le_bytes());
    lv_fmu_tests::calls::reseal(&mut v1);
    let mut s1: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(unsafe { g::de_serialize_fmu_state::<M>(f.c, v1.as_ptr().cast(), v1.len(), &mut s1) }, fmi2OK);
    assert_eq!(f.free_state(&mut s1), fmi2OK);
    let y = f.real(VR_Y);
    assert_eq!(f.free_state(&mut s), fmi2OK);

    // Buffer too small is refused.
    let mut s2: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s2), fmi2OK);
    let mut small = vec![0u8; bytes.len() - 1];
    assert_eq!(
        unsafe { g::serialize_fmu_state::<M>(f.c, s2, small.as_mut_ptr() as *mut fmi2Byte, small.len()) },
        fmi2Error
    );
    f.assert_error(&["too small"]);
    assert_eq!(f.free_state(&mut s2), fmi2OK);
    drop(f);

    // A fresh instance (as after a process restart: the bytes are plain data).
    let f2 = Fmu::new();
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f2.deserialize(&bytes, &mut s), fmi2OK, "{}", f2.last_error());
    assert_eq!(f2.set_state(s), fmi2OK);
    assert_eq!(f2.state(), S::StepComplete);
    assert_eq!(f2.real(VR_Y), y);
    assert_eq!(f2.real(VR_K), 2.5);
    assert_eq!(f2.get_integer(VR_N), (fmi2OK, 3));
    assert_eq!(f2.step(0.4, 0.4), fmi2OK);
    assert!((f2.real(VR_Y) - (y + 0.4 * 2.5 * 1.5)).abs() < 1e-12);
    // Re-serializing the deserialized state gives the same bytes.
    assert_eq!(f2.serialize(s), bytes);
    // Deserializing into an existing state reuses it.
    let before = s;
    assert_eq!(f2.deserialize(&bytes, &mut s), fmi2OK);
    assert_eq!(s, before);
    assert_eq!(f2.free_state(&mut s), fmi2OK);
}

fn fnv(b: &[u8]) -> u64 {
    let mut h = lv_fmu_core::lv_model_description::Fnv1a::new();
    h.write(b);
    h.finish()
}

/// Replaces the trailing checksum so that only the deliberate corruption is detected.
fn reseal(mut b: Vec<u8>) -> Vec<u8> {
    let n = b.len() - 8;
    let h = fnv(&b[..n]);
    b[n..].copy_from_slice(&h.to_le_bytes());
    b
}

#[test]
fn corrupted_serialized_states_are_refused() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.step(0.0, 0.5), fmi2OK);
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.get_state(&mut s), fmi2OK);
    let good = f.serialize(s);
    assert_eq!(f.free_state(&mut s), fmi2OK);
    let mut out: fmi2FMUstate = std::ptr::null_mut();
    let mut refused = |bytes: &[u8], needle: &str| {
        out = std::ptr::null_mut();
        assert_eq!(f.deserialize(bytes, &mut out), fmi2Error, "accepted corrupted bytes ({needle})");
        assert!(out.is_null());
        f.assert_error(&["fmi2DeSerializeFMUstate", needle]);
    };

    refused(&[], "too short");
    refused(&good[..10], "too short");
    refused(&good[..good.len() - 1], "checksum");
    let mut longer = good.clone();
    longer.push(0);
    refused(&longer, "checksum");
    // every single flipped byte is detected
    for i in 0..good.len() {
        let mut b = good.clone();
        b[i] ^= 0x40;
        out = std::ptr::null_mut();
        assert_eq!(f.deserialize(&b, &mut out), fmi2Error, "flipped byte {i} accepted");
    }
    let refused = |bytes: &[u8], needle: &str| {
        let mut o: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(f.deserialize(bytes, &mut o), fmi2Error, "accepted corrupted bytes ({needle})");
        f.assert_error(&["fmi2DeSerializeFMUstate", needle]);
    };
    // bad magic, version (with a valid checksum)
    let mut b = good.clone();
    b[0] = b'X';
    refused(&reseal(b), "bad magic");
    let mut b = good.clone();
    b[5] = 9;
    refused(&reseal(b), "version 9");
    // another FMU's token
    let mut b = good.clone();
    b[10] ^= 0x01; // inside the token text
    refused(&reseal(b), "another FMU");
    // huge length fields: refused before allocating
    let tlen = u16::from_le_bytes([good[7], good[8]]) as usize;
    let counts = 9 + tlen + 2 + 40;
    let mut b = good.clone();
    b[counts + 12..counts + 16].copy_from_slice(&0xffff_fff0u32.to_le_bytes());
    refused(&reseal(b), "out of range");
    let mut b = good.clone();
    b[counts + 12..counts + 16].copy_from_slice(&1000u32.to_le_bytes());
    refused(&reseal(b), "payload bytes");
    let mut b = good.clone();
    b[counts..counts + 4].copy_from_slice(&2u32.to_le_bytes());
    refused(&reseal(b), "this FMU has");
    // invalid machine state byte
    let mut b = good.clone();
    b[9 + tlen] = 200;
    refused(&reseal(b), "invalid machine state");
    // garbage of plausible size
    let garbage: Vec<u8> = (0..good.len()).map(|i| (i * 37 % 251) as u8).collect();
    refused(&garbage, "checksum");
    // the model refuses a wrong-length state: already at DeSerialize (checked on a copy of the
    // model), so the instance is not put into the error state by a following SetFMUstate
    let mut b = good.clone();
    let ns = counts + 12;
    b[ns..ns + 4].copy_from_slice(&0u32.to_le_bytes());
    let n = b.len();
    b.drain(n - 16..n - 8); // drop the one model-state value
    refused(&reseal(b), "expected 1 state value, got 0");
    assert_eq!(f.state(), S::StepComplete);
    // the good bytes still work
    let mut o: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(f.deserialize(&good, &mut o), fmi2OK);
    assert_eq!(f.set_state(o), fmi2OK);
    assert_eq!(f.state(), S::StepComplete);
    assert_eq!(f.free_state(&mut o), fmi2OK);
}

#[test]
fn panic_is_contained_and_fatal() {
    let f = Fmu::new();
    f.init();
    assert_eq!(f.set_boolean(&[VR_PANIC], &[true]), fmi2OK);
    assert_eq!(f.step(0.0, 0.1), fmi2Fatal);
    assert_eq!(f.state(), S::Fatal);
    let logs = f.logs();
    let last = logs.last().unwrap();
    assert_eq!(last.status, fmi2Fatal as i32);
    assert!(last.message.contains("fmi2DoStep") && last.message.contains("deliberate panic in do_step"), "{last:?}");
    assert_eq!(f.get_real(VR_Y).0, fmi2Error, "nothing but FreeInstance after fatal");
    assert_eq!(unsafe { g::reset::<M>(f.c) }, fmi2Error);
    // dropping f calls FreeInstance, which is accepted in fatal
}

#[test]
fn unsupported_functions_log_and_fail() {
    let f = Fmu::new();
    f.init();
    unsafe {
        // A Co-Simulation instance refuses the Model Exchange functions, naming the interface.
        assert_eq!(g::enter_event_mode::<M>(f.c), fmi2Error);
        f.assert_error(&["fmi2EnterEventMode", "a Model Exchange function", "instantiated for Co-Simulation"]);
        assert_eq!(g::set_time::<M>(f.c, 0.0), fmi2Error);
        f.assert_error(&["fmi2SetTime", "a Model Exchange function"]);
        assert_eq!(g::get_derivatives::<M>(f.c, std::ptr::null_mut(), 0), fmi2Error);
        f.assert_error(&["fmi2GetDerivatives", "a Model Exchange function"]);
        assert_eq!(
            g::get_directional_derivative::<M>(
                f.c,
                std::ptr::null(),
                0,
                std::ptr::null(),
                0,
                std::ptr::null(),
                std::ptr::null_mut()
            ),
            fmi2Error
        );
        f.assert_error(&["fmi2GetDirectionalDerivative", "providesDirectionalDerivative"]);
        let vr = [VR_U];
        let order = [1];
        let v = [1.0];
        assert_eq!(g::set_real_input_derivatives::<M>(f.c, vr.as_ptr(), 1, order.as_ptr(), v.as_ptr()), fmi2Error);
        f.assert_error(&["fmi2SetRealInputDerivatives", "canInterpolateInputs"]);
        let mut out = [0.0];
        let vr = [VR_Y];
        assert_eq!(
            g::get_real_output_derivatives::<M>(f.c, vr.as_ptr(), 1, order.as_ptr(), out.as_mut_ptr()),
            fmi2Error
        );
        f.assert_error(&["fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder"]);
    }
    assert_eq!(f.state(), S::StepComplete, "unsupported calls do not change the state");
}

#[test]
fn values_api() {
    let v = lv_fmu_core::Values::start(&INFO);
    assert_eq!(v.reals.len(), 7);
    assert_eq!(v.integers, vec![1]);
    assert_eq!(v.booleans, vec![false, false]);
    assert_eq!(v.real(VR_K), Ok(1.0));
    assert_eq!(v.integer(VR_N), Ok(1));
    assert!(v.real(VR_N).unwrap_err().to_string().contains("Integer, not Real"));
    assert!(v.real(42).unwrap_err().to_string().contains("unknown value reference 42"));
    assert_eq!(v.get_f64(VR_N), Ok(1.0));
    assert_eq!(v.index_of(VR_SAT), Some((lv_fmu_core::lv_model_description::VarType::Boolean, 0)));
}

#[test]
fn masks_match_the_standard_for_key_functions() {
    use lv_fmi2::instance::masks;
    let has = |m: u32, s: S| m & s.bit() != 0;
    assert!(has(masks::DO_STEP, S::StepComplete) && !has(masks::DO_STEP, S::StepFailed));
    assert!(!has(masks::GET, S::Instantiated) && has(masks::GET, S::Error) && has(masks::GET, S::Terminated));
    assert!(has(masks::RESET, S::Error) && !has(masks::RESET, S::Fatal));
    assert!(has(masks::TERMINATE, S::StepComplete) && !has(masks::TERMINATE, S::Error));
    assert!(!has(masks::SET_REAL, S::Terminated) && !has(masks::SET_REAL, S::Error));
    assert!(has(masks::FMU_STATE, S::Error));
    assert_eq!((masks::DO_STEP & lv_fmu_core::abi::masks::ME, masks::SET_TIME & lv_fmu_core::abi::masks::CS), (0, 0));
    assert!(
        has(masks::SET_CONTINUOUS_STATES, S::ContinuousTimeMode) && !has(masks::SET_CONTINUOUS_STATES, S::EventMode)
    );
    assert!(has(masks::FREE_INSTANCE, S::Fatal));
}
