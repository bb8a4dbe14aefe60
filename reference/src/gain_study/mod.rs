//! The paper's open question (footnote 2 of section 5.2): "since design of stabilizers by robust
//! backstepping tends to be conservative, it is extremely likely that much lower gains can be
//! employed in practical applications. Investigating numerically the latter fact goes beyond the
//! objective of the present work." This module investigates it numerically.
//!
//! Two families of the backstepping law Δc = −κ(y) (Eq 54, Eq 55), with the case study's kp, kd:
//! - [`GainForm::Scaled`]: κ(y) = s·κ_paper(y), all ten synthesized κi multiplied by s;
//! - [`GainForm::Linear`]: κ(y) = κ1·y (κ2..κ10 = 0; the form of the sampled-loop set).
//!
//! For each family, each sample set (I3 of Fig 6, I4 of Fig 7: [`Figure::runs`], the case
//! study's samples) and each loop — continuous (`h = None`, Radau IIA) or sampled-and-held with
//! step h ([`simulate_sampled_every`], Dormand–Prince at rtol 1e-12 inside each step, as the case
//! study's reference engine does) — [`search`] finds the set of gains for which **every** sample
//! converges by its run's criterion ([`crate::sim::Convergence`]):
//! 1. a coarse scan on a log grid (a fixed number of points per decade), which also shows
//!    whether the passing gains form one interval on that grid (the monotonicity assumption of
//!    the bisection: checked there, not assumed);
//!    When no grid gain passes but some samples converge at some gain, the scan is refined
//!    around the gain with the most converged samples (up to [`REFINE_ROUNDS`] rounds, each 4×
//!    denser), since the window may be narrower than the grid step;
//! 2. a bisection on a log scale of every pass/fail transition of the grid, down to a ratio
//!    `ratio_tol` between the passing and the failing gain;
//! 3. a check of the edge: the gains 2× and 4× beyond it on the failing side must fail, 2× and
//!    4× into the passing side must pass ([`Region::contradictions`] lists those that do not).
//!
//! The result is a list of intervals [min, max] of passing gains (each end a gain that passed,
//! with the failing gain beyond it; an end at the grid's edge is open). In continuous time one
//! expects only a lower bound; in the sampled loop also an upper bound (the held inner loop turns
//! unstable when κ'(y)·h/τa grows, see [`crate::design::sampled`]).
//!
//! A sample's outcome is one of [`Verdict`]: converged; not converged (ran to the end outside
//! the criterion); diverged (the state became non-finite); solver failure (step size too small,
//! too many steps, Newton failure) — the last is counted and reported separately, never as
//! converged. A run whose integrator gives up is repeated ([`attempts`]: tighter tolerances, the
//! other form); the repeats are counted too.
//!
//! The continuous runs integrate the pitch loop in the w form (the fast stiff path): I3
//! (constant Θc) with [`simulate_pitch_w`], I4 (time-varying G and the pitch program, Θ̇c ≠ 0,
//! which that w form does not carry) with [`simulate_tracking_w`] of this module (its Θ̃' =
//! Q − Θ̇c; checked against the case study's Δ-form runs); the Δ form ([`ClosedLoop`] +
//! [`simulate`]) is the last retry. This crate has no thread pool: the caller maps
//! the samples through a [`SampleMap`] (the `lvfmu gain-study` command uses rayon).

use serde::Serialize;

mod wtrack;
pub use wtrack::{simulate_tracking_w, WTrackingLoop};

use crate::autopilot::{Backstepping, BacksteppingLaw};
use crate::guidance::Command;
use crate::integrate::{Dopri5, Radau5, SolveError, Tolerances};
use crate::scenario::{Figure, Run};
use crate::sim::{simulate, simulate_pitch_w, simulate_sampled_every, summarize, ClosedLoop, Trajectory};

