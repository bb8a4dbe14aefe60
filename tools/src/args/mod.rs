//! Command-line values: clap [`ValueEnum`]s over the libraries' enums (their spellings are the
//! enums' own `name()`s, so the CLI and the reports cannot drift apart), the box and FMI version
//! options; the commands' arguments in [`run`] (simulate, case study) and [`studies`] (Monte
//! Carlo, gain study, certify), each converted into its library's plain configuration here:
//! the clap types stop at the command line.

pub mod run;
pub mod studies;

pub use run::{CaseStudyArgs, SimulateArgs, SspSimArgs};
pub use studies::{CertifyArgs, GainStudyArgs, MonteCarloArgs};

use clap::builder::PossibleValue;
use clap::{Args, ValueEnum};
use lv_cosim::fmi_version::FmiVersion;
use lv_cosim::ssp::run::{Clock, Scheme};
use lv_studies::monte_carlo::{GainChoice, Metric, SampleSet};
use lv_studies::Engine;
use std::path::PathBuf;

use lv_reference::case_study::GainSet;
use lv_reference::design::backstepping::Variant;
use lv_reference::design::{DesignBox, PdSpecs};
use lv_reference::params::{Interval, VehicleData};
use lv_reference::scenario::{AutopilotKind, Figure};

/// A newtype over a library enum with `ALL` and `name()` (and `help()`, with `help`), as a
/// clap value: the enum of the library stays free of clap.
macro_rules! value_enum {
    ($(#[$doc:meta])* $arg:ident($inner:ty), $all:expr) => {
        value_enum!(@ $(#[$doc])* $arg($inner), $all, |v: $inner| PossibleValue::new(v.name()));
    };
    ($(#[$doc:meta])* $arg:ident($inner:ty), $all:expr, help) => {
        value_enum!(@ $(#[$doc])* $arg($inner), $all, |v: $inner| PossibleValue::new(v.name()).help(v.help()));
    };
    (@ $(#[$doc:meta])* $arg:ident($inner:ty), $all:expr, $value:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub struct $arg(pub $inner);

        impl $arg {
            const VARIANTS: [Self; $all.len()] = {
                let mut v = [Self($all[0]); $all.len()];
                let mut i = 0;
                while i < v.len() {
                    v[i] = Self($all[i]);
                    i += 1;
                }
                v
            };
        }

        impl ValueEnum for $arg {
            fn value_variants<'a>() -> &'a [Self] {
                &Self::VARIANTS
            }
            fn to_possible_value(&self) -> Option<PossibleValue> {
                Some($value(self.0))
            }
        }
    };
}

value_enum!(
    /// `--variant`: as-printed, paper, paper-squared, paper-printed-rho, gmax-cstar, corrected.
    VariantArg(Variant),
    Variant::ALL
);
value_enum!(
    /// `--autopilot`: pd, backstepping, adaptive-pd.
    AutopilotArg(AutopilotKind),
    AutopilotKind::ALL
);
value_enum!(
    /// `--gain-set`: paper, sampled, scheduled.
    GainSetArg(GainSet),
    GainSet::ALL
);
value_enum!(
    /// `--scenario`: fig2 … fig10.
    FigureArg(Figure),
    Figure::ALL
);
value_enum!(
    /// `--set` of `lvfmu monte-carlo`: I1, I2, I3, I4.
    SetArg(SampleSet),
    SampleSet::ALL,
    help
);
value_enum!(
    /// `--gains` of `lvfmu monte-carlo`: paper, sampled, scheduled, box.
    GainsArg(GainChoice),
    GainChoice::ALL,
    help
);
value_enum!(
    /// `--worst-search` of `lvfmu monte-carlo`: the metric maximized.
    MetricArg(Metric),
    Metric::ALL,
    help
);
value_enum!(
    /// `--scheme` of `lvfmu simulate --ssp`.
    SchemeArg(Scheme),
    Scheme::ALL,
    help
);
value_enum!(
    /// `--clock` of `lvfmu simulate --ssp`.
    ClockArg(Clock),
    Clock::ALL,
    help
);

/// `--box G_min,G_max,tau_a_min,tau_a_max`: the G interval (s⁻²) and the τa interval (s) a
/// design is made for. Parsed here (four finite numbers); the ranges are checked by
/// [`DesignBox::validate`], which names the parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxSpec {
    pub g: Interval,
    pub tau_a: Interval,
}

impl std::str::FromStr for BoxSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        const NAMES: [&str; 4] = ["G_min", "G_max", "tau_a_min", "tau_a_max"];
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 4 {
            return Err(format!(
                "expected four comma-separated numbers G_min,G_max,tau_a_min,tau_a_max (s^-2, s^-2, s, s), got {} in `{s}`",
                parts.len()
            ));
        }
        let mut v = [0.0; 4];
        for ((x, p), name) in v.iter_mut().zip(&parts).zip(NAMES) {
            *x = match p.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => return Err(format!("{name} = `{p}`: expected a finite number")),
            };
        }
        Ok(Self { g: Interval::new(v[0], v[1]), tau_a: Interval::new(v[2], v[3]) })
    }
}

/// The design box options shared by `design` and `simulate`.
#[derive(Debug, Clone, Args)]
pub struct BoxArgs {
    /// Design for this box instead of the case study's: `G_min,G_max,tau_a_min,tau_a_max`
    /// (s^-2, s^-2, s, s), e.g. `--box 1.5,3.5,0.05,0.15`. Eq 59 on G_min (not rounded), κ1..κ10
    /// of Appendices A-D on the box, the sampled-loop set for the box and the step.
    #[arg(long = "box", value_name = "G_MIN,G_MAX,TAU_A_MIN,TAU_A_MAX", allow_hyphen_values = true)]
    pub design_box: Option<BoxSpec>,
    /// With --box: deflection limit Δ̄ of the design, rad, 0 < D < pi/2 (default: the case
    /// study's 10 deg = 0.17453 rad).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    pub delta_max: Option<f64>,
    /// With --box: minimum damping ratio of Eq 59 (default 0.8).
    #[arg(long, value_name = "ZETA", allow_hyphen_values = true)]
    pub zeta_min: Option<f64>,
    /// With --box: minimum natural frequency of Eq 59, rad/s (default 0.7).
    #[arg(long, value_name = "OMEGA", allow_hyphen_values = true)]
    pub omega_min: Option<f64>,
    /// With --box: largest attitude error |Θ − Θc| the step is certified from, rad,
    /// 0 < X <= 2 pi (default 190 deg = 3.3161 rad, lv_backstepping's theta_err_max).
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub theta_err_max: Option<f64>,
}

impl BoxArgs {
    /// The box, if --box was given (not yet validated); the other options need --box.
    pub fn design_box(&self) -> anyhow::Result<Option<DesignBox>> {
        let Some(b) = self.design_box else {
            anyhow::ensure!(
                self.delta_max.is_none()
                    && self.zeta_min.is_none()
                    && self.omega_min.is_none()
                    && self.theta_err_max.is_none(),
                "--delta-max, --zeta-min, --omega-min and --theta-err-max need --box"
            );
            return Ok(None);
        };
        let specs = PdSpecs::case_study();
        Ok(Some(DesignBox {
            g: b.g,
            tau_a: b.tau_a,
            delta_max: self.delta_max.unwrap_or(VehicleData::case_study().delta_max),
            specs: PdSpecs {
                zeta_min: self.zeta_min.unwrap_or(specs.zeta_min),
                omega_min: self.omega_min.unwrap_or(specs.omega_min),
            },
            theta_err_max: self.theta_err_max.unwrap_or(lv_reference::design::held_check::THETA_ERR_DEFAULT),
        }))
    }
}

value_enum!(
    /// `--engine` of `lvfmu simulate`, `lvfmu case-study` and `lvfmu monte-carlo`.
    EngineArg(Engine),
    Engine::ALL,
    help
);

pub use lv_package::fmu_build::fmu_dir_or_default as fmu_dir_for;

/// `--fmu-dir`, or `<workspace>/target/fmu` (the FMI 2.0 FMUs).
pub fn fmu_dir_or_default(dir: Option<PathBuf>) -> anyhow::Result<PathBuf> {
    fmu_dir_for(dir, FmiVersion::V2)
}

/// `--fmi-version 2|3` of the commands that run FMUs: which FMUs (target/fmu or target/fmu3)
/// the masters import.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FmiVersionArg(pub FmiVersion);

impl std::str::FromStr for FmiVersionArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.parse().map(FmiVersionArg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse<T: ValueEnum>(s: &str) -> T {
        match T::from_str(s, false) {
            Ok(v) => v,
            Err(e) => panic!("`{s}` refused: {e}"),
        }
    }

    /// The spellings the command line has always accepted.
    #[test]
    fn command_line_spellings() {
        assert_eq!(parse::<VariantArg>("as-printed").0, Variant::AsPrinted);
        assert_eq!(parse::<VariantArg>("paper").0, Variant::Paper);
        assert_eq!(parse::<VariantArg>("corrected").0, Variant::Corrected);
        assert_eq!(parse::<AutopilotArg>("pd").0, AutopilotKind::Pd);
        assert_eq!(parse::<AutopilotArg>("backstepping").0, AutopilotKind::Backstepping);
        assert_eq!(parse::<AutopilotArg>("adaptive-pd").0, AutopilotKind::AdaptivePd);
        assert_eq!(parse::<GainSetArg>("paper").0, GainSet::Paper);
        assert_eq!(parse::<GainSetArg>("sampled").0, GainSet::Sampled);
        assert_eq!(parse::<GainSetArg>("scheduled").0, GainSet::Scheduled);
        assert_eq!(parse::<EngineArg>("fmu").0, Engine::Fmu);
        assert_eq!(parse::<EngineArg>("reference").0, Engine::Reference);
        assert_eq!(parse::<EngineArg>("fmu-me").0, Engine::FmuMe);
        assert!(EngineArg::from_str("me", false).is_err());
        assert_eq!(parse::<SetArg>("I3").0, SampleSet::I3);
        assert_eq!(parse::<MetricArg>("max-abs-delta").0, Metric::MaxAbsDelta);
        assert_eq!(parse::<GainsArg>("box").0, GainChoice::Box);
        assert_eq!(parse::<SchemeArg>("gauss-seidel").0, Scheme::GaussSeidel);
        assert_eq!(parse::<ClockArg>("ns").0, Clock::Ns);
        for (n, f) in (2..=10).zip(Figure::ALL) {
            assert_eq!(parse::<FigureArg>(&format!("fig{n}")).0, f);
        }
        assert_eq!(parse::<VariantArg>("gmax-cstar").0, Variant::GmaxCstar);
        assert!(VariantArg::from_str("printed", false).is_err());
        assert!(FigureArg::from_str("fig11", false).is_err());
    }
}

#[cfg(test)]
mod box_tests {
    use super::BoxSpec;

    #[test]
    fn box_spec_parses_four_numbers_and_names_the_bad_one() {
        let b: BoxSpec = match "1.5, 3.5,0.05,0.15".parse() {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        };
        assert_eq!((b.g.lo, b.g.hi, b.tau_a.lo, b.tau_a.hi), (1.5, 3.5, 0.05, 0.15));
        let e = "1,2,3".parse::<BoxSpec>().err().unwrap_or_default();
        assert!(e.contains("four comma-separated numbers"), "{e}");
        let e = "1,2,x,3".parse::<BoxSpec>().err().unwrap_or_default();
        assert!(e.contains("tau_a_min = `x`"), "{e}");
        let e = "1,inf,2,3".parse::<BoxSpec>().err().unwrap_or_default();
        assert!(e.contains("G_max"), "{e}");
    }
}
