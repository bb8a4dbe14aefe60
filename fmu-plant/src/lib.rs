//! # lv_plant — the launch-vehicle plant as an FMI 2.0 Co-Simulation FMU
//!
//! The reference model ([`lv_reference::plant::Plant`]: Eqs 1-6 with Eq 56) plus one variable
//! table ([`model_info`]). Inside `fmi2DoStep` the commanded deflection `delta_c` is held over
//! [t, t + h] ([`lv_reference::sim::HeldPlant`]) and the plant is integrated with Dormand–Prince
//! 5(4) at rtol = 1e-12, atol = 1e-14; the step size the integrator proposes at the end of one
//! communication step is the first step it tries in the next one (it is part of the FMU state, so
//! a saved and restored state continues bit for bit).
//!
//! Time is the FMU's simulation time: Eq 56 is evaluated at it (startTime = 0 is ignition).
//!
//! Build the FMU binary with `--features export` (that feature invokes
//! [`lv_fmi2::export_fmi2!`]); without it the crate is a plain library (for `model_info()`).
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::{Model, Values};
use lv_model_description::{units, BaseUnit, Causality, DefaultExperiment, ModelInfo, UnitDef, VarDef, Variability};
use lv_reference::integrate::{Dopri5, Integrator, Tolerances};
use lv_reference::nonlin::sat;
use lv_reference::params::VehicleData;
use lv_reference::plant::{Plant, IDELTA, IQ, ITHETA, IU, IW, N_PLANT};
use lv_reference::sim::HeldPlant;
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// Value references.
pub mod vr {
    pub const TIME: u32 = 0;
    pub const DELTA_C: u32 = 1;
    pub const THETA: u32 = 10;
    pub const Q: u32 = 11;
    pub const DELTA: u32 = 12;
    pub const U: u32 = 13;
    pub const W: u32 = 14;
    pub const DELTA_SAT: u32 = 15;
    pub const G: u32 = 16;
    pub const MASS: u32 = 17;
    pub const LC0: u32 = 20;
    pub const LC_RATE: u32 = 21;
    pub const I0: u32 = 22;
    pub const I_RATE: u32 = 23;
    pub const M0: u32 = 24;
    pub const M_RATE: u32 = 25;
    pub const THRUST: u32 = 26;
    pub const DELTA_MAX: u32 = 27;
    pub const TAU_A: u32 = 28;
    pub const G_ACC: u32 = 29;
    pub const THETA0: u32 = 30;
    pub const Q0: u32 = 31;
    pub const DELTA0: u32 = 32;
    pub const U0: u32 = 33;
    pub const W0: u32 = 34;
}

/// Largest accepted |delta_c|, rad. The deflection saturates at `delta_max` anyway (Eq 5), so
/// any command beyond it acts the same; a command beyond 1e6 rad means the autopilot upstream
/// has diverged, and letting it through would only push the actuator state towards overflow.
pub const DELTA_C_LIMIT: f64 = 1e6;

/// Integrator tolerances used inside `fmi2DoStep`.
pub const RTOL: f64 = 1e-12;
pub const ATOL: f64 = 1e-14;

/// Bound on the integrator steps inside one fmi2DoStep (about 0.3 s of work): a step the
/// integrator cannot finish within it fails quickly (fmi2Error, state error) instead of
/// blocking the importer for seconds (a normal 10 ms step takes a handful).
pub const MAX_STEPS_PER_DO_STEP: usize = 1_000_000;

const KG_M2_PER_S: UnitDef = UnitDef {
    name: "kg.m2/s",
    base: BaseUnit { kg: 1, m: 2, s: -1, ..BaseUnit::NONE },
    factor: 1.0,
    offset: 0.0,
    display_units: &[],
};
const PER_S2: UnitDef =
    UnitDef { name: "1/s2", base: BaseUnit { s: -2, ..BaseUnit::NONE }, factor: 1.0, offset: 0.0, display_units: &[] };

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
    KG_M2_PER_S,
    units::N,
    PER_S2,
];

