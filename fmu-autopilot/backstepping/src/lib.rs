//! # lv_backstepping — the robust backstepping autopilot as an FMI 2.0 Co-Simulation FMU
//!
//! The reference law ([`lv_reference::autopilot::BacksteppingLaw`]: Eqs 34, 35, 47, 54, 55) plus
//! one variable table ([`model_info`]). Memory-less: `delta_c` = −κ(y) is a direct feedthrough
//! of the inputs θ, q, Δ, θc.
//!
//! Two gain sets, selected by the Integer parameter `gain_set`:
//! - 0 (default), the **sampled** set of [`design_sampled`] for a communication step h = 10 ms
//!   (κ(y) = κ1·y): what works when a master holds Δc over each communication step;
//! - 1, the **paper** κ1..κ10 of the synthesis of section 4.3 / Appendices A-D
//!   ([`Gains::case_study`] with [`Variant::Paper`], up to 1e98). They need continuous time:
//!   with Δc held over a step the loop blows up. κ(y) is about 1e96 already at |y| = 1 and
//!   overflows to infinity beyond |y| ≈ 1e21 — a non-finite Δc is refused (fmi2Error) rather
//!   than returned.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::{Model, Values};
use lv_model_description::{units, Causality, ModelInfo, VarDef, VarType, Variability};
use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::Gains;
use lv_reference::design::sampled::{design_sampled, SampledDesign};
use lv_reference::design::Variant;
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// Value references.
pub mod vr {
    pub const TIME: u32 = 0;
    pub const THETA: u32 = 1;
    pub const Q: u32 = 2;
    pub const DELTA: u32 = 3;
    pub const THETA_C: u32 = 4;
    pub const DELTA_C: u32 = 10;
    pub const Y: u32 = 11;
    pub const KP: u32 = 20;
    pub const KD: u32 = 21;
    pub const DELTA_MAX: u32 = 22;
    pub const GAIN_SET: u32 = 23;
    pub const KAPPA_SAMPLED_1: u32 = 24;
    /// κi has value reference `KAPPA_1 + i − 1` (i = 1..10).
    pub const KAPPA_1: u32 = 31;
}

/// Communication step the sampled gain set is designed for, s.
pub const SAMPLED_H: f64 = 0.01;
/// Safety factor of the sampled design.
pub const SAMPLED_MARGIN: f64 = 0.8;

/// The case study's gains and the sampled-loop design (computed once).
pub struct Designs {
    pub gains: Gains,
    pub sampled: SampledDesign,
}

pub fn designs() -> &'static Designs {
    static D: OnceLock<Designs> = OnceLock::new();
    D.get_or_init(|| {
        let gains = Gains::case_study(Variant::Paper);
        let i = &gains.kappa.inputs;
        let sampled = design_sampled(gains.pd.kp, gains.pd.kd, i.g, i.tau_a, SAMPLED_H, SAMPLED_MARGIN);
        Designs { gains, sampled }
    })
}

use lv_model_description::leak_str as leak;

const KAPPA_NAMES: [&str; 10] =
    ["kappa_1", "kappa_2", "kappa_3", "kappa_4", "kappa_5", "kappa_6", "kappa_7", "kappa_8", "kappa_9", "kappa_10"];

static UNITS: [lv_model_description::UnitDef; 3] = [units::RAD, units::RAD_PER_S, units::S];

fn input(name: &'static str, vr: u32, unit: &'static str, display: &'static str, d: &'static str) -> VarDef {
    VarDef {
        name,
        vr,
        causality: Causality::Input,
        variability: Variability::Continuous,
        start: Some(0.0),
        unit: Some(unit),
        display_unit: Some(display),
        description: d,
        ..VarDef::DEFAULT
    }
}

fn tunable(name: &'static str, vr: u32, start: f64, description: String) -> VarDef {
    VarDef {
        name,
        vr,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        start: Some(start),
        min: Some(0.0),
        description: leak(description),
        ..VarDef::DEFAULT
    }
}

