//! `lvfmu certify`: the evidence that the packaged FMUs keep the paper's requirements on a user's
//! vehicle box and communication step.
//!
//! 1. The gains are designed for the box and the step: lv_backstepping designs its own
//!    (`gains` = 0, the box, `theta_err_max`, the gain set set explicitly) and the design it
//!    computed is read back from the FMU after its first fmi2DoStep, beside lv-reference's
//!    `design_box` for the same box ([`run::Plan`]); lv_pd flies Eq 59 on the box.
//! 2. A Monte Carlo through the FMUs (co-simulation, [`lv_cosim::master`]) over the box
//!    [Θ̃0, Q0, G, τa] ∈ [−X, X] × [−0.1, 0.1] rad/s × G box × τa box, with two commands: Θc = 0
//!    for 60 s on the constant-G plant (the regulation criterion of I3) and the case study's
//!    pitch program for 575 s (the tracking criterion of I4) on a **time-varying G(t)** inside
//!    the box ([`fly::program_plant`]: Eq 56's shape lc(t)·Tc/I(t), G(0) the sampled G, rising
//!    to at most Ḡ); the same seeded points for both.
//! 3. The 2^4 corners of that box, both commands, Gauss-Seidel and again with Δc one step late
//!    (the Jacobi scheme of libcosim and Ecos, [`lv_cosim::master::Master::late`]).
//! 4. The worst-case search (bounded Nelder-Mead, [`crate::monte_carlo::search`]) for each
//!    metric and command from the worst runs; the worst point of each metric re-run on the
//!    reference engine (lv-reference's sampled loop at the same step and gains). (The search
//!    evaluates its points through `monte_carlo::Space`, on the constant-G plant for both
//!    commands.)
//! 5. The classical margins of the held loop linearised at the equilibrium and broken at Δc, on
//!    a 9 × 9 grid over (G, τa) with the corners ([`margins`]), from the gains the FMU designed.
//! 6. With `--prove`, the `proof` section ([`prove`]): P1 Schur stability (in step and one step
//!    late, a proven spectral-radius bound), P2 gain ±6 dB and delay ≥ one step, P3 the
//!    deflection lemma, proved over the continuum of the box at h in intervals.
//! 7. certificate.json, certificate.md, activity.csv, figures/*.png ([`report`], [`rows`],
//!    [`figures`]); every row streamed to runs.csv as it finishes.
//!
//! The verdicts ([`report::Requirement`]) are functions of the rows; `lvfmu certify` exits 0
//! only when all hold. R1-R4 as before; the rows a GNC engineer reads ([`rows`], bounds in
//! [`Limits`]): R5 overshoot beyond s0, R6 settling, R7 actuator activity, R8 margins, R9 the
//! corners one step late.

pub mod figures;
pub mod fly;
pub mod margins;
mod nichols;
pub mod prove;
pub mod report;
mod report_gnc;
pub mod rows;
pub mod run;
pub mod verdict;

use anyhow::{ensure, Context, Result};
use std::f64::consts::PI;
use std::path::PathBuf;

use lv_reference::case_study::GainSet;
use lv_reference::design::pd::PdSpecs;
use lv_reference::design::DesignBox;
use lv_reference::params::Interval;
use lv_reference::scenario::AutopilotKind;

pub use report::{Certificate, Requirement};

/// Default largest initial attitude error |Θ0 − Θc(0)|: 190 deg, rad (the case study's I4 starts
/// up to 190 deg from the program's 10 deg): lv_backstepping's `theta_err_max` default.
pub const THETA_ERR_MAX_DEFAULT: f64 = lv_reference::design::held_check::THETA_ERR_DEFAULT;
/// The largest accepted `theta_err_max`, rad.
pub const THETA_ERR_MAX_LIMIT: f64 = 2.0 * PI;
/// The exit status of `lvfmu certify` when a requirement is violated (1: an error, 2: clap's
/// usage errors).
pub const EXIT_VIOLATED: u8 = 3;
/// Worst-case search defaults: starts per command and metric, Nelder-Mead evaluations per start.
pub const SEARCH_STARTS_DEFAULT: usize = 2;
pub const SEARCH_EVALS_DEFAULT: usize = 40;
/// Q0 is sampled in [−Q0_MAX, Q0_MAX], rad/s (the case study's sets; the step rule's corners).
pub use lv_reference::design::held_check::Q0_MAX;

