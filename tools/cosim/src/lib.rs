//! Co-simulation of FMUs, for a Rust program that runs a closed loop of FMUs.
//!
//! - [`master`]: the Co-Simulation master — FMI 2.0 or 3.0 Co-Simulation FMUs (fmi-rs) connected
//!   by variable names and stepped with Gauss-Seidel coupling, fixed or scheduled communication
//!   steps, extremes at every communication point; [`master::MasterCache`] keeps one loaded
//!   FMU set per thread (reset between runs).
//! - [`me_master`]: the same FMUs as Model Exchange FMUs, their states stacked into one ODE
//!   integrated by the reference crate's Radau IIA, the Jacobian from their directional
//!   derivatives.
//! - [`ssp`]: SSP 1.0 — the reader of `.ssp` / `.ssd` (components, connections, parameter
//!   values), the writer of the case study's loops, and a runner of any system of FMI 2.0
//!   Co-Simulation FMUs connected output → input (Gauss-Seidel or Jacobi).
//! - [`archive`]: what is read from an `.fmu` before it is loaded (its FMI version, model
//!   identifiers); [`fmi_version`] and [`platform`]: the two FMI versions and the platform
//!   folders of `binaries/`.
//!
//! A closed loop of this workspace's FMUs (guidance command, autopilot, plant) for one run of
//! the paper's case study:
//!
//! ```no_run
//! use lv_cosim::master::{self, MasterOptions, StepPolicy};
//! use lv_reference::case_study::{GainSet, Gains};
//! use lv_reference::design::backstepping::Variant;
//! # fn main() -> anyhow::Result<()> {
//! // Sample 0 of Fig 7's set (20 samples, seed 1): backstepping on the pitch program.
//! let run = lv_reference::scenario::Figure::Fig7.runs(20, 1).remove(0);
//! let gains = Gains::case_study(Variant::Paper);
//! let opts = MasterOptions { steps: StepPolicy::Fixed(0.01), output_step: 0.05, gain_set: GainSet::Sampled };
//! let r = master::simulate(std::path::Path::new("target/fmu"), &run, &gains, &opts)?;
//! println!("{} steps, {} rows, error {:?}", r.steps, r.traj.rows.len(), r.error);
//! # Ok(()) }
//! ```
//!
//! Dependencies: the reference crate (scenarios, gains, the trajectory and its metrics, the
//! integrators) and the FMU registry (roles, parameters); nothing of the command line.

pub mod archive;
pub mod fmi_version;
pub mod master;
pub mod me_master;
pub mod platform;
pub mod ssp;
