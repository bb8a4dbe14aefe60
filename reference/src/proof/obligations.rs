//! The κ synthesis's proof obligations of Appendices A-C and Eq 25 proved in intervals over a
//! stated bounded domain, or refused with a proved counterexample — beside `design::verify`'s
//! samples (Eq 43 has its own proof over the whole half-line: [`super::kappa`]).
//!
//! # The obligations and how each is reduced
//! With σ of Eq 35, Φ(r) = ∫₀ʳ σ (Eq 36), ra = kp·Θ̃, rb = kp·Θ̃ + kd·Q, ‖z‖ = √(Θ̃² + Q²):
//!
//! | obligation | inequality (lhs ≤ rhs) |
//! |---|---|
//! | Eq A.1 | α°0‖z‖²/(1 + α°1‖z‖) ≤ V°(z, G) = G(Φ(ra) + Φ(rb)) + kp Q² |
//! | Eq A.9 | V°(z, G) ≤ ᾱ°0 ‖z‖² |
//! | Eq B.1 | α°_B(‖z‖) = α°0_B‖z‖²/(1 + α°1_B‖z‖²) ≤ W0 = G kp Q (σ(rb) − σ(ra)) + G² kd σ(rb)² |
//! | Eq 40 | ∂V°/∂z · fz(z, v*(z), G) ≤ −α°_B(‖z‖) |
//! | Eq 42 | \|V° · ∂V°/∂Q\| ≤ α̂0 ‖z‖³ (Vz = V°²/2) |
//! | Eq 25 | (2/b̃0)(η0(t) + η1(γz(t))) ≤ κ(t), t = \|y\| |
//!
//! **Eq 40** uses fz = (Q, G·sin(sat(v*(z)))) with v*(z) = −arcsin σ(rb) (Eq 38). Since
//! |σ| < sin Δ̄ (arctan < π/2) and Δ̄ < π/2, arcsin σ(rb) ∈ (−Δ̄, Δ̄): the saturation is inactive
//! and sin(sat(v*)) = −σ(rb) exactly. With ∂V°/∂Θ̃ = G kp (σ(ra) + σ(rb)) and ∂V°/∂Q =
//! G kd σ(rb) + 2 kp Q, the product expands exactly to G kp Q (σ(ra) − σ(rb)) − G² kd σ(rb)²,
//! which is what is enclosed: it is −W0 of Eq B.1, so Eq 40 holds exactly where Eq B.1 does
//! (the paper's Eq 39), and its proof is Eq B.1's on the same boxes — the two rows differ only by
//! the lemma and the expansion. (Enclosing the unexpanded product does not converge in 10⁵
//! boxes: its two G kp Q σ(rb) terms cancel, and interval arithmetic cannot see that.)
//!
//! **The (Θ̃, Q, G) obligations** (A.1, A.9, B.1, 40, 42) are proved by branch-and-bound over
//! the domain r̲ ≤ ‖z‖∞ ≤ r̄ (four rectangles around the excluded square), G ∈ [G̲, Ḡ]; the
//! default domain is the sampler's, r̲ = 10⁻³, r̄ = 10³ (it contains √2·r̲ ≤ ‖z‖ ≤ r̄). Near z = 0
//! both sides vanish to second order, so a ball around 0 is left out (stated, not proved).
//! σ and Φ are enclosed at the two ends of their argument's interval (σ is increasing, Φ even
//! and increasing in |r|), so the only overestimation is the dependency between Θ̃, Q and G,
//! which splitting removes. σ, Φ need arctan and ln(1 + x) ([`super::elementary`], no libm)
//! and sin Δ̄ (its Taylor series with the alternating remainder, [`super::saturation::sin_point`]).
//!
//! **Eq 25** is tight at t → 0 to first order (κ1 is the leading coefficient of the bound it
//! must exceed), so no interval evaluation of rhs − lhs can decide it near 0. It is proved for
//! **every** t = |y| ≥ 0 coefficientwise: γz(t) ≤ γz1*·t + γz2*·t² with the exact γz1* = γz′(0)
//! and γz2* (√(A + Bt²) ≤ √A + √B·t, √B = E), η0 and η1 have coefficients ≥ 0, so the bound is
//! at most Σ ci tⁱ with ci the coefficients of (2/b̃0)(η0 + η1∘(γz1* t + γz2* t²)), and κi ≥ ci
//! (ci's enclosure) for every i proves κ(t) ≥ lhs(t). Where that fails, rhs − lhs is rewritten
//! exactly as t·F(t), F(t) = (κ1 − L1) + t·H(t) with L1 = (2/b̃0)(η01 + η11·γz′(0)) and H free of
//! cancellation (√(A + Bt²) − √A = Bt²/(√(A + Bt²) + √A)), and F is enclosed over t ∈ [0, t̄]
//! (t̄ = 10³ by default) by branch-and-bound — a counterexample, or a proof on that bounded range.
//! Rounded to nearest, κ1 lies inside the enclosure of L1 and neither decides; hence
//! `design::backstepping::KAPPA_ROUND_UP`.
//!
//! The design's constants are the floats `design::backstepping` computed, taken as exact (as in
//! [`super::kappa`]): the statement is about the design as the code holds it.