/// What `lvfmu certify` certifies, in plain values (the command line converts its arguments
/// into it).
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyConfig {
    /// G box, s⁻².
    pub g: Interval,
    /// τa box, s.
    pub tau_a: Interval,
    /// Communication step, s.
    pub step: f64,
    /// Δ̄, rad.
    pub delta_max: f64,
    /// X: Θ̃0 ∈ [−X, X], rad; also lv_backstepping's `theta_err_max`.
    pub theta_err_max: f64,
    pub autopilot: AutopilotKind,
    /// Backstepping gain set (None: [`default_gain_set`]).
    pub gain_set: Option<GainSet>,
    /// Manual κ1 (lv_backstepping `gains` = 1): None designs it.
    pub kappa_1: Option<f64>,
    /// Monte Carlo samples per command.
    pub samples: usize,
    pub seed: u64,
    /// Worst-case search: starts per command and metric, evaluations per start.
    pub search_starts: usize,
    pub search_evals: usize,
    /// Worker threads (None: every core).
    pub threads: Option<usize>,
    /// The packaged FMI 2.0 FMUs.
    pub fmu_dir: PathBuf,
    pub out: PathBuf,
}

/// The backstepping gain set certify flies without `--gain-set`, and why: lv_backstepping's
/// default, the lag-aware braking set ([`lv_reference::design::DEFAULT_SET_REASON`]).
pub fn default_gain_set() -> (GainSet, &'static str) {
    (GainSet::Braking, lv_reference::design::DEFAULT_SET_REASON)
}

/// The bounds of the rows R5-R9 ([`rows`]); each a flag of `lvfmu certify`. The activity
/// bounds are argued from the manoeuvre (docs/monte-carlo-and-certify.md, [`rows`]' module doc):
/// a turn that brakes in time swings clip(Δc) 0 → ±Δ̄ → ∓Δ̄ → 0, a total variation of 4Δ̄ and two
/// reversals; the defaults allow a second such turn (one re-brake): 8Δ̄ and 4 reversals, plus the
/// program's tracking (its feed-forward [`rows::tracking_allowance`]) and the linear tail's
/// reversals ([`rows::tail_reversals`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Limits {
    /// R5: overshoot past Θc beyond s0, deg (`--overshoot-max`).
    pub overshoot_max_deg: f64,
    /// R6: the last exit from the 0.5 deg band, s (`--settling-max`).
    pub settling_max_s: f64,
    /// R7: total variation of clip(Δc) over a run, in units of Δ̄ (`--activity-max`), plus the
    /// command's tracking allowance.
    pub activity_max: f64,
    /// R7: total variation after settling, in units of Δ̄ (`--activity-settled-max`).
    pub activity_settled_max: f64,
    /// R7: reversals over a run beyond the linear tail's (`--reversals-max`).
    pub reversals_max: usize,
    /// R7: reversals after settling beyond the linear tail's (`--reversals-settled-max`).
    pub reversals_settled_max: usize,
    /// R8: gain margin min(up, down), dB (`--gain-margin-min`).
    pub gain_margin_min_db: f64,
    /// R8: phase margin, deg (`--phase-margin-min`).
    pub phase_margin_min_deg: f64,
    /// R8: delay margin, communication steps (`--delay-margin-min`).
    pub delay_margin_min_steps: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            overshoot_max_deg: 5.0,
            settling_max_s: 20.0,
            activity_max: 8.0,
            activity_settled_max: 1.0,
            reversals_max: 4,
            reversals_settled_max: 2,
            gain_margin_min_db: 6.0,
            phase_margin_min_deg: 30.0,
            delay_margin_min_steps: 1.0,
        }
    }
}

impl Limits {
    /// Refuses a NaN, negative or out-of-range bound, naming its flag and the range.
    pub fn validate(&self) -> Result<()> {
        let reals = [
            ("--overshoot-max", self.overshoot_max_deg, 0.0, 360.0, "deg"),
            ("--settling-max", self.settling_max_s, 0.0, 575.0, "s"),
            ("--activity-max", self.activity_max, 0.0, 1e6, "x delta_max"),
            ("--activity-settled-max", self.activity_settled_max, 0.0, 1e6, "x delta_max"),
            ("--gain-margin-min", self.gain_margin_min_db, 0.0, 60.0, "dB"),
            ("--phase-margin-min", self.phase_margin_min_deg, 0.0, 180.0, "deg"),
            ("--delay-margin-min", self.delay_margin_min_steps, 0.0, 1e4, "steps"),
        ];
        for (flag, x, lo, hi, unit) in reals {
            ensure!(
                x.is_finite() && (lo..=hi).contains(&x),
                "{flag} {x}: expected a finite bound {lo} <= x <= {hi} {unit}"
            );
        }
        for (flag, n) in
            [("--reversals-max", self.reversals_max), ("--reversals-settled-max", self.reversals_settled_max)]
        {
            ensure!(n <= 1_000_000, "{flag} {n}: expected 0 <= n <= 1000000 reversals");
        }
        Ok(())
    }
}

