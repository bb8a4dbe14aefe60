#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Model Exchange through lv-fmi2's glue: fmi2GetDirectionalDerivative (the models' analytic
//! Jacobians) against central differences of fmi2GetDerivatives / fmi2GetReal, 1e-6 relative.
//!
//! The backstepping law with the paper's κ (κ1 = 2e11 … κ10 = 1e98) is a degree-10 polynomial
//! in y: a fixed step of 1e-6 would move y by far more than its own size near the slow manifold
//! (|y| ≲ 1e-10 there) and measure nothing. Its steps are chosen per known so that each moves y
//! by 1e-5 of |y| (truncation error of the central difference ≈ (p−1)(p−2)/6·1e-10 ≈ 1e-9
//! relative for the y¹⁰ term), at points where y is resolved to full precision: z = 0 (then
//! v* = 0 and y = Δ exactly, any |y| down to 1e-12), and off-manifold points with |Δ − v*| ≫ ulp.

use lv_fmi2::types::fmi2Status::*;
use lv_fmu_core::lv_model_description::{Causality, VarType};
use lv_fmu_core::Interface;
use lv_fmu_tests::calls::*;
use lv_fmus::lv_adaptive_pd::AdaptivePdFmu;
use lv_fmus::lv_backstepping::BacksteppingFmu;
use lv_fmus::lv_pitch_loop::PitchLoopFmu;
use lv_fmus::lv_plant::PlantFmu;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::Variant;

/// (unknown vrs, known vrs) of an ME FMU: derivatives + outputs, states + inputs.
fn unknowns_knowns(api: &dyn Api) -> (Vec<u32>, Vec<u32>) {
    let info = api.info();
    let mut u: Vec<u32> = info.states().map(|(_, d)| d.vr).collect();
    u.extend(info.variables.iter().filter(|v| v.causality == Causality::Output).map(|v| v.vr));
    let mut k: Vec<u32> = info.states().map(|(s, _)| s.vr).collect();
    k.extend(info.variables.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr));
    (u, k)
}

/// Values of the unknowns at states `x` and inputs (by vr) `inputs`.
fn eval(inst: &Inst, x: &[f64], inputs: &[(u32, f64)], unknowns: &[u32]) -> Vec<f64> {
    let api = inst.api;
    let mut xs = x.to_vec();
    unsafe {
        assert_eq!(api.model_exchange(inst.c, 5, xs.as_mut_ptr(), xs.len(), 0.0), fmi2OK, "{}", inst.last_error());
        for (vr, v) in inputs {
            assert_eq!(api.set_real(inst.c, vr, 1, v), fmi2OK, "{}", inst.last_error());
        }
        let mut out = vec![0.0; unknowns.len()];
        assert_eq!(api.get_real(inst.c, unknowns.as_ptr(), unknowns.len(), out.as_mut_ptr()), fmi2OK);
        out
    }
}

fn check(api: &dyn Api, params: &[(&str, f64)], x: &[f64], inputs: &[(&str, f64)], t: f64) -> usize {
    check_with(api, params, x, inputs, t, &|_, _| 1e-6)
}

