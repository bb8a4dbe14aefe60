//! # lv_plant — the launch-vehicle plant as an FMI 2.0 Co-Simulation and Model Exchange FMU
//!
//! The reference model ([`lv_reference::plant::Plant`]: Eqs 1-6 with Eq 56) plus one variable
//! table ([`model_info`]). Inside `fmi2DoStep` the commanded deflection `delta_c` is held over
//! [t, t + h] ([`lv_reference::sim::HeldPlant`]) and the plant is integrated with Dormand–Prince
//! 5(4) at rtol = 1e-12, atol = 1e-14; the step size the integrator proposes at the end of one
//! communication step is the first step it tries in the next one (it is part of the FMU state, so
//! a saved and restored state continues bit for bit).
//!
//! **Model Exchange** (the same binary): continuous states U, W, Q, Θ (the outputs `u`, `w`,
//! `q`, `theta`) and the actuator state Δ (the local `delta_state`), derivatives `der_*`, nominals
//! 100 m/s, 10 m/s, 0.1 rad/s, 1 rad, 0.1 rad; analytic directional derivatives
//! ([`lv_reference::plant::Plant::jacobian`]); two event indicators Δ̄ ∓ Δ at the saturation
//! corners. **τa = 0** (ideal actuator): the Δ state is frozen (derivative 0, it keeps its
//! initial value 0) and the applied deflection `delta` is `delta_c` (a direct feedthrough), as in
//! Co-Simulation.
//!
//! Time is the FMU's simulation time: Eq 56 is evaluated at it (startTime = 0 is ignition).
//!
//! Build the FMU binary with `--features export` (that feature invokes
//! [`lv_fmi2::export_fmi2!`]); without it the crate is a plain library (for `model_info()`).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_core::{Jacobian, Model, ModelError, ParamCache, Values};
use lv_fmu_decl::plant::Actuator;
use lv_model_description::{units, DefaultExperiment, ModelInfo, UnitDef};
use lv_reference::integrate::{Dopri5, Integrator, Tolerances};
use lv_reference::nonlin::sat;
use lv_reference::params::VehicleData;
use lv_reference::plant::{Plant, IDELTA, IQ, ITHETA, IU, IW, N_PLANT};
use lv_reference::sim::HeldPlant;
use std::sync::OnceLock;

/// Default largest accepted |delta_c|, rad (the parameter `delta_c_max`). The deflection
/// saturates at `delta_max` anyway (Eq 5), so any command beyond it acts the same; a held command
/// beyond 1e6 rad means the autopilot upstream has diverged, and letting it through would only
/// push the actuator state towards overflow. A Model Exchange master integrating the paper's κ
/// sets `delta_c_max` to the largest double: there Δc is −1e111 at the stiff corner's start and
/// the Newton iterations of a stiff solver evaluate |Δc| up to 1e308.
pub const DELTA_C_LIMIT: f64 = 1e6;

/// Integrator tolerances used inside `fmi2DoStep`.
pub const RTOL: f64 = 1e-12;
pub const ATOL: f64 = 1e-14;

/// Bound on the integrator steps inside one fmi2DoStep (about 0.3 s of work): a step the
/// integrator cannot finish within it fails quickly (fmi2Error, state error) instead of
/// blocking the importer for seconds (a normal 10 ms step takes a handful).
pub const MAX_STEPS_PER_DO_STEP: usize = 1_000_000;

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

