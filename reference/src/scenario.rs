//! The named scenarios of the case study (section 5, Figs 2-10), the sample sets I1-I4 and a
//! seeded sampler.

use crate::guidance::{Command, PitchProgram};
use crate::params::{Interval, UncertaintyBox, VehicleData};
use crate::plant::{Plant, PlantState};
pub use crate::rng::Sampler;
use crate::sim::Convergence;

/// Which autopilot a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AutopilotKind {
    Pd,
    Backstepping,
    AdaptivePd,
}

impl AutopilotKind {
    pub const ALL: [AutopilotKind; 3] = [AutopilotKind::Pd, AutopilotKind::Backstepping, AutopilotKind::AdaptivePd];
    pub fn name(&self) -> &'static str {
        match self {
            AutopilotKind::Pd => "pd",
            AutopilotKind::Backstepping => "backstepping",
            AutopilotKind::AdaptivePd => "adaptive-pd",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == s)
    }
    /// The key used in report.json (`adaptive_pd` with an underscore).
    pub fn json_key(&self) -> &'static str {
        match self {
            AutopilotKind::Pd => "pd",
            AutopilotKind::Backstepping => "backstepping",
            AutopilotKind::AdaptivePd => "adaptive_pd",
        }
    }
}

/// One closed-loop run of a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// e.g. `fig6-s03` or `fig9-pd`.
    pub id: String,
    pub autopilot: AutopilotKind,
    pub plant: Plant,
    pub command: Command,
    pub x0: PlantState,
    pub t_end: f64,
    pub convergence: Convergence,
    /// The sampled point, named (for the report).
    pub sample: Vec<(&'static str, f64)>,
}

/// Length of the constant-G runs of Figs 3 and 6, s.
pub const T_REGULATION: f64 = 60.0;

/// A figure of the case study (section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Figure {
    /// Step responses of Eq 58 for random G (no closed-loop run).
    Fig2,
    /// PD, constant G, no actuator, set I1.
    Fig3,
    /// PD, Eq 56, pitch program, set I2.
    Fig4,
    /// PD with a τa = 2.5 s actuator.
    Fig5,
    /// Backstepping, constant G, actuator, set I3.
    Fig6,
    /// Backstepping, Eq 56, pitch program, set I4.
    Fig7,
    /// PD vs adaptive PD, τa = 0.
    Fig8,
    /// PD vs adaptive PD, τa = 0.3 s.
    Fig9,
    /// Adaptive PD vs backstepping, τa = 2.5 s.
    Fig10,
}

impl Figure {
    /// Every figure, in the paper's order.
    pub const ALL: [Figure; 9] = [
        Figure::Fig2,
        Figure::Fig3,
        Figure::Fig4,
        Figure::Fig5,
        Figure::Fig6,
        Figure::Fig7,
        Figure::Fig8,
        Figure::Fig9,
        Figure::Fig10,
    ];
    /// The figures with closed-loop runs (all but Fig 2).
    pub const CLOSED_LOOP: [Figure; 8] = [
        Figure::Fig3,
        Figure::Fig4,
        Figure::Fig5,
        Figure::Fig6,
        Figure::Fig7,
        Figure::Fig8,
        Figure::Fig9,
        Figure::Fig10,
    ];
    /// The figure's number in the paper: 2 … 10.
    pub const fn number(self) -> u8 {
        self as u8 + 2
    }
    /// `fig2` … `fig10`: the name used in run ids, file names and report.json.
    pub const fn name(self) -> &'static str {
        match self {
            Figure::Fig2 => "fig2",
            Figure::Fig3 => "fig3",
            Figure::Fig4 => "fig4",
            Figure::Fig5 => "fig5",
            Figure::Fig6 => "fig6",
            Figure::Fig7 => "fig7",
            Figure::Fig8 => "fig8",
            Figure::Fig9 => "fig9",
            Figure::Fig10 => "fig10",
        }
    }
    /// The figure of a name (`fig6`), None for an unknown one.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }
    /// Figs 8-10: one run per autopilot, compared with each other (the others are sample sets).
    pub const fn is_comparison(self) -> bool {
        matches!(self, Figure::Fig8 | Figure::Fig9 | Figure::Fig10)
    }
    /// The runs of this figure; see [`runs`].
    pub fn runs(self, samples: usize, seed: u64) -> Vec<Run> {
        figure_runs(self, samples, seed)
    }
}

