//! The FMI 2.0 functions, generic over the [`Model`]. [`export_fmi2!`](crate::export_fmi2)
//! generates `#[no_mangle] extern "C"` wrappers that call these, so the logic is written (and
//! tested) once. Tests and other Rust callers may call them directly.
//!
//! # Safety
//! Every `unsafe fn` of this module requires the FMI 2.0 standard's contract for its arguments
//! (its own `# Safety` section names the arguments concerned):
//! - **component** `c`: NULL or a component returned by [`instantiate`] for the same `M` and
//!   not yet freed, and not used by another call at the same time (the standard does not
//!   allow concurrent calls on one instance);
//! - **arrays**: NULL, or valid for reading (input arrays) / writing (output arrays) the number
//!   of elements given next to them, for the duration of the call;
//! - **strings**: NULL or NUL-terminated and readable for the duration of the call;
//! - **out-pointers** (one value): NULL or writable; `*FMUstate` arguments of
//!   fmi2GetFMUstate/fmi2DeSerializeFMUstate/fmi2FreeFMUstate are also readable and hold NULL
//!   or an FMU state of this FMU;
//! - **FMU states** (`fmi2FMUstate`): NULL or a state returned by this FMU and not yet freed.
//!
//! NULL pointers, misaligned pointers, wrong counts (where they can be detected), pointers that
//! do not carry an instance's / a state's magic number, wrong states and unknown value
//! references are reported as fmi2Error. What cannot be detected (a dangling or too short
//! buffer) is the caller's obligation above.
//!
//! The unsafe operations that rely on the contract are few, private and each commented: the
//! component in `on_instance!`, arrays and out-pointers in `in_slice` / `out_slice` / `out_ref` /
//! `inout_ref`, strings in `opt_str`, FMU states in `snapshot` and in `free_fmu_state`. The
//! public functions only pass their arguments to these, each at one commented call.

use crate::fmu_state::Snapshot;
use crate::instance::{call_logger, guard, masks, with_instance, Instance, MachineState, CAT_ALL};
use crate::types::*;
use crate::Model;
use lv_model_description::{check, token, VarType};
use std::ffi::{c_char, CStr, CString};
use std::mem::MaybeUninit;

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERR: fmi2Status = fmi2Status::fmi2Error;
const DISCARD: fmi2Status = fmi2Status::fmi2Discard;

/// `on_instance!(c, function, mask, |inst| body)`: runs `body` (which returns an
/// [`fmi2Status`]) on the instance behind `c` through [`with_instance`] (NULL/foreign pointer
/// → fmi2Error, state not in `mask` → fmi2Error, panic → fmi2Fatal). For use in the glue
/// functions only, whose contract covers `c`.
macro_rules! on_instance {
    ($c:expr, $function:expr, $mask:expr, |$inst:tt| $body:expr) => {{
        let (c, function, mask) = ($c, $function, $mask);
        // Built outside the unsafe block below, so that unsafe operations in `body` need (and
        // document) their own unsafe blocks.
        let body = |$inst: &mut Instance<M>| -> fmi2Status { $body };
        // SAFETY: `with_instance` requires `c` to be NULL or a live instance of `M`. Every glue
        // function that uses this macro has that clause in its contract (module docs, "component"),
        // and passes its own `c` unchanged. `with_instance` itself refuses NULL, misaligned and
        // magic-less pointers, and runs `body` inside `catch_unwind`.
        unsafe { with_instance::<M>(c, function, mask, body) }
    }};
}