/// [`check`] with the central-difference step `h(known vr, unknown vr)` (a stiff model's fast
/// state needs a step within the linear range of its fast term for the rows through it, and a
/// step above rounding for the smooth rows); the tolerance allows the rounding of the
/// differenced values, 4ε·max|f|/h.
fn check_with(
    api: &dyn Api,
    params: &[(&str, f64)],
    x: &[f64],
    inputs: &[(&str, f64)],
    t: f64,
    h: &dyn Fn(u32, u32) -> f64,
) -> usize {
    let inst = Inst::new_as(api, Interface::ModelExchange);
    for (n, v) in params {
        let var = api.info().var_by_name(n).unwrap();
        let r = if var.ty == VarType::Integer {
            unsafe { api.set_integer(inst.c, &var.vr, 1, &(*v as i32)) }
        } else {
            inst.set(n, *v)
        };
        assert_eq!(r, fmi2OK, "{}", inst.last_error());
    }
    inst.init();
    unsafe {
        assert_eq!(api.model_exchange(inst.c, 2, std::ptr::null_mut(), 0, 0.0), fmi2OK);
        assert_eq!(api.model_exchange(inst.c, 4, std::ptr::null_mut(), 0, t), fmi2OK);
    }
    let (unknowns, knowns) = unknowns_knowns(api);
    let ins: Vec<(u32, f64)> = inputs.iter().map(|(n, v)| (inst.vr(n), *v)).collect();
    let n = x.len();
    let mut checked = 0;
    for (j, k) in knowns.iter().enumerate() {
        eval(&inst, x, &ins, &unknowns);
        let seed = [1.0];
        let mut dd = vec![0.0; unknowns.len()];
        let r = unsafe {
            api.get_directional_derivative(
                inst.c,
                unknowns.as_ptr(),
                unknowns.len(),
                k,
                1,
                seed.as_ptr(),
                dd.as_mut_ptr(),
            )
        };
        assert_eq!(r, fmi2OK, "{}", inst.last_error());
        // The differences for each distinct step this known needs.
        let mut diffs: Vec<(f64, Vec<f64>, Vec<f64>)> = Vec::new();
        for u in &unknowns {
            let hu = h(*k, *u);
            if diffs.iter().any(|(s, _, _)| *s == hu) {
                continue;
            }
            let (mut xp, mut xm, mut ip, mut im) = (x.to_vec(), x.to_vec(), ins.clone(), ins.clone());
            if j < n {
                xp[j] += hu;
                xm[j] -= hu;
            } else {
                ip[j - n].1 += hu;
                im[j - n].1 -= hu;
            }
            diffs.push((hu, eval(&inst, &xp, &ip, &unknowns), eval(&inst, &xm, &im, &unknowns)));
        }
        for (i, u) in unknowns.iter().enumerate() {
            let hu = h(*k, *u);
            let (_, a, b) = diffs.iter().find(|(s, _, _)| *s == hu).unwrap();
            let fd = (a[i] - b[i]) / (2.0 * hu);
            let floor = 4.0 * f64::EPSILON * a[i].abs().max(b[i].abs()) / hu;
            let name = |vr: u32| api.info().var(vr).unwrap().name;
            assert!(
                (fd - dd[i]).abs() <= 1e-6 * dd[i].abs().max(1.0) + floor,
                "{}: d{}/d{}: analytic {} vs central difference {fd}",
                api.label(),
                name(*u),
                name(*k),
                dd[i]
            );
            checked += 1;
        }
    }
    checked
}

#[test]
fn directional_derivatives_match_central_differences() {
    let plant = Glue::<PlantFmu>::default();
    let mut n = 0;
    // Actuator lag, unsaturated and saturated; ideal actuator.
    for (tau, x, dc) in [
        (0.5, [100.0, 5.0, 0.02, 0.3, 0.05], 0.1),
        (0.5, [10.0, -2.0, 0.3, -0.4, 0.3], -0.2),
        (0.0, [50.0, 3.0, -0.1, 1.2, 0.0], -0.07),
    ] {
        n += check(&plant, &[("tau_a", tau)], &x, &[("delta_c", dc)], 12.5);
    }
    let ap = Glue::<AdaptivePdFmu>::default();
    n += check(&ap, &[], &[0.4, 0.9, 0.35, 0.25, 0.01], &[("theta", 0.3), ("q", -0.02), ("theta_c", 0.5)], 1.0);
    println!("{n} partial derivatives checked against central differences");
    assert!(n > 200);
}