impl std::fmt::Display for Figure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The case-study figures' names (those of [`Figure::ALL`]), for code that works with strings.
pub const FIGURES: [&str; 9] = {
    let mut names = [""; 9];
    let mut i = 0;
    while i < names.len() {
        names[i] = Figure::ALL[i].name();
        i += 1;
    }
    names
};

/// The sample sets of section 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleSets {
    /// Θ̃0 or Θ0 range, rad: [−180, 180] deg.
    pub theta0: Interval,
    /// Q0 range, rad/s: [−0.1, 0.1].
    pub q0: Interval,
    /// G range (I1, I3), s⁻².
    pub g: Interval,
    /// Tc range (I2, I4), N.
    pub thrust: Interval,
    /// τa range (I3, I4), s.
    pub tau_a: Interval,
}

impl SampleSets {
    pub fn case_study() -> Self {
        let b = UncertaintyBox::case_study();
        Self {
            theta0: Interval::new(-std::f64::consts::PI, std::f64::consts::PI),
            q0: Interval::new(-0.1, 0.1),
            g: b.g_exact(),
            thrust: b.thrust,
            tau_a: b.tau_a,
        }
    }
}

/// Builds the runs of the figure named `figure` (`fig2` … `fig10`; None for another name).
/// `fig2` has no closed-loop runs (see [`fig2_samples`]). Samples are drawn per figure from a
/// generator seeded with `seed` and the figure's name, so each figure's set is reproducible on
/// its own.
pub fn runs(figure: &str, samples: usize, seed: u64) -> Option<Vec<Run>> {
    Figure::parse(figure).map(|f| f.runs(samples, seed))
}