use std::time::Instant;

use super::interval::{Iv, IvError};
use super::saturation::{abs, asin_iv, increasing, sin_iv, Consts};
use super::schur::{Limits, Verdict};
use super::search::{branch_and_bound, mig, proof_of, ring, undecided, ObligationDomain, ObligationProof};
use crate::design::backstepping::KappaDesign;

/// The five (Θ̃, Q, G) obligations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ZObligation {
    A1,
    A9,
    B1,
    E40,
    E42,
}

impl ZObligation {
    const ALL: [ZObligation; 5] =
        [ZObligation::A1, ZObligation::A9, ZObligation::B1, ZObligation::E40, ZObligation::E42];
    fn label(self) -> (&'static str, &'static str) {
        match self {
            ZObligation::A1 => ("Eq A.1", "α°(‖z‖) <= V°(z,G)"),
            ZObligation::A9 => ("Eq A.9", "V°(z,G) <= ᾱ°0 ‖z‖²"),
            ZObligation::B1 => ("Eq B.1", "α°_B(‖z‖) <= W0(z,G)"),
            ZObligation::E40 => ("Eq 40", "∂V°/∂z·fz(z,v*(z),G) <= −α°_B(‖z‖)"),
            ZObligation::E42 => ("Eq 42", "|∂Vz/∂Q(z,G)| <= α̂0 ‖z‖³"),
        }
    }

