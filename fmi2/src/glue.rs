//! The FMI 2.0 functions, generic over the [`Model`]. [`export_fmi2!`](crate::export_fmi2)
//! generates `#[no_mangle] extern "C"` wrappers that call these, so the logic is written (and
//! tested) once. Tests and other Rust callers may call them directly.
//!
//! # Safety (all functions of this module)
//! The arguments must satisfy the FMI 2.0 standard's contract: `c` is NULL or a component
//! returned by [`instantiate`] for the same `M` and not yet freed; every array pointer is NULL
//! or valid for the number of elements given next to it; string arguments are NULL or
//! NUL-terminated; out-pointers are NULL or writable. NULL pointers, wrong counts (where they
//! can be detected), wrong states and unknown value references are reported as fmi2Error.
#![allow(clippy::missing_safety_doc)]

use crate::fmu_state::Snapshot;
use crate::instance::{call_logger, guard, masks, with_instance, Instance, MachineState, CAT_ALL};
use crate::types::*;
use crate::Model;
use lv_model_description::{check, token, VarType};
use std::ffi::{c_char, CStr, CString};

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERR: fmi2Status = fmi2Status::fmi2Error;
const DISCARD: fmi2Status = fmi2Status::fmi2Discard;

/// `n` elements at `p` as a slice; `None` when `p` is NULL (or misaligned, or too long) and
/// `n > 0`.
unsafe fn in_slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        return Some(&[]);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: non-null, aligned, and valid for n elements per the FMI contract.
    Some(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn out_slice<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        return Some(&mut []);
    }
    if p.is_null() || !p.is_aligned() || n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return None;
    }
    // SAFETY: as in_slice, and writable per the FMI contract.
    Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn opt_str(p: fmi2String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-null, NUL-terminated per the FMI contract.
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
        if functions.is_null() || !functions.is_aligned() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null, aligned, readable per the FMI contract; copied because the
        // importer's struct need not outlive this call.
        let callbacks = unsafe { std::ptr::read(functions) };
        if callbacks.logger.is_none() {
            return std::ptr::null_mut();
        }
        // SAFETY: NUL-terminated or NULL per the FMI contract.
        let name = unsafe { opt_str(instance_name) };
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
        // SAFETY: as above.
        match unsafe { opt_str(fmu_guid) } {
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
        // SAFETY: as above.
        let resources = unsafe { opt_str(fmu_resource_location) };
        let inst = Instance::<M>::new(cname.clone(), callbacks, logging_on != fmi2False, tok, resources);
        inst.trace(|| format!("{f}: instance of {} created", info.model_identifier));
        inst.into_ptr()
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL or an invalid pointer is ignored.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = guard(|| {
        // SAFETY: FMI contract.
        if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
            if inst.allowed("fmi2FreeInstance", masks::FREE_INSTANCE) {
                inst.trace(|| "fmi2FreeInstance".to_string());
                // SAFETY: c is a live instance created by instantiate::<M>.
                unsafe { Instance::<M>::free(c) };
            }
        }
    });
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n_categories: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetDebugLogging";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_DEBUG_LOGGING, |inst| {
            let on = logging_on != fmi2False;
            let known = M::info().log_categories;
            let Some(cats) = in_slice(categories, n_categories) else {
                return null_arg(inst, f, "categories[]", n_categories);
            };
            let mut idx = Vec::with_capacity(cats.len());
            for (i, &p) in cats.iter().enumerate() {
                let Some(name) = opt_str(p) else {
                    return inst.error(&format!("{f}: categories[{i}] is NULL"));
                };
                match known.iter().position(|k| k.name == name) {
                    Some(k) => idx.push(k),
                    None => {
                        let names: Vec<&str> = known.iter().map(|k| k.name).collect();
                        return inst
                            .error(&format!("{f}: unknown log category \"{name}\" (known: {})", names.join(", ")));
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
}

// ---------------------------------------------------------------------------------------------
// Life cycle
// ---------------------------------------------------------------------------------------------

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetupExperiment";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SETUP_EXPERIMENT, |inst| {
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
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2EnterInitializationMode";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::ENTER_INITIALIZATION_MODE, |inst| {
            inst.state = MachineState::InitializationMode;
            inst.time = inst.start_time;
            inst.dirty = true;
            inst.sync_time();
            inst.trace(|| f.to_string());
            OK
        })
    }
}

pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2ExitInitializationMode";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::EXIT_INITIALIZATION_MODE, |inst| {
            let (start, stop) = (inst.start_time, inst.stop_time);
            match inst.model.initialize(&mut inst.values, start, stop) {
                Ok(()) => {
                    inst.state = MachineState::StepComplete;
                    inst.time = start;
                    inst.last_successful_time = start;
                    inst.dirty = false;
                    inst.sync_time();
                    inst.trace(|| format!("{f}: initialized at t = {start}"));
                    OK
                }
                Err(e) => inst.fail(&format!("{f}: {e}")),
            }
        })
    }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2Terminate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::TERMINATE, |inst| {
            inst.state = MachineState::Terminated;
            inst.trace(|| format!("{f} at t = {}", inst.time));
            OK
        })
    }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    let f = "fmi2Reset";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::RESET, |inst| {
            inst.reset();
            inst.trace(|| f.to_string());
            OK
        })
    }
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

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetReal";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(out) = out_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            get_common(inst, f, vrs, VarType::Real, |i, v, k| match (out.get_mut(i), v.reals.get(k)) {
                (Some(o), Some(x)) => {
                    *o = *x;
                    true
                }
                _ => false,
            })
        })
    }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let f = "fmi2GetInteger";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(out) = out_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            get_common(inst, f, vrs, VarType::Integer, |i, v, k| match (out.get_mut(i), v.integers.get(k)) {
                (Some(o), Some(x)) => {
                    *o = *x;
                    true
                }
                _ => false,
            })
        })
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2GetBoolean";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(out) = out_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            get_common(inst, f, vrs, VarType::Boolean, |i, v, k| match (out.get_mut(i), v.booleans.get(k)) {
                (Some(o), Some(x)) => {
                    *o = if *x { fmi2True } else { fmi2False };
                    true
                }
                _ => false,
            })
        })
    }
}

/// The FMUs of this project have no String variables: any vr is refused, naming it.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let f = "fmi2GetString";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            if out_slice(value, nvr).is_none() {
                return null_arg(inst, f, "value[]", nvr);
            }
            string_vrs(inst, f, vrs)
        })
    }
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

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetReal";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_REAL, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(vals) = in_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            set_common(inst, f, vrs, VarType::Real, |i| vals.get(i).map(|x| Raw::R(*x)))
        })
    }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    let f = "fmi2SetInteger";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_OTHER, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(vals) = in_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            set_common(inst, f, vrs, VarType::Integer, |i| vals.get(i).map(|x| Raw::I(*x)))
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2SetBoolean";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_OTHER, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            let Some(vals) = in_slice(value, nvr) else { return null_arg(inst, f, "value[]", nvr) };
            set_common(inst, f, vrs, VarType::Boolean, |i| vals.get(i).map(|x| Raw::B(*x != fmi2False)))
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let f = "fmi2SetString";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_OTHER, |inst| {
            let Some(vrs) = in_slice(vr, nvr) else { return null_arg(inst, f, "vr[]", nvr) };
            if in_slice(value, nvr).is_none() {
                return null_arg(inst, f, "value[]", nvr);
            }
            string_vrs(inst, f, vrs)
        })
    }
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

/// The snapshot behind an `fmi2FMUstate`, if it is one of ours.
unsafe fn snapshot<'a>(s: fmi2FMUstate) -> Option<&'a mut Snapshot> {
    let p = s as *mut Snapshot;
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-null, aligned, and (FMI contract) a state returned by this FMU; the magic is
    // the first field of the repr(C) struct.
    unsafe {
        if std::ptr::read(p as *const u64) != crate::fmu_state::STATE_MAGIC {
            return None;
        }
        let snap = &mut *p;
        snap.is_valid().then_some(snap)
    }
}

