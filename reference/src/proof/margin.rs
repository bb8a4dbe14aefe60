//! Margins of the held loop proved over the continuum of a box, as Schur stability with extra
//! interval parameters (no branching over frequency):
//!
//! * **gain margin** ([`prove_gain_margin`]): the loop with Δc = −k·K·x is Schur stable for every
//!   (G, τa) in the box **and every gain k in an interval** (±6 dB: k ∈ [1/2, 2]), k a third
//!   branch-and-bound dimension. That is the gain margin of the loop broken at Δc — scaling Δc
//!   in the master by k — at least the interval's ends, for every frozen (G, τa) of the box.
//! * **delay margin ≥ one step** ([`prove_one_step_delay`]): the loop with Δc one step late (the
//!   4 × 4 matrix of [`super::schur`]) is Schur stable on the box: exactly
//!   [`super::schur::prove_schur`] with `late`. (Proving the in-step and the one-step-late loop
//!   is a delay margin of at least one step at the step h; fractional delays in between are
//!   not covered.)
//! * **phase margin**: [`super::phase`] (zero exclusion on the unit circle; a master cannot show
//!   it: it has no complex gain to feed).
//!
//! The branch-and-bound is [`super::schur`]'s: on a sub-box (G, τa, k) the Liénard–Chipart
//! conditions of the shifted characteristic polynomial are enclosed with K replaced by the
//! interval k·K (k enters every entry of K; the enclosure is sound, the lost dependency only
//! costs splits); every condition > 0 proves the sub-box; a condition ≤ 0 at the sub-box's centre
//! or a corner is a counterexample; otherwise the longest side (relative to the whole box) is
//! halved.

use std::time::Instant;

use serde::Serialize;

use super::interval::{Iv, IvError};
use super::schur::{
    box_conditions, keep_worst, prove_schur, Condition, Limits, LoopSpec, ParamBox, SchurProof, Verdict,
};
use crate::design::margins;

/// ±6 dB: k ∈ [1/2, 2] (both ends exact floats).
pub const GAIN_6DB: Iv = Iv { lo: 0.5, hi: 2.0 };

/// A point (G, τa, k) where a condition is proved ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GainCounterexample {
    pub g: f64,
    pub tau_a: f64,
    /// The gain k (Δc = −k·K·x).
    pub k: f64,
    pub condition: &'static str,
    /// Upper end of the condition's point enclosure (≤ 0).
    pub condition_hi: f64,
    /// Floating-point spectral radius of A there, K scaled by k (`design::margins`).
    pub radius_fp: f64,
}

/// The result of [`prove_gain_margin`].
#[derive(Debug, Clone, PartialEq)]
pub struct GainProof {
    pub verdict: Verdict,
    /// The gain interval of the attempt.
    pub gain: Iv,
    pub late: bool,
    pub sub_boxes: usize,
    pub proved_boxes: usize,
    pub max_depth: usize,
    /// Per condition, the enclosure with the smallest lower end over the proved leaves.
    pub worst: Vec<Condition>,
    pub counterexample: Option<GainCounterexample>,
    /// The sub-box (G, τa, k) that stopped an undecided run.
    pub undecided_box: Option<(ParamBox, Iv)>,
    pub wall_s: f64,
}

impl GainProof {
    /// The proved condition closest to failing relatively ([`super::schur::decisive`]).
    pub fn decisive(&self) -> Option<Condition> {
        super::schur::decisive(&self.worst)
    }
}

fn scaled(spec: &LoopSpec, k: Iv) -> LoopSpec {
    LoopSpec { k: spec.k.map(|x| x * k), ..*spec }
}

