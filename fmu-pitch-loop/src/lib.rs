//! # lv_pitch_loop — the closed pitch loop as one FMI 2.0 Co-Simulation and Model Exchange FMU
//!
//! Plant (Eqs 1-6 with Eq 56: time-varying G, U, W), actuator lag τa and the robust backstepping
//! law (Eqs 34, 35, 47, 54, 55) with the **paper's κ1..κ10** (up to 1e98) in one FMU; input the
//! command `theta_c` (and its derivative `theta_c_dot`); outputs those of `lv_plant` (same names
//! and units) plus `delta_c` and `y`. The physics is lv-reference's
//! [`WClosedLoop`]; this crate is its variable table and the FMI
//! glue.
//!
//! ## Why the w form
//!
//! The continuous states are U, W, Q, Θ and **w = Δ − v*(z)** (the local `delta_dev`, nominal
//! 1e-8) instead of the actuator state Δ: Δ = w + v*(z) and y = (1 + ‖z‖²)²·w (Eq 47) come
//! from the state. In the Δ form y is the difference of two nearly equal numbers, multiplied by
//! κ1 ≈ 2e11 … κ10 ≈ 1e98: κ(y) is linear only for |y| ≲ 1e-10 while an importer's error weight
//! on Δ is ≥ 1e-7, a finite-difference ∂f/∂Δ is off by many orders of magnitude, and the fast
//! eigenvalue −(κ′(y)·β + 1)/τa (−7e10 at the origin, −2e112 at Δ0 = 0) cannot be resolved:
//! fmpy's CVode fails at t = 0 there (issue 10). In w the fast direction is a state with its own
//! nominal and a right-hand side without cancellation; a standard BDF code (CVode with its
//! defaults) integrates it. The w form is not an approximation: it is the same ODE in other
//! coordinates (the alternative, the reduced 4-state model with Δ = v*(z) algebraic, drops the
//! fast state and has an O(1/κ1) error; the w form keeps it and has none by construction).
//! **Measured** against the Δ form (lv-reference's `ClosedLoop` + `Backstepping`, Radau IIA at
//! rtol 1e-11) on 6 samples of I3, the stiff corner and 2 samples of I4 over 60 s: max |ΔΘ|
//! 4.1e-12 rad, max |ΔΔ| 4.3e-12 rad, max |ΔU|, |ΔW| 1.8e-10 m/s — the two integrations' own
//! tolerance (test `w_form_matches_the_delta_form_on_the_full_loop` of lv-reference).
//!
//! The command enters through Θ̃ = Θ − Θc and w' = (Δc − Δ)/τa − v*′(r)·(kp (Q − Θc′) + kd Q′):
//! `theta_c_dot` = dΘc/dt makes the w form exact for a moving command. Left at 0 with a moving
//! Θc (an importer that only feeds Θc(t)), the deflection follows v*(z) through the fast inner
//! loop instead: measured on 200 s of the case study's pitch program (Eq 56, Θ0 = 0.5 rad),
//! max |ΔΘ| = 1.6e-14 rad, max |ΔΔ| = 4e-17 rad against the exact loop (lv-reference test
//! `a_missing_command_rate_costs_little`).
//!
//! ## Initialization
//!
//! The start state is given physically, as `lv_plant`'s: `theta0`, `q0`, `delta0` (the actuator
//! state Δ0), `u0`, `w0`. At `fmi2ExitInitializationMode` the gains are designed (or taken, see
//! `gains`) and the consistent start w(t0) = Δ0 − v*(Θ0 − Θc(t0), Q0) is computed; with
//! `start_on_manifold` = 1 (default) it is then moved to the end of the initial layer, the
//! root of w' = 0 at the same Θ0, Q0 ([`WClosedLoop::slow_start`](lv_reference::sim::WClosedLoop::slow_start)):
//! an off-manifold Δ0 (Δ0 = 0 at Θ̃0 = 180 deg gives y ≈ 16, κ(y) ≈ 1e110 and rates to match)
//! relaxes within ~1e-12 s in the exact loop while Θ, Q move by < 1e-13, but no
//! error-controlled importer can start there (fmpy's CVode fails at t = 0 with non-finite
//! derivatives). Measured: the runs from the exact and from the slow start agree to 1e-11 rad
//! in Θ, Q over 60 s at the stiff corner (lv-reference test). `start_on_manifold` = 0 keeps the
//! exact w0 (Co-Simulation's Radau IIA crosses the layer).
//!
//! ## Gains
//!
//! `gains` = 1 (default): the paper's gains, the case study's kp = 0.43, kd = 0.99 and κ1..κ10
//! (lv-reference `Gains::case_study`, variant `paper`) as the start values of `kp_manual`,
//! `kd_manual`, `kappa_manual_i` (tunable before initialization). `gains` = 0: designed on the
//! box `G_min` … `omega_min` as `lv_backstepping` does (Eq 59 → kp, kd; Appendices A-D → κ, the
//! continuous-time design: the sampled sets of `lv_backstepping` do not apply here). The gains
//! in effect are the calculated parameters `kp`, `kd`, `kappa_1..kappa_10`.
//!
//! ## Interfaces
//!
//! - **Model Exchange**: states `u` (100 m/s), `w` (10 m/s), `q` (0.1 rad/s), `theta` (1 rad),
//!   `delta_dev` (1e-8 rad); derivatives `der_*`; analytic directional derivatives
//!   ([`WClosedLoop::partials`](lv_reference::sim::WClosedLoop::partials): w.r.t. the five
//!   states and both inputs, curvature of v* included). `DefaultExperiment`: 0 … 60 s,
//!   tolerance [`DEFAULT_TOLERANCE`], step [`DEFAULT_STEP`] s. fmpy 0.3.32's default CVode
//!   (BDF, atol = rtol·nominal, its own finite-difference Jacobian) with that tolerance: the
//!   stiff corner in 1,266 steps (1,733 derivative evaluations, 0.12 s), |Θ̃(60 s)| = 4e-13
//!   rad; 20 samples of I3 within 6.6e-9 rad of the reference engine
//!   (`tests/python/test_pitch_loop.py`).
//! - **Co-Simulation**: inside `fmi2DoStep` the w-form loop is integrated by lv-reference's
//!   Radau IIA (rtol [`CS_RTOL`], atol [`CS_ATOL`], any communication step), with Θc(t) =
//!   theta_c + theta_c_dot·(t − t_k) over the step; the step size Radau proposes at the end of a
//!   step is the first one of the next and is part of the FMU state (save/restore continues bit
//!   for bit). The corner at 10 ms: 8.7 µs per doStep in-process (dostep bench), 0.08 s
//!   through fmpy; within 1e-11 rad of the Δ-form reference at steps of 1 ms … 2 s.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_core::{Jacobian, Model, ModelError, ParamCache, Values};
use lv_fmu_decl::backstepping::{BoxDomain, KAPPA};
use lv_fmu_decl::plant::Actuator;
use lv_model_description::{units, DefaultExperiment, ModelInfo, UnitDef, Variability};
use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::design::backstepping::KappaInputs;
use lv_reference::design::pd::{design_pd, PdSpecs};
use lv_reference::design::{synthesize, Variant};
use lv_reference::integrate::{Integrator, Radau5, Tolerances};
use lv_reference::params::{Interval, VehicleData};
use lv_reference::plant::{Plant, IQ, ITHETA, IU, IW, N_PLANT};
use lv_reference::sim::{ThetaCommand, WClosedLoop, IWD, K_THETA_C, K_THETA_C_DOT};
use std::sync::OnceLock;

