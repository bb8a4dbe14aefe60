//! What building and packaging need of an FMI version beyond what importing needs
//! ([`lv_cosim::fmi_version::FmiVersion`]): the cargo feature of the FMU crates, the C functions
//! a binary must export, the modelDescription writer and the table checks.

use lv_cosim::fmi_version::FmiVersion;
use lv_model_description::ModelInfo;

/// The build side of an [`FmiVersion`].
pub trait VersionBuild: Copy {
    /// Every C function of the standard's header: what an FMU binary of the version exports,
    /// nothing more.
    fn functions(self) -> &'static [&'static str];
    /// The cargo feature of an FMU crate that defines this version's C functions.
    fn feature(self) -> &'static str;
    /// `modelDescription.xml` of a table.
    fn model_description(self, info: &ModelInfo, generation_date: &str) -> String;
    /// The table's problems under this version's rules.
    fn check(self, info: &ModelInfo) -> Vec<String>;
}

impl VersionBuild for FmiVersion {
    fn functions(self) -> &'static [&'static str] {
        match self {
            FmiVersion::V2 => &lv_fmi2::FMI2_FUNCTIONS,
            FmiVersion::V3 => &lv_fmi3::FMI3_FUNCTIONS,
        }
    }

    fn feature(self) -> &'static str {
        match self {
            FmiVersion::V2 => "export",
            FmiVersion::V3 => "export3",
        }
    }

    fn model_description(self, info: &ModelInfo, generation_date: &str) -> String {
        match self {
            FmiVersion::V2 => lv_model_description::to_xml(info, generation_date),
            FmiVersion::V3 => lv_model_description::to_xml3(info, generation_date),
        }
    }

    fn check(self, info: &ModelInfo) -> Vec<String> {
        match self {
            FmiVersion::V2 => lv_model_description::check(info),
            FmiVersion::V3 => lv_model_description::check3(info),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn function_sets_are_disjoint_and_prefixed() {
        for v in FmiVersion::ALL {
            assert!(v.functions().iter().all(|f| f.starts_with(v.prefix())), "{v}");
            let set: std::collections::BTreeSet<&str> = v.functions().iter().copied().collect();
            assert_eq!(set.len(), v.functions().len(), "{v}: a name twice");
        }
        assert_eq!(FmiVersion::V2.functions().len(), 44);
    }
}
