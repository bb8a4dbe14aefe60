//! The robust backstepping autopilot's command, design box and manual gains: declared here
//! once, used by `lv_backstepping` and by the closed loop `lv_pitch_loop` (same names, value
//! references, units, ranges, rules; defaults: the paper's box and the case study's gains,
//! [`case_study`]). What legitimately differs between the two is an argument: the domain of the
//! box ([`BoxDomain`]: the sampled design's, checked at initialization, or > 0), and whether the
//! manual gains are tunable (`lv_backstepping`: no design runs with gains = 1) or fixed
//! (`lv_pitch_loop`: the gains in effect are set at initialization).

use lv_fmu_core::variables::inputs::{input, Input};
use lv_fmu_core::variables::parameters::{fixed, Parameter};
use lv_fmu_core::variables::Shared;
use lv_model_description::{Array, Variability};
use lv_reference::case_study::Gains;
use lv_reference::design::pd::PdSpecs;
use lv_reference::design::sampled::{G_DOMAIN, TAU_A_DOMAIN};
use lv_reference::design::Variant;
use std::sync::OnceLock;

/// The case study's gains (variant paper; built once): kp = 0.43, kd = 0.99, the paper's κ1..κ10
/// on the printed box, the sampled set at 10 ms. The defaults of the box and the manual gains.
pub fn case_study() -> &'static Gains {
    static G: OnceLock<Gains> = OnceLock::new();
    G.get_or_init(|| Gains::case_study(Variant::Paper))
}

/// What an FMU accepts for the design box `G_min`, `G_max`, `tau_a_min`, `tau_a_max`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoxDomain {
    /// `lv_backstepping`: the domain of the sampled design (G in [`G_DOMAIN`], τa in
    /// [`TAU_A_DOMAIN`]), checked by the design at initialization (no rule in the table).
    Sampled,
    /// `lv_pitch_loop` (continuous-time design only): > 0, a rule of the table.
    Positive,
}

impl BoxDomain {
    /// The allowed range as the description words it.
    fn allowed(self, domain: lv_reference::params::Interval) -> String {
        match self {
            BoxDomain::Sampled => format!("in [{}, {}]", domain.lo, domain.hi),
            BoxDomain::Positive => "> 0".to_string(),
        }
    }

    fn declare(self, def: lv_model_description::VarDef, expected: &'static str) -> Shared<Parameter> {
        Shared::new(match self {
            BoxDomain::Sampled => def,
            BoxDomain::Positive => def.check(|x| x > 0.0, expected),
        })
    }
}

pub fn theta_c(name: &'static str, vr: u32) -> Shared<Input> {
    Shared::new(input(name, vr, 0.0, "Commanded pitch angle Θc (Θ̃ = Θ − Θc)").unit("rad").display("deg"))
}

#[allow(non_snake_case)]
pub fn G_min(name: &'static str, vr: u32, domain: BoxDomain) -> Shared<Parameter> {
    let d = format!(
        "Smallest control effectiveness G = lc·Tc/I of the design box, s⁻², {}, ≤ G_max (gains = 0 designs the \
         gains for the box: Eq 59, the κ synthesis); default: the paper's 1.13",
        domain.allowed(G_DOMAIN)
    );
    domain.declare(fixed(name, vr, case_study().kappa.inputs.g.lo, d).unit("1/s2").min(0.0), "{name} > 0 1/s2")
}

#[allow(non_snake_case)]
pub fn G_max(name: &'static str, vr: u32, domain: BoxDomain) -> Shared<Parameter> {
    let d =
        format!("Largest G of the design box, s⁻², {}, ≥ G_min; default: the paper's 4.05", domain.allowed(G_DOMAIN));
    domain.declare(fixed(name, vr, case_study().kappa.inputs.g.hi, d).unit("1/s2").min(0.0), "{name} > 0 1/s2")
}

pub fn tau_a_min(name: &'static str, vr: u32, domain: BoxDomain) -> Shared<Parameter> {
    let d = format!(
        "Smallest actuator time constant τa of the design box, s, {}, ≤ tau_a_max; default: the paper's 2.25 s",
        domain.allowed(TAU_A_DOMAIN)
    );
    domain.declare(fixed(name, vr, case_study().kappa.inputs.tau_a.lo, d).unit("s").min(0.0), "{name} > 0 s")
}

pub fn tau_a_max(name: &'static str, vr: u32, domain: BoxDomain) -> Shared<Parameter> {
    let d = format!(
        "Largest actuator time constant τa of the design box, s, {}, ≥ tau_a_min; default: the paper's 2.75 s",
        domain.allowed(TAU_A_DOMAIN)
    );
    domain.declare(fixed(name, vr, case_study().kappa.inputs.tau_a.hi, d).unit("s").min(0.0), "{name} > 0 s")
}