/// Radau IIA tolerances inside `fmi2DoStep`.
pub const CS_RTOL: f64 = 1e-10;
pub const CS_ATOL: f64 = 1e-13;
/// Bound on the Radau steps inside one `fmi2DoStep` (a normal 10 ms step takes a few).
pub const MAX_STEPS_PER_DO_STEP: usize = 200_000;
/// DefaultExperiment tolerance (fmpy uses it as CVode's rtol, atol = rtol·nominal) and step.
pub const DEFAULT_TOLERANCE: f64 = 1e-10;
pub const DEFAULT_STEP: f64 = 0.01;
/// DefaultExperiment stop time, s (the case study's constant-command runs).
pub const DEFAULT_STOP: f64 = 60.0;

static UNITS: [UnitDef; 12] = [
    units::RAD,
    units::RAD_PER_S,
    units::M_PER_S,
    units::M_PER_S2,
    units::M,
    units::S,
    units::KG,
    units::KG_PER_S,
    units::KG_M2,
    units::KG_M2_PER_S,
    units::N,
    units::PER_S2,
];

fn kappa_doc(i: usize) -> String {
    format!(
        "κ{i} of Eq 54 in effect: kappa_manual_{i} (gains = 1, default) or the κ synthesis of section 4.3 / \
         Appendices A-D (variant paper) on the box and the designed kp, kd (gains = 0)"
    )
}