/// Which family of κ.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum GainForm {
    /// κ(y) = s·κ_paper(y): the gain is s.
    Scaled,
    /// κ(y) = κ1·y: the gain is κ1.
    Linear,
}

impl GainForm {
    pub const ALL: [GainForm; 2] = [GainForm::Scaled, GainForm::Linear];
    /// `scaled` or `linear`.
    pub const fn name(self) -> &'static str {
        match self {
            GainForm::Scaled => "scaled",
            GainForm::Linear => "linear",
        }
    }
    /// The gain's symbol: `s` or `κ1`.
    pub const fn symbol(self) -> &'static str {
        match self {
            GainForm::Scaled => "s",
            GainForm::Linear => "κ1",
        }
    }
    /// The law of this family with gain `gain`, from the paper's law `paper` (its kp, kd, Δ̄, κ).
    pub fn law(self, gain: f64, paper: &BacksteppingLaw) -> BacksteppingLaw {
        let mut law = paper.clone();
        match self {
            GainForm::Scaled => law.kappa.iter_mut().for_each(|k| *k *= gain),
            GainForm::Linear => {
                law.kappa = [0.0; 10];
                law.kappa[0] = gain;
            }
        }
        law
    }
    /// The gain of this family that is the paper's law: s = 1, κ1 = the paper's κ1.
    pub fn paper_gain(self, paper: &BacksteppingLaw) -> f64 {
        match self {
            GainForm::Scaled => 1.0,
            GainForm::Linear => paper.kappa[0],
        }
    }
}

/// The two backstepping sample sets of section 5.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum StudySet {
    /// [Θ̃0, Q0, G, τa], constant G, Θc = 0, 60 s (Fig 6).
    I3,
    /// [Θ0, Q0, Tc, τa], Eq 56, the pitch program, 575 s (Fig 7).
    I4,
}

impl StudySet {
    pub const ALL: [StudySet; 2] = [StudySet::I3, StudySet::I4];
    pub const fn name(self) -> &'static str {
        match self {
            StudySet::I3 => "I3",
            StudySet::I4 => "I4",
        }
    }
    /// The set named `I3` or `I4` (case-insensitive).
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|x| x.name().eq_ignore_ascii_case(s))
    }
    pub const fn figure(self) -> Figure {
        match self {
            StudySet::I3 => Figure::Fig6,
            StudySet::I4 => Figure::Fig7,
        }
    }
    /// The case study's `samples` runs of the set with `seed` (sample i = `fig6-s<i>` / `fig7-s<i>`).
    pub fn runs(self, samples: usize, seed: u64) -> Vec<Run> {
        self.figure().runs(samples, seed)
    }
}

/// How a sample ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    Converged,
    /// Reached the end with finite values, outside the criterion.
    NotConverged,
    /// The state became non-finite, or |Δ| passed [`BLOWN_UP_DELTA`] before the integrator
    /// stopped (blew up).
    Diverged,
    /// The integrator gave up (step too small, too many steps, Newton failure): not a verdict
    /// on the gain, reported separately.
    SolverFailed,
}

/// One sample at one gain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleOutcome {
    pub id: String,
    pub verdict: Verdict,
    /// The time of the last point (every step: `sim::RunExtremes`) with |Θ − Θc| above the criterion's bound, s
    /// (0 if never above; ∞ unless completed).
    pub settling_time: f64,
    /// max |Θ − Θc| over the criterion's final window, rad (∞ unless completed).
    pub tracking_error: f64,
    /// max |Δ| over the run, rad.
    pub max_abs_delta: f64,
    /// The integrator's error, if it stopped.
    pub error: Option<String>,
    /// The integrator gave up and the run was repeated ([`attempts`]); this outcome is the
    /// repeat's.
    pub retried: bool,
    /// Attempts made (1 = no repeat).
    pub attempts: usize,
    /// The first attempt's error when `retried`.
    pub first_error: Option<String>,
}

