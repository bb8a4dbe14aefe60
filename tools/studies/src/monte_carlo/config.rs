//! What a Monte Carlo run is asked for ([`Config`]): the set, the gains, the metric of the
//! worst-case search, the shard.

use std::path::PathBuf;

use lv_reference::design::DesignBox;
use lv_reference::scenario::{AutopilotKind, Figure};

use crate::Engine;

/// A sample set of section 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleSet {
    I1,
    I2,
    I3,
    I4,
}

impl SampleSet {
    pub const ALL: [SampleSet; 4] = [SampleSet::I1, SampleSet::I2, SampleSet::I3, SampleSet::I4];

    /// What the set samples.
    pub fn help(self) -> &'static str {
        match self {
            SampleSet::I1 => "[Θ̃0, Q0, G], constant G, Θc = 0, 60 s (Fig 3; PD)",
            SampleSet::I2 => "[Θ0, Q0, Tc], Eq 56, pitch program, 575 s (Fig 4; PD)",
            SampleSet::I3 => "[Θ̃0, Q0, G, τa], constant G, Θc = 0, 60 s (Fig 6; backstepping)",
            SampleSet::I4 => "[Θ0, Q0, Tc, τa], Eq 56, pitch program, 575 s (Fig 7; backstepping)",
        }
    }

    /// The figure whose sample set this is.
    pub fn figure(self) -> Figure {
        match self {
            SampleSet::I1 => Figure::Fig3,
            SampleSet::I2 => Figure::Fig4,
            SampleSet::I3 => Figure::Fig6,
            SampleSet::I4 => Figure::Fig7,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            SampleSet::I1 => "I1",
            SampleSet::I2 => "I2",
            SampleSet::I3 => "I3",
            SampleSet::I4 => "I4",
        }
    }
}

/// Which gains the runs fly (`--gains`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainChoice {
    Paper,
    Sampled,
    Scheduled,
    Braking,
    Box,
    /// The FMU as a user drops it in: lv_backstepping designs its own gains (`gains` = 0) on its
    /// default box with its default gain set (the braking set, gain_set = 3) — `--engine fmu`'s
    /// default.
    Default,
}

impl GainChoice {
    pub const ALL: [GainChoice; 6] = [
        GainChoice::Default,
        GainChoice::Paper,
        GainChoice::Sampled,
        GainChoice::Scheduled,
        GainChoice::Braking,
        GainChoice::Box,
    ];

    /// The spelling of summary.json's `gains` and of `--gains`.
    pub fn name(self) -> &'static str {
        match self {
            GainChoice::Paper => "paper",
            GainChoice::Sampled => "sampled",
            GainChoice::Scheduled => "scheduled",
            GainChoice::Braking => "braking",
            GainChoice::Box => "box",
            GainChoice::Default => "default",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            GainChoice::Paper => "The paper's κ (section 4.3) and kp, kd of Eq 59 rounded (section 5.1)",
            GainChoice::Sampled => {
                "The sampled-loop set (κ(y) = κ1·y, designed on the case study's box for the loop's step, \
                 1e-4 ≤ h ≤ 0.05 s; for 10 ms on a continuous loop; lv_backstepping's gain_set = 0)"
            }
            GainChoice::Scheduled => {
                "The scheduled sampled set (Δc = −κ1·(Δ − v*(z)), a named departure from Eq 54's κ(y), \
                 designed as `sampled`; lv_backstepping's gain_set = 2)"
            }
            GainChoice::Braking => {
                "The lag-aware braking set (Δc = sat(v*_b − κ1·(Δ − v*_b)), square-root braking curve; lv-reference \
                 design::braking) on the case study's gains (kp = 0.43, kd = 0.99) for the loop's step; lv_backstepping's \
                 gain_set = 3"
            }
            GainChoice::Box => {
                "Every gain designed on --box (Eq 59 on G_min, κ of Appendices A-D, the braking set: lv_backstepping's \
                 default gain set, designed by the FMU itself)"
            }
            GainChoice::Default => {
                "The FMUs as dropped in (--engine fmu's default): lv_backstepping designs its gains on its default box \
                 (the paper's) with its default gain set (braking, gain_set = 3); the reference engine flies the same \
                 design (lv-reference design_box)"
            }
        }
    }
}