lv_fmu_core::variables! {
    /// The closed loop's variables: the plant's declared once in [`lv_fmu_decl::plant`] (shared
    /// with `lv_plant`), the command, box and manual gains in [`lv_fmu_decl::backstepping`]
    /// (shared with `lv_backstepping`); start values from `VehicleData::case_study` and
    /// `Gains::case_study`.
    fn variables() {}
    independent {
        time: f64 = 0 => shared(lv_fmu_decl::plant),
    }
    inputs Inputs {
        theta_c: f64 = 1 => shared(lv_fmu_decl::backstepping),
        theta_c_dot: f64 = 2 => input(
            0.0,
            "dΘc/dt, enters w' = Δ' − dv*/dt; give it with a moving command for the exact loop (left at 0 the \
             deflection follows v*(z) as the fast inner loop does, an error below 1e-13 rad for the case study's \
             pitch program); in Co-Simulation Θc(t) = theta_c + theta_c_dot·(t − t_k) over a step",
        )
        .unit("rad/s")
        .display("deg/s"),
    }
    outputs Outputs {
        theta: f64 = 10 => shared(lv_fmu_decl::plant),
        q: f64 = 11 => shared(lv_fmu_decl::plant),
        delta: f64 = 12 => shared(lv_fmu_decl::plant, "Engine deflection Δ = w + v*(z) (the actuator state of Eq 6)"),
        u: f64 = 13 => shared(lv_fmu_decl::plant),
        w: f64 = 14 => shared(lv_fmu_decl::plant),
        delta_sat: f64 = 15 => shared(lv_fmu_decl::plant),
        G: f64 = 16 => shared(lv_fmu_decl::plant),
        mass: f64 = 17 => shared(lv_fmu_decl::plant),
        delta_c: f64 = 18 => output("Commanded deflection Δc = −κ(y) (Eq 54)").unit("rad").display("deg"),
        y: f64 = 19 => output("y = (1 + Θ̃² + Q²)²·(Δ − v*(z)) = delta_dev/β*(z) (Eq 47, Eq 55)"),
    }
    locals Locals {
        delta_dev: f64 = 45 => local(
            "w = Δ − v*(z), v*(z) = −arcsin σ(kp Θ̃ + kd Q) (Eq 34): the fifth continuous state, in place of the \
             actuator state Δ (about 1e-10 rad on the slow manifold)",
        )
        .unit("rad")
        .nominal(1e-8),
        der_u: f64 = 40 => shared(lv_fmu_decl::plant, vr::U),
        der_w: f64 = 41 => shared(lv_fmu_decl::plant, vr::W),
        der_q: f64 = 42 => shared(lv_fmu_decl::plant, vr::Q),
        der_theta: f64 = 43 => shared(lv_fmu_decl::plant, vr::THETA),
        der_delta_dev: f64 = 44 => derivative(
            vr::DELTA_DEV,
            "dw/dt = (Δc − Δ)/τa − v*'(r)·(kp (Q − Θc') + kd Q') (Eq 6 minus dv*/dt)",
        )
        .unit("rad/s"),
    }
    parameters Params {
        lc0: f64 = 20 => shared(lv_fmu_decl::plant),
        lc_rate: f64 = 21 => shared(lv_fmu_decl::plant),
        I0: f64 = 22 => shared(lv_fmu_decl::plant),
        I_rate: f64 = 23 => shared(lv_fmu_decl::plant),
        m0: f64 = 24 => shared(lv_fmu_decl::plant),
        m_rate: f64 = 25 => shared(lv_fmu_decl::plant),
        thrust: f64 = 26 => shared(lv_fmu_decl::plant),
        delta_max: f64 = 27 => shared(lv_fmu_decl::plant, "of the saturation (Eq 5) and of σ (Eq 35)"),
        tau_a: f64 = 28 => shared(lv_fmu_decl::plant, Actuator::LagRequired),
        g [G_ACC]: f64 = 29 => shared(lv_fmu_decl::plant),
        theta0: f64 = 30 => shared(lv_fmu_decl::plant),
        q0: f64 = 31 => shared(lv_fmu_decl::plant),
        delta0: f64 = 32 => shared(lv_fmu_decl::plant, "; the state delta_dev starts at Δ0 − v*(Θ0 − Θc, Q0)"),
        u0: f64 = 33 => shared(lv_fmu_decl::plant),
        w0: f64 = 34 => shared(lv_fmu_decl::plant),
        start_on_manifold: i32 = 57 => fixed(
            1.0,
            "1 (default): start on the slow manifold — delta_dev(t0) is the root of its derivative at Θ0, Q0 (the end \
             of the initial layer, ~1e-12 s, in which Δ goes from delta0 to about v*(z0); Θ, Q move by < 1e-13 \
             there); needed by an importer's error-controlled solver when delta0 is off the manifold (e.g. delta0 \
             = 0 at a large attitude error: rates up to 1e110 rad/s). 0: delta_dev(t0) = delta0 − v*(z0) exactly \
             (the layer is integrated: Co-Simulation's Radau IIA crosses it)",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (exact delta0) or 1 (slow manifold)"),
        G_min [G_MIN]: f64 = 50 => shared(lv_fmu_decl::backstepping, BoxDomain::Positive),
        G_max [G_MAX]: f64 = 51 => shared(lv_fmu_decl::backstepping, BoxDomain::Positive),
        tau_a_min: f64 = 52 => shared(lv_fmu_decl::backstepping, BoxDomain::Positive),
        tau_a_max: f64 = 53 => shared(lv_fmu_decl::backstepping, BoxDomain::Positive),
        zeta_min: f64 = 54 => shared(lv_fmu_decl::backstepping),
        omega_min: f64 = 55 => shared(lv_fmu_decl::backstepping),
        gains: i32 = 56 => fixed(
            1.0,
            "1 = manual (default): kp, kd, kappa_i are kp_manual, kd_manual, kappa_manual_i, whose defaults are the \
             paper's gains (case study: 0.43, 0.99, κ of Appendices A-D on the printed box); 0 = designed on the box \
             G_min..omega_min (Eq 59 exact, κ synthesis variant paper)",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (designed) or 1 (manual)"),
        kp_manual: f64 = 60 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kd_manual: f64 = 61 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_1: f64 = 71 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_2: f64 = 72 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_3: f64 = 73 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_4: f64 = 74 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_5: f64 = 75 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_6: f64 = 76 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_7: f64 = 77 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_8: f64 = 78 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_9: f64 = 79 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
        kappa_manual_10: f64 = 80 => shared(lv_fmu_decl::backstepping, Variability::Fixed),
    }
    calculated Calc {
        kp: f64 = 90 => calculated("kp of v* (Eq 34) in effect: kp_manual (gains = 1) or Eq 59 on the box (gains = 0)"),
        kd: f64 = 91 => calculated("kd of v* (Eq 34) in effect, s: kd_manual (gains = 1) or Eq 59 on the box (gains = 0)")
            .unit("s"),
        kappa_1: f64 = 101 => calculated(kappa_doc(1)).element_of(KAPPA, 0),
        kappa_2: f64 = 102 => calculated(kappa_doc(2)).element_of(KAPPA, 1),
        kappa_3: f64 = 103 => calculated(kappa_doc(3)).element_of(KAPPA, 2),
        kappa_4: f64 = 104 => calculated(kappa_doc(4)).element_of(KAPPA, 3),
        kappa_5: f64 = 105 => calculated(kappa_doc(5)).element_of(KAPPA, 4),
        kappa_6: f64 = 106 => calculated(kappa_doc(6)).element_of(KAPPA, 5),
        kappa_7: f64 = 107 => calculated(kappa_doc(7)).element_of(KAPPA, 6),
        kappa_8: f64 = 108 => calculated(kappa_doc(8)).element_of(KAPPA, 7),
        kappa_9: f64 = 109 => calculated(kappa_doc(9)).element_of(KAPPA, 8),
        kappa_10: f64 = 110 => calculated(kappa_doc(10)).element_of(KAPPA, 9),
    }
}

/// The knowns every output and derivative may depend on (the states and the inputs).
const Z_DEPS: &[u32] = &[vr::Q, vr::THETA, vr::DELTA_DEV, vr::THETA_C];

/// Outputs and their knowns: Δ = w + v*(Θ − Θc, Q) and what follows from it depend on Θc
/// directly (a direct feedthrough of `theta_c`); the states are outputs of themselves.
static OUTPUT_DEPS: [(u32, &[u32]); 10] = [
    (vr::THETA, &[vr::THETA]),
    (vr::Q, &[vr::Q]),
    (vr::DELTA, Z_DEPS),
    (vr::U, &[vr::U]),
    (vr::W, &[vr::W]),
    (vr::DELTA_SAT, Z_DEPS),
    (vr::G, &[]),
    (vr::MASS, &[]),
    (vr::DELTA_C, Z_DEPS),
    (vr::Y, Z_DEPS),
];

static DERIVATIVE_DEPS: [(u32, &[u32]); 5] = [
    (vr::DER_U, &[vr::W, vr::Q, vr::THETA, vr::DELTA_DEV, vr::THETA_C]),
    (vr::DER_W, &[vr::U, vr::Q, vr::THETA, vr::DELTA_DEV, vr::THETA_C]),
    (vr::DER_Q, Z_DEPS),
    (vr::DER_THETA, &[vr::Q]),
    (vr::DER_DELTA_DEV, &[vr::Q, vr::THETA, vr::DELTA_DEV, vr::THETA_C, vr::THETA_C_DOT]),
];

/// The variable table of the closed-loop FMU (built once).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_pitch_loop",
        model_identifier: "lv_pitch_loop",
        description: "Closed pitch loop: plant (Eqs 1-6, 56), actuator lag and robust backstepping with the paper's κ \
                      (Eqs 34, 47, 54, 55), in the coordinates w = Δ − v*(z)",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &OUTPUT_DEPS,
        model_exchange: true,
        derivatives_depend_on: &DERIVATIVE_DEPS,
        provides_directional_derivative: true,
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(DEFAULT_STOP),
            tolerance: Some(DEFAULT_TOLERANCE),
            step_size: Some(DEFAULT_STEP),
        }),
        units: &UNITS,
        ..ModelInfo::DEFAULT
    })
}

