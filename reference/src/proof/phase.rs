//! The phase margin of the held loop proved over the continuum of a box: zero exclusion on the
//! unit circle by branch-and-bound over (G, τa, frequency), polynomial arithmetic only.
//!
//! # The loop with a complex gain
//! Broken at Δc, the loop is L(z) = K·(zI − Ad)⁻¹·Bd (·z⁻¹ one step late). With a gain λ in the
//! loop (Δc = −λ·K·x) the closed loop's characteristic polynomial is **affine in λ**, because
//! Bd·K has rank one: p_λ(z) = a(z) + λ·b(z), a(z) = det(zI − Ad) (z·det(zI − Ad) late) and
//! b(z) = K·adj(zI − Ad)·Bd. In w = z − 1, with Ad − I = [[0, h, n13], [0, 0, n23], [0, 0, −e1]]
//! (the closed forms of [`super::matrix::zoh`]) and Bd = [b1, b2, b3]:
//!
//! ```text
//! a(w) = w²·(w + e1)                     (late: (w + 1)·w²·(w + e1))
//! b(w) = β2·w² + β1·w + β0,  β2 = k1·b1 + k2·b2 + k3·b3,
//!        β1 = k1·(e1·b1 + h·b2 + n13·b3) + k2·(e1·b2 + n23·b3),  β0 = k1·h·(e1·b2 + n23·b3)
//! ```
//!
//! (the solution of (wI − N)·y = Bd by back-substitution, times det(wI − N) = w²(w + e1)).
//!
//! # The phase margin as zero exclusion
//! A phase lag φ in the loop is λ = e^(−jφ). If the loop is Schur stable at λ = 1 (P1, proved
//! first) and p_λ has no root on the unit circle for any |φ| ≤ φm, it stays stable for every
//! such φ: the roots move continuously with λ and none can leave the disc without crossing the
//! circle (the degree stays n: a is monic, b of lower degree). A root on the circle at z means
//! a(z) + λ·b(z) = 0, i.e. λ = −a/b: |a| = |b| and Re(−a·b̄) = |a|·|b|·cos φ ≥ |a|·|b|·cos φm.
//! That is exactly L(z) = −e^(jφ) — the classical phase margin: every crossing |L| = 1 has its
//! phase more than φm away from −180 deg.
//!
//! The unit circle without trigonometry: the bilinear map z = (1 + s)/(1 − s) sends it to
//! s = jν, ν ∈ ℝ (ν = tan(ωh/2)); A(s) = (1 − s)^n·a(z), B(s) = (1 − s)^n·b(z) are real
//! polynomials (the same map as [`super::schur`]), and multiplying both by the same nonzero
//! factor keeps −a/b. Real coefficients make ν and −ν conjugate, and φ ↦ −φ covers them, so
//! ν ≥ 0 suffices: ν ∈ [0, 1] (ωh ≤ π/2) directly, ν ∈ [1, ∞] as μ = 1/ν ∈ [0, 1] with the
//! reversed polynomials μ^n·A(j/μ) (μ = 0 is z = −1, the Nyquist frequency).
//!
//! On a sub-box (G, τa, ν or μ) with A = Ar + j·Ai, B = Br + j·Bi enclosed as interval
//! rectangles, the sub-box is **proved** if either
//! - `modulus`: |A|² − |B|² excludes 0 (|L| ≠ 1 there), or
//! - `phase`: u = −(Ar·Br + Ai·Bi) = Re(−A·B̄) has u − cos φm·|A|² < 0 on the whole sub-box. At
//!   a crossing A = −λ·B, so |A| = |B| and u = Re(λ)·|B|² = cos φ·|A|²; with |φ| ≤ φm that gives
//!   u − cos φm·|A|² ≥ 0, which the test excludes (at A = 0 the expression is 0: not excluded).
//!   (The quartic u² − cos²φm·|A|²·|B|² is also sufficient but loses too much to the dependency
//!   between A and B.)
//!
//! Otherwise the longest relative side is halved (G and τa relative to the box, ν relative to its
//! own size, split geometrically: it enters as powers). Before the branch-and-bound, the
//! floating-point crossing phase min |arg(−L)| over |L| = 1 ([`crossing_phase_deg`], on
//! `design::margins`'s sweep) on a 9 × 9 grid of the box is looked at, and at the centre and
//! corners of a sub-box that stops an undecided run: below φm it is reported as a
//! **counterexample** (floating point: an equality |L| = 1 cannot be proved in intervals; a
//! master cannot show a phase lag either — it has no complex gain to feed).
//! cos φm is enclosed from its Taylor series with a remainder bound ([`cos_deg`]).