/// The importer's `n` elements at `p` as a slice; `None` when `n > 0` and `p` is NULL,
/// misaligned or `n` elements would exceed `isize::MAX` bytes.
///
/// # Safety
/// `p` is NULL or valid for reading `n` elements of `T` that are not written while `'a` lasts
/// (FMI "arrays": input arrays are read during the call only; `'a` must not outlive it).
unsafe fn in_slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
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
unsafe fn out_slice<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [MaybeUninit<T>]> {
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
unsafe fn out_ref<'a, T>(p: *mut T) -> Option<&'a mut MaybeUninit<T>> {
    // SAFETY: `out_slice`'s contract for n = 1 is this function's contract.
    unsafe { out_slice(p, 1) }?.first_mut()
}

/// An in/out value at `p` (read, then maybe written); `None` when `p` is NULL or misaligned.
///
/// # Safety
/// `p` is NULL or valid for reading and writing one initialized `T`, not accessed otherwise
/// while `'a` lasts.
unsafe fn inout_ref<'a, T>(p: *mut T) -> Option<&'a mut T> {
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
unsafe fn opt_str(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null checked above; NUL-terminated and readable by the contract. The bytes
        // are copied before returning, so no borrow outlives the call.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

fn null_arg<M: Model>(inst: &Instance<M>, function: &str, what: &str, n: usize) -> fmi2Status {
    inst.error(&format!("{function}: {what} is NULL (or misaligned) although {n} element(s) were announced"))
}

// ---------------------------------------------------------------------------------------------
// Platform, instantiation, logging
// ---------------------------------------------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr()
}

pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr()
}

/// `fmi2Instantiate`. Returns NULL (after logging why, when a logger is available) on: NULL
/// callbacks or logger, NULL/empty instance name, fmuType ≠ fmi2CoSimulation, NULL or wrong
/// GUID (≠ [`token`]), or a table that fails [`check`].
///
/// # Safety
/// Module contract for the strings `instance_name`, `fmu_guid`, `fmu_resource_location` and for
/// `functions` (NULL or one readable `fmi2CallbackFunctions`).
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let r = guard(|| {
        let f = "fmi2Instantiate";
        // SAFETY: `functions` is NULL or points to one readable `fmi2CallbackFunctions` during
        // the call (contract, "arrays" of one element); `in_slice` refuses NULL and misaligned
        // pointers. Its fields (`Option<fn>`, a raw pointer) are valid for every bit pattern. The
        // struct is copied: the importer's need not outlive this call.
        let Some(callbacks) = unsafe { in_slice(functions, 1) }.and_then(|s| s.first().copied()) else {
            return std::ptr::null_mut();
        };
        if callbacks.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: the three are NULL or NUL-terminated and readable during the call (contract,
        // "strings"); `opt_str` maps NULL to `None` and copies the rest.
        let (name, guid, resources) =
            unsafe { (opt_str(instance_name), opt_str(fmu_guid), opt_str(fmu_resource_location)) };
        let cname = CString::new(name.clone().unwrap_or_default().replace('\0', " ")).unwrap_or_default();
        let refuse = |msg: String| {
            let shown: &CStr = if cname.as_bytes().is_empty() { c"?" } else { &cname };
            call_logger(&callbacks, shown, fmi2Status::fmi2Error, crate::instance::CAT_ERROR, &msg);
            std::ptr::null_mut()
        };
        match name.as_deref() {
            None => return refuse(format!("{f}: instanceName is NULL")),
            Some("") => return refuse(format!("{f}: instanceName is empty")),
            Some(_) => {}
        }
        let info = M::info();
        if fmu_type == fmi2Type::fmi2ModelExchange {
            return refuse(format!(
                "{f}: fmuType fmi2ModelExchange is not supported by {} (Co-Simulation only)",
                info.model_identifier
            ));
        }
        if fmu_type != fmi2Type::fmi2CoSimulation {
            return refuse(format!("{f}: invalid fmuType {} (expected fmi2CoSimulation = 1)", fmu_type.0));
        }
        let tok = token(info);
        match guid {
            None => return refuse(format!("{f}: fmuGUID is NULL (expected {tok})")),
            Some(g) if g != tok => {
                return refuse(format!(
                    "{f}: fmuGUID {g} does not match this binary's token {tok}: the modelDescription.xml belongs to another version of {}",
                    info.model_identifier
                ))
            }
            Some(_) => {}
        }
        let problems = check(info);
        if !problems.is_empty() {
            return refuse(format!("{f}: the FMU's variable table is invalid: {}", problems.join("; ")));
        }
        let inst = Instance::<M>::new(cname.clone(), callbacks, logging_on != fmi2False, tok, resources);
        inst.trace(|| format!("{f}: instance of {} created", info.model_identifier));
        inst.into_ptr()
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL or an invalid pointer is ignored.
///
/// # Safety
/// Module contract for `c`; the importer does not use `c` afterwards.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = guard(|| {
        // SAFETY: `c` is NULL or a live instance of `M` (contract, "component"); `from_ptr`
        // refuses NULL, misaligned and magic-less pointers.
        if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
            if inst.allowed("fmi2FreeInstance", masks::FREE_INSTANCE) {
                inst.trace(|| "fmi2FreeInstance".to_string());
                // SAFETY: `c` is a live instance of `M` (validated by `from_ptr` above, live by the
                // contract) and `inst`, the only borrow of it, is not used afterwards; the importer
                // does not use `c` after fmi2FreeInstance (contract: "not yet freed").
                unsafe { Instance::<M>::free(c) };
            }
        }
    });
}