/// The documentation page (`documentation/index.html` of the FMU).
pub fn documentation_html() -> String {
    documentation().html(model_info())
}

/// What the FMU is and its equations, written once for both pages (`documentation/index.html` and
/// `docs/fmus/<id>.md`, `lvfmu docs`).
pub fn documentation() -> lv_model_description::Documentation {
    let intro = "<p>The whole closed loop of the paper in one FMU: the launch-vehicle plant (Eqs 1-6, Eq 56), \
        the electro-hydraulic actuator lag τa and the robust backstepping autopilot with the paper's κ1..κ10 \
        (up to 1e98). Input: the command <code>theta_c</code> and its derivative <code>theta_c_dot</code>. Outputs: \
        those of lv_plant (same names and units) and <code>delta_c</code>, <code>y</code>.</p>\
        <p><b>Coordinates.</b> The fifth state is w = Δ − v*(z) (<code>delta_dev</code>, nominal 1e-8) instead of \
        the actuator state Δ: y = (1 + ‖z‖²)² w comes from the state, not from a difference of two nearly equal \
        numbers amplified by κ. It is the same ODE (not the reduced model): against the Δ form, max |ΔΘ| = 4.1e-12 \
        rad over I3, I4 samples and the stiff corner. The start state is given as lv_plant's (theta0, q0, delta0, \
        u0, w0); w0 = Δ0 − v*(z0) is computed at fmi2ExitInitializationMode.</p>\
        <p><b>Model Exchange</b>: integrate with any stiff solver (fmpy's default CVode works with the \
        DefaultExperiment tolerance 1e-10); analytic directional derivatives. <b>Co-Simulation</b>: Radau IIA \
        (rtol 1e-10) inside each fmi2DoStep, any communication step, Θc(t) = theta_c + theta_c_dot·(t − t_k) over \
        the step.</p>\
        <p><b>Gains.</b> gains = 1 (default): kp_manual, kd_manual, kappa_manual_i (defaults: the paper's 0.43, \
        0.99 and κ); gains = 0: designed on the box (Eq 59, Appendices A-D). The gains in effect: kp, kd, \
        kappa_i.</p>\
        <p>Refused (fmi2Error, naming the variable and the allowed range): a value outside its <i>accepted</i> \
        column, tau_a = 0, lc(t), I(t) or m(t) ≤ 0 over [startTime, stopTime], a box with G_min > G_max or \
        tau_a_min > tau_a_max, all κi = 0, non-finite values.</p>";
    let eqs = "<div class=\"eq\">(1) U̇ = −g cos Θ + a cos(sat Δ) − Q W,  a = Tc/m(t)</div>\
        <div class=\"eq\">(2) Ẇ = −g sin Θ + a sin(sat Δ) + Q U</div>\
        <div class=\"eq\">(3) Q̇ = G(t) sin(sat Δ)</div>\
        <div class=\"eq\">(4) Θ̇ = Q</div>\
        <div class=\"eq\">(34) v*(z) = −arcsin σ(kp Θ̃ + kd Q),  Θ̃ = Θ − Θc,  Δ = w + v*(z)</div>\
        <div class=\"eq\">(47) y = (1 + Θ̃² + Q²)² w,  (54) Δc = −κ(y) = −Σ κi |y|^i sgn y</div>\
        <div class=\"eq\">ẇ = (Δc − Δ)/τa − v*'(r)·(kp (Q − Θ̇c) + kd Q̇)</div>";
    lv_model_description::Documentation::new(intro, eqs)
}

