//! # lv_pd — the PD autopilot (Eq 8) as an FMI 2.0 Co-Simulation FMU
//!
//! The reference law ([`lv_reference::autopilot::Pd`]) plus one variable table ([`model_info`]).
//! Memory-less: `delta_c` = kp(θc − θ) − kd·q is a direct feedthrough of the inputs, recomputed
//! whenever inputs are set ([`Model::update_outputs`]). The default gains are those of the
//! design (Eq 59 rounded to two decimals as in section 5.1), computed by
//! [`Gains::case_study`], not typed in.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmi2::{Model, Values};
use lv_model_description::{units, Causality, ModelInfo, VarDef, Variability};
use lv_reference::autopilot::{Autopilot, Measurement, Pd};
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;
use std::sync::OnceLock;

/// Value references.
pub mod vr {
    pub const TIME: u32 = 0;
    pub const THETA: u32 = 1;
    pub const Q: u32 = 2;
    pub const THETA_C: u32 = 3;
    pub const DELTA_C: u32 = 10;
    pub const KP: u32 = 20;
    pub const KD: u32 = 21;
}

/// The case study's gains (computed once).
pub fn gains() -> &'static Gains {
    static G: OnceLock<Gains> = OnceLock::new();
    G.get_or_init(|| Gains::case_study(Variant::Paper))
}

use lv_model_description::leak_str as leak;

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

fn variables() -> Vec<VarDef> {
    let g = gains();
    let e = &g.pd_exact;
    vec![
        VarDef { name: "time", vr: vr::TIME, causality: Causality::Independent, unit: Some("s"), description: "Simulation time", ..VarDef::DEFAULT },
        input("theta", vr::THETA, "rad", "deg", "Measured pitch angle Θ"),
        input("q", vr::Q, "rad/s", "deg/s", "Measured pitch rate Q"),
        input("theta_c", vr::THETA_C, "rad", "deg", "Commanded pitch angle Θc"),
        VarDef {
            name: "delta_c",
            vr: vr::DELTA_C,
            causality: Causality::Output,
            variability: Variability::Continuous,
            unit: Some("rad"),
            display_unit: Some("deg"),
            description: "Commanded deflection Δc = kp(Θc − Θ) − kd·Q (Eq 8); direct feedthrough of theta, q, theta_c",
            ..VarDef::DEFAULT
        },
        VarDef {
            name: "kp",
            vr: vr::KP,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            start: Some(g.pd.kp),
            min: Some(0.0),
            description: leak(format!(
                "Proportional gain kp > 0 (Theorem 1); default: Eq 59 with G̲ = {:.5} gives {:.5}, rounded to two decimals as in section 5.1",
                e.g_min, e.kp
            )),
            ..VarDef::DEFAULT
        },
        VarDef {
            name: "kd",
            vr: vr::KD,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            start: Some(g.pd.kd),
            min: Some(0.0),
            unit: Some("s"),
            description: leak(format!(
                "Derivative gain kd > 0 (Theorem 1); default: Eq 59 gives {:.5}, rounded to two decimals as in section 5.1",
                e.kd
            )),
            ..VarDef::DEFAULT
        },
    ]
}

static DEPS: [(u32, &[u32]); 1] = [(vr::DELTA_C, &[vr::THETA, vr::Q, vr::THETA_C])];

/// The variable table of the PD FMU (built once; kp, kd computed by [`Gains::case_study`]).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_pd",
        model_identifier: "lv_pd",
        description: "PD pitch autopilot of the paper: Δc = kp(Θc − Θ) − kd·Q (Eq 8), gains from Eq 59",
        author: "lvfmu",
        variables: Box::leak(variables().into_boxed_slice()),
        outputs_depend_on: &DEPS,
        units: &UNITS,
        ..ModelInfo::DEFAULT
    })
}

/// The documentation page (`documentation/index.html` of the FMU).
pub fn documentation_html() -> String {
    let intro = "<p>The PD autopilot of the paper (section 3): it reads the measured pitch angle Θ and rate Q \
        and the command Θc and returns the commanded engine deflection Δc. It has no state: Δc is a \
        direct feedthrough of the inputs and is recomputed whenever an input is set. Refused \
        (fmi2Error, naming the variable): kp ≤ 0 or kd ≤ 0 (Theorem 1 needs both positive), non-finite \
        values.</p>";
    let eqs = "<div class=\"eq\">(8) Δc = kp (Θc − Θ) − kd Q</div>\
        <div class=\"eq\">(59) kp, kd from the specifications ζ ≥ ζmin, ω ≥ ωmin at the smallest G = G̲ of the \
        uncertainty box (section 5.1: kp = 0.43, kd = 0.99)</div>";
    lv_model_description::documentation_page(model_info(), intro, eqs)
}

fn check_gain(vr: u32, x: f64) -> Result<(), String> {
    match vr {
        vr::KP if !(x > 0.0 && x.is_finite()) => {
            Err(format!("parameter `kp` = {x} is not allowed: expected kp > 0 (Theorem 1)"))
        }
        vr::KD if !(x > 0.0 && x.is_finite()) => {
            Err(format!("parameter `kd` = {x} is not allowed: expected kd > 0 s (Theorem 1)"))
        }
        _ => Ok(()),
    }
}

/// The PD FMU's model (no internal state).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PdFmu;

fn compute(v: &mut Values, t: f64) -> Result<(), String> {
    let kp = v.real(vr::KP)?;
    let kd = v.real(vr::KD)?;
    check_gain(vr::KP, kp)?;
    check_gain(vr::KD, kd)?;
    let m = Measurement { t, theta: v.real(vr::THETA)?, q: v.real(vr::Q)?, delta: 0.0, theta_c: v.real(vr::THETA_C)? };
    let dc = Pd { kp, kd }.command(&m, &[]);
    if !dc.is_finite() {
        return Err(format!(
            "delta_c = {dc} is not finite (theta = {}, q = {}, theta_c = {})",
            m.theta, m.q, m.theta_c
        ));
    }
    v.set_real(vr::DELTA_C, dc)
}

impl Model for PdFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        PdFmu
    }
    fn initialize(&mut self, v: &mut Values, start_time: f64, _stop: Option<f64>) -> Result<(), String> {
        compute(v, start_time)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), String> {
        compute(v, t + h)
    }
    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), String> {
        compute(v, t)
    }
    fn check_set(&self, vr: u32, value: f64, _values: &Values) -> Result<(), String> {
        check_gain(vr, value)
    }
    fn state(&self) -> Vec<f64> {
        Vec::new()
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), String> {
        if s.is_empty() {
            Ok(())
        } else {
            Err(format!("the PD autopilot has no state, got {} values", s.len()))
        }
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PdFmu);