/// The values of this FMU's parameters that make it the given reference plant and initial
/// state (for constant-G plants, the lc0, lc_rate, I0, I_rate, m_rate that
/// `Plant::constant_g` set): what a master sets to co-simulate a scenario run.
pub fn parameters_for(
    p: &lv_reference::plant::Plant,
    x0: &lv_reference::plant::PlantState,
) -> Vec<(&'static str, f64)> {
    let v = &p.vehicle;
    vec![
        ("lc0", v.lc0),
        ("lc_rate", v.lc_rate),
        ("I0", v.i0),
        ("I_rate", v.i_rate),
        ("m0", v.m0),
        ("m_rate", v.m_rate),
        ("thrust", p.thrust),
        ("delta_max", v.delta_max),
        ("tau_a", p.tau_a),
        ("g", v.g),
        ("theta0", x0.theta),
        ("q0", x0.q),
        ("delta0", x0.delta),
        ("u0", x0.u),
        ("w0", x0.w),
    ]
}

use lv_model_description::leak_str as leak;

fn variables() -> Vec<VarDef> {
    let v = VehicleData::case_study();
    let tau = v.tau_nominal;
    let out =
        |name: &'static str, vr: u32, unit: &'static str, display: Option<&'static str>, d: &'static str| VarDef {
            name,
            vr,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit: Some(unit),
            display_unit: display,
            description: d,
            ..VarDef::DEFAULT
        };
    let par =
        |name: &'static str, vr: u32, start: f64, unit: &'static str, display: Option<&'static str>, d: String| {
            VarDef {
                name,
                vr,
                causality: Causality::Parameter,
                variability: Variability::Fixed,
                start: Some(start),
                unit: Some(unit),
                display_unit: display,
                description: leak(d),
                ..VarDef::DEFAULT
            }
        };
    vec![
        VarDef {
            name: "time",
            vr: vr::TIME,
            causality: Causality::Independent,
            unit: Some("s"),
            description: "Simulation time t, s (Eq 56 is evaluated at it: t = 0 is ignition)",
            ..VarDef::DEFAULT
        },
        VarDef {
            name: "delta_c",
            vr: vr::DELTA_C,
            causality: Causality::Input,
            variability: Variability::Continuous,
            start: Some(0.0),
            min: Some(-DELTA_C_LIMIT),
            max: Some(DELTA_C_LIMIT),
            unit: Some("rad"),
            display_unit: Some("deg"),
            description: "Commanded engine deflection Δc (Eq 6), held over each communication step; |Δc| ≤ 1e6 rad (a larger command means the autopilot diverged; Δ saturates at delta_max anyway)",
            ..VarDef::DEFAULT
        },
        out("theta", vr::THETA, "rad", Some("deg"), "Pitch angle Θ (Eq 4), measured from the local vertical"),
        out("q", vr::Q, "rad/s", Some("deg/s"), "Pitch rate Q (Eq 3)"),
        out("delta", vr::DELTA, "rad", Some("deg"), "Engine deflection Δ: the actuator state of Eq 6, or Δc itself when tau_a = 0 (then a direct feedthrough of delta_c)"),
        out("u", vr::U, "m/s", None, "Axial velocity U (Eq 1)"),
        out("w", vr::W, "m/s", None, "Normal velocity W (Eq 2)"),
        out("delta_sat", vr::DELTA_SAT, "rad", Some("deg"), "Applied deflection sat(Δ) = clamp(Δ, −delta_max, delta_max) (Eq 5)"),
        out("G", vr::G, "1/s2", None, "Control effectiveness G(t) = lc(t)·Tc/I(t) (Eq 7 with Eq 56): Q̇ = G·sin(sat Δ)"),
        out("mass", vr::MASS, "kg", None, "Vehicle mass m(t) = m0 + m_rate·t (Eq 56)"),
        par("lc0", vr::LC0, v.lc0, "m", None, format!("lci: distance from the centre of mass to the engine hinge at t = 0 (Eq 56), > 0; section 5: {}", v.lc0)),
        par("lc_rate", vr::LC_RATE, v.lc_rate, "m/s", None, format!("l̇c (Eq 56), finite; lc(t) must stay > 0 over the run; section 5: {}", v.lc_rate)),
        par("I0", vr::I0, v.i0, "kg.m2", None, format!("Ii: pitch moment of inertia at t = 0 (Eq 56), > 0; section 5: {}", v.i0)),
        par("I_rate", vr::I_RATE, v.i_rate, "kg.m2/s", None, format!("İ (Eq 56), finite; I(t) must stay > 0 over the run; section 5: {}", v.i_rate)),
        par("m0", vr::M0, v.m0, "kg", None, format!("mi: mass at t = 0 (Eq 56), > 0; section 5: {}", v.m0)),
        par("m_rate", vr::M_RATE, v.m_rate, "kg/s", None, format!("ṁ (Eq 56), finite; m(t) must stay > 0 over the run; section 5: {}", v.m_rate)),
        VarDef {
            min: Some(0.0),
            ..par("thrust", vr::THRUST, v.thrust_nominal, "N", None, format!("Thrust Tc (constant during the flight), > 0; section 5 nominal: {}", v.thrust_nominal))
        },
        VarDef {
            min: Some(0.0),
            max: Some(FRAC_PI_2),
            ..par("delta_max", vr::DELTA_MAX, v.delta_max, "rad", Some("deg"), "Deflection limit Δ̄ of the saturation (Eq 5), 0 < delta_max < π/2 (both ends excluded); section 5: 10 deg".to_string())
        },
        VarDef {
            min: Some(0.0),
            ..par("tau_a", vr::TAU_A, tau, "s", None, format!("Actuator time constant τa (Eq 6), ≥ 0; 0 = ideal actuator (Δ = Δc); section 5.2 nominal: {tau}"))
        },
        VarDef {
            min: Some(0.0),
            ..par("g", vr::G_ACC, v.g, "m/s2", None, "Gravitational acceleration in Eqs 1-2 (standard gravity; it does not enter Eqs 3-4), ≥ 0".to_string())
        },
        par("theta0", vr::THETA0, 0.0, "rad", Some("deg"), "Θ(start time)".to_string()),
        par("q0", vr::Q0, 0.0, "rad/s", Some("deg/s"), "Q(start time)".to_string()),
        par("delta0", vr::DELTA0, 0.0, "rad", Some("deg"), "Δ(start time), the actuator state (ignored when tau_a = 0: Δ = Δc)".to_string()),
        par("u0", vr::U0, 0.0, "m/s", None, "U(start time)".to_string()),
        par("w0", vr::W0, 0.0, "m/s", None, "W(start time)".to_string()),
    ]
}

