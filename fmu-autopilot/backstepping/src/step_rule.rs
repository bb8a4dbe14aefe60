//! The designs of lv_backstepping and the step rule: which sampled set a parameter set gives for
//! a step, whether that set is certified on the box at the step (lv-reference
//! `design::held_check`), the refusal naming the longest certified step, the log lines, and the
//! process-wide memos that keep a Monte Carlo from re-designing for every sample.

use lv_fmu_core::ModelError;
use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::design::braking::design_braking;
use lv_reference::design::held_check::{check_held, longest_certified_step, longest_step_text, HeldCheck, SampledLaw};
use lv_reference::design::sampled::{check_domain, design_sampled_for, design_scheduled, SampledDesign, H_DOMAIN};
use lv_reference::params::Interval;

use crate::{Design, Params, DEFAULT_GAIN_SET, H_PROVISIONAL, SAMPLED_MARGIN};

/// The box of the parameters, checked together (the single values were checked by their rules).
pub(crate) fn design_box(p: &Params) -> Result<(Interval, Interval), ModelError> {
    let (g, tau) = (Interval::new(p.G_min, p.G_max), Interval::new(p.tau_a_min, p.tau_a_max));
    // The step is checked at the first fmi2DoStep: pass one inside the domain here.
    check_domain(g, tau, H_PROVISIONAL).map_err(|e| ModelError::Message(e.to_string()))?;
    Ok((g, tau))
}

/// The sampled set of the rule of `gain_set` for the box `bx` = (G, τa) and step `h` (2:
/// scheduled; 3: the lag-aware braking set for |Θ̃| ≤ `theta_max` and Δ̄ = `delta_max`;
/// otherwise the memory-less set for |Θ̃| ≤ `theta_max`).
pub(crate) fn sampled_rule(
    gain_set: i32,
    kp: f64,
    kd: f64,
    bx: (Interval, Interval),
    h: f64,
    theta_max: f64,
    delta_max: f64,
) -> SampledDesign {
    let (g, tau) = bx;
    let rule = match gain_set {
        2 | 3 => gain_set,
        _ => 0,
    };
    // Only the inputs the rule's design reads (the scheduled set reads neither bound, the
    // memory-less set not Δ̄).
    let key = [
        f64::from(rule),
        kp,
        kd,
        g.lo,
        g.hi,
        tau.lo,
        tau.hi,
        h,
        if rule == 2 { 0.0 } else { theta_max },
        if rule == 3 { delta_max } else { 0.0 },
    ];
    SAMPLED.get_or(&key, || match rule {
        2 => design_scheduled(kp, kd, g, tau, h, SAMPLED_MARGIN),
        3 => design_braking(kp, kd, g, tau, h, delta_max, theta_max),
        _ => design_sampled_for(kp, kd, g, tau, h, SAMPLED_MARGIN, theta_max),
    })
}

pub(crate) fn sampled_design(p: &Params, kp: f64, kd: f64, g: Interval, tau: Interval, h: f64) -> SampledDesign {
    sampled_rule(p.gain_set, kp, kd, (g, tau), h, p.theta_err_max, p.delta_max)
}

pub(crate) fn sampled_for(p: &Params, kp: f64, kd: f64, h: f64) -> Result<SampledDesign, ModelError> {
    let (g, tau) = design_box(p)?;
    check_domain(g, tau, h).map_err(|e| {
        ModelError::Message(format!(
            "communication step h = {h} s is outside the domain of the sampled-loop design [{}, {}] s (gain_set = {}, \
             gains = 0): use a step in that range, or gains = 1 with kappa_sampled_manual_1{} ({e})",
            H_DOMAIN.lo,
            H_DOMAIN.hi,
            p.gain_set,
            if p.gain_set == 3 { " and brake_accel_manual" } else { "" }
        ))
    })?;
    Ok(sampled_design(p, kp, kd, g, tau, h))
}

/// The sampled law a design `s` gives with the parameters `p` (gain_set, Δ̄, delta_c_limit).
pub(crate) fn sampled_law(p: &Params, kp: f64, kd: f64, s: &SampledDesign) -> SampledLaw {
    let mut kappa = [0.0; 10];
    kappa[0] = s.kappa_1;
    SampledLaw {
        law: BacksteppingLaw { kp, kd, kappa, delta_max: p.delta_max },
        scheduled: s.scheduled,
        limit: p.delta_c_limit == 1 || s.brake.is_some(),
        brake: s.brake.map(|b| b.accel),
    }
}