fn variables() -> Vec<VarDef> {
    let d = designs();
    let g = &d.gains;
    let s = &d.sampled;
    let inp = &g.kappa.inputs;
    let mut v = vec![
        VarDef { name: "time", vr: vr::TIME, causality: Causality::Independent, unit: Some("s"), description: "Simulation time", ..VarDef::DEFAULT },
        input("theta", vr::THETA, "rad", "deg", "Measured pitch angle Θ"),
        input("q", vr::Q, "rad/s", "deg/s", "Measured pitch rate Q"),
        input("delta", vr::DELTA, "rad", "deg", "Measured engine deflection Δ (the actuator's output)"),
        input("theta_c", vr::THETA_C, "rad", "deg", "Commanded pitch angle Θc (Θ̃ = Θ − Θc)"),
        VarDef {
            name: "delta_c",
            vr: vr::DELTA_C,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit: Some("rad"),
            display_unit: Some("deg"),
            description: "Commanded deflection Δc = −κ(y) (Eq 54); direct feedthrough of all four inputs; a non-finite value (κ(y) overflow with the paper κ) is refused with fmi2Error",
            ..VarDef::DEFAULT
        },
        VarDef {
            name: "y",
            vr: vr::Y,
            causality: Causality::Output,
            variability: Variability::Continuous,
            description: "y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q)) (Eq 55; = (Δ − v*)/β* of Eqs 34, 47)",
            ..VarDef::DEFAULT
        },
        tunable("kp", vr::KP, g.pd.kp, format!("kp of v* (Eq 34), > 0; default: the PD design (Eq 59, rounded) = {}", g.pd.kp)),
        VarDef {
            unit: Some("s"),
            ..tunable("kd", vr::KD, g.pd.kd, format!("kd of v* (Eq 34), > 0; default: the PD design (Eq 59, rounded) = {}", g.pd.kd))
        },
        VarDef {
            variability: Variability::Fixed,
            max: Some(FRAC_PI_2),
            unit: Some("rad"),
            display_unit: Some("deg"),
            ..tunable("delta_max", vr::DELTA_MAX, inp.delta_max, "Deflection limit Δ̄ entering σ (Eq 35), 0 < delta_max < π/2 (both ends excluded); must be the plant's delta_max; section 5: 10 deg".to_string())
        },
        VarDef {
            name: "gain_set",
            vr: vr::GAIN_SET,
            ty: VarType::Integer,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            start: Some(0.0),
            min: Some(0.0),
            max: Some(1.0),
            description: "Which κ the law uses: 0 = sampled set (κ(y) = kappa_sampled_1·y, designed for communication steps ≤ 10 ms; default), 1 = the paper's κ1..κ10 (kappa_1..kappa_10: continuous time only — with Δc held over a communication step they blow up)",
            ..VarDef::DEFAULT
        },
        tunable(
            "kappa_sampled_1",
            vr::KAPPA_SAMPLED_1,
            s.kappa[0],
            format!(
                "κ1 of the sampled gain set (gain_set = 0), > 0: κ1 = margin·e^(−h/τ̲a)/(1 − e^(−h/τ̲a))/B̄ with h = {} s, margin = {}, τ̲a = {} s, B̄ = {:.4} keeps the held inner loop monotone (multiplier {:.4} at B̄); at z = 0 the sampled loop has spectral radius {:.6} and gain margin {:.1} over the G, τa box. Designed for communication steps ≤ 10 ms",
                s.h, s.margin, inp.tau_a.lo, s.b_max, s.inner_multiplier_at_b_max, s.spectral_radius_z0, s.gain_margin_z0
            ),
        ),
    ];
    for (i, (name, k)) in KAPPA_NAMES.iter().zip(g.kappa.kappa).enumerate() {
        v.push(tunable(
            name,
            vr::KAPPA_1 + i as u32,
            k,
            format!(
                "κ{} of Eq 54 for gain_set = 1, ≥ 0: the paper variant of the synthesis (section 4.3, Appendices A-D; kp = {}, kd = {}, G in [{}, {}], τa in [{}, {}] s). Continuous time only: with a sample-and-hold master the loop blows up",
                i + 1,
                inp.kp,
                inp.kd,
                inp.g.lo,
                inp.g.hi,
                inp.tau_a.lo,
                inp.tau_a.hi
            ),
        ));
    }
    v
}

