//! The arguments of the studies: `lvfmu monte-carlo`, `lvfmu gain-study`, `lvfmu certify`, each
//! with `config()`, its library's plain configuration.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

use lv_cosim::fmi_version::FmiVersion;
use lv_reference::case_study::GainSet;
use lv_reference::params::VehicleData;
use lv_reference::scenario::AutopilotKind;
use lv_studies::certify::Limits;
use lv_studies::monte_carlo::Shard;
use lv_studies::{certify, gain_study, monte_carlo, Engine};

use super::{fmu_dir_for, AutopilotArg, BoxArgs, BoxSpec, EngineArg, FmiVersionArg, GainsArg, MetricArg, SetArg};

/// `lvfmu monte-carlo`.
#[derive(Debug, Clone, Args)]
pub struct MonteCarloArgs {
    /// Sample set: I1, I2 (PD), I3, I4 (backstepping).
    #[arg(long, ignore_case = true)]
    pub set: SetArg,
    /// Number of samples (the whole run; with --shard, this shard's part of it).
    #[arg(long, default_value_t = 1000)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Autopilot (default: the set's own — I1, I2 pd; I3, I4 backstepping).
    #[arg(long)]
    pub autopilot: Option<AutopilotArg>,
    /// Engine: reference (default: lv-reference's integrators), fmu (the packaged FMUs as
    /// Co-Simulation FMUs, Gauss-Seidel master, communication step --step), or fmu-me (the
    /// packaged FMUs as separate Model Exchange FMUs, states stacked, lv-reference's Radau IIA at
    /// the reference engine's tolerances, Jacobian from their directional derivatives (finite
    /// differences with lv_pd, which has none): the continuous loop, so the paper's κ fly through the FMUs; every autopilot, except
    /// backstepping on I1, I2 where τa = 0 makes an algebraic loop). Engines fmu and fmu-me keep
    /// one loaded FMU pair per worker thread, reset (fmi2Reset) between samples.
    #[arg(long, default_value = "reference")]
    pub engine: EngineArg,
    /// Gains: paper (default on the reference engine and on fmu-me), default (on fmu with backstepping,
    /// the default there: the FMU as dropped in, its own design on its default box with its default
    /// gain set, the braking set), sampled (gain_set 0; the default on fmu for pd and adaptive-pd),
    /// scheduled (gain_set 2), braking (gain_set 3 on the case study's gains), or box (designed on
    /// --box; on fmu-me flown as manual gains, as on the reference engine).
    #[arg(long)]
    pub gains: Option<GainsArg>,
    /// The box of --gains box.
    #[command(flatten)]
    pub design_box: BoxArgs,
    /// Communication step, s: engine fmu (default 0.01), or on the reference engine the sampled
    /// loop at this step (default: the continuous loop). Not with fmu-me (continuous).
    #[arg(long, value_name = "H")]
    pub step: Option<f64>,
    /// Interval of the recorded rows, s (the metrics are extremes over every step, whatever it is).
    #[arg(long, default_value_t = 0.05)]
    pub output_step: f64,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Run only the samples i with i mod K = k (0 <= k < K), for a cluster (python/lvfmu_dask).
    #[arg(long, value_name = "k/K")]
    pub shard: Option<Shard>,
    /// Engines fmu, fmu-me: directory of the .fmu files (default: <workspace>/target/fmu, or
    /// target/fmu3 with --fmi-version 3).
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Engines fmu, fmu-me: the FMI version of the FMUs (2 or 3; the numbers are the same).
    #[arg(long, value_name = "2|3", default_value = "2")]
    pub fmi_version: FmiVersionArg,
    /// Do not simulate: recompute summary.json and the figures from DIR/runs.csv (e.g. after
    /// merging shards).
    #[arg(long)]
    pub summarize_only: bool,
    /// Do not simulate the set: from the worst samples of DIR/runs.csv, a bounded Nelder-Mead over
    /// the box for the largest value of this metric; the worst point is run again with the other
    /// engines (fmu-me ↔ the reference's continuous loop on the same gains and integrator; fmu ↔
    /// the reference's sampled loop). Writes DIR/worst_search.json.
    #[arg(long, value_name = "METRIC")]
    pub worst_search: Option<MetricArg>,
    /// --worst-search: how many worst samples to start from.
    #[arg(long, default_value_t = 3)]
    pub search_starts: usize,
    /// --worst-search: evaluations per start.
    #[arg(long, default_value_t = 80)]
    pub search_evals: usize,
    /// Integrate the pitch loop in w = Δ − v*(z) (lv_reference::sim::simulate_pitch_w): the
    /// default wherever it applies — reference engine, continuous loop, backstepping, I1 or I3
    /// (constant command) —, so this flag only asserts that it applies.
    #[arg(long, conflicts_with = "delta_form")]
    pub w_form: bool,
    /// Reference engine, continuous loop, backstepping on I1 or I3: the full Δ-form closed loop
    /// (the check of the w form: same verdicts and settling times on I3, 6-30 times slower)
    /// instead of the default w form.
    #[arg(long)]
    pub delta_form: bool,
    /// No PNG figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Output directory: runs.csv, summary.json, figures/*.png.
    #[arg(long)]
    pub out: PathBuf,
}

