//! The importer's pointers as Rust references: arrays, out-pointers and strings, for the glue
//! of both FMI versions. With each ABI's instance lookup and FMU-state handles, the only places
//! where the glue dereferences a pointer it was given; each relies on the FMI contract stated
//! in the docs of the ABI crate's `glue` module.

use std::ffi::{c_char, CStr};
use std::mem::MaybeUninit;

/// The importer's `n` elements at `p` as a slice; `None` when `n > 0` and `p` is NULL,
/// misaligned or `n` elements would exceed `isize::MAX` bytes.
///
/// # Safety
/// `p` is NULL or valid for reading `n` elements of `T` that are not written while `'a` lasts
/// (FMI "arrays": input arrays are read during the call only; `'a` must not outlive it).
pub unsafe fn in_slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-null, aligned and `n * size_of::<T>() <= isize::MAX` were checked just above;
    // the remaining requirement of `from_raw_parts` (valid, initialized, unaliased by writes for
    // `'a`) is this function's contract. All `T` used here (integers, floats, raw pointers, the
    // callback struct of `Option<fn>`s and a raw pointer) are valid for every bit pattern.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The importer's output array of `n` elements at `p`, as possibly-uninitialized slots (an out
/// array need not be initialized); `None` as for [`in_slice`].
///
/// # Safety
/// `p` is NULL or valid for writing `n` elements of `T`, not accessed otherwise while `'a` lasts
/// (FMI "arrays").
pub unsafe fn out_slice<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [MaybeUninit<T>]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-null, aligned, size bound checked above; valid for writes and unaliased by the
    // contract. `MaybeUninit<T>` has the layout of `T` and no validity requirement, so the
    // memory need not be initialized.
    Some(unsafe { std::slice::from_raw_parts_mut(p.cast::<MaybeUninit<T>>(), n) })
}

/// One output value at `p` (possibly uninitialized); `None` when `p` is NULL or misaligned.
///
/// # Safety
/// `p` is NULL or valid for writing one `T`, not accessed otherwise while `'a` lasts.
pub unsafe fn out_ref<'a, T>(p: *mut T) -> Option<&'a mut MaybeUninit<T>> {
    // SAFETY: `out_slice`'s contract for n = 1 is this function's contract.
    unsafe { out_slice(p, 1) }?.first_mut()
}

/// An in/out value at `p` (read, then maybe written); `None` when `p` is NULL or misaligned.
///
/// # Safety
/// `p` is NULL or valid for reading and writing one initialized `T`, not accessed otherwise
/// while `'a` lasts.
pub unsafe fn inout_ref<'a, T>(p: *mut T) -> Option<&'a mut T> {
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned checked above; valid, initialized and unaliased by the
    // contract.
    Some(unsafe { &mut *p })
}

/// A copy of the importer's string at `p`; `None` when `p` is NULL.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string readable during this call (FMI "strings").
pub unsafe fn opt_str(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null checked above; NUL-terminated and readable by the contract. The bytes
        // are copied before returning, so no borrow outlives the call.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}