/// |Δ| (rad) past which a run that the integrator gave up on counts as diverged rather than as a
/// solver failure: the actuator state is unbounded in the model (only the applied deflection
/// saturates at Δ̄ = 0.17 rad), and a held inner loop that has turned unstable multiplies it
/// every step until the step-size control fails.
pub const BLOWN_UP_DELTA: f64 = 1e3;

/// Recording interval of every run, s (the case study's).
pub const DT_OUT: f64 = 0.05;

/// Tolerances of the continuous runs (the case study's reference engine).
pub fn continuous_tolerances() -> Tolerances {
    Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() }
}

/// Tolerances of the plant integration inside each held step (the case study's sampled loop).
pub fn sampled_tolerances() -> Tolerances {
    Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() }
}

/// Tolerances of the retries of a continuous run whose integrator gave up.
pub fn retry_tolerances() -> Tolerances {
    Tolerances { rtol: 1e-11, atol: 1e-14, ..Tolerances::default() }
}

/// How one attempt at a sample is integrated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Continuous, the pitch loop in w = Δ − v*(z) (Radau IIA): [`simulate_pitch_w`] for a
    /// constant Θc, [`simulate_tracking_w`] for the pitch program. Needs τa > 0.
    W(Tolerances),
    /// Continuous, the full closed loop in Δ ([`ClosedLoop`] + [`simulate`], Radau IIA).
    Delta(Tolerances),
    /// Δc held over h; `every_step` records every communication point (else every [`DT_OUT`]).
    Held { h: f64, every_step: bool },
}

/// The attempts [`run_sample`] makes, in order, until one does not end in a solver failure.
///
/// Continuous: the w form at rtol 1e-9 (the case study's tolerance), the w form at rtol 1e-11,
/// the Δ form at rtol 1e-11 (measured on I4 with s·κ_paper, s ~ 1e-4 … 1e-30: Radau IIA's
/// Newton iteration fails on the Δ form with steps of ~1e-15 s — the round-off of Δ − v*(z)
/// amplified by κ — even at rtol 1e-11 for some samples; the w form does not have that
/// difference). Held: the run recording every [`DT_OUT`], then the same run recording every
/// communication point (only the recording differs), so that a deflection that had already
/// blown up before the failure ([`BLOWN_UP_DELTA`]) is seen and the run counted as diverged.
pub fn attempts(run: &Run, h: Option<f64>) -> Vec<Method> {
    match h {
        Some(h) => vec![Method::Held { h, every_step: false }, Method::Held { h, every_step: true }],
        None if run.plant.tau_a > 0.0 => {
            vec![Method::W(continuous_tolerances()), Method::W(retry_tolerances()), Method::Delta(retry_tolerances())]
        }
        None => vec![Method::Delta(continuous_tolerances()), Method::Delta(retry_tolerances())],
    }
}

/// Runs one sample with `law`: continuous (`h = None`) or sampled-and-held with step `h`,
/// through [`attempts`] until one does not end in a solver failure (`attempts`, `first_error`
/// in the outcome say so; a failure of the last attempt stays a solver failure).
pub fn run_sample(run: &Run, law: &BacksteppingLaw, h: Option<f64>) -> SampleOutcome {
    let mut first_error = None;
    let mut last = None;
    for (k, m) in attempts(run, h).into_iter().enumerate() {
        let o = run_sample_with(run, law, m);
        let failed = o.verdict == Verdict::SolverFailed;
        if k == 0 && failed {
            first_error = o.error.clone();
        }
        let o = SampleOutcome { attempts: k + 1, retried: k > 0, first_error: first_error.clone(), ..o };
        if !failed {
            return o;
        }
        last = Some(o);
    }
    last.unwrap_or_else(|| outcome(run, &Trajectory::default()))
}