lv_fmu_core::variables! {
    /// The plant's variables (declared once in [`lv_fmu_decl::plant`], shared with
    /// `lv_pitch_loop`; start values from [`VehicleData::case_study`]).
    fn variables() {}
    independent {
        time: f64 = 0 => shared(lv_fmu_decl::plant),
    }
    inputs Inputs {
        delta_c: f64 = 1 => input(
            0.0,
            "Commanded engine deflection Δc (Eq 6), held over each communication step; finite, |Δc| ≤ \
             delta_c_max (default 1e6 rad: a larger command means the autopilot diverged; Δ saturates at \
             delta_max anyway)",
        )
        .unit("rad")
        .display("deg"),
    }
    outputs Outputs {
        theta: f64 = 10 => shared(lv_fmu_decl::plant),
        q: f64 = 11 => shared(lv_fmu_decl::plant),
        delta: f64 = 12 => shared(
            lv_fmu_decl::plant,
            "Engine deflection Δ: the actuator state of Eq 6, or Δc itself when tau_a = 0 \
             (then a direct feedthrough of delta_c)",
        ),
        u: f64 = 13 => shared(lv_fmu_decl::plant),
        w: f64 = 14 => shared(lv_fmu_decl::plant),
        delta_sat: f64 = 15 => shared(lv_fmu_decl::plant),
        G: f64 = 16 => shared(lv_fmu_decl::plant),
        mass: f64 = 17 => shared(lv_fmu_decl::plant),
    }
    locals Locals {
        delta_state: f64 = 18 => local(
            "Actuator state Δ of Eq 6 (the fifth continuous state); with tau_a = 0 it is frozen (derivative 0) and \
             the applied deflection `delta` is delta_c",
        )
        .unit("rad")
        .display("deg")
        .nominal(0.1),
        der_u: f64 = 40 => shared(lv_fmu_decl::plant, vr::U),
        der_w: f64 = 41 => shared(lv_fmu_decl::plant, vr::W),
        der_q: f64 = 42 => shared(lv_fmu_decl::plant, vr::Q),
        der_theta: f64 = 43 => shared(lv_fmu_decl::plant, vr::THETA),
        der_delta_state: f64 = 44 => derivative(vr::DELTA_STATE, "dΔ/dt = (Δc − Δ)/τa (Eq 6); 0 when tau_a = 0")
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
        delta_max: f64 = 27 => shared(lv_fmu_decl::plant, "of the saturation (Eq 5)"),
        tau_a: f64 = 28 => shared(lv_fmu_decl::plant, Actuator::IdealAllowed),
        g [G_ACC]: f64 = 29 => shared(lv_fmu_decl::plant),
        theta0: f64 = 30 => shared(lv_fmu_decl::plant),
        q0: f64 = 31 => shared(lv_fmu_decl::plant),
        delta0: f64 = 32 => shared(lv_fmu_decl::plant, " (ignored when tau_a = 0: Δ = Δc)"),
        u0: f64 = 33 => shared(lv_fmu_decl::plant),
        w0: f64 = 34 => shared(lv_fmu_decl::plant),
        delta_c_max: f64 = 35 => fixed(
            DELTA_C_LIMIT,
            "Largest accepted |delta_c|, rad, > 0 (fmi2SetReal refuses a larger command). Default 1e6: under a \
             sample-and-hold master a larger held command means the autopilot diverged. A Model Exchange master \
             integrating the paper's κ (Δc ≈ −1e111 at Θ̃ = 180 deg, up to 1e308 inside a stiff solver's Newton \
             iterations) sets it to the largest double",
        )
        .min(0.0)
        .unit("rad")
        .check(|x| x > 0.0, "{name} > 0 rad"),
    }
}

/// The values of this FMU's parameters that make it the given reference plant and initial
/// state (for constant-G plants, the lc0, lc_rate, I0, I_rate, m_rate that
/// `Plant::constant_g` set): what a master sets to co-simulate a scenario run
/// ([`lv_fmu_decl::plant::parameters_for`], shared with `lv_pitch_loop`).
pub fn parameters_for(
    p: &lv_reference::plant::Plant,
    x0: &lv_reference::plant::PlantState,
) -> Vec<(&'static str, f64)> {
    lv_fmu_decl::plant::parameters_for(p, x0)
}

/// Outputs and the knowns (inputs, continuous states) they depend on: `delta`/`delta_sat` are
/// the actuator state, or Δc itself when tau_a = 0 (declared as depending on both for every
/// tau_a: the table cannot depend on a parameter); the states are outputs of themselves; G and
/// the mass are functions of time only.
static OUTPUT_DEPS: [(u32, &[u32]); 8] = [
    (vr::THETA, &[vr::THETA]),
    (vr::Q, &[vr::Q]),
    (vr::DELTA, &[vr::DELTA_C, vr::DELTA_STATE]),
    (vr::U, &[vr::U]),
    (vr::W, &[vr::W]),
    (vr::DELTA_SAT, &[vr::DELTA_C, vr::DELTA_STATE]),
    (vr::G, &[]),
    (vr::MASS, &[]),
];

