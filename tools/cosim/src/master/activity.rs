//! [`Activity`]: what the actuator was commanded over a co-simulation, accumulated at **every**
//! communication point (never from the recorded rows): the total variation and the reversals of
//! clip(Δc) = sat_Δ̄(Δc), the command the actuator receives (the plant clips Δc to ±Δ̄), over the
//! whole run and after the run settled (after the last point outside the 0.5 deg band,
//! [`lv_reference::sim::SETTLE_BAND`]).
//!
//! A **reversal** is counted when clip(Δc) moves back by more than [`REVERSAL_DEAD_BAND`] from
//! its extremum since the previous reversal — the sign changes of the increment, increments of
//! the same sign summed and a change of direction counted once it exceeds the dead band (so
//! round-off and the slow drift of tracking near the equilibrium are not reversals).

use lv_reference::sim::SETTLE_BAND;

/// Dead band of a reversal, rad (1e-6 rad = 5.7e-5 deg: far below any actuator's resolution,
/// far above the round-off of Δc).
pub const REVERSAL_DEAD_BAND: f64 = 1e-6;

/// The direction changes of a signal with a dead band.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reversals {
    /// −1, 0 (no direction yet), +1.
    dir: i8,
    /// The extremum in the current direction (the first value while `dir` = 0).
    ext: f64,
    count: usize,
    /// Total variation.
    tv: f64,
    last: f64,
}

impl Reversals {
    fn start(u: f64) -> Self {
        Self { dir: 0, ext: u, count: 0, tv: 0.0, last: u }
    }

    fn push(&mut self, u: f64) {
        self.tv += (u - self.last).abs();
        self.last = u;
        let d = u - self.ext;
        match self.dir {
            0 if d.abs() > REVERSAL_DEAD_BAND => (self.dir, self.ext) = (if d > 0.0 { 1 } else { -1 }, u),
            0 => {}
            s if d * f64::from(s) >= 0.0 => self.ext = u,
            _ if d.abs() > REVERSAL_DEAD_BAND => {
                self.count += 1;
                (self.dir, self.ext) = (-self.dir, u);
            }
            _ => {}
        }
    }
}

/// The actuator activity of one run (angles in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Activity {
    /// Δ̄ of the run's plant (the clip).
    pub delta_max: f64,
    /// Points observed.
    pub points: usize,
    /// max |Δc| as the autopilot output it (before the clip), rad.
    pub max_abs_delta_c: f64,
    whole: Option<Reversals>,
    settled: Option<Reversals>,
}

impl Activity {
    /// Nothing observed, for a plant with deflection limit `delta_max`.
    pub fn new(delta_max: f64) -> Self {
        Self { delta_max, points: 0, max_abs_delta_c: 0.0, whole: None, settled: None }
    }

    /// One communication point: the attitude error Θ − Θc there and the Δc applied from it on.
    pub fn observe(&mut self, error: f64, delta_c: f64) {
        self.points += 1;
        self.max_abs_delta_c = self.max_abs_delta_c.max(delta_c.abs());
        let u = delta_c.clamp(-self.delta_max, self.delta_max);
        match &mut self.whole {
            Some(w) => w.push(u),
            None => self.whole = Some(Reversals::start(u)),
        }
        // Outside the band (or not finite): the settled part starts again from here.
        if error.is_nan() || error.abs() > SETTLE_BAND {
            self.settled = Some(Reversals::start(u));
        } else if let Some(s) = &mut self.settled {
            s.push(u);
        } else {
            self.settled = Some(Reversals::start(u));
        }
    }

    /// Total variation of clip(Δc) over the run, rad.
    pub fn total_variation(&self) -> f64 {
        self.whole.map_or(0.0, |w| w.tv)
    }

    /// Reversals of clip(Δc) over the run.
    pub fn reversals(&self) -> usize {
        self.whole.map_or(0, |w| w.count)
    }

    /// Total variation after the last point outside the 0.5 deg band, rad.
    pub fn total_variation_settled(&self) -> f64 {
        self.settled.map_or(0.0, |w| w.tv)
    }

    /// Reversals after the last point outside the 0.5 deg band.
    pub fn reversals_settled(&self) -> usize {
        self.settled.map_or(0, |w| w.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A braking turn 0 → +Δ̄ → −Δ̄ → 0: TV 4Δ̄, two reversals; round-off below the dead band is
    /// no reversal; the settled part starts after the last point outside the band.
    #[test]
    fn a_turn_is_two_reversals_and_four_delta_max() {
        let dm = 0.1;
        let mut a = Activity::new(dm);
        let mut push = |e: f64, u: f64| a.observe(e, u);
        for k in 0..=10 {
            push(1.0, 0.3 * f64::from(k) / 10.0); // clipped at 0.1 from k = 4 on
        }
        for k in 0..=20 {
            push(1.0, 0.1 - 0.01 * f64::from(k));
        }
        for k in 0..=10 {
            push(0.0, -0.1 + 0.01 * f64::from(k) + if k % 2 == 0 { 1e-8 } else { 0.0 });
        }
        assert!((a.total_variation() - 0.4).abs() < 1e-6, "{}", a.total_variation());
        assert_eq!(a.reversals(), 2);
        assert!((a.total_variation_settled() - 0.1).abs() < 1e-6, "{}", a.total_variation_settled());
        assert_eq!(a.reversals_settled(), 0);
        assert_eq!(a.max_abs_delta_c, 0.3);
    }
}