impl CertifyConfig {
    /// The design box (ζ̲, ω̲n of the case study).
    pub fn design_box(&self) -> DesignBox {
        DesignBox {
            g: self.g,
            tau_a: self.tau_a,
            delta_max: self.delta_max,
            specs: PdSpecs::case_study(),
            theta_err_max: self.theta_err_max,
        }
    }

    /// The gain set flown and why.
    pub fn gain_set(&self) -> (GainSet, &'static str) {
        match self.gain_set {
            Some(g) => (g, "chosen by --gain-set"),
            None => default_gain_set(),
        }
    }

    /// Worker threads.
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
    }

    /// Refuses what cannot be certified, naming the option, its value and the allowed range
    /// (the box and the step with lv-reference's own messages: `check_domain`, `design_box`).
    pub fn validate(&self) -> Result<()> {
        ensure!(self.samples >= 1, "--samples {}: expected at least one sample per command (N >= 1)", self.samples);
        ensure!(
            self.theta_err_max.is_finite() && self.theta_err_max > 0.0 && self.theta_err_max <= THETA_ERR_MAX_LIMIT,
            "--theta-err-max {} rad: expected 0 < X <= 2 pi = {THETA_ERR_MAX_LIMIT:.5} rad",
            self.theta_err_max
        );
        ensure!(
            self.step.is_finite(),
            "--step {}: expected a finite communication step, {} s <= h <= {} s",
            self.step,
            lv_reference::design::STEP_RANGE.lo,
            lv_reference::design::STEP_RANGE.hi
        );
        let bx = self.design_box();
        let what = || {
            format!(
                "--box {},{},{},{} --step {} --delta-max {}",
                self.g.lo, self.g.hi, self.tau_a.lo, self.tau_a.hi, self.step, self.delta_max
            )
        };
        if self.autopilot == AutopilotKind::Backstepping {
            lv_reference::design::sampled::check_domain(self.g, self.tau_a, self.step).with_context(what)?;
        }
        lv_reference::design::design_box(&bx, self.step, lv_reference::design::Variant::Paper).with_context(what)?;
        match self.autopilot {
            AutopilotKind::Backstepping => {
                ensure!(
                    self.gain_set != Some(GainSet::Paper),
                    "--gain-set paper: expected sampled, scheduled or braking"
                );
                if let Some(k) = self.kappa_1 {
                    ensure!(k.is_finite() && k > 0.0, "--kappa-1 {k}: expected a finite gain K > 0");
                }
            }
            AutopilotKind::Pd => {
                ensure!(self.kappa_1.is_none(), "--kappa-1: only with --autopilot backstepping");
                ensure!(self.gain_set.is_none(), "--gain-set: only with --autopilot backstepping");
            }
            AutopilotKind::AdaptivePd => anyhow::bail!("--autopilot adaptive-pd: expected backstepping or pd"),
        }
        ensure!(self.search_starts >= 1, "--search-starts 0: expected at least one start per metric");
        ensure!(
            self.search_evals >= 5,
            "--search-evals {}: expected at least 5 (the d + 1 = 5 vertices of the first simplex)",
            self.search_evals
        );
        ensure!(self.threads != Some(0), "--threads 0: expected at least one thread");
        Ok(())
    }
}

/// `lvfmu certify` with the default [`Limits`].
pub fn command(cfg: &CertifyConfig) -> Result<Certificate> {
    command_with(cfg, &Limits::default())
}

/// `lvfmu certify`: validates, runs everything, writes the certificate; the certificate is
/// returned whatever its verdicts (the caller sets the exit status from
/// [`Certificate::passed`]).
pub fn command_with(cfg: &CertifyConfig, limits: &Limits) -> Result<Certificate> {
    command_proving(cfg, limits, false)
}

/// [`command_with`], and with `prove` the certificate's `proof` section ([`prove`]: P1-P3 over
/// the continuum of the box at the step; the caller adds [`prove::ProofSection::not_proved`] to
/// the exit status).
pub fn command_proving(cfg: &CertifyConfig, limits: &Limits, prove: bool) -> Result<Certificate> {
    cfg.validate()?;
    limits.validate()?;
    let plan = run::Plan::new(cfg)?;
    std::fs::create_dir_all(&cfg.out)
        .with_context(|| format!("--out {}: cannot create the output directory", cfg.out.display()))?;
    let results = run::execute(cfg, &plan)?;
    let mut cert = report::Certificate::new(cfg, limits, &plan, &results);
    if prove {
        cert.proof = Some(prove::prove(cfg, limits, &plan)?);
    }
    report::write(&cfg.out, &cert)?;
    rows::write_activity(&cfg.out, &results)?;
    figures::draw(&cfg.out.join("figures"), &cert, cfg, &plan, &results)?;
    Ok(cert)
}