/// One attempt at a sample.
pub fn run_sample_with(run: &Run, law: &BacksteppingLaw, method: Method) -> SampleOutcome {
    let traj = match method {
        Method::Held { h, every_step } => {
            let bs = Backstepping { law: law.clone() };
            let lp = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
            let every = if every_step { 1 } else { (DT_OUT / h).round().max(1.0) as usize };
            let (mut a, mut b) = (Dopri5::new(sampled_tolerances()), Dopri5::new(sampled_tolerances()));
            simulate_sampled_every(&lp, &run.x0, run.t_end, &run.convergence, h, every, &mut a, &mut b)
        }
        Method::W(tol) => {
            let mut r = Radau5::new(tol);
            match run.command {
                Command::Constant(theta_c) => {
                    simulate_pitch_w(run.plant, law, theta_c, &run.x0, run.t_end, &run.convergence, DT_OUT, &mut r)
                }
                Command::Program(_) => simulate_tracking_w(
                    run.plant,
                    law,
                    run.command,
                    &run.x0,
                    run.t_end,
                    &run.convergence,
                    DT_OUT,
                    &mut r,
                ),
            }
        }
        Method::Delta(tol) => {
            let bs = Backstepping { law: law.clone() };
            let lp = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
            simulate(&lp, &run.x0, run.t_end, &run.convergence, DT_OUT, &mut Radau5::new(tol))
        }
    };
    outcome(run, &traj)
}

/// The outcome of a finished trajectory of `run`.
pub fn outcome(run: &Run, traj: &Trajectory) -> SampleOutcome {
    let s = summarize(traj);
    let verdict = match &traj.error {
        Some(SolveError::NonFinite { .. }) => Verdict::Diverged,
        // The integrator stopped after the deflection had already blown up (the held inner loop
        // at 1e300 rad): the failure follows the divergence, it is not the solver's.
        Some(_) if s.max_abs_delta > BLOWN_UP_DELTA => Verdict::Diverged,
        Some(_) => Verdict::SolverFailed,
        None if !s.completed => Verdict::Diverged,
        None if s.converged => Verdict::Converged,
        None => Verdict::NotConverged,
    };
    SampleOutcome {
        id: run.id.clone(),
        verdict,
        settling_time: s.settling_time,
        tracking_error: s.tracking_error,
        max_abs_delta: s.max_abs_delta,
        error: traj.error.as_ref().map(|e| e.to_string()),
        retried: false,
        attempts: 1,
        first_error: None,
    }
}

/// Maps a function over the samples (serially here; in parallel in the tool). The results must
/// be in the order of `runs`.
pub trait SampleMap {
    fn map(&self, runs: &[Run], f: &(dyn Fn(&Run) -> SampleOutcome + Sync)) -> Vec<SampleOutcome>;
}

/// One sample after the other.
#[derive(Debug, Clone, Copy, Default)]
pub struct Serial;

impl SampleMap for Serial {
    fn map(&self, runs: &[Run], f: &(dyn Fn(&Run) -> SampleOutcome + Sync)) -> Vec<SampleOutcome> {
        runs.iter().map(f).collect()
    }
}

/// One evaluated gain: every sample of the set at that gain.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    pub form: GainForm,
    pub set: StudySet,
    /// Sampling step, s; None = continuous.
    pub h: Option<f64>,
    pub gain: f64,
    /// `grid` (coarse scan), `refine` (denser scan when no grid gain passes), `bisection`, or
    /// `check` (2× and 4× beyond an edge on each side).
    pub stage: &'static str,
    pub samples: usize,
    pub converged: usize,
    pub not_converged: usize,
    pub diverged: usize,
    pub solver_failed: usize,
    /// Samples run a second time after a solver failure (see [`run_sample`]).
    pub retried: usize,
    /// All samples converged.
    pub passes: bool,
    /// Largest settling time over the samples, s (∞ if one did not complete).
    pub worst_settling_time: f64,
    /// Largest max |Θ − Θc| over the final window of the samples, rad (∞ if one did not complete).
    pub worst_tracking_error: f64,
    /// Largest max |Δ| over the samples, rad.
    pub max_abs_delta: f64,
    /// The samples that did not converge: id, verdict, the integrator's error.
    pub failures: Vec<(String, Verdict, Option<String>)>,
}

