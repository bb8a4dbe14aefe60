//! Validated numerics: statements about the held loop proved over the **continuum** of a
//! parameter box, with outward-rounded interval arithmetic and branch-and-bound — not samples.
//!
//! * [`interval`] — the interval type [`interval::Iv`] and why each elementary enclosure holds.
//! * [`elementary`] — π, ln 2, arctan and ln(1 + x) enclosures for [`interval::Iv`], without libm.
//! * [`matrix`] — interval matrices and the interval zero-order-hold discretisation (Ad, Bd) of
//!   Θ̈ = G·Δ, τa·Δ̇ = Δc − Δ over a sub-box of (G, τa) at a fixed step h.
//! * [`schur`] — Schur stability of the closed held loop (Δc in its step: 3 × 3; one step late:
//!   4 × 4) over a box by branch-and-bound, and a proven bound on its spectral radius.
//! * [`margin`] — the gain margin (K scaled by k ∈ [1/2, 2], a third branch-and-bound dimension)
//!   and the delay margin ≥ one step (the one-step-late Schur proof).
//! * [`phase`] — the phase margin: zero exclusion of a(z) + e^(−jφ)·b(z) on the unit circle by
//!   branch-and-bound over (G, τa, ν), through the bilinear map (no trigonometry).
//! * [`lyapunov`] — one common quadratic Lyapunov matrix for G varying in time inside the box
//!   (a barrier-method SDP finds it, an interval Cholesky proves it on every sub-box).
//! * [`kappa`] and [`obligations`] — the κ synthesis's proof obligations (Eq 43 on the whole
//!   half-line; Eq A.1, A.9, B.1, 40, 42, 52 on a stated ring of z and box of (G, τa, y); Eq 25
//!   for every y), each proved or refused with a counterexample; [`saturation`] encloses σ, Φ,
//!   sin and arcsin for them, [`search`] is their branch-and-bound and its report.
//! * [`lemma`] — the deflection lemma: 0 ≤ e^(−h/τa) ≤ 1 over the τa box, so |Δ| ≤ Δ̄.
//!
//! # What is proved
//! For a linear state feedback Δc = −K·[Θ̃, Q, Δ] (K given as intervals, e.g. the braking set's
//! [`crate::design::braking::linear_gains`]) and a fixed communication step h: for **every frozen**
//! (G, τa) in the box, the matrix x_{k+1} = A(G, τa, h)·x_k of the held loop **linearised at the
//! equilibrium z = 0** (the model of `design::margins::closed_loop`) has all eigenvalues in the open
//! unit disc, and — with [`schur::prove_radius_bound`] — inside the disc of a stated radius ρ < 1.
//! The arithmetic is sound (every rounding directed outwards, e^x without libm); the stability
//! criterion is exact (bilinear map + Liénard–Chipart, an iff).
//!
//! With [`lyapunov`], also for G varying in time inside the box at a stated |Ġ| (τa constant).
//!
//! # What is not (left for later)
//! - **The nonlinear loop**: the saturations, arcsin, the braking curve away from z = 0, the
//!   command limit — only the linearisation at z = 0 is covered (local stability).
//! - **Other steps h**: each proof is for the one h it was run with.

pub mod elementary;
pub mod interval;
pub mod kappa;
pub mod lemma;
pub mod lyapunov;
pub mod margin;
pub mod matrix;
pub mod obligations;
pub mod phase;
pub mod saturation;
pub mod schur;
pub mod search;