/// Outputs and the inputs they depend on directly: `delta`/`delta_sat` are Δc itself when
/// tau_a = 0 (declared as feedthrough of `delta_c` for every tau_a: the table cannot depend on
/// a parameter); all others are states or functions of time only.
static OUTPUT_DEPS: [(u32, &[u32]); 8] = [
    (vr::THETA, &[]),
    (vr::Q, &[]),
    (vr::DELTA, &[vr::DELTA_C]),
    (vr::U, &[]),
    (vr::W, &[]),
    (vr::DELTA_SAT, &[vr::DELTA_C]),
    (vr::G, &[]),
    (vr::MASS, &[]),
];

static INFO: OnceLock<ModelInfo> = OnceLock::new();

/// The variable table of the plant FMU (built once; start values from
/// [`VehicleData::case_study`]).
pub fn model_info() -> &'static ModelInfo {
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_plant",
        model_identifier: "lv_plant",
        description: "Launch-vehicle upper stage, pitch plane: rigid body (Eqs 1-4), deflection saturation (Eq 5), electro-hydraulic actuator lag (Eq 6), time-varying lc, I, m (Eq 56)",
        author: "lvfmu",
        variables: Box::leak(variables().into_boxed_slice()),
        outputs_depend_on: &OUTPUT_DEPS,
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
    let intro = "<p>The plant of the paper: pitch-plane dynamics of a launch-vehicle upper stage above the \
        atmosphere, steered by thrust-vector control through an electro-hydraulic actuator. \
        Input: the commanded deflection <code>delta_c</code>. Outputs: the states Θ, Q, Δ, U, W and \
        the diagnostics sat(Δ), G(t), m(t).</p>\
        <p>Inside each communication step [t, t+h] the input is held constant and the five states are \
        integrated with Dormand–Prince 5(4) (rtol 1e-12, atol 1e-14; the step size is carried from one \
        communication step to the next and is part of the FMU state): the error per 10 ms step is below \
        1e-9 rad whatever step size the master picks.</p>\
        <p>Refused (fmi2Error, message naming the variable and the allowed range): tau_a &lt; 0; delta_max \
        outside (0, π/2); thrust ≤ 0; lc0, I0, m0 ≤ 0; non-finite values; |delta_c| &gt; 1e6 rad; lc(t), \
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
    lv_model_description::documentation_page(model_info(), intro, eqs)
}