/// The state derivatives (Eqs 1-4, 6) and their knowns (the union over tau_a = 0 and > 0).
static DERIVATIVE_DEPS: [(u32, &[u32]); 5] = [
    (vr::DER_U, &[vr::DELTA_C, vr::W, vr::Q, vr::THETA, vr::DELTA_STATE]),
    (vr::DER_W, &[vr::DELTA_C, vr::U, vr::Q, vr::THETA, vr::DELTA_STATE]),
    (vr::DER_Q, &[vr::DELTA_C, vr::DELTA_STATE]),
    (vr::DER_THETA, &[vr::Q]),
    (vr::DER_DELTA_STATE, &[vr::DELTA_C, vr::DELTA_STATE]),
];

/// Number of event indicators declared: 0. [`Model::event_indicators`] computes Δ̄ − Δ and
/// Δ̄ + Δ (sign changes at the saturation corners of Eq 5, where the right-hand side has a kink),
/// but declaring them did not make fmpy's CVode more accurate (measured on a 10 s run with
/// τa = 0.5 s that crosses both corners four times, max |ΔΘ| against the Co-Simulation run at
/// rtol 1e-12: rtol 1e-4: 9.5e-4 with / 8.0e-4 without; 1e-6: 1.4e-5 / 7.9e-6; 1e-8: 8.7e-8 /
/// 3.7e-7; 1e-10: 8.3e-9 / 5.9e-9 rad) while costing 10-35 % more derivative evaluations and
/// twice the wall time (the indicators are evaluated at every step): CVode's error control
/// handles the C0 kink. Set to 2 to declare them.
pub const EVENT_INDICATORS: u32 = 0;

static INFO: OnceLock<ModelInfo> = OnceLock::new();

/// The variable table of the plant FMU (built once; start values from
/// [`VehicleData::case_study`]).
pub fn model_info() -> &'static ModelInfo {
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_plant",
        model_identifier: "lv_plant",
        description: "Launch-vehicle upper stage, pitch plane: rigid body (Eqs 1-4), deflection saturation (Eq 5), \
                      electro-hydraulic actuator lag (Eq 6), time-varying lc, I, m (Eq 56)",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &OUTPUT_DEPS,
        model_exchange: true,
        derivatives_depend_on: &DERIVATIVE_DEPS,
        event_indicators: EVENT_INDICATORS,
        provides_directional_derivative: true,
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(VehicleData::case_study().tf),
            tolerance: None,
            step_size: Some(0.01),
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
    let intro = "<p>The plant of the paper: pitch-plane dynamics of a launch-vehicle upper stage above the \
        atmosphere, steered by thrust-vector control through an electro-hydraulic actuator. \
        Input: the commanded deflection <code>delta_c</code>. Outputs: the states Θ, Q, Δ, U, W and \
        the diagnostics sat(Δ), G(t), m(t).</p>\
        <p>Inside each communication step [t, t+h] the input is held constant and the five states are \
        integrated with Dormand–Prince 5(4) (rtol 1e-12, atol 1e-14; the step size is carried from one \
        communication step to the next and is part of the FMU state): the error per 10 ms step is below \
        1e-9 rad whatever step size the master picks.</p>\
        <p>Refused (fmi2Error, message naming the variable and the allowed range): a value outside its \
        <i>accepted</i> column in the variable table below or its [min, max]; non-finite values; lc(t), \
        I(t) or m(t) ≤ 0 at any time of [startTime, stopTime] when a stop time is given (checked at \
        fmi2ExitInitializationMode), else at the end of the step that would reach it (the step fails).</p>";
    let eqs = "<p>With a = Tc/m(t) and sat Δ = clamp(Δ, −Δ̄, Δ̄):</p>\
        <div class=\"eq\">(1) U̇ = −g cos Θ + a cos(sat Δ) − Q W</div>\
        <div class=\"eq\">(2) Ẇ = −g sin Θ + a sin(sat Δ) + Q U</div>\
        <div class=\"eq\">(3) Q̇ = G(t) sin(sat Δ),  G(t) = lc(t) Tc / I(t)  (Eq 7)</div>\
        <div class=\"eq\">(4) Θ̇ = Q</div>\
        <div class=\"eq\">(5) sat Δ = Δ if |Δ| ≤ Δ̄, Δ̄ sgn Δ otherwise</div>\
        <div class=\"eq\">(6) Δ̇ = (Δc − Δ)/τa  (τa = 0: Δ = Δc)</div>\
        <div class=\"eq\">(56) lc = lc0 + lc_rate·t,  I = I0 + I_rate·t,  m = m0 + m_rate·t</div>";
    lv_model_description::Documentation::new(intro, eqs)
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

