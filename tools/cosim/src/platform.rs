//! The platforms of an FMU's `binaries/<platform>/` folders.
//!
//! FMI 2.0 (section 2.1.8) names five: `linux64`, `linux32`, `win64`, `win32`, `darwin64`
//! (and `darwin32`); a binary for any other platform goes into a folder named
//! `<arch>-<os>` (FMI 3.0's platform tuple style, as several FMI 2.0 importers accept it):
//! `aarch64-linux`, `aarch64-darwin`, `aarch64-windows`, `riscv64-linux`. A combination that has
//! an FMI 2.0 name is written with it ([`Platform::folder`]), so that every importer finds it.
//! FMI 3.0 names every platform by its tuple ([`Platform::tuple`]: `x86_64-linux`,
//! `x86_64-windows`, `aarch64-darwin`); [`Platform::parse`] reads both spellings, and
//! [`crate::fmi_version::FmiVersion::parse_folder`] insists on the one of an archive's version.
//!
//! The binary in the folder is `<modelIdentifier>.so` (Linux), `.dll` (Windows) or `.dylib`
//! (macOS).

use anyhow::{bail, Result};
use std::fmt;

/// An operating system of a platform folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Os {
    Linux,
    Windows,
    Darwin,
}

/// A processor architecture of a platform folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Arch {
    X86_64,
    X86,
    Aarch64,
    Riscv64,
}

/// The binary formats of the three operating systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Elf,
    Pe,
    MachO,
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Elf => "ELF",
            Format::Pe => "PE",
            Format::MachO => "Mach-O",
        })
    }
}

impl Os {
    const ALL: [Os; 3] = [Os::Linux, Os::Windows, Os::Darwin];

    /// The name in a platform tuple (`aarch64-linux`).
    pub fn name(self) -> &'static str {
        match self {
            Os::Linux => "linux",
            Os::Windows => "windows",
            Os::Darwin => "darwin",
        }
    }

    /// The file extension of a shared library.
    pub fn extension(self) -> &'static str {
        match self {
            Os::Linux => "so",
            Os::Windows => "dll",
            Os::Darwin => "dylib",
        }
    }

    /// The binary format of a shared library.
    pub fn format(self) -> Format {
        match self {
            Os::Linux => Format::Elf,
            Os::Windows => Format::Pe,
            Os::Darwin => Format::MachO,
        }
    }

    /// The file name cargo gives a cdylib of lib name `lib`: `lib<lib>.so`, `lib<lib>.dylib`,
    /// `<lib>.dll` (the `lib` prefix on unix only).
    pub fn cargo_cdylib_name(self, lib: &str) -> String {
        match self {
            Os::Windows => format!("{lib}.dll"),
            Os::Linux | Os::Darwin => format!("lib{lib}.{}", self.extension()),
        }
    }
}

impl Arch {
    const ALL: [Arch; 4] = [Arch::X86_64, Arch::X86, Arch::Aarch64, Arch::Riscv64];

    /// The name in a platform tuple (`aarch64-linux`).
    pub fn name(self) -> &'static str {
        match self {
            Arch::X86_64 => "x86_64",
            Arch::X86 => "x86",
            Arch::Aarch64 => "aarch64",
            Arch::Riscv64 => "riscv64",
        }
    }

    pub fn is_64(self) -> bool {
        !matches!(self, Arch::X86)
    }
}

/// One platform folder: operating system and architecture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Platform {
    pub os: Os,
    pub arch: Arch,
}

/// The FMI 2.0 names, with their platforms.
const FMI2_NAMES: [(&str, Platform); 6] = [
    ("linux64", Platform::LINUX64),
    ("linux32", Platform { os: Os::Linux, arch: Arch::X86 }),
    ("win64", Platform::WIN64),
    ("win32", Platform { os: Os::Windows, arch: Arch::X86 }),
    ("darwin64", Platform::DARWIN64),
    ("darwin32", Platform { os: Os::Darwin, arch: Arch::X86 }),
];

impl Platform {
    pub const LINUX64: Platform = Platform { os: Os::Linux, arch: Arch::X86_64 };
    pub const WIN64: Platform = Platform { os: Os::Windows, arch: Arch::X86_64 };
    pub const DARWIN64: Platform = Platform { os: Os::Darwin, arch: Arch::X86_64 };

    /// The folder name: the FMI 2.0 name when there is one, else `<arch>-<os>`.
    pub fn folder(self) -> String {
        match FMI2_NAMES.iter().find(|(_, p)| *p == self) {
            Some((name, _)) => (*name).to_string(),
            None => format!("{}-{}", self.arch.name(), self.os.name()),
        }
    }

    /// The platform tuple `<arch>-<os>` (FMI 3.0's folder name for every platform).
    pub fn tuple(self) -> String {
        format!("{}-{}", self.arch.name(), self.os.name())
    }

