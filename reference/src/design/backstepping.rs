//! The κ synthesis of section 4.3 and Appendices A-D: from (kp, kd, [G̲, Ḡ], [τ̲a, τ̄a], Δ̄) to
//! the ten gains κ1..κ10 of Eq 54, with every intermediate coefficient kept for inspection.
//!
//! The PDF text lost the over-bars and under-bars. Which bound each symbol is follows from the
//! direction of the inequality it serves; the reading used here is stated next to each formula:
//! * Appendix A (A.1, lower bound of V°): G̲ (V° grows with G, so the bound for all G uses G̲).
//! * Appendix A (A.9, upper bound of V°): Ḡ.
//! * Appendix B (B.1, lower bound of W0): G̲ (W0 grows with G, Eq B.3).
//! * Appendix C (C.2, upper bound of |∂V°/∂Q|): Ḡ.
//! * Section 4.3 (χz0, q1, q2; Eq 43 must hold for all G): Ḡ.
//! * Appendix D (upper bound of |q̃|): Ḡ, and 1/τa ≤ 1/τ̲a.
//! * Eq 51: b̃ ≥ b̃0 = 1/τ̄a.
//!
//! Five variants are offered ([`Variant`]); they differ only where noted ([`Reading`], [`departures`]).

use serde::Serialize;
use std::f64::consts::{PI, SQRT_2};

use crate::nonlin::tau_inv_sigma2;
use crate::params::Interval;

/// Which reading of the printed formulas to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// Every formula exactly as printed (with the bar reading above).
    AsPrinted,
    /// The reading that reproduces the paper's printed κ1..κ10 (within 0.35 %): b = 1 in
    /// Appendix A, (π² kd)² in c* and the ρ° that follows from Eqs B.15-B.16 in Appendix B, the
    /// printed χz0 (see [`departures`]). With the printed discriminants Eq 43 fails at some
    /// points (`lvfmu design --verify`), as for `as-printed`.
    Paper,
    /// `paper` with the squared χz0 discriminants of `corrected`: the reading of the printed κ
    /// made to satisfy Eq 43.
    PaperSquared,
    /// `paper` but with ρ° as printed (1/(G̲ √(kd³) cos² x̄)): shows what the ρ° departure buys.
    PaperPrintedRho,
    /// The former `paper` reading (before the reading above was found): α̲°1 = a b² sin Δ̄/(2π)
    /// in Appendix A, Ḡ in the second term of c*, squared χz0 discriminants (κ within 0.4-7.3 %).
    GmaxCstar,
    /// Every formula as printed except the discriminants of χz0, corrected so that q1, q2 ≥ 0
    /// really holds (and with it Eq 43): the mathematically valid chain of the paper.
    Corrected,
}

/// The switches a variant sets; each `true` is a departure from the printed text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Reading {
    /// Appendix A: b = 1 wherever b appears (α̲°0, α̲°1, r*).
    pub b_one: bool,
    /// Appendix A: α̲°1 = a b² sin Δ̄/(2π).
    pub alpha1_b_squared: bool,
    /// Appendix B, c*: second term G̲ kp sin²Δ̄/(π² kd)².
    pub c_star_squared: bool,
    /// Appendix B, c*: Ḡ in the second term.
    pub c_star_g_max: bool,
    /// Appendix B, ρ°: second term 1/(kp G̲ √kd cos² x̄) (Eqs B.15-B.16).
    pub rho_from_b15: bool,
    /// Section 4.3, χz0: the squared discriminants.
    pub squared_discriminants: bool,
}

impl Variant {
    pub const ALL: [Variant; 6] = [
        Variant::AsPrinted,
        Variant::Paper,
        Variant::PaperSquared,
        Variant::PaperPrintedRho,
        Variant::GmaxCstar,
        Variant::Corrected,
    ];
    pub const fn name(&self) -> &'static str {
        match self {
            Variant::AsPrinted => "as-printed",
            Variant::Paper => "paper",
            Variant::PaperSquared => "paper-squared",
            Variant::PaperPrintedRho => "paper-printed-rho",
            Variant::GmaxCstar => "gmax-cstar",
            Variant::Corrected => "corrected",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == s)
    }
    /// The departures this variant makes.
    pub const fn reading(&self) -> Reading {
        let none = Reading {
            b_one: false,
            alpha1_b_squared: false,
            c_star_squared: false,
            c_star_g_max: false,
            rho_from_b15: false,
            squared_discriminants: false,
        };
        match self {
            Variant::AsPrinted => none,
            Variant::Paper => Reading { b_one: true, c_star_squared: true, rho_from_b15: true, ..none },
            Variant::PaperSquared => {
                Reading { b_one: true, c_star_squared: true, rho_from_b15: true, squared_discriminants: true, ..none }
            }
            Variant::PaperPrintedRho => Reading { b_one: true, c_star_squared: true, ..none },
            Variant::GmaxCstar => {
                Reading { alpha1_b_squared: true, c_star_g_max: true, squared_discriminants: true, ..none }
            }
            Variant::Corrected => Reading { squared_discriminants: true, ..none },
        }
    }
}

