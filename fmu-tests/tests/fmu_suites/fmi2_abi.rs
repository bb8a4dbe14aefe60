//! The macro-generated exports: each one's signature is checked at compile time against the
//! official FMI 2.0 prototype, then a short Co-Simulation run goes through the C symbols.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::types::fmi2Status::*;
use lv_fmi2::types::*;
use lv_fmu_tests::demo::*;
use std::ffi::{c_char, CStr, CString};

lv_fmi2::export_fmi2!(Integrator);

type Vr = *const fmi2ValueReference;

/// Compile-time check: every export coerces to its official FMI 2.0 function pointer type.
#[test]
fn all_44_signatures_match_the_standard() {
    type Status = fmi2Status;
    type C = fmi2Component;
    let fns: Vec<(&str, usize)> = vec![
        ("fmi2GetTypesPlatform", (fmi2GetTypesPlatform as unsafe extern "C" fn() -> *const c_char) as usize),
        ("fmi2GetVersion", (fmi2GetVersion as unsafe extern "C" fn() -> *const c_char) as usize),
        (
            "fmi2SetDebugLogging",
            (fmi2SetDebugLogging as unsafe extern "C" fn(C, fmi2Boolean, usize, *const fmi2String) -> Status) as usize,
        ),
        (
            "fmi2Instantiate",
            (fmi2Instantiate
                as unsafe extern "C" fn(
                    fmi2String,
                    fmi2Type,
                    fmi2String,
                    fmi2String,
                    *const fmi2CallbackFunctions,
                    fmi2Boolean,
                    fmi2Boolean,
                ) -> fmi2Component) as usize,
        ),
        ("fmi2FreeInstance", (fmi2FreeInstance as unsafe extern "C" fn(C)) as usize),
        (
            "fmi2SetupExperiment",
            (fmi2SetupExperiment
                as unsafe extern "C" fn(C, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real) -> Status)
                as usize,
        ),
        ("fmi2EnterInitializationMode", (fmi2EnterInitializationMode as unsafe extern "C" fn(C) -> Status) as usize),
        ("fmi2ExitInitializationMode", (fmi2ExitInitializationMode as unsafe extern "C" fn(C) -> Status) as usize),
        ("fmi2Terminate", (fmi2Terminate as unsafe extern "C" fn(C) -> Status) as usize),
        ("fmi2Reset", (fmi2Reset as unsafe extern "C" fn(C) -> Status) as usize),
        ("fmi2GetReal", (fmi2GetReal as unsafe extern "C" fn(C, Vr, usize, *mut fmi2Real) -> Status) as usize),
        ("fmi2GetInteger", (fmi2GetInteger as unsafe extern "C" fn(C, Vr, usize, *mut fmi2Integer) -> Status) as usize),
        ("fmi2GetBoolean", (fmi2GetBoolean as unsafe extern "C" fn(C, Vr, usize, *mut fmi2Boolean) -> Status) as usize),
        ("fmi2GetString", (fmi2GetString as unsafe extern "C" fn(C, Vr, usize, *mut fmi2String) -> Status) as usize),
        ("fmi2SetReal", (fmi2SetReal as unsafe extern "C" fn(C, Vr, usize, *const fmi2Real) -> Status) as usize),
        (
            "fmi2SetInteger",
            (fmi2SetInteger as unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer) -> Status) as usize,
        ),
        (
            "fmi2SetBoolean",
            (fmi2SetBoolean as unsafe extern "C" fn(C, Vr, usize, *const fmi2Boolean) -> Status) as usize,
        ),
        ("fmi2SetString", (fmi2SetString as unsafe extern "C" fn(C, Vr, usize, *const fmi2String) -> Status) as usize),
        ("fmi2GetFMUstate", (fmi2GetFMUstate as unsafe extern "C" fn(C, *mut fmi2FMUstate) -> Status) as usize),
        ("fmi2SetFMUstate", (fmi2SetFMUstate as unsafe extern "C" fn(C, fmi2FMUstate) -> Status) as usize),
        ("fmi2FreeFMUstate", (fmi2FreeFMUstate as unsafe extern "C" fn(C, *mut fmi2FMUstate) -> Status) as usize),
        (
            "fmi2SerializedFMUstateSize",
            (fmi2SerializedFMUstateSize as unsafe extern "C" fn(C, fmi2FMUstate, *mut usize) -> Status) as usize,
        ),
        (
            "fmi2SerializeFMUstate",
            (fmi2SerializeFMUstate as unsafe extern "C" fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> Status) as usize,
        ),
        (
            "fmi2DeSerializeFMUstate",
            (fmi2DeSerializeFMUstate as unsafe extern "C" fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> Status)
                as usize,
        ),
        (
            "fmi2GetDirectionalDerivative",
            (fmi2GetDirectionalDerivative
                as unsafe extern "C" fn(C, Vr, usize, Vr, usize, *const fmi2Real, *mut fmi2Real) -> Status)
                as usize,
        ),
        // Model Exchange
        ("fmi2EnterEventMode", (fmi2EnterEventMode as unsafe extern "C" fn(C) -> Status) as usize),
        (
            "fmi2NewDiscreteStates",
            (fmi2NewDiscreteStates as unsafe extern "C" fn(C, *mut fmi2EventInfo) -> Status) as usize,
        ),
        ("fmi2EnterContinuousTimeMode", (fmi2EnterContinuousTimeMode as unsafe extern "C" fn(C) -> Status) as usize),
        (
            "fmi2CompletedIntegratorStep",
            (fmi2CompletedIntegratorStep
                as unsafe extern "C" fn(C, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> Status)
                as usize,
        ),
        ("fmi2SetTime", (fmi2SetTime as unsafe extern "C" fn(C, fmi2Real) -> Status) as usize),
        (
            "fmi2SetContinuousStates",
            (fmi2SetContinuousStates as unsafe extern "C" fn(C, *const fmi2Real, usize) -> Status) as usize,
        ),
        (
            "fmi2GetDerivatives",
            (fmi2GetDerivatives as unsafe extern "C" fn(C, *mut fmi2Real, usize) -> Status) as usize,
        ),
        (
            "fmi2GetEventIndicators",
            (fmi2GetEventIndicators as unsafe extern "C" fn(C, *mut fmi2Real, usize) -> Status) as usize,
        ),
        (
            "fmi2GetContinuousStates",
            (fmi2GetContinuousStates as unsafe extern "C" fn(C, *mut fmi2Real, usize) -> Status) as usize,
        ),
        (
            "fmi2GetNominalsOfContinuousStates",
            (fmi2GetNominalsOfContinuousStates as unsafe extern "C" fn(C, *mut fmi2Real, usize) -> Status) as usize,
        ),
        // Co-Simulation
        (
            "fmi2SetRealInputDerivatives",
            (fmi2SetRealInputDerivatives
                as unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *const fmi2Real) -> Status)
                as usize,
        ),
        (
            "fmi2GetRealOutputDerivatives",
            (fmi2GetRealOutputDerivatives
                as unsafe extern "C" fn(C, Vr, usize, *const fmi2Integer, *mut fmi2Real) -> Status)
                as usize,
        ),
        ("fmi2DoStep", (fmi2DoStep as unsafe extern "C" fn(C, fmi2Real, fmi2Real, fmi2Boolean) -> Status) as usize),
        ("fmi2CancelStep", (fmi2CancelStep as unsafe extern "C" fn(C) -> Status) as usize),
        (
            "fmi2GetStatus",
            (fmi2GetStatus as unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Status) -> Status) as usize,
        ),
        (
            "fmi2GetRealStatus",
            (fmi2GetRealStatus as unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Real) -> Status) as usize,
        ),
        (
            "fmi2GetIntegerStatus",
            (fmi2GetIntegerStatus as unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Integer) -> Status) as usize,
        ),
        (
            "fmi2GetBooleanStatus",
            (fmi2GetBooleanStatus as unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2Boolean) -> Status) as usize,
        ),
        (
            "fmi2GetStringStatus",
            (fmi2GetStringStatus as unsafe extern "C" fn(C, fmi2StatusKind, *mut fmi2String) -> Status) as usize,
        ),
    ];
    assert_eq!(fns.len(), 44);
    let mut names: Vec<&str> = fns.iter().map(|(n, _)| *n).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 44, "duplicate entries");
    assert!(fns.iter().all(|(_, p)| *p != 0));
}

