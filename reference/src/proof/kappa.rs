//! The κ synthesis's Eq 43 proved over the **whole** half-line ‖z‖ = r ≥ 0 in intervals, or
//! refused with a proved counterexample — beside `design::verify`'s samples.
//!
//! # The inequality as a polynomial
//! Eq 43 is Ḡ·α̂(r)·β*(z)·χz⁻¹(r) ≤ α*(r)/2 with (as `design::verify` evaluates it) α̂(r) = α̂0·r³,
//! β*(z) = 1/(1 + r²)², χz⁻¹(r) = r/χz0 and α*(r) = α*0·r⁴/(1 + α*1·r + α*2·r² + α*3·r³): a
//! function of r alone. For r > 0, dividing by r⁴ and multiplying by the positive denominators
//! (α*1, α*2, α*3 ≥ 0 and χz0 > 0 are checked), it holds **iff**
//!
//! ```text
//! p(r) = α*0·χz0·(1 + r²)² − 2·Ḡ·α̂0·(1 + α*1·r + α*2·r² + α*3·r³) ≥ 0,
//! ```
//!
//! and at r = 0 both sides are 0. The half-line is covered by r ∈ [0, 1] and, with s = 1/r ∈
//! [0, 1], by s⁴·p(1/s) = α*0·χz0·(1 + s²)² − 2·Ḡ·α̂0·(s⁴ + α*1·s³ + α*2·s² + α*3·s) (the same sign
//! for s > 0; s = 0 is the limit r → ∞). Branch-and-bound on each: an interval where the
//! enclosure's lower end is > 0 is proved; a point where the upper end is < 0 is a
//! **counterexample** (Eq 43 proved false at that r); otherwise halve. The design's constants
//! are the floats `design::backstepping` computed, taken as exact: the statement is about the
//! design as the code holds it.

use std::time::Instant;

use serde::Serialize;

use super::interval::Iv;
use super::schur::{Limits, Verdict};
use crate::design::backstepping::KappaDesign;

/// The result of [`prove_eq43`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Eq43Proof {
    pub verdict: Verdict,
    /// Sub-intervals evaluated (both halves of the half-line).
    pub sub_intervals: usize,
    /// The smallest lower end of p (or s⁴·p(1/s)) over the proved sub-intervals.
    pub worst_lower: f64,
    /// A proved counterexample: the point (r, or for r > 1 the float s with r = 1/s, reported as
    /// 1/s rounded), the upper end (< 0) of the reduced polynomial's enclosure there (p(r), or
    /// s⁴·p(1/s): the same sign), and Eq 43's relative margin (rhs − lhs)/(|rhs| + |lhs|) at the
    /// reported r in floating point.
    pub counterexample_r: Option<f64>,
    pub counterexample_p_hi: Option<f64>,
    pub counterexample_margin: Option<f64>,
    pub wall_s: f64,
}

/// The polynomial's coefficients (ascending powers) on r ∈ [0, 1] and on s = 1/r ∈ [0, 1].
fn polynomials(d: &KappaDesign) -> ([Iv; 5], [Iv; 5]) {
    let s = &d.section_4_3;
    let a = Iv::point(s.alpha_star0) * Iv::point(s.chi_z0);
    let b = Iv::point(2.0) * Iv::point(d.inputs.g.hi) * Iv::point(d.appendix_c.alpha_hat0);
    let (a1, a2, a3) = (Iv::point(s.alpha_star1), Iv::point(s.alpha_star2), Iv::point(s.alpha_star3));
    // a·(1 + 2r² + r⁴) − b·(1 + a1 r + a2 r² + a3 r³)
    let p = [a - b, -(b * a1), Iv::point(2.0) * a - b * a2, -(b * a3), a];
    // a·(1 + 2s² + s⁴) − b·(s⁴ + a1 s³ + a2 s² + a3 s)
    let q = [a, -(b * a3), Iv::point(2.0) * a - b * a2, -(b * a1), a - b];
    (p, q)
}

fn eval(c: &[Iv; 5], x: Iv) -> Iv {
    c.iter().rev().fold(Iv::ZERO, |acc, k| acc * x + *k)
}