    /// Enclosures of (lhs, rhs) over the box (Θ̃, Q, G).
    fn sides(self, d: &KappaDesign, k: &Consts, b: &[Iv; 3]) -> Result<(Iv, Iv), IvError> {
        let [th, q, g] = *b;
        let ra = k.kp * th;
        let rb = k.kp * th + k.kd * q;
        let n2 = th.sqr() + q.sqr();
        let n = n2.sqrt()?;
        let v0 = || -> Result<Iv, IvError> { Ok(g * (k.phi(ra)? + k.phi(rb)?) + k.kp * q.sqr()) };
        let alpha_b = || {
            let (a0, a1) = (Iv::point(d.appendix_b.alpha0), Iv::point(d.appendix_b.alpha1));
            // α0 m/(1 + α1 m) is increasing in m = ‖z‖² ≥ 0.
            increasing(n2, |m| a0 * m / (Iv::ONE + a1 * m))
        };
        Ok(match self {
            ZObligation::A1 => {
                let (a0, a1) = (Iv::point(d.appendix_a.alpha0), Iv::point(d.appendix_a.alpha1));
                // α0 r²/(1 + α1 r) is increasing in r ≥ 0 (α0, α1 > 0).
                (increasing(n, |r| a0 * r.sqr() / (Iv::ONE + a1 * r)), v0()?)
            }
            ZObligation::A9 => (v0()?, Iv::point(d.appendix_a.alpha0_up) * n2),
            ZObligation::B1 => {
                let (sa, sb) = (k.sigma(ra), k.sigma(rb));
                let w0 = g * k.kp * q * (sb - sa) + g.sqr() * k.kd * sb.sqr();
                (alpha_b(), w0)
            }
            ZObligation::E40 => {
                // ∂V°/∂z·fz with fz = (Q, −G σ(rb)) (the saturation of v* is inactive), expanded
                // exactly: G kp (σa + σb) Q − (G kd σb + 2 kp Q) G σb = G kp Q (σa − σb) − G² kd σb²
                // (module doc): one occurrence of G kp Q σb instead of two that cancel.
                let (sa, sb) = (k.sigma(ra), k.sigma(rb));
                (g * k.kp * q * (sa - sb) - g.sqr() * k.kd * sb.sqr(), -alpha_b())
            }
            ZObligation::E42 => {
                let sb = k.sigma(rb);
                let dv_dq = g * k.kd * sb + Iv::point(2.0) * k.kp * q;
                (abs(v0()? * dv_dq), Iv::point(d.appendix_c.alpha_hat0) * n.powi(3))
            }
        })
    }
}

/// The obligations [`prove_obligation`] knows, in the order [`prove_obligations`] reports them.
pub const OBLIGATIONS: [&str; 7] = ["Eq A.1", "Eq A.9", "Eq B.1", "Eq 40", "Eq 42", "Eq 52", "Eq 25"];

/// What the reductions assume of the design and the domain; a design or domain that breaks it is
/// not attempted (Undecided, the reason as its domain): the monotone enclosures of α°(r) and
/// α°_B need α°0, α°1 ≥ 0 (no pole), Eq 25's bound needs √B = E and γz ≥ 0 (αz0, αz1, χz0 > 0),
/// σ needs 0 < Δ̄ ≤ 1 < π/2 (also the lemma that the saturation of v* is inactive).
fn preconditions(d: &KappaDesign, dom: &ObligationDomain) -> Result<(), String> {
    let (a, b, s) = (&d.appendix_a, &d.appendix_b, &d.section_4_3);
    let named = [
        ("α°0 (Eq A.7)", a.alpha0),
        ("α°1 (Eq A.7)", a.alpha1),
        ("ᾱ°0 (Eq A.9)", a.alpha0_up),
        ("α°0_B (Eq B.1)", b.alpha0),
        ("α°1_B (Eq B.1)", b.alpha1),
        ("α̂0 (Eq 42)", d.appendix_c.alpha_hat0),
        ("αz0", s.alpha_z0),
        ("αz1", s.alpha_z1),
        ("ᾱz0", s.alpha_z0_up),
        ("χz0", s.chi_z0),
        ("kp", d.inputs.kp),
        ("kd", d.inputs.kd),
        ("G_min", d.inputs.g.lo),
        ("tau_a_min", d.inputs.tau_a.lo),
    ];
    if let Some((n, v)) = named.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
        return Err(format!("not attempted: {n} = {v} (the reductions need it finite and > 0)"));
    }
    if !(d.inputs.g.lo <= d.inputs.g.hi && d.inputs.tau_a.lo <= d.inputs.tau_a.hi) {
        return Err("not attempted: the design's G or tau_a range is empty".into());
    }
    let dm = d.inputs.delta_max;
    if !(dm > 0.0 && dm <= 1.0) {
        return Err(format!("not attempted: delta_max = {dm} rad (needs 0 < delta_max <= 1)"));
    }
    let (z0, z1, y1) = (dom.z_min, dom.z_max, dom.y_max);
    if !(z0 > 0.0 && z0 < z1 && z1.is_finite() && y1 > 0.0 && y1.is_finite()) {
        return Err(format!(
            "not attempted: domain z_min = {z0}, z_max = {z1}, y_max = {y1} (needs 0 < z_min < z_max and 0 < y_max, finite)"
        ));
    }
    Ok(())
}

