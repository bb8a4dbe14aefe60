//! FMU state: get / set / free, serialization and deserialization.

use super::null_arg;
use super::OK;
use crate::instance::{masks, Instance};
use crate::snapshot::Snapshot;
use crate::types::*;
use lv_fmu_core::ptr::{in_slice, inout_ref, out_ref, out_slice};
use lv_fmu_core::Model;

fn state_supported<M: Model>(inst: &Instance<M>, f: &str, serialize: bool) -> Result<(), fmi2Status> {
    let info = M::info();
    if !info.can_get_and_set_fmu_state {
        return Err(inst.error(&format!("{f}: not supported (canGetAndSetFMUstate=\"false\")")));
    }
    if serialize && !info.can_serialize {
        return Err(inst.error(&format!("{f}: not supported (canSerializeFMUstate=\"false\")")));
    }
    Ok(())
}

/// The snapshot behind an `fmi2FMUstate`, if it is one of ours.
///
/// # Safety
/// `s` is NULL or an FMU state returned by this FMU and not yet freed (module contract, "FMU
/// states"), and no other reference to it is in use while `'a` lasts.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Option<&'a mut Snapshot> {
    // SAFETY: this function's contract is `snapshot_ref`'s.
    unsafe { lv_fmu_core::fmu_state::snapshot_ref(s) }
}

/// Stores `snap` into `*out` ([`lv_fmu_core::fmu_state::store_snapshot`]).
fn store_snapshot<M: Model>(inst: &Instance<M>, f: &str, out: &mut fmi2FMUstate, snap: Snapshot) -> fmi2Status {
    // SAFETY: a non-NULL `*FMUstate` passed to fmi2GetFMUstate / fmi2DeSerializeFMUstate is a
    // state of this FMU not yet freed (module contract, "out-pointers"); nothing else borrows it.
    match unsafe { lv_fmu_core::fmu_state::store_snapshot(out, snap) } {
        Ok(()) => OK,
        Err(_) => inst.error(&format!("{f}: *FMUstate is neither NULL nor an FMU state of this FMU")),
    }
}

/// # Safety
/// Module contract for `c` and for `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    let f = "fmi2GetFMUstate";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = state_supported(inst, f, false) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers"); `inout_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUstate is NULL"));
        };
        let snap = Snapshot::capture(&inst.core, inst.state);
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        store_snapshot(inst, f, out, snap)
    })
}

/// # Safety
/// Module contract for `c` and `fmu_state` (NULL or a state of this FMU).
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, fmu_state: fmi2FMUstate) -> fmi2Status {
    let f = "fmi2SetFMUstate";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = state_supported(inst, f, false) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); it is a separate allocation from the instance borrowed as `inst`.
        let Some(snap) = (unsafe { snapshot(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUstate is NULL or not an FMU state of this FMU"));
        };
        match snap.restore(&mut inst.core) {
            Ok(state) => {
                inst.state = state;
                inst.trace(|| format!("{f}: restored t = {}, state {}", inst.core.time, inst.state.name()));
                OK
            }
            // Refused before anything was changed: an ordinary fmi2Error.
            Err(e) if e.left_instance_unchanged() => inst.error(&format!("{f}: {e}")),
            // The model may be half-restored: state error.
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU,
/// not used by the importer after this call).
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    let f = "fmi2FreeFMUstate";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers"); `inout_ref` refuses NULL and misalignment.
        let Some(slot) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUstate is NULL"));
        };
        // SAFETY: `*FMUstate` is NULL or a state of this FMU not yet freed, not used by the
        // importer after this call (contract, "FMU states").
        match unsafe { lv_fmu_core::fmu_state::free_snapshot::<crate::MachineState>(slot) } {
            Ok(()) => OK,
            Err(_) => inst.error(&format!("{f}: *FMUstate is not an FMU state of this FMU")),
        }
    })
}

/// # Safety
/// Module contract for `c`, `fmu_state` (NULL or a state of this FMU) and the out-pointer `size`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = "fmi2SerializedFMUstateSize";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = state_supported(inst, f, true) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `size` is NULL or writable (contract, "out-pointers"). The helpers refuse
        // NULL and misalignment.
        let (snap, out) = unsafe { (snapshot(fmu_state), out_ref(size)) };
        let Some(snap) = snap else {
            return inst.error(&format!("{f}: FMUstate is NULL or not an FMU state of this FMU"));
        };
        let Some(out) = out else {
            return inst.error(&format!("{f}: size is NULL"));
        };
        out.write(snap.serialized_len());
        OK
    })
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
    let f = "fmi2SerializeFMUstate";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = state_supported(inst, f, true) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `snapshot` refuses NULL, misaligned and magic-less pointers.
        let Some(snap) = (unsafe { snapshot(fmu_state) }) else {
            return inst.error(&format!("{f}: FMUstate is NULL or not an FMU state of this FMU"));
        };
        let bytes = match snap.serialize() {
            Ok(b) => b,
            Err(e) => return inst.error(&format!("{f}: {e}")),
        };
        if size < bytes.len() {
            return inst.error(&format!(
                "{f}: buffer of {size} bytes is too small, {} needed (see fmi2SerializedFMUstateSize)",
                bytes.len()
            ));
        }
        // SAFETY: `serialized_state` is NULL or writable for `size` bytes (contract, "arrays"),
        // and `bytes.len() <= size` was checked just above; `out_slice` refuses NULL.
        let Some(out) = (unsafe { out_slice(serialized_state.cast::<u8>(), bytes.len()) }) else {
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
pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2DeSerializeFMUstate";
    on_instance!(c, f, masks::FMU_STATE, |inst| {
        if let Err(s) = state_supported(inst, f, true) {
            return s;
        }
        // SAFETY: `serialized_state` is NULL or readable for `size` bytes (contract, "arrays");
        // `fmu_state` is NULL or readable and writable (contract, "out-pointers"); the helpers
        // refuse NULL and misalignment.
        let (bytes, out) = unsafe { (in_slice(serialized_state.cast::<u8>(), size), inout_ref(fmu_state)) };
        let Some(bytes) = bytes else {
            return null_arg(inst, f, "serializedState[]", size);
        };
        let Some(out) = out else {
            return inst.error(&format!("{f}: FMUstate is NULL"));
        };
        let v = &inst.core.values;
        let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
        match Snapshot::deserialize(bytes, &inst.core.token, shape) {
            Ok(snap) => {
                // Refuse here what fmi2SetFMUstate would refuse: a state of the other
                // interface, and (putting the instance in state error) a model state the model
                // refuses, checked on a copy.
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
                store_snapshot(inst, f, out, snap)
            }
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}
