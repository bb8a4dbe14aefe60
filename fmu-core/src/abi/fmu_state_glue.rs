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

/// The preamble of the functions on an existing FMU state (set, serialized size, serialize):
/// the support check ([`supported`]), then the snapshot behind `s` (NULL and foreign pointers
/// refused).
///
/// # Safety
/// `s` is NULL or an FMU state returned by this FMU and not yet freed (module contract, "FMU
/// states"), and no other reference to it is in use while `'a` lasts.
unsafe fn supported_snapshot<'a, A: FmiAbi, M: Model>(
    inst: &Instance<A, M>,
    f: &str,
    serialize: bool,
    s: *mut c_void,
) -> Result<&'a mut Snapshot<A>, A::Status> {
    supported(inst, f, serialize)?;
    // SAFETY: this function's contract is `snapshot_ref`'s.
    let snap = unsafe { snapshot_ref::<A::State>(s) };
    snap.ok_or_else(|| inst.error(&format!("{f}: {} is NULL or not an FMU state of this FMU", A::FMU_STATE)))
}

/// The `*FMUstate` in/out pointer of get, free and deserialize (NULL and misalignment refused).
///
/// # Safety
/// `p` is NULL or readable and writable during the call (module contract, "out-pointers").
unsafe fn slot<'a, A: FmiAbi, M: Model>(
    inst: &Instance<A, M>,
    f: &str,
    p: *mut *mut c_void,
) -> Result<&'a mut *mut c_void, A::Status> {
    // SAFETY: this function's contract; `inout_ref` refuses NULL and misalignment.
    let slot = unsafe { inout_ref(p) };
    slot.ok_or_else(|| inst.error(&format!("{f}: {} is NULL", A::FMU_STATE)))
}

/// A body written with `?`: its early refusal or its result.
fn either<S>(r: Result<S, S>) -> S {
    r.unwrap_or_else(|s| s)
}

/// OK, or the refusal of a `*FMUstate` that is `what` of this FMU.
fn ok_or_foreign<A: FmiAbi, M: Model, E>(inst: &Instance<A, M>, f: &str, r: Result<(), E>, what: &str) -> A::Status {
    match r {
        Ok(()) => A::OK,
        Err(_) => inst.error(&format!("{f}: *{} is {what} of this FMU", A::FMU_STATE)),
    }
}

/// Stores `snap` into `*out` ([`store_snapshot`]).
fn store<A: FmiAbi, M: Model>(inst: &Instance<A, M>, f: &str, out: &mut *mut c_void, snap: Snapshot<A>) -> A::Status {
    // SAFETY: a non-NULL `*FMUstate` passed to get / deserialize is a state of this FMU not yet
    // freed (module contract, "out-pointers"); nothing else borrows it.
    let r = unsafe { store_snapshot(out, snap) };
    ok_or_foreign(inst, f, r, "neither NULL nor an FMU state")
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| either((|| {
        supported(inst, f, false)?;
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers").
        let out = unsafe { slot(inst, f, fmu_state) }?;
        let snap = Snapshot::<A>::capture(&inst.core, inst.state);
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        Ok(store(inst, f, out, snap))
    })()))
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| either((|| {
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); it is a separate allocation from the instance borrowed as `inst`.
        let snap = unsafe { supported_snapshot(inst, f, false, fmu_state) }?;
        Ok(match snap.restore(&mut inst.core) {
            Ok(state) => {
                inst.state = state;
                inst.trace(|| format!("{f}: restored t = {}, state {}", inst.core.time, inst.state.name()));
                A::OK
            }
            Err(e) if e.left_instance_unchanged() => inst.error(&format!("{f}: {e}")),
            Err(e) => inst.fail(&format!("{f}: {e}")),
        })
    })()))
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        // SAFETY: `fmu_state` is NULL or readable and writable during the call (contract,
        // "out-pointers").
        let slot = match unsafe { slot(inst, f, fmu_state) } {
            Ok(slot) => slot,
            Err(s) => return s,
        };
        // SAFETY: `*FMUstate` is NULL or a state of this FMU not yet freed, not used by the
        // importer after this call (contract, "FMU states").
        let r = unsafe { free_snapshot::<A::State>(slot) };
        ok_or_foreign(inst, f, r, "not an FMU state")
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| either((|| {
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `size` is NULL or writable (contract, "out-pointers"). The helpers refuse
        // NULL and misalignment.
        let (snap, out) = unsafe { (supported_snapshot(inst, f, true, fmu_state)?, out_ref(size)) };
        let out = out.ok_or_else(|| inst.error(&format!("{f}: size is NULL")))?;
        out.write(snap.serialized_len());
        Ok(A::OK)
    })()))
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| either((|| {
        // SAFETY: `fmu_state` is NULL or a state of this FMU not yet freed (contract, "FMU
        // states"); `supported_snapshot` refuses NULL, misaligned and magic-less pointers.
        let snap = unsafe { supported_snapshot(inst, f, true, fmu_state) }?;
        let bytes = snap.serialize().map_err(|e| inst.error(&format!("{f}: {e}")))?;
        if size < bytes.len() {
            return Err(inst.error(&format!(
                "{f}: buffer of {size} bytes is too small, {} needed (see {}Serialized{}Size)",
                bytes.len(),
                A::PREFIX,
                A::FMU_STATE
            )));
        }
        // SAFETY: `serialized_state` is NULL or writable for `size` bytes (contract, "arrays"),
        // and `bytes.len() <= size` was checked just above; `out_slice` refuses NULL.
        let out = unsafe { out_slice(serialized_state, bytes.len()) };
        let out = out.ok_or_else(|| inst.null_arg(f, "serializedState[]", size))?;
        for (o, b) in out.iter_mut().zip(&bytes) {
            o.write(*b);
        }
        Ok(A::OK)
    })()))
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
    crate::on_instance!(unsafe A, c, f, mask, |inst| either((|| {
        supported(inst, f, true)?;
        // SAFETY: `serialized_state` is NULL or readable for `size` bytes (contract, "arrays");
        // `in_slice` refuses NULL and misalignment.
        let bytes = unsafe { in_slice(serialized_state, size) };
        let bytes = bytes.ok_or_else(|| inst.null_arg(f, "serializedState[]", size))?;
        // SAFETY: `fmu_state` is NULL or readable and writable (contract, "out-pointers").
        let out = unsafe { slot(inst, f, fmu_state) }?;
        let v = &inst.core.values;
        let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
        let snap =
            Snapshot::<A>::deserialize(bytes, &inst.core.token, shape).map_err(|e| inst.error(&format!("{f}: {e}")))?;
        if snap.interface != inst.core.interface {
            return Err(inst.error(&format!(
                "{f}: the serialized state was taken from a {} instance; this instance is {}",
                snap.interface.name(),
                inst.core.interface.name()
            )));
        }
        if let Err(e) = inst.core.model.clone().set_state(&snap.model_state) {
            return Err(inst.error(&format!("{f}: the model refuses the serialized state: {e}")));
        }
        Ok(store(inst, f, out, snap))
    })()))
}
