//! The two FMI versions every FMU of the registry comes in, and what differs between them for
//! importing (and, in `lv_package::version::VersionBuild`, for building: the cargo feature, the C
//! functions a binary must export, the modelDescription writer): the `fmiVersion` attribute, the
//! token attribute, the platform folder names, the default output directory.
//!
//! | | FMI 2.0 | FMI 3.0 |
//! |---|---|---|
//! | cargo feature of an FMU crate | `export` (`lv_fmi2::export_fmi2!`) | `export3` (`lv_fmi3::export_fmi3!`) |
//! | exported functions | the 44 of `fmi2Functions.h` | `lv_fmi3::FMI3_FUNCTIONS`, the set of `fmi3Functions.h` |
//! | modelDescription.xml | `lv_model_description::to_xml` (`guid`) | `lv_model_description::to_xml3` (`instantiationToken`) |
//! | platform folder of x86-64 Linux | `linux64` (the standard's names; `<arch>-<os>` for others) | `x86_64-linux` (always `<arch>-<os>`) |
//! | `lvfmu build` output | `target/fmu/<id>.fmu` | `target/fmu3/<id>.fmu` |
//!
//! The variable table, the model and the instantiation token are the same for both.

use crate::platform::Platform;
use std::fmt;

/// One FMI version.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    pub const ALL: [FmiVersion; 2] = [FmiVersion::V2, FmiVersion::V3];

    /// `fmiVersion` of the modelDescription: "2.0" / "3.0".
    pub const fn attribute(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2.0",
            FmiVersion::V3 => "3.0",
        }
    }

    /// The version of an `fmiVersion` attribute ("2.0", "3.0"; FMI 3 allows "3.0" only for
    /// the standard this project implements).
    pub fn from_attribute(s: &str) -> Option<FmiVersion> {
        FmiVersion::ALL.into_iter().find(|v| v.attribute() == s)
    }

    /// "2" / "3", as `--fmi-version` takes it.
    pub const fn number(self) -> &'static str {
        match self {
            FmiVersion::V2 => "2",
            FmiVersion::V3 => "3",
        }
    }

    /// The prefix of every C function of the version.
    pub const fn prefix(self) -> &'static str {
        match self {
            FmiVersion::V2 => "fmi2",
            FmiVersion::V3 => "fmi3",
        }
    }

    /// The attribute of the root element that carries the instantiation token.
    pub const fn token_attribute(self) -> &'static str {
        match self {
            FmiVersion::V2 => "guid",
            FmiVersion::V3 => "instantiationToken",
        }
    }

    /// The directory under `target/` that `lvfmu build` writes this version's FMUs to.
    pub const fn default_dir(self) -> &'static str {
        match self {
            FmiVersion::V2 => "fmu",
            FmiVersion::V3 => "fmu3",
        }
    }

    /// The platform folder name of `platform` (`binaries/<folder>/`).
    pub fn folder(self, platform: Platform) -> String {
        match self {
            FmiVersion::V2 => platform.folder(),
            FmiVersion::V3 => platform.tuple(),
        }
    }

    /// The archive entry of the binary of model identifier `id` for `platform`.
    pub fn entry(self, platform: Platform, id: &str) -> String {
        format!("binaries/{}/{id}.{}", self.folder(platform), platform.os.extension())
    }

    /// The platform of a folder name as this version writes it; anything else is an error that
    /// says which name the version uses.
    pub fn parse_folder(self, name: &str) -> anyhow::Result<Platform> {
        let p = Platform::parse(name)?;
        let want = self.folder(p);
        if want != name {
            anyhow::bail!("platform folder `{name}` is not an FMI {} name: use `{want}`", self.attribute());
        }
        Ok(p)
    }
}

impl fmt::Display for FmiVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "FMI {}", self.attribute())
    }
}

/// `--fmi-version 2|3|both`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FmiVersions {
    Two,
    Three,
    #[default]
    Both,
}

impl FmiVersions {
    /// The versions selected, FMI 2.0 first.
    pub fn list(self) -> Vec<FmiVersion> {
        match self {
            FmiVersions::Two => vec![FmiVersion::V2],
            FmiVersions::Three => vec![FmiVersion::V3],
            FmiVersions::Both => FmiVersion::ALL.to_vec(),
        }
    }
}

impl std::str::FromStr for FmiVersions {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "2" | "2.0" => Ok(FmiVersions::Two),
            "3" | "3.0" => Ok(FmiVersions::Three),
            "both" => Ok(FmiVersions::Both),
            _ => Err(format!("`{s}`: expected 2, 3 or both")),
        }
    }
}

impl std::str::FromStr for FmiVersion {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "2" | "2.0" => Ok(FmiVersion::V2),
            "3" | "3.0" => Ok(FmiVersion::V3),
            _ => Err(format!("`{s}`: expected 2 or 3")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_and_entries() {
        assert_eq!(FmiVersion::V2.entry(Platform::LINUX64, "lv_pd"), "binaries/linux64/lv_pd.so");
        assert_eq!(FmiVersion::V3.entry(Platform::LINUX64, "lv_pd"), "binaries/x86_64-linux/lv_pd.so");
        assert_eq!(FmiVersion::V3.entry(Platform::WIN64, "lv_pd"), "binaries/x86_64-windows/lv_pd.dll");
        assert_eq!(FmiVersion::V3.folder(Platform::DARWIN64), "x86_64-darwin");
        let e = FmiVersion::V3.parse_folder("linux64").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("use `x86_64-linux`"), "{e}");
        let e = FmiVersion::V2.parse_folder("x86_64-linux").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("use `linux64`"), "{e}");
        assert_eq!(
            FmiVersion::V3.parse_folder("aarch64-darwin").ok().map(Platform::tuple).as_deref(),
            Some("aarch64-darwin")
        );
    }

    #[test]
    fn the_argument() {
        assert_eq!("both".parse::<FmiVersions>().map(FmiVersions::list), Ok(FmiVersion::ALL.to_vec()));
        assert_eq!("3".parse::<FmiVersions>().map(FmiVersions::list), Ok(vec![FmiVersion::V3]));
        assert!("4".parse::<FmiVersions>().is_err());
        assert_eq!(FmiVersion::from_attribute("3.0"), Some(FmiVersion::V3));
        assert_eq!(FmiVersion::from_attribute("1.0"), None);
    }
}
