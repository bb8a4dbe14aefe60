//! FMU state: get / set / free, serialization and deserialization (lv-fmu-core's
//! [`fmu_state_glue`], one mask: [`masks::FMU_STATE`]).

use super::Abi;
use crate::instance::masks::FMU_STATE;
use crate::types::*;
use lv_fmu_core::abi::fmu_state_glue;
use lv_fmu_core::Model;

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe { fmu_state_glue::get::<Abi, M>(c, "fmi2GetFMUstate", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c` and `fmu_state` (NULL or a state of this FMU).
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, fmu_state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::set::<Abi, M>(c, "fmi2SetFMUstate", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU,
/// not used by the importer after this call).
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::free::<Abi, M>(c, "fmi2FreeFMUstate", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c`, `fmu_state` (NULL or a state of this FMU) and the out-pointer `size`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::serialized_size::<Abi, M>(c, "fmi2SerializedFMUstateSize", FMU_STATE, fmu_state, size) }
}

/// # Safety
/// Module contract for `c`, `fmu_state` (NULL or a state of this FMU) and `serialized_state`
/// (an output array of `size` bytes).
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let bytes = serialized_state.cast::<u8>();
    // SAFETY: as `get_fmu_state` (`fmi2Byte` is a C char: the same bytes as `u8`).
    unsafe { fmu_state_glue::serialize::<Abi, M>(c, "fmi2SerializeFMUstate", FMU_STATE, fmu_state, bytes, size) }
}

/// # Safety
/// Module contract for `c`, `serialized_state` (an input array of `size` bytes) and
/// `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let bytes = serialized_state.cast::<u8>();
    // SAFETY: as `serialize_fmu_state`.
    unsafe { fmu_state_glue::deserialize::<Abi, M>(c, "fmi2DeSerializeFMUstate", FMU_STATE, bytes, size, fmu_state) }
}
