//! # lv_backstepping — the robust backstepping autopilot as an FMI 2.0 FMU (Co-Simulation and Model Exchange)
//!
//! The reference law ([`lv_reference::autopilot::BacksteppingLaw`]: Eqs 34, 35, 47, 54, 55) plus
//! one variable table ([`model_info`]). Memory-less: `delta_c` = −κ(y) is a direct feedthrough
//! of the inputs θ, q, Δ, θc. Model Exchange: no continuous states; fmi2GetDirectionalDerivative
//! gives ∂(delta_c, y)/∂(θ, q, Δ, θc) ([`partials`]; refused where Δc or a partial is not finite),
//! what a coupled-ME master needs for the Jacobian of the closed loop (`lvfmu --engine fmu-me`).
//!
//! **Designed gains.** The FMU designs its gains for the user's uncertainty box (parameters
//! `G_min`, `G_max`, `tau_a_min`, `tau_a_max`, `delta_max`, `zeta_min`, `omega_min`,
//! `theta_err_max`; defaults: the paper's box) with the reference crate:
//! - at `fmi2ExitInitializationMode`: Eq 59 → `kp`, `kd` (exact, not rounded); the κ synthesis
//!   of section 4.3 / Appendices A-D ([`synthesize`], variant `paper`) → `kappa_1..kappa_10`;
//!   a provisional sampled set for h = [`H_PROVISIONAL`] (the DefaultExperiment step: it gives
//!   `delta_c` at the start time);
//! - at the **first `fmi2DoStep`**: the sampled-loop set ([`design_sampled_for`]) for the
//!   communication step h actually used → `kappa_sampled_1`, `h_design`, `rho_sampled`;
//! - **the step rule**: the set designed for h must pass lv-reference's held-loop check
//!   ([`check_held`]: the held loop of the design model from every corner of the box and of
//!   |Θ̃0| = `theta_err_max`, |Q0| = 0.1 rad/s settles by 50 s of 60 s with |Δ| ≤ Δ̄); otherwise
//!   the step is refused with fmi2Error naming the step, the box and the longest step certified
//!   there. Memoized per process;
//! - **step-change policy**: a later step h ≤ `h_design` keeps the set (a set designed for a
//!   step stays safe for shorter ones: κ̄ = coth(h/(2τ̲a))/B̄ grows as h shrinks); a later step
//!   h > `h_design` (by more than 1e-9 relative) re-designs for it (logged). A step outside
//!   [1e-4, 0.05] s is refused (fmi2Error) while the sampled set is in use.
//!
//! The computed gains are `calculatedParameter`s (the gains in effect, readable by the master).
//! With `gains` = 1 (manual) they are copied from `kp_manual`, `kd_manual`, `kappa_manual_i`,
//! `kappa_sampled_manual_1` (tunable) instead, and no design runs.
//!
//! Four gain sets, selected by the Integer parameter `gain_set`: 0, the memory-less **sampled**
//! set κ(y) = κ1·y; 1, the **paper** κ1..κ10 (up to 1e98), which need continuous time: with Δc
//! held over a step the loop blows up, κ(y) is about 1e96 already at |y| = 1 and overflows beyond
//! |y| ≈ 1e21 — a non-finite Δc is refused (fmi2Error) rather than returned; 2, the **scheduled
//! sampled** set Δc = −κ1·(Δ − v*(z)) = −κ1·β*(z)·y ([`design_scheduled`]: a named departure
//! from Eq 54's memory-less κ(y); its held inner loop does not depend on z, so κ1 may be about
//! 124 times larger, safe from any attitude error — fast for fast actuators: τa ∈ [0.05, 0.15] s
//! at 10 ms, κ1 = 8.03 against 0.065), certified on the paper's box at every step up to 0.05 s
//! (the memory-less set only up to 10.2 ms); 3, the **lag-aware braking set** — **the default**
//! ([`lv_reference::design::braking::design_braking`], [`BacksteppingLaw::delta_c_braking`]: Δc = sat_Δ̄(v*_b − κ1·(Δ − v*_b)),
//! v*_b = −arcsin σ(kd·(Q − Q_ref(Θ̃))) on a square-root braking curve of deceleration
//! `brake_accel`, inner gain κ1 = `kappa_sampled_1` with a gain per step ≤ 0.25): |Δc| ≤ Δ̄ for
//! every input, so |Δ| ≤ Δ̄ in every master, Δc one step late included (libcosim, Ecos: there
//! the scheduled set's inner loop, gain per step ≈ 1.6, bangs ±Δ̄ at every step), and it brakes in
//! time from 180 deg; its corners are certified in step and one step late. Sets 0 and 2 fly with
//! the **command limit** |Δc| ≤ Δ̄ (`delta_c_limit` = 1, default; a named departure from Eq 54,
//! [`lv_reference::autopilot::LimitedBackstepping`]: the actuator state then stays within Δ̄ at
//! all times, where Eq 54's held command let it reach 17.7 deg at the I4 corner); set 3 is always
//! limited. `sampled_rule` records which of 0 / 2 / 3 the sampled set in effect was designed for;
//! changing `gain_set` between them re-designs at the next evaluation.
//!
//! Build the FMU binary with `--features export`.
#![deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_core::{Jacobian, Model, ModelError, ParamCache, Values};
use lv_fmu_decl::backstepping::{BoxDomain, KAPPA};
use lv_model_description::{units, LogCategory, ModelInfo, UnitDef, Variability, STANDARD_LOG_CATEGORIES};
use lv_reference::autopilot::{limit_command, BacksteppingLaw};
use lv_reference::case_study::Gains;
use lv_reference::design::backstepping::KappaInputs;
use lv_reference::design::pd::{design_pd, PdSpecs};
use lv_reference::design::sampled::{design_sampled_for, SampledDesign};
use lv_reference::design::{synthesize, Variant};
use lv_reference::nonlin::{sigma, sigma_prime};
use lv_reference::params::Interval;
use std::f64::consts::PI;
use std::sync::OnceLock;

mod step_rule;
use step_rule::{certify, design_box, design_message, gain_set_message, sampled_for, sampled_rule, DESIGNS};

/// Default of `theta_err_max`, rad: 190 deg (I4: |Θ0 − Θc(0)| ≤ 180 + 10 deg).
pub const THETA_ERR_MAX_DEFAULT: f64 = lv_reference::design::held_check::THETA_ERR_DEFAULT;
/// The communication step of the provisional sampled set (before the first `fmi2DoStep`) and of
/// the DefaultExperiment, s.
pub const H_PROVISIONAL: f64 = 0.01;
/// Safety factor of the sampled design (κ1 ≤ margin · κ̄).
pub const SAMPLED_MARGIN: f64 = 0.8;
/// The log category of the design messages.
pub const LOG_INFO: &str = "logInfo";

static LOG_CATEGORIES: [LogCategory; 4] = [
    STANDARD_LOG_CATEGORIES[0],
    STANDARD_LOG_CATEGORIES[1],
    STANDARD_LOG_CATEGORIES[2],
    LogCategory {
        name: LOG_INFO,
        description: "Information: the gain designs (at fmi2ExitInitializationMode and at the first fmi2DoStep)",
    },
];

/// The paper's box (the defaults of the design parameters) and the case study's gains.
pub struct Defaults {
    /// The case study's gains (kp = 0.43, kd = 0.99, paper κ): the start values of the manual gains.
    pub gains: Gains,
    pub specs: PdSpecs,
    /// G ∈ [1.13, 4.05] s⁻² (as printed), τa ∈ [2.25, 2.75] s, Δ̄ = 10 deg.
    pub g: Interval,
    pub tau_a: Interval,
    pub delta_max: f64,
    /// The designs on the default box (what the FMU computes with default parameters).
    pub designed: Design,
}