/// Proves every obligation of [`OBLIGATIONS`] on `dom` (module doc).
pub fn prove_obligations(d: &KappaDesign, dom: &ObligationDomain, limits: &Limits) -> Vec<ObligationProof> {
    OBLIGATIONS.iter().filter_map(|e| prove_obligation(d, e, dom, limits)).collect()
}

/// Proves one obligation (`equation` one of [`OBLIGATIONS`]; None for any other label).
pub fn prove_obligation(
    d: &KappaDesign,
    equation: &str,
    dom: &ObligationDomain,
    limits: &Limits,
) -> Option<ObligationProof> {
    if let Err(why) = preconditions(d, dom) {
        let (eq, st) = match equation {
            "Eq 25" => ("Eq 25", "(2/b̃0)(η0(y) + η1(γz(y))) <= κ(y)"),
            "Eq 52" => ("Eq 52", "|q̃(z,y,G,τa)| <= η0(|y|) + η1(‖z‖)"),
            _ => ZObligation::ALL.into_iter().find(|o| o.label().0 == equation)?.label(),
        };
        let mut p = undecided(eq, st);
        p.domain = why;
        return Some(p);
    }
    if equation == "Eq 25" {
        return Some(prove_eq25(d, dom, limits));
    }
    let consts = Consts::new(d);
    if equation == "Eq 52" {
        return Some(match &consts {
            Ok(k) => prove_eq52(d, k, dom, limits),
            Err(_) => undecided("Eq 52", "|q̃(z,y,G,τa)| <= η0(|y|) + η1(‖z‖)"),
        });
    }
    let ob = ZObligation::ALL.into_iter().find(|o| o.label().0 == equation)?;
    let t0 = Instant::now();
    let (r0, r1) = (dom.z_min, dom.z_max);
    let g = Iv { lo: d.inputs.g.lo, hi: d.inputs.g.hi };
    let ring = ring(r0, r1, |th, q| [th, q, g]);
    let domain = format!("{r0:e} <= ‖z‖∞ <= {r1:e} (so every √2·{r0:e} <= ‖z‖ <= {r1:e}), G in [{}, {}]", g.lo, g.hi);
    let g_mid = g.mid();
    let split = |b: &[Iv; 3]| {
        let scale = mig(b[0]).max(mig(b[1])).max(r0);
        let w = [b[0].width() / scale, b[1].width() / scale, b[2].width() / g_mid];
        (0..3).max_by(|&i, &j| w[i].total_cmp(&w[j])).unwrap_or(0)
    };
    let (equation, statement) = ob.label();
    let Ok(k) = &consts else {
        return Some(undecided(equation, statement));
    };
    let outcome = branch_and_bound(ring, ["theta_err", "q", "G"], limits, |b| ob.sides(d, k, b), split);
    Some(proof_of(equation, statement, domain, outcome, t0))
}

