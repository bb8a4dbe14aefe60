//! Communication step sizes of the co-simulation: fixed, or a piecewise-constant schedule.

use anyhow::{anyhow, bail, Result};

/// Communication step sizes.
#[derive(Debug, Clone, PartialEq)]
pub enum StepPolicy {
    /// t_k = k·h.
    Fixed(f64),
    /// (t_i, h_i) sorted by t_i, t_0 = 0: from t_i on the step is h_i.
    Schedule(Vec<(f64, f64)>),
}

impl StepPolicy {
    /// Parses `t0:h0,t1:h1,…` (t0 must be 0).
    pub fn parse_schedule(s: &str) -> Result<StepPolicy> {
        let mut v = Vec::new();
        for part in s.split(',') {
            let (t, h) = part.split_once(':').ok_or_else(|| anyhow!("--step-schedule `{part}`: expected t:h"))?;
            let t: f64 = t.trim().parse().map_err(|_| anyhow!("--step-schedule `{part}`: bad time"))?;
            let h: f64 = h.trim().parse().map_err(|_| anyhow!("--step-schedule `{part}`: bad step"))?;
            if !(h.is_finite() && h > 0.0 && t.is_finite()) {
                bail!("--step-schedule `{part}`: expected a finite time and a step > 0");
            }
            v.push((t, h));
        }
        if v.first().map(|x| x.0) != Some(0.0) || v.windows(2).any(|w| w[1].0 <= w[0].0) {
            bail!("--step-schedule `{s}`: times must start at 0 and increase");
        }
        Ok(StepPolicy::Schedule(v))
    }

    /// The smallest step of the policy.
    pub fn min_step(&self) -> f64 {
        match self {
            StepPolicy::Fixed(h) => *h,
            StepPolicy::Schedule(v) => v.iter().map(|x| x.1).fold(f64::INFINITY, f64::min),
        }
    }

    pub(super) fn h_at(&self, t: f64) -> f64 {
        match self {
            StepPolicy::Fixed(h) => *h,
            StepPolicy::Schedule(v) => v.iter().rev().find(|x| x.0 <= t + 1e-12).map_or(v[0].1, |x| x.1),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_parse() {
        assert_eq!(
            StepPolicy::parse_schedule("0:0.001,10:0.01").ok(),
            Some(StepPolicy::Schedule(vec![(0.0, 0.001), (10.0, 0.01)]))
        );
        assert!(StepPolicy::parse_schedule("1:0.01").is_err());
        assert!(StepPolicy::parse_schedule("0:0.01,0:0.1").is_err());
        assert!(StepPolicy::parse_schedule("0:-1").is_err());
        let s = StepPolicy::parse_schedule("0:0.001,10:0.01").unwrap_or(StepPolicy::Fixed(1.0));
        assert_eq!(s.h_at(5.0), 0.001);
        assert_eq!(s.h_at(10.0), 0.01);
        assert_eq!(s.min_step(), 0.001);
    }
}