/// lv_backstepping (no states; Δc and y direct feedthrough of θ, q, Δ, θc): the paper's κ
/// (gain_set 1) from the linear regime (|y| = 1e-12) to the start of the stiff corner (y ≈ 20,
/// Δc ≈ −1e111), the sampled set (0), the scheduled set (2) and the lag-aware braking set (3).
#[test]
fn backstepping_directional_derivatives_match_central_differences() {
    let api = Glue::<BacksteppingFmu>::default();
    let gains = Gains::case_study(Variant::Paper);
    let mut params: Vec<(&str, f64)> =
        vec![("gains", 1.0), ("kp_manual", gains.pd.kp), ("kd_manual", gains.pd.kd), ("gain_set", 1.0)];
    let names: Vec<String> = (1..=10).map(|i| format!("kappa_manual_{i}")).collect();
    for (n, k) in names.iter().zip(gains.kappa.kappa) {
        params.push((n.as_str(), k));
    }
    let law = gains.backstepping_law();
    let mut n = 0;
    let mut y_seen = Vec::new();
    // (theta, q, delta − v*, theta_c): at z = 0 (y = Δ), and off the manifold.
    let mut points: Vec<[f64; 4]> = [1e-12, -1e-9, 1e-6, -1e-3, 0.05].iter().map(|&e| [0.0, 0.0, e, 0.0]).collect();
    points.extend([[0.5, 0.02, 1e-3, 0.1], [-1.2, -0.08, -2e-2, 0.3], [std::f64::consts::PI, 0.1, f64::NAN, 0.0]]);
    for [theta, q, e, theta_c] in points {
        let v = law.v_star(theta - theta_c, q);
        // NaN: Δ = 0 (the stiff corner's start).
        let delta = if e.is_nan() { 0.0 } else { v + e / (1.0 + (theta - theta_c).powi(2) + q * q).powi(2) };
        let (y, gy) = law.y_and_gradient(theta - theta_c, q, delta);
        y_seen.push(y);
        let dy = [gy[0], gy[1], gy[2], gy[0]];
        let inputs = [("theta", theta), ("q", q), ("delta", delta), ("theta_c", theta_c)];
        let vrs: Vec<u32> = inputs.iter().map(|(name, _)| api.info().var_by_name(name).unwrap().vr).collect();
        let step = |k: u32, _: u32| {
            let j = vrs.iter().position(|v| *v == k).unwrap();
            (1e-5 * y.abs() / dy[j].abs()).min(1e-6)
        };
        n += check_with(&api, &params, &[], &inputs, 0.0, &step);
    }
    let (lo, hi) = y_seen.iter().fold((f64::MAX, 0.0f64), |(a, b), y| (a.min(y.abs()), b.max(y.abs())));
    assert!(lo <= 1e-12 && hi > 19.0, "|y| from {lo:e} to {hi:e}");
    // The sampled and scheduled sets: κ linear in y (or in Δ − v*), the fixed step is fine.
    for gain_set in [0.0, 2.0] {
        let p = [("gains", 1.0), ("gain_set", gain_set), ("kappa_sampled_manual_1", 2.9)];
        let inputs = [("theta", 0.7), ("q", -0.05), ("delta", 0.02), ("theta_c", 0.2)];
        n += check(&api, &p, &[], &inputs, 0.0);
    }
    // The lag-aware braking set (3, the default): inside its limit (Δ near v*_b), on the braking
    // curve's square-root part and near z = 0.
    let accel = gains.braking.brake.unwrap().accel;
    let p = [("gains", 1.0), ("gain_set", 3.0), ("kappa_sampled_manual_1", 10.0), ("brake_accel_manual", accel)];
    let mut braking = gains.backstepping_law_with(GainSet::Braking);
    braking.kappa[0] = 10.0;
    for (theta, q, off, theta_c) in [(0.7, -0.05, 0.002, 0.2), (-2.5, 0.4, -0.003, 0.1), (0.01, 0.001, 1e-4, 0.0)] {
        let delta = braking.v_star_braking(theta - theta_c, q, accel) + off;
        let inputs = [("theta", theta), ("q", q), ("delta", delta), ("theta_c", theta_c)];
        n += check(&api, &p, &[], &inputs, 0.0);
    }
    println!("{n} partial derivatives of lv_backstepping checked (|y| from {lo:e} to {hi:e})");
    assert_eq!(n, (8 + 2 + 3) * 4 * 2);
}