/// Eq 52: |q̃(z, y, G, τa)| ≤ η0(|y|) + η1(‖z‖) with q̃ of Eq 49, over (Θ̃, Q) in the ring,
/// |y| ≤ y_max, G and τa in the box. q̃ is written as `design::verify` evaluates it:
/// δ = v* + β y, S = sin(sat(δ)), fz = (Q, G S), β = (1 + ‖z‖²)⁻², and
/// q̃ = −(v*/τa + ∂v*/∂z·fz + (∂β/∂z·fz)·y)/β − y/τa.
fn prove_eq52(d: &KappaDesign, k: &Consts, dom: &ObligationDomain, limits: &Limits) -> ObligationProof {
    let t0 = Instant::now();
    let (r0, r1, ym) = (dom.z_min, dom.z_max, dom.y_max);
    let g = Iv { lo: d.inputs.g.lo, hi: d.inputs.g.hi };
    let tau = Iv { lo: d.inputs.tau_a.lo, hi: d.inputs.tau_a.hi };
    let dm = d.inputs.delta_max;
    let y = Iv { lo: -ym, hi: ym };
    let ring = ring(r0, r1, |th, q| [th, q, y, g, tau]);
    let p = Iv::point;
    let sides = |b: &[Iv; 5]| -> Result<(Iv, Iv), IvError> {
        let [th, q, y, g, tau] = *b;
        let n2 = th.sqr() + q.sqr();
        let one_n2 = Iv::ONE + n2;
        let rr = k.kp * th + k.kd * q;
        let sg = k.sigma(rr);
        let v_star = -asin_iv(sg)?;
        // β = 1/(1 + n²)², so 1/β = (1 + n²)² and ∂β/∂z·f / β = −4 (Θ̃ f1 + Q f2)/(1 + n²).
        let inv_beta = one_n2.sqr();
        let delta = v_star + y / inv_beta;
        let sat = Iv { lo: delta.lo.clamp(-dm, dm), hi: delta.hi.clamp(-dm, dm) };
        let s = sin_iv(sat)?;
        let f2 = g * s;
        let u = (rr / k.c).sqr();
        let sigma_prime = Iv::ONE / (Iv::ONE + u);
        let dv = -(sigma_prime / (Iv::ONE - sg.sqr()).sqrt()?);
        let dvf = dv * (k.kp * q + k.kd * f2);
        let dbf_over_beta = -(p(4.0) * (th * q + q * f2) / one_n2);
        let q_tilde = -((v_star * inv_beta + y) / tau) - dvf * inv_beta - dbf_over_beta * y;
        let n = n2.sqrt()?;
        let ay = abs(y);
        let dd = &d.appendix_d;
        let eta0 = ay * (p(dd.eta01) + ay * (p(dd.eta02) + ay.sqr() * p(dd.eta04)));
        let eta1 = n * (p(dd.eta11) + n * (p(dd.eta12) + n * (p(dd.eta13) + n * (p(dd.eta14) + n * p(dd.eta15)))));
        Ok((abs(q_tilde), eta0 + eta1))
    };
    let (g_mid, t_mid) = (g.mid(), tau.mid());
    let split = |b: &[Iv; 5]| {
        let scale = mig(b[0]).max(mig(b[1])).max(r0);
        let ys = mig(b[2]).max(r0);
        let w =
            [b[0].width() / scale, b[1].width() / scale, b[2].width() / ys, b[3].width() / g_mid, b[4].width() / t_mid];
        (0..5).max_by(|&i, &j| w[i].total_cmp(&w[j])).unwrap_or(0)
    };
    let outcome = branch_and_bound(ring, ["theta_err", "q", "y", "G", "tau_a"], limits, sides, split);
    let domain =
        format!("{r0:e} <= ‖z‖∞ <= {r1:e}, |y| <= {ym:e}, G in [{}, {}], τa in [{}, {}]", g.lo, g.hi, tau.lo, tau.hi);
    proof_of("Eq 52", "|q̃(z,y,G,τa)| <= η0(|y|) + η1(‖z‖)", domain, outcome, t0)
}

/// The pieces of Eq 25's exact rewriting (module doc) as intervals.
struct Eq25 {
    kappa: [Iv; 10],
    two_over_b0: Iv,
    eta: [Iv; 8],
    /// A = 4 αz0 √ᾱz0, B = αz1² ᾱz0 χz0², χz0/(2αz0), αz1 √ᾱz0 χz0.
    a: Iv,
    b: Iv,
    chi_2a0: Iv,
    e: Iv,
}

