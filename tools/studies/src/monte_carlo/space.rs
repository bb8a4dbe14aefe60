//! A sample space of its own instead of a case-study set (`lvfmu certify`): a box over
//! [Θ̃0, Q0, G, τa] on the constant-G plant (`Plant::constant_g(G, τa)`) or, with
//! [`Space::g_profile`], on a G(t) of Eq 56's shape starting at the sampled G ([`program_plant`]),
//! flown with any command (a constant Θc, the pitch program). Θ̃0 is the initial attitude error:
//! Θ0 = Θc(0) + Θ̃0.

use lv_reference::params::{Interval, VehicleData};
use lv_reference::plant::{Plant, PlantState};
use lv_reference::scenario::{Run, Sampler};

/// The parameters of a [`Space`], in order (runs.csv's columns after `id`).
pub const SPACE_PARAMS: [&str; 4] = ["theta_err0", "q0", "G", "tau_a"];

/// A box over [Θ̃0 (rad), Q0 (rad/s), G (s⁻²), τa (s)] and the run every point is made from.
#[derive(Debug, Clone)]
pub struct Space {
    /// The command, duration, criterion, autopilot and vehicle (its Δ̄) of every run; its id is
    /// the prefix of the runs' ids (`<id>-s<i>` for samples, `<id>-c<k>` for corners).
    pub template: Run,
    /// The box, in the order of [`SPACE_PARAMS`].
    pub bounds: [Interval; 4],
    /// `Some(G box)`: every run flies [`program_plant`]'s G(t) from its sampled G (kept in the
    /// box); `None`: the constant-G plant.
    pub g_profile: Option<Interval>,
}

/// The relative rates of Eq 56 (lc_rate/lc0, −I_rate/I0) and the ratio G(tf)/G(0) they give.
pub(crate) fn eq56_rates() -> (f64, f64, f64) {
    let v = VehicleData::case_study();
    let (el, ei) = (v.lc_rate / v.lc0, -v.i_rate / v.i0);
    (el, ei, (1.0 + el * v.tf) / (1.0 - ei * v.tf))
}

/// The plant of a pitch-program run at (G0, τa): G(t) of the module doc over [0, `t_end`], inside
/// `g` (the box's G), Δ̄ = `delta_max`.
pub fn program_plant(g0: f64, tau_a: f64, delta_max: f64, g: Interval, t_end: f64) -> Plant {
    let (el, ei, ratio56) = eq56_rates();
    let ratio = ratio56.min(g.hi / g0).max(1.0);
    // (1 + s·el·T)/(1 − s·ei·T) = ratio.
    let s = ((ratio - 1.0) / (t_end * (el + ratio * ei))).clamp(0.0, 1.0);
    let mut p = Plant::time_varying(VehicleData::case_study().thrust_nominal, tau_a);
    let v = &mut p.vehicle;
    v.delta_max = delta_max;
    v.lc0 = 1.0;
    v.lc_rate = s * el;
    v.i0 = v.lc0 * p.thrust / g0;
    v.i_rate = -s * ei * v.i0;
    p
}

/// The largest |Ġ| (s⁻³) of [`program_plant`]'s G(t) on [0, `t_end`] over G0 on a 1001-point
/// grid of `g` (G0 between grid points gives a value between its neighbours' to first order).
/// G = G0·(1 + s·εl·t)/(1 − s·εI·t) rises with Ġ = G0·s·(εl + εI)/(1 − s·εI·t)², largest at t_end.
pub fn program_rate_max(g: Interval, t_end: f64) -> f64 {
    let (el, ei, ratio56) = eq56_rates();
    (0..=1000)
        .map(|i| {
            let g0 = g.lerp(i as f64 / 1000.0);
            let ratio = ratio56.min(g.hi / g0).max(1.0);
            let s = ((ratio - 1.0) / (t_end * (el + ratio * ei))).clamp(0.0, 1.0);
            g0 * s * (el + ei) / (1.0 - s * ei * t_end).powi(2)
        })
        .fold(0.0, f64::max)
}

impl Space {
    /// The run at `params` ([`SPACE_PARAMS`] order), named `id`.
    pub fn run_at(&self, params: &[f64], id: String) -> Run {
        let t = &self.template;
        let dm = t.plant.vehicle.delta_max;
        let plant = match self.g_profile {
            Some(g) => program_plant(params[2], params[3], dm, g, t.t_end),
            None => {
                let mut p = Plant::constant_g(params[2], params[3]);
                p.vehicle.delta_max = dm;
                p
            }
        };
        Run {
            id,
            plant,
            x0: PlantState { theta: t.command.theta_c(0.0) + params[0], q: params[1], ..Default::default() },
            sample: SPACE_PARAMS.iter().copied().zip(params.iter().copied()).collect(),
            ..t.clone()
        }
    }