static DEPS: [(u32, &[u32]); 2] =
    [(vr::DELTA_C, &[vr::THETA, vr::Q, vr::DELTA, vr::THETA_C]), (vr::Y, &[vr::THETA, vr::Q, vr::DELTA, vr::THETA_C])];

/// The variable table of the backstepping FMU (built once; every gain computed).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_backstepping",
        model_identifier: "lv_backstepping",
        description:
            "Robust backstepping pitch autopilot accounting for the actuator lag: Δc = −κ(y) (Eqs 34, 35, 47, 54, 55)",
        author: "lvfmu",
        variables: Box::leak(variables().into_boxed_slice()),
        outputs_depend_on: &DEPS,
        units: &UNITS,
        ..ModelInfo::DEFAULT
    })
}

/// The documentation page (`documentation/index.html` of the FMU).
pub fn documentation_html() -> String {
    let intro = "<p>The robust backstepping autopilot of the paper (section 4, Proposition 2): a memory-less law \
        of the measured Θ, Q, Δ and the command Θc that accounts for the actuator lag τa. Δc is a direct \
        feedthrough of all four inputs.</p>\
        <p><b>Gain sets.</b> <code>gain_set</code> = 0 (default) uses κ(y) = κ1·y with the κ1 of the sampled-loop \
        design (lv-reference <code>design::sampled</code>): with Δc held over a communication step h the inner \
        loop multiplies Δ − v* by e^(−h/τa) − (1 − e^(−h/τa))·κ'(y)/β* every step, and κ1 is chosen so that \
        this stays in [0, 1) over the whole uncertainty box at h = 10 ms; use communication steps ≤ 10 ms. \
        <code>gain_set</code> = 1 uses the paper's κ1..κ10 (up to 1e98), which only work in continuous time \
        (a stiff solver on the coupled system): under a sample-and-hold master they blow up, and κ(y) \
        reaches about 1e96 at |y| = 1 and overflows to infinity beyond |y| ≈ 1e21 — a non-finite Δc is refused (fmi2Error with the value of y) rather \
        than passed on.</p>\
        <p>Refused (fmi2Error, naming the variable): kp ≤ 0, kd ≤ 0, kappa_sampled_1 ≤ 0, a negative κi, all \
        κi = 0 with gain_set = 1, delta_max outside (0, π/2), gain_set outside {0, 1}, non-finite values, a \
        non-finite Δc.</p>";
    let eqs = "<div class=\"eq\">(35) σ(r) = (2 sin Δ̄/π)·arctan(π r/(2 sin Δ̄))</div>\
        <div class=\"eq\">(34) v*(z) = −arcsin σ(kp Θ̃ + kd Q),  z = (Θ̃, Q),  Θ̃ = Θ − Θc</div>\
        <div class=\"eq\">(47) β*(z) = 1/(1 + ‖z‖²)²,  y = (Δ − v*(z))/β*(z)</div>\
        <div class=\"eq\">(55) y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q))</div>\
        <div class=\"eq\">(54) Δc = −κ(y),  κ(y) = Σ<sub>i=1..10</sub> κi |y|<sup>i</sup> sgn y</div>";
    lv_model_description::documentation_page(model_info(), intro, eqs)
}