impl Point {
    fn new(
        form: GainForm,
        set: StudySet,
        h: Option<f64>,
        gain: f64,
        stage: &'static str,
        out: &[SampleOutcome],
    ) -> Self {
        let count = |v: Verdict| out.iter().filter(|o| o.verdict == v).count();
        let converged = count(Verdict::Converged);
        Self {
            form,
            set,
            h,
            gain,
            stage,
            samples: out.len(),
            converged,
            not_converged: count(Verdict::NotConverged),
            diverged: count(Verdict::Diverged),
            solver_failed: count(Verdict::SolverFailed),
            retried: out.iter().filter(|o| o.retried).count(),
            passes: !out.is_empty() && converged == out.len(),
            worst_settling_time: out.iter().map(|o| o.settling_time).fold(0.0, f64::max),
            worst_tracking_error: out.iter().map(|o| o.tracking_error).fold(0.0, f64::max),
            max_abs_delta: out.iter().map(|o| o.max_abs_delta).fold(0.0, f64::max),
            failures: out
                .iter()
                .filter(|o| o.verdict != Verdict::Converged)
                .map(|o| (o.id.clone(), o.verdict, o.error.clone()))
                .collect(),
        }
    }
}

/// The gains scanned by [`search`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SearchSpec {
    /// Lowest and highest gain of the coarse grid.
    pub lo: f64,
    pub hi: f64,
    /// Grid points per decade (the grid includes `lo` and `hi`).
    pub per_decade: f64,
    /// The bisection stops when failing / passing gain is within this ratio (> 1).
    pub ratio_tol: f64,
}

impl SearchSpec {
    /// The default range of a family and loop: κ1 from 1e-3 (far too weak) to 1e12 (above the
    /// paper's 1.99e11) continuous, to 1e6 sampled (above the held inner loop's limit ≈ 2τa/h at
    /// h = 1e-4); s from 1e-120 (κ10·s ≈ 1e-22) to 1 (the paper's κ), one point every 5 decades.
    pub fn default_for(form: GainForm, h: Option<f64>) -> Self {
        match (form, h) {
            (GainForm::Linear, None) => Self { lo: 1e-3, hi: 1e12, per_decade: 1.0, ratio_tol: 1.05 },
            (GainForm::Linear, Some(_)) => Self { lo: 1e-3, hi: 1e6, per_decade: 1.0, ratio_tol: 1.05 },
            (GainForm::Scaled, _) => Self { lo: 1e-120, hi: 1.0, per_decade: 0.2, ratio_tol: 1.05 },
        }
    }
    /// The grid, from `lo` to `hi`.
    pub fn grid(&self) -> Vec<f64> {
        let decades = (self.hi / self.lo).log10();
        let n = (decades * self.per_decade).round().max(1.0) as usize;
        (0..=n).map(|i| self.lo * 10f64.powf(decades * i as f64 / n as f64)).collect()
    }
    /// Checks the spec (gains > 0 and finite, lo < hi, per_decade > 0, ratio_tol > 1).
    pub fn check(&self) -> Result<(), String> {
        if !(self.lo > 0.0 && self.lo.is_finite() && self.hi.is_finite() && self.lo < self.hi) {
            return Err(format!("gain range [{}, {}]: expected 0 < lo < hi < ∞", self.lo, self.hi));
        }
        if !(self.per_decade > 0.0 && self.per_decade.is_finite()) {
            return Err(format!("points per decade {}: expected > 0", self.per_decade));
        }
        if !(self.ratio_tol > 1.0 && self.ratio_tol.is_finite()) {
            return Err(format!("bisection ratio {}: expected > 1", self.ratio_tol));
        }
        Ok(())
    }
}

