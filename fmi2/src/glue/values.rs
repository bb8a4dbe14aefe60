//! fmi2GetXXX / fmi2SetXXX: value references checked against the table, types, causality,
//! variability and ranges.

use super::OK;
use crate::instance::{masks, Instance};
use crate::types::*;
use lv_fmu_core::core::Raw;
use lv_fmu_core::ptr::{in_slice, out_slice};
use lv_fmu_core::Model;
use lv_model_description::VarType;

/// Shared getter: refresh, then [`Core::get`](lv_fmu_core::Core::get).
fn get_common<M: Model>(
    inst: &mut Instance<M>,
    f: &str,
    vrs: &[fmi2ValueReference],
    ty: VarType,
    write: impl FnMut(usize, &lv_fmu_core::Values, usize) -> bool,
) -> fmi2Status {
    if let Err(s) = inst.refresh(f) {
        return s;
    }
    inst.core.sync_time();
    match inst.core.get(vrs, ty, write) {
        Ok(()) => OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(out) = out else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(out) = out else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(out) = out else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        if out.is_none() {
            return inst.null_arg(f, "value[]", nvr);
        }
        string_vrs(inst, f, vrs)
    })
}

fn string_vrs<M: Model>(inst: &Instance<M>, f: &str, vrs: &[fmi2ValueReference]) -> fmi2Status {
    match inst.core.no_variable_of_type(vrs, "String") {
        Ok(()) => OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
}

/// Shared setter ([`Core::set`](lv_fmu_core::Core::set)): on any error nothing is stored and
/// the state is unchanged.
fn set_common<M: Model>(
    inst: &mut Instance<M>,
    f: &str,
    vrs: &[fmi2ValueReference],
    ty: VarType,
    raw: impl Fn(usize) -> Option<Raw>,
) -> fmi2Status {
    let state = inst.state;
    let settable = |v| crate::instance::settable(v, state).map_err(|e| e.to_string());
    match inst.core.set(vrs, ty, settable, raw) {
        Ok(()) => OK,
        Err(e) => inst.error(&format!("{f}: {e}")),
    }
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(vals) = vals else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(vals) = vals else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        let Some(vals) = vals else { return inst.null_arg(f, "value[]", nvr) };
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
        let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
        if vals.is_none() {
            return inst.null_arg(f, "value[]", nvr);
        }
        string_vrs(inst, f, vrs)
    })
}