/// # Safety
/// Module contract for `c` and `categories` (an input array of `n_categories` strings).
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetDebugLogging";
    on_instance!(c, f, masks::SET_DEBUG_LOGGING, |inst| {
        let on = logging_on != fmi2False;
        let known = M::info().log_categories;
        // SAFETY: `categories` is NULL or an array of `n_categories` strings readable during
        // the call (contract, "arrays"); `in_slice` refuses NULL/misaligned.
        let Some(cats) = (unsafe { in_slice(categories, n_categories) }) else {
            return null_arg(inst, f, "categories[]", n_categories);
        };
        let mut idx = Vec::with_capacity(cats.len());
        for (i, &p) in cats.iter().enumerate() {
            // SAFETY: each element is NULL or a NUL-terminated string (contract, "strings").
            let Some(name) = (unsafe { opt_str(p) }) else {
                return inst.error(&format!("{f}: categories[{i}] is NULL"));
            };
            match known.iter().position(|k| k.name == name) {
                Some(k) => idx.push(k),
                None => {
                    let names: Vec<&str> = known.iter().map(|k| k.name).collect();
                    return inst.error(&format!("{f}: unknown log category \"{name}\" (known: {})", names.join(", ")));
                }
            }
        }
        if idx.is_empty() {
            inst.log_on.iter_mut().for_each(|x| *x = on);
        } else {
            for k in idx {
                if let Some(x) = inst.log_on.get_mut(k) {
                    *x = on;
                }
            }
        }
        inst.trace(|| format!("{f}: loggingOn={on}, {n_categories} categories"));
        OK
    })
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

