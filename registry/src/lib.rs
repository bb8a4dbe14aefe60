//! # lv-fmus — the one registry of the workspace's FMUs
//!
//! [`fmu_list!`] below is the only place that lists the FMUs. Everything that needs "every FMU"
//! or "the FMU of this autopilot" reads it:
//!
//! - [`FMUS`]: one [`Fmu`] per entry (identifier, package, [`Role`], variable table,
//!   documentation, case-study parameters) — `lvfmu build`, `lvfmu validate`, the
//!   co-simulation master and `lvfmu list [--json]` (which the shell scripts and the Python
//!   tests read);
//! - [`for_each_fmu!`]: a generic function instantiated for each entry's `Model` type — the
//!   in-process conformance grid, the fuzzers and the benchmark.
//!
//! Adding an FMU: its crate (a `lv_fmu_core::Model`, `model_info()`, `documentation()`, `documentation_html()`),
//! a dependency line in this crate's Cargo.toml, and one entry in [`fmu_list!`] (which also
//! re-exports the crate, for [`for_each_fmu!`]).

use lv_model_description::{Documentation, ModelInfo};
use lv_reference::case_study::{GainSet, Gains};
pub use lv_reference::scenario::AutopilotKind;
use lv_reference::scenario::Run;

/// The registry. One entry per FMU:
///
/// ```text
/// "<modelIdentifier>", "<cargo package>", <crate>::<Model type>, <Role>, <parameters of a run>;
/// ```
///
/// The role is `Plant`, `Autopilot(<AutopilotKind variant>)`, `Guidance` or `ClosedLoop`; the parameters are what the
/// co-simulation master sets in initialization mode for a case-study [`Run`] (a closure
/// `|run, gains, gain_set| -> Vec<(name, value)>`). The order is the build order and the order
/// of [`FMUS`] and [`for_each_fmu!`].
///
/// The macro hands the list to another macro of this crate (`$callback!((args) list)`); use
/// [`FMUS`] or [`for_each_fmu!`] instead of calling it.
#[doc(hidden)]
#[macro_export]
macro_rules! fmu_list {
    ($callback:ident ! ( $($args:tt)* )) => {
        $crate::$callback! { ( $($args)* )
            "lv_plant", "lv-plant-fmu", lv_plant::PlantFmu, Plant,
                |run, _, _| lv_plant::parameters_for(&run.plant, &run.x0);
            // The case study flies the paper's gains (kp, kd rounded as section 5.1 does; the κ of
            // its variant; the sampled set of `Gains`): manual gains (`gains` = 1).
            "lv_pd", "lv-pd-fmu", lv_pd::PdFmu, Autopilot(Pd),
                |_, gains, _| vec![("gains", 1.0), ("kp_manual", gains.pd.kp), ("kd_manual", gains.pd.kd)];
            "lv_backstepping", "lv-backstepping-fmu", lv_backstepping::BacksteppingFmu, Autopilot(Backstepping),
                |run, gains, gain_set| {
                    let mut p = vec![
                        ("gains", 1.0),
                        ("kp_manual", gains.pd.kp),
                        ("kd_manual", gains.pd.kd),
                        (
                            "kappa_sampled_manual_1",
                            match gain_set {
                                GainSet::Paper | GainSet::Sampled => gains.sampled.kappa[0],
                                GainSet::Scheduled => gains.scheduled.kappa[0],
                                GainSet::Braking => gains.braking.kappa[0],
                            },
                        ),
                        ("delta_max", run.plant.vehicle.delta_max),
                        ("gain_set", f64::from(gain_set.fmu_gain_set())),
                    ];
                    // The braking set's deceleration A (only read with gain_set = 3).
                    if let (GainSet::Braking, Some(b)) = (gain_set, gains.braking.brake) {
                        p.push(("brake_accel_manual", b.accel));
                    }
                    p.extend($crate::KAPPA_MANUAL.iter().copied().zip(gains.kappa.kappa));
                    p
                };
            // The adaptive PD keeps its defaults, which are the case study's design.
            "lv_adaptive_pd", "lv-adaptive-pd-fmu", lv_adaptive_pd::AdaptivePdFmu, Autopilot(AdaptivePd),
                |_, _, _| Vec::new();
            "lv_guidance", "lv-guidance-fmu", lv_guidance::GuidanceFmu, Guidance,
                |run, _, _| lv_guidance::parameters_for(&run.command);
            // Plant + actuator + backstepping (paper κ) in one FMU: not part of the master's loops.
            "lv_pitch_loop", "lv-pitch-loop-fmu", lv_pitch_loop::PitchLoopFmu, ClosedLoop,
                |run, _, _| lv_pitch_loop::parameters_for(&run.plant, &run.x0);
        }
    };
}