/// lv_pitch_loop (the w form with the paper's κ): states [U, W, Q, Θ, w], inputs Θc, Θc', at
/// points on the slow manifold's scale (w ~ 1e-12, where κ(y) is already curved), with
/// constant and Eq 56 G and a moving command; the derivative of w and Δc along w with a step
/// of 1e-6·|w|, every other partial with steps of 1e-4 (U, W) and 1e-7.
#[test]
fn pitch_loop_directional_derivatives_match_central_differences() {
    let glue = Glue::<PitchLoopFmu>::default();
    let inst = Inst::new_as(&glue, Interface::ModelExchange);
    let (u, w, wd, wdot, dc) =
        (inst.vr("u"), inst.vr("w"), inst.vr("delta_dev"), inst.vr("der_delta_dev"), inst.vr("delta_c"));
    let mut n = 0;
    let g = 1.13;
    let constant =
        [("lc0", 1.0), ("lc_rate", 0.0), ("I0", 11500.0 / g), ("I_rate", 0.0), ("m_rate", 0.0), ("tau_a", 2.75)];
    for (params, x, inputs, t) in [
        (&constant[..], [0.0, 0.0, 0.1, std::f64::consts::PI, 3e-13], [("theta_c", 0.0), ("theta_c_dot", 0.0)], 0.5),
        (&[("tau_a", 2.4)][..], [120.0, -4.0, -0.05, 1.2, -2e-12], [("theta_c", 0.4), ("theta_c_dot", 0.01)], 12.5),
        (&[("tau_a", 2.3)][..], [50.0, 3.0, 0.02, 0.3, 1e-14], [("theta_c", 0.25), ("theta_c_dot", -0.002)], 40.0),
    ] {
        let scale = 1e-6 * x[4].abs();
        let h = move |k: u32, un: u32| {
            if k == wd {
                if un == wdot || un == dc {
                    scale
                } else {
                    1e-9
                }
            } else if k == u || k == w {
                1e-4
            } else {
                1e-7
            }
        };
        n += check_with(&glue, params, &x, &inputs, t, &h);
    }
    println!("lv_pitch_loop: {n} partial derivatives checked against central differences");
    assert_eq!(n, 3 * 7 * 15);
}

#[test]
fn directional_derivatives_refuse_what_is_not_an_unknown_or_a_known() {
    let plant = Glue::<PlantFmu>::default();
    let inst = Inst::new_as(&plant, Interface::ModelExchange);
    inst.init();
    let (u, k) = (inst.vr("theta"), inst.vr("lc0"));
    let (seed, mut out) = ([1.0], [0.0]);
    let r = unsafe { plant.get_directional_derivative(inst.c, &u, 1, &k, 1, seed.as_ptr(), out.as_mut_ptr()) };
    assert_eq!(r, fmi2Error);
    assert!(inst.last_error().contains("\"lc0\"") && inst.last_error().contains("cannot be a known"));
    // A Co-Simulation instance: states are not knowns there.
    let cs = Inst::new(&plant);
    cs.init();
    let k = cs.vr("theta");
    let r = unsafe { plant.get_directional_derivative(cs.c, &u, 1, &k, 1, seed.as_ptr(), out.as_mut_ptr()) };
    assert_eq!(r, fmi2Error);
    assert!(cs.last_error().contains("expected an input"), "{}", cs.last_error());
    // And the number of states is checked.
    let mut buf = [0.0; 4];
    let r = unsafe { plant.model_exchange(inst.c, 8, buf.as_mut_ptr(), 4, 0.0) };
    assert_eq!(r, fmi2Error);
    assert!(inst.last_error().contains("nx = 4") && inst.last_error().contains("has 5"), "{}", inst.last_error());
}