/// A place where a variant departs from the printed text.
#[derive(Debug, Clone, Serialize)]
pub struct Departure {
    pub variant: Variant,
    pub equation: &'static str,
    pub printed: &'static str,
    pub used: &'static str,
    pub why: &'static str,
}

/// The departures from the printed text, by variant (one entry per variant and departure).
pub fn departures() -> Vec<Departure> {
    let mut out = Vec::new();
    for variant in Variant::ALL {
        let r = variant.reading();
        if r.b_one {
            out.push(Departure {
                variant,
                equation: "Appendix A, after Eq A.6 (α̲°0, α̲°1, r*; hence α°0, α°1 of Eq A.7)",
                printed: "b = min{1, kp}: α̲°0 = a b²/16, α̲°1 = a b sin Δ̄/(2π), r* = 4 sin Δ̄/(π b)",
                used: "b = 1: α̲°0 = a/16, α̲°1 = a sin Δ̄/(2π), r* = 4 sin Δ̄/π",
                why: "reproduces the printed κ (with the two Appendix B departures below: κ1..κ10 within \
                      0.35 %); α°1 = π/(8 sin Δ̄) = 2.2615 as the printed κ pin it (γz2/γz1² = αz1 = α°1). \
                      With kp = 0.43 < 1 it is not the bound the step of Eq A.6 derives (b = min{1, kp}), \
                      but the final Eq A.1 holds at every sample of `lvfmu design --verify` (tested)",
            });
        }
        if r.alpha1_b_squared {
            out.push(Departure {
                variant,
                equation: "Appendix A, after Eq A.6 (α̲°1, hence α°1 of Eq A.7)",
                printed: "α̲°1 = a b sin Δ̄/(2π), so α°1 = α̲°0/α̲°1 = b π/(8 sin Δ̄)",
                used: "α̲°1 = a b² sin Δ̄/(2π), so α°1 = π/(8 sin Δ̄)",
                why: "gives the α°1 the printed κ pin (γz2/γz1² = αz1 = α°1); it is the bound \
                      a·ε(br/2) ≥ a b² ε(r/2), still valid since b ≤ 1",
            });
        }
        if r.c_star_squared {
            out.push(Departure {
                variant,
                equation: "Appendix B, c* (after Eq B.11, second term of the min)",
                printed: "c* = ½ min{G̲² kd sin²Δ̄, G̲ kp sin²Δ̄/(π² kd)}",
                used: "c* = ½ min{G̲² kd sin²Δ̄, G̲ kp sin²Δ̄/(π² kd)²}",
                why: "reproduces the printed κ; the Q² coefficient of Eq B.11, G̲ kp kd − c π² kd²/sin²Δ̄, \
                      is positive for c < G̲ kp sin²Δ̄/(π² kd), so the squared (smaller, since π² kd > 1) \
                      bound keeps it positive",
            });
        }
        if r.c_star_g_max {
            out.push(Departure {
                variant,
                equation: "Appendix B, c* (after Eq B.11, second term of the min)",
                printed: "c* = ½ min{G̲² kd sin²Δ̄, G̲ kp sin²Δ̄/(π² kd)}",
                used: "c* = ½ min{G̲² kd sin²Δ̄, Ḡ kp sin²Δ̄/(π² kd)}",
                why: "the closest natural reading found before the `paper` reading (κ within 0.4-7.3 %)",
            });
        }
        if r.rho_from_b15 {
            out.push(Departure {
                variant,
                equation: "Appendix B, ρ° (after Eq B.17)",
                printed: "ρ° = (kd/kp + 1) ρ°1 + 1/(G̲ √(kd³) cos² x̄)",
                used: "ρ° = (kd/kp + 1) ρ°1 + 1/(kp G̲ √kd cos² x̄)",
                why: "the form that follows from Eqs B.15-B.16: the τ term of Eq B.15 is (1/kp) τ(c/(G̲² kd)) \
                      and Eq B.16 bounds τ(c/(G̲² kd)) by √c/(G̲ √kd cos² x̄)",
            });
        }
        if r.squared_discriminants {
            out.push(Departure {
                variant,
                equation: "Section 4.3, χz0 (the roots of q1 and q2)",
                printed: "max{α*2 + √((α*2)² + 4α*3), α*2 + 2 + √((α*2 − 2)² + 4α*1)}",
                used: "max{α*2 + √((α*2)² + 4(α*3)²), α*2 + 2 + √((α*2 − 2)² + 4(α*1)²)}",
                why: "the discriminants of q1 and q2 are 4G²α̂0²(α*3)² − 4α*0χ(α*0χ − Gα̂0α*2) and \
                      G²α̂0²(α*1)² − (α*0χ − Gα̂0α*2)(α*0χ − 2Gα̂0); the printed roots drop the squares \
                      of α*3 and α*1, and `lvfmu design --verify` then finds Eq 43 violated",
            });
        }
    }
    out
}