impl Eq25 {
    fn new(d: &KappaDesign) -> Result<Eq25, IvError> {
        let s = &d.section_4_3;
        let p = Iv::point;
        let au_sqrt = p(s.alpha_z0_up).sqrt()?;
        let dd = &d.appendix_d;
        Ok(Eq25 {
            kappa: std::array::from_fn(|i| p(d.kappa[i])),
            two_over_b0: p(2.0) / p(dd.b0),
            eta: [dd.eta01, dd.eta02, dd.eta04, dd.eta11, dd.eta12, dd.eta13, dd.eta14, dd.eta15].map(p),
            a: p(4.0) * p(s.alpha_z0) * au_sqrt,
            b: p(s.alpha_z1).sqr() * p(s.alpha_z0_up) * p(s.chi_z0).sqr(),
            chi_2a0: p(s.chi_z0) / (p(2.0) * p(s.alpha_z0)),
            e: p(s.alpha_z1) * au_sqrt * p(s.chi_z0),
        })
    }
    /// The coefficients c1…c10 (index 0 holds c1) of (2/b̃0)(η0(t) + η1(γz1*·t + γz2*·t²)) with
    /// γz1* = χz0√A/(2αz0) = γz′(0) and γz2* = 2·χz0/(2αz0)·E exact (intervals): the polynomial
    /// bound of Eq 46 the κ of Eq 54 expand, with its constants enclosed instead of rounded.
    fn bound_coefficients(&self) -> Result<[Iv; 10], IvError> {
        let [e01, e02, e04, e11, e12, e13, e14, e15] = self.eta;
        let gamma = [Iv::ZERO, self.chi_2a0 * self.a.sqrt()?, Iv::point(2.0) * self.chi_2a0 * self.e];
        let mut poly = [Iv::ZERO; 11];
        let mut power = [Iv::ZERO; 11];
        power[0] = Iv::ONE;
        for e in [e11, e12, e13, e14, e15] {
            let mut next = [Iv::ZERO; 11];
            for (i, &pi) in power.iter().enumerate() {
                for (j, &gj) in gamma.iter().enumerate() {
                    if i + j <= 10 {
                        next[i + j] = next[i + j] + pi * gj;
                    }
                }
            }
            power = next;
            for (acc, p) in poly.iter_mut().zip(power.iter()) {
                *acc = *acc + e * *p;
            }
        }
        poly[1] = poly[1] + e01;
        poly[2] = poly[2] + e02;
        poly[4] = poly[4] + e04;
        Ok(std::array::from_fn(|i| self.two_over_b0 * poly[i + 1]))
    }
    /// Every η and κ coefficient is ≥ 0 (the monotonicity the coefficientwise proof uses).
    fn signs_ok(&self) -> bool {
        self.eta.iter().chain(self.kappa.iter()).all(|c| c.lo >= 0.0) && self.two_over_b0.lo > 0.0
    }
    /// κ1 − L1.
    fn leading(&self) -> Result<Iv, IvError> {
        let [e01, _, _, e11, ..] = self.eta;
        let gz1 = self.chi_2a0 * self.a.sqrt()?;
        Ok(self.kappa[0] - self.two_over_b0 * (e01 + e11 * gz1))
    }
    /// F(t) = (κ1 − L1) + t·H(t) over an interval t ≥ 0 (rhs − lhs = t·F(t)), and lhs/t for
    /// the relative margin.
    fn f(&self, t: Iv) -> Result<(Iv, Iv), IvError> {
        let [e01, e02, e04, e11, e12, e13, e14, e15] = self.eta;
        let root = (self.a + self.b * t.sqr()).sqrt()?;
        // g(t) = γz(t)/t.
        let gt = self.chi_2a0 * (root + self.e * t);
        let x = t * gt;
        let tail = e12 + x * (e13 + x * (e14 + x * e15));
        let h_kappa = self.kappa[1..].iter().rev().fold(Iv::ZERO, |acc, k| acc * t + *k);
        let h_bound = self.two_over_b0
            * (e02
                + e04 * t.sqr()
                + e11 * self.chi_2a0 * (self.b * t / (root + self.a.sqrt()?) + self.e)
                + gt.sqr() * tail);
        let f = self.leading()? + t * (h_kappa - h_bound);
        let lhs_t = self.two_over_b0 * (e01 + e02 * t + e04 * t.powi(3) + gt * (e11 + x * tail));
        Ok((f, lhs_t))
    }
}

