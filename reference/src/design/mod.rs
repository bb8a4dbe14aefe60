//! Gain designs: the PD gains of Eq 59 with the step metrics of Eq 58, the κ synthesis of
//! section 4.3 and Appendices A-D, and the numerical check of the inequalities its proof needs.

pub mod backstepping;
pub mod pd;
pub mod sampled;
pub mod verify;

pub use backstepping::{synthesize, KappaDesign, Variant};
pub use pd::{design_pd, step_metrics, PdDesign, PdSpecs, StepMetrics};