/// What the synthesis starts from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KappaInputs {
    pub kp: f64,
    pub kd: f64,
    /// [G̲, Ḡ], s⁻².
    pub g: Interval,
    /// [τ̲a, τ̄a], s.
    pub tau_a: Interval,
    /// Δ̄, rad.
    pub delta_max: f64,
}

impl KappaInputs {
    /// The numbers of section 5.2 as printed: kp = 0.43, kd = 0.99, G ∈ [1.13, 4.05],
    /// τa ∈ [2.25, 2.75], Δ̄ = 10 deg.
    pub fn case_study_printed() -> Self {
        Self {
            kp: 0.43,
            kd: 0.99,
            g: crate::params::G_PRINTED,
            tau_a: Interval::new(2.25, 2.75),
            delta_max: 10f64.to_radians(),
        }
    }
}

/// Appendix A: the class-K∞ bounds α°(‖z‖) ≤ V°(z, G) ≤ ᾱ°(‖z‖) (Eq 37).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppendixA {
    /// a = min{G̲, kp}.
    pub a: f64,
    /// b = min{1, kp} (1 in `paper`).
    pub b: f64,
    /// α̲°0 = a b²/16 (piecewise bound, quadratic part).
    pub alpha0_pw: f64,
    /// α̲°1 = a b sin Δ̄/(2π) (piecewise bound, linear part; a b² sin Δ̄/(2π) in `gmax-cstar`).
    pub alpha1_pw: f64,
    /// r* = 4 sin Δ̄/(π b).
    pub r_star: f64,
    /// α°0 = α̲°0/2 (Eq A.7).
    pub alpha0: f64,
    /// α°1 = α̲°0/α̲°1 (Eq A.7).
    pub alpha1: f64,
    /// ᾱ°0 = max{Ḡ kp(kp + kd/2), Ḡ kd(kp + kd)/2 + kp} (Eq A.9).
    pub alpha0_up: f64,
}

/// Appendix B: α°(r) = α°0 r²/(1 + α°1 r²) bounding W0 from below (Eq B.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppendixB {
    /// c* = ½ min{G̲² kd sin²Δ̄, G̲ kp sin²Δ̄/(π² kd)}.
    pub c_star: f64,
    /// c̄ = c*/2.
    pub c_bar: f64,
    /// τ(c*/(G̲² kd)).
    pub tau_star: f64,
    /// ρ°1.
    pub rho1: f64,
    /// ρ°.
    pub rho: f64,
    /// α°0 = 1/(ρ°)².
    pub alpha0: f64,
    /// α°1 = 1/((ρ°)² c̄).
    pub alpha1: f64,
}

/// Appendix C: |∂Vz/∂Q| ≤ α̂0 ‖z‖³ (Eq 42).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppendixC {
    /// d = max{Ḡ kp kd, Ḡ kd² + 2kp}.
    pub d: f64,
    /// α̂0 = √2 d ᾱ°0.
    pub alpha_hat0: f64,
}