/// # Safety
/// Module contract for `c`.
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetupExperiment";
    on_instance!(c, f, masks::SETUP_EXPERIMENT, |inst| {
        if !start_time.is_finite() {
            return inst.error(&format!("{f}: startTime = {start_time} is not finite"));
        }
        let stop = (stop_time_defined != fmi2False).then_some(stop_time);
        if let Some(s) = stop {
            if !s.is_finite() || s < start_time {
                return inst.error(&format!("{f}: stopTime = {s} must be finite and ≥ startTime = {start_time}"));
            }
        }
        let tol = (tolerance_defined != fmi2False).then_some(tolerance);
        if let Some(t) = tol {
            if !(t.is_finite() && t > 0.0) {
                return inst.error(&format!("{f}: tolerance = {t} must be finite and > 0"));
            }
        }
        inst.start_time = start_time;
        inst.time = start_time;
        inst.stop_time = stop;
        inst.tolerance = tol;
        inst.trace(|| format!("{f}: startTime={start_time}, stopTime={stop:?}, tolerance={tol:?}"));
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2EnterInitializationMode";
    on_instance!(c, f, masks::ENTER_INITIALIZATION_MODE, |inst| {
        inst.state = MachineState::InitializationMode;
        inst.time = inst.start_time;
        inst.dirty = true;
        inst.sync_time();
        inst.trace(|| f.to_string());
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2ExitInitializationMode";
    on_instance!(c, f, masks::EXIT_INITIALIZATION_MODE, |inst| {
        let (start, stop) = (inst.start_time, inst.stop_time);
        match inst.model.initialize(&mut inst.values, start, stop) {
            Ok(()) => {
                inst.state = MachineState::StepComplete;
                inst.time = start;
                inst.last_successful_time = start;
                inst.dirty = false;
                inst.sync_time();
                inst.trace(|| format!("{f}: initialized at t = {start}"));
                inst.flush_model_log();
                OK
            }
            Err(e) => inst.fail(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2Terminate";
    on_instance!(c, f, masks::TERMINATE, |inst| {
        inst.state = MachineState::Terminated;
        inst.trace(|| format!("{f} at t = {}", inst.time));
        OK
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2Reset";
    on_instance!(c, f, masks::RESET, |inst| {
        inst.reset();
        inst.trace(|| f.to_string());
        OK
    })
}

// ---------------------------------------------------------------------------------------------
// Getters and setters
// ---------------------------------------------------------------------------------------------

fn type_mismatch(function: &str, vr: u32, name: &str, actual: VarType, expected: &str) -> String {
    let hint = match actual {
        VarType::Real => "fmi2GetReal/fmi2SetReal",
        VarType::Integer => "fmi2GetInteger/fmi2SetInteger",
        VarType::Boolean => "fmi2GetBoolean/fmi2SetBoolean",
    };
    format!(
        "{function}: value reference {vr} (\"{name}\") is a {} variable, not {expected} (use {hint})",
        actual.as_str()
    )
}

/// Shared getter: checks, then `write(i, slot)` for each requested vr.
fn get_common<M: Model>(
    inst: &mut Instance<M>,
    f: &str,
    vrs: &[fmi2ValueReference],
    ty: VarType,
    mut write: impl FnMut(usize, &crate::values::Values, usize) -> bool,
) -> fmi2Status {
    if let Err(s) = inst.refresh_initial_values(f) {
        return s;
    }
    inst.sync_time();
    for (i, &vr) in vrs.iter().enumerate() {
        let Some(slot) = inst.values.var_index().slot(vr).copied() else {
            return inst.error(&format!("{f}: unknown value reference {vr}"));
        };
        if slot.ty != ty {
            return inst.error(&type_mismatch(f, vr, slot.var.name, slot.ty, ty.as_str()));
        }
        if !write(i, &inst.values, slot.index) {
            return inst.error(&format!("{f}: internal error: no storage for value reference {vr}"));
        }
    }
    OK
}

/// # Safety
/// Module contract for `c`, `vr` (input) and `value` (output), arrays of `nvr` elements.
pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetReal";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: `vr` (read) and `value` (written) are NULL or arrays of `nvr` elements
        // during the call (contract, "arrays"); the helpers refuse NULL and misalignment.
        let (vrs, out) = unsafe { (in_slice(vr, nvr), out_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(out) = out else { return null_arg(inst, f, "value[]", nvr) };
        get_common(inst, f, vrs, VarType::Real, |i, v, k| match (out.get_mut(i), v.reals.get(k)) {
            (Some(o), Some(x)) => {
                o.write(*x);
                true
            }
            _ => false,
        })
    })
}

/// # Safety
/// Module contract for `c`, `vr` (input) and `value` (output), arrays of `nvr` elements.
pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = "fmi2GetInteger";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: `vr` (read) and `value` (written) are NULL or arrays of `nvr` elements
        // during the call (contract, "arrays"); the helpers refuse NULL and misalignment.
        let (vrs, out) = unsafe { (in_slice(vr, nvr), out_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(out) = out else { return null_arg(inst, f, "value[]", nvr) };
        get_common(inst, f, vrs, VarType::Integer, |i, v, k| match (out.get_mut(i), v.integers.get(k)) {
            (Some(o), Some(x)) => {
                o.write(*x);
                true
            }
            _ => false,
        })
    })
}

/// # Safety
/// Module contract for `c`, `vr` (input) and `value` (output), arrays of `nvr` elements.
pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2GetBoolean";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: `vr` (read) and `value` (written) are NULL or arrays of `nvr` elements
        // during the call (contract, "arrays"); the helpers refuse NULL and misalignment.
        let (vrs, out) = unsafe { (in_slice(vr, nvr), out_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(out) = out else { return null_arg(inst, f, "value[]", nvr) };
        get_common(inst, f, vrs, VarType::Boolean, |i, v, k| match (out.get_mut(i), v.booleans.get(k)) {
            (Some(o), Some(x)) => {
                o.write(if *x { fmi2True } else { fmi2False });
                true
            }
            _ => false,
        })
    })
}

/// The FMUs of this project have no String variables: any vr is refused, naming it.
///
/// # Safety
/// Module contract for `c`, `vr` (input) and `value` (output), arrays of `nvr` elements.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = "fmi2GetString";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: `vr` (read) and `value` (written) are NULL or arrays of `nvr` elements
        // during the call (contract, "arrays"); the helpers refuse NULL and misalignment.
        let (vrs, out) = unsafe { (in_slice(vr, nvr), out_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        if out.is_none() {
            return null_arg(inst, f, "value[]", nvr);
        }
        string_vrs(inst, f, vrs)
    })
}

fn string_vrs<M: Model>(inst: &Instance<M>, f: &str, vrs: &[fmi2ValueReference]) -> fmi2Status {
    match vrs.first() {
        None => OK,
        Some(&vr) => match inst.values.var_index().slot(vr) {
            None => inst.error(&format!("{f}: unknown value reference {vr}")),
            Some(s) => inst.error(&type_mismatch(f, vr, s.var.name, s.ty, "String")),
        },
    }
}

#[derive(Clone, Copy)]
enum Raw {
    R(f64),
    I(i32),
    B(bool),
}

impl Raw {
    fn as_f64(self) -> f64 {
        match self {
            Raw::R(x) => x,
            Raw::I(i) => f64::from(i),
            Raw::B(b) => {
                if b {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

fn fmt_range(min: Option<f64>, max: Option<f64>) -> String {
    let a = min.map_or("-inf".to_string(), |x| format!("{x}"));
    let b = max.map_or("+inf".to_string(), |x| format!("{x}"));
    format!("[{a}, {b}]")
}

/// Shared setter: validates every value first (type, settable in this state, finite, within
/// [min, max], the model's `check_set`), then stores all of them; on any error nothing is
/// stored and the state is unchanged.
fn set_common<M: Model>(
    inst: &mut Instance<M>,
    f: &str,
    vrs: &[fmi2ValueReference],
    ty: VarType,
    raw: impl Fn(usize) -> Option<Raw>,
) -> fmi2Status {
    let mut accepted = Vec::with_capacity(vrs.len());
    for (i, &vr) in vrs.iter().enumerate() {
        let Some(slot) = inst.values.var_index().slot(vr).copied() else {
            return inst.error(&format!("{f}: unknown value reference {vr}"));
        };
        let var = slot.var;
        if slot.ty != ty {
            return inst.error(&type_mismatch(f, vr, var.name, slot.ty, ty.as_str()));
        }
        if let Err(e) = crate::instance::settable(var, inst.state) {
            return inst.error(&format!("{f}: {e}"));
        }
        let Some(r) = raw(i) else {
            return inst.error(&format!("{f}: internal error: value[{i}] unreadable"));
        };
        let x = r.as_f64();
        if !x.is_finite() {
            return inst.error(&format!("{f}: \"{}\" (vr {vr}) = {x} is not finite", var.name));
        }
        if var.min.is_some_and(|lo| x < lo) || var.max.is_some_and(|hi| x > hi) {
            return inst.error(&format!(
                "{f}: \"{}\" (vr {vr}) = {x} is outside its range {}",
                var.name,
                fmt_range(var.min, var.max)
            ));
        }
        if let Err(e) = inst.model.check_set(vr, x, &inst.values) {
            return inst.error(&format!("{f}: \"{}\" (vr {vr}) = {x} refused: {e}", var.name));
        }
        accepted.push((slot.index, r));
    }
    for (k, r) in accepted {
        let stored = match r {
            Raw::R(x) => inst.values.reals.get_mut(k).map(|v| *v = x),
            Raw::I(x) => inst.values.integers.get_mut(k).map(|v| *v = x),
            Raw::B(x) => inst.values.booleans.get_mut(k).map(|v| *v = x),
        };
        if stored.is_none() {
            return inst.error(&format!("{f}: internal error: no storage for index {k}"));
        }
    }
    if !vrs.is_empty() {
        inst.dirty = true;
    }
    OK
}

/// # Safety
/// Module contract for `c`, `vr` and `value`, input arrays of `nvr` elements.
pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetReal";
    on_instance!(c, f, masks::SET_REAL, |inst| {
        // SAFETY: `vr` and `value` are NULL or arrays of `nvr` elements readable during the
        // call (contract, "arrays"); `in_slice` refuses NULL and misalignment.
        let (vrs, vals) = unsafe { (in_slice(vr, nvr), in_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(vals) = vals else { return null_arg(inst, f, "value[]", nvr) };
        set_common(inst, f, vrs, VarType::Real, |i| vals.get(i).map(|x| Raw::R(*x)))
    })
}

/// # Safety
/// Module contract for `c`, `vr` and `value`, input arrays of `nvr` elements.
pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let f = "fmi2SetInteger";
    on_instance!(c, f, masks::SET_OTHER, |inst| {
        // SAFETY: `vr` and `value` are NULL or arrays of `nvr` elements readable during the
        // call (contract, "arrays"); `in_slice` refuses NULL and misalignment.
        let (vrs, vals) = unsafe { (in_slice(vr, nvr), in_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(vals) = vals else { return null_arg(inst, f, "value[]", nvr) };
        set_common(inst, f, vrs, VarType::Integer, |i| vals.get(i).map(|x| Raw::I(*x)))
    })
}

/// # Safety
/// Module contract for `c`, `vr` and `value`, input arrays of `nvr` elements.
pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2SetBoolean";
    on_instance!(c, f, masks::SET_OTHER, |inst| {
        // SAFETY: `vr` and `value` are NULL or arrays of `nvr` elements readable during the
        // call (contract, "arrays"); `in_slice` refuses NULL and misalignment.
        let (vrs, vals) = unsafe { (in_slice(vr, nvr), in_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        let Some(vals) = vals else { return null_arg(inst, f, "value[]", nvr) };
        set_common(inst, f, vrs, VarType::Boolean, |i| vals.get(i).map(|x| Raw::B(*x != fmi2False)))
    })
}

/// # Safety
/// Module contract for `c`, `vr` and `value`, input arrays of `nvr` elements.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetString";
    on_instance!(c, f, masks::SET_OTHER, |inst| {
        // SAFETY: `vr` and `value` are NULL or arrays of `nvr` elements readable during the
        // call (contract, "arrays"); `in_slice` refuses NULL and misalignment.
        let (vrs, vals) = unsafe { (in_slice(vr, nvr), in_slice(value, nvr)) };
        let Some(vrs) = vrs else { return null_arg(inst, f, "vr[]", nvr) };
        if vals.is_none() {
            return null_arg(inst, f, "value[]", nvr);
        }
        string_vrs(inst, f, vrs)
    })
}

// ---------------------------------------------------------------------------------------------
// FMU state
// ---------------------------------------------------------------------------------------------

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
                // Refuse here what fmi2SetFMUstate would refuse (putting the instance in
                // state error): the model checks the state on a copy.
                if let Err(e) = inst.model.clone().set_state(&snap.model_state) {
                    return inst.error(&format!("{f}: the model refuses the serialized state: {e}"));
                }
                store_snapshot(inst, f, out, snap)
            }
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi2Component,
    _v_unknown_ref: *const fmi2ValueReference,
    _n_unknown: usize,
    _v_known_ref: *const fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetDirectionalDerivative";
    on_instance!(c, f, masks::GET_DIRECTIONAL_DERIVATIVE, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (providesDirectionalDerivative=\"false\")"))
    })
}

// ---------------------------------------------------------------------------------------------
// Model Exchange: not supported (the instance can only be a Co-Simulation one)
// ---------------------------------------------------------------------------------------------

/// Every Model Exchange function: logs why and returns fmi2Error.
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn model_exchange_unsupported<M: Model>(c: fmi2Component, function: &'static str) -> fmi2Status {
    on_instance!(c, function, u32::MAX, |inst| {
        inst.error(&format!(
            "{function}: Model Exchange is not supported by {} (Co-Simulation only)",
            M::info().model_identifier
        ))
    })
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation
// ---------------------------------------------------------------------------------------------

/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetRealInputDerivatives";
    on_instance!(c, f, masks::SET_REAL_INPUT_DERIVATIVES, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (canInterpolateInputs=\"false\")"))
    })
}

/// # Safety
/// Module contract for `c` (the other arguments are not read).
pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetRealOutputDerivatives";
    on_instance!(c, f, masks::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
        inst.error(&format!("{f}: not supported by this FMU (maxOutputDerivativeOrder=\"0\")"))
    })
}

/// Relative tolerance on `currentCommunicationPoint` against the FMU's own time.
pub const TIME_TOLERANCE: f64 = 1e-12;

/// # Safety
/// Module contract for `c`.
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2DoStep";
    let (t, h) = (current_communication_point, communication_step_size);
    on_instance!(c, f, masks::DO_STEP, |inst| {
        if !(h.is_finite() && h > 0.0) {
            return inst.error(&format!("{f}: communicationStepSize = {h} must be finite and > 0"));
        }
        let now = inst.time;
        if !t.is_finite() || (t - now).abs() > TIME_TOLERANCE * now.abs().max(1.0) {
            return inst.error(&format!(
                    "{f}: currentCommunicationPoint = {t} does not match the FMU's time {now} (the previous communication point plus its step size)"
                ));
        }
        let end = t + h;
        if !end.is_finite() {
            return inst.error(&format!(
                    "{f}: currentCommunicationPoint + communicationStepSize = {t} + {h} overflows (the end time must be finite)"
                ));
        }
        if let Some(stop) = inst.stop_time {
            if end > stop + 1e-9 * stop.abs().max(1.0) {
                return inst.error(&format!("{f}: step to t = {end} goes beyond stopTime = {stop}"));
            }
        }
        inst.trace(|| format!("{f}: t = {t}, h = {h}"));
        match inst.model.do_step(&mut inst.values, t, h) {
            Ok(()) => {
                inst.time = end;
                inst.last_successful_time = end;
                inst.last_step_status = OK;
                inst.dirty = false;
                inst.sync_time();
                inst.flush_model_log();
                OK
            }
            Err(e) => {
                inst.last_step_status = ERR;
                inst.fail(&format!("{f}: step from t = {t} with h = {h} failed: {e}"))
            }
        }
    })
}

/// # Safety
/// Module contract for `c`.
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // Steps are synchronous: the instance is never in stepInProgress, so the mask refuses it.
    on_instance!(c, "fmi2CancelStep", masks::CANCEL_STEP, |_| OK)
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    let f = "fmi2GetStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2DoStepStatus {
            out.write(inst.last_step_status);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_real_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    let f = "fmi2GetRealStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2LastSuccessfulTime {
            out.write(inst.last_successful_time);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` (`value` is only compared with NULL).
pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    let f = "fmi2GetIntegerStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        if value.is_null() {
            return inst.error(&format!("{f}: value is NULL"));
        }
        inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
        DISCARD
    })
}

/// # Safety
/// Module contract for `c` and the out-pointer `value`.
pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    let f = "fmi2GetBooleanStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        // SAFETY: `value` is NULL or writable during the call (contract, "out-pointers");
        // `out_ref` refuses NULL and misalignment.
        let Some(out) = (unsafe { out_ref(value) }) else {
            return inst.error(&format!("{f}: value is NULL"));
        };
        if s == fmi2StatusKind::fmi2Terminated {
            // The FMU never asks the master to end the simulation.
            out.write(fmi2False);
            OK
        } else {
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        }
    })
}

/// # Safety
/// Module contract for `c` (`value` is only compared with NULL).
pub unsafe fn get_string_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    let f = "fmi2GetStringStatus";
    on_instance!(c, f, masks::GET_STATUS, |inst| {
        if value.is_null() {
            return inst.error(&format!("{f}: value is NULL"));
        }
        inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
        DISCARD
    })
}

/// Logs `message` through the instance's logger in category `logAll` (for model code that
/// wants to trace; shown only when logAll is on).
///
/// # Safety
/// Module contract for `c`.
pub unsafe fn log_all<M: Model>(c: fmi2Component, message: &str) {
    // SAFETY: `c` is NULL or a live instance of `M` (contract, "component"); `from_ptr`
    // refuses NULL, misaligned and magic-less pointers.
    if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
        inst.log(fmi2Status::fmi2OK, CAT_ALL, message);
    }
}

/// The instance behind `c` (for tests and tools in Rust).
///
/// # Safety
/// Module contract for `c`; the instance is neither freed nor passed to an FMI function while the returned
/// borrow is in use.
pub unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a Instance<M>> {
    // SAFETY: as `log_all`; the shared borrow lives as long as the caller's `'a`, during which
    // (contract) the instance is neither freed nor used by an FMI call.
    unsafe { Instance::<M>::from_ptr(c) }.map(|i| &*i)
}
