//! fmi2GetXXX / fmi2SetXXX: value references checked against the table, types, causality,
//! variability and ranges.

use super::ptr::{in_slice, null_arg, out_slice};
use super::OK;
use crate::instance::{masks, Instance};
use crate::types::*;
use crate::Model;
use lv_model_description::{Causality, VarType};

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
    // Two passes over `vrs` (validate all, then store all) instead of a list of the accepted
    // values: no allocation per call (the masters set inputs at every communication point).
    let mut parameter = false;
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
        parameter |= matches!(var.causality, Causality::Parameter | Causality::CalculatedParameter);
    }
    if parameter {
        // The model's caches of what it derives from the parameters are now stale.
        inst.values.parameters_changed();
    }
    for (i, &vr) in vrs.iter().enumerate() {
        // Every vr and value was found and accepted by the first pass.
        let (Some(k), Some(r)) = (inst.values.var_index().slot(vr).map(|s| s.index), raw(i)) else {
            return inst.error(&format!("{f}: internal error: value reference {vr} vanished"));
        };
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