/// One end of a stable interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Edge {
    /// The passing gain at the end (every sample converged there).
    pub passing: f64,
    /// The failing gain beyond it (within `ratio_tol`), None when the end is the grid's edge
    /// (the interval may extend beyond it).
    pub failing: Option<f64>,
}

/// An interval of gains where every sample converged (on the grid and at the bisection points).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StableInterval {
    pub min: Edge,
    pub max: Edge,
}

/// The result of one search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Region {
    pub form: GainForm,
    pub set: StudySet,
    pub h: Option<f64>,
    pub samples: usize,
    pub spec: SearchSpec,
    /// The intervals of passing gains, in increasing order (empty: no gain of the grid passed).
    pub intervals: Vec<StableInterval>,
    /// The passing grid points form at most one interval and every check point agrees with the
    /// edges (the bisection's assumption).
    pub monotone_on_grid: bool,
    /// Check points (2× and 4× beyond each edge, on both sides) whose verdict contradicts the
    /// edge: a passing gain on the failing side or a failing one on the passing side.
    pub contradictions: Vec<f64>,
    /// Refinement rounds made because no grid gain passed (0..=[`REFINE_ROUNDS`]).
    pub refined: usize,
    /// Every evaluated gain, in evaluation order.
    pub points: Vec<Point>,
}

/// At most this many refinement rounds (each 4× denser, around the gain with the most converged
/// samples) when no gain of the coarse grid passes.
pub const REFINE_ROUNDS: usize = 3;

impl Region {
    /// The interval containing the paper's gain if there is one, else the widest.
    pub fn main_interval(&self, paper_gain: f64) -> Option<&StableInterval> {
        self.intervals.iter().find(|i| i.min.passing <= paper_gain && paper_gain <= i.max.passing).or_else(|| {
            self.intervals
                .iter()
                .max_by(|a, b| (a.max.passing / a.min.passing).total_cmp(&(b.max.passing / b.min.passing)))
        })
    }
    /// Total samples that the integrator gave up on, over every point.
    pub fn solver_failures(&self) -> usize {
        self.points.iter().map(|p| p.solver_failed).sum()
    }
}

/// Evaluates `gain` on every run (through `map`).
pub fn evaluate(
    form: GainForm,
    h: Option<f64>,
    gain: f64,
    paper: &BacksteppingLaw,
    runs: &[Run],
    map: &dyn SampleMap,
) -> Vec<SampleOutcome> {
    let law = form.law(gain, paper);
    map.map(runs, &|run| run_sample(run, &law, h))
}

/// Evaluates `gain` on every run and summarizes it as a [`Point`] (`stage` names why it was run).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_point(
    form: GainForm,
    set: StudySet,
    h: Option<f64>,
    gain: f64,
    stage: &'static str,
    paper: &BacksteppingLaw,
    runs: &[Run],
    map: &dyn SampleMap,
) -> Point {
    Point::new(form, set, h, gain, stage, &evaluate(form, h, gain, paper, runs, map))
}