/// Section 4.3: α*, χz, the iss gain bound γ̄z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Section43 {
    /// α*0 = α°0(A)·α°0(B).
    pub alpha_star0: f64,
    /// α*1 = α°1(A).
    pub alpha_star1: f64,
    /// α*2 = α°1(B).
    pub alpha_star2: f64,
    /// α*3 = α°1(A)·α°1(B).
    pub alpha_star3: f64,
    /// χz0.
    pub chi_z0: f64,
    /// αz0 = α°0(A)/√2 (lower bound of Vz).
    pub alpha_z0: f64,
    /// αz1 = α°1(A).
    pub alpha_z1: f64,
    /// ᾱz0 = (ᾱ°0)²/2 (upper bound of Vz).
    pub alpha_z0_up: f64,
    /// γz1 = ᾱz0^¼ χz0/√αz0 (Eq 46).
    pub gamma_z1: f64,
    /// γz2 = αz1 √ᾱz0 χz0²/αz0 (Eq 46).
    pub gamma_z2: f64,
}

/// Appendix D: |q̃| ≤ η0(|y|) + η1(‖z‖) (Eq 52, Eq 53) and b̃0 of Eq 51.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AppendixD {
    /// k = max{kp, kd}.
    pub k: f64,
    pub eta01: f64,
    pub eta02: f64,
    pub eta04: f64,
    pub eta11: f64,
    pub eta12: f64,
    pub eta13: f64,
    pub eta14: f64,
    pub eta15: f64,
    /// b̃0 = 1/τ̄a (Eq 51).
    pub b0: f64,
}

/// The whole synthesis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KappaDesign {
    pub variant: Variant,
    pub inputs: KappaInputs,
    pub appendix_a: AppendixA,
    pub appendix_b: AppendixB,
    pub appendix_c: AppendixC,
    pub section_4_3: Section43,
    pub appendix_d: AppendixD,
    /// κ1..κ10 of Eq 54 (index 0 holds κ1).
    pub kappa: [f64; 10],
}

/// The gains printed in section 5.2, for comparison only (never used as a result).
pub const KAPPA_PRINTED: [f64; 10] =
    [1.99e11, 1.58e21, 7.23e30, 7.71e40, 5.51e50, 2.84e60, 1.17e70, 3.90e79, 8.64e88, 1.08e98];

/// Appendix A.
pub fn appendix_a(inp: &KappaInputs, variant: Variant) -> AppendixA {
    let (kp, kd, s) = (inp.kp, inp.kd, inp.delta_max.sin());
    let r = variant.reading();
    let g_lo = inp.g.lo;
    let g_hi = inp.g.hi;
    let a = g_lo.min(kp);
    // Departure `b_one` (see `departures`): b = 1.
    let b = if r.b_one { 1.0 } else { kp.min(1.0) };
    let alpha0_pw = a * b * b / 16.0;
    // Departure `alpha1_b_squared`: α̲°1 = a b² sin Δ̄/(2π).
    let alpha1_pw = if r.alpha1_b_squared { a * b * b * s / (2.0 * PI) } else { a * b * s / (2.0 * PI) };
    let r_star = 4.0 * s / (PI * b);
    let alpha0 = alpha0_pw / 2.0;
    let alpha1 = alpha0_pw / alpha1_pw;
    let alpha0_up = (g_hi * kp * (kp + 0.5 * kd)).max(0.5 * g_hi * kd * (kp + kd) + kp);
    AppendixA { a, b, alpha0_pw, alpha1_pw, r_star, alpha0, alpha1, alpha0_up }
}

