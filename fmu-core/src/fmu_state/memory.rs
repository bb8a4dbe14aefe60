//! FMU states in memory: the importer's opaque pointer to a boxed [`GenericSnapshot`].

use super::{GenericSnapshot, SnapshotState};
use std::ffi::c_void;

/// A pointer given as an FMU state that is not one of this FMU's (NULL where one is required,
/// misaligned, or without the snapshot magic).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NotOurState;

/// The snapshot behind an FMU-state pointer, if it is one of ours for these states (non-NULL,
/// aligned, carrying `S::MAGIC`).
///
/// # Safety
/// `p` is NULL or an FMU state returned by this FMU (through [`store_snapshot`]) and not yet
/// freed, and no other reference to it is in use while `'a` lasts.
pub unsafe fn snapshot_ref<'a, S: SnapshotState>(p: *mut c_void) -> Option<&'a mut GenericSnapshot<S>> {
    let p = p.cast::<GenericSnapshot<S>>();
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned checked above; by the contract `p` is a live snapshot
    // allocated by `store_snapshot`, so reading its first field (the magic, first in the
    // `repr(C)` struct) and borrowing it are valid. The magic check only catches a stale or
    // foreign pointer on a best-effort basis; it does not replace the contract.
    unsafe {
        if p.cast::<u64>().read() != S::MAGIC {
            return None;
        }
        let snap = &mut *p;
        snap.is_valid().then_some(snap)
    }
}

/// Stores `snap` into `*out`: reuses the state already there (if it is one of ours), else
/// allocates a new one (a leaked `Box`, freed by [`free_snapshot`]). `Err(NotOurState)`: `*out` is
/// neither NULL nor one of ours (nothing changed).
///
/// # Safety
/// `*out` is NULL or an FMU state of this FMU not yet freed, not referenced elsewhere during the
/// call.
pub unsafe fn store_snapshot<S: SnapshotState>(
    out: &mut *mut c_void,
    snap: GenericSnapshot<S>,
) -> Result<(), NotOurState> {
    let existing = *out;
    if existing.is_null() {
        *out = Box::into_raw(Box::new(snap)).cast();
        return Ok(());
    }
    // SAFETY: `existing` is a state of this FMU not yet freed (contract); nothing else borrows it.
    match unsafe { snapshot_ref::<S>(existing) } {
        Some(old) => {
            *old = snap;
            Ok(())
        }
        None => Err(NotOurState),
    }
}

/// Frees the FMU state in `*slot` (NULL: nothing) and sets `*slot` to NULL; `Err(NotOurState)` when it is
/// not one of ours (nothing freed).
///
/// # Safety
/// `*slot` is NULL or an FMU state of this FMU not yet freed, not referenced elsewhere and not
/// used through another copy of the pointer afterwards.
pub unsafe fn free_snapshot<S: SnapshotState>(slot: &mut *mut c_void) -> Result<(), NotOurState> {
    let p = *slot;
    if p.is_null() {
        return Ok(());
    }
    // SAFETY: `p` is a state of this FMU not yet freed (contract).
    let Some(snap) = (unsafe { snapshot_ref::<S>(p) }) else {
        return Err(NotOurState);
    };
    snap.magic = 0;
    // SAFETY: `p` is a live state of this FMU (contract; `snapshot_ref` accepted it), i.e. the
    // `Box` leaked by `store_snapshot`; `snap`, the only reference to it, is not used again, and
    // `*slot` is set to NULL below, so it is freed exactly once.
    drop(unsafe { Box::from_raw(p.cast::<GenericSnapshot<S>>()) });
    *slot = std::ptr::null_mut();
    Ok(())
}