pub fn defaults() -> &'static Defaults {
    static D: OnceLock<Defaults> = OnceLock::new();
    D.get_or_init(|| {
        // The table's (lv_fmu_decl), not designed a second time.
        let gains = lv_fmu_decl::backstepping::case_study().clone();
        let i = gains.kappa.inputs;
        let specs = PdSpecs::case_study();
        let designed = Design::new(&specs, i.g, i.tau_a, i.delta_max, THETA_ERR_MAX_DEFAULT, DEFAULT_GAIN_SET)
            .unwrap_or_else(|_| Design::nan());
        Defaults { specs, g: i.g, tau_a: i.tau_a, delta_max: i.delta_max, designed, gains }
    })
}

/// The gains designed for one box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    pub kp: f64,
    pub kd: f64,
    pub kappa: [f64; 10],
    /// The sampled set of the gain set for [`H_PROVISIONAL`].
    pub sampled: SampledDesign,
}

/// The default `gain_set`: the lag-aware braking set (see the parameter's description).
pub const DEFAULT_GAIN_SET: i32 = 3;

impl Design {
    /// Eq 59, the κ synthesis (variant `paper`) and the provisional sampled set of `gain_set`
    /// (2: scheduled; 3: lag-aware braking; otherwise memory-less).
    pub fn new(
        specs: &PdSpecs,
        g: Interval,
        tau_a: Interval,
        delta_max: f64,
        theta_max: f64,
        gain_set: i32,
    ) -> Result<Self, String> {
        let pd = design_pd(specs, g);
        let k = synthesize(&KappaInputs { kp: pd.kp, kd: pd.kd, g, tau_a, delta_max }, Variant::Paper);
        if let Some(i) = k.kappa.iter().position(|x| !x.is_finite() || *x < 0.0) {
            return Err(format!(
                "the κ synthesis (Appendices A-D) gives kappa_{} = {} for this box: not a finite gain ≥ 0",
                i + 1,
                k.kappa[i]
            ));
        }
        let sampled = sampled_rule(gain_set, pd.kp, pd.kd, (g, tau_a), H_PROVISIONAL, theta_max, delta_max);
        Ok(Design { kp: pd.kp, kd: pd.kd, kappa: k.kappa, sampled })
    }
    fn nan() -> Self {
        let s = design_sampled_for(0.43, 0.99, Interval::new(1.0, 1.0), Interval::new(1.0, 1.0), 0.01, 0.8, PI);
        Design { kp: f64::NAN, kd: f64::NAN, kappa: [f64::NAN; 10], sampled: s }
    }
}

/// rad/s², the unit of the braking deceleration (not in lv_model_description's ready-made units).
const RAD_PER_S2: UnitDef = UnitDef {
    name: "rad/s2",
    base: lv_model_description::units::BaseUnit { rad: 1, s: -2, ..lv_model_description::units::BaseUnit::NONE },
    factor: 1.0,
    offset: 0.0,
    display_units: &[],
};

static UNITS: [UnitDef; 5] = [units::RAD, units::RAD_PER_S, units::S, units::PER_S2, RAD_PER_S2];

/// A of the braking design `s` (0 for the other sets).
fn brake_accel_of(s: &SampledDesign) -> f64 {
    s.brake.map_or(0.0, |b| b.accel)
}

fn kappa_doc(i: usize) -> String {
    let d = &defaults().designed;
    format!(
        "κ{i} of Eq 54 in effect for gain_set = 1: the κ synthesis (section 4.3, Appendices A-D, variant paper) on \
         the box and the designed kp, kd (gains = 0; default box: {:.6e}), or kappa_manual_{i} (gains = 1). \
         Continuous time only: with a sample-and-hold master the loop blows up",
        d.kappa[i - 1]
    )
}

