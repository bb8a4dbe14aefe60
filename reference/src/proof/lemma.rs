//! The deflection lemma of the default law, proved in intervals over the box's τa range at a
//! step h: with |Δc| ≤ Δ̄ held over a step, |Δ| ≤ Δ̄ stays true.
//!
//! # The statement
//! The actuator τa·Δ̇ = Δc − Δ with Δc held over [t_k, t_k + h] gives, for s ∈ [0, h],
//!
//! ```text
//! Δ(t_k + s) = Δc + (Δ_k − Δc)·a(s),   a(s) = e^(−s/τa),
//!            = a(s)·Δ_k + (1 − a(s))·Δc,
//! ```
//!
//! so Δ_{k+1} = Δ(t_k + h) with a = e^(−h/τa). **Proved here** (outward-rounded intervals,
//! [`super::interval::Iv::exp`] without libm): for every τa in the box, the enclosure of
//! a = e^(−h/τa) lies inside [0, 1], and so does the enclosure of a(s) for every s ∈ [0, h]
//! (a(s) ∈ e^(−[0, h]/τa) = [e^(−h/τ̲a), 1]).
//!
//! **The algebra** (exact, no intervals needed once 0 ≤ a ≤ 1 is proved): for each fixed a ∈ [0, 1],
//! Δ_{k+1} is a convex combination of Δ_k and Δc, hence
//! |Δ_{k+1}| ≤ a·|Δ_k| + (1 − a)·|Δc| ≤ a·Δ̄ + (1 − a)·Δ̄ = Δ̄ whenever |Δ_k|, |Δc| ≤ Δ̄.
//! A naive interval evaluation a·[−Δ̄, Δ̄] + (1 − a)·[−Δ̄, Δ̄] with a as an interval [a̲, ā]
//! gives (ā − a̲ + 1)·Δ̄ > Δ̄: the dependency (the same a in both terms) is what the convexity
//! argument handles; the report gives that naive bound beside the proof for comparison.
//!
//! By induction from |Δ_0| ≤ Δ̄, |Δ| ≤ Δ̄ at every time (between the steps too), for every frozen
//! or time-varying τa(t) in the box (each step's a has its own value in [0, 1]).
//!
//! **One step late** changes nothing: the plant then holds the previous step's command, which
//! satisfies the same |Δc| ≤ Δ̄; the convex combination is the same.
//!
//! **Hypothesis, not proved here**: |Δc| ≤ Δ̄ at every step — the braking set's command is
//! clipped to ±Δ̄ by construction (lv_backstepping's output `delta_c` is limited to Δ̄).

use std::time::Instant;

use serde::Serialize;

use super::interval::{Iv, IvError};

/// The result of [`prove_deflection_lemma`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LemmaProof {
    /// 0 ≤ a ≤ 1 proved for a = e^(−h/τa) and for a(s), s ∈ [0, h], over the whole τa box.
    pub proved: bool,
    /// The enclosure of a = e^(−h/τa) over the τa box.
    pub a_lo: f64,
    pub a_hi: f64,
    /// The enclosure of a(s) = e^(−s/τa) over s ∈ [0, h] and the τa box.
    pub a_within_lo: f64,
    pub a_within_hi: f64,
    /// The convexity bound |Δ_{k+1}| ≤ Δ̄ (rad) and, for comparison, the naive interval bound
    /// (ā − a̲ + 1)·Δ̄ rounded up (what intervals alone give, losing the dependency).
    pub bound_rad: f64,
    pub naive_bound_rad: f64,
    pub wall_s: f64,
}

/// Proves 0 ≤ e^(−h/τa) ≤ 1 (and within the step) over `tau` (τa > 0) at step `h` > 0; the
/// lemma's bound is then Δ̄ (`delta_max`) by the convexity argument (module doc).
pub fn prove_deflection_lemma(tau: Iv, h: f64, delta_max: f64) -> Result<LemmaProof, IvError> {
    let t0 = Instant::now();
    if tau.lo.is_nan() || tau.lo <= 0.0 {
        return Err(IvError::DivisorContainsZero(tau));
    }
    if !h.is_finite() || h <= 0.0 {
        return Err(IvError::Invalid(h, h));
    }
    if !delta_max.is_finite() || delta_max <= 0.0 {
        return Err(IvError::Invalid(delta_max, delta_max));
    }
    let x = Iv::point(h).checked_div(tau)?;
    let a = (-x).exp();
    // a(s) = e^(−s/τa) decreases in s: over s ∈ [0, h] it lies in [a(h), a(0)] = [a, e^0].
    let within = a.hull(Iv::ZERO.exp());
    let inside = |iv: Iv| iv.lo >= 0.0 && iv.hi <= 1.0;
    let d = Iv { lo: -delta_max, hi: delta_max };
    let naive = a * d + (Iv::ONE - a) * d;
    Ok(LemmaProof {
        proved: inside(a) && inside(within),
        a_lo: a.lo,
        a_hi: a.hi,
        a_within_lo: within.lo,
        a_within_hi: within.hi,
        bound_rad: delta_max,
        naive_bound_rad: naive.mag(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