fn figure_runs(figure: Figure, samples: usize, seed: u64) -> Vec<Run> {
    let sets = SampleSets::case_study();
    let v = VehicleData::case_study();
    let mut rng = Sampler::new(seed ^ fxhash(figure.name()));
    let program = Command::Program(PitchProgram { t_end: v.tf, ..PitchProgram::default() });
    let tf = v.tf;
    let nominal = v.thrust_nominal;
    let single = |id: &str, ap: AutopilotKind, tau: f64| Run {
        id: id.to_string(),
        autopilot: ap,
        plant: Plant::time_varying(nominal, tau),
        command: program,
        x0: PlantState::default(),
        t_end: tf,
        convergence: Convergence::tracking(),
        sample: vec![("tau_a", tau)],
    };
    match figure {
        Figure::Fig2 => Vec::new(),
        // I1: [Θ̃0, Q0, G], PD without actuator, constant G, Θc = 0 (Eq 9).
        Figure::Fig3 => (0..samples)
            .map(|i| {
                let (th, q, g) = (rng.in_interval(sets.theta0), rng.in_interval(sets.q0), rng.in_interval(sets.g));
                Run {
                    id: format!("fig3-s{i:02}"),
                    autopilot: AutopilotKind::Pd,
                    plant: Plant::constant_g(g, 0.0),
                    command: Command::Constant(0.0),
                    x0: PlantState { theta: th, q, ..Default::default() },
                    t_end: T_REGULATION,
                    convergence: Convergence::regulation(),
                    sample: vec![("theta0", th), ("q0", q), ("G", g)],
                }
            })
            .collect(),
        // I2: [Θ0, Q0, Tc], PD without actuator, Eq 56, pitch program.
        Figure::Fig4 => (0..samples)
            .map(|i| {
                let (th, q, tc) =
                    (rng.in_interval(sets.theta0), rng.in_interval(sets.q0), rng.in_interval(sets.thrust));
                Run {
                    id: format!("fig4-s{i:02}"),
                    autopilot: AutopilotKind::Pd,
                    plant: Plant::time_varying(tc, 0.0),
                    command: program,
                    x0: PlantState { theta: th, q, ..Default::default() },
                    t_end: tf,
                    convergence: Convergence::tracking(),
                    sample: vec![("theta0", th), ("q0", q), ("thrust", tc)],
                }
            })
            .collect(),
        // PD with a τa = 2.5 s actuator, Θ0 = Q0 = 0, Tc = Tc0.
        Figure::Fig5 => vec![single("fig5-pd", AutopilotKind::Pd, 2.5)],
        // I3: [Θ̃0, Q0, G, τa], backstepping, constant G, Θc = 0 (Eq 13-Eq 15).
        Figure::Fig6 => (0..samples)
            .map(|i| {
                let (th, q) = (rng.in_interval(sets.theta0), rng.in_interval(sets.q0));
                let (g, tau) = (rng.in_interval(sets.g), rng.in_interval(sets.tau_a));
                Run {
                    id: format!("fig6-s{i:02}"),
                    autopilot: AutopilotKind::Backstepping,
                    plant: Plant::constant_g(g, tau),
                    command: Command::Constant(0.0),
                    x0: PlantState { theta: th, q, ..Default::default() },
                    t_end: T_REGULATION,
                    convergence: Convergence::regulation(),
                    sample: vec![("theta0", th), ("q0", q), ("G", g), ("tau_a", tau)],
                }
            })
            .collect(),
        // I4: [Θ0, Q0, Tc, τa], backstepping, Eq 56, pitch program.
        Figure::Fig7 => (0..samples)
            .map(|i| {
                let (th, q) = (rng.in_interval(sets.theta0), rng.in_interval(sets.q0));
                let (tc, tau) = (rng.in_interval(sets.thrust), rng.in_interval(sets.tau_a));
                Run {
                    id: format!("fig7-s{i:02}"),
                    autopilot: AutopilotKind::Backstepping,
                    plant: Plant::time_varying(tc, tau),
                    command: program,
                    x0: PlantState { theta: th, q, ..Default::default() },
                    t_end: tf,
                    convergence: Convergence::tracking(),
                    sample: vec![("theta0", th), ("q0", q), ("thrust", tc), ("tau_a", tau)],
                }
            })
            .collect(),
        Figure::Fig8 => {
            vec![single("fig8-pd", AutopilotKind::Pd, 0.0), single("fig8-adaptive-pd", AutopilotKind::AdaptivePd, 0.0)]
        }
        Figure::Fig9 => {
            vec![single("fig9-pd", AutopilotKind::Pd, 0.3), single("fig9-adaptive-pd", AutopilotKind::AdaptivePd, 0.3)]
        }
        Figure::Fig10 => vec![
            single("fig10-adaptive-pd", AutopilotKind::AdaptivePd, 2.5),
            single("fig10-backstepping", AutopilotKind::Backstepping, 2.5),
        ],
    }
}

/// Fig 2: `samples` values of G drawn uniformly in [G̲, Ḡ] for the step responses of Eq 58.
pub fn fig2_samples(samples: usize, seed: u64) -> Vec<f64> {
    let sets = SampleSets::case_study();
    let mut rng = Sampler::new(seed ^ fxhash(Figure::Fig2.name()));
    (0..samples).map(|_| rng.in_interval(sets.g)).collect()
}

/// FNV-1a of a name, to derive per-figure seeds.
fn fxhash(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_have_the_requested_size_and_stay_in_their_boxes() {
        let s = SampleSets::case_study();
        for fig in ["fig3", "fig4", "fig6", "fig7"] {
            let r = runs(fig, 20, 1).unwrap();
            assert_eq!(r.len(), 20);
            for run in &r {
                assert!(s.theta0.contains(run.x0.theta) && s.q0.contains(run.x0.q));
                assert!(s.tau_a.contains(run.plant.tau_a) || run.plant.tau_a == 0.0);
            }
        }
        assert_eq!(runs("fig10", 20, 1).unwrap().len(), 2);
        assert!(runs("fig11", 20, 1).is_none());
        for f in Figure::ALL {
            assert_eq!(Figure::parse(f.name()), Some(f));
            assert_eq!(f.name(), format!("fig{}", f.number()));
        }
        assert_ne!(runs("fig3", 3, 1).unwrap()[0].x0, runs("fig3", 3, 2).unwrap()[0].x0);
    }
}
