//! The FMI 2.0 FMU state: lv-fmu-core's snapshot ([`GenericSnapshot`]) over the FMI 2.0
//! machine states (the numbering of the serialized format).

use crate::instance::MachineState;
use lv_fmu_core::fmu_state::{GenericSnapshot, SnapshotState, STATE_MAGIC};
use lv_fmu_core::{FmiVersion, Interface};

impl SnapshotState for MachineState {
    const VERSION: FmiVersion = FmiVersion::Fmi2;
    const MAGIC: u64 = STATE_MAGIC;
    fn to_u8(self) -> u8 {
        MachineState::to_u8(self)
    }
    fn from_u8(x: u8) -> Option<Self> {
        MachineState::from_u8(x)
    }
    fn name(self) -> &'static str {
        MachineState::name(self)
    }
    fn restorable(self, interface: Interface) -> bool {
        // The states of the other interface are never entered by an instance of this one.
        !matches!(self, MachineState::Fatal | MachineState::StepInProgress)
            && MachineState::of(interface).any(|s| s == self)
    }
}

/// An FMU state of the FMI 2.0 interface.
pub type Snapshot = GenericSnapshot<MachineState>;

#[cfg(test)]
mod tests;