/// Eq 56 quantities that must stay positive: (what, rate name, value at `t`).
fn positive_at(p: &Plant, t: f64) -> Result<(), ModelError> {
    let v = &p.vehicle;
    for (what, unit, base, b, rate, r, val) in [
        ("lc", "m", names::LC0, v.lc0, names::LC_RATE, v.lc_rate, v.lc(t)),
        ("I", "kg.m2", names::I0, v.i0, names::I_RATE, v.i_rate, v.inertia(t)),
        ("m", "kg", names::M0, v.m0, names::M_RATE, v.m_rate, v.mass(t)),
    ] {
        if val.is_nan() || val <= 0.0 {
            return Err(format!(
                "{what}(t) = {base} + {rate}·t = {b} + ({r})·t reaches {val} {unit} at t = {t} s: parameters `{base}`, \
                 `{rate}` must keep {what}(t) > 0 {unit} over the whole run (Eq 56)"
            )
            .into());
        }
    }
    Ok(())
}

/// The parameters as a [`Plant`], each checked alone, and the parameters. Kept per parameter
/// generation in [`PlantFmu`]'s cache (rebuilt, so checked again, after every change of a
/// parameter, fmi2Reset and a restored or deserialized FMU state: such values cannot bypass the
/// checks).
fn plant_checked(v: &Values) -> Result<(Plant, Params), ModelError> {
    let p = Params::read(v)?;
    Ok((plant_from(&p), p))
}

/// Every check of the parameters at initialization: each one alone, then Eq 56 over
/// [start, stop] (linear in t: its ends suffice).
fn validate(v: &Values, start: f64, stop: Option<f64>) -> Result<(Plant, Params), ModelError> {
    let (plant, p) = plant_checked(v)?;
    positive_at(&plant, start)?;
    if let Some(stop) = stop {
        positive_at(&plant, stop).map_err(|e| format!("{e} (stopTime = {stop} s)"))?;
    }
    Ok((plant, p))
}

/// The state names, in the order of the state vector `[U, W, Q, Θ, Δ]`.
const STATE_NAMES: [&str; N_PLANT] = [names::U, names::W, names::Q, names::THETA, names::DELTA];

/// The plant FMU's model: the five states and the integrator's proposed next step size (and a
/// cache of the checked parameters, not part of the state).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFmu {
    /// `[U, W, Q, Θ, Δ]` (Δ = 0 when tau_a = 0).
    x: [f64; N_PLANT],
    /// Step size Dormand–Prince will try first in the next `do_step` (0 = choose).
    h_next: f64,
    /// [`plant_checked`] for the current parameter generation.
    params: ParamCache<(Plant, Params)>,
    /// The integrator's buffers, reused from step to step (no allocation per doStep).
    integ: Workspace,
}

/// The Dormand–Prince object of `do_step`, kept only for its buffers: each step resets it to
/// what `Dopri5::new` gives (step size 0 with `h_init` = the carried step, fresh controller
/// memory), so a step computes exactly what a fresh integrator would. Not part of the state:
/// two workspaces compare equal, and a clone is a new empty workspace (the glue clones the model
/// to validate new continuous states: copying buffers there would allocate for nothing).
#[derive(Debug)]
struct Workspace(Dopri5);

impl Clone for Workspace {
    fn clone(&self) -> Self {
        Workspace::new()
    }
}

impl Workspace {
    fn new() -> Self {
        Workspace(Dopri5::new(Tolerances::default()))
    }

