//! FMU state: get / set / free, serialization and deserialization (lv-fmu-core's
//! [`fmu_state_glue`], one mask: [`masks::FMU_STATE`]; the blob's flag "written by FMI 3.0"
//! refuses a blob of the FMI 2.0 interface, and the other way round).

use super::Abi;
use crate::instance::masks::FMU_STATE;
use crate::types::*;
use lv_fmu_core::abi::fmu_state_glue;
use lv_fmu_core::Model;

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, fmu_state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: this function's contract is the shared function's (the same C arguments).
    unsafe { fmu_state_glue::get::<Abi, M>(c, "fmi3GetFMUState", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c` and `fmu_state` (NULL or a state of this FMU).
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, fmu_state: fmi3FMUState) -> fmi3Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::set::<Abi, M>(c, "fmi3SetFMUState", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU,
/// not used by the importer after this call).
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, fmu_state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::free::<Abi, M>(c, "fmi3FreeFMUState", FMU_STATE, fmu_state) }
}

/// # Safety
/// Module contract for `c`, `fmu_state` and the out-pointer `size`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    fmu_state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::serialized_size::<Abi, M>(c, "fmi3SerializedFMUStateSize", FMU_STATE, fmu_state, size) }
}

/// # Safety
/// Module contract for `c`, `fmu_state` and `serialized_state` (an output array of `size`
/// bytes).
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi3Instance,
    fmu_state: fmi3FMUState,
    serialized_state: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let f = "fmi3SerializeFMUState";
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::serialize::<Abi, M>(c, f, FMU_STATE, fmu_state, serialized_state, size) }
}

/// # Safety
/// Module contract for `c`, `serialized_state` (an input array of `size` bytes) and
/// `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi3Instance,
    serialized_state: *const fmi3Byte,
    size: usize,
    fmu_state: *mut fmi3FMUState,
) -> fmi3Status {
    let f = "fmi3DeserializeFMUState";
    // SAFETY: as `get_fmu_state`.
    unsafe { fmu_state_glue::deserialize::<Abi, M>(c, f, FMU_STATE, serialized_state, size, fmu_state) }
}
