//! SSP 1.0 (System Structure and Parameterization): the case study's closed loops as `.ssp`
//! files any SSP-capable master opens ([`write`], `lvfmu ssp`), and a reader ([`read`]) plus a
//! master ([`run`], `lvfmu simulate --ssp`) for any `.ssp` of FMI 2.0 Co-Simulation FMUs
//! connected output → input.

pub mod read;
pub mod run;
pub mod write;

/// Namespaces of SSP 1.0.
pub const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
pub const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
pub const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";

/// The name of the parameter set in every `.ssp` `lvfmu ssp` writes (Ecos selects a
/// parameter set by name at `init`).
pub const PARAMETER_SET: &str = "case_study";