/// Stores `snap` into `*out`: reuses the state already there (if it is one of ours), else
/// allocates a new one.
unsafe fn store_snapshot<M: Model>(inst: &Instance<M>, f: &str, out: *mut fmi2FMUstate, snap: Snapshot) -> fmi2Status {
    // SAFETY: out is non-null and aligned (checked by callers), writable per the FMI contract.
    unsafe {
        let existing = std::ptr::read(out);
        if existing.is_null() {
            std::ptr::write(out, Box::into_raw(Box::new(snap)) as fmi2FMUstate);
            OK
        } else if let Some(old) = snapshot(existing) {
            *old = snap;
            OK
        } else {
            inst.error(&format!("{f}: *FMUstate is neither NULL nor an FMU state of this FMU"))
        }
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    let f = "fmi2GetFMUstate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if let Err(s) = state_supported(inst, f, false) {
                return s;
            }
            if fmu_state.is_null() || !fmu_state.is_aligned() {
                return inst.error(&format!("{f}: FMUstate is NULL"));
            }
            let snap = Snapshot::capture(inst);
            inst.trace(|| format!("{f} at t = {}", inst.time));
            store_snapshot(inst, f, fmu_state, snap)
        })
    }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, fmu_state: fmi2FMUstate) -> fmi2Status {
    let f = "fmi2SetFMUstate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if let Err(s) = state_supported(inst, f, false) {
                return s;
            }
            let Some(snap) = snapshot(fmu_state) else {
                return inst.error(&format!("{f}: FMUstate is NULL or not an FMU state of this FMU"));
            };
            match snap.restore(inst) {
                Ok(()) => {
                    inst.trace(|| format!("{f}: restored t = {}, state {}", inst.time, inst.state.name()));
                    OK
                }
                Err((false, e)) => inst.error(&format!("{f}: {e}")),
                Err((true, e)) => inst.fail(&format!("{f}: {e}")),
            }
        })
    }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, fmu_state: *mut fmi2FMUstate) -> fmi2Status {
    let f = "fmi2FreeFMUstate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if fmu_state.is_null() || !fmu_state.is_aligned() {
                return inst.error(&format!("{f}: FMUstate is NULL"));
            }
            let p = std::ptr::read(fmu_state);
            if p.is_null() {
                return OK;
            }
            let Some(snap) = snapshot(p) else {
                return inst.error(&format!("{f}: *FMUstate is not an FMU state of this FMU"));
            };
            snap.magic = 0;
            drop(Box::from_raw(p as *mut Snapshot));
            std::ptr::write(fmu_state, std::ptr::null_mut());
            OK
        })
    }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = "fmi2SerializedFMUstateSize";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if let Err(s) = state_supported(inst, f, true) {
                return s;
            }
            let Some(snap) = snapshot(fmu_state) else {
                return inst.error(&format!("{f}: FMUstate is NULL or not an FMU state of this FMU"));
            };
            if size.is_null() || !size.is_aligned() {
                return inst.error(&format!("{f}: size is NULL"));
            }
            std::ptr::write(size, snap.serialized_len());
            OK
        })
    }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = "fmi2SerializeFMUstate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if let Err(s) = state_supported(inst, f, true) {
                return s;
            }
            let Some(snap) = snapshot(fmu_state) else {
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
            let Some(out) = out_slice(serialized_state as *mut u8, bytes.len()) else {
                return null_arg(inst, f, "serializedState[]", size);
            };
            out.copy_from_slice(&bytes);
            OK
        })
    }
}

