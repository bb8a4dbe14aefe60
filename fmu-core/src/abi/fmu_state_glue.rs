//! The FMU-state functions of both versions (get, set, free, serialized size, serialize,
//! deserialize) over the snapshot and its byte format ([`crate::fmu_state`]). Each takes the C
//! function's name `f` and its allowed-state mask; messages spell the state as the version does
//! ([`FmiAbi::FMU_STATE`]).
//!
//! # Safety
//! The contract of [`crate::abi`] for every argument (its own `# Safety` names them).

use super::{FmiAbi, Instance};
use crate::fmu_state::{free_snapshot, snapshot_ref, store_snapshot, GenericSnapshot, SnapshotState};
use crate::ptr::{in_slice, inout_ref, out_ref, out_slice};
use crate::Model;
use std::ffi::c_void;

type Snapshot<A> = GenericSnapshot<<A as FmiAbi>::State>;

fn supported<A: FmiAbi, M: Model>(inst: &Instance<A, M>, f: &str, serialize: bool) -> Result<(), A::Status> {
    let (info, w) = (M::info(), A::FMU_STATE);
    if !info.can_get_and_set_fmu_state {
        return Err(inst.error(&format!("{f}: not supported (canGetAndSet{w}=\"false\")")));
    }
    if serialize && !info.can_serialize {
        return Err(inst.error(&format!("{f}: not supported (canSerialize{w}=\"false\")")));
    }
    Ok(())
}

/// The snapshot behind an FMU state, if it is one of ours.
///
/// # Safety
/// `s` is NULL or an FMU state returned by this FMU and not yet freed (module contract, "FMU
/// states"), and no other reference to it is in use while `'a` lasts.
unsafe fn snapshot<'a, A: FmiAbi>(s: *mut c_void) -> Option<&'a mut Snapshot<A>> {
    // SAFETY: this function's contract is `snapshot_ref`'s.
    unsafe { snapshot_ref::<A::State>(s) }
}

/// Stores `snap` into `*out` ([`store_snapshot`]).
fn store<A: FmiAbi, M: Model>(inst: &Instance<A, M>, f: &str, out: &mut *mut c_void, snap: Snapshot<A>) -> A::Status {
    // SAFETY: a non-NULL `*FMUstate` passed to get / deserialize is a state of this FMU not yet
    // freed (module contract, "out-pointers"); nothing else borrows it.
    match unsafe { store_snapshot(out, snap) } {
        Ok(()) => A::OK,
        Err(_) => inst.error(&format!("{f}: *{} is neither NULL nor an FMU state of this FMU", A::FMU_STATE)),
    }
}

/// `GetFMUstate`.
///
/// # Safety
/// Module contract for `c` and for `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn get<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    fmu_state: *mut *mut c_void,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        if let Err(s) = supported(inst, f, false) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers"); `inout_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: {} is NULL", A::FMU_STATE));
        };
        let snap = Snapshot::<A>::capture(&inst.core, inst.state);
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        store(inst, f, out, snap)
    })
}

/// `SetFMUstate`: a refusal before anything changed is an ordinary error; a model that may be
/// half-restored is a failure ([`Instance::fail`]).
///
/// # Safety
/// Module contract for `c` and `fmu_state` (NULL or a state of this FMU).
pub unsafe fn set<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    fmu_state: *mut c_void,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        if let Err(s) = supported(inst, f, false) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); it is a separate allocation from the instance borrowed as `inst`.
        let Some(snap) = (unsafe { snapshot::<A>(fmu_state) }) else {
            return inst.error(&format!("{f}: {} is NULL or not an FMU state of this FMU", A::FMU_STATE));
        };
        match snap.restore(&mut inst.core) {
            Ok(state) => {
                inst.state = state;
                inst.trace(|| format!("{f}: restored t = {}, state {}", inst.core.time, inst.state.name()));
                A::OK
            }
            Err(e) if e.left_instance_unchanged() => inst.error(&format!("{f}: {e}")),
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// `FreeFMUstate`.
///
/// # Safety
/// Module contract for `c` and `fmu_state` (an in/out pointer to NULL or a state of this FMU,
/// not used by the importer after this call).
pub unsafe fn free<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    fmu_state: *mut *mut c_void,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers"); `inout_ref` refuses NULL and misalignment.
        let Some(slot) = (unsafe { inout_ref(fmu_state) }) else {
            return inst.error(&format!("{f}: {} is NULL", A::FMU_STATE));
        };
        // SAFETY: `*FMUstate` is NULL or a state of this FMU not yet freed, not used by the
        // importer after this call (contract, "FMU states").
        match unsafe { free_snapshot::<A::State>(slot) } {
            Ok(()) => A::OK,
            Err(_) => inst.error(&format!("{f}: *{} is not an FMU state of this FMU", A::FMU_STATE)),
        }
    })
}

