//! The studies of the autopilots, each configured by a plain struct (no command-line types):
//!
//! - [`case_study`]: every scenario of the paper's section 5 (Figs 2-10) on the reference engine
//!   or through the FMUs — run → evaluate (each figure's numbers against the paper's claim) →
//!   report (report.json, report.md) → render (CSVs, PNG figures);
//! - [`monte_carlo`]: a sample set I1-I4 through any engine, streamed rows, the summary, the
//!   worst-case search;
//! - [`gain_study`]: the smallest backstepping gains that still converge (the paper's footnote 2);
//! - [`certify`]: gains designed for a vehicle box and step, then a Monte Carlo, the corners and
//!   the worst-case search through the FMUs, as a certificate;
//! - [`plot`]: the figures' shared drawing code.
//!
//! Dependencies: lv-cosim (the masters), the reference crate, the registry.

pub mod case_study;
pub mod certify;
pub mod gain_study;
pub mod monte_carlo;
pub mod plot;

/// How a run is simulated (`--engine` of `lvfmu simulate`, `case-study`, `monte-carlo`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Engine {
    /// Co-simulation of the packaged FMUs (Gauss-Seidel master).
    Fmu,
    /// The reference crate's own integrators.
    Reference,
    /// The packaged FMUs as separate Model Exchange FMUs, states stacked, integrated by the
    /// reference crate's Radau IIA with a Jacobian from their directional derivatives (finite
    /// differences where an FMU has none: lv_pd).
    FmuMe,
}

impl Engine {
    pub const ALL: [Engine; 3] = [Engine::Fmu, Engine::Reference, Engine::FmuMe];

    /// The command-line spelling (also the `engine` of summary.json and worst_search.json).
    pub fn name(self) -> &'static str {
        match self {
            Engine::Fmu => "fmu",
            Engine::Reference => "reference",
            Engine::FmuMe => "fmu-me",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            Engine::Fmu => "Co-simulation of the packaged FMUs (Gauss-Seidel master)",
            Engine::Reference => "The reference crate's own integrators",
            Engine::FmuMe => {
                "The packaged FMUs as separate Model Exchange FMUs, states stacked, integrated by the reference \
                 crate's Radau IIA with a Jacobian from their directional derivatives (finite differences where an \
                 FMU has none: lv_pd)"
            }
        }
    }
}