use std::time::Instant;

use serde::Serialize;

use super::interval::{next_up, Iv, IvError};
use super::matrix::zoh;
use super::schur::{prove_schur, Limits, LoopSpec, ParamBox, SchurProof, Verdict};
use crate::design::margins;

/// An enclosure of cos(deg·π/180) for 0 ≤ deg ≤ 90 (refused otherwise): π ∈ [PI, next_up(PI)],
/// cos x = Σ_{k<N} (−1)^k x^(2k)/(2k)! with the alternating tail bounded by x^(2N)/(2N)!.
pub fn cos_deg(deg: f64) -> Result<Iv, IvError> {
    if !(0.0..=90.0).contains(&deg) {
        return Err(IvError::Invalid(deg, deg));
    }
    let pi = Iv { lo: std::f64::consts::PI, hi: next_up(std::f64::consts::PI) };
    let x = Iv::point(deg) * pi / Iv::point(180.0);
    let x2 = x.sqr();
    const N: usize = 14;
    let mut term = Iv::ONE;
    let mut sum = Iv::ONE;
    for k in 1..N {
        term = -(term * x2) / Iv::point(((2 * k - 1) * (2 * k)) as f64);
        sum = sum + term;
    }
    let tail = (term * x2 / Iv::point(((2 * N - 1) * (2 * N)) as f64)).mag();
    let c = sum + Iv { lo: -tail, hi: tail };
    // cos ∈ [0, 1] on [0, π/2].
    Ok(Iv { lo: c.lo.max(0.0), hi: c.hi.min(1.0) })
}

/// The real polynomials A(s), B(s) (coefficients of s⁰ … sⁿ) of one sub-box (module doc).
pub fn bilinear_pair(b: &ParamBox, spec: &LoopSpec) -> Result<(Vec<Iv>, Vec<Iv>), IvError> {
    let z = zoh(b.g, b.tau, spec.h)?;
    let n = &z.ad_minus_i.0;
    let (h, n13, n23, e1) = (n[0][1], n[0][2], n[1][2], -n[2][2]);
    let [b1, b2, b3] = z.bd;
    let [k1, k2, k3] = spec.k;
    let inner = e1 * b2 + n23 * b3;
    let beta = [k1 * h * inner, k1 * (e1 * b1 + h * b2 + n13 * b3) + k2 * inner, k1 * b1 + k2 * b2 + k3 * b3];
    // a(w) coefficients w⁰ … wⁿ.
    let (qa, deg) = if spec.late {
        (vec![Iv::ZERO, Iv::ZERO, e1, Iv::ONE + e1, Iv::ONE], 4)
    } else {
        (vec![Iv::ZERO, Iv::ZERO, e1, Iv::ONE], 3)
    };
    let mut qb = vec![Iv::ZERO; deg + 1];
    qb[..3].copy_from_slice(&beta);
    Ok((bilinear(&qa), bilinear(&qb)))
}

/// Q(s) = Σ_k q_k (2s)^k (1 − s)^(n−k), coefficients of s⁰ … sⁿ (the map of [`super::schur`]).
fn bilinear(q: &[Iv]) -> Vec<Iv> {
    let n = q.len() - 1;
    let binom = |n: usize, k: usize| (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64);
    (0..=n)
        .map(|j| {
            (0..=j).fold(Iv::ZERO, |acc, k| {
                let t = q[k] * Iv::point(2f64.powi(k as i32) * binom(n - k, j - k));
                if (j - k) % 2 == 0 {
                    acc + t
                } else {
                    acc - t
                }
            })
        })
        .collect()
}

/// P(jν) = Re + j·Im for real coefficients p (s⁰ … sⁿ); `reversed`: μⁿ·P(j/μ) at ν = μ.
fn eval_jnu(p: &[Iv], nu: Iv, reversed: bool) -> (Iv, Iv) {
    let n = p.len() - 1;
    let (mut re, mut im) = (Iv::ZERO, Iv::ZERO);
    let mut pow = Iv::ONE; // nu^m
    for m in 0..=n {
        // Term k multiplies j^k; in the reversed form term k carries μ^(n−k).
        let k = if reversed { n - m } else { m };
        let t = p[k] * pow;
        match k % 4 {
            0 => re = re + t,
            1 => im = im + t,
            2 => re = re - t,
            _ => im = im - t,
        }
        pow = pow * nu;
    }
    (re, im)
}

