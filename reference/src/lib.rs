//! # lv-reference — the paper as a library
//!
//! Pitch-plane attitude control of a launch-vehicle upper stage above the atmosphere, steered by
//! thrust-vector control through an electro-hydraulic actuator, after the paper in
//! `shared/spec/`. Search for "Eq N" to find the code of the paper's Eq N.
//!
//! * [`params`] — vehicle data and uncertainty boxes of section 5 (Eq 56).
//! * [`nonlin`] — saturation (Eq 5), σ (Eq 35), Φ, τ.
//! * [`plant`] — Eq 1-Eq 4 and Eq 6 with Eq 56.
//! * [`autopilot`] — PD (Eq 8), robust backstepping (Eq 34, Eq 47, Eq 54, Eq 55), adaptive PD (Eq 60-Eq 62).
//! * [`design`] — Eq 59 and Eq 58 metrics; the κ synthesis of section 4.3 and Appendices A-D;
//!   numerical checks of the proof's inequalities.
//! * [`integrate`] — RK4, Dormand–Prince 5(4), Radau IIA (stiff).
//! * [`guidance`] — the pitch program Θc(t).
//! * [`scenario`] — the case study's named scenarios fig2..fig10 and sample sets I1-I4.
//! * [`sim`] — closed-loop simulation and the convergence criterion.
//! * [`gain_study`] — the paper's open question (footnote 2): the smallest gains that still converge.
//!
//! This crate knows nothing of FMI.

pub mod autopilot;
pub mod case_study;
pub mod design;
pub mod gain_study;
pub mod guidance;
pub mod integrate;
pub mod nonlin;
pub mod params;
pub mod plant;
pub mod proof;
pub mod rng;
pub mod scenario;
pub mod sim;
