//! # lv_pd — the PD autopilot (Eq 8) as an FMI 2.0 FMU (Co-Simulation and Model Exchange)
//!
//! The reference law ([`lv_reference::autopilot::Pd`]) plus one variable table ([`model_info`]).
//! Memory-less: `delta_c` = kp(θc − θ) − kd·q is a direct feedthrough of the inputs, recomputed
//! whenever inputs are set ([`Model::update_outputs`]).
//!
//! **Designed gains.** At `fmi2ExitInitializationMode` the FMU runs Eq 59 ([`design_pd`]) on the
//! parameters `G_min` (with `G_max` for the box check), `zeta_min`, `omega_min` (defaults: the
//! paper's 1.13, 4.05 s⁻², 0.8, 0.7 rad/s) → the calculatedParameters `kp`, `kd` (exact; the
//! paper rounds them to 0.43, 0.99). With `gains` = 1 (manual), `kp`, `kd` are copied from the
//! tunable `kp_manual`, `kd_manual` (defaults 0.43, 0.99, the case study's) instead.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_core::{Model, ModelError, ParamCache, Values};
use lv_model_description::{units, LogCategory, ModelInfo, Variability, STANDARD_LOG_CATEGORIES};
use lv_reference::autopilot::{Autopilot, Measurement, Pd};
use lv_reference::case_study::Gains;
use lv_reference::design::pd::{design_pd, PdDesign, PdSpecs};
use lv_reference::design::Variant;
use lv_reference::params::Interval;
use std::sync::OnceLock;

/// The log category of the design message.
pub const LOG_INFO: &str = "logInfo";

static LOG_CATEGORIES: [LogCategory; 4] = [
    STANDARD_LOG_CATEGORIES[0],
    STANDARD_LOG_CATEGORIES[1],
    STANDARD_LOG_CATEGORIES[2],
    LogCategory { name: LOG_INFO, description: "Information: the gain design at fmi2ExitInitializationMode" },
];

/// The case study's gains (computed once): the start values of the manual gains.
pub fn gains() -> &'static Gains {
    static G: OnceLock<Gains> = OnceLock::new();
    G.get_or_init(|| Gains::case_study(Variant::Paper))
}

/// Eq 59 on the default box (G̲ = 1.13, as printed).
pub fn default_design() -> PdDesign {
    let g = gains().kappa.inputs.g;
    design_pd(&PdSpecs::case_study(), g)
}

static UNITS: [lv_model_description::UnitDef; 4] = [units::RAD, units::RAD_PER_S, units::S, units::PER_S2];