/// The values of this FMU's parameters that make it the given reference plant and initial
/// state (those of `lv_plant::parameters_for`, [`lv_fmu_decl::plant::parameters_for`]: for
/// constant-G plants the lc0, lc_rate, I0, I_rate, m_rate of `Plant::constant_g`); the gains
/// stay the defaults (the paper's).
pub fn parameters_for(
    p: &lv_reference::plant::Plant,
    x0: &lv_reference::plant::PlantState,
) -> Vec<(&'static str, f64)> {
    lv_fmu_decl::plant::parameters_for(p, x0)
}

/// The plant parameters as the reference crate's [`Plant`].
fn plant_from(p: &Params) -> Plant {
    let vehicle = VehicleData {
        lc0: p.lc0,
        lc_rate: p.lc_rate,
        i0: p.I0,
        i_rate: p.I_rate,
        m0: p.m0,
        m_rate: p.m_rate,
        thrust_nominal: p.thrust,
        delta_max: p.delta_max,
        tau_nominal: p.tau_a,
        tf: VehicleData::case_study().tf,
        g: p.g,
    };
    Plant { vehicle, thrust: vehicle.thrust_nominal, tau_a: vehicle.tau_nominal }
}

/// lc, I, m of Eq 56 positive at `t`.
fn positive_at(p: &Plant, t: f64) -> Result<(), ModelError> {
    let v = &p.vehicle;
    for (what, base, rate, val) in [
        ("lc", names::LC0, names::LC_RATE, v.lc(t)),
        ("I", names::I0, names::I_RATE, v.inertia(t)),
        ("m", names::M0, names::M_RATE, v.mass(t)),
    ] {
        if val.is_nan() || val <= 0.0 {
            return Err(format!(
                "{what}(t) = {base} + {rate}·t reaches {val} at t = {t} s: parameters `{base}`, `{rate}` must keep \
                 {what}(t) > 0 over the whole run (Eq 56)"
            )
            .into());
        }
    }
    Ok(())
}

fn calc_of(kp: f64, kd: f64, k: [f64; 10]) -> Calc {
    Calc {
        kp,
        kd,
        kappa_1: k[0],
        kappa_2: k[1],
        kappa_3: k[2],
        kappa_4: k[3],
        kappa_5: k[4],
        kappa_6: k[5],
        kappa_7: k[6],
        kappa_8: k[7],
        kappa_9: k[8],
        kappa_10: k[9],
    }
}