/// Eq 43's relative margin at r in floating point (as `design::verify` records it).
fn margin_at(d: &KappaDesign, r: f64) -> f64 {
    let s = &d.section_4_3;
    let lhs = d.inputs.g.hi * d.appendix_c.alpha_hat0 * r.powi(3) / (1.0 + r * r).powi(2) * r / s.chi_z0;
    let rhs =
        s.alpha_star0 * r.powi(4) / (1.0 + s.alpha_star1 * r + s.alpha_star2 * r * r + s.alpha_star3 * r.powi(3)) / 2.0;
    (rhs - lhs) / (rhs.abs() + lhs.abs())
}

/// Proves Eq 43 for every r ≥ 0, or finds r where it is proved false (module doc). Undecided if
/// a constant the reduction needs has the wrong sign (α*1..3 < 0 or χz0 ≤ 0) or within `limits`.
pub fn prove_eq43(d: &KappaDesign, limits: &Limits) -> Eq43Proof {
    let t0 = Instant::now();
    let s = &d.section_4_3;
    let mut out = Eq43Proof {
        verdict: Verdict::Proved,
        sub_intervals: 0,
        worst_lower: f64::INFINITY,
        counterexample_r: None,
        counterexample_p_hi: None,
        counterexample_margin: None,
        wall_s: 0.0,
    };
    let signs_ok = [s.alpha_star1, s.alpha_star2, s.alpha_star3].iter().all(|&x| x >= 0.0) && s.chi_z0 > 0.0;
    if !signs_ok {
        out.verdict = Verdict::Undecided;
        out.wall_s = t0.elapsed().as_secs_f64();
        return out;
    }
    let (p, q) = polynomials(d);
    let mut stack = vec![(Iv { lo: 0.0, hi: 1.0 }, true), (Iv { lo: 0.0, hi: 1.0 }, false)];
    while let Some((x, in_r)) = stack.pop() {
        out.sub_intervals += 1;
        let c = if in_r { &p } else { &q };
        let e = eval(c, x);
        if e.lo > 0.0 {
            out.worst_lower = out.worst_lower.min(e.lo);
            continue;
        }
        let m = x.mid();
        let at = eval(c, Iv::point(m));
        if at.hi < 0.0 && m > 0.0 {
            let r = if in_r { m } else { 1.0 / m };
            out.verdict = Verdict::Counterexample;
            out.counterexample_r = Some(r);
            out.counterexample_p_hi = Some(at.hi);
            out.counterexample_margin = Some(margin_at(d, r));
            break;
        }
        if out.sub_intervals >= limits.max_boxes || x.width() < limits.min_rel_width || m <= x.lo || m >= x.hi {
            out.verdict = Verdict::Undecided;
            break;
        }
        stack.push((Iv { lo: m, hi: x.hi }, in_r));
        stack.push((Iv { lo: x.lo, hi: m }, in_r));
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::backstepping::{synthesize, KappaInputs, Variant};
    use crate::design::verify::verify;

    /// Each reading's verdict agrees with the sampled check: a reading the samples catch violating
    /// Eq 43 has a proved counterexample whose floating-point margin is negative; a reading
    /// without sampled violations is proved on the whole half-line.
    #[test]
    fn eq43_verdicts_match_the_samples_for_every_reading() {
        for v in Variant::ALL {
            let d = synthesize(&KappaInputs::case_study_printed(), v);
            let sampled = verify(&d, 20_000, 3).into_iter().find(|o| o.equation == "Eq 43");
            let sampled = sampled.map_or(0, |o| o.violations);
            let p = prove_eq43(&d, &Limits::default());
            if sampled > 0 {
                assert_eq!(p.verdict, Verdict::Counterexample, "{}: {p:?}", v.name());
                assert!(p.counterexample_margin.is_some_and(|m| m < 0.0), "{}: {p:?}", v.name());
            } else {
                assert_eq!(p.verdict, Verdict::Proved, "{}: {p:?}", v.name());
                assert!(p.worst_lower > 0.0);
            }
        }
        // Both outcomes occur: `paper` fails, `corrected` holds.
        let paper = prove_eq43(&synthesize(&KappaInputs::case_study_printed(), Variant::Paper), &Limits::default());
        let corr = prove_eq43(&synthesize(&KappaInputs::case_study_printed(), Variant::Corrected), &Limits::default());
        assert_eq!((paper.verdict, corr.verdict), (Verdict::Counterexample, Verdict::Proved));
    }
}
