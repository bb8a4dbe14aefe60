//! FMU state: get / set / free, serialization and deserialization, through lv-fmu-core's snapshot
//! and its versioned, checksummed byte format (flag "written by FMI 3.0": a blob of the FMI 2.0
//! interface is refused, and the other way round).

use super::{null_arg, OK};
use crate::instance::{masks, Instance, State};
use crate::types::*;
use lv_fmu_core::fmu_state::{free_snapshot, snapshot_ref, store_snapshot, GenericSnapshot};
use lv_fmu_core::ptr::{in_slice, inout_ref, out_ref, out_slice};
use lv_fmu_core::Model;

/// An FMU state of the FMI 3.0 interface.
pub type Snapshot = GenericSnapshot<State>;

fn supported<M: Model>(inst: &Instance<M>, f: &str, serialize: bool) -> Result<(), fmi3Status> {
    let info = M::info();
    if !info.can_get_and_set_fmu_state {
        return Err(inst.error(&format!("{f}: not supported (canGetAndSetFMUState=\"false\")")));
    }
    if serialize && !info.can_serialize {
        return Err(inst.error(&format!("{f}: not supported (canSerializeFMUState=\"false\")")));
    }
    Ok(())
}

/// # Safety
/// `s` is NULL or an FMU state of this FMU not yet freed (module contract, "FMU states"), not
/// referenced elsewhere while `'a` lasts.
unsafe fn snapshot<'a>(s: fmi3FMUState) -> Option<&'a mut Snapshot> {
    // SAFETY: this function's contract is `snapshot_ref`'s.
    unsafe { snapshot_ref::<State>(s) }
}

fn store<M: Model>(inst: &Instance<M>, f: &str, out: &mut fmi3FMUState, snap: Snapshot) -> fmi3Status {
    // SAFETY: a non-NULL `*FMUState` given to fmi3GetFMUState / fmi3DeserializeFMUState is a
    // state of this FMU not yet freed (module contract, "out-pointers"); nothing else borrows it.
    match unsafe { store_snapshot(out, snap) } {
        Ok(()) => OK,
        Err(_) => inst.error(&format!("{f}: *FMUState is neither NULL nor an FMU state of this FMU")),
    }
}

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn get_fmu_state<M: Model>(c: fmi3Instance, fmu_state: *mut fmi3FMUState) -> fmi3Status {
    let f = "fmi3GetFMUState";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = supported(inst, f, false) {
            return s;
        }
        // SAFETY: NULL or readable and writable during the call (contract, "out-pointers").
        let Some(out) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUState is NULL"));
        };
        let snap = Snapshot::capture(&inst.core, inst.state);
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        store(inst, f, out, snap)
    })
}

/// # Safety
/// Module contract for `c` and `fmu_state` (NULL or a state of this FMU).
pub unsafe fn set_fmu_state<M: Model>(c: fmi3Instance, fmu_state: fmi3FMUState) -> fmi3Status {
    let f = "fmi3SetFMUState";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = supported(inst, f, false) {
            return s;
        }
        // SAFETY: NULL or a state of this FMU not yet freed (contract, "FMU states"), a
        // separate allocation from the instance.
        let Some(snap) = (unsafe { snapshot(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUState is NULL or not an FMU state of this FMU"));
        };
        match snap.restore(&mut inst.core) {
            Ok(state) => {
                inst.state = state;
                inst.trace(|| format!("{f}: restored t = {}, state {}", inst.core.time, inst.state.name()));
                OK
            }
            Err(e) if e.left_instance_unchanged() => inst.error(&format!("{f}: {e}")),
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU,
/// not used by the importer after this call).
pub unsafe fn free_fmu_state<M: Model>(c: fmi3Instance, fmu_state: *mut fmi3FMUState) -> fmi3Status {
    let f = "fmi3FreeFMUState";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        // SAFETY: NULL or readable and writable during the call (contract, "out-pointers").
        let Some(slot) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUState is NULL"));
        };
        // SAFETY: `*FMUState` is NULL or a state of this FMU not yet freed and not used by the
        // importer afterwards (contract, "FMU states").
        match unsafe { free_snapshot::<State>(slot) } {
            Ok(()) => OK,
            Err(_) => inst.error(&format!("{f}: *FMUState is not an FMU state of this FMU")),
        }
    })
}

/// # Safety
/// Module contract for `c`, `fmu_state` and the out-pointer `size`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi3Instance,
    fmu_state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let f = "fmi3SerializedFMUStateSize";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: `fmu_state` NULL or a state of this FMU (contract, "FMU states"); `size` NULL
        // or writable (contract, "out-pointers"); the helpers refuse NULL and misalignment.
        let (snap, out) = unsafe { (snapshot(fmu_state), out_ref(size)) };
        let Some(snap) = snap else {
            return inst.error(&format!("{f}: FMUState is NULL or not an FMU state of this FMU"));
        };
        let Some(out) = out else { return inst.error(&format!("{f}: size is NULL")) };
        out.write(snap.serialized_len());
        OK
    })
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
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: NULL or a state of this FMU not yet freed (contract, "FMU states").
        let Some(snap) = (unsafe { snapshot(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUState is NULL or not an FMU state of this FMU"));
        };
        let bytes = match snap.serialize() {
            Ok(b) => b,
            Err(e) => return inst.error(&format!("{f}: {e}")),
        };
        if size < bytes.len() {
            return inst.error(&format!(
                "{f}: buffer of {size} bytes is too small, {} needed (see fmi3SerializedFMUStateSize)",
                bytes.len()
            ));
        }
        // SAFETY: NULL or writable for `size` ≥ `bytes.len()` bytes (contract, "arrays").
        let Some(out) = (unsafe { out_slice(serialized_state, bytes.len()) }) else {
            return null_arg(inst, f, "serializedState[]", size);
        };
        for (o, b) in out.iter_mut().zip(&bytes) {
            o.write(*b);
        }
        OK
    })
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
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: `serialized_state` NULL or readable for `size` bytes (contract, "arrays");
        // `fmu_state` NULL or readable and writable (contract, "out-pointers").
        let (bytes, out) = unsafe { (in_slice(serialized_state, size), inout_ref(fmu_state)) };
        let Some(bytes) = bytes else { return null_arg(inst, f, "serializedState[]", size) };
        let Some(out) = out else { return inst.error(&format!("{f}: FMUState is NULL")) };
        let v = &inst.core.values;
        let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
        match Snapshot::deserialize(bytes, &inst.core.token, shape) {
            Ok(snap) => {
                if snap.interface != inst.core.interface {
                    return inst.error(&format!(
                        "{f}: the serialized state was taken from a {} instance; this instance is {}",
                        snap.interface.name(),
                        inst.core.interface.name()
                    ));
                }
                if let Err(e) = inst.core.model.clone().set_state(&snap.model_state) {
                    return inst.error(&format!("{f}: the model refuses the serialized state: {e}"));
                }
                store(inst, f, out, snap)
            }
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}