/// The plant parameters as the reference crate's [`Plant`] (not validated).
fn plant_from(v: &Values) -> Result<Plant, String> {
    let vehicle = VehicleData {
        lc0: v.real(vr::LC0)?,
        lc_rate: v.real(vr::LC_RATE)?,
        i0: v.real(vr::I0)?,
        i_rate: v.real(vr::I_RATE)?,
        m0: v.real(vr::M0)?,
        m_rate: v.real(vr::M_RATE)?,
        thrust_nominal: v.real(vr::THRUST)?,
        delta_max: v.real(vr::DELTA_MAX)?,
        tau_nominal: v.real(vr::TAU_A)?,
        tf: VehicleData::case_study().tf,
        g: v.real(vr::G_ACC)?,
    };
    Ok(Plant { vehicle, thrust: vehicle.thrust_nominal, tau_a: vehicle.tau_nominal })
}

fn refuse(name: &str, value: f64, allowed: &str) -> String {
    format!("parameter `{name}` = {value} is not allowed: expected {allowed}")
}

/// Checks of one parameter that can be decided alone (also used by `check_set`).
fn check_one(vr: u32, x: f64) -> Result<(), String> {
    let bad = |name: &str, allowed: &str| Err(refuse(name, x, allowed));
    if !x.is_finite() {
        return bad(model_info().var(vr).map_or("?", |v| v.name), "a finite number");
    }
    match vr {
        vr::LC0 if x <= 0.0 => bad("lc0", "lc0 > 0 m"),
        vr::I0 if x <= 0.0 => bad("I0", "I0 > 0 kg.m2"),
        vr::M0 if x <= 0.0 => bad("m0", "m0 > 0 kg"),
        vr::THRUST if x <= 0.0 => bad("thrust", "thrust > 0 N"),
        vr::DELTA_MAX if !(x > 0.0 && x < FRAC_PI_2) => bad("delta_max", "0 < delta_max < pi/2 rad (both ends excluded)"),
        vr::TAU_A if x < 0.0 => bad("tau_a", "tau_a >= 0 s (0 = ideal actuator)"),
        vr::G_ACC if x < 0.0 => bad("g", "g >= 0 m/s2"),
        vr::DELTA_C if x.abs() > DELTA_C_LIMIT => Err(format!(
            "input `delta_c` = {x} rad is not allowed: expected |delta_c| <= {DELTA_C_LIMIT:e} rad (the deflection saturates at delta_max anyway; a larger command means the autopilot diverged)"
        )),
        _ => Ok(()),
    }
}

/// Eq 56 quantities that must stay positive: (what, rate name, value at `t`).
fn positive_at(p: &Plant, t: f64) -> Result<(), String> {
    let v = &p.vehicle;
    for (what, unit, base, b, rate, r, val) in [
        ("lc", "m", "lc0", v.lc0, "lc_rate", v.lc_rate, v.lc(t)),
        ("I", "kg.m2", "I0", v.i0, "I_rate", v.i_rate, v.inertia(t)),
        ("m", "kg", "m0", v.m0, "m_rate", v.m_rate, v.mass(t)),
    ] {
        if val.is_nan() || val <= 0.0 {
            return Err(format!(
                "{what}(t) = {base} + {rate}·t = {b} + ({r})·t reaches {val} {unit} at t = {t} s: parameters `{base}`, `{rate}` must keep {what}(t) > 0 {unit} over the whole run (Eq 56)"
            ));
        }
    }
    Ok(())
}

/// The parameters as a [`Plant`], each checked alone (cheap; done at every use, so that values
/// restored from a serialized FMU state cannot bypass the checks).
fn plant_checked(v: &Values) -> Result<Plant, String> {
    for var in model_info().variables {
        if var.causality == Causality::Parameter {
            check_one(var.vr, v.real(var.vr)?)?;
        }
    }
    plant_from(v)
}

/// Every check of the parameters at initialization: each one alone, then Eq 56 over
/// [start, stop] (linear in t: its ends suffice).
fn validate(v: &Values, start: f64, stop: Option<f64>) -> Result<Plant, String> {
    let p = plant_checked(v)?;
    positive_at(&p, start)?;
    if let Some(stop) = stop {
        positive_at(&p, stop).map_err(|e| format!("{e} (stopTime = {stop} s)"))?;
    }
    Ok(p)
}

/// The plant FMU's model: the five states and the integrator's proposed next step size.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFmu {
    /// `[U, W, Q, Θ, Δ]` (Δ = 0 when tau_a = 0).
    x: [f64; N_PLANT],
    /// Step size Dormand–Prince will try first in the next `do_step` (0 = choose).
    h_next: f64,
}

