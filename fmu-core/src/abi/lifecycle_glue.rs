//! The life-cycle functions both versions have: the instantiation checks, FreeInstance,
//! SetDebugLogging, Terminate and Reset. Each function with an instance takes the C function's
//! name `f` and its allowed-state mask.
//!
//! # Safety
//! The contract of [`crate::abi`] for every argument (its own `# Safety` names them).

use super::{AbiState, FmiAbi, Instance};
use crate::panic::guard;
use crate::ptr::{in_slice, opt_str};
use crate::{Model, ModelInfo};
use lv_model_description::{check, token};
use std::ffi::{c_char, c_void};

/// Instantiation: the instance name given, neither NULL nor empty; `Err` is the message.
pub fn check_name(f: &str, name: Option<String>) -> Result<String, String> {
    match name {
        None => Err(format!("{f}: instanceName is NULL")),
        Some(n) if n.is_empty() => Err(format!("{f}: instanceName is empty")),
        Some(n) => Ok(n),
    }
}

/// Instantiation: the token given (as the argument `what`: `fmuGUID`, `instantiationToken`)
/// is the table's, and the table passes [`check`]; `Ok` is the token.
pub fn check_token(f: &str, what: &str, given: Option<&str>, info: &'static ModelInfo) -> Result<String, String> {
    let tok = token(info);
    match given {
        None => return Err(format!("{f}: {what} is NULL (expected {tok})")),
        Some(g) if g != tok => {
            return Err(format!(
                "{f}: {what} {g} does not match this binary's token {tok}: the modelDescription.xml belongs to another version of {}",
                info.model_identifier
            ))
        }
        Some(_) => {}
    }
    let problems = check(info);
    if !problems.is_empty() {
        return Err(format!("{f}: the FMU's variable table is invalid: {}", problems.join("; ")));
    }
    Ok(tok)
}

/// `FreeInstance`: NULL or an invalid pointer is ignored.
///
/// # Safety
/// Module contract for `c`; the importer does not use `c` afterwards.
pub unsafe fn free_instance<A: FmiAbi, M: Model>(c: *mut c_void, f: &'static str, mask: u32) {
    let _ = guard(|| {
        // SAFETY: `c` is NULL or a live instance of `A` and `M` (contract, "instance");
        // `from_ptr` refuses NULL, misaligned and magic-less pointers.
        if let Some(inst) = unsafe { Instance::<A, M>::from_ptr(c) } {
            if inst.allowed(f, mask) {
                inst.trace(|| f.to_string());
                // SAFETY: `c` is a live instance (validated by `from_ptr` above, live by the
                // contract) and `inst`, the only borrow of it, is not used afterwards; the
                // importer does not use `c` after FreeInstance (contract: "not yet freed").
                unsafe { Instance::<A, M>::free(c) };
            }
        }
    });
}

/// `SetDebugLogging`: 0 categories → all on/off, else the listed ones ([`crate::log`]'s policy).
///
/// # Safety
/// Module contract for `c` and `categories` (an input array of `n_categories` strings).
pub unsafe fn set_debug_logging<A: FmiAbi, M: Model>(
    c: *mut c_void,
    f: &'static str,
    mask: u32,
    on: bool,
    n_categories: usize,
    categories: *const *const c_char,
) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        // SAFETY: `categories` is NULL or an array of `n_categories` strings readable during
        // the call (contract, "arrays"); `in_slice` refuses NULL/misaligned.
        let Some(cats) = (unsafe { in_slice(categories, n_categories) }) else {
            return inst.null_arg(f, "categories[]", n_categories);
        };
        let mut names = Vec::with_capacity(cats.len());
        for (i, &p) in cats.iter().enumerate() {
            // SAFETY: each element is NULL or a NUL-terminated string (contract, "strings").
            let Some(name) = (unsafe { opt_str(p) }) else {
                return inst.error(&format!("{f}: categories[{i}] is NULL"));
            };
            names.push(name);
        }
        if let Err(e) = inst.log_on.set(on, &names) {
            return inst.error(&format!("{f}: {e}"));
        }
        inst.trace(|| format!("{f}: loggingOn={on}, {n_categories} categories"));
        A::OK
    })
}

/// `Terminate`.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn terminate<A: FmiAbi, M: Model>(c: *mut c_void, f: &'static str, mask: u32) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        inst.state = A::State::TERMINATED;
        inst.trace(|| format!("{f} at t = {}", inst.core.time));
        A::OK
    })
}

/// `Reset`: the instance as after instantiation ([`Instance::reset`]).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn reset<A: FmiAbi, M: Model>(c: *mut c_void, f: &'static str, mask: u32) -> A::Status {
    crate::on_instance!(unsafe A, c, f, mask, |inst| {
        inst.reset();
        inst.trace(|| f.to_string());
        A::OK
    })
}