/// The metric the worst-case search maximizes (`--worst-search`); its index is the column of
/// [`super::summary::METRICS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    SettlingTime,
    Overshoot,
    MaxAbsDelta,
    FinalError,
}

impl Metric {
    pub const ALL: [Metric; 4] = [Metric::SettlingTime, Metric::Overshoot, Metric::MaxAbsDelta, Metric::FinalError];

    /// The spelling of `--worst-search`.
    pub fn name(self) -> &'static str {
        match self {
            Metric::SettlingTime => "settling-time",
            Metric::Overshoot => "overshoot",
            Metric::MaxAbsDelta => "max-abs-delta",
            Metric::FinalError => "final-error",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            Metric::SettlingTime => "The settling time",
            Metric::Overshoot => "The overshoot",
            Metric::MaxAbsDelta => "The largest |Δ| of the run",
            Metric::FinalError => "|Θ̃| at the end of the run",
        }
    }
}

/// `--shard k/K`: the samples i with i mod K = k (0 ≤ k < K).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub of: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (a, b) = s.split_once('/').ok_or_else(|| format!("--shard `{s}`: expected k/K, e.g. 0/4"))?;
        let k: usize = a.trim().parse().map_err(|_| format!("--shard `{s}`: k = `{a}` is not an integer ≥ 0"))?;
        let of: usize = b.trim().parse().map_err(|_| format!("--shard `{s}`: K = `{b}` is not an integer ≥ 1"))?;
        if of == 0 || k >= of {
            return Err(format!("--shard `{s}`: expected 0 <= k < K"));
        }
        Ok(Self { k, of })
    }
}

/// One Monte Carlo run (`lvfmu monte-carlo`; the option of each field in brackets).
#[derive(Debug, Clone)]
pub struct Config {
    /// `--set`.
    pub set: SampleSet,
    /// `--samples`: the whole run's (with a shard, this shard's part of it).
    pub samples: usize,
    pub seed: u64,
    /// `--autopilot` (default: the set's own — I1, I2 pd; I3, I4 backstepping).
    pub autopilot: Option<AutopilotKind>,
    pub engine: Engine,
    /// `--gains` (default: sampled on engine fmu, paper otherwise).
    pub gains: Option<GainChoice>,
    /// `--box`: the box of [`GainChoice::Box`].
    pub design_box: Option<DesignBox>,
    /// `--step`: communication step of engine fmu (default 0.01 s), or the reference's sampled
    /// loop (default: the continuous loop).
    pub step: Option<f64>,
    /// `--output-step`: interval of the recorded rows, s.
    pub output_step: f64,
    /// `--threads` (default: every core).
    pub threads: Option<usize>,
    pub shard: Option<Shard>,
    /// `--fmu-dir`: the packaged FMUs of engines fmu and fmu-me, and of the other engines'
    /// cross-checks of the worst-case search (None: none known, which only the reference engine's
    /// set accepts).
    pub fmu_dir: Option<PathBuf>,
    /// `--summarize-only`: recompute summary.json and the figures from `out/runs.csv`.
    pub summarize_only: bool,
    /// `--worst-search`: the worst-case search instead of the set.
    pub worst_search: Option<Metric>,
    pub search_starts: usize,
    pub search_evals: usize,
    /// `--w-form` (asserts that the w form applies).
    pub w_form: bool,
    /// `--delta-form`: the full Δ-form closed loop instead of the w form.
    pub delta_form: bool,
    pub no_plots: bool,
    /// `--out`: runs.csv, summary.json, figures/*.png.
    pub out: PathBuf,
}

impl Config {
    /// The defaults of `lvfmu monte-carlo --set SET --out OUT` (1000 samples, seed 1, the
    /// reference engine, the set's own autopilot and default gains, rows every 0.05 s, every
    /// core; the worst-case search from 3 starts of 80 evaluations), the FMUs in `fmu_dir`.
    pub fn new(set: SampleSet, fmu_dir: PathBuf, out: PathBuf) -> Self {
        Self {
            set,
            samples: 1000,
            seed: 1,
            autopilot: None,
            engine: Engine::Reference,
            gains: None,
            design_box: None,
            step: None,
            output_step: 0.05,
            threads: None,
            shard: None,
            fmu_dir: Some(fmu_dir),
            summarize_only: false,
            worst_search: None,
            search_starts: 3,
            search_evals: 80,
            w_form: false,
            delta_form: false,
            no_plots: false,
            out,
        }
    }
}
