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

use lv_fmi2::{Model, ModelError, Values};
use lv_model_description::{units, ModelInfo};
use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::Gains;
use lv_reference::design::sampled::{design_sampled, SampledDesign};
use lv_reference::design::Variant;
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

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

static UNITS: [lv_model_description::UnitDef; 3] = [units::RAD, units::RAD_PER_S, units::S];

/// Description of κi (i = 1..10), the paper's gains of Eq 54.
fn kappa_doc(i: usize) -> String {
    let inp = &designs().gains.kappa.inputs;
    format!(
        "κ{} of Eq 54 for gain_set = 1, ≥ 0: the paper variant of the synthesis (section 4.3, Appendices A-D; \
         kp = {}, kd = {}, G in [{}, {}], τa in [{}, {}] s). Continuous time only: with a sample-and-hold master \
         the loop blows up",
        i, inp.kp, inp.kd, inp.g.lo, inp.g.hi, inp.tau_a.lo, inp.tau_a.hi
    )
}

lv_fmi2::variables! {
    /// The backstepping autopilot's variables (every gain computed).
    fn variables() {
        let d = designs();
        let g = &d.gains;
        let s = &d.sampled;
        let inp = &g.kappa.inputs;
    }
    independent {
        time: f64 = 0 => independent("Simulation time").unit("s"),
    }
    inputs Inputs {
        theta: f64 = 1 => input(0.0, "Measured pitch angle Θ").unit("rad").display("deg"),
        q: f64 = 2 => input(0.0, "Measured pitch rate Q").unit("rad/s").display("deg/s"),
        delta: f64 = 3 => input(0.0, "Measured engine deflection Δ (the actuator's output)").unit("rad").display("deg"),
        theta_c: f64 = 4 => input(0.0, "Commanded pitch angle Θc (Θ̃ = Θ − Θc)").unit("rad").display("deg"),
    }
    outputs Outputs {
        delta_c: f64 = 10 => output(
            "Commanded deflection Δc = −κ(y) (Eq 54); direct feedthrough of all four inputs; a non-finite value \
             (κ(y) overflow with the paper κ) is refused with fmi2Error",
        )
        .unit("rad")
        .display("deg"),
        y: f64 = 11 => output("y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q)) (Eq 55; = (Δ − v*)/β* of Eqs 34, 47)"),
    }
    parameters Params {
        kp: f64 = 20 => tunable(
            g.pd.kp,
            format!("kp of v* (Eq 34), > 0; default: the PD design (Eq 59, rounded) = {}", g.pd.kp),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
        kd: f64 = 21 => tunable(
            g.pd.kd,
            format!("kd of v* (Eq 34), > 0; default: the PD design (Eq 59, rounded) = {}", g.pd.kd),
        )
        .min(0.0)
        .unit("s")
        .check(|x| x > 0.0, "{name} > 0 s"),
        delta_max: f64 = 22 => fixed(
            inp.delta_max,
            "Deflection limit Δ̄ entering σ (Eq 35), 0 < delta_max < π/2 (both ends excluded); must be the plant's \
             delta_max; section 5: 10 deg",
        )
        .range(0.0, FRAC_PI_2)
        .unit("rad")
        .display("deg")
        .check(|x| x > 0.0 && x < FRAC_PI_2, "0 < {name} < pi/2 rad (both ends excluded)"),
        gain_set: i32 = 23 => tunable(
            0.0,
            "Which κ the law uses: 0 = sampled set (κ(y) = kappa_sampled_1·y, designed for communication steps \
             ≤ 10 ms; default), 1 = the paper's κ1..κ10 (kappa_1..kappa_10: continuous time only — with Δc held \
             over a communication step they blow up)",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (sampled set) or 1 (paper kappa)"),
        kappa_sampled_1: f64 = 24 => tunable(
            s.kappa[0],
            format!(
                "κ1 of the sampled gain set (gain_set = 0), > 0: κ1 = margin·e^(−h/τ̲a)/(1 − e^(−h/τ̲a))/B̄ with \
                 h = {} s, margin = {}, τ̲a = {} s, B̄ = {:.4} keeps the held inner loop monotone (multiplier {:.4} \
                 at B̄); at z = 0 the sampled loop has spectral radius {:.6} and gain margin {:.1} over the G, τa \
                 box. Designed for communication steps ≤ 10 ms",
                s.h,
                s.margin,
                inp.tau_a.lo,
                s.b_max,
                s.inner_multiplier_at_b_max,
                s.spectral_radius_z0,
                s.gain_margin_z0
            ),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
        /// κi has value reference `KAPPA_1 + i − 1` (i = 1..10).
        kappa_1: f64 = 31 => tunable(g.kappa.kappa[0], kappa_doc(1)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_2: f64 = 32 => tunable(g.kappa.kappa[1], kappa_doc(2)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_3: f64 = 33 => tunable(g.kappa.kappa[2], kappa_doc(3)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_4: f64 = 34 => tunable(g.kappa.kappa[3], kappa_doc(4)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_5: f64 = 35 => tunable(g.kappa.kappa[4], kappa_doc(5)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_6: f64 = 36 => tunable(g.kappa.kappa[5], kappa_doc(6)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_7: f64 = 37 => tunable(g.kappa.kappa[6], kappa_doc(7)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_8: f64 = 38 => tunable(g.kappa.kappa[7], kappa_doc(8)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_9: f64 = 39 => tunable(g.kappa.kappa[8], kappa_doc(9)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
        kappa_10: f64 = 40 => tunable(g.kappa.kappa[9], kappa_doc(10)).min(0.0).check(|x| x >= 0.0, "{name} >= 0"),
    }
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
        variables: variables(),
        outputs_depend_on: &DEPS,
        model_exchange: true,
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
        reaches about 1e96 at |y| = 1 and overflows to infinity beyond |y| ≈ 1e21 — a non-finite Δc is refused \
        (fmi2Error with the value of y) rather than passed on.</p>\
        <p>Refused (fmi2Error, naming the variable): a value outside its <i>accepted</i> column in the \
        variable table below, all κi = 0 with gain_set = 1, non-finite values, a non-finite Δc.</p>";
    let eqs = "<div class=\"eq\">(35) σ(r) = (2 sin Δ̄/π)·arctan(π r/(2 sin Δ̄))</div>\
        <div class=\"eq\">(34) v*(z) = −arcsin σ(kp Θ̃ + kd Q),  z = (Θ̃, Q),  Θ̃ = Θ − Θc</div>\
        <div class=\"eq\">(47) β*(z) = 1/(1 + ‖z‖²)²,  y = (Δ − v*(z))/β*(z)</div>\
        <div class=\"eq\">(55) y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q))</div>\
        <div class=\"eq\">(54) Δc = −κ(y),  κ(y) = Σ<sub>i=1..10</sub> κi |y|<sup>i</sup> sgn y</div>";
    lv_model_description::documentation_page(model_info(), intro, eqs)
}

/// The law selected by the current parameters, after checking them all.
fn law(v: &Values) -> Result<(BacksteppingLaw, Params), ModelError> {
    let p = Params::read(v)?;
    let mut kappa = [0.0; 10];
    if p.gain_set == 1 {
        kappa = [
            p.kappa_1, p.kappa_2, p.kappa_3, p.kappa_4, p.kappa_5, p.kappa_6, p.kappa_7, p.kappa_8, p.kappa_9,
            p.kappa_10,
        ];
        if kappa.iter().all(|k| *k == 0.0) {
            return Err(format!(
                "parameters `{}`..`{}` are all 0 with {} = 1: expected at least one kappa_i > 0 \
                 (κ must be of class K∞)",
                names::KAPPA_1,
                names::KAPPA_10,
                names::GAIN_SET
            )
            .into());
        }
    } else {
        kappa[0] = p.kappa_sampled_1;
    }
    Ok((BacksteppingLaw { kp: p.kp, kd: p.kd, kappa, delta_max: p.delta_max }, p))
}

fn compute(v: &mut Values) -> Result<(), ModelError> {
    let (l, p) = law(v)?;
    let Inputs { theta, q, delta, theta_c } = Inputs::read(v)?;
    let y = l.y(theta - theta_c, q, delta);
    let dc = -l.kappa_of(y);
    if !(y.is_finite() && dc.is_finite()) {
        return Err(format!(
            "delta_c = −κ(y) = {dc} is not finite (y = {y:e}; theta = {theta}, q = {q}, delta = {delta}, \
             theta_c = {theta_c}, gain_set = {}): {}",
            p.gain_set,
            if p.gain_set == 1 {
                "the paper's κ (up to 1e98) overflow for |y| beyond about 1e21; they need continuous time — use \
                 gain_set = 0 under a sample-and-hold master"
            } else {
                "the loop has diverged"
            }
        )
        .into());
    }
    Outputs { delta_c: dc, y }.write(v)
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
    fn initialize(&mut self, v: &mut Values, _start: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        compute(v)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, _h: f64) -> Result<(), ModelError> {
        compute(v)
    }
    fn update_outputs(&mut self, v: &mut Values, _t: f64) -> Result<(), ModelError> {
        compute(v)
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(BacksteppingFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_references_and_refusals() {
        let inputs = [vr::TIME, vr::THETA, vr::Q, vr::DELTA, vr::THETA_C, vr::DELTA_C, vr::Y];
        assert_eq!(inputs, [0, 1, 2, 3, 4, 10, 11]);
        let p = [vr::KP, vr::KD, vr::DELTA_MAX, vr::GAIN_SET, vr::KAPPA_SAMPLED_1, vr::KAPPA_1, vr::KAPPA_10];
        assert_eq!(p, [20, 21, 22, 23, 24, 31, 40]);
        let v = Values::start(model_info());
        let refuse = |vr, x| BacksteppingFmu.check_set(vr, x, &v).map_err(|e| e.to_string()).err();
        let e = refuse(vr::GAIN_SET, 0.5).unwrap_or_default();
        assert_eq!(e, "parameter `gain_set` = 0.5 is not allowed: expected 0 (sampled set) or 1 (paper kappa)");
        let e = refuse(vr::KAPPA_1 + 2, -1.0).unwrap_or_default();
        assert_eq!(e, "parameter `kappa_3` = -1 is not allowed: expected kappa_3 >= 0");
        assert_eq!(refuse(vr::KAPPA_SAMPLED_1, 0.0).as_deref().map(|e| e.ends_with("kappa_sampled_1 > 0")), Some(true));
        assert_eq!(refuse(vr::GAIN_SET, 1.0), None);
        let p = Params::read(&v).map_err(|e| e.to_string());
        assert_eq!(p.map(|p| (p.gain_set, p.kappa_10)), Ok((0, designs().gains.kappa.kappa[9])));
    }
}