/// The step rule: the set `s` designed for step `s.h` must pass lv-reference's held-loop check on
/// the box from |Θ̃0| = theta_err_max (design::held_check; memoized per process). Otherwise the
/// step is refused, naming it, the box and the longest step that is certified there.
pub(crate) fn certify(p: &Params, kp: f64, kd: f64, s: &SampledDesign) -> Result<HeldCheck, ModelError> {
    // The braking set's held loop linearised at z = 0 must be stable on its grid of the box, with
    // Δc in its step and one step late (design::braking), before its corners are run.
    if let Some(b) = s.brake {
        if !(b.radius_in_step < 1.0 && b.radius_late < 1.0) {
            return Err(not_certified(
                p,
                s,
                format!(
                    "the held loop linearised at theta = theta_c is unstable (spectral radius {:.6} with delta_c in \
                     its step, {:.6} one step late; worst at G = {} s^-2, tau_a = {} s); use a shorter step or a \
                     narrower box",
                    b.radius_in_step, b.radius_late, s.worst_g, s.worst_tau_a
                ),
            ));
        }
    }
    let law = sampled_law(p, kp, kd, s);
    let check = check_memo(&law, s.g, s.tau_a, s.h, p.theta_err_max);
    if check.certified {
        return Ok(check);
    }
    let law_for = |h: f64| sampled_law(p, kp, kd, &sampled_design(p, kp, kd, s.g, s.tau_a, h));
    let longest = longest_certified_step(law_for, s.g, s.tau_a, p.theta_err_max, H_DOMAIN.lo, s.h);
    let hint = format!(
        "a narrower box, a smaller theta_err_max{}, or gains = 1 with your own gains",
        if p.delta_c_limit == 1 || s.brake.is_some() { "" } else { ", delta_c_limit = 1" }
    );
    let longest = longest_step_text(longest, H_DOMAIN.lo, s.h, &hint);
    Err(not_certified(p, s, format!("{}; {longest}", check.describe())))
}

/// The step rule's refusal of the set `s`: the step, the gain set, the box, Δ̄, theta_err_max, and why.
fn not_certified(p: &Params, s: &SampledDesign, why: String) -> ModelError {
    ModelError::Message(format!(
        "communication step h = {} s is not certified for gain_set = {} on the box G in [{}, {}] s^-2, tau_a in \
         [{}, {}] s (delta_max = {} rad, |theta - theta_c| <= theta_err_max = {} rad): {why}",
        s.h, p.gain_set, s.g.lo, s.g.hi, s.tau_a.lo, s.tau_a.hi, p.delta_max, p.theta_err_max
    ))
}

/// Why the default gain set is the default (logged at initialization).
pub(crate) fn gain_set_message(p: &Params) -> String {
    let which = match p.gain_set {
        0 => "memory-less sampled set (gain_set = 0)",
        1 => "paper kappa (gain_set = 1, continuous time only)",
        2 => "scheduled sampled set (gain_set = 2)",
        _ => "lag-aware braking set (gain_set = 3)",
    };
    let limit = match p.gain_set {
        3 => ", |delta_c| <= delta_max always",
        1 => ", no command limit",
        _ if p.delta_c_limit == 1 => ", command limit |delta_c| <= delta_max",
        _ => ", no command limit",
    };
    format!(
        "gain set in effect: {which}{limit}; the default is gain_set = {DEFAULT_GAIN_SET} because it is the set that \
         flies smoothly in every master: |delta_c| <= delta_max for every input, so |delta| <= delta_max also with \
         delta_c one step late (libcosim, Ecos), where the scheduled set's inner loop (gain per step about 1.6) \
         bangs +-delta_max at every step; and its square-root braking curve brakes in time from 180 deg, where the \
         straight switching line of Eq 34 overshoots by 56-113 deg on the paper's box; certified at every step up \
         to 0.05 s there, its corners also run with delta_c one step late"
    )
}

/// Process-wide memos of the designs and checks (a Monte Carlo re-initializes the same FMU
/// thousands of times with the same parameters; a design costs about 18 ms, a check 17 ms at
/// 10 ms): the key is the bits of every input, so a hit returns what the computation would.
mod memo {
    use std::sync::Mutex;

    /// A small memo (the last [`CAPACITY`] keys).
    pub struct Memo<V> {
        items: Mutex<Vec<(Vec<u64>, V)>>,
    }

    const CAPACITY: usize = 32;

    impl<V: Clone> Memo<V> {
        pub const fn new() -> Self {
            Memo { items: Mutex::new(Vec::new()) }
        }

