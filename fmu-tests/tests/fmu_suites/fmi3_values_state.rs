//! Typed get/set (nValues, unsupported types), the FMU state (round trip, serialization,
//! garbage, an FMI 2.0 blob refused), directional and adjoint derivatives against the Jacobian,
//! variable dependencies.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use lv_fmi2::snapshot::Snapshot as Snapshot2;
use lv_fmi2::MachineState;
use lv_fmi3::glue as g;
use lv_fmi3::lv_model_description::token;
use lv_fmi3::types::*;
use lv_fmi3::State;
use lv_fmu_core::fmu_state::DeserializeError;
use lv_fmu_core::{Core, FmiVersion, Interface};
use lv_fmu_tests::demo3::*;
use std::ptr::{null, null_mut};

#[test]
fn typed_getters_and_setters() {
    let f = Fmu::<Lag>::cs(false);
    // Int32 and Boolean.
    let (mut n, mut b) = ([0i32], [true]);
    assert_eq!(unsafe { g::set_int32::<Lag>(f.c, &VR_N, 1, &4, 1) }, OK);
    f.init(0.0);
    f.checkpoint();
    assert_eq!(unsafe { g::get_int32::<Lag>(f.c, &VR_N, 1, n.as_mut_ptr(), 1) }, OK);
    assert_eq!(n, [4]);
    assert_eq!(unsafe { g::get_boolean::<Lag>(f.c, &VR_FLAG, 1, b.as_mut_ptr(), 1) }, OK);
    assert_eq!(b, [false]);
    // A C bool byte other than 0/1 reads as true (never an invalid bool).
    let raw: u8 = 2;
    let p = (&raw as *const u8).cast::<bool>();
    assert_eq!(unsafe { g::set_boolean::<Lag>(f.c, &VR_FLAG, 1, p, 1) }, OK);
    assert_eq!(unsafe { g::get_boolean::<Lag>(f.c, &VR_FLAG, 1, b.as_mut_ptr(), 1) }, OK);
    assert_eq!(b, [true]);
    // nValues must equal nValueReferences: checked first, both numbers named.
    let vrs = [VR_U, VR_Y];
    let mut out = [0.0; 2];
    assert_eq!(unsafe { g::get_float64::<Lag>(f.c, vrs.as_ptr(), 2, out.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(f.log.last().contains("nValues = 1 but nValueReferences = 2"), "{}", f.log.last());
    assert_eq!(unsafe { g::set_float64::<Lag>(f.c, vrs.as_ptr(), 1, out.as_ptr(), 2) }, ERR);
    f.recover();
    assert_eq!(unsafe { g::get_float32::<Lag>(f.c, &VR_U, 1, null_mut(), 3) }, ERR);
    f.recover();
    assert!(f.log.last().contains("nValues = 3 but nValueReferences = 1"));
    // Type checks with the FMI 3 names; set checks of lv-fmi2 (settable, range, finiteness).
    assert_eq!(unsafe { g::get_int32::<Lag>(f.c, &VR_U, 1, n.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(
        f.log.last().contains("is a Float64 variable, not Int32 (use fmi3GetFloat64/fmi3SetFloat64)"),
        "{}",
        f.log.last()
    );
    assert_eq!(f.set(VR_Y, 1.0), ERR);
    f.recover();
    assert!(f.log.last().contains("cannot be set in state stepMode"), "{}", f.log.last());
    assert_eq!(f.set(VR_D, 1.0), ERR, "fixed parameter after initialization");
    f.recover();
    assert_eq!(f.set(VR_U, 11.0), ERR);
    f.recover();
    assert!(f.log.last().contains("outside its range [-10, 10]"));
    assert_eq!(f.set(VR_U, f64::NAN), ERR);
    f.recover();
    assert_eq!(f.set(99, 1.0), ERR);
    f.recover();
    assert!(f.log.last().contains("unknown value reference 99"));
    assert_eq!(f.set(VR_A, 2.0), OK, "tunable parameter in stepMode");
    // Types without variables: the vr's real type, or unknown; 0-length OK.
    let mut s: [fmi3String; 1] = [null()];
    assert_eq!(unsafe { g::get_string::<Lag>(f.c, &VR_U, 1, s.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(f.log.last().contains("is a Float64 variable, not String"), "{}", f.log.last());
    let mut i8s = [0i8];
    assert_eq!(unsafe { g::get_int8::<Lag>(f.c, &VR_N, 1, i8s.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(
        f.log.last().contains("fmi3GetInt8: value reference 7 (\"n\") is a Int32 variable, not Int8"),
        "{}",
        f.log.last()
    );
    assert_eq!(unsafe { g::set_uint64::<Lag>(f.c, &77, 1, [1u64].as_ptr(), 1) }, ERR);
    f.recover();
    assert!(f.log.last().contains("unknown value reference 77"));
    let (mut sz, mut bin) = ([0usize], [null::<u8>()]);
    assert_eq!(unsafe { g::get_binary::<Lag>(f.c, &VR_U, 1, sz.as_mut_ptr(), bin.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(f.log.last().contains("not Binary"));
    assert_eq!(unsafe { g::get_float32::<Lag>(f.c, null(), 0, null_mut(), 0) }, OK);
    assert_eq!(unsafe { g::set_string::<Lag>(f.c, null(), 0, null(), 0) }, OK);
    assert_eq!(unsafe { g::set_binary::<Lag>(f.c, null(), 0, null(), null(), 0) }, OK);
    // NULL arrays with a count: refused.
    assert_eq!(unsafe { g::get_float64::<Lag>(f.c, null(), 1, out.as_mut_ptr(), 1) }, ERR);
    f.recover();
    assert!(f.log.last().contains("valueReferences[] is NULL"));
    assert_eq!(unsafe { g::set_int16::<Lag>(f.c, &VR_U, 1, null(), 1) }, ERR);
    f.recover();
    // Clocks: no clocks, and not in stepMode (event or clock activation mode only).
    let mut clk = [false];
    assert_eq!(unsafe { g::get_clock::<Lag>(f.c, &VR_U, 1, clk.as_mut_ptr()) }, ERR);
    f.recover();
    assert!(f.log.last().contains("not allowed in state stepMode"), "{}", f.log.last());
    let e = Fmu::<Lag>::cs(true);
    e.init(0.0);
    e.checkpoint();
    assert_eq!(unsafe { g::get_clock::<Lag>(e.c, &VR_U, 1, clk.as_mut_ptr()) }, ERR);
    e.recover();
    assert!(e.log.last().contains("is a Float64 variable, not Clock"), "{}", e.log.last());
    assert_eq!(unsafe { g::set_clock::<Lag>(e.c, null(), 0, null()) }, OK);
}

#[test]
fn fmu_state_round_trip_and_serialization() {
    let f = Fmu::<Lag>::cs(false);
    f.init(0.0);
    assert_eq!(f.set(VR_U, 1.0), OK);
    assert_eq!(f.step(0.0, 0.1).0, OK);
    let s = f.get_state();
    let x1 = f.get(VR_X).1;
    assert_eq!(f.step(0.1, 0.1).0, OK);
    let x2 = f.get(VR_X).1;
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(f.c, s) }, OK);
    assert_eq!((f.get(VR_X).1, f.time()), (x1, 0.1));
    assert_eq!(f.step(0.1, 0.1).0, OK);
    assert_eq!(f.get(VR_X).1, x2, "the restored state continues bit for bit");
    // Serialize, deserialize in another instance, continue there.
    let bytes = f.serialize(s);
    f.free_state(s);
    let h = Fmu::<Lag>::cs(false);
    let (r, s2) = h.deserialize(&bytes);
    assert_eq!(r, OK, "{}", h.log.last());
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(h.c, s2) }, OK);
    assert_eq!((h.state(), h.time(), h.get(VR_X).1), (State::StepMode, 0.1, x1));
    h.free_state(s2);
    // Garbage, a corrupted byte, a truncated blob, a Model Exchange blob in a CS instance.
    assert_eq!(h.deserialize(&[1, 2, 3]).0, ERR);
    assert!(h.log.last().contains("too short"), "{}", h.log.last());
    let mut bad = bytes.clone();
    bad[12] ^= 0x40;
    assert_eq!(h.deserialize(&bad).0, ERR);
    assert!(h.log.last().contains("checksum"));
    assert_eq!(h.deserialize(&bytes[..bytes.len() - 1]).0, ERR);
    let m = Fmu::<Lag>::me();
    let ms = m.get_state();
    let mb = m.serialize(ms);
    m.free_state(ms);
    assert_eq!(h.deserialize(&mb).0, ERR);
    assert!(h.log.last().contains("taken from a Model Exchange instance"), "{}", h.log.last());
    // A state of another instance's memory that is not a state: refused.
    let mut junk = [0u64; 8];
    assert_eq!(unsafe { g::set_fmu_state::<Lag>(h.c, junk.as_mut_ptr().cast()) }, ERR);
}

#[test]
fn fmi2_and_fmi3_blobs_are_told_apart() {
    // An FMI 2.0 blob of the same FMU (same token, same table), written by lv-fmi2.
    let core = Core::<Lag>::new(token(&INFO), Interface::CoSimulation, FmiVersion::Fmi2);
    let blob2 = Snapshot2::capture(&core, MachineState::StepComplete).serialize().unwrap();
    let f = Fmu::<Lag>::cs(false);
    let (r, s) = f.deserialize(&blob2);
    assert_eq!((r, s.is_null()), (ERR, true));
    assert!(
        f.log.last().contains("written by the FMI 2.0 interface of this FMU; this is its FMI 3.0 interface"),
        "{}",
        f.log.last()
    );
    // And an FMI 3.0 blob given to FMI 2.0's decoder.
    let s3 = f.get_state();
    let blob3 = f.serialize(s3);
    f.free_state(s3);
    let v = &core.values;
    let e = Snapshot2::deserialize(&blob3, &core.token, (v.reals.len(), v.integers.len(), v.booleans.len()));
    assert_eq!(e, Err(DeserializeError::OtherFmiVersion { written: FmiVersion::Fmi3, reader: FmiVersion::Fmi2 }));
}

/// J of the demo model at (a, d): rows x, y, der_x; columns u, x.
fn jac(a: f64, d: f64) -> [[f64; 2]; 3] {
    [[0.0, 1.0], [d, 1.0], [1.0, -a]]
}

#[test]
fn directional_and_adjoint_derivatives_are_j_and_its_transpose() {
    let f = Fmu::<Lag>::me();
    assert_eq!(f.set(VR_A, 3.0), OK);
    let (us, ks) = ([VR_X, VR_Y, VR_DER_X], [VR_U, VR_X]);
    let mut out3 = [0.0; 3];
    let mut out2 = [0.0; 2];
    f.init(0.0);
    let j = jac(3.0, 0.5);
    let seed_k = [0.7, -1.3];
    let r = unsafe {
        g::get_directional_derivative::<Lag>(
            f.c,
            us.as_ptr(),
            3,
            ks.as_ptr(),
            2,
            seed_k.as_ptr(),
            2,
            out3.as_mut_ptr(),
            3,
        )
    };
    assert_eq!(r, OK, "{}", f.log.last());
    for i in 0..3 {
        assert!((out3[i] - (j[i][0] * seed_k[0] + j[i][1] * seed_k[1])).abs() < 1e-15);
    }
    let seed_u = [0.2, -0.4, 1.1];
    let r = unsafe {
        g::get_adjoint_derivative::<Lag>(f.c, us.as_ptr(), 3, ks.as_ptr(), 2, seed_u.as_ptr(), 3, out2.as_mut_ptr(), 2)
    };
    assert_eq!(r, OK, "{}", f.log.last());
    for k in 0..2 {
        let want: f64 = (0..3).map(|i| j[i][k] * seed_u[i]).sum();
        assert!((out2[k] - want).abs() < 1e-15, "{k}: {} vs {want}", out2[k]);
    }
    // Adjoint = transpose, numerically: seedᵀ (J v) = (seedᵀ J) v.
    let lhs: f64 = (0..3).map(|i| seed_u[i] * out3[i]).sum();
    let rhs: f64 = (0..2).map(|k| out2[k] * seed_k[k]).sum();
    assert!((lhs - rhs).abs() < 1e-14);
    // Counts: nSeed / nSensitivity against the scalar counts.
    let r = unsafe {
        g::get_adjoint_derivative::<Lag>(f.c, us.as_ptr(), 3, ks.as_ptr(), 2, seed_u.as_ptr(), 2, out2.as_mut_ptr(), 2)
    };
    assert_eq!(r, ERR);
    assert!(f.log.last().contains("nSeed = 2 but nUnknowns = 3"), "{}", f.log.last());
    let r = unsafe {
        g::get_directional_derivative::<Lag>(
            f.c,
            us.as_ptr(),
            3,
            ks.as_ptr(),
            2,
            seed_k.as_ptr(),
            2,
            out3.as_mut_ptr(),
            2,
        )
    };
    assert_eq!(r, ERR);
    assert!(f.log.last().contains("nSensitivity = 2 but nUnknowns = 3"));
    // A parameter is not a known.
    let r = unsafe {
        g::get_directional_derivative::<Lag>(f.c, &VR_Y, 1, &VR_A, 1, seed_k.as_ptr(), 1, out3.as_mut_ptr(), 1)
    };
    assert_eq!(r, ERR);
    assert!(f.log.last().contains("\"a\" (vr 4) cannot be a known"), "{}", f.log.last());
    // Co-Simulation: outputs × inputs only.
    let c = Fmu::<Lag>::cs(false);
    c.init(0.0);
    let r = unsafe {
        g::get_directional_derivative::<Lag>(c.c, &VR_Y, 1, &VR_U, 1, [2.0].as_ptr(), 1, out3.as_mut_ptr(), 1)
    };
    assert_eq!((r, out3[0]), (OK, 1.0));
    let r = unsafe {
        g::get_directional_derivative::<Lag>(c.c, &VR_Y, 1, &VR_X, 1, [2.0].as_ptr(), 1, out3.as_mut_ptr(), 1)
    };
    assert_eq!(r, ERR);
}

#[test]
fn variable_dependencies_come_from_the_table() {
    let f = Fmu::<Lag>::cs(false);
    let mut n = 9usize;
    assert_eq!(unsafe { g::get_number_of_variable_dependencies::<Lag>(f.c, VR_DER_X, &mut n) }, OK);
    assert_eq!(n, 2);
    let (mut ed, mut ind, mut ei) = ([9usize; 2], [0u32; 2], [9usize; 2]);
    let mut kinds = [fmi3DependencyKind::fmi3Constant; 2];
    let r = unsafe {
        g::get_variable_dependencies::<Lag>(
            f.c,
            VR_DER_X,
            ed.as_mut_ptr(),
            ind.as_mut_ptr(),
            ei.as_mut_ptr(),
            kinds.as_mut_ptr(),
            2,
        )
    };
    assert_eq!(r, OK);
    assert_eq!((ed, ind, ei, kinds), ([0; 2], [VR_U, VR_X], [0; 2], [fmi3DependencyKind::fmi3Dependent; 2]));
    assert_eq!(unsafe { g::get_number_of_variable_dependencies::<Lag>(f.c, VR_X, &mut n) }, OK);
    assert_eq!(n, 0);
    assert_eq!(unsafe { g::get_number_of_variable_dependencies::<Lag>(f.c, VR_A, &mut n) }, ERR);
    assert!(f.log.last().contains("is not an output or a state derivative"), "{}", f.log.last());
    let r = unsafe {
        g::get_variable_dependencies::<Lag>(
            f.c,
            VR_Y,
            ed.as_mut_ptr(),
            ind.as_mut_ptr(),
            ei.as_mut_ptr(),
            kinds.as_mut_ptr(),
            2,
        )
    };
    assert_eq!(r, ERR, "y has 1 dependency, not 2");
}