impl MonteCarloArgs {
    /// The plain configuration (the clap types stop here): the box checked for its options,
    /// the FMU directory resolved for the FMI version.
    pub fn config(self) -> anyhow::Result<monte_carlo::Config> {
        // The reference engine's set needs no FMUs: a missing default is an error only where they run.
        let fmu_dir = fmu_dir_for(self.fmu_dir, self.fmi_version.0);
        let needs_fmus = self.engine.0 != Engine::Reference || self.worst_search.is_some();
        let fmu_dir = if needs_fmus { Some(fmu_dir?) } else { fmu_dir.ok() };
        Ok(monte_carlo::Config {
            set: self.set.0,
            samples: self.samples,
            seed: self.seed,
            autopilot: self.autopilot.map(|a| a.0),
            engine: self.engine.0,
            gains: self.gains.map(|g| g.0),
            design_box: self.design_box.design_box()?,
            step: self.step,
            output_step: self.output_step,
            threads: self.threads,
            shard: self.shard,
            fmu_dir,
            summarize_only: self.summarize_only,
            worst_search: self.worst_search.map(|m| m.0),
            search_starts: self.search_starts,
            search_evals: self.search_evals,
            w_form: self.w_form,
            delta_form: self.delta_form,
            no_plots: self.no_plots,
            out: self.out,
        })
    }
}

/// `lvfmu gain-study`.
#[derive(Debug, Clone, Args)]
pub struct GainStudyArgs {
    /// Sample sets, comma-separated: I3 (Fig 6, constant G, 60 s), I4 (Fig 7, Eq 56 and the pitch
    /// program, 575 s).
    #[arg(long, value_delimiter = ',', default_value = "I3,I4")]
    pub sets: Vec<String>,
    /// Samples per set (the case study's: sample i = fig6-s<i> / fig7-s<i> with the same seed).
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Loops, comma-separated, s: 0 = continuous time (Radau IIA), h > 0 = Δc sampled and held
    /// over h (1e-5 <= h <= 0.5).
    #[arg(long, value_delimiter = ',', default_value = "0,1e-4,1e-3,1e-2,5e-2", allow_hyphen_values = true)]
    pub steps: Vec<f64>,
    /// Gain families, comma-separated: scaled (κ = s·κ_paper), linear (κ(y) = κ1·y).
    #[arg(long, value_delimiter = ',', default_value = "scaled,linear")]
    pub forms: Vec<String>,
    /// Bisection stops when the failing and the passing gain are within this ratio (> 1).
    #[arg(long, default_value_t = 1.05)]
    pub ratio: f64,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Output directory: gain_study.json, report.md, figures/stable_region.png.
    #[arg(long)]
    pub out: PathBuf,
}

impl GainStudyArgs {
    /// The plain configuration.
    pub fn config(self) -> gain_study::Config {
        gain_study::Config {
            sets: self.sets,
            samples: self.samples,
            seed: self.seed,
            steps: self.steps,
            forms: self.forms,
            ratio: self.ratio,
            threads: self.threads,
            out: self.out,
        }
    }
}

/// `--autopilot` of `lvfmu certify`: the autopilots with a box design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CertifyAutopilotArg {
    Backstepping,
    Pd,
}

/// `--gain-set` of `lvfmu certify`: the sampled sets (the paper's κ need continuous time).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum CertifyGainSetArg {
    /// The memory-less set κ(y) = κ1·y (lv_backstepping gain_set = 0).
    Sampled,
    /// The scheduled set Δc = −κ1·(Δ − v*(z)) (gain_set = 2).
    Scheduled,
    /// The lag-aware braking set (gain_set = 3, lv_backstepping's default).
    Braking,
}

