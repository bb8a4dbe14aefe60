//! FMU state: get / set / free, serialization and deserialization.

use super::ptr::{in_slice, inout_ref, null_arg, out_ref, out_slice};
use super::OK;
use crate::fmu_state::Snapshot;
use crate::instance::{masks, Instance};
use crate::types::*;
use crate::Model;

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

/// The snapshot behind an `fmi2FMUstate`, if it is one of ours (non-NULL, aligned, carrying
/// the snapshot magic number).
///
/// # Safety
/// `s` is NULL or an FMU state returned by this FMU and not yet freed (module contract, "FMU
/// states"), and no other reference to it is in use while `'a` lasts.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Option<&'a mut Snapshot> {
    let p = s.cast::<Snapshot>();
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned checked above; by the contract `p` is a live `Snapshot`
    // allocated by `store_snapshot`, so reading its first field (the magic, first in the
    // `repr(C)` struct) and borrowing it are valid. The magic check only catches a stale or
    // foreign pointer on a best-effort basis; it does not replace the contract.
    unsafe {
        if p.cast::<u64>().read() != crate::fmu_state::STATE_MAGIC {
            return None;
        }
        let snap = &mut *p;
        snap.is_valid().then_some(snap)
    }
}

/// Stores `snap` into `*out`: reuses the state already there (if it is one of ours), else
/// allocates a new one (a leaked `Box<Snapshot>`, freed by [`free_fmu_state`]).
fn store_snapshot<M: Model>(inst: &Instance<M>, f: &str, out: &mut fmi2FMUstate, snap: Snapshot) -> fmi2Status {
    let existing = *out;
    if existing.is_null() {
        *out = Box::into_raw(Box::new(snap)).cast();
        return OK;
    }
    // SAFETY: a non-NULL `*FMUstate` passed to fmi2GetFMUstate / fmi2DeSerializeFMUstate is a
    // state of this FMU not yet freed (module contract, "out-pointers"); nothing else borrows it.
    if let Some(old) = unsafe { snapshot(existing) } {
        *old = snap;
        OK
    } else {
        inst.error(&format!("{f}: *FMUstate is neither NULL nor an FMU state of this FMU"))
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
        let snap = Snapshot::capture(inst);
        inst.trace(|| format!("{f} at t = {}", inst.time));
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
        match snap.restore(inst) {
            Ok(()) => {
                inst.trace(|| format!("{f}: restored t = {}, state {}", inst.time, inst.state.name()));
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
        let p = *slot;
        if p.is_null() {
            return OK;
        }
        // SAFETY: `*FMUstate` is NULL (handled above) or a state of this FMU not yet freed
        // (contract, "FMU states").
        let Some(snap) = (unsafe { snapshot(p) }) else {
            return inst.error(&format!("{f}: *FMUstate is not an FMU state of this FMU"));
        };
        snap.magic = 0;
        // SAFETY: `p` is a live state of this FMU (contract; `snapshot` accepted it), i.e. the
        // `Box<Snapshot>` leaked by `store_snapshot`; `snap`, the only reference to it, is not used
        // again, and `*FMUstate` is set to NULL below, so it is freed exactly once.
        drop(unsafe { Box::from_raw(p.cast::<Snapshot>()) });
        *slot = std::ptr::null_mut();
        OK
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
        let v = &inst.values;
        let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
        match Snapshot::deserialize(bytes, &inst.token, shape) {
            Ok(snap) => {
                // Refuse here what fmi2SetFMUstate would refuse: a state of the other
                // interface, and (putting the instance in state error) a model state the model
                // refuses, checked on a copy.
                if snap.interface != inst.interface {
                    return inst.error(&format!(
                        "{f}: the serialized state was taken from a {} instance; this instance is {}",
                        snap.interface.name(),
                        inst.interface.name()
                    ));
                }
                if let Err(e) = inst.model.clone().set_state(&snap.model_state) {
                    return inst.error(&format!("{f}: the model refuses the serialized state: {e}"));
                }
                store_snapshot(inst, f, out, snap)
            }
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}