/// The gains in effect at initialization: manual, or designed on the box.
fn design(p: &Params) -> Result<(Calc, Option<String>), ModelError> {
    if p.gains == 1 {
        let k = [
            p.kappa_manual_1,
            p.kappa_manual_2,
            p.kappa_manual_3,
            p.kappa_manual_4,
            p.kappa_manual_5,
            p.kappa_manual_6,
            p.kappa_manual_7,
            p.kappa_manual_8,
            p.kappa_manual_9,
            p.kappa_manual_10,
        ];
        return Ok((calc_of(p.kp_manual, p.kd_manual, k), None));
    }
    if p.G_min > p.G_max {
        return Err(format!("`G_min` = {} > `G_max` = {}: expected G_min <= G_max", p.G_min, p.G_max).into());
    }
    if p.tau_a_min > p.tau_a_max {
        return Err(format!(
            "`tau_a_min` = {} > `tau_a_max` = {}: expected tau_a_min <= tau_a_max",
            p.tau_a_min, p.tau_a_max
        )
        .into());
    }
    let (g, tau) = (Interval::new(p.G_min, p.G_max), Interval::new(p.tau_a_min, p.tau_a_max));
    let pd = design_pd(&PdSpecs { zeta_min: p.zeta_min, omega_min: p.omega_min }, g);
    let k = synthesize(&KappaInputs { kp: pd.kp, kd: pd.kd, g, tau_a: tau, delta_max: p.delta_max }, Variant::Paper);
    if let Some(i) = k.kappa.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(format!(
            "the κ synthesis (Appendices A-D) gives kappa_{} = {} for the box G in [{}, {}], tau_a in [{}, {}]: not a \
             finite gain >= 0 (choose a smaller box)",
            i + 1,
            k.kappa[i],
            p.G_min,
            p.G_max,
            p.tau_a_min,
            p.tau_a_max
        )
        .into());
    }
    let msg = format!(
        "design at initialization (gains = 0): Eq 59 kp = {:.6}, kd = {:.6}; kappa_1..kappa_10 = {:?}",
        pd.kp, pd.kd, k.kappa
    );
    Ok((calc_of(pd.kp, pd.kd, k.kappa), Some(msg)))
}

/// The law of the gains in effect (the calculated parameters) and the plant.
fn law_and_plant(v: &Values) -> Result<(BacksteppingLaw, Plant), ModelError> {
    let p = Params::read(v)?;
    let c = Calc::read(v)?;
    let kappa =
        [c.kappa_1, c.kappa_2, c.kappa_3, c.kappa_4, c.kappa_5, c.kappa_6, c.kappa_7, c.kappa_8, c.kappa_9, c.kappa_10];
    if kappa.iter().all(|k| *k == 0.0) {
        return Err(format!(
            "kappa_1..kappa_10 are all 0 (`{}`..`{}` with gains = 1): expected at least one > 0 (κ must be of class K∞)",
            names::KAPPA_MANUAL_1,
            names::KAPPA_MANUAL_10
        )
        .into());
    }
    if !(c.kp > 0.0 && c.kd > 0.0) || kappa.iter().any(|k| !(k.is_finite() && *k >= 0.0)) {
        return Err(format!(
            "gains in effect kp = {}, kd = {}, kappa = {kappa:?}: expected kp, kd > 0, kappa_i >= 0",
            c.kp, c.kd
        )
        .into());
    }
    Ok((BacksteppingLaw { kp: c.kp, kd: c.kd, kappa, delta_max: p.delta_max }, plant_from(&p)))
}

/// The state names, in the order of the state vector `[U, W, Q, Θ, w]`.
const STATE_NAMES: [&str; N_PLANT] = [names::U, names::W, names::Q, names::THETA, names::DELTA_DEV];

/// The closed-loop FMU's model: the w-form state and Radau's proposed next step size (and a
/// cache of the law and plant, not part of the state).
#[derive(Debug, Clone, PartialEq)]
pub struct PitchLoopFmu {
    /// `[U, W, Q, Θ, w]`.
    x: [f64; N_PLANT],
    /// Step size Radau IIA tries first in the next `do_step` (0 = choose).
    h_next: f64,
    log: Vec<(&'static str, String)>,
    /// [`law_and_plant`] for the current parameter generation (rebuilt, so checked again, after
    /// any change of a parameter or calculated parameter, fmi2Reset and a restored or
    /// deserialized FMU state).
    law_plant: ParamCache<(BacksteppingLaw, Plant)>,
}

impl PitchLoopFmu {
    /// [`law_and_plant`], cached per parameter generation.
    fn law_and_plant(&self, v: &Values) -> Result<(BacksteppingLaw, Plant), ModelError> {
        self.law_plant.get(v, law_and_plant)
    }

    /// The states `[U, W, Q, Θ, w]`.
    pub fn states(&self) -> [f64; N_PLANT] {
        self.x
    }