lv_fmu_core::variables! {
    /// The backstepping autopilot's variables (every start value computed; the command, the box
    /// and the manual gains declared once in [`lv_fmu_decl::backstepping`], shared with
    /// `lv_pitch_loop`).
    fn variables() {
        let d = defaults();
        let s = &d.designed.sampled;
        let cs = &d.gains;
    }
    independent {
        time: f64 = 0 => independent("Simulation time").unit("s"),
    }
    inputs Inputs {
        theta: f64 = 1 => input(0.0, "Measured pitch angle Θ").unit("rad").display("deg"),
        q: f64 = 2 => input(0.0, "Measured pitch rate Q").unit("rad/s").display("deg/s"),
        delta: f64 = 3 => input(0.0, "Measured engine deflection Δ (the actuator's output)").unit("rad").display("deg"),
        theta_c: f64 = 4 => shared(lv_fmu_decl::backstepping),
    }
    outputs Outputs {
        delta_c: f64 = 10 => output(
            "Commanded deflection: Δc = −κ(y) (Eq 54; gain_set 0, 1), −κ1·(Δ − v*(z)) (gain_set 2), \
             sat_Δ̄(v*_b − κ1·(Δ − v*_b)) (gain_set 3, |Δc| ≤ Δ̄ always); direct feedthrough of all four inputs; a \
             non-finite value (κ(y) overflow with the paper κ) is refused with fmi2Error",
        )
        .unit("rad")
        .display("deg"),
        y: f64 = 11 => output(
            "y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q)) (Eq 55; = (Δ − v*)/β* of Eqs 34, 47) for gain_set 0-2; \
             for gain_set 3 the braking set's error over β*: (1 + Θ̃² + Q²)²·(Δ − v*_b(z)), Eq 55 with v* replaced \
             by the braking curve's v*_b (its law drives Δ − v*_b to 0); a non-finite y (|Θ̃| or |Q| beyond about \
             1e77) is refused like Δc",
        ),
    }
    parameters Params {
        delta_max: f64 = 22 => shared(
            lv_fmu_decl::plant,
            "entering σ (Eq 35) and the κ synthesis (must be the plant's delta_max)",
        ),
        gain_set: i32 = 23 => tunable(
            f64::from(DEFAULT_GAIN_SET),
            "Which κ the law uses: 0 = memory-less sampled set (κ(y) = kappa_sampled_1·y, designed for the \
             communication step of the first fmi2DoStep), 1 = κ1..κ10 (kappa_1..kappa_10: continuous time only — \
             with Δc held over a communication step they blow up), 2 = scheduled sampled set (Δc = \
             −kappa_sampled_1·(Δ − v*(z)) = −κ1·β*(z)·y, a departure from Eq 54: its held inner loop does not \
             depend on the attitude error, so κ1 may be about 124 times larger — on the paper's box it is certified \
             at every step up to 0.05 s, the memory-less set only up to 10.2 ms), 3 = lag-aware braking set, the \
             default (Δc = sat_Δ̄(v*_b − kappa_sampled_1·(Δ − v*_b)), v*_b = −arcsin σ(kd·(Q − Q_ref(Θ̃))) with the \
             square-root braking curve Q_ref(Θ̃) = −sgn(Θ̃)·(√(2A|Θ̃| + c²) − c), c = A·kd/kp, A = brake_accel; a \
             departure from Eq 54, lv-reference design::braking; the inner gain κ1 = kappa_sampled_1 keeps the \
             inner loop's gain per step ≤ 0.25; designed for the communication step of the first fmi2DoStep like \
             the other sampled sets). Set 3 is the default because |Δc| ≤ Δ̄ for every input, so |Δ| ≤ Δ̄ in every \
             master, Δc one step late included (libcosim, Ecos: there the scheduled set bangs ±Δ̄ at every step), \
             and it brakes in time from 180 deg (the straight switching line of Eq 34 overshoots by 56-113 deg on \
             the paper's box); its corners are certified with Δc in its step and one step late. Sets 0 and 2 fly \
             with the command limit delta_c_limit; set 3 is always limited",
        )
        .range(0.0, 3.0)
        .check(
            |x| x == 0.0 || x == 1.0 || x == 2.0 || x == 3.0,
            "0 (sampled set), 1 (paper kappa), 2 (scheduled sampled set) or 3 (lag-aware braking set)",
        ),
        G_min [G_MIN]: f64 = 50 => shared(lv_fmu_decl::backstepping, BoxDomain::Sampled),
        G_max [G_MAX]: f64 = 51 => shared(lv_fmu_decl::backstepping, BoxDomain::Sampled),
        tau_a_min: f64 = 52 => shared(lv_fmu_decl::backstepping, BoxDomain::Sampled),
        tau_a_max: f64 = 53 => shared(lv_fmu_decl::backstepping, BoxDomain::Sampled),
        zeta_min: f64 = 54 => shared(lv_fmu_decl::backstepping),
        omega_min: f64 = 55 => shared(lv_fmu_decl::backstepping),
        theta_err_max: f64 = 57 => fixed(
            THETA_ERR_MAX_DEFAULT,
            "Largest attitude error |Θ − Θc| the sampled set must be safe from, rad, in (0, 2π]: the initial \
             error of the corners the step is certified from (lv-reference design::held_check), and for gain_set = \
             0 the bound B̄ = (1 + theta_err_max² + 0.5²)² on 1/β* in κ1's cap. Default 190 deg: the case study's \
             I4 starts at |Θ0 − Θc(0)| ≤ 180 + 10 deg",
        )
        .range(0.0, 2.0 * PI)
        .unit("rad")
        .display("deg")
        .check(|x| x > 0.0 && x <= 2.0 * PI, "0 < {name} <= 2 pi rad"),
        delta_c_limit: i32 = 58 => fixed(
            1.0,
            "1 (default): the sampled sets gain_set 0 and 2 fly Δc clipped to [−delta_max, delta_max] — a named \
             departure from Eq 54 that keeps the actuator state |Δ| ≤ Δ̄ at all times (Δ moves between its value \
             and the held Δc); 0: Δc as Eq 54 (the actuator state then reaches 17.7 deg at the I4 corner; with gains \
             = 0 no step is certified). Not applied to gain_set = 1; does not apply to gain_set = 3, whose Δc is \
             always limited (0 changes nothing there). Fixed: the step is certified with it",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (no limit) or 1 (|delta_c| <= delta_max)"),
        gains: i32 = 56 => fixed(
            0.0,
            "0 = designed (default): kp, kd, kappa_i, kappa_sampled_1, brake_accel are computed from the box; 1 = \
             manual: they are copied from kp_manual, kd_manual, kappa_manual_i, kappa_sampled_manual_1, \
             brake_accel_manual (gain_set = 3)",
        )
        .range(0.0, 1.0)
        .check(|x| x == 0.0 || x == 1.0, "0 (designed) or 1 (manual)"),
        kp_manual: f64 = 60 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kd_manual: f64 = 61 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_sampled_manual_1: f64 = 62 => tunable(
            cs.sampled.kappa[0],
            format!(
                "κ1 of the sampled set taken as given when gains = 1, > 0 (for gain_set 3 the braking set's inner \
                 gain); default: the case study's memory-less sampled set at 10 ms, {} (its scheduled set: {}, its \
                 braking set: {})",
                cs.sampled.kappa[0], cs.scheduled.kappa[0], cs.braking.kappa[0]
            ),
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
        brake_accel_manual: f64 = 63 => tunable(
            brake_accel_of(&cs.braking),
            format!(
                "Deceleration A of the braking curve taken as given when gains = 1 and gain_set = 3, rad/s², > 0; \
                 default: the case study's braking set (kp 0.43, kd 0.99, G in [1.13, 4.05] s⁻², τa in [2.25, 2.75] s, \
                 10 ms, from 190 deg), {}",
                brake_accel_of(&cs.braking)
            ),
        )
        .min(0.0)
        .unit("rad/s2")
        .check(|x| x > 0.0, "{name} > 0"),
        kappa_manual_1: f64 = 71 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_2: f64 = 72 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_3: f64 = 73 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_4: f64 = 74 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_5: f64 = 75 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_6: f64 = 76 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_7: f64 = 77 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_8: f64 = 78 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_9: f64 = 79 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
        kappa_manual_10: f64 = 80 => shared(lv_fmu_decl::backstepping, Variability::Tunable),
    }
    calculated Calc {
        kp: f64 = 20 => calculated(format!(
            "kp of v* (Eq 34) in effect: Eq 59 kp = ω̲n²/G̲ on the box (gains = 0; default box: {:.5}), or kp_manual \
             (gains = 1)",
            d.designed.kp
        ))
        .variability(Variability::Tunable),
        kd: f64 = 21 => calculated(format!(
            "kd of v* (Eq 34) in effect, s: Eq 59 kd = 2ζ̲ω̲n/G̲ on the box (gains = 0; default box: {:.5}), or \
             kd_manual (gains = 1)",
            d.designed.kd
        ))
        .unit("s")
        .variability(Variability::Tunable),
        kappa_sampled_1: f64 = 24 => calculated(format!(
            "κ1 of the sampled set in effect (gain_set = 0, 2 or 3): gains = 0: for gain_set 0 and 2 κ1 = min over \
             the box of the worst spectral radius of the linearised held loop, capped at margin·coth(h/(2τ̲a))/B̄ \
             (margin {SAMPLED_MARGIN}; B̄ = (1 + theta_err_max² + 0.5²)² for gain_set = 0, 1 for the scheduled set \
             gain_set = 2; lv-reference design::sampled); for gain_set 3 the braking set's inner gain κ1 = min(10, \
             0.25/(1 − e^(−h/τ̲a))) (design::braking: gain per step ≤ 0.25, so the inner loop stays damped with Δc \
             one step late); designed at the first fmi2DoStep for its step (before it: for h = {H_PROVISIONAL} s; \
             default box at 10 ms, gain_set = {DEFAULT_GAIN_SET}: {:.5}, worst spectral radius {:.6}); gains = 1: \
             kappa_sampled_manual_1",
            s.kappa_1, s.spectral_radius_z0
        ))
        .variability(Variability::Tunable),
        kappa_1: f64 = 31 => calculated(kappa_doc(1)).variability(Variability::Tunable).element_of(KAPPA, 0),
        kappa_2: f64 = 32 => calculated(kappa_doc(2)).variability(Variability::Tunable).element_of(KAPPA, 1),
        kappa_3: f64 = 33 => calculated(kappa_doc(3)).variability(Variability::Tunable).element_of(KAPPA, 2),
        kappa_4: f64 = 34 => calculated(kappa_doc(4)).variability(Variability::Tunable).element_of(KAPPA, 3),
        kappa_5: f64 = 35 => calculated(kappa_doc(5)).variability(Variability::Tunable).element_of(KAPPA, 4),
        kappa_6: f64 = 36 => calculated(kappa_doc(6)).variability(Variability::Tunable).element_of(KAPPA, 5),
        kappa_7: f64 = 37 => calculated(kappa_doc(7)).variability(Variability::Tunable).element_of(KAPPA, 6),
        kappa_8: f64 = 38 => calculated(kappa_doc(8)).variability(Variability::Tunable).element_of(KAPPA, 7),
        kappa_9: f64 = 39 => calculated(kappa_doc(9)).variability(Variability::Tunable).element_of(KAPPA, 8),
        kappa_10: f64 = 40 => calculated(kappa_doc(10)).variability(Variability::Tunable).element_of(KAPPA, 9),
        h_design: f64 = 90 => calculated(
            "Communication step the sampled set in effect was designed for, s: −0.01 before the first fmi2DoStep \
             (the provisional set for 10 ms; the minus sign marks it provisional), then the first step's h, or a \
             longer later step it was re-designed for; 0 with gains = 1",
        )
        .unit("s")
        .variability(Variability::Tunable),
        sampled_rule: i32 = 93 => calculated(
            "The gain_set kappa_sampled_1, h_design, rho_sampled, brake_accel were designed for: 0 (memory-less \
             sampled set, also with gain_set = 1), 2 (scheduled sampled set) or 3 (lag-aware braking set); a change \
             of gain_set between 0, 2 and 3 re-designs at the next evaluation; 0 with gains = 1",
        )
        .variability(Variability::Tunable),
        rho_sampled: f64 = 91 => calculated(
            "Worst spectral radius of the linearised held loop at z = 0 over the (G, τa) box for kappa_sampled_1 and \
             h_design (< 1: stable; closer to 1: slower); for gain_set 3 the worse of Δc in its step and Δc one \
             step late; NaN-free, 0 with gains = 1",
        )
        .variability(Variability::Tunable),
        brake_accel: f64 = 94 => calculated(format!(
            "Deceleration A of the braking curve in effect, rad/s² (gain_set = 3): gains = 0: A = α·G̲·sin Δ̄ with \
             the lag budget α = 1/(1 + 1.5·τ̄a/T), T = √(theta_err_max/(G̲·sin Δ̄)) the half-turn time at full \
             authority (lv-reference design::braking), designed with kappa_sampled_1 (default box at 10 ms: {:.6}); \
             gains = 1: brake_accel_manual; NaN-free: 0 when the set in effect is not gain_set 3",
            brake_accel_of(s)
        ))
        .unit("rad/s2")
        .variability(Variability::Tunable),
    }
}

static DEPS: [(u32, &[u32]); 2] =
    [(vr::DELTA_C, &[vr::THETA, vr::Q, vr::DELTA, vr::THETA_C]), (vr::Y, &[vr::THETA, vr::Q, vr::DELTA, vr::THETA_C])];

/// The variable table of the backstepping FMU (built once; every start value computed).
pub fn model_info() -> &'static ModelInfo {
    static INFO: OnceLock<ModelInfo> = OnceLock::new();
    INFO.get_or_init(|| ModelInfo {
        model_name: "lv_backstepping",
        model_identifier: "lv_backstepping",
        description:
            "Robust backstepping pitch autopilot accounting for the actuator lag: Δc = −κ(y) (Eqs 34, 35, 47, 54, 55); \
             by default the lag-aware braking set (|Δc| ≤ Δ̄); gains designed for the user's box",
        author: "lvfmu",
        variables: variables(),
        outputs_depend_on: &DEPS,
        model_exchange: true,
        provides_directional_derivative: true,
        units: &UNITS,
        log_categories: &LOG_CATEGORIES,
        default_experiment: Some(lv_model_description::DefaultExperiment {
            start_time: None,
            stop_time: None,
            tolerance: None,
            step_size: Some(H_PROVISIONAL),
        }),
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
    let d = &defaults().designed;
    let intro = format!(
        "<p>The robust backstepping autopilot of the paper (section 4, Proposition 2): a memory-less law \
        of the measured Θ, Q, Δ and the command Θc that accounts for the actuator lag τa. Δc is a direct \
        feedthrough of all four inputs.</p>\
        <p><b>Designed gains.</b> The FMU designs its gains for <i>your</i> vehicle: set the uncertainty box \
        <code>G_min</code>, <code>G_max</code> (s⁻², G = lc·Tc/I), <code>tau_a_min</code>, <code>tau_a_max</code> \
        (s), <code>delta_max</code> and the specifications <code>zeta_min</code>, <code>omega_min</code> \
        (defaults: the paper's box G ∈ [1.13, 4.05], τa ∈ [2.25, 2.75] s, Δ̄ = 10 deg, ζ ≥ 0.8, ω ≥ 0.7 rad/s). \
        At fmi2ExitInitializationMode it computes Eq 59 → <code>kp</code>, <code>kd</code> (exact: on the default \
        box {:.5}, {:.5}; the paper rounds them to 0.43, 0.99) and the κ synthesis of Appendices A-D (variant \
        paper) → <code>kappa_1..kappa_10</code>; at the first fmi2DoStep the sampled-loop set for the \
        communication step used → <code>kappa_sampled_1</code>, <code>h_design</code>, <code>rho_sampled</code>. \
        All are calculatedParameters (the gains in effect). A later step no longer than <code>h_design</code> \
        keeps the set (it stays safe for shorter steps); a longer one re-designs for it. Each design is \
        logged in category <code>logInfo</code>. <code>gains</code> = 1 (manual) takes <code>kp_manual</code>, \
        <code>kd_manual</code>, <code>kappa_manual_i</code>, <code>kappa_sampled_manual_1</code> as given \
        instead (defaults: the case study's 0.43, 0.99, the paper κ, κ1 = {:.4} and, for gain_set = 3, \
        <code>brake_accel_manual</code>).</p>\
        <p><b>The default: the lag-aware braking set</b> (<code>gain_set</code> = 3, a named departure from Eq 54, \
        lv-reference <code>design::braking</code>). Δc = sat<sub>Δ̄</sub>(v*<sub>b</sub> − κ1·(Δ − v*<sub>b</sub>)), \
        v*<sub>b</sub>(z) = −arcsin σ(kd·(Q − Q<sub>ref</sub>(Θ̃))), Q<sub>ref</sub>(Θ̃) = −sgn(Θ̃)·(√(2A|Θ̃| + c²) − c), \
        c = A·kd/kp: Eq 34 near z = 0, and far from it the rate the stage can stop from at the deceleration \
        A = <code>brake_accel</code> = α·G̲·sin Δ̄ (α = 1/(1 + 1.5·τ̄a/T), T = √(theta_err_max/(G̲·sin Δ̄)); on the \
        default box {:.4} rad/s²), so it brakes in time from 180 deg where the straight switching line of Eq 34 \
        overshoots by 56-113 deg. The inner gain κ1 = <code>kappa_sampled_1</code> = min(10, 0.25/(1 − e^(−h/τ̲a))) \
        ({:.4} on the default box at 10 ms) keeps the inner loop's gain per step ≤ 0.25. |Δc| ≤ Δ̄ for every input \
        (<code>delta_c_limit</code> does not apply), so |Δ| ≤ Δ̄ in every master, with Δc in its step, one step \
        late (the Jacobi masters libcosim and Ecos, where the scheduled set's inner loop, gain per step ≈ 1.6, \
        bangs ±Δ̄ at every step) or continuous (Model Exchange); its corners are certified in step and one step \
        late. The output <code>y</code> is then Eq 55 with v* replaced by v*<sub>b</sub>.</p>\
        <p><b>The other sampled sets.</b> <code>gain_set</code> = 2 or 0, both with the command \
        limit |Δc| ≤ Δ̄ (<code>delta_c_limit</code> = 1, a departure from Eq 54 that keeps the actuator state \
        within Δ̄ at all times). For every sampled set a step is accepted only when the set designed for it passes \
        the held-loop check on the box: from every corner (G̲, mid, Ḡ; τ̲a, τ̄a; |Θ̃0| = <code>theta_err_max</code>, \
        default 190 deg; |Q0| = 0.1 rad/s) the held loop settles to 1e-3 by 50 s with |Δ| ≤ Δ̄ (gain_set 3: also \
        with Δc one step late); a longer step is refused, naming the longest certified one. <code>gain_set</code> \
        = 0 uses κ(y) = κ1·y. With Δc held over a \
        communication step h the inner loop multiplies Δ − v* by e^(−h/τa) − (1 − e^(−h/τa))·κ1/β* every step; \
        1/β* = (1 + ‖z‖²)² reaches B̄ = (1 + theta_err_max² + 0.5²)² (123.6 for 180 deg), so κ1 is capped at \
        0.8·coth(h/(2τ̲a))/B̄ (stable inner loop in the whole set) and otherwise chosen to minimise the worst \
        spectral radius of the linearised held loop over the (G, τa) box. Near z = 0 the held Δ only reaches \
        κ1/(1 + κ1) of v*, so a fast actuator with a long step (h/τ̲a large) gives a safe but slow loop: for \
        τa ∈ [0.05, 0.15] s at h = 10 ms κ1 = 0.065 and the loop needs minutes. <code>gain_set</code> = 2, the \
        <b>scheduled</b> sampled set Δc = −κ1·(Δ − v*(z)) = −κ1·β*(z)·y (a departure from Eq 54: the gain depends \
        on z, not only on y), has an inner multiplier e^(−h/τa) − (1 − e^(−h/τa))·κ1 independent of z: κ1 up to \
        0.8·coth(h/(2τ̲a)) is safe from any attitude error (8.03 on that box at 10 ms: every corner converges \
        within 21 s). Supported: τa in [0.02, 5] s, G in [0.1, 20] s⁻², h in [1e-4, 0.05] s. \
        <code>gain_set</code> = 1 uses κ1..κ10 (up to 1e98 for the paper's box), which only work in continuous \
        time (a stiff solver on the coupled system): under a sample-and-hold master they blow up, and κ(y) \
        overflows to infinity beyond |y| ≈ 1e21 — a non-finite Δc is refused (fmi2Error with the value of y).</p>\
        <p>Refused (fmi2Error, naming the parameter): a value outside its <i>accepted</i> column in the \
        variable table below; at initialization a box outside the supported domain, G_min > G_max, \
        tau_a_min > tau_a_max, all κi = 0 with gain_set = 1; a communication step outside [1e-4, 0.05] s with \
        the designed sampled set, or one its set is not certified for on the box; non-finite values, a \
        non-finite Δc.</p>",
        d.kp,
        d.kd,
        defaults().gains.sampled.kappa_1,
        brake_accel_of(&d.sampled),
        d.sampled.kappa_1
    );
    let eqs = "<div class=\"eq\">(35) σ(r) = (2 sin Δ̄/π)·arctan(π r/(2 sin Δ̄))</div>\
        <div class=\"eq\">(34) v*(z) = −arcsin σ(kp Θ̃ + kd Q),  z = (Θ̃, Q),  Θ̃ = Θ − Θc</div>\
        <div class=\"eq\">(47) β*(z) = 1/(1 + ‖z‖²)²,  y = (Δ − v*(z))/β*(z)</div>\
        <div class=\"eq\">(55) y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q))</div>\
        <div class=\"eq\">(54) Δc = −κ(y),  κ(y) = Σ<sub>i=1..10</sub> κi |y|<sup>i</sup> sgn y</div>\
        <div class=\"eq\">(59) kp = ω̲n²/G̲,  kd = 2ζ̲ω̲n/G̲</div>\
        <div class=\"eq\">(braking, gain_set 3) Δc = sat<sub>Δ̄</sub>(v*<sub>b</sub> − κ1·(Δ − v*<sub>b</sub>)),  \
        v*<sub>b</sub> = −arcsin σ(kd·(Q − Q<sub>ref</sub>(Θ̃))),  Q<sub>ref</sub> = −sgn(Θ̃)·(√(2A|Θ̃| + c²) − c),  \
        c = A·kd/kp</div>";
    lv_model_description::Documentation::new(intro, eqs)
}

/// The backstepping FMU's model: the gains in effect live in the calculated parameters (so FMU
/// states carry them); the model only holds the pending log lines and caches of the checked
/// parameters and of the calculated ones (per parameter generation: rebuilt, so checked again,
/// after any change of either, fmi2Reset and a restored or deserialized FMU state).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BacksteppingFmu {
    log: Vec<(&'static str, String)>,
    params: ParamCache<Params>,
    calc: ParamCache<Calc>,
    outputs: Evaluated,
}

/// What the outputs in the values were last computed from: the parameter generation (so the
/// parameters and the gains in effect) and the inputs, bit for bit. The law is memory-less, so
/// outputs computed from the same key are the same numbers: [`BacksteppingFmu::compute_with`]
/// skips the evaluation (fmi2DoStep after a getter on unchanged inputs, the usual master loop).
/// Not part of the model's state: always equal, and a clone forgets (the next call evaluates).
#[derive(Debug, Default)]
struct Evaluated(Option<(u64, [u64; 4])>);

impl Clone for Evaluated {
    fn clone(&self) -> Self {
        Evaluated(None)
    }
}

impl PartialEq for Evaluated {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

fn input_bits(i: &Inputs) -> [u64; 4] {
    [i.theta.to_bits(), i.q.to_bits(), i.delta.to_bits(), i.theta_c.to_bits()]
}

/// Manual mode: the gains in effect are the manual parameters.
fn manual(p: &Params) -> Calc {
    Calc {
        kp: p.kp_manual,
        kd: p.kd_manual,
        kappa_sampled_1: p.kappa_sampled_manual_1,
        kappa_1: p.kappa_manual_1,
        kappa_2: p.kappa_manual_2,
        kappa_3: p.kappa_manual_3,
        kappa_4: p.kappa_manual_4,
        kappa_5: p.kappa_manual_5,
        kappa_6: p.kappa_manual_6,
        kappa_7: p.kappa_manual_7,
        kappa_8: p.kappa_manual_8,
        kappa_9: p.kappa_manual_9,
        kappa_10: p.kappa_manual_10,
        h_design: 0.0,
        sampled_rule: 0,
        rho_sampled: 0.0,
        brake_accel: if p.gain_set == 3 { p.brake_accel_manual } else { 0.0 },
    }
}

/// The sampled set `s`, designed for `gain_set`, as the gains in effect in `c` (`h_design` is
/// the caller's: its sign marks a provisional set).
fn set_sampled(c: &mut Calc, s: &SampledDesign, gain_set: i32) {
    c.kappa_sampled_1 = s.kappa_1;
    c.sampled_rule = gain_set;
    c.rho_sampled = s.spectral_radius_z0;
    c.brake_accel = brake_accel_of(s);
}

impl BacksteppingFmu {
    /// The checked parameters (cached per parameter generation).
    fn params(&self, v: &Values) -> Result<Params, ModelError> {
        self.params.get(v, Params::read)
    }

    /// The calculated parameters (cached per parameter generation).
    fn calc(&self, v: &Values) -> Result<Calc, ModelError> {
        self.calc.get(v, Calc::read)
    }

    /// The law of the gains in effect, the current `gain_set` and `delta_c_limit`.
    fn law(&self, v: &Values) -> Result<Law, ModelError> {
        law_from(&self.params(v)?, &self.calc(v)?)
    }

    fn compute(&self, v: &mut Values) -> Result<(), ModelError> {
        let (delta_c, y) = evaluate(&self.law(v)?, &Inputs::read(v)?)?;
        Outputs { delta_c, y }.write(v)
    }

    /// [`BacksteppingFmu::compute`] with the parameters and gains in `values` given; nothing to
    /// do when the outputs were computed from the same parameter generation and inputs.
    fn compute_with(&mut self, v: &mut Values, p: &Params, c: &Calc) -> Result<(), ModelError> {
        let inputs = Inputs::read(v)?;
        let key = (v.parameter_generation(), input_bits(&inputs));
        if self.outputs.0 == Some(key) {
            return Ok(());
        }
        self.outputs.0 = None;
        let (delta_c, y) = evaluate(&law_from(p, c)?, &inputs)?;
        Outputs { delta_c, y }.write(v)?;
        self.outputs.0 = Some(key);
        Ok(())
    }

    /// Manual mode: the manual gains written as the calculated parameters, unless they already
    /// are, bit for bit (the write would change nothing; this saves its lookups at every call).
    fn write_manual(&self, v: &mut Values, p: &Params) -> Result<Calc, ModelError> {
        let c = manual(p);
        match self.calc(v) {
            Ok(kept) if kept.same_bits(&c) => {}
            _ => c.write(v)?,
        }
        Ok(c)
    }

    /// The law [`BacksteppingFmu::update_outputs`] would use, without changing anything: the
    /// manual gains with `gains` = 1; with `gains` = 0 the calculated ones, the sampled set
    /// re-designed (on a copy) when `gain_set` changed between 0, 2 and 3 since it was designed.
    fn law_in_effect(&self, v: &Values) -> Result<Law, ModelError> {
        let p = self.params(v)?;
        if p.gains == 1 {
            return law_from(&p, &manual(&p));
        }
        let mut c = self.calc(v)?;
        if p.gain_set != 1 && p.gain_set != c.sampled_rule {
            let s = sampled_for(&p, c.kp, c.kd, c.h_design.abs())?;
            set_sampled(&mut c, &s, p.gain_set);
        }
        law_from(&p, &c)
    }

    /// Initialization: the designs on the box (or the manual gains).
    fn design(&mut self, v: &mut Values) -> Result<(), ModelError> {
        let p = self.params(v)?;
        if p.gains == 1 {
            return manual(&p).write(v);
        }
        let (g, tau) = design_box(&p)?;
        let specs = PdSpecs { zeta_min: p.zeta_min, omega_min: p.omega_min };
        let set = if p.gain_set == 1 { 0 } else { p.gain_set };
        let key =
            [specs.zeta_min, specs.omega_min, g.lo, g.hi, tau.lo, tau.hi, p.delta_max, p.theta_err_max, f64::from(set)];
        let d = DESIGNS
            .get_or(&key, || Design::new(&specs, g, tau, p.delta_max, p.theta_err_max, set))
            .map_err(ModelError::Message)?;
        let s = &d.sampled;
        self.log.push((
            LOG_INFO,
            format!(
                "design at initialization (gains = 0): Eq 59 kp = {:.6}, kd = {:.6} (zeta_min = {}, omega_min = {} rad/s, \
                 G_min = {}); kappa_1..kappa_10 = {:?} (Appendices A-D, variant paper)",
                d.kp, d.kd, p.zeta_min, p.omega_min, p.G_min, d.kappa
            ),
        ));
        self.log.push((LOG_INFO, design_message("provisional (until the first fmi2DoStep)", s)));
        self.log.push((LOG_INFO, gain_set_message(&p)));
        let k = d.kappa;
        Calc {
            kp: d.kp,
            kd: d.kd,
            kappa_sampled_1: s.kappa_1,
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
            h_design: -s.h, // negative: provisional (re-designed at the first step)
            sampled_rule: set,
            rho_sampled: s.spectral_radius_z0,
            brake_accel: brake_accel_of(s),
        }
        .write(v)
    }

    /// At a communication step of length h: the step policy of the sampled set.
    /// Returns the parameters and the gains in effect after it (what `compute` would read back).
    fn step_design(&mut self, v: &mut Values, h: f64) -> Result<(Params, Calc), ModelError> {
        let p = self.params(v)?;
        if p.gains == 1 {
            let c = self.write_manual(v, &p)?;
            return Ok((p, c));
        }
        let mut c = self.calc(v)?;
        let provisional = c.h_design < 0.0;
        let longer = h > c.h_design.abs() * (1.0 + 1e-9);
        if p.gain_set == 1 {
            return Ok((p, c));
        }
        if !(provisional || longer) {
            let c = self.rule_design(v, &p, c)?;
            return Ok((p, c));
        }
        let s = sampled_for(&p, c.kp, c.kd, h)?;
        let check = certify(&p, c.kp, c.kd, &s)?;
        self.log.push((LOG_INFO, format!("certified at h = {h} s on the box: {}", check.describe())));
        let what = if provisional {
            "design at the first fmi2DoStep".to_string()
        } else {
            format!("re-design: the step grew from {} s to {h} s", c.h_design)
        };
        self.log.push((LOG_INFO, design_message(&what, &s)));
        set_sampled(&mut c, &s, p.gain_set);
        c.h_design = s.h;
        c.write(v)?;
        Ok((p, c))
    }

    /// `gain_set` changed between 0, 2 and 3 since the sampled set was designed: re-design it for the
    /// same step (kept provisional if it was). `p`, `c`: the current parameters and calculated
    /// parameters; returns the calculated parameters after it.
    fn rule_design(&mut self, v: &mut Values, p: &Params, mut c: Calc) -> Result<Calc, ModelError> {
        if p.gains == 1 || p.gain_set == 1 || p.gain_set == c.sampled_rule {
            return Ok(c);
        }
        let s = sampled_for(p, c.kp, c.kd, c.h_design.abs())?;
        if c.h_design > 0.0 {
            // The step in use: the new set must be certified for it (a provisional set is
            // certified at the first step).
            let check = certify(p, c.kp, c.kd, &s)?;
            self.log.push((LOG_INFO, format!("certified at h = {} s on the box: {}", s.h, check.describe())));
        }
        let what = format!("re-design: gain_set changed from {} to {}", c.sampled_rule, p.gain_set);
        self.log.push((LOG_INFO, design_message(&what, &s)));
        set_sampled(&mut c, &s, p.gain_set);
        c.h_design = s.h.copysign(c.h_design);
        c.write(v)?;
        Ok(c)
    }
}

/// The law in effect: gains, `gain_set`, whether the command limit applies and the braking
/// deceleration.
#[derive(Debug, Clone, PartialEq)]
struct Law {
    law: BacksteppingLaw,
    gain_set: i32,
    /// |Δc| ≤ Δ̄ (`delta_c_limit` = 1 with gain_set 0 or 2; the braking set limits itself).
    limit: bool,
    /// The lag-aware braking set (gain_set 3) with this deceleration A, rad/s².
    brake: Option<f64>,
}

/// The law of gains `c` and the `gain_set`, `delta_c_limit` of `p`.
fn law_from(p: &Params, c: &Calc) -> Result<Law, ModelError> {
    let mut kappa = [0.0; 10];
    if p.gain_set == 1 {
        kappa = [
            c.kappa_1, c.kappa_2, c.kappa_3, c.kappa_4, c.kappa_5, c.kappa_6, c.kappa_7, c.kappa_8, c.kappa_9,
            c.kappa_10,
        ];
        if kappa.iter().all(|k| *k == 0.0) {
            return Err(format!(
                "parameters `{}`..`{}` are all 0 with {} = 1: expected at least one kappa_i > 0 \
                 (κ must be of class K∞)",
                names::KAPPA_MANUAL_1,
                names::KAPPA_MANUAL_10,
                names::GAIN_SET
            )
            .into());
        }
    } else {
        kappa[0] = c.kappa_sampled_1;
    }
    Ok(Law {
        law: BacksteppingLaw { kp: c.kp, kd: c.kd, kappa, delta_max: p.delta_max },
        gain_set: p.gain_set,
        limit: (p.gain_set == 0 || p.gain_set == 2) && p.delta_c_limit == 1,
        brake: (p.gain_set == 3).then_some(c.brake_accel),
    })
}

/// y of the braking set and ∂y/∂(Θ̃, Q, Δ): Eq 55 with v* replaced by v*_b, y_b = w²·(Δ − v*_b(z)),
/// w = 1 + Θ̃² + Q², ∂y_b = (4Θ̃·w·(Δ − v*_b) − w²·∂v*_b/∂Θ̃, 4Q·w·(Δ − v*_b) − w²·∂v*_b/∂Q, w²).
/// ∂v*_b is [`BacksteppingLaw::delta_c_braking_gradient`] of the law with κ1 = 0 (Δc = v*_b,
/// never beyond the limit since |v*_b| < Δ̄ by Eq 35).
fn braking_y_and_gradient(l: &BacksteppingLaw, accel: f64, e: f64, q: f64, delta: f64) -> (f64, [f64; 3]) {
    let w = 1.0 + e * e + q * q;
    let err = delta - l.v_star_braking(e, q, accel);
    let dv = BacksteppingLaw { kappa: [0.0; 10], ..l.clone() }.delta_c_braking_gradient(e, q, delta, accel);
    (w * w * err, [4.0 * e * w * err - w * w * dv[0], 4.0 * q * w * err - w * w * dv[1], w * w])
}

/// Δc and y at the inputs, refused when not finite.
fn evaluate(law: &Law, i: &Inputs) -> Result<(f64, f64), ModelError> {
    let Inputs { theta, q, delta, theta_c } = *i;
    let (l, gain_set) = (&law.law, law.gain_set);
    let e = theta - theta_c;
    let (dc, y) = match law.brake {
        Some(a) => (l.delta_c_braking(e, q, delta, a), braking_y_and_gradient(l, a, e, q, delta).0),
        None => {
            let y = l.y(e, q, delta);
            let dc = if gain_set == 2 { l.delta_c_scheduled(e, q, delta) } else { -l.kappa_of(y) };
            (if law.limit { limit_command(dc, l.delta_max) } else { dc }, y)
        }
    };
    if !(y.is_finite() && dc.is_finite()) {
        return Err(format!(
            "delta_c = {dc}, y = {y:e}: not finite (theta = {theta}, q = {q}, delta = {delta}, theta_c = {theta_c}, \
             gain_set = {gain_set}): {}",
            if gain_set == 1 {
                "the paper's κ (up to 1e98) overflow for |y| beyond about 1e21; they need continuous time — use \
                 gain_set = 3 under a sample-and-hold master"
            } else {
                "the loop has diverged"
            }
        )
        .into());
    }
    Ok((dc, y))
}

/// ∂(Δc, y)/∂(θ, q, Δ, θc) at the inputs (rows Δc, y; columns θ, q, Δ, θc). Θ̃ = θ − θc, so the
/// θc column is minus the θ column. y = (1 + Θ̃² + Q²)²·(Δ − v*(z)) (Eq 55) with its gradient
/// from [`BacksteppingLaw::y_and_gradient`]; Δc = −κ(y), ∂Δc = −κ′(y)·∂y (gain_set 0 and 1);
/// the scheduled set (gain_set 2) Δc = −κ(e), e = Δ − v*(z), ∂e = (kp·a, kd·a, 1) with
/// a = σ′(r)/√(1 − σ(r)²), r = kp Θ̃ + kd Q. With the command limit (`limit`) the Δc row is 0
/// where the unclipped command is beyond ±Δ̄ (the one-sided derivative at |Δc| = Δ̄ exactly is
/// the unclipped law's). The braking set (`brake` = Some(A), gain_set 3): the Δc row is
/// [`BacksteppingLaw::delta_c_braking_gradient`] (0 where its limit acts), the y row that of
/// y_b = (1 + Θ̃² + Q²)²·(Δ − v*_b(z)).
pub fn partials(l: &BacksteppingLaw, gain_set: i32, limit: bool, brake: Option<f64>, i: &Inputs) -> [[f64; 4]; 2] {
    let e = i.theta - i.theta_c;
    let rows = |gd: [f64; 3], gy: [f64; 3]| [[gd[0], gd[1], gd[2], -gd[0]], [gy[0], gy[1], gy[2], -gy[0]]];
    if let Some(a) = brake {
        let gd = l.delta_c_braking_gradient(e, i.q, i.delta, a);
        return rows(gd, braking_y_and_gradient(l, a, e, i.q, i.delta).1);
    }
    let (y, gy) = l.y_and_gradient(e, i.q, i.delta);
    let e_sched = i.delta - l.v_star(e, i.q);
    let raw = if gain_set == 2 { -l.kappa_of(e_sched) } else { -l.kappa_of(y) };
    let gd = if limit && raw.abs() > l.delta_max {
        [0.0; 3]
    } else if gain_set == 2 {
        let r = l.kp * e + l.kd * i.q;
        let s = sigma(r, l.delta_max);
        let a = sigma_prime(r, l.delta_max) / (1.0 - s * s).sqrt();
        let k = -l.kappa_prime(e_sched);
        [k * l.kp * a, k * l.kd * a, k]
    } else {
        let k = -l.kappa_prime(y);
        [k * gy[0], k * gy[1], k * gy[2]]
    };
    rows(gd, gy)
}

impl Model for BacksteppingFmu {
    fn info() -> &'static ModelInfo {
        model_info()
    }
    fn new(_values: &Values) -> Self {
        BacksteppingFmu::default()
    }
    fn initialize(&mut self, v: &mut Values, _start: f64, _stop: Option<f64>) -> Result<(), ModelError> {
        self.log.clear();
        self.design(v)?;
        self.compute(v)
    }
    fn do_step(&mut self, v: &mut Values, _t: f64, h: f64) -> Result<(), ModelError> {
        let (p, c) = self.step_design(v, h)?;
        self.compute_with(v, &p, &c)
    }
    fn update_outputs(&mut self, v: &mut Values, _t: f64) -> Result<(), ModelError> {
        let p = self.params(v)?;
        let c = if p.gains == 1 {
            self.write_manual(v, &p)?
        } else {
            let c = self.calc(v)?;
            self.rule_design(v, &p, c)?
        };
        // The law of the gains just written (what `compute` would read back).
        self.compute_with(v, &p, &c)
    }
    fn take_log(&mut self) -> Vec<(&'static str, String)> {
        std::mem::take(&mut self.log)
    }
    /// ∂(delta_c, y)/∂(theta, q, delta, theta_c) ([`partials`]); refused (like the outputs)
    /// where Δc or y is not finite, and where a partial is not (κ′ overflows before κ does).
    fn jacobian(&self, v: &Values, _t: f64) -> Result<Option<Jacobian>, ModelError> {
        let law = self.law_in_effect(v)?;
        let (l, gain_set) = (&law.law, law.gain_set);
        let i = Inputs::read(v)?;
        evaluate(&law, &i)?;
        let d = partials(l, gain_set, law.limit, law.brake, &i);
        let knowns = [vr::THETA, vr::Q, vr::DELTA, vr::THETA_C];
        let mut j = Jacobian::new(vec![vr::DELTA_C, vr::Y], knowns.to_vec());
        for (row, u) in d.iter().zip([vr::DELTA_C, vr::Y]) {
            for (x, k) in row.iter().zip(knowns) {
                if !x.is_finite() {
                    return Err(format!(
                        "the partial derivative of {} with respect to {} is {x} (not finite) at theta = {}, q = {}, \
                         delta = {}, theta_c = {} (gain_set = {gain_set})",
                        if u == vr::DELTA_C { names::DELTA_C } else { names::Y },
                        model_info().var(k).map_or("?", |v| v.name),
                        i.theta,
                        i.q,
                        i.delta,
                        i.theta_c
                    )
                    .into());
                }
                j.set(u, k, *x);
            }
        }
        Ok(Some(j))
    }
}

#[cfg(feature = "export")]
lv_fmi2::export_fmi2!(BacksteppingFmu);
#[cfg(feature = "export3")]
lv_fmi3::export_fmi3!(BacksteppingFmu);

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
        let refuse = |vr, x| BacksteppingFmu::default().check_set(vr, x, &v).map_err(|e| e.to_string()).err();
        let e = refuse(vr::GAIN_SET, 0.5).unwrap_or_default();
        assert_eq!(
            e,
            "parameter `gain_set` = 0.5 is not allowed: expected 0 (sampled set), 1 (paper kappa), 2 (scheduled \
             sampled set) or 3 (lag-aware braking set)"
        );
        assert!(refuse(vr::GAIN_SET, 4.0).is_some());
        assert_eq!(refuse(vr::GAIN_SET, 2.0), None);
        assert_eq!(refuse(vr::GAIN_SET, 3.0), None);
        assert_eq!((vr::BRAKE_ACCEL_MANUAL, vr::BRAKE_ACCEL), (63, 94));
        let e = refuse(vr::BRAKE_ACCEL_MANUAL, 0.0).unwrap_or_default();
        assert!(e.ends_with("brake_accel_manual > 0"), "{e}");
        let e = refuse(vr::KAPPA_MANUAL_1 + 2, -1.0).unwrap_or_default();
        assert_eq!(e, "parameter `kappa_manual_3` = -1 is not allowed: expected kappa_manual_3 >= 0");
        let e = refuse(vr::KAPPA_SAMPLED_MANUAL_1, 0.0).unwrap_or_default();
        assert!(e.ends_with("kappa_sampled_manual_1 > 0"), "{e}");
        let e = refuse(vr::GAINS, 2.0).unwrap_or_default();
        assert!(e.ends_with("0 (designed) or 1 (manual)"), "{e}");
        assert_eq!(refuse(vr::GAIN_SET, 1.0), None);
        let p = Params::read(&v).map_err(|e| e.to_string());
        assert_eq!(
            p.map(|p| (p.gain_set, p.gains, p.delta_c_limit, p.kappa_manual_10)),
            Ok((DEFAULT_GAIN_SET, 0, 1, defaults().gains.kappa.kappa[9]))
        );
    }

    /// The parameter caches follow every change through the glue: a tunable set in stepComplete
    /// acts at once (equal, bit for bit, to an instance started with it), a refused one changes
    /// nothing and is refused again with the same message, fmi2SetFMUstate and a deserialized
    /// state bring back the gains they were taken with.
    #[test]
    fn cached_parameters_follow_sets_and_fmu_states() {
        use lv_fmu_tests::glue::{Fmu, ERROR};
        let start = |kp: f64| {
            let f = Fmu::<BacksteppingFmu>::new();
            f.set_int(names::GAINS, 1);
            f.set_ok(names::KP_MANUAL, kp);
            f.init(0.0, None);
            for (n, x) in [(names::THETA, 0.03), (names::Q, 0.01), (names::DELTA, -0.002), (names::THETA_C, 0.005)] {
                f.set_ok(n, x);
            }
            f
        };
        let kp0 = defaults().gains.pd.kp;
        let (a, b) = (start(kp0), start(2.0 * kp0));
        let (d0, d1) = (a.real(names::DELTA_C), b.real(names::DELTA_C));
        assert_ne!(d0.to_bits(), d1.to_bits());
        let st0 = a.get_state();
        a.set_ok(names::KP_MANUAL, 2.0 * kp0);
        assert_eq!(a.real(names::DELTA_C).to_bits(), d1.to_bits());
        assert_eq!(a.step(0.0, 0.01), lv_fmu_tests::glue::OK);
        assert_eq!(b.step(0.0, 0.01), lv_fmu_tests::glue::OK);
        assert_eq!(a.all_reals(), b.all_reals());
        for _ in 0..2 {
            assert_eq!(a.set(names::KAPPA_SAMPLED_MANUAL_1, 0.0), ERROR);
            a.assert_error(&["kappa_sampled_manual_1", "kappa_sampled_manual_1 > 0"]);
            assert_eq!(a.all_reals(), b.all_reals());
        }
        let st1 = a.get_state();
        let bytes1 = a.serialize(st1);
        // Restored values are read back as stored; an input set again recomputes from them.
        assert_eq!(a.set_state(st0), lv_fmu_tests::glue::OK);
        assert_eq!(a.real(names::KP_MANUAL), kp0);
        assert_eq!(a.real(names::DELTA_C).to_bits(), d0.to_bits());
        a.set_ok(names::THETA, 0.03);
        assert_eq!(a.real(names::DELTA_C).to_bits(), d0.to_bits());
        let st2 = a.deserialize(&bytes1);
        assert_eq!(a.set_state(st2), lv_fmu_tests::glue::OK);
        assert_eq!(a.all_reals(), b.all_reals());
        a.set_ok(names::THETA, 0.02);
        b.set_ok(names::THETA, 0.02);
        assert_eq!((a.step(0.01, 0.01), b.step(0.01, 0.01)), (lv_fmu_tests::glue::OK, lv_fmu_tests::glue::OK));
        assert_eq!(a.all_reals(), b.all_reals());
        for st in [st0, st1, st2] {
            a.free_state(st);
        }
    }

    /// The braking set's partials (gain_set 3) against central differences of [`evaluate`], inside
    /// its limit (Δ near v*_b) at attitude errors from 1e-3 rad to 3 rad, and 0 where it limits.
    #[test]
    fn braking_partials_match_central_differences() {
        let d = &defaults().designed;
        let accel = brake_accel_of(&d.sampled);
        let mut kappa = [0.0; 10];
        kappa[0] = d.sampled.kappa_1;
        let law = Law {
            law: BacksteppingLaw { kp: d.kp, kd: d.kd, kappa, delta_max: defaults().delta_max },
            gain_set: 3,
            limit: false,
            brake: Some(accel),
        };
        let l = &law.law;
        let mut n = 0;
        for (theta, q, off, theta_c) in [
            (0.001, 0.0, 0.001, 0.0),
            (0.3, -0.02, -0.002, 0.25),
            (-1.0, 0.3, 0.003, 0.2),
            (3.0, -0.5, 0.0, -0.1),
            (0.7, -0.05, -0.004, 0.2),
        ] {
            let e: f64 = theta - theta_c;
            let delta = l.v_star_braking(e, q, accel) + off;
            let i = Inputs { theta, q, delta, theta_c };
            let p = partials(l, 3, false, Some(accel), &i);
            let h = 1e-6;
            let at = |k: usize, x: f64| {
                let mut u = [theta, q, delta, theta_c];
                u[k] += x;
                evaluate(&law, &Inputs { theta: u[0], q: u[1], delta: u[2], theta_c: u[3] })
                    .unwrap_or((f64::NAN, f64::NAN))
            };
            for k in 0..4 {
                let (a, b) = (at(k, h), at(k, -h));
                let fd = [(a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h)];
                for (row, (pr, y)) in p.iter().zip(fd).enumerate() {
                    let x = pr[k];
                    assert!((x - y).abs() <= 1e-6 * (1.0 + y.abs()), "row {row} col {k} at {i:?}: {x} vs {y}");
                    n += 1;
                }
            }
        }
        assert_eq!(n, 40);
        // Where the limit acts the Δc row is 0 (and Δc is ±Δ̄).
        let i = Inputs { theta: 2.0, q: 0.0, delta: 0.0, theta_c: 0.0 };
        assert_eq!(partials(l, 3, false, Some(accel), &i)[0], [0.0; 4]);
        assert_eq!(evaluate(&law, &i).map(|r| r.0).ok(), Some(-l.delta_max));
    }
}