/// Proves Schur stability of the loop with K scaled by every k ∈ `gain` for every (G, τa) in
/// `bx`, or finds a counterexample (G, τa, k), by branch-and-bound over (G, τa, k). Refused if
/// τa ≤ 0, h is not positive, or `gain` is not a finite interval.
pub fn prove_gain_margin(bx: &ParamBox, spec: &LoopSpec, gain: Iv, limits: &Limits) -> Result<GainProof, IvError> {
    if !(gain.lo.is_finite() && gain.hi.is_finite() && gain.lo <= gain.hi) {
        return Err(IvError::Invalid(gain.lo, gain.hi));
    }
    let t0 = Instant::now();
    let widths = [bx.g.hi - bx.g.lo, bx.tau.hi - bx.tau.lo, gain.hi - gain.lo];
    let mut out = GainProof {
        verdict: Verdict::Proved,
        gain,
        late: spec.late,
        sub_boxes: 0,
        proved_boxes: 0,
        max_depth: 0,
        worst: Vec::new(),
        counterexample: None,
        undecided_box: None,
        wall_s: 0.0,
    };
    let mut stack = vec![([bx.g, bx.tau, gain], 0usize)];
    while let Some((b, depth)) = stack.pop() {
        out.sub_boxes += 1;
        out.max_depth = out.max_depth.max(depth);
        let pb = ParamBox { g: b[0], tau: b[1] };
        let conds = box_conditions(&pb, &scaled(spec, b[2]), 1.0)?;
        if conds.iter().all(|c| c.enclosure.is_pos()) {
            out.proved_boxes += 1;
            keep_worst(&mut out.worst, conds);
            continue;
        }
        if let Some(c) = counterexample(&b, spec)? {
            out.verdict = Verdict::Counterexample;
            out.counterexample = Some(c);
            break;
        }
        let rel = |i: usize| if widths[i] > 0.0 { (b[i].hi - b[i].lo) / widths[i] } else { 0.0 };
        let axis = (0..3).max_by(|&i, &j| rel(i).total_cmp(&rel(j))).unwrap_or(0);
        let side = b[axis];
        let mid = side.mid();
        if out.sub_boxes >= limits.max_boxes || rel(axis) < limits.min_rel_width || mid <= side.lo || mid >= side.hi {
            out.verdict = Verdict::Undecided;
            out.undecided_box = Some((pb, b[2]));
            break;
        }
        let (mut l, mut h) = (b, b);
        l[axis] = Iv { lo: side.lo, hi: mid };
        h[axis] = Iv { lo: mid, hi: side.hi };
        stack.push((h, depth + 1));
        stack.push((l, depth + 1));
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// A point of the sub-box (centre, then the 8 corners) where a condition is proved ≤ 0.
fn counterexample(b: &[Iv; 3], spec: &LoopSpec) -> Result<Option<GainCounterexample>, IvError> {
    let mut points = vec![[b[0].mid(), b[1].mid(), b[2].mid()]];
    for i in 0..8 {
        let e = |iv: Iv, bit: usize| if i >> bit & 1 == 0 { iv.lo } else { iv.hi };
        points.push([e(b[0], 0), e(b[1], 1), e(b[2], 2)]);
    }
    for [g, tau_a, k] in points {
        let at =
            box_conditions(&ParamBox { g: Iv::point(g), tau: Iv::point(tau_a) }, &scaled(spec, Iv::point(k)), 1.0)?;
        if let Some(c) = at.iter().find(|c| c.enclosure.is_nonpos()) {
            let kk = spec.k.map(|x| x.mid() * k);
            let radius_fp = margins::spectral_radius(g, tau_a, spec.h, kk, spec.late);
            return Ok(Some(GainCounterexample {
                g,
                tau_a,
                k,
                condition: c.name,
                condition_hi: c.enclosure.hi,
                radius_fp,
            }));
        }
    }
    Ok(None)
}

/// The delay margin ≥ one step at h: the loop with Δc one step late is Schur stable on the box
/// ([`prove_schur`] with `late`, ρ = 1; `spec.late` is ignored).
pub fn prove_one_step_delay(bx: &ParamBox, spec: &LoopSpec, limits: &Limits) -> Result<SchurProof, IvError> {
    prove_schur(bx, &LoopSpec { late: true, ..*spec }, 1.0, limits)
}