/// `SerializedFMUstateSize`.
///
/// # Safety
/// Module contract for `c`, `fmu_state` (NULL or a state of this FMU) and the out-pointer `size`.
pub unsafe fn serialized_size<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    fmu_state: *mut c_void,
    size: *mut usize,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `size` is NULL or writable (contract, "out-pointers"). The helpers refuse
        // NULL and misalignment.
        let (snap, out) = unsafe { (snapshot::<A>(fmu_state), out_ref(size)) };
        let Some(snap) = snap else {
            return inst.error(&format!("{f}: {} is NULL or not an FMU state of this FMU", A::FMU_STATE));
        };
        let Some(out) = out else {
            return inst.error(&format!("{f}: size is NULL"));
        };
        out.write(snap.serialized_len());
        A::OK
    })
}

/// `SerializeFMUstate`.
///
/// # Safety
/// Module contract for `c`, `fmu_state` (NULL or a state of this FMU) and `serialized_state`
/// (an output array of `size` bytes).
pub unsafe fn serialize<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    fmu_state: *mut c_void,
    serialized_state: *mut u8,
    size: usize,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `snapshot` refuses NULL, misaligned and magic-less pointers.
        let Some(snap) = (unsafe { snapshot::<A>(fmu_state) }) else {
            return inst.error(&format!("{f}: {} is NULL or not an FMU state of this FMU", A::FMU_STATE));
        };
        let bytes = match snap.serialize() {
            Ok(b) => b,
            Err(e) => return inst.error(&format!("{f}: {e}")),
        };
        if size < bytes.len() {
            return inst.error(&format!(
                "{f}: buffer of {size} bytes is too small, {} needed (see {}Serialized{}Size)",
                bytes.len(),
                A::PREFIX,
                A::FMU_STATE
            ));
        }
        // SAFETY: `serialized_state` is NULL or writable for `size` bytes (contract, "arrays"),
        // and `bytes.len() <= size` was checked just above; `out_slice` refuses NULL.
        let Some(out) = (unsafe { out_slice(serialized_state, bytes.len()) }) else {
            return inst.null_arg(f, "serializedState[]", size);
        };
        for (o, b) in out.iter_mut().zip(&bytes) {
            o.write(*b);
        }
        A::OK
    })
}

/// `DeSerializeFMUstate`: refuses here what `SetFMUstate` would refuse: a state of the other
/// interface, and a model state the model refuses (checked on a copy).
///
/// # Safety
/// Module contract for `c`, `serialized_state` (an input array of `size` bytes) and
/// `fmu_state` (an in/out pointer to NULL or a state of this FMU).
pub unsafe fn deserialize<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    serialized_state: *const u8,
    size: usize,
    fmu_state: *mut *mut c_void,
) -> A::Status {
    crate::on_instance!(A, c, f, mask, |inst| {
        if let Err(s) = supported(inst, f, true) {
            return s;
        }
        // SAFETY: `serialized_state` is NULL or readable for `size` bytes (contract, "arrays");
        // `fmu_state` is NULL or readable and writable (contract, "out-pointers"); the helpers
        // refuse NULL and misalignment.
        let (bytes, out) = unsafe { (in_slice(serialized_state, size), inout_ref(fmu_state)) };
        let Some(bytes) = bytes else {
            return inst.null_arg(f, "serializedState[]", size);
        };
        let Some(out) = out else {
            return inst.error(&format!("{f}: {} is NULL", A::FMU_STATE));
        };
        let v = &inst.core.values;
        let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
        match Snapshot::<A>::deserialize(bytes, &inst.core.token, shape) {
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