    /// The loop at the inputs in `v` (Θc from the communication point `t0` on).
    fn system<'a>(law: &'a BacksteppingLaw, plant: Plant, v: &Values, t0: f64) -> Result<WClosedLoop<'a>, ModelError> {
        let i = Inputs::read(v)?;
        Ok(WClosedLoop {
            plant,
            law,
            command: ThetaCommand::Ramp { t0, theta_c: i.theta_c, theta_c_dot: i.theta_c_dot },
        })
    }

    fn write_outputs(&self, lp: &WClosedLoop<'_>, v: &mut Values, t: f64) -> Result<(), ModelError> {
        let pt = lp.eval(t, &self.x);
        let x = &self.x;
        let o = Outputs {
            theta: x[ITHETA],
            q: x[IQ],
            delta: pt.delta,
            u: x[IU],
            w: x[IW],
            delta_sat: pt.delta_sat,
            G: pt.g,
            mass: pt.mass,
            delta_c: pt.delta_c,
            y: pt.y,
        };
        if !(pt.delta.is_finite() && pt.delta_c.is_finite() && pt.y.is_finite() && pt.g.is_finite()) {
            return Err(format!(
                "non-finite output at t = {t} s: delta = {}, delta_c = {}, y = {} (delta_dev = {:e})",
                pt.delta, pt.delta_c, pt.y, x[IWD]
            )
            .into());
        }
        o.write(v)
    }
}