/// The names of the backstepping FMU's manual κ1..κ10.
#[doc(hidden)]
pub const KAPPA_MANUAL: [&str; 10] = [
    "kappa_manual_1",
    "kappa_manual_2",
    "kappa_manual_3",
    "kappa_manual_4",
    "kappa_manual_5",
    "kappa_manual_6",
    "kappa_manual_7",
    "kappa_manual_8",
    "kappa_manual_9",
    "kappa_manual_10",
];

/// What an FMU is in the case study's loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The vehicle: inputs `delta_c`; outputs `theta`, `q`, `delta`, … (one per workspace).
    Plant,
    /// An autopilot: inputs `theta`, `q`, `theta_c` (and `delta` if it reads the actuator);
    /// output `delta_c`. At most one FMU per kind.
    Autopilot(AutopilotKind),
    /// The guidance command: no inputs; outputs `theta_c`, `theta_c_dot` (at most one).
    Guidance,
    /// A whole closed loop in one FMU (plant + actuator + autopilot): input `theta_c` (and
    /// `theta_c_dot`), the plant's outputs. Built, validated and tested like the others; the
    /// co-simulation master, the case study and the SSP writer do not use it.
    ClosedLoop,
}

impl Role {
    /// `plant`, `autopilot`, `guidance` or `closed-loop`.
    pub fn name(&self) -> &'static str {
        match self {
            Role::Plant => "plant",
            Role::Autopilot(_) => "autopilot",
            Role::Guidance => "guidance",
            Role::ClosedLoop => "closed-loop",
        }
    }

    /// The autopilot kind, for an autopilot.
    pub fn autopilot(&self) -> Option<AutopilotKind> {
        match self {
            Role::Plant | Role::Guidance | Role::ClosedLoop => None,
            Role::Autopilot(k) => Some(*k),
        }
    }
}

/// The parameters the co-simulation master sets for a run: (variable name, value).
pub type Parameters = fn(&Run, &Gains, GainSet) -> Vec<(&'static str, f64)>;

/// One FMU of the workspace.
#[derive(Clone, Copy)]
pub struct Fmu {
    /// The model identifier: lib name, binary `<id>.so`, archive `<id>.fmu`.
    pub id: &'static str,
    /// The cargo package of its crate.
    pub package: &'static str,
    pub role: Role,
    /// Its variable table (modelDescription.xml, token).
    pub model_info: fn() -> &'static ModelInfo,
    /// Its documentation/index.html (`documentation().html(model_info())`).
    pub documentation_html: fn() -> String,
    /// Its intro and equations, the one source of both documentation pages (index.html and
    /// `docs/fmus/<id>.md`, `lvfmu docs`).
    pub documentation: fn() -> Documentation,
    /// Its parameters for a case-study run.
    pub parameters: Parameters,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu").field("id", &self.id).field("package", &self.package).field("role", &self.role).finish()
    }
}

#[doc(hidden)]
#[macro_export]
macro_rules! __fmu_table {
    (() $( $id:literal, $package:literal, $krate:ident :: $ty:ident, $role:ident $(($kind:ident))?, $params:expr; )*) => {
        $(
            #[doc = concat!("The crate of `", $id, "` (package `", $package, "`).")]
            pub use $krate;
        )*

        const LIST: &[Fmu] = &[ $(
            Fmu {
                id: $id,
                package: $package,
                role: Role::$role $((AutopilotKind::$kind))?,
                model_info: $krate::model_info,
                documentation_html: $krate::documentation_html,
                documentation: $krate::documentation,
                parameters: $params,
            },
        )* ];
    };
}

fmu_list!(__fmu_table!());

/// Every FMU of the workspace, in the order of [`fmu_list!`] (the build order).
pub static FMUS: &[Fmu] = LIST;

/// Index of the plant in [`FMUS`]; checked at compile time: exactly one plant, at most one FMU
/// per autopilot kind, at most one guidance, no identifier twice.
const PLANT: usize = {
    let mut plant = usize::MAX;
    let mut i = 0;
    while i < LIST.len() {
        match LIST[i].role {
            Role::Plant => {
                assert!(plant == usize::MAX, "lv-fmus: two plants in the registry");
                plant = i;
            }
            Role::Guidance => {
                let mut j = i + 1;
                while j < LIST.len() {
                    assert!(!matches!(LIST[j].role, Role::Guidance), "lv-fmus: two guidance FMUs in the registry");
                    j += 1;
                }
            }
            Role::ClosedLoop => {}
            Role::Autopilot(k) => {
                let mut j = i + 1;
                while j < LIST.len() {
                    if let Role::Autopilot(l) = LIST[j].role {
                        assert!(k as u8 != l as u8, "lv-fmus: two FMUs for one autopilot kind");
                    }
                    j += 1;
                }
            }
        }
        let mut j = i + 1;
        while j < LIST.len() {
            assert!(!const_str_eq(LIST[i].id, LIST[j].id), "lv-fmus: an identifier is registered twice");
            j += 1;
        }
        i += 1;
    }
    assert!(plant != usize::MAX, "lv-fmus: no plant in the registry");
    plant
};