        /// The value for `key`, computed by `f` on a miss (outside the lock).
        pub fn get_or(&self, key: &[f64], f: impl FnOnce() -> V) -> V {
            let key: Vec<u64> = key.iter().map(|x| x.to_bits()).collect();
            let found = {
                let items = self.items.lock().unwrap_or_else(|e| e.into_inner());
                items.iter().find(|(k, _)| *k == key).map(|(_, v)| v.clone())
            };
            if let Some(v) = found {
                return v;
            }
            let v = f();
            let mut items = self.items.lock().unwrap_or_else(|e| e.into_inner());
            if items.len() >= CAPACITY {
                items.remove(0);
            }
            items.push((key, v.clone()));
            v
        }
    }
}

pub(crate) static CHECKS: memo::Memo<HeldCheck> = memo::Memo::new();
pub(crate) static SAMPLED: memo::Memo<SampledDesign> = memo::Memo::new();
pub(crate) static DESIGNS: memo::Memo<Result<Design, String>> = memo::Memo::new();

/// [`check_held`], memoized.
pub(crate) fn check_memo(law: &SampledLaw, g: Interval, tau: Interval, h: f64, theta0: f64) -> HeldCheck {
    let l = &law.law;
    let key = [
        l.kp,
        l.kd,
        l.kappa[0],
        l.delta_max,
        g.lo,
        g.hi,
        tau.lo,
        tau.hi,
        h,
        theta0,
        f64::from(u8::from(law.scheduled)),
        f64::from(u8::from(law.limit)),
        law.brake.unwrap_or(0.0),
    ];
    CHECKS.get_or(&key, || check_held(law, g, tau, h, theta0))
}

pub(crate) fn design_message(what: &str, s: &SampledDesign) -> String {
    let (set, safe_from) = match (&s.brake, s.scheduled) {
        (Some(b), _) => (
            "lag-aware braking set (gain_set = 3)",
            format!(
                "|theta - theta_c| <= {:.4} rad, braking curve at brake_accel = {:.6} rad/s2 (alpha = {:.4} of \
                 G_min sin(delta_max), half-turn time {:.3} s), |delta_c| <= delta_max always; linearised held loop: \
                 worst radius {:.6} with delta_c in its step, {:.6} one step late",
                s.theta_max, b.accel, b.alpha, b.turn_time, b.radius_in_step, b.radius_late
            ),
        ),
        (None, true) => {
            ("scheduled sampled set (gain_set = 2)", "inner loop independent of the attitude error".to_string())
        }
        (None, false) => ("sampled set", format!("|theta - theta_c| <= {:.4} rad", s.theta_max)),
    };
    format!(
        "{what}: {set} for h = {} s on G in [{}, {}] s^-2, tau_a in [{}, {}] s, {safe_from}: \
         kappa_sampled_1 = {:.6} ({}), worst spectral radius {:.6} at G = {:.4}, tau_a = {:.4} s (decay {:.4}/s, \
         about {:.1} s from {:.3} rad to 1e-3), inner multiplier at B = {:.2}: {:.4}",
        s.h,
        s.g.lo,
        s.g.hi,
        s.tau_a.lo,
        s.tau_a.hi,
        s.kappa_1,
        s.limited_by,
        s.spectral_radius_z0,
        s.worst_g,
        s.worst_tau_a,
        s.decay_rate,
        s.settling_estimate,
        s.theta_max,
        s.b_max,
        s.inner_multiplier_at_b_max
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step rule refuses a braking design whose linearised held loop is unstable on the
    /// box's grid (in step or one step late), naming the gain set and the radii; the designed
    /// default passes.
    #[test]
    fn an_unstable_linearised_braking_loop_is_refused() {
        let v = lv_fmu_core::Values::start(crate::model_info());
        let p = Params::read(&v).map_err(|e| e.to_string());
        assert!(p.is_ok(), "{p:?}");
        let Ok(p) = p else { return };
        let (g, tau) = (Interval::new(p.G_min, p.G_max), Interval::new(p.tau_a_min, p.tau_a_max));
        let (kp, kd) = (0.43, 0.99);
        let s = design_braking(kp, kd, g, tau, 0.01, p.delta_max, p.theta_err_max);
        assert!(certify(&p, kp, kd, &s).is_ok());
        for (r_in, r_late) in [(1.0, 0.99), (0.99, 1.3), (f64::NAN, 0.5)] {
            let mut bad = s;
            if let Some(b) = bad.brake.as_mut() {
                b.radius_in_step = r_in;
                b.radius_late = r_late;
            }
            let e = certify(&p, kp, kd, &bad).map(|_| ()).map_err(|e| e.to_string());
            let msg = e.err().unwrap_or_default();
            assert!(
                msg.contains("gain_set = 3") && msg.contains("linearised") && msg.contains("one step late"),
                "{msg}"
            );
        }
    }
}