    /// The integrator as `Dopri5::new(tol)` would be, with the buffers kept.
    fn fresh(&mut self, tol: Tolerances) -> &mut Dopri5 {
        self.0.tol = tol;
        self.0.reset();
        &mut self.0
    }
}

impl PartialEq for Workspace {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl PlantFmu {
    /// The checked parameters and their [`Plant`] (cached per parameter generation).
    fn plant(&self, v: &Values) -> Result<(Plant, Params), ModelError> {
        self.params.get(v, plant_checked)
    }

    fn tolerances(&self) -> Tolerances {
        Tolerances { rtol: RTOL, atol: ATOL, h_max: 0.0, h_init: self.h_next, max_steps: MAX_STEPS_PER_DO_STEP }
    }

    fn write_outputs(&self, v: &mut Values, p: &Plant, input: &Inputs, t: f64) -> Result<(), ModelError> {
        let d = p.delta(&self.x, input.delta_c);
        let (g, mass) = (p.g_of_t(t), p.vehicle.mass(t));
        // G and the mass at t come from the parameters and t alone: never report non-finite.
        if !(g.is_finite() && mass.is_finite() && d.is_finite()) {
            return Err(format!("non-finite output at t = {t} s: G = {g}, mass = {mass}, delta = {d}").into());
        }
        let x = &self.x;
        Outputs {
            theta: x[ITHETA],
            q: x[IQ],
            delta: d,
            u: x[IU],
            w: x[IW],
            delta_sat: sat(d, p.vehicle.delta_max),
            G: g,
            mass,
        }
        .write(v)
    }

