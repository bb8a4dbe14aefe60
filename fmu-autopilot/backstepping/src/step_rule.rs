//! The designs of lv_backstepping and the step rule: which sampled set a parameter set gives for
//! a step, whether that set is certified on the box at the step (lv-reference
//! `design::held_check`), the refusal naming the longest certified step, the log lines, and the
//! process-wide memos that keep a Monte Carlo from re-designing for every sample.

use lv_fmi2::ModelError;
use lv_reference::autopilot::BacksteppingLaw;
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

/// The sampled set of the rule of `gain_set` (2: scheduled; otherwise the memory-less set for
/// |Θ̃| ≤ `theta_max`).
pub(crate) fn sampled_rule(
    gain_set: i32,
    kp: f64,
    kd: f64,
    g: Interval,
    tau: Interval,
    h: f64,
    theta_max: f64,
) -> SampledDesign {
    let scheduled = gain_set == 2;
    let key = [
        f64::from(u8::from(scheduled)),
        kp,
        kd,
        g.lo,
        g.hi,
        tau.lo,
        tau.hi,
        h,
        if scheduled { 0.0 } else { theta_max },
    ];
    SAMPLED.get_or(&key, || {
        if scheduled {
            design_scheduled(kp, kd, g, tau, h, SAMPLED_MARGIN)
        } else {
            design_sampled_for(kp, kd, g, tau, h, SAMPLED_MARGIN, theta_max)
        }
    })
}

pub(crate) fn sampled_design(p: &Params, kp: f64, kd: f64, g: Interval, tau: Interval, h: f64) -> SampledDesign {
    sampled_rule(p.gain_set, kp, kd, g, tau, h, p.theta_err_max)
}

pub(crate) fn sampled_for(p: &Params, kp: f64, kd: f64, h: f64) -> Result<SampledDesign, ModelError> {
    let (g, tau) = design_box(p)?;
    check_domain(g, tau, h).map_err(|e| {
        ModelError::Message(format!(
            "communication step h = {h} s is outside the domain of the sampled-loop design [{}, {}] s (gain_set = 0, \
             gains = 0): use a step in that range, or gains = 1 with kappa_sampled_manual_1 ({e})",
            H_DOMAIN.lo, H_DOMAIN.hi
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
        limit: p.delta_c_limit == 1,
        brake: s.brake.map(|b| b.accel),
    }
}

/// The step rule: the set `s` designed for step `s.h` must pass lv-reference's held-loop check on
/// the box from |Θ̃0| = theta_err_max (design::held_check; memoized per process). Otherwise the
/// step is refused, naming it, the box and the longest step that is certified there.
pub(crate) fn certify(p: &Params, kp: f64, kd: f64, s: &SampledDesign) -> Result<HeldCheck, ModelError> {
    let law = sampled_law(p, kp, kd, s);
    let check = check_memo(&law, s.g, s.tau_a, s.h, p.theta_err_max);
    if check.certified {
        return Ok(check);
    }
    let law_for = |h: f64| sampled_law(p, kp, kd, &sampled_rule(p.gain_set, kp, kd, s.g, s.tau_a, h, p.theta_err_max));
    let longest = longest_certified_step(law_for, s.g, s.tau_a, p.theta_err_max, H_DOMAIN.lo, s.h);
    let hint = format!(
        "a narrower box, a smaller theta_err_max{}, or gains = 1 with your own gains",
        if p.delta_c_limit == 1 { "" } else { ", delta_c_limit = 1" }
    );
    let longest = longest_step_text(longest, H_DOMAIN.lo, s.h, &hint);
    Err(ModelError::Message(format!(
        "communication step h = {} s is not certified for gain_set = {} on the box G in [{}, {}] s^-2, tau_a in \
         [{}, {}] s (delta_max = {} rad, |theta - theta_c| <= theta_err_max = {} rad): {}; {longest}",
        s.h,
        p.gain_set,
        s.g.lo,
        s.g.hi,
        s.tau_a.lo,
        s.tau_a.hi,
        p.delta_max,
        p.theta_err_max,
        check.describe()
    )))
}

/// Why the default gain set is the default (logged at initialization).
pub(crate) fn gain_set_message(p: &Params) -> String {
    let which = match p.gain_set {
        0 => "memory-less sampled set (gain_set = 0)",
        1 => "paper kappa (gain_set = 1, continuous time only)",
        _ => "scheduled sampled set (gain_set = 2)",
    };
    format!(
        "gain set in effect: {which}{}; the default is gain_set = {DEFAULT_GAIN_SET} with delta_c_limit = 1 because \
         it is the set certified over the widest range of steps (paper's box: every step up to 0.05 s from 190 deg, \
         the memory-less set only up to 10.2 ms) and the limit keeps |delta| <= delta_max at all times",
        if p.gain_set != 1 && p.delta_c_limit == 1 {
            ", command limit |delta_c| <= delta_max"
        } else {
            ", no command limit"
        }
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
    ];
    CHECKS.get_or(&key, || check_held(law, g, tau, h, theta0))
}

pub(crate) fn design_message(what: &str, s: &SampledDesign) -> String {
    let safe_from = if s.scheduled {
        "inner loop independent of the attitude error".to_string()
    } else {
        format!("|theta - theta_c| <= {:.4} rad", s.theta_max)
    };
    format!(
        "{what}: {} for h = {} s on G in [{}, {}] s^-2, tau_a in [{}, {}] s, {safe_from}: \
         kappa_sampled_1 = {:.6} ({}), worst spectral radius {:.6} at G = {:.4}, tau_a = {:.4} s (decay {:.4}/s, \
         about {:.1} s from {:.3} rad to 1e-3), inner multiplier at B = {:.2}: {:.4}",
        if s.scheduled { "scheduled sampled set (gain_set = 2)" } else { "sampled set" },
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
