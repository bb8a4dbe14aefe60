//! The workspace's FMUs as files: `lvfmu build` ([`fmu_build`]: the cargo builds of both FMI
//! versions, plain or portable, the archives, foreign platforms' binaries), `lvfmu validate`
//! ([`validate`], [`binary`]: the archive, the modelDescription against the table, each binary's
//! format and exports), `lvfmu docs` ([`docs`]: the generated references) and `lvfmu
//! cross-check` ([`cross_check`]: the FMI cross-check layout with reference results), `lvfmu
//! wheel` ([`wheel`]: the Python wheel); [`home`]: where an `lvfmu` finds its FMUs (an
//! installation or the workspace).
//!
//! Depends on lv-cosim for what importing and packaging share (the FMI versions, the platform
//! folders, the archive's entries), never the other way.

pub mod binary;
pub mod cross_check;
pub mod docs;
pub mod fmu_build;
pub mod home;
pub mod validate;
pub mod version;
pub mod wheel;