lv_fmu_core::variables! {
    /// The PD autopilot's variables (start values computed).
    fn variables() {
        let g = gains();
        let d = default_design();
        let bx = g.kappa.inputs.g;
        let specs = PdSpecs::case_study();
    }
    independent {
        time: f64 = 0 => independent("Simulation time").unit("s"),
    }
    inputs Inputs {
        theta: f64 = 1 => input(0.0, "Measured pitch angle Θ").unit("rad").display("deg"),
        q: f64 = 2 => input(0.0, "Measured pitch rate Q").unit("rad/s").display("deg/s"),
        theta_c: f64 = 3 => input(0.0, "Commanded pitch angle Θc").unit("rad").display("deg"),
    }
    outputs Outputs {
        delta_c: f64 = 10 => output(
            "Commanded deflection Δc = kp(Θc − Θ) − kd·Q (Eq 8); direct feedthrough of theta, q, theta_c",
        )
        .unit("rad")
        .display("deg"),
    }
    parameters Params {
        G_min [G_MIN]: f64 = 30 => fixed(
            bx.lo,
            "Smallest control effectiveness G = lc·Tc/I of the box, s⁻², > 0, ≤ G_max; Eq 59 designs for it \
             (ζ, ω grow with G); default: the paper's 1.13",
        )
        .unit("1/s2")
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0 s^-2"),
        G_max [G_MAX]: f64 = 31 => fixed(bx.hi, "Largest G of the box, s⁻², ≥ G_min; default: the paper's 4.05")
            .unit("1/s2")
            .min(0.0)
            .check(|x| x > 0.0, "{name} > 0 s^-2"),
        zeta_min: f64 = 32 => fixed(specs.zeta_min, "Specification of Eq 59: minimum damping ratio ζ̲ > 0; default 0.8")
            .min(0.0)
            .check(|x| x > 0.0, "{name} > 0"),
        omega_min: f64 = 33 => fixed(
            specs.omega_min,
            "Specification of Eq 59: minimum natural frequency ω̲n > 0, rad/s; default 0.7",
        )
        .unit("rad/s")
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0 rad/s"),
        gains: i32 = 34 => fixed(
            0.0,
            "0 = designed (default): kp, kd from Eq 59 on G_min, zeta_min, omega_min; 1 = manual: kp, kd copied \
             from kp_manual, kd_manual",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (designed) or 1 (manual)"),
        kp_manual: f64 = 40 => tunable(
            g.pd.kp,
            format!("kp taken as given when gains = 1, > 0 (Theorem 1); default: the paper's rounded {}", g.pd.kp),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0 (Theorem 1)"),
        kd_manual: f64 = 41 => tunable(
            g.pd.kd,
            format!("kd taken as given when gains = 1, > 0 s (Theorem 1); default: the paper's rounded {}", g.pd.kd),
        )
        .min(0.0)
        .unit("s")
        .check(|x| x > 0.0, "{name} > 0 s (Theorem 1)"),
    }
    calculated Calc {
        kp: f64 = 20 => calculated(format!(
            "Proportional gain in effect: Eq 59 kp = ω̲n²/G̲ (gains = 0; default box {:.5}, which the paper rounds \
             to 0.43), or kp_manual (gains = 1)",
            d.kp
        ))
        .variability(Variability::Tunable),
        kd: f64 = 21 => calculated(format!(
            "Derivative gain in effect, s: Eq 59 kd = 2ζ̲ω̲n/G̲ (gains = 0; default box {:.5}, which the paper \
             rounds to 0.99), or kd_manual (gains = 1)",
            d.kd
        ))
        .unit("s")
        .variability(Variability::Tunable),
    }
}

static DEPS: [(u32, &[u32]); 1] = [(vr::DELTA_C, &[vr::THETA, vr::Q, vr::THETA_C])];

/// The variable table of the PD FMU (built once).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_pd",
        model_identifier: "lv_pd",
        description:
            "PD pitch autopilot of the paper: Δc = kp(Θc − Θ) − kd·Q (Eq 8), gains from Eq 59 on the user's box",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &DEPS,
        model_exchange: true,
        units: &UNITS,
        log_categories: &LOG_CATEGORIES,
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
    let d = default_design();
    let intro = format!(
        "<p>The PD autopilot of the paper (section 3): it reads the measured pitch angle Θ and rate Q \
        and the command Θc and returns the commanded engine deflection Δc. It has no state: Δc is a \
        direct feedthrough of the inputs and is recomputed whenever an input is set.</p>\
        <p><b>Designed gains.</b> At fmi2ExitInitializationMode the FMU runs Eq 59 on <code>G_min</code>, \
        <code>zeta_min</code>, <code>omega_min</code> (defaults: the paper's 1.13 s⁻², 0.8, 0.7 rad/s) and \
        publishes the result as the calculatedParameters <code>kp</code>, <code>kd</code> (default box: {:.5}, \
        {:.5}; the paper rounds them to 0.43, 0.99); the design is logged in category <code>logInfo</code>. \
        <code>gains</code> = 1 (manual) copies <code>kp_manual</code>, <code>kd_manual</code> (tunable; \
        defaults 0.43, 0.99) instead. With an actuator lag τa the linear loop needs τa &lt; kd/kp.</p>\
        <p>Refused (fmi2Error, naming the variable): a value outside its <i>accepted</i> column in the variable \
        table below (Theorem 1 needs kp, kd &gt; 0), G_min &gt; G_max at initialization, non-finite values.</p>",
        d.kp, d.kd
    );
    let eqs = "<div class=\"eq\">(8) Δc = kp (Θc − Θ) − kd Q</div>\
        <div class=\"eq\">(59) kp = ω̲n²/G̲,  kd = 2ζ̲ω̲n/G̲: ζ ≥ ζ̲, ω ≥ ω̲n for every G ≥ G̲ \
        (section 5.1: kp = 0.43, kd = 0.99)</div>";
    lv_model_description::Documentation::new(intro, eqs)
}

/// The PD FMU's model (no internal state but the pending log line; a cache of the checked
/// parameters per parameter generation, rebuilt, so checked again, after any change of a
/// parameter, fmi2Reset and a restored or deserialized FMU state).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PdFmu {
    log: Vec<(&'static str, String)>,
    params: ParamCache<Params>,
}

fn gains_in_effect(v: &mut Values, log: Option<&mut Vec<(&'static str, String)>>) -> Result<Pd, ModelError> {
    let p = Params::read(v)?;
    let c = if p.gains == 1 {
        Calc { kp: p.kp_manual, kd: p.kd_manual }
    } else {
        if p.G_min > p.G_max {
            return Err(format!(
                "parameter `{}` = {} is not allowed: expected G_min <= G_max = {} s^-2",
                names::G_MIN,
                p.G_min,
                p.G_max
            )
            .into());
        }
        let specs = PdSpecs { zeta_min: p.zeta_min, omega_min: p.omega_min };
        let d = design_pd(&specs, Interval::new(p.G_min, p.G_max));
        if let Some(log) = log {
            log.push((
                LOG_INFO,
                format!(
                    "design at initialization (gains = 0): Eq 59 on G_min = {} s^-2, zeta_min = {}, omega_min = {} rad/s: \
                     kp = {:.6}, kd = {:.6} s",
                    p.G_min, p.zeta_min, p.omega_min, d.kp, d.kd
                ),
            ));
        }
        Calc { kp: d.kp, kd: d.kd }
    };
    c.write(v)?;
    Ok(Pd { kp: c.kp, kd: c.kd })
}

fn compute(v: &mut Values, t: f64, pd: Pd) -> Result<(), ModelError> {
    let i = Inputs::read(v)?;
    let m = Measurement { t, theta: i.theta, q: i.q, delta: 0.0, theta_c: i.theta_c };
    let dc = pd.command(&m, &[]);
    if !dc.is_finite() {
        return Err(format!(
            "delta_c = {dc} is not finite (theta = {}, q = {}, theta_c = {})",
            m.theta, m.q, m.theta_c
        )
        .into());
    }
    Outputs { delta_c: dc }.write(v)
}

/// The gains in effect after initialization: the calculated parameters, or the (tunable) manual ones.
fn current(v: &mut Values, params: &ParamCache<Params>) -> Result<Pd, ModelError> {
    let p = params.get(v, Params::read)?;
    if p.gains == 1 {
        let c = Calc { kp: p.kp_manual, kd: p.kd_manual };
        c.write(v)?;
        return Ok(Pd { kp: c.kp, kd: c.kd });
    }
    Ok(Pd { kp: v.real(vr::KP)?, kd: v.real(vr::KD)? })
}

impl Model for PdFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        PdFmu::default()
    }
    fn initialize(&mut self, v: &mut Values, start_time: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        self.log.clear();
        let pd = gains_in_effect(v, Some(&mut self.log))?;
        compute(v, start_time, pd)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        let pd = current(v, &self.params)?;
        compute(v, t + h, pd)
    }
    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        let pd = current(v, &self.params)?;
        compute(v, t, pd)
    }
    fn take_log(&mut self) -> Vec<(&'static str, String)> {
        std::mem::take(&mut self.log)
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PdFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(PdFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_and_refusals() {
        assert_eq!([vr::TIME, vr::THETA, vr::Q, vr::THETA_C, vr::DELTA_C, vr::KP, vr::KD], [0, 1, 2, 3, 10, 20, 21]);
        let v = Values::start(model_info());
        let m = PdFmu::default();
        let e = m.check_set(vr::KD_MANUAL, 0.0, &v).map_err(|e| e.to_string());
        assert_eq!(
            e,
            Err("parameter `kd_manual` = 0 is not allowed: expected kd_manual > 0 s (Theorem 1)".to_string())
        );
        assert_eq!(m.check_set(vr::KP_MANUAL, 0.5, &v), Ok(()));
        let e = m.check_set(vr::G_MIN, 0.0, &v).map_err(|e| e.to_string());
        assert_eq!(e, Err("parameter `G_min` = 0 is not allowed: expected G_min > 0 s^-2".to_string()));
        let p = Params::read(&v).map_err(|e| e.to_string());
        assert_eq!(p.map(|p| (p.kp_manual, p.kd_manual, p.gains)), Ok((gains().pd.kp, gains().pd.kd, 0)));
        let mut m = PdFmu::default();
        assert!(m.state().is_empty() && m.set_state(&[1.0]).is_err());
    }
}