#[test]
fn repr_c_layouts() {
    use std::mem::{align_of, size_of};
    assert_eq!(size_of::<fmi2Status>(), size_of::<std::ffi::c_int>());
    assert_eq!(size_of::<fmi2Type>(), size_of::<std::ffi::c_int>());
    assert_eq!(size_of::<fmi2StatusKind>(), size_of::<std::ffi::c_int>());
    assert_eq!(size_of::<fmi2CallbackFunctions>(), 5 * size_of::<*const u8>());
    assert_eq!(size_of::<fmi2EventInfo>(), 5 * 4 + 4 + 8); // 5 ints, padding, double
    assert_eq!(align_of::<fmi2EventInfo>(), 8);
    assert_eq!(fmi2OK as i32, 0);
    assert_eq!(fmi2Pending as i32, 5);
}

#[test]
fn co_simulation_through_the_c_symbols() {
    unsafe {
        assert_eq!(CStr::from_ptr(fmi2GetVersion()).to_str().unwrap(), "2.0");
        assert_eq!(CStr::from_ptr(fmi2GetTypesPlatform()).to_str().unwrap(), "default");
        let log = Log::default();
        let cb = callbacks(&log);
        let guid = CString::new(guid()).unwrap();
        let c =
            fmi2Instantiate(c"abi".as_ptr(), fmi2Type::fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
        let vr = [VR_K, VR_U];
        assert_eq!(fmi2SetReal(c, vr.as_ptr(), 2, [2.0, 0.5].as_ptr()), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
        for i in 0..4 {
            assert_eq!(fmi2DoStep(c, i as f64 * 0.25, 0.25, 1), fmi2OK);
        }
        let mut y = 0.0;
        assert_eq!(fmi2GetReal(c, &VR_Y, 1, &mut y), fmi2OK);
        assert!((y - 1.0).abs() < 1e-12);
        assert_eq!(fmi2EnterEventMode(c), fmi2Error);
        assert_eq!(fmi2GetDerivatives(c, std::ptr::null_mut(), 0), fmi2Error);
        let msg = log.0.lock().unwrap().last().unwrap().message.clone();
        assert!(msg.contains("fmi2GetDerivatives") && msg.contains("Model Exchange"), "{msg}");
        let mut st: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut st), fmi2OK);
        let mut n = 0;
        assert_eq!(fmi2SerializedFMUstateSize(c, st, &mut n), fmi2OK);
        let mut buf = vec![0 as fmi2Byte; n];
        assert_eq!(fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), n), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut st), fmi2OK);
        assert_eq!(fmi2DeSerializeFMUstate(c, buf.as_ptr(), n, &mut st), fmi2OK);
        assert_eq!(fmi2SetFMUstate(c, st), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut st), fmi2OK);
        assert_eq!(fmi2Terminate(c), fmi2OK);
        fmi2FreeInstance(c);
    }
}