/// `lvfmu certify`.
#[derive(Debug, Clone, Args)]
pub struct CertifyArgs {
    /// The vehicle's box: `G_min,G_max,tau_a_min,tau_a_max` (s^-2, s^-2, s, s), e.g.
    /// `--box 1.13,4.05,2.25,2.75` (the paper's).
    #[arg(long = "box", value_name = "G_MIN,G_MAX,TAU_A_MIN,TAU_A_MAX", allow_hyphen_values = true)]
    pub design_box: BoxSpec,
    /// Communication step of the co-simulation the gains are designed and certified for, s.
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    pub step: f64,
    /// Deflection limit Δ̄, rad, 0 < D < pi/2 (default: the case study's 10 deg = 0.17453 rad).
    #[arg(long, value_name = "D", allow_hyphen_values = true)]
    pub delta_max: Option<f64>,
    /// Largest initial attitude error |Θ0 − Θc(0)| sampled (and passed to lv_backstepping's
    /// `theta_err_max`), rad, 0 < X <= 2 pi (default 190 deg = 3.31613 rad: the case study's I4).
    #[arg(long, value_name = "X", allow_hyphen_values = true)]
    pub theta_err_max: Option<f64>,
    #[arg(long, value_enum, default_value = "backstepping")]
    pub autopilot: CertifyAutopilotArg,
    /// Backstepping gain set (default: braking, lv_backstepping's default: |Δc| <= Δ̄ by
    /// construction, smooth with Δc one step late, brakes in time).
    #[arg(long, value_enum)]
    pub gain_set: Option<CertifyGainSetArg>,
    /// Manual gains (experts): lv_backstepping `gains` = 1 with `kappa_sampled_manual_1` = K > 0,
    /// kp and kd from the box design.
    #[arg(long = "kappa-1", value_name = "K", allow_hyphen_values = true)]
    pub kappa_1: Option<f64>,
    /// Monte Carlo samples per command (constant command and pitch program).
    #[arg(long, default_value_t = 10_000)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worst-case search: starts per command and metric (the worst runs of that metric).
    #[arg(long, default_value_t = certify::SEARCH_STARTS_DEFAULT)]
    pub search_starts: usize,
    /// Worst-case search: Nelder-Mead evaluations per start.
    #[arg(long, default_value_t = certify::SEARCH_EVALS_DEFAULT)]
    pub search_evals: usize,
    /// Worker threads (default: every core).
    #[arg(long, value_name = "T")]
    pub threads: Option<usize>,
    /// Directory of the .fmu files (default: <workspace>/target/fmu).
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// R5: overshoot past Θc beyond s0 (the excursion full braking at G_min, tau_a_max cannot
    /// avoid from the run's initial state), deg, 0 <= x <= 360.
    #[arg(long, value_name = "DEG", default_value_t = Limits::default().overshoot_max_deg, allow_hyphen_values = true)]
    pub overshoot_max: f64,
    /// R6: the last exit from the 0.5 deg band, s, 0 <= x <= 575 (both commands).
    #[arg(long, value_name = "S", default_value_t = Limits::default().settling_max_s, allow_hyphen_values = true)]
    pub settling_max: f64,
    /// R7: total variation of clip(Δc) over a run, in units of Δ̄ (8 = two braking turns of 4Δ̄:
    /// one re-brake allowed), plus the program's tracking allowance.
    #[arg(long, value_name = "K", default_value_t = Limits::default().activity_max, allow_hyphen_values = true)]
    pub activity_max: f64,
    /// R7: total variation of clip(Δc) after settling (inside the 0.5 deg band), in units of Δ̄.
    #[arg(long, value_name = "K", default_value_t = Limits::default().activity_settled_max, allow_hyphen_values = true)]
    pub activity_settled_max: f64,
    /// R7: reversals of clip(Δc) over a run (dead band 1e-6 rad) beyond the held loop's linear
    /// tail (4 = two braking turns of 2).
    #[arg(long, value_name = "N", default_value_t = Limits::default().reversals_max as i64, allow_hyphen_values = true)]
    pub reversals_max: i64,
    /// R7: reversals after settling beyond the linear tail.
    #[arg(
        long,
        value_name = "N",
        default_value_t = Limits::default().reversals_settled_max as i64,
        allow_hyphen_values = true
    )]
    pub reversals_settled_max: i64,
    /// R8: gain margin min(up, down) of the held loop broken at Δc, dB, 0 <= x <= 60.
    #[arg(long, value_name = "DB", default_value_t = Limits::default().gain_margin_min_db, allow_hyphen_values = true)]
    pub gain_margin_min: f64,
    /// R8: phase margin, deg, 0 <= x <= 180.
    #[arg(long, value_name = "DEG", default_value_t = Limits::default().phase_margin_min_deg, allow_hyphen_values = true)]
    pub phase_margin_min: f64,
    /// R8: delay margin, communication steps (1: Δc one step late, libcosim and Ecos).
    #[arg(long, value_name = "STEPS", default_value_t = Limits::default().delay_margin_min_steps, allow_hyphen_values = true)]
    pub delay_margin_min: f64,
    /// Add the `proof` section: P1 Schur stability (in step and one step late, a proven spectral
    /// radius bound), P2 gain margin ±6 dB and delay margin >= one step, P3 the deflection lemma,
    /// proved over the continuum of the box at this step in interval arithmetic (not the phase
    /// margin, time-varying G(t) or the nonlinear loop); exit 3 names what is not proved.
    #[arg(long)]
    pub prove: bool,
    /// Output directory: runs.csv, activity.csv, certificate.json, certificate.md, figures/*.png.
    #[arg(long, default_value = "out/certify")]
    pub out: PathBuf,
}