/// Appendix B.
pub fn appendix_b(inp: &KappaInputs, variant: Variant) -> AppendixB {
    let (kp, kd, dm) = (inp.kp, inp.kd, inp.delta_max);
    let s = dm.sin();
    let s2 = s * s;
    let g = inp.g.lo;
    let pi2 = PI * PI;
    let r = variant.reading();
    // Eq B.9 and the positivity of the Q² coefficient of Eq B.11; departures `c_star_g_max`
    // (Ḡ in the second term) and `c_star_squared` ((π² kd)² in its denominator).
    let g2 = if r.c_star_g_max { inp.g.hi } else { g };
    let den = if r.c_star_squared { (pi2 * kd).powi(2) } else { pi2 * kd };
    let c_star = 0.5 * (g * g * kd * s2).min(g2 * kp * s2 / den);
    let tau_star = tau_inv_sigma2(c_star / (g * g * kd), dm);
    // ρ°1 from the last line of Eq B.12.
    let lin = c_star.sqrt() * pi2 * kd / s2 * tau_star;
    let quad = (c_star * (pi2 * kd / s2 * tau_star).powi(2)
        + 4.0 * g * kp * kd * (1.0 + (PI / (2.0 * s) * tau_star).powi(2)))
    .sqrt();
    let rho1 = (lin + quad) / (2.0 * g * kp * kd);
    let c_bar = c_star / 2.0;
    // Eq B.16: tan x ≤ x/cos²(x̄) with x̄ = π√c̄/(2 G̲ √kd sin Δ̄).
    let cos2 = (PI * c_bar.sqrt() / (2.0 * g * kd.sqrt() * s)).cos().powi(2);
    // Departure `rho_from_b15`: the τ term of Eq B.15 is (1/kp)·τ, bounded by Eq B.16.
    let tau_term =
        if r.rho_from_b15 { 1.0 / (kp * g * kd.sqrt() * cos2) } else { 1.0 / (g * (kd * kd * kd).sqrt() * cos2) };
    let rho = (kd / kp + 1.0) * rho1 + tau_term;
    AppendixB { c_star, c_bar, tau_star, rho1, rho, alpha0: 1.0 / (rho * rho), alpha1: 1.0 / (rho * rho * c_bar) }
}

/// Appendix C.
pub fn appendix_c(inp: &KappaInputs, a: &AppendixA) -> AppendixC {
    let (kp, kd, g) = (inp.kp, inp.kd, inp.g.hi);
    let d = (g * kp * kd).max(g * kd * kd + 2.0 * kp);
    AppendixC { d, alpha_hat0: SQRT_2 * d * a.alpha0_up }
}

/// Section 4.3 (α*, χz0, γ̄z).
pub fn section_4_3(inp: &KappaInputs, a: &AppendixA, b: &AppendixB, c: &AppendixC, variant: Variant) -> Section43 {
    let s0 = a.alpha0 * b.alpha0;
    let s1 = a.alpha1;
    let s2 = b.alpha1;
    let s3 = a.alpha1 * b.alpha1;
    let (d3, d1) =
        if variant.reading().squared_discriminants { (4.0 * s3 * s3, 4.0 * s1 * s1) } else { (4.0 * s3, 4.0 * s1) };
    let m = (s2 + (s2 * s2 + d3).sqrt()).max(s2 + 2.0 + ((s2 - 2.0).powi(2) + d1).sqrt());
    let chi_z0 = inp.g.hi * c.alpha_hat0 / (2.0 * s0) * m;
    let alpha_z0 = a.alpha0 / SQRT_2;
    let alpha_z1 = a.alpha1;
    let alpha_z0_up = a.alpha0_up * a.alpha0_up / 2.0;
    Section43 {
        alpha_star0: s0,
        alpha_star1: s1,
        alpha_star2: s2,
        alpha_star3: s3,
        chi_z0,
        alpha_z0,
        alpha_z1,
        alpha_z0_up,
        gamma_z1: alpha_z0_up.powf(0.25) * chi_z0 / alpha_z0.sqrt(),
        gamma_z2: alpha_z1 * alpha_z0_up.sqrt() * chi_z0 * chi_z0 / alpha_z0,
    }
}

/// Appendix D.
pub fn appendix_d(inp: &KappaInputs) -> AppendixD {
    let (kp, kd, g) = (inp.kp, inp.kd, inp.g.hi);
    let k = kp.max(kd);
    let c = (1.0 - inp.delta_max.sin().powi(2)).sqrt();
    let inv_tau = 1.0 / inp.tau_a.lo;
    let eta01 = kd * g / c + inv_tau;
    let eta02 = 1.0 + 4.0 * SQRT_2 * g * k;
    let eta04 = 2.0 * g;
    let eta11 = 2.0 * SQRT_2 * k * inv_tau + (kp + 2.0 * SQRT_2 * kd * g * k) / c;
    AppendixD {
        k,
        eta01,
        eta02,
        eta04,
        eta11,
        eta12: eta04,
        eta13: 2.0 * eta11,
        eta14: eta02,
        eta15: eta11,
        b0: 1.0 / inp.tau_a.hi,
    }
}

