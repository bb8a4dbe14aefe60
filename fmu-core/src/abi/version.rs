//! What an FMI version's C interface tells the shared glue: [`FmiAbi`] (status type, machine
//! state, logger, names, the reaction to an error) and [`AbiState`] (the states the shared glue
//! enters or tests); the interface bits of the allowed-state masks ([`masks`]).

use crate::fmu_state::SnapshotState;
use crate::log::Severity;
use crate::settable::SetPhase;
use std::ffi::CStr;
use std::fmt::Debug;

/// The machine state of an FMI version, as far as the shared glue needs it.
pub trait AbiState: SnapshotState + Eq {
    const INSTANTIATED: Self;
    const INITIALIZATION_MODE: Self;
    const CONTINUOUS_TIME_MODE: Self;
    const TERMINATED: Self;
    const FATAL: Self;
    /// Every state, in the order of their bits.
    const ALL: &'static [Self];
    /// The state's bit in an allowed-state mask.
    fn bit(self) -> u32;
    /// A state after initialization in which outputs follow the inputs (getters recompute them).
    fn running(self) -> bool;
    /// The setter rule of the state (which variables a setter may set in it).
    fn set_phase(self) -> SetPhase;
}

/// One FMI version's C interface, as the shared [`Instance`](super::Instance) and glue see it.
pub trait FmiAbi: Sized + 'static {
    /// The C status enum (`fmi2Status`, `fmi3Status`).
    type Status: Copy + PartialEq + Debug;
    type State: AbiState;
    /// What the instance keeps to reach the importer's logger.
    type Logger;
    /// The version's own fields of an instance.
    type Extra;
    /// The first field of every instance (best-effort refusal of foreign pointers).
    const MAGIC: u64;
    const OK: Self::Status;
    const WARNING: Self::Status;
    const ERROR: Self::Status;
    const FATAL: Self::Status;
    /// The functions' prefix: `fmi2`, `fmi3`.
    const PREFIX: &'static str;
    /// How the standard spells an FMU state in names: `FMUstate`, `FMUState`.
    const FMU_STATE: &'static str;
    /// What a failed model call's message adds: the state the FMU is in now and the way out.
    const FAIL_NOTE: &'static str;
    /// Calls the importer's logger (never through printf formatting).
    fn call_logger(logger: &Self::Logger, instance_name: &CStr, status: Self::Status, category: &str, message: &str);
    /// The state after a model call failed.
    fn failed(state: Self::State) -> Self::State;
    /// The state after a call returned the error status (FMI 3.0: terminated).
    fn after_error(state: Self::State) -> Self::State;
    /// What `Reset` does to the version's own fields.
    fn reset_extra(extra: &mut Self::Extra);

    /// The logging policy's severity of a status.
    fn severity(status: Self::Status) -> Severity {
        if status == Self::ERROR || status == Self::FATAL {
            Severity::Error
        } else if status == Self::WARNING {
            Severity::Warning
        } else {
            Severity::Info
        }
    }
}

/// The interface bits of an allowed-state mask: each mask holds the state bits
/// ([`AbiState::bit`]) plus the bits of the interfaces the function belongs to.
pub mod masks {
    use crate::Interface;

    /// The function belongs to Co-Simulation.
    pub const CS: u32 = 1 << 30;
    /// The function belongs to Model Exchange.
    pub const ME: u32 = 1 << 31;
    /// Both interface bits.
    pub const BOTH: u32 = CS | ME;
    /// The state bits of a mask.
    pub const STATES: u32 = !BOTH;
    /// Names of the states in `mask`, for messages.
    pub fn states<S: super::AbiState>(mask: u32) -> String {
        let v: Vec<&str> = S::ALL.iter().filter(|s| mask & STATES & s.bit() != 0).map(|s| s.name()).collect();
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    }
    /// The interface bit of an instance of `interface`.
    pub const fn of_interface(interface: Interface) -> u32 {
        match interface {
            Interface::CoSimulation => CS,
            Interface::ModelExchange => ME,
        }
    }
}