impl CertifyArgs {
    /// The bounds of R5-R9 (checked by `Limits::validate`; a negative count refused here, naming
    /// the flag).
    pub fn limits(&self) -> anyhow::Result<Limits> {
        let count = |flag: &str, n: i64| -> anyhow::Result<usize> {
            usize::try_from(n)
                .ok()
                .filter(|n| *n <= 1_000_000)
                .ok_or_else(|| anyhow::anyhow!("{flag} {n}: expected 0 <= n <= 1000000 reversals"))
        };
        Ok(Limits {
            overshoot_max_deg: self.overshoot_max,
            settling_max_s: self.settling_max,
            activity_max: self.activity_max,
            activity_settled_max: self.activity_settled_max,
            reversals_max: count("--reversals-max", self.reversals_max)?,
            reversals_settled_max: count("--reversals-settled-max", self.reversals_settled_max)?,
            gain_margin_min_db: self.gain_margin_min,
            phase_margin_min_deg: self.phase_margin_min,
            delay_margin_min_steps: self.delay_margin_min,
        })
    }

    /// The plain configuration (the clap types stop here).
    pub fn config(self) -> anyhow::Result<certify::CertifyConfig> {
        Ok(certify::CertifyConfig {
            g: self.design_box.g,
            tau_a: self.design_box.tau_a,
            step: self.step,
            delta_max: self.delta_max.unwrap_or(VehicleData::case_study().delta_max),
            theta_err_max: self.theta_err_max.unwrap_or(certify::THETA_ERR_MAX_DEFAULT),
            autopilot: match self.autopilot {
                CertifyAutopilotArg::Backstepping => AutopilotKind::Backstepping,
                CertifyAutopilotArg::Pd => AutopilotKind::Pd,
            },
            gain_set: self.gain_set.map(|g| match g {
                CertifyGainSetArg::Sampled => GainSet::Sampled,
                CertifyGainSetArg::Scheduled => GainSet::Scheduled,
                CertifyGainSetArg::Braking => GainSet::Braking,
            }),
            kappa_1: self.kappa_1,
            samples: self.samples,
            seed: self.seed,
            search_starts: self.search_starts,
            search_evals: self.search_evals,
            threads: self.threads,
            fmu_dir: fmu_dir_for(self.fmu_dir, FmiVersion::V2)?,
            out: self.out,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        mc: MonteCarloArgs,
    }

    /// `monte_carlo::Config::new` gives the command line's defaults.
    #[test]
    fn monte_carlo_defaults_are_the_libraries() {
        let cli =
            Cli::try_parse_from(["t", "--set", "I3", "--fmu-dir", "F", "--out", "O"]).unwrap_or_else(|e| panic!("{e}"));
        let cfg = cli.mc.config().unwrap_or_else(|e| panic!("{e:#}"));
        let lib = monte_carlo::Config::new(lv_studies::monte_carlo::SampleSet::I3, "F".into(), "O".into());
        assert_eq!(format!("{cfg:?}"), format!("{lib:?}"));
    }
}