/// The two exclusion tests on one sub-box: (|A|² − |B|², u − cos φm·|A|²).
pub fn exclusion(b: &ParamBox, spec: &LoopSpec, nu: Iv, reversed: bool, cos: Iv) -> Result<(Iv, Iv), IvError> {
    let (pa, pb) = bilinear_pair(b, spec)?;
    let (ar, ai) = eval_jnu(&pa, nu, reversed);
    let (br, bi) = eval_jnu(&pb, nu, reversed);
    let ma = ar.sqr() + ai.sqr();
    let mb = br.sqr() + bi.sqr();
    let u = -(ar * br + ai * bi);
    Ok((ma - mb, u - cos * ma))
}

fn excluded(m: Iv, p: Iv) -> bool {
    m.lo > 0.0 || m.hi < 0.0 || p.hi < 0.0
}

/// A (G, τa) point where the floating-point phase margin is below the threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PhaseCounterexample {
    pub g: f64,
    pub tau_a: f64,
    /// The floating-point crossing phase there, min |arg(−L)| over |L| = 1 (deg), and its
    /// crossover (rad/s), from `design::margins`'s sweep.
    pub phase_margin_fp_deg: f64,
    pub crossover: f64,
}

/// The result of [`prove_phase_margin`].
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseProof {
    pub verdict: Verdict,
    /// The phase margin attempted (deg; proved if `verdict` is Proved), in step or one step late.
    pub phase_deg: f64,
    pub late: bool,
    /// The nominal (λ = 1) Schur proof it rests on.
    pub nominal: SchurProof,
    /// Sub-boxes of (G, τa, ν) evaluated and proved, by the modulus and by the phase test.
    pub sub_boxes: usize,
    pub proved_boxes: usize,
    pub by_modulus: usize,
    pub by_phase: usize,
    pub max_depth: usize,
    pub counterexample: Option<PhaseCounterexample>,
    /// The sub-box (G, τa, ν or μ = 1/ν) that stopped an undecided run, and whether it is μ.
    pub undecided_box: Option<(ParamBox, Iv, bool)>,
    pub wall_s: f64,
}