    /// The states `[U, W, Q, Θ, Δ]`.
    pub fn states(&self) -> [f64; N_PLANT] {
        self.x
    }
}

impl Model for PlantFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }

    /// The table's rules, and |delta_c| ≤ delta_c_max.
    fn check_set(&self, vr: u32, value: f64, values: &Values) -> Result<(), ModelError> {
        let var = values.var(vr)?;
        ModelError::check(var, value)?;
        let max = values.real(vr::DELTA_C_MAX)?;
        if vr == vr::DELTA_C && value.abs() > max {
            return Err(ModelError::refused(
                var,
                value,
                format!(
                    "|delta_c| <= {max:e} rad (parameter delta_c_max; the deflection saturates at delta_max anyway; a \
                     larger command means the autopilot diverged)"
                ),
            ));
        }
        Ok(())
    }

    fn new(_values: &Values) -> Self {
        PlantFmu { x: [0.0; N_PLANT], h_next: 0.0, params: ParamCache::new(), integ: Workspace::new() }
    }

    fn initialize(&mut self, v: &mut Values, start_time: f64, stop_time: Option<f64>) -> Result<(), ModelError> {
        let (p, par) = validate(v, start_time, stop_time)?;
        let input = Inputs::read(v)?;
        let mut x = [0.0; N_PLANT];
        x[IU] = par.u0;
        x[IW] = par.w0;
        x[IQ] = par.q0;
        x[ITHETA] = par.theta0;
        x[IDELTA] = if p.tau_a > 0.0 { par.delta0 } else { 0.0 };
        self.x = x;
        self.h_next = 0.0;
        self.write_outputs(v, &p, &input, start_time)
    }

    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        let (p, _) = self.plant(v)?;
        let input = Inputs::read(v)?;
        let dc = input.delta_c;
        let t_end = t + h;
        // Eq 56 is linear in t and was positive at t: positive at t_end means on the whole step.
        positive_at(&p, t_end)?;
        let held = HeldPlant { plant: p, delta_c: dc };
        let tol = self.tolerances();
        let integ = self.integ.fresh(tol);
        let mut x = self.x;
        let mut tt = t;
        integ
            .advance(&held, &mut tt, &mut x, t_end)
            .map_err(|e| format!("integration of the plant failed: {e} (delta_c = {dc})"))?;
        if p.tau_a <= 0.0 {
            x[IDELTA] = 0.0;
        }
        if let Some(bad) = x.iter().position(|s| !s.is_finite()) {
            let name = STATE_NAMES.get(bad).unwrap_or(&"?");
            return Err(format!("state `{name}` became non-finite at t = {t_end} s").into());
        }
        self.x = x;
        self.h_next = integ.step_size();
        self.write_outputs(v, &p, &input, t_end)
    }

    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        // Only delta and delta_sat depend on delta_c (when tau_a = 0); rewrite all, cheaply.
        let (p, _) = self.plant(v)?;
        let input = Inputs::read(v)?;
        self.write_outputs(v, &p, &input, t)
    }

    fn continuous_states(&self, x: &mut [f64]) {
        for (o, v) in x.iter_mut().zip(&self.x) {
            *o = *v;
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        match x {
            [u, w, q, theta, delta] => {
                self.x = [*u, *w, *q, *theta, *delta];
                Ok(())
            }
            _ => Err(format!("expected {N_PLANT} states (U, W, Q, Θ, Δ), got {}", x.len()).into()),
        }
    }

    fn derivatives(&self, v: &Values, t: f64, dx: &mut [f64]) -> Result<(), ModelError> {
        let (p, _) = self.plant(v)?;
        positive_at(&p, t)?;
        let dc = Inputs::read(v)?.delta_c;
        if dx.len() != N_PLANT {
            return Err(format!("expected {N_PLANT} derivatives, got room for {}", dx.len()).into());
        }
        p.derivatives(t, &self.x, dc, dx);
        Ok(())
    }

    fn event_indicators(&self, v: &Values, _t: f64, z: &mut [f64]) -> Result<(), ModelError> {
        let (p, _) = self.plant(v)?;
        let d = p.delta(&self.x, Inputs::read(v)?.delta_c);
        let dm = p.vehicle.delta_max;
        for (o, x) in z.iter_mut().zip([dm - d, dm + d]) {
            *o = x;
        }
        Ok(())
    }

    fn jacobian(&self, v: &Values, t: f64) -> Result<Option<Jacobian>, ModelError> {
        let (p, _) = self.plant(v)?;
        positive_at(&p, t)?;
        let dc = Inputs::read(v)?.delta_c;
        let (jx, ju) = p.jacobian(t, &self.x, dc);
        let states = [vr::U, vr::W, vr::Q, vr::THETA, vr::DELTA_STATE];
        let ders = [vr::DER_U, vr::DER_W, vr::DER_Q, vr::DER_THETA, vr::DER_DELTA_STATE];
        let outputs = [vr::THETA, vr::Q, vr::DELTA, vr::U, vr::W, vr::DELTA_SAT, vr::G, vr::MASS];
        let mut knowns = states.to_vec();
        knowns.push(vr::DELTA_C);
        let mut j = Jacobian::new([&ders[..], &outputs[..]].concat(), knowns);
        for (i, d) in ders.iter().enumerate() {
            for (k, s) in states.iter().enumerate() {
                j.set(*d, *s, jx[i][k]);
            }
            j.set(*d, vr::DELTA_C, ju[i]);
        }
        // The states among the outputs.
        for (o, s) in [(vr::THETA, vr::THETA), (vr::Q, vr::Q), (vr::U, vr::U), (vr::W, vr::W)] {
            j.set(o, s, 1.0);
        }
        // delta = the actuator state (tau_a > 0) or delta_c; delta_sat = sat(delta).
        let d = p.delta(&self.x, dc);
        let slope = if d.abs() < p.vehicle.delta_max { 1.0 } else { 0.0 };
        let k = if p.tau_a > 0.0 { vr::DELTA_STATE } else { vr::DELTA_C };
        j.set(vr::DELTA, k, 1.0);
        j.set(vr::DELTA_SAT, k, slope);
        Ok(Some(j))
    }

    fn state(&self) -> Vec<f64> {
        let mut s = self.x.to_vec();
        s.push(self.h_next);
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        match s {
            [u, w, q, theta, delta, h] if s.iter().all(|x| x.is_finite()) && *h >= 0.0 => {
                self.x = [*u, *w, *q, *theta, *delta];
                self.h_next = *h;
                Ok(())
            }
            _ => Err(format!("expected 6 finite numbers (U, W, Q, Θ, Δ, next step size >= 0), got {s:?}").into()),
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PlantFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(PlantFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_are_unchanged() {
        let out = [vr::THETA, vr::Q, vr::DELTA, vr::U, vr::W, vr::DELTA_SAT, vr::G, vr::MASS];
        assert_eq!((vr::TIME, vr::DELTA_C, out), (0, 1, [10, 11, 12, 13, 14, 15, 16, 17]));
        let p = [vr::LC0, vr::LC_RATE, vr::I0, vr::I_RATE, vr::M0, vr::M_RATE, vr::THRUST, vr::DELTA_MAX];
        assert_eq!(p, [20, 21, 22, 23, 24, 25, 26, 27]);
        let p = [vr::TAU_A, vr::G_ACC, vr::THETA0, vr::Q0, vr::DELTA0, vr::U0, vr::W0];
        assert_eq!(p, [28, 29, 30, 31, 32, 33, 34]);
        assert_eq!((names::G, names::G_ACC, names::I_RATE), ("G", "g", "I_rate"));
    }

    #[test]
    fn refusals_come_from_the_table() {
        let v = Values::start(model_info());
        let m = PlantFmu::new(&v);
        let refuse = |vr, x| m.check_set(vr, x, &v).map_err(|e| e.to_string()).err();
        assert_eq!(refuse(vr::LC0, 1.0), None);
        assert_eq!(refuse(vr::LC0, 0.0).as_deref(), Some("parameter `lc0` = 0 is not allowed: expected lc0 > 0 m"));
        let e = refuse(vr::DELTA_MAX, std::f64::consts::FRAC_PI_2).unwrap_or_default();
        assert!(e.ends_with("expected 0 < delta_max < pi/2 rad (both ends excluded)"), "{e}");
        let e = refuse(vr::TAU_A, -1.0).unwrap_or_default();
        assert_eq!(e, "parameter `tau_a` = -1 is not allowed: expected tau_a >= 0 s (0 = ideal actuator)");
        let e = refuse(vr::DELTA_C, 2e6).unwrap_or_default();
        assert!(e.starts_with("input `delta_c` = 2000000 is not allowed: expected |delta_c| <= 1e6 rad"), "{e}");
        assert_eq!(refuse(vr::LC_RATE, -1e3), None);
        // The start values pass their own rules.
        assert!(Params::read(&v).is_ok() && Inputs::read(&v).is_ok());
    }

    /// A state deserialized from an instance with other (fixed) parameters replaces the cached
    /// plant: the next steps are those of that instance, bit for bit; fmi2Reset and new
    /// parameters start over from them.
    #[test]
    fn cached_plant_follows_fmu_states_and_reset() {
        use lv_fmu_tests::glue::{Fmu, OK};
        let start = |thrust: f64| {
            let f = Fmu::<PlantFmu>::new();
            f.set_ok(names::THRUST, thrust);
            f.set_ok(names::THETA0, 0.5);
            f.init(0.0, Some(10.0));
            f.set_ok(names::DELTA_C, 0.05);
            f
        };
        let t0 = VehicleData::case_study().thrust_nominal;
        let (a, b) = (start(t0), start(1.5 * t0));
        assert_eq!((a.step(0.0, 0.01), b.step(0.0, 0.01)), (OK, OK));
        assert_ne!(a.all_reals(), b.all_reals());
        let sb = b.get_state();
        let bytes = b.serialize(sb);
        let sa = a.deserialize(&bytes);
        assert_eq!(a.set_state(sa), OK);
        assert_eq!((a.step(0.01, 0.01), b.step(0.01, 0.01)), (OK, OK));
        assert_eq!(a.all_reals(), b.all_reals());
        assert_eq!(unsafe { lv_fmi2::glue::reset::<PlantFmu>(a.c) }, OK);
        let c = start(t0);
        a.set_ok(names::THRUST, t0);
        a.set_ok(names::THETA0, 0.5);
        a.init(0.0, Some(10.0));
        a.set_ok(names::DELTA_C, 0.05);
        assert_eq!((a.step(0.0, 0.01), c.step(0.0, 0.01)), (OK, OK));
        assert_eq!(a.all_reals(), c.all_reals());
        a.free_state(sa);
        b.free_state(sb);
    }
}