pub unsafe fn de_serialize_fmu_state<M: Model>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = "fmi2DeSerializeFMUstate";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::FMU_STATE, |inst| {
            if let Err(s) = state_supported(inst, f, true) {
                return s;
            }
            let Some(bytes) = in_slice(serialized_state as *const u8, size) else {
                return null_arg(inst, f, "serializedState[]", size);
            };
            if fmu_state.is_null() || !fmu_state.is_aligned() {
                return inst.error(&format!("{f}: FMUstate is NULL"));
            }
            let v = &inst.values;
            let shape = (v.reals.len(), v.integers.len(), v.booleans.len());
            match Snapshot::deserialize(bytes, &inst.token, shape) {
                Ok(snap) => {
                    // Refuse here what fmi2SetFMUstate would refuse (putting the instance in
                    // state error): the model checks the state on a copy.
                    if let Err(e) = inst.model.clone().set_state(&snap.model_state) {
                        return inst.error(&format!("{f}: the model refuses the serialized state: {e}"));
                    }
                    store_snapshot(inst, f, fmu_state, snap)
                }
                Err(e) => inst.error(&format!("{f}: {e}")),
            }
        })
    }
}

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
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_DIRECTIONAL_DERIVATIVE, |inst| {
            inst.error(&format!("{f}: not supported by this FMU (providesDirectionalDerivative=\"false\")"))
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Model Exchange: not supported (the instance can only be a Co-Simulation one)
// ---------------------------------------------------------------------------------------------

/// Every Model Exchange function: logs why and returns fmi2Error.
pub unsafe fn model_exchange_unsupported<M: Model>(c: fmi2Component, function: &'static str) -> fmi2Status {
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, function, u32::MAX, |inst| {
            inst.error(&format!(
                "{function}: Model Exchange is not supported by {} (Co-Simulation only)",
                M::info().model_identifier
            ))
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Co-Simulation
// ---------------------------------------------------------------------------------------------

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let f = "fmi2SetRealInputDerivatives";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::SET_REAL_INPUT_DERIVATIVES, |inst| {
            inst.error(&format!("{f}: not supported by this FMU (canInterpolateInputs=\"false\")"))
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let f = "fmi2GetRealOutputDerivatives";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_REAL_OUTPUT_DERIVATIVES, |inst| {
            inst.error(&format!("{f}: not supported by this FMU (maxOutputDerivativeOrder=\"0\")"))
        })
    }
}

/// Relative tolerance on `currentCommunicationPoint` against the FMU's own time.
pub const TIME_TOLERANCE: f64 = 1e-12;

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let f = "fmi2DoStep";
    let (t, h) = (current_communication_point, communication_step_size);
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::DO_STEP, |inst| {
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
                    OK
                }
                Err(e) => {
                    inst.last_step_status = ERR;
                    inst.fail(&format!("{f}: step from t = {t} with h = {h} failed: {e}"))
                }
            }
        })
    }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // Steps are synchronous: the instance is never in stepInProgress, so the mask refuses it.
    // SAFETY: FMI contract.
    unsafe { with_instance::<M>(c, "fmi2CancelStep", masks::CANCEL_STEP, |_| OK) }
}

pub unsafe fn get_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    let f = "fmi2GetStatus";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_STATUS, |inst| {
            if value.is_null() || !value.is_aligned() {
                return inst.error(&format!("{f}: value is NULL"));
            }
            if s == fmi2StatusKind::fmi2DoStepStatus {
                std::ptr::write(value, inst.last_step_status);
                OK
            } else {
                inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
                DISCARD
            }
        })
    }
}

pub unsafe fn get_real_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    let f = "fmi2GetRealStatus";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_STATUS, |inst| {
            if value.is_null() || !value.is_aligned() {
                return inst.error(&format!("{f}: value is NULL"));
            }
            if s == fmi2StatusKind::fmi2LastSuccessfulTime {
                std::ptr::write(value, inst.last_successful_time);
                OK
            } else {
                inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
                DISCARD
            }
        })
    }
}

pub unsafe fn get_integer_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    let f = "fmi2GetIntegerStatus";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(&format!("{f}: value is NULL"));
            }
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        })
    }
}

pub unsafe fn get_boolean_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    let f = "fmi2GetBooleanStatus";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_STATUS, |inst| {
            if value.is_null() || !value.is_aligned() {
                return inst.error(&format!("{f}: value is NULL"));
            }
            if s == fmi2StatusKind::fmi2Terminated {
                // The FMU never asks the master to end the simulation.
                std::ptr::write(value, fmi2False);
                OK
            } else {
                inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
                DISCARD
            }
        })
    }
}

pub unsafe fn get_string_status<M: Model>(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    let f = "fmi2GetStringStatus";
    // SAFETY: FMI contract.
    unsafe {
        with_instance::<M>(c, f, masks::GET_STATUS, |inst| {
            if value.is_null() {
                return inst.error(&format!("{f}: value is NULL"));
            }
            inst.trace(|| format!("{f}: status kind {} not provided (fmi2Discard)", s.0));
            DISCARD
        })
    }
}

/// Logs `message` through the instance's logger in category `logAll` (for model code that
/// wants to trace; shown only when logAll is on).
pub unsafe fn log_all<M: Model>(c: fmi2Component, message: &str) {
    // SAFETY: FMI contract.
    if let Some(inst) = unsafe { Instance::<M>::from_ptr(c) } {
        inst.log(fmi2Status::fmi2OK, CAT_ALL, message);
    }
}

/// The instance behind `c` (for tests and tools in Rust).
pub unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a Instance<M>> {
    // SAFETY: FMI contract.
    unsafe { Instance::<M>::from_ptr(c) }.map(|i| &*i)
}