/// The search of the module doc for one family, set and loop. `on_point` sees each point as it is
/// evaluated (progress, streaming).
#[allow(clippy::too_many_arguments)]
pub fn search(
    form: GainForm,
    set: StudySet,
    h: Option<f64>,
    spec: &SearchSpec,
    paper: &BacksteppingLaw,
    runs: &[Run],
    map: &dyn SampleMap,
    on_point: &mut dyn FnMut(&Point),
) -> Region {
    let mut points = Vec::new();
    let mut eval = |gain: f64, stage: &'static str, points: &mut Vec<Point>| -> bool {
        let out = evaluate(form, h, gain, paper, runs, map);
        let p = Point::new(form, set, h, gain, stage, &out);
        on_point(&p);
        let passes = p.passes;
        points.push(p);
        passes
    };
    let mut scan: Vec<(f64, bool, usize)> = Vec::new();
    for g in spec.grid() {
        eval(g, "grid", &mut points);
        scan.extend(points.last().map(|p| (p.gain, p.passes, p.converged)));
    }
    // No gain of the grid passes but some samples converge somewhere: the window may be
    // narrower than the grid step. Scan around the best gain, 4× denser each round.
    let mut refined = 0;
    let mut density = spec.per_decade;
    while refined < REFINE_ROUNDS && !scan.iter().any(|p| p.1) {
        let Some(best) = (0..scan.len()).filter(|&k| scan[k].2 > 0).max_by_key(|&k| (scan[k].2, usize::MAX - k)) else {
            break;
        };
        let step = 10f64.powf(1.0 / density);
        let (lo, hi) = (
            if best > 0 { scan[best - 1].0 } else { scan[best].0 / step },
            if best + 1 < scan.len() { scan[best + 1].0 } else { scan[best].0 * step },
        );
        density *= 4.0;
        refined += 1;
        let n = ((hi / lo).log10() * density).round().max(2.0) as usize;
        for k in 1..n {
            let g = lo * (hi / lo).powf(k as f64 / n as f64);
            if scan.iter().any(|p| (p.0 / g).ln().abs() < 1e-12) {
                continue;
            }
            eval(g, "refine", &mut points);
            scan.extend(points.last().map(|p| (p.gain, p.passes, p.converged)));
        }
        scan.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let grid: Vec<f64> = scan.iter().map(|p| p.0).collect();
    let pass: Vec<bool> = scan.iter().map(|p| p.1).collect();
    // Bisect every transition: (passing, failing) after the bisection, indexed by the grid gap.
    let mut edges: Vec<Option<(f64, f64)>> = vec![None; grid.len().saturating_sub(1)];
    let mut contradictions = Vec::new();
    for i in 0..grid.len().saturating_sub(1) {
        if pass[i] == pass[i + 1] {
            continue;
        }
        let (mut good, mut bad) = if pass[i] { (grid[i], grid[i + 1]) } else { (grid[i + 1], grid[i]) };
        while (good / bad).max(bad / good) > spec.ratio_tol {
            let mid = (good * bad).sqrt();
            if eval(mid, "bisection", &mut points) {
                good = mid;
            } else {
                bad = mid;
            }
        }
        edges[i] = Some((good, bad));
        // The monotonicity check: 2 and 4 times further into each side must agree.
        let dir = if bad > good { 2.0 } else { 0.5 };
        for g in [bad * dir, bad * dir * dir] {
            if eval(g, "check", &mut points) {
                contradictions.push(g);
            }
        }
        for g in [good / dir, good / (dir * dir)] {
            if !eval(g, "check", &mut points) {
                contradictions.push(g);
            }
        }
    }
    let mut intervals = Vec::new();
    let mut i = 0;
    while i < grid.len() {
        if !pass[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < grid.len() && pass[i + 1] {
            i += 1;
        }
        let min = match start.checked_sub(1).and_then(|k| edges[k]) {
            Some((good, bad)) => Edge { passing: good, failing: Some(bad) },
            None => Edge { passing: grid[start], failing: None },
        };
        let max = match edges.get(i).copied().flatten() {
            Some((good, bad)) => Edge { passing: good, failing: Some(bad) },
            None => Edge { passing: grid[i], failing: None },
        };
        intervals.push(StableInterval { min, max });
        i += 1;
    }
    // Monotone: one interval at most on the grid, and no check point that contradicts an edge.
    let monotone_on_grid = intervals.len() <= 1 && contradictions.is_empty();
    Region {
        form,
        set,
        h,
        samples: runs.len(),
        spec: *spec,
        intervals,
        monotone_on_grid,
        contradictions,
        refined,
        points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_spans_the_range_with_the_requested_density() {
        let s = SearchSpec { lo: 1e-3, hi: 1e6, per_decade: 1.0, ratio_tol: 1.05 };
        let g = s.grid();
        assert_eq!(g.len(), 10);
        assert!((g[0] - 1e-3).abs() < 1e-15 && (g[9] / 1e6 - 1.0).abs() < 1e-12);
        let s = SearchSpec { lo: 1e-120, hi: 1.0, per_decade: 0.2, ratio_tol: 1.05 };
        assert_eq!(s.grid().len(), 25);
        assert!(SearchSpec { ratio_tol: 1.0, ..s }.check().is_err());
        assert!(SearchSpec { lo: 2.0, ..s }.check().is_err());
    }

    #[test]
    fn the_families_scale_or_replace_kappa() {
        let paper =
            crate::case_study::Gains::case_study(crate::design::backstepping::Variant::Paper).backstepping_law();
        let l = GainForm::Scaled.law(1e-3, &paper);
        for i in 0..10 {
            assert!((l.kappa[i] / paper.kappa[i] - 1e-3).abs() < 1e-12);
        }
        let l = GainForm::Linear.law(2.5, &paper);
        assert_eq!(l.kappa_of(-0.4), -1.0);
        assert_eq!((l.kp, l.kd, l.delta_max), (paper.kp, paper.kd, paper.delta_max));
    }

    fn all_converge(form: GainForm, gain: f64, h: Option<f64>, paper: &BacksteppingLaw, runs: &[Run]) -> bool {
        let law = form.law(gain, paper);
        runs.iter().all(|r| run_sample(r, &law, h).verdict == Verdict::Converged)
    }

    /// A small search (4 samples of I3): the minimum found converges on every sample when run
    /// again on its own, and half of it fails on at least one; in the held loop at 10 ms the
    /// maximum found converges and twice it fails.
    #[test]
    fn search_finds_real_bounds_on_i3() {
        let paper =
            crate::case_study::Gains::case_study(crate::design::backstepping::Variant::Paper).backstepping_law();
        let runs = StudySet::I3.runs(4, 1);
        for h in [None, Some(0.01)] {
            let spec =
                SearchSpec { hi: if h.is_some() { 1e4 } else { 1e6 }, ..SearchSpec::default_for(GainForm::Linear, h) };
            let mut seen = 0;
            let r = search(GainForm::Linear, StudySet::I3, h, &spec, &paper, &runs, &Serial, &mut |_| seen += 1);
            assert_eq!(seen, r.points.len());
            assert_eq!(r.intervals.len(), 1, "{h:?}: {:?}", r.intervals);
            let i = r.intervals[0];
            let min = i.min.passing;
            let below = i.min.failing.expect("a failing gain below the minimum");
            assert!(below < min && min / below <= spec.ratio_tol * 1.0001);
            assert!(all_converge(GainForm::Linear, min, h, &paper, &runs), "{h:?}: κ1 = {min}");
            assert!(!all_converge(GainForm::Linear, min / 2.0, h, &paper, &runs), "{h:?}: κ1 = {}", min / 2.0);
            if h.is_some() {
                let max = i.max.passing;
                assert!(i.max.failing.is_some_and(|f| f > max), "{:?}", i.max);
                assert!(all_converge(GainForm::Linear, max, h, &paper, &runs), "κ1 = {max}");
                assert!(!all_converge(GainForm::Linear, 2.0 * max, h, &paper, &runs), "κ1 = {}", 2.0 * max);
            } else {
                // Continuous time: no upper bound up to the grid's top.
                assert!(i.max.failing.is_none() && i.max.passing >= 0.99 * spec.hi, "{:?}", i.max);
            }
            // Every point's counts add up.
            for p in &r.points {
                assert_eq!(p.converged + p.not_converged + p.diverged + p.solver_failed, 4);
                assert_eq!(p.passes, p.converged == 4);
            }
        }
    }
}
