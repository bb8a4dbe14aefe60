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

use lv_fmi2::{Model, ModelError, Values};
use lv_model_description::{units, ModelInfo};
use lv_reference::autopilot::{Autopilot, Measurement, Pd};
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;
use std::sync::OnceLock;

/// The case study's gains (computed once).
pub fn gains() -> &'static Gains {
    static G: OnceLock<Gains> = OnceLock::new();
    G.get_or_init(|| Gains::case_study(Variant::Paper))
}

static UNITS: [lv_model_description::UnitDef; 3] = [units::RAD, units::RAD_PER_S, units::S];

lv_fmi2::variables! {
    /// The PD autopilot's variables (kp, kd computed by [`Gains::case_study`]).
    fn variables() {
        let g = gains();
        let e = &g.pd_exact;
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
        kp: f64 = 20 => tunable(
            g.pd.kp,
            format!(
                "Proportional gain kp > 0 (Theorem 1); default: Eq 59 with G̲ = {:.5} gives {:.5}, \
                 rounded to two decimals as in section 5.1",
                e.g_min, e.kp
            ),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0 (Theorem 1)"),
        kd: f64 = 21 => tunable(
            g.pd.kd,
            format!(
                "Derivative gain kd > 0 (Theorem 1); default: Eq 59 gives {:.5}, rounded to two decimals as in \
                 section 5.1",
                e.kd
            ),
        )
        .min(0.0)
        .unit("s")
        .check(|x| x > 0.0, "{name} > 0 s (Theorem 1)"),
    }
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
        variables: variables(),
        outputs_depend_on: &DEPS,
        model_exchange: true,
        units: &UNITS,
        ..ModelInfo::DEFAULT
    })
}

/// The documentation page (`documentation/index.html` of the FMU).
pub fn documentation_html() -> String {
    let intro = "<p>The PD autopilot of the paper (section 3): it reads the measured pitch angle Θ and rate Q \
        and the command Θc and returns the commanded engine deflection Δc. It has no state: Δc is a \
        direct feedthrough of the inputs and is recomputed whenever an input is set. Refused \
        (fmi2Error, naming the variable): a value outside its <i>accepted</i> column in the variable table \
        below (Theorem 1 needs kp, kd > 0), non-finite values.</p>";
    let eqs = "<div class=\"eq\">(8) Δc = kp (Θc − Θ) − kd Q</div>\
        <div class=\"eq\">(59) kp, kd from the specifications ζ ≥ ζmin, ω ≥ ωmin at the smallest G = G̲ of the \
        uncertainty box (section 5.1: kp = 0.43, kd = 0.99)</div>";
    lv_model_description::documentation_page(model_info(), intro, eqs)
}

/// The PD FMU's model (no internal state).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PdFmu;

fn compute(v: &mut Values, t: f64) -> Result<(), ModelError> {
    let Params { kp, kd } = Params::read(v)?;
    let i = Inputs::read(v)?;
    let m = Measurement { t, theta: i.theta, q: i.q, delta: 0.0, theta_c: i.theta_c };
    let dc = Pd { kp, kd }.command(&m, &[]);
    if !dc.is_finite() {
        return Err(format!(
            "delta_c = {dc} is not finite (theta = {}, q = {}, theta_c = {})",
            m.theta, m.q, m.theta_c
        )
        .into());
    }
    Outputs { delta_c: dc }.write(v)
}

impl Model for PdFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        PdFmu
    }
    fn initialize(&mut self, v: &mut Values, start_time: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        compute(v, start_time)
    }
    fn do_step(&mut self, v: &mut Values, t: f64, h: f64) -> Result<(), ModelError> {
        compute(v, t + h)
    }
    fn update_outputs(&mut self, v: &mut Values, t: f64) -> Result<(), ModelError> {
        compute(v, t)
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(PdFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_and_refusals() {
        assert_eq!([vr::TIME, vr::THETA, vr::Q, vr::THETA_C, vr::DELTA_C, vr::KP, vr::KD], [0, 1, 2, 3, 10, 20, 21]);
        let v = Values::start(model_info());
        let e = PdFmu.check_set(vr::KD, 0.0, &v).map_err(|e| e.to_string());
        assert_eq!(e, Err("parameter `kd` = 0 is not allowed: expected kd > 0 s (Theorem 1)".to_string()));
        assert_eq!(PdFmu.check_set(vr::KP, 0.5, &v), Ok(()));
        let p = Params::read(&v).map_err(|e| e.to_string());
        assert_eq!(p, Ok(Params { kp: gains().pd.kp, kd: gains().pd.kd }));
        let mut m = PdFmu;
        assert!(m.state().is_empty() && m.set_state(&[1.0]).is_err());
    }
}