/// The relative amount by which [`kappa_coefficients`] rounds every κi up: 2⁻⁴⁰ ≈ 9.1·10⁻¹³.
/// The expansion's own rounding errors are about 10⁻¹⁴ relative, either way; rounded to nearest,
/// κ1 lies inside the enclosure of the exact leading coefficient of the bound Eq 25 asks κ to
/// exceed (the two are equal to first order as |y| → 0), and Eq 25 cannot be proved for the
/// floats. Rounded up by this factor every κi exceeds its coefficient's enclosure, and
/// `proof::obligations` proves Eq 25 for every y.
pub const KAPPA_ROUND_UP: f64 = 1.0 + 1.0 / (1u64 << 40) as f64;

/// κ(r) = (2/b̃0)(η0(r) + η1(γz1 r + γz2 r²)) expanded into Σ κi rⁱ (section 4.3, Eq 54), each
/// coefficient rounded up by [`KAPPA_ROUND_UP`].
pub fn kappa_coefficients(s: &Section43, d: &AppendixD) -> [f64; 10] {
    // Polynomial arithmetic on coefficient arrays (index = power).
    let mut poly = [0.0f64; 11];
    let gamma = [0.0, s.gamma_z1, s.gamma_z2];
    let eta1 = [0.0, d.eta11, d.eta12, d.eta13, d.eta14, d.eta15];
    let mut power = [0.0f64; 11];
    power[0] = 1.0;
    for e in eta1.iter().skip(1) {
        // power ← power · γ(r)
        let mut next = [0.0f64; 11];
        for (i, &pi) in power.iter().enumerate() {
            for (j, &gj) in gamma.iter().enumerate() {
                if i + j <= 10 {
                    next[i + j] += pi * gj;
                }
            }
        }
        power = next;
        for (acc, p) in poly.iter_mut().zip(power.iter()) {
            *acc += e * p;
        }
    }
    poly[1] += d.eta01;
    poly[2] += d.eta02;
    poly[4] += d.eta04;
    let mut kappa = [0.0; 10];
    for i in 0..10 {
        kappa[i] = 2.0 / d.b0 * poly[i + 1] * KAPPA_ROUND_UP;
    }
    kappa
}

/// Runs the whole synthesis.
pub fn synthesize(inputs: &KappaInputs, variant: Variant) -> KappaDesign {
    let a = appendix_a(inputs, variant);
    let b = appendix_b(inputs, variant);
    let c = appendix_c(inputs, &a);
    let s = section_4_3(inputs, &a, &b, &c, variant);
    let d = appendix_d(inputs);
    let kappa = kappa_coefficients(&s, &d);
    KappaDesign {
        variant,
        inputs: *inputs,
        appendix_a: a,
        appendix_b: b,
        appendix_c: c,
        section_4_3: s,
        appendix_d: d,
        kappa,
    }
}

impl KappaDesign {
    /// γ̄z(r) = γz1 r + γz2 r² (Eq 46).
    pub fn gamma_bar(&self, r: f64) -> f64 {
        self.section_4_3.gamma_z1 * r + self.section_4_3.gamma_z2 * r * r
    }
    /// η0(r) of Eq 53.
    pub fn eta0(&self, r: f64) -> f64 {
        let d = &self.appendix_d;
        d.eta01 * r + d.eta02 * r * r + d.eta04 * r.powi(4)
    }
    /// η1(r) of Eq 53.
    pub fn eta1(&self, r: f64) -> f64 {
        let d = &self.appendix_d;
        r * (d.eta11 + r * (d.eta12 + r * (d.eta13 + r * (d.eta14 + r * d.eta15))))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn as_printed_is_off_by_the_known_factors() {
        let k = synthesize(&KappaInputs::case_study_printed(), Variant::AsPrinted).kappa;
        let r: Vec<f64> = k.iter().zip(KAPPA_PRINTED).map(|(a, b)| a / b).collect();
        let (lo, hi) = r.iter().fold((f64::MAX, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
        assert!(lo > 0.15 && lo < 0.3 && hi > 1.3 && hi < 1.6, "ratios {r:?}");
    }

    #[test]
    fn expansion_matches_direct_evaluation() {
        let d = synthesize(&KappaInputs::case_study_printed(), Variant::Paper);
        for &r in &[1e-12, 1e-10, 3e-9] {
            let direct = 2.0 / d.appendix_d.b0 * (d.eta0(r) + d.eta1(d.gamma_bar(r)));
            let poly: f64 = d.kappa.iter().enumerate().map(|(i, k)| k * r.powi(i as i32 + 1)).sum();
            assert!((direct - poly).abs() <= 1e-12 * direct, "{direct} vs {poly}");
        }
    }
}