fn check_one(vr: u32, x: f64) -> Result<(), String> {
    let name = model_info().var(vr).map_or("?", |v| v.name);
    let bad = |allowed: &str| Err(format!("parameter `{name}` = {x} is not allowed: expected {allowed}"));
    if !x.is_finite() {
        return bad("a finite number");
    }
    match vr {
        vr::KP if x <= 0.0 => bad("kp > 0"),
        vr::KD if x <= 0.0 => bad("kd > 0 s"),
        vr::DELTA_MAX if !(x > 0.0 && x < FRAC_PI_2) => bad("0 < delta_max < pi/2 rad (both ends excluded)"),
        vr::KAPPA_SAMPLED_1 if x <= 0.0 => bad("kappa_sampled_1 > 0"),
        vr::GAIN_SET if x != 0.0 && x != 1.0 => bad("0 (sampled set) or 1 (paper kappa)"),
        k if (vr::KAPPA_1..vr::KAPPA_1 + 10).contains(&k) && x < 0.0 => bad("kappa_i >= 0"),
        _ => Ok(()),
    }
}

/// The law selected by the current parameters, after checking them all.
fn law(v: &Values) -> Result<BacksteppingLaw, String> {
    for var in model_info().variables {
        if var.causality == Causality::Parameter {
            check_one(var.vr, v.get_f64(var.vr)?)?;
        }
    }
    let mut kappa = [0.0; 10];
    if v.integer(vr::GAIN_SET)? == 1 {
        for (i, k) in kappa.iter_mut().enumerate() {
            *k = v.real(vr::KAPPA_1 + i as u32)?;
        }
        if kappa.iter().all(|k| *k == 0.0) {
            return Err("parameters `kappa_1`..`kappa_10` are all 0 with gain_set = 1: expected at least one kappa_i > 0 (κ must be of class K∞)".to_string());
        }
    } else {
        kappa[0] = v.real(vr::KAPPA_SAMPLED_1)?;
    }
    Ok(BacksteppingLaw { kp: v.real(vr::KP)?, kd: v.real(vr::KD)?, kappa, delta_max: v.real(vr::DELTA_MAX)? })
}

fn compute(v: &mut Values) -> Result<(), String> {
    let l = law(v)?;
    let (theta, q, delta, theta_c) = (v.real(vr::THETA)?, v.real(vr::Q)?, v.real(vr::DELTA)?, v.real(vr::THETA_C)?);
    let y = l.y(theta - theta_c, q, delta);
    let dc = -l.kappa_of(y);
    if !(y.is_finite() && dc.is_finite()) {
        return Err(format!(
            "delta_c = −κ(y) = {dc} is not finite (y = {y:e}; theta = {theta}, q = {q}, delta = {delta}, theta_c = {theta_c}, gain_set = {}): {}",
            v.integer(vr::GAIN_SET)?,
            if v.integer(vr::GAIN_SET)? == 1 {
                "the paper's κ (up to 1e98) overflow for |y| beyond about 1e21; they need continuous time — use gain_set = 0 under a sample-and-hold master"
            } else {
                "the loop has diverged"
            }
        ));
    }
    v.set_real(vr::Y, y)?;
    v.set_real(vr::DELTA_C, dc)
}

/// The backstepping FMU's model (no internal state).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BacksteppingFmu;

impl Model for BacksteppingFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        BacksteppingFmu
    }
    fn initialize(&mut self, v: &mut Values, _start: f64, _stop: Option<f64>) -> Result<(), String> {
        compute(v)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, _h: f64) -> Result<(), String> {
        compute(v)
    }
    fn update_outputs(&mut self, v: &mut Values, _t: f64) -> Result<(), String> {
        compute(v)
    }
    fn check_set(&self, vr: u32, value: f64, _values: &Values) -> Result<(), String> {
        check_one(vr, value)
    }
    fn state(&self) -> Vec<f64> {
        Vec::new()
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), String> {
        if s.is_empty() {
            Ok(())
        } else {
            Err(format!("the backstepping autopilot has no state, got {} values", s.len()))
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(BacksteppingFmu);