    /// `n` points drawn uniformly in the box by lv-reference's seeded sampler, each parameter in
    /// [`SPACE_PARAMS`] order: the same seed gives the same points whatever the template, so two
    /// spaces over the same box fly the same vehicles and initial states.
    pub fn points(bounds: &[Interval; 4], n: usize, seed: u64) -> Vec<[f64; 4]> {
        let mut rng = Sampler::new(seed);
        (0..n).map(|_| bounds.map(|b| rng.in_interval(b))).collect()
    }

    /// The runs at [`Space::points`].
    pub fn runs(&self, n: usize, seed: u64) -> Vec<Run> {
        let id = &self.template.id;
        Self::points(&self.bounds, n, seed)
            .iter()
            .enumerate()
            .map(|(i, p)| self.run_at(p, format!("{id}-s{i}")))
            .collect()
    }

    /// The 2^4 corners of the box (corner k takes the upper bound of parameter j where bit j of
    /// k is set).
    pub fn corners(&self) -> Vec<Run> {
        let id = &self.template.id;
        super::search::box_corners(&self.bounds)
            .into_iter()
            .enumerate()
            .map(|(k, p)| self.run_at(&p, format!("{id}-c{k:02}")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lv_reference::guidance::{Command, PitchProgram};
    use lv_reference::scenario::{AutopilotKind, T_REGULATION};
    use lv_reference::sim::Convergence;

    /// With a G profile every run (samples, corners, and `run_at` as the worst-case search calls
    /// it) flies G(t) from its sampled G, rising and inside the box; without, a constant G.
    #[test]
    fn the_g_profile_reaches_every_run() {
        let mut s = space(Command::Constant(0.0));
        let g = s.bounds[2];
        assert!(s.corners().iter().all(|r| r.plant.g_of_t(0.0) == r.plant.g_of_t(r.t_end)));
        s.g_profile = Some(g);
        s.template.t_end = 575.0;
        let runs: Vec<Run> =
            s.runs(5, 3).into_iter().chain(s.corners()).chain([s.run_at(&[0.1, 0.0, 1.5, 2.5], "x".into())]).collect();
        for r in &runs {
            let (g0, g1) = (r.plant.g_of_t(0.0), r.plant.g_of_t(r.t_end));
            assert!((g0 - r.sample[2].1).abs() < 1e-12 * g0, "{}: G(0) = {g0}", r.id);
            assert!(g1 <= g.hi * (1.0 + 1e-12) && (g1 > g0 || g0 >= g.hi * (1.0 - 1e-12)), "{}: {g0} -> {g1}", r.id);
        }
    }

    fn space(command: Command) -> Space {
        let mut plant = Plant::constant_g(2.0, 2.5);
        plant.vehicle.delta_max = 0.1;
        Space {
            template: Run {
                id: "x".into(),
                autopilot: AutopilotKind::Backstepping,
                plant,
                command,
                x0: PlantState::default(),
                t_end: T_REGULATION,
                convergence: Convergence::regulation(),
                sample: Vec::new(),
            },
            bounds: [
                Interval::new(-3.0, 3.0),
                Interval::new(-0.1, 0.1),
                Interval::new(1.0, 4.0),
                Interval::new(2.0, 3.0),
            ],
            g_profile: None,
        }
    }

    /// Points inside the box and reproducible; corners on it, all distinct; Θ0 = Θc(0) + Θ̃0;
    /// the template's Δ̄ kept.
    #[test]
    fn points_corners_and_initial_attitude() {
        let s = space(Command::Program(PitchProgram::default()));
        let a = s.runs(50, 3);
        assert_eq!(a, s.runs(50, 3));
        for r in &a {
            for ((_, x), b) in r.sample.iter().zip(&s.bounds) {
                assert!(b.contains(*x), "{x} outside {b:?}");
            }
            assert!((r.x0.theta - (10f64.to_radians() + r.sample[0].1)).abs() < 1e-15);
            assert_eq!(r.plant.vehicle.delta_max, 0.1);
            assert_eq!(r.plant.tau_a, r.sample[3].1);
        }
        let c = s.corners();
        assert_eq!(c.len(), 16);
        for (k, r) in c.iter().enumerate() {
            for (j, ((_, x), b)) in r.sample.iter().zip(&s.bounds).enumerate() {
                assert_eq!(*x, if k >> j & 1 == 1 { b.hi } else { b.lo });
            }
        }
        let constant = space(Command::Constant(0.0)).runs(50, 3);
        for (p, q) in a.iter().zip(&constant) {
            assert_eq!(p.sample, q.sample);
            assert_eq!(q.x0.theta, q.sample[0].1);
        }
    }
}
