//! fmi2GetXXX / fmi2SetXXX: value references checked against the table, types, causality,
//! variability and ranges.

use crate::instance::{masks, Instance};
use crate::types::*;
use lv_fmu_core::abi::values_glue::{self, Scalar};
use lv_fmu_core::ptr::{in_slice, out_slice};
use lv_fmu_core::Model;

/// The body of the three typed getters: the arrays (NULL refused, naming them), then the shared
/// getter ([`values_glue::get`]), `conv` making the C value.
///
/// # Safety
/// `vr` (read) and `value` (written) are NULL or arrays of `nvr` elements during the call
/// (module contract, "arrays").
unsafe fn get_typed<M: Model, T: Scalar, C>(
    inst: &mut Instance<M>,
    f: &str,
    (vr, nvr): (*const fmi2ValueReference, usize),
    value: *mut C,
    conv: impl Fn(T) -> C,
) -> fmi2Status {
    // SAFETY: this function's contract; the helpers refuse NULL and misalignment.
    let (vrs, out) = unsafe { (in_slice(vr, nvr), out_slice(value, nvr)) };
    let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
    let Some(out) = out else { return inst.null_arg(f, "value[]", nvr) };
    values_glue::get(inst, f, vrs, out, conv)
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
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), value, |x: f64| x) }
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
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), value, |x: i32| x) }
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
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), value, |x: bool| if x { fmi2True } else { fmi2False }) }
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
        values_glue::no_such_type(inst, f, vrs, "String")
    })
}

/// The body of the three typed setters: the arrays (NULL refused, naming them), then the shared
/// setter ([`values_glue::set`]: on any error nothing is stored and the state is unchanged),
/// `conv` reading the C value.
///
/// # Safety
/// `vr` and `value` are NULL or arrays of `nvr` elements readable during the call (module
/// contract, "arrays").
unsafe fn set_typed<M: Model, T: Scalar, C: Copy>(
    inst: &mut Instance<M>,
    f: &str,
    (vr, nvr): (*const fmi2ValueReference, usize),
    value: *const C,
    conv: impl Fn(C) -> T,
) -> fmi2Status {
    // SAFETY: this function's contract; `in_slice` refuses NULL and misalignment.
    let (vrs, vals) = unsafe { (in_slice(vr, nvr), in_slice(value, nvr)) };
    let Some(vrs) = vrs else { return inst.null_arg(f, "vr[]", nvr) };
    let Some(vals) = vals else { return inst.null_arg(f, "value[]", nvr) };
    values_glue::set(inst, f, vrs, vals, conv)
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
        // SAFETY: the module contract for the arrays is `set_typed`'s.
        unsafe { set_typed(inst, f, (vr, nvr), value, |x: f64| x) }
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
        // SAFETY: the module contract for the arrays is `set_typed`'s.
        unsafe { set_typed(inst, f, (vr, nvr), value, |x: i32| x) }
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
        // SAFETY: the module contract for the arrays is `set_typed`'s.
        unsafe { set_typed(inst, f, (vr, nvr), value, |x: fmi2Boolean| x != fmi2False) }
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
        values_glue::no_such_type(inst, f, vrs, "String")
    })
}