impl Model for PitchLoopFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }

    fn new(_values: &Values) -> Self {
        PitchLoopFmu { x: [0.0; N_PLANT], h_next: 0.0, log: Vec::new(), law_plant: ParamCache::new() }
    }

    fn initialize(&mut self, v: &mut Values, start_time: f64, stop_time: Option<f64>) -> Result<(), ModelError> {
        let p = Params::read(v)?;
        let plant = plant_from(&p);
        positive_at(&plant, start_time)?;
        if let Some(stop) = stop_time {
            positive_at(&plant, stop).map_err(|e| format!("{e} (stopTime = {stop} s)"))?;
        }
        let (calc, msg) = design(&p)?;
        calc.write(v)?;
        self.log.clear();
        if let Some(m) = msg {
            self.log.push(("logAll", m));
        }
        let (law, plant) = self.law_and_plant(v)?;
        let lp = Self::system(&law, plant, v, start_time)?;
        // The consistent start: w0 = Δ0 − v*(Θ0 − Θc(t0), Q0), then (default) the end of the
        // initial layer.
        let x0 = lp.to_w(start_time, &[p.u0, p.w0, p.q0, p.theta0, p.delta0]);
        self.x = if p.start_on_manifold == 1 { lp.slow_start(start_time, &x0) } else { x0 };
        self.h_next = 0.0;
        self.write_outputs(&lp, v, start_time)
    }

    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        let (law, plant) = self.law_and_plant(v)?;
        let t_end = t + h;
        // Eq 56 is linear in t and was positive at t: positive at t_end means on the whole step.
        positive_at(&plant, t_end)?;
        let lp = Self::system(&law, plant, v, t)?;
        let tol = Tolerances {
            rtol: CS_RTOL,
            atol: CS_ATOL,
            h_max: 0.0,
            h_init: self.h_next,
            max_steps: MAX_STEPS_PER_DO_STEP,
        };
        let mut integ = Radau5::new(tol);
        let mut x = self.x;
        let mut tt = t;
        integ
            .advance(&lp, &mut tt, &mut x, t_end)
            .map_err(|e| format!("integration of the closed loop (Radau IIA) failed: {e}"))?;
        if let Some(bad) = x.iter().position(|s| !s.is_finite()) {
            let name = STATE_NAMES.get(bad).unwrap_or(&"?");
            return Err(format!("state `{name}` became non-finite at t = {t_end} s").into());
        }
        self.x = x;
        self.h_next = integ.step_size();
        self.write_outputs(&lp, v, t_end)
    }

    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        let (law, plant) = self.law_and_plant(v)?;
        let lp = Self::system(&law, plant, v, t)?;
        self.write_outputs(&lp, v, t)
    }

    fn take_log(&mut self) -> Vec<(&'static str, String)> {
        std::mem::take(&mut self.log)
    }

    fn continuous_states(&self, x: &mut [f64]) {
        for (o, v) in x.iter_mut().zip(&self.x) {
            *o = *v;
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        match x {
            [u, w, q, theta, dev] => {
                self.x = [*u, *w, *q, *theta, *dev];
                Ok(())
            }
            _ => Err(format!("expected {N_PLANT} states (U, W, Q, Θ, delta_dev), got {}", x.len()).into()),
        }
    }

    fn derivatives(&self, v: &Values, t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        let (law, plant) = self.law_and_plant(v)?;
        positive_at(&plant, t)?;
        if dx.len() != N_PLANT {
            return Err(format!("expected {N_PLANT} derivatives, got room for {}", dx.len()).into());
        }
        let lp = Self::system(&law, plant, v, t)?;
        dx.copy_from_slice(&lp.eval(t, &self.x).dx);
        Ok(())
    }

    fn jacobian(&self, v: &Values, t: f64) -> Result<Option<Jacobian>, ModelError> {
        let (law, plant) = self.law_and_plant(v)?;
        positive_at(&plant, t)?;
        let lp = Self::system(&law, plant, v, t)?;
        let p = lp.partials(t, &self.x);
        let states = [vr::U, vr::W, vr::Q, vr::THETA, vr::DELTA_DEV];
        let ders = [vr::DER_U, vr::DER_W, vr::DER_Q, vr::DER_THETA, vr::DER_DELTA_DEV];
        let outputs = [vr::THETA, vr::Q, vr::DELTA, vr::U, vr::W, vr::DELTA_SAT, vr::G, vr::MASS, vr::DELTA_C, vr::Y];
        // Knowns in the column order of the partials: the states, Θc, Θc'.
        let mut knowns = states.to_vec();
        knowns.extend([vr::THETA_C, vr::THETA_C_DOT]);
        debug_assert!(
            knowns.get(K_THETA_C) == Some(&vr::THETA_C) && knowns.get(K_THETA_C_DOT) == Some(&vr::THETA_C_DOT)
        );
        let mut j = Jacobian::new([&ders[..], &outputs[..]].concat(), knowns.clone());
        for (i, d) in ders.iter().enumerate() {
            for (k, known) in knowns.iter().enumerate() {
                j.set(*d, *known, p.dx[i][k]);
            }
        }
        for (k, known) in knowns.iter().enumerate() {
            j.set(vr::DELTA, *known, p.delta[k]);
            j.set(vr::DELTA_SAT, *known, p.delta_sat[k]);
            j.set(vr::DELTA_C, *known, p.delta_c[k]);
            j.set(vr::Y, *known, p.y[k]);
        }
        for (o, s) in [(vr::THETA, vr::THETA), (vr::Q, vr::Q), (vr::U, vr::U), (vr::W, vr::W)] {
            j.set(o, s, 1.0);
        }
        Ok(Some(j))
    }

    fn state(&self) -> Vec<f64> {
        let mut s = self.x.to_vec();
        s.push(self.h_next);
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        match s {
            [u, w, q, theta, dev, h] if s.iter().all(|x| x.is_finite()) && *h >= 0.0 => {
                self.x = [*u, *w, *q, *theta, *dev];
                self.h_next = *h;
                Ok(())
            }
            _ => {
                Err(format!("expected 6 finite numbers (U, W, Q, Θ, delta_dev, next step size >= 0), got {s:?}").into())
            }
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PitchLoopFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(PitchLoopFmu);

#[cfg(test)]
mod tests {
    use super::*;
    use lv_fmu_decl::backstepping::case_study;

    #[test]
    fn defaults_are_the_papers_gains_and_pass_their_rules() {
        let v = Values::start(model_info());
        let p = Params::read(&v).map_err(|e| e.to_string());
        let cs = case_study();
        assert_eq!(p.as_ref().map(|p| (p.gains, p.kp_manual, p.kd_manual)), Ok((1, 0.43, 0.99)));
        assert_eq!(p.map(|p| p.kappa_manual_10), Ok(cs.kappa.kappa[9]));
        assert!(Inputs::read(&v).is_ok());
        let m = PitchLoopFmu::new(&v);
        let e = m.check_set(vr::TAU_A, 0.0, &v).map_err(|e| e.to_string()).err().unwrap_or_default();
        assert!(e.starts_with("parameter `tau_a` = 0 is not allowed: expected tau_a > 0 s"), "{e}");
        // The plant's names and value references are lv_plant's.
        for n in ["theta", "q", "delta", "u", "w", "delta_sat", "G", "mass", "lc0", "I_rate", "tau_a", "theta0", "w0"] {
            assert!(model_info().var_by_name(n).is_some(), "{n}");
        }
        assert_eq!((vr::THETA, vr::LC0, vr::W0, vr::DELTA_C, vr::Y), (10, 20, 34, 18, 19));
    }

    /// Initialization computes w0 = Δ0 − v*(z0) and writes the gains in effect.
    #[test]
    fn consistent_start() {
        let mut v = Values::start(model_info());
        for (vr, x) in [(vr::THETA0, 1.0), (vr::Q0, 0.05), (vr::DELTA0, 0.02)] {
            assert!(v.set_real(vr, x).is_ok());
        }
        assert!(v.set_real(vr::THETA_C, 0.3).is_ok());
        assert!(v.set_integer(vr::START_ON_MANIFOLD, 0).is_ok());
        let mut m = PitchLoopFmu::new(&v);
        assert_eq!(m.initialize(&mut v, 0.0, Some(60.0)), Ok(()));
        let law =
            BacksteppingLaw { kp: 0.43, kd: 0.99, kappa: case_study().kappa.kappa, delta_max: 10f64.to_radians() };
        let expect = 0.02 - law.v_star(1.0 - 0.3, 0.05);
        assert!((m.states()[IWD] - expect).abs() < 1e-15, "{:?}", m.states());
        // Δ = w + v* gives Δ0 back (to rounding).
        assert!(v.real(vr::DELTA).is_ok_and(|d| (d - 0.02).abs() < 1e-16));
        assert_eq!(v.real(vr::KAPPA_1).ok(), Some(case_study().kappa.kappa[0]));
        // The default: on the slow manifold (|w| tiny, Δ ≈ v*).
        assert!(v.set_integer(vr::START_ON_MANIFOLD, 1).is_ok());
        assert_eq!(m.initialize(&mut v, 0.0, Some(60.0)), Ok(()));
        assert!(m.states()[IWD].abs() < 1e-10 && expect.abs() > 0.01, "{:?}", m.states());
    }
}