    /// The FMI 2.0 archive entry of the binary of model identifier `id`: `binaries/win64/<id>.dll`.
    pub fn entry(self, id: &str) -> String {
        format!("binaries/{}/{id}.{}", self.folder(), self.os.extension())
    }

    /// A platform name: an FMI 2.0 folder name (`linux64`) or a tuple `<arch>-<os>`
    /// (`x86_64-linux`, `aarch64-darwin`); anything else is an error that lists the accepted
    /// names.
    pub fn parse(name: &str) -> Result<Platform> {
        if let Some((_, p)) = FMI2_NAMES.iter().find(|(n, _)| *n == name) {
            return Ok(*p);
        }
        if let Some((arch, os)) = name.split_once('-') {
            let arch = Arch::ALL.into_iter().find(|a| a.name() == arch);
            let os = Os::ALL.into_iter().find(|o| o.name() == os);
            if let (Some(arch), Some(os)) = (arch, os) {
                return Ok(Platform { os, arch });
            }
        }
        let arches: Vec<&str> = Arch::ALL.iter().map(|a| a.name()).collect();
        let oses: Vec<&str> = Os::ALL.iter().map(|o| o.name()).collect();
        bail!(
            "unknown platform `{name}`: expected one of linux64, linux32, win64, win32, darwin64, darwin32, or \
             <arch>-<os> with arch in {{{}}} and os in {{{}}} (e.g. aarch64-linux)",
            arches.join(", "),
            oses.join(", ")
        )
    }

    /// The platform of the machine `lvfmu` was compiled for (cfg target_os / target_arch):
    /// what a plain `lvfmu build` produces. `Err` on an operating system or architecture that
    /// has no platform folder here.
    pub fn host() -> Result<Platform> {
        let os = if cfg!(target_os = "linux") {
            Os::Linux
        } else if cfg!(target_os = "windows") {
            Os::Windows
        } else if cfg!(target_os = "macos") {
            Os::Darwin
        } else {
            bail!("lvfmu build: this operating system ({}) has no FMI platform folder", std::env::consts::OS)
        };
        let arch = if cfg!(target_arch = "x86_64") {
            Arch::X86_64
        } else if cfg!(target_arch = "x86") {
            Arch::X86
        } else if cfg!(target_arch = "aarch64") {
            Arch::Aarch64
        } else if cfg!(target_arch = "riscv64") {
            Arch::Riscv64
        } else {
            bail!("lvfmu build: this architecture ({}) has no FMI platform folder here", std::env::consts::ARCH)
        };
        Ok(Platform { os, arch })
    }
}

impl fmt::Display for Platform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.folder())
    }
}

impl std::str::FromStr for Platform {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Platform> {
        Platform::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in ["linux64", "linux32", "win64", "win32", "darwin64", "darwin32", "aarch64-linux", "aarch64-darwin"]
        {
            let p = Platform::parse(name).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(p.folder(), name);
        }
        assert_eq!(
            Platform::parse("win64").map(|p| p.entry("lv_pd")).ok().as_deref(),
            Some("binaries/win64/lv_pd.dll")
        );
        assert_eq!(
            Platform::parse("aarch64-darwin").map(|p| p.entry("lv_pd")).ok().as_deref(),
            Some("binaries/aarch64-darwin/lv_pd.dylib")
        );
    }

    #[test]
    fn refused_names_say_why() {
        // Both spellings of a platform with an FMI 2.0 name are read; it is written as linux64.
        assert_eq!(Platform::parse("x86_64-linux").ok(), Some(Platform::LINUX64));
        assert_eq!(Platform::LINUX64.folder(), "linux64");
        assert_eq!(Platform::LINUX64.tuple(), "x86_64-linux");
        let e = Platform::parse("win65").err().map(|e| e.to_string()).unwrap_or_default();
        assert!(e.contains("unknown platform `win65`") && e.contains("aarch64-linux"), "{e}");
        assert!(Platform::parse("sparc-linux").is_err());
        assert!(Platform::parse("").is_err());
    }

    #[test]
    fn cargo_names() {
        assert_eq!(Os::Linux.cargo_cdylib_name("lv_pd"), "liblv_pd.so");
        assert_eq!(Os::Darwin.cargo_cdylib_name("lv_pd"), "liblv_pd.dylib");
        assert_eq!(Os::Windows.cargo_cdylib_name("lv_pd"), "lv_pd.dll");
    }

    #[test]
    fn host_is_named() {
        // This test runs on the machine it was compiled for.
        let h = Platform::host().ok();
        let want = match (std::env::consts::OS, std::env::consts::ARCH) {
            ("linux", "x86_64") => "linux64",
            ("windows", "x86_64") => "win64",
            ("macos", "x86_64") => "darwin64",
            ("macos", "aarch64") => "aarch64-darwin",
            ("linux", "aarch64") => "aarch64-linux",
            (os, arch) => panic!("no expectation for {os}/{arch}: add it here"),
        };
        assert_eq!(h.map(Platform::folder).as_deref(), Some(want));
    }
}