pub fn zeta_min(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(
        fixed(
            name,
            vr,
            PdSpecs::case_study().zeta_min,
            "Specification of Eq 59: minimum damping ratio ζ̲ > 0; default 0.8",
        )
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0"),
    )
}

pub fn omega_min(name: &'static str, vr: u32) -> Shared<Parameter> {
    Shared::new(
        fixed(
            name,
            vr,
            PdSpecs::case_study().omega_min,
            "Specification of Eq 59: minimum natural frequency ω̲n > 0, rad/s; default 0.7",
        )
        .unit("rad/s")
        .min(0.0)
        .check(|x| x > 0.0, "{name} > 0 rad/s"),
    )
}

/// `kp` taken as given when gains = 1; `variability`: tunable in `lv_backstepping`, fixed in
/// `lv_pitch_loop`.
pub fn kp_manual(name: &'static str, vr: u32, variability: Variability) -> Shared<Parameter> {
    let kp = case_study().pd.kp;
    Shared::new(
        fixed(name, vr, kp, format!("kp taken as given when gains = 1, > 0; default: the paper's {kp}"))
            .variability(variability)
            .min(0.0)
            .check(|x| x > 0.0, "{name} > 0"),
    )
}

/// `kd` taken as given when gains = 1 (as [`kp_manual`]).
pub fn kd_manual(name: &'static str, vr: u32, variability: Variability) -> Shared<Parameter> {
    let kd = case_study().pd.kd;
    Shared::new(
        fixed(name, vr, kd, format!("kd taken as given when gains = 1, > 0 s; default: the paper's {kd}"))
            .variability(variability)
            .min(0.0)
            .unit("s")
            .check(|x| x > 0.0, "{name} > 0 s"),
    )
}

/// The FMI 3.0 array `kappa_manual` of the manual gains `kappa_manual_1..kappa_manual_10`
/// (FMI 2.0 keeps the scalars): declared here with them.
pub const KAPPA_MANUAL: Array = Array {
    name: "kappa_manual",
    len: 10,
    description: "κ1..κ10 of Eq 54 taken as given when gains = 1 (manual), each ≥ 0 (FMI 2.0: kappa_manual_1..\
                  kappa_manual_10); default: the paper's (case study) κ1..κ10",
};

/// The FMI 3.0 array `kappa` of the κ in effect, the calculated parameters `kappa_1..kappa_10`
/// of `lv_backstepping` and `lv_pitch_loop` (FMI 2.0 keeps the scalars): their entries are
/// `.element_of(KAPPA, i - 1)`.
pub const KAPPA: Array = Array {
    name: "kappa",
    len: 10,
    description: "κ1..κ10 of Eq 54 in effect (FMI 2.0: kappa_1..kappa_10): kappa_manual (gains = 1) or the κ \
                  synthesis of section 4.3 / Appendices A-D, variant paper, on the box and the designed kp, kd \
                  (gains = 0)",
};

/// κi of Eq 54 taken as given when gains = 1 (as [`kp_manual`]); element i − 1 of
/// [`KAPPA_MANUAL`] in FMI 3.0.
fn kappa_manual(i: usize, name: &'static str, vr: u32, variability: Variability) -> Shared<Parameter> {
    let k = case_study().kappa.kappa[i - 1];
    let d = format!(
        "κ{i} of Eq 54 taken as given when gains = 1 (manual), ≥ 0; default: the paper's (case study) κ{i} = {k:.6e}"
    );
    Shared::new(
        fixed(name, vr, k, d)
            .variability(variability)
            .min(0.0)
            .check(|x| x >= 0.0, "{name} >= 0")
            .element_of(KAPPA_MANUAL, i as u32 - 1),
    )
}

macro_rules! kappa_manual {
    ($($f:ident = $i:literal),*) => {$(
        #[doc = concat!("κ", $i, " of Eq 54 taken as given when gains = 1 (as [`kp_manual`]).")]
        pub fn $f(name: &'static str, vr: u32, variability: Variability) -> Shared<Parameter> {
            kappa_manual($i, name, vr, variability)
        }
    )*};
}

kappa_manual!(
    kappa_manual_1 = 1,
    kappa_manual_2 = 2,
    kappa_manual_3 = 3,
    kappa_manual_4 = 4,
    kappa_manual_5 = 5,
    kappa_manual_6 = 6,
    kappa_manual_7 = 7,
    kappa_manual_8 = 8,
    kappa_manual_9 = 9,
    kappa_manual_10 = 10
);