/// Proves that the loop stays Schur stable with any phase lag |φ| ≤ `phase_deg` inserted at Δc
/// (a phase margin ≥ `phase_deg`) for every frozen (G, τa) in `bx`, or finds a point where the
/// floating-point phase margin is below it (module doc). Refused if τa ≤ 0, h is not positive or
/// `phase_deg` ∉ [0, 90].
pub fn prove_phase_margin(
    bx: &ParamBox,
    spec: &LoopSpec,
    phase_deg: f64,
    limits: &Limits,
) -> Result<PhaseProof, IvError> {
    let cos = cos_deg(phase_deg)?;
    let t0 = Instant::now();
    let nominal = prove_schur(bx, spec, 1.0, limits)?;
    let mut out = PhaseProof {
        verdict: Verdict::Proved,
        phase_deg,
        late: spec.late,
        nominal: nominal.clone(),
        sub_boxes: 0,
        proved_boxes: 0,
        by_modulus: 0,
        by_phase: 0,
        max_depth: 0,
        counterexample: None,
        undecided_box: None,
        wall_s: 0.0,
    };
    if nominal.verdict != Verdict::Proved {
        out.verdict = nominal.verdict;
        out.wall_s = t0.elapsed().as_secs_f64();
        return Ok(out);
    }
    // A floating-point look first: a 9 × 9 grid of the box (corners included).
    for i in 0..9 {
        for j in 0..9 {
            let u = |iv: Iv, i: usize| if i == 8 { iv.hi } else { iv.lo + (iv.hi - iv.lo) * i as f64 / 8.0 };
            let pt = ParamBox { g: Iv::point(u(bx.g, i)), tau: Iv::point(u(bx.tau, j)) };
            if let Some(c) = counterexample(&pt, spec, phase_deg) {
                out.verdict = Verdict::Counterexample;
                out.counterexample = Some(c);
                out.wall_s = t0.elapsed().as_secs_f64();
                return Ok(out);
            }
        }
    }
    let widths = [bx.g.hi - bx.g.lo, bx.tau.hi - bx.tau.lo];
    let unit = Iv { lo: 0.0, hi: 1.0 };
    let mut stack = vec![([bx.g, bx.tau, unit], true, 0usize), ([bx.g, bx.tau, unit], false, 0usize)];
    while let Some((b, reversed, depth)) = stack.pop() {
        out.sub_boxes += 1;
        out.max_depth = out.max_depth.max(depth);
        let pb = ParamBox { g: b[0], tau: b[1] };
        let (m, p) = exclusion(&pb, spec, b[2], reversed, cos)?;
        if excluded(m, p) {
            out.proved_boxes += 1;
            if m.lo > 0.0 || m.hi < 0.0 {
                out.by_modulus += 1;
            } else {
                out.by_phase += 1;
            }
            continue;
        }
        // G and τa relative to the box; ν (or μ) relative to its own size (it enters as powers,
        // so its relative width is what the enclosure loses), split geometrically.
        let rel = |i: usize| match i {
            2 => (b[2].hi - b[2].lo) / b[2].hi.max(f64::MIN_POSITIVE),
            _ if widths[i] > 0.0 => (b[i].hi - b[i].lo) / widths[i],
            _ => 0.0,
        };
        let axis = (0..3).max_by(|&i, &j| rel(i).total_cmp(&rel(j))).unwrap_or(0);
        let side = b[axis];
        let mid = match axis {
            2 if side.lo > 0.0 => (side.lo * side.hi).sqrt(),
            2 => side.hi / 16.0,
            _ => side.mid(),
        };
        if out.sub_boxes >= limits.max_boxes || rel(axis) < limits.min_rel_width || mid <= side.lo || mid >= side.hi {
            out.verdict = Verdict::Undecided;
            out.undecided_box = Some((pb, b[2], reversed));
            if let Some(c) = counterexample(&pb, spec, phase_deg) {
                out.verdict = Verdict::Counterexample;
                out.counterexample = Some(c);
            }
            break;
        }
        let (mut l, mut h) = (b, b);
        l[axis] = Iv { lo: side.lo, hi: mid };
        h[axis] = Iv { lo: mid, hi: side.hi };
        stack.push((h, reversed, depth + 1));
        stack.push((l, reversed, depth + 1));
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// The smallest |φ| with L = −e^(jφ) on the floating-point sweep of `design::margins::response`
/// (deg; ∞ if |L| never crosses 1): at each sign change of |L| − 1 between two sweep points, L
/// interpolated linearly, |φ| = |arg(−L)| ∈ [0, 180] — the quantity the proof bounds.
fn crossing_phase_deg(g: f64, tau: f64, spec: &LoopSpec) -> (f64, f64) {
    let k = spec.k.map(|x| x.mid());
    let resp = margins::response(g, tau, spec.h, k, spec.late, margins::SWEEP);
    let mut best = (f64::INFINITY, f64::NAN);
    for w in resp.windows(2) {
        let ((w0, l0), (w1, l1)) = (w[0], w[1]);
        let (m0, m1) = (l0.norm() - 1.0, l1.norm() - 1.0);
        if m0 == 0.0 || m0.signum() != m1.signum() {
            let t = if m0 == m1 { 0.0 } else { m0 / (m0 - m1) };
            let l = l0 + (l1 - l0) * t;
            let phi = (-l).arg().abs().to_degrees();
            if phi < best.0 {
                best = (phi, w0 + (w1 - w0) * t);
            }
        }
    }
    best
}

/// The sub-box's (G, τa) centre and corners: the first whose floating-point crossing phase
/// ([`crossing_phase_deg`]) is below `phase_deg`.
fn counterexample(b: &ParamBox, spec: &LoopSpec, phase_deg: f64) -> Option<PhaseCounterexample> {
    let mut points = vec![(b.g.mid(), b.tau.mid())];
    for g in [b.g.lo, b.g.hi] {
        for t in [b.tau.lo, b.tau.hi] {
            points.push((g, t));
        }
    }
    points.into_iter().find_map(|(g, t)| {
        let (phi, w) = crossing_phase_deg(g, t, spec);
        (phi < phase_deg).then_some(PhaseCounterexample { g, tau_a: t, phase_margin_fp_deg: phi, crossover: w })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::proof::matrix::Shifted;

    fn spec(k: [f64; 3], late: bool) -> LoopSpec {
        LoopSpec { k: k.map(Iv::point), h: 0.01, late }
    }

    #[test]
    fn cos_encloses_and_is_refused_outside() {
        let c = cos_deg(30.0).unwrap_or(Iv::ENTIRE).sqr();
        assert!(c.contains(0.75) && c.width() < 1e-13, "{c}");
        let c = cos_deg(60.0).unwrap_or(Iv::ENTIRE);
        assert!(c.contains(0.5) && c.width() < 1e-13, "{c}");
        assert!(cos_deg(0.0).unwrap_or(Iv::ENTIRE).contains(1.0));
        assert!(cos_deg(-1.0).is_err() && cos_deg(91.0).is_err() && cos_deg(f64::NAN).is_err());
    }

    /// a + b at λ = 1 is the closed loop's shifted characteristic polynomial (the matrix form of
    /// `schur`), mapped: the two enclosures overlap coefficient by coefficient.
    #[test]
    fn affine_form_matches_the_closed_loop_matrix() {
        let k = [2.0, 3.0, 0.4];
        for late in [false, true] {
            let sp = spec(k, late);
            let b = ParamBox { g: Iv::point(2.0), tau: Iv::point(1.5) };
            let (pa, pb) = bilinear_pair(&b, &sp).unwrap_or_default();
            let z = zoh(b.g, b.tau, sp.h).unwrap_or_else(|_| unreachable_zoh());
            let m = Shifted::new(&z, sp.k, late);
            let full = bilinear(&m.charpoly());
            assert_eq!(full.len(), pa.len());
            for ((f, a), bb) in full.iter().zip(&pa).zip(&pb) {
                let s = *a + *bb;
                assert!(s.lo <= f.hi && f.lo <= s.hi, "late {late}: {s} vs {f}");
            }
        }
    }

    fn unreachable_zoh() -> crate::proof::matrix::Zoh {
        crate::proof::matrix::Zoh { ad_minus_i: crate::proof::matrix::IMat::zeros(), bd: [Iv::ENTIRE; 3] }
    }

    /// At a point, the floating-point crossing of |L| = 1 lies where the modulus test cannot
    /// exclude it, and a ν-interval around it is excluded by the phase test only if the
    /// floating-point phase margin exceeds the threshold.
    #[test]
    fn proves_above_and_refuses_below_the_floating_point_margin() {
        // The braking set's linear gains at 10 ms on a (G, τa) point: PM ≈ 50 deg (fp).
        let k = crate::design::braking::linear_gains(0.43, 0.99, 10.0);
        let (g, t) = (2.0, 2.5);
        let m = margins::margins(g, t, 0.01, k, false);
        assert!(m.phase_margin_deg.is_finite() && m.phase_margin_deg > 10.0, "{m:?}");
        let bx = ParamBox { g: Iv::point(g), tau: Iv::point(t) };
        let below = prove_phase_margin(&bx, &spec(k, false), m.phase_margin_deg - 2.0, &Limits::default());
        let above = prove_phase_margin(&bx, &spec(k, false), m.phase_margin_deg + 2.0, &Limits::default());
        let (below, above) = (below.map(|p| p.verdict), above.map(|p| p.verdict));
        assert_eq!(below, Ok(Verdict::Proved), "{m:?}");
        assert_eq!(above, Ok(Verdict::Counterexample), "{m:?}");
    }

    /// The paper's box at 10 ms, braking gains: proved in step and one step late (figures printed).
    #[test]
    fn paper_box_phase_30_deg() {
        let bx = ParamBox { g: Iv { lo: 1.13, hi: 4.05 }, tau: Iv { lo: 2.25, hi: 2.75 } };
        let k = crate::design::braking::linear_gains(0.43, 0.99, 10.0);
        for late in [false, true] {
            let p = prove_phase_margin(&bx, &spec(k, late), 30.0, &Limits { max_boxes: 200_000, min_rel_width: 1e-9 });
            let p = p.unwrap_or_else(|e| panic!("{e}"));
            println!(
                "late {late}: {:?} {} boxes ({} modulus, {} phase), depth {}, {:.3} s, {:?}",
                p.verdict, p.sub_boxes, p.by_modulus, p.by_phase, p.max_depth, p.wall_s, p.undecided_box
            );
            assert_eq!(p.verdict, Verdict::Proved);
        }
    }
}