const fn const_str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The plant FMU.
pub fn plant() -> &'static Fmu {
    &FMUS[PLANT]
}

/// The FMU of an autopilot kind, if one is registered.
pub fn autopilot(kind: AutopilotKind) -> Option<&'static Fmu> {
    FMUS.iter().find(|f| f.role == Role::Autopilot(kind))
}

/// The guidance FMU, if one is registered.
pub fn guidance() -> Option<&'static Fmu> {
    FMUS.iter().find(|f| f.role == Role::Guidance)
}

/// The closed-loop FMUs (role [`Role::ClosedLoop`]).
pub fn closed_loops() -> impl Iterator<Item = &'static Fmu> {
    FMUS.iter().filter(|f| f.role == Role::ClosedLoop)
}

/// The FMU with this model identifier.
pub fn by_id(id: &str) -> Option<&'static Fmu> {
    FMUS.iter().find(|f| f.id == id)
}

/// Calls a generic function once per registered FMU, with the entry's `Model` type, and
/// returns the results as an array (in the order of [`FMUS`]):
///
/// ```ignore
/// fn glue<M: lv_fmu_core::Model>(fmu: &lv_fmus::Fmu) -> Box<dyn Api> { Box::new(Glue::<M>::default()) }
/// let all: [Box<dyn Api>; lv_fmus::FMUS.len()] = lv_fmus::for_each_fmu!(glue);
/// let tallies = lv_fmus::for_each_fmu!(fuzz, &seeds, &mut rng); // fuzz::<M>(fmu, &seeds, &mut rng)
/// ```
///
/// `f::<M>(fmu: &'static Fmu, args…)`: the extra arguments are repeated for every call, in
/// order (so `&mut x` may be passed).
#[macro_export]
macro_rules! for_each_fmu {
    ($f:ident $(, $arg:expr)* $(,)?) => {
        $crate::fmu_list!(__for_each_fmu!($f ($($arg),*)))
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __for_each_fmu {
    (($f:ident $args:tt) $( $id:literal, $package:literal, $krate:ident :: $ty:ident, $role:ident $(($kind:ident))?, $params:expr; )*) => {
        [ $( $crate::__call_with_fmu!(
            $f,
            $crate::$krate::$ty,
            $crate::by_id($id).unwrap_or_else(|| unreachable!("{} is in the registry", $id)),
            $args
        ) ),* ]
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __call_with_fmu {
    ($f:ident, $t:ty, $fmu:expr, ($($arg:expr),*)) => {
        $f::<$t>($fmu $(, $arg)*)
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use lv_fmu_core::Model;

    fn identity<M: Model>(fmu: &'static Fmu) -> (&'static str, &'static str, bool) {
        (fmu.id, M::info().model_identifier, std::ptr::eq(M::info(), (fmu.model_info)()))
    }

    #[test]
    fn entries_match_their_model_types() {
        let all = for_each_fmu!(identity);
        assert_eq!(all.len(), FMUS.len());
        for ((id, model_id, same_table), fmu) in all.into_iter().zip(FMUS) {
            assert_eq!(id, fmu.id, "for_each_fmu! and FMUS are in the same order");
            assert_eq!(model_id, id, "{id}: the Model's modelIdentifier is the registered id");
            assert!(same_table, "{id}: model_info() is the Model's table");
            assert_eq!(fmu.package.replace('-', "_").trim_end_matches("_fmu"), id, "{id}: package name");
        }
    }

    #[test]
    fn roles() {
        assert_eq!(plant().role, Role::Plant);
        assert_eq!(plant().id, "lv_plant");
        for k in [AutopilotKind::Pd, AutopilotKind::Backstepping, AutopilotKind::AdaptivePd] {
            let f = autopilot(k).unwrap_or_else(|| panic!("no FMU for {k:?}"));
            assert_eq!(f.role.autopilot(), Some(k));
            assert_eq!(by_id(f.id).map(|g| g.package), Some(f.package));
        }
        assert!(by_id("lv_nothing").is_none());
        let g = guidance().unwrap_or_else(|| panic!("no guidance FMU"));
        assert_eq!((g.id, g.role.name(), g.role.autopilot()), ("lv_guidance", "guidance", None));
        let c = closed_loops().next().unwrap_or_else(|| panic!("no closed-loop FMU"));
        assert_eq!((c.id, c.role.name(), c.role.autopilot()), ("lv_pitch_loop", "closed-loop", None));
    }
}