fn prove_eq25(d: &KappaDesign, dom: &ObligationDomain, limits: &Limits) -> ObligationProof {
    let t0 = Instant::now();
    let mut out = undecided("Eq 25", "(2/b̃0)(η0(y) + η1(γz(y))) <= κ(y)");
    out.domain = format!("0 < |y| <= {:e} (the whole interval, 0 included in the limit)", dom.y_max);
    let Ok(e) = Eq25::new(d) else {
        out.wall_s = t0.elapsed().as_secs_f64();
        return out;
    };
    // For every t ≥ 0: γz(t) ≤ γz1*·t + γz2*·t² (√(A + Bt²) ≤ √A + √B·t and √B = E exactly), η1
    // is increasing (coefficients ≥ 0), so lhs(t) ≤ Σ ci tⁱ; κ(t) − Σ ci tⁱ = Σ (κi − ci) tⁱ ≥ 0
    // where every κi ≥ ci. That proves Eq 25 for every y, not only |y| ≤ y_max.
    if e.signs_ok() {
        if let Ok(c) = e.bound_coefficients() {
            let gaps: Vec<Iv> = e.kappa.iter().zip(&c).map(|(k, c)| *k - *c).collect();
            if gaps.iter().all(|g| g.lo >= 0.0) {
                out.verdict = Verdict::Proved;
                out.domain = "every y (coefficientwise: κi >= the enclosure of each coefficient of the bound)".into();
                out.sub_boxes = 10;
                out.worst_relative_margin =
                    gaps.iter().zip(&e.kappa).map(|(g, k)| g.lo / k.hi).fold(f64::INFINITY, f64::min);
                out.wall_s = t0.elapsed().as_secs_f64();
                return out;
            }
        }
    }
    // Otherwise branch-and-bound on |y| ≤ y_max. rhs − lhs = t·F(t) has the sign of F for t > 0: decide on F, with (lhs/t, rhs/t) for the
    // relative margin (their difference is F). A counterexample is a box centre t > 0.
    let sides = |b: &[Iv; 1]| -> Result<(Iv, Iv), IvError> {
        let (f, lhs_t) = e.f(b[0])?;
        Ok((lhs_t, lhs_t + f))
    };
    let (verdict, boxes, worst, cx, cx_hi) =
        branch_and_bound(vec![[Iv { lo: 0.0, hi: dom.y_max }]], ["y"], limits, sides, |_| 0);
    out.verdict = verdict;
    // rhs − lhs = t·F at the counterexample t > 0 (the search bounded F).
    out.counterexample_hi = match &cx {
        Some(pt) => e.f(Iv::point(pt[0].1)).ok().map(|(f, _)| (Iv::point(pt[0].1) * f).hi).or(cx_hi),
        None => None,
    };
    out.counterexample = cx;
    out.sub_boxes = boxes;
    out.worst_relative_margin = worst;
    out.wall_s = t0.elapsed().as_secs_f64();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::backstepping::{synthesize, KappaInputs, Variant};
    use crate::design::verify::verify;

    fn limits() -> Limits {
        Limits { max_boxes: 400_000, min_rel_width: 1e-9 }
    }

    /// Every obligation is proved for the two readings the docs compare (`paper`, the default of
    /// `lvfmu design`, and `corrected`), as the samples say (no violation in either).
    #[test]
    fn every_obligation_is_proved_for_paper_and_corrected() {
        for v in [Variant::Paper, Variant::Corrected] {
            let d = synthesize(&KappaInputs::case_study_printed(), v);
            let proofs = prove_obligations(&d, &ObligationDomain::default(), &limits());
            assert_eq!(proofs.len(), OBLIGATIONS.len());
            for p in &proofs {
                assert_eq!(p.verdict, Verdict::Proved, "{}: {p:?}", v.name());
                assert!(p.worst_relative_margin > 0.0, "{}: {p:?}", v.name());
            }
            let sampled = verify(&d, 5_000, 11);
            for p in &proofs {
                let s = sampled.iter().find(|o| o.equation == p.equation).map(|o| o.violations);
                assert_eq!(s, Some(0), "{} {}", v.name(), p.equation);
            }
        }
    }

    /// Each obligation can fail: a design with one constant moved the wrong way is refused with
    /// a proved counterexample, and the sampler sees the same obligation violated.
    #[test]
    fn each_obligation_refuses_a_design_that_breaks_it() {
        let base = synthesize(&KappaInputs::case_study_printed(), Variant::Corrected);
        type Break = fn(&mut KappaDesign);
        let cases: [(&str, Break); 7] = [
            ("Eq A.1", |d| d.appendix_a.alpha0 *= 100.0),
            ("Eq A.9", |d| d.appendix_a.alpha0_up /= 10.0),
            ("Eq B.1", |d| d.appendix_b.alpha0 *= 1e3),
            ("Eq 40", |d| d.appendix_b.alpha0 *= 1e3),
            ("Eq 42", |d| d.appendix_c.alpha_hat0 /= 100.0),
            ("Eq 52", |d| {
                let e = &mut d.appendix_d;
                let all = [&mut e.eta01, &mut e.eta02, &mut e.eta04, &mut e.eta11, &mut e.eta12, &mut e.eta13];
                for c in all.into_iter().chain([&mut e.eta14, &mut e.eta15]) {
                    *c /= 100.0;
                }
            }),
            ("Eq 25", |d| d.kappa.iter_mut().for_each(|k| *k *= 0.99)),
        ];
        for (eq, brk) in cases {
            let mut d = base.clone();
            brk(&mut d);
            let p = prove_obligation(&d, eq, &ObligationDomain::default(), &limits()).expect("known label");
            assert_eq!(p.verdict, Verdict::Counterexample, "{eq}: {p:?}");
            assert!(p.counterexample.is_some() && p.counterexample_hi.is_some_and(|h| h < 0.0), "{eq}: {p:?}");
            let sampled = verify(&d, 20_000, 5).into_iter().find(|o| o.equation == eq).map_or(0, |o| o.violations);
            assert!(sampled > 0, "{eq}: the sampler does not see the broken design");
        }
    }

    /// A design or domain the reductions do not cover is not attempted, and says why.
    #[test]
    fn outside_the_reductions_nothing_is_claimed() {
        let base = synthesize(&KappaInputs::case_study_printed(), Variant::Corrected);
        let mut neg = base.clone();
        neg.appendix_a.alpha1 = -1.0;
        let p = prove_obligation(&neg, "Eq A.1", &ObligationDomain::default(), &limits()).expect("known");
        assert_eq!(p.verdict, Verdict::Undecided);
        assert!(p.domain.contains("α°1") && p.domain.contains("not attempted"), "{}", p.domain);
        let bad = ObligationDomain { z_min: 2.0, z_max: 1.0, y_max: 1.0 };
        for eq in OBLIGATIONS {
            let p = prove_obligation(&base, eq, &bad, &limits()).expect("known");
            assert_eq!(p.verdict, Verdict::Undecided, "{eq}");
            assert!(p.domain.contains("z_min"), "{eq}: {}", p.domain);
        }
        assert!(prove_obligation(&base, "Eq 99", &ObligationDomain::default(), &limits()).is_none());
    }
}