impl PlantFmu {
    fn tolerances(&self) -> Tolerances {
        Tolerances { rtol: RTOL, atol: ATOL, h_max: 0.0, h_init: self.h_next, max_steps: MAX_STEPS_PER_DO_STEP }
    }

    fn write_outputs(&self, v: &mut Values, p: &Plant, t: f64) -> Result<(), String> {
        let dc = v.real(vr::DELTA_C)?;
        let d = p.delta(&self.x, dc);
        let (g, mass) = (p.g_of_t(t), p.vehicle.mass(t));
        // G and the mass at t come from the parameters and t alone: never report non-finite.
        if !(g.is_finite() && mass.is_finite() && d.is_finite()) {
            return Err(format!("non-finite output at t = {t} s: G = {g}, mass = {mass}, delta = {d}"));
        }
        v.set_real(vr::THETA, self.x[ITHETA])?;
        v.set_real(vr::Q, self.x[IQ])?;
        v.set_real(vr::DELTA, d)?;
        v.set_real(vr::U, self.x[IU])?;
        v.set_real(vr::W, self.x[IW])?;
        v.set_real(vr::DELTA_SAT, sat(d, p.vehicle.delta_max))?;
        v.set_real(vr::G, g)?;
        v.set_real(vr::MASS, mass)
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

    fn new(_values: &Values) -> Self {
        PlantFmu { x: [0.0; N_PLANT], h_next: 0.0 }
    }

    fn initialize(&mut self, v: &mut Values, start_time: f64, stop_time: Option<f64>) -> Result<(), String> {
        let p = validate(v, start_time, stop_time)?;
        check_one(vr::DELTA_C, v.real(vr::DELTA_C)?)?;
        let mut x = [0.0; N_PLANT];
        x[IU] = v.real(vr::U0)?;
        x[IW] = v.real(vr::W0)?;
        x[IQ] = v.real(vr::Q0)?;
        x[ITHETA] = v.real(vr::THETA0)?;
        x[IDELTA] = if p.tau_a > 0.0 { v.real(vr::DELTA0)? } else { 0.0 };
        self.x = x;
        self.h_next = 0.0;
        self.write_outputs(v, &p, start_time)
    }

    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), String> {
        let p = plant_checked(v)?;
        let dc = v.real(vr::DELTA_C)?;
        check_one(vr::DELTA_C, dc)?;
        let t_end = t + h;
        // Eq 56 is linear in t and was positive at t: positive at t_end means on the whole step.
        positive_at(&p, t_end)?;
        let held = HeldPlant { plant: p, delta_c: dc };
        let mut integ = Dopri5::new(self.tolerances());
        let mut x = self.x;
        let mut tt = t;
        integ
            .advance(&held, &mut tt, &mut x, t_end)
            .map_err(|e| format!("integration of the plant failed: {e} (delta_c = {dc})"))?;
        if p.tau_a <= 0.0 {
            x[IDELTA] = 0.0;
        }
        if let Some(bad) = x.iter().position(|s| !s.is_finite()) {
            let names = ["u", "w", "q", "theta", "delta"];
            return Err(format!("state `{}` became non-finite at t = {t_end} s", names.get(bad).unwrap_or(&"?")));
        }
        self.x = x;
        self.h_next = integ.step_size();
        self.write_outputs(v, &p, t_end)
    }

    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), String> {
        // Only delta and delta_sat depend on delta_c (when tau_a = 0); rewrite all, cheaply.
        let p = plant_checked(v)?;
        check_one(vr::DELTA_C, v.real(vr::DELTA_C)?)?;
        self.write_outputs(v, &p, t)
    }

    fn check_set(&self, vr: u32, value: f64, _values: &Values) -> Result<(), String> {
        check_one(vr, value)
    }

    fn state(&self) -> Vec<f64> {
        let mut s = self.x.to_vec();
        s.push(self.h_next);
        s
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), String> {
        match s {
            [u, w, q, theta, delta, h] if s.iter().all(|x| x.is_finite()) && *h >= 0.0 => {
                self.x = [*u, *w, *q, *theta, *delta];
                self.h_next = *h;
                Ok(())
            }
            _ => Err(format!("expected 6 finite numbers (U, W, Q, Θ, Δ, next step size >= 0), got {s:?}")),
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PlantFmu);
