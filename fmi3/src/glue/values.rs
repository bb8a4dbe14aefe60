//! Get/set of the 13 value types and of clocks. All variables are scalars, so `nValues` must
//! equal `nValueReferences` (checked first). Float64, Int32 and Boolean are the table's Real,
//! Integer and Boolean (lv-fmu-core's checked [`Core::get`](lv_fmu_core::Core::get) /
//! [`Core::set`](lv_fmu_core::Core::set)); no variable has another type, so those calls are refused
//! naming the first value reference and its real type (a 0-length call is fmi3OK).

use super::arrays::expand;
use crate::instance::{masks, Instance};
use crate::types::*;
use lv_fmu_core::abi::values_glue::{self, Scalar};
use lv_fmu_core::ptr::{in_slice, out_slice};
use lv_fmu_core::Model;
use std::borrow::Cow;

/// The value references of a typed get / set: NULL refused, then the arrays expanded and
/// nValues checked ([`expand`]).
///
/// # Safety
/// `vr` is NULL or an array of `nvr` value references readable during the call.
unsafe fn value_refs<'a, M: Model>(
    inst: &Instance<M>,
    f: &str,
    (vr, nvr): (*const fmi3ValueReference, usize),
    n_values: usize,
) -> Result<Cow<'a, [fmi3ValueReference]>, fmi3Status> {
    // SAFETY: this function's contract; `in_slice` refuses NULL and misalignment.
    let Some(vrs) = (unsafe { in_slice(vr, nvr) }) else { return Err(inst.null_arg(f, "valueReferences[]", nvr)) };
    expand(inst, f, vrs, n_values)
}

/// The body of the three typed getters: the value references (arrays expanded, nValues
/// checked), the values' array, then the shared getter ([`values_glue::get`]).
///
/// # Safety
/// `vr` (read, `nvr`) and `values` (written, `n_values`) are NULL or arrays of that many
/// elements during the call (module contract, "arrays").
unsafe fn get_typed<M: Model, T: Scalar>(
    inst: &mut Instance<M>,
    f: &str,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (values, n_values): (*mut T, usize),
) -> fmi3Status {
    // SAFETY: the function's contract for `vr`.
    let vrs = match unsafe { value_refs(inst, f, (vr, nvr), n_values) } {
        Ok(v) => v,
        Err(s) => return s,
    };
    // SAFETY: the function's contract for `values`; `out_slice` refuses NULL and misalignment.
    let Some(out) = (unsafe { out_slice(values, n_values) }) else {
        return inst.null_arg(f, "values[]", n_values);
    };
    values_glue::get(inst, f, &vrs, out, |x: T| x)
}

/// # Safety
/// Module contract for `c`, `vr` (input, `nvr`) and `values` (output, `n_values`).
pub unsafe fn get_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3GetFloat64";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), (values, n_values)) }
    })
}

/// # Safety
/// Module contract for `c`, `vr` (input, `nvr`) and `values` (output, `n_values`).
pub unsafe fn get_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3GetInt32";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), (values, n_values)) }
    })
}

/// # Safety
/// Module contract for `c`, `vr` (input, `nvr`) and `values` (output, `n_values`).
pub unsafe fn get_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3GetBoolean";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: the module contract for the arrays is `get_typed`'s.
        unsafe { get_typed(inst, f, (vr, nvr), (values, n_values)) }
    })
}

/// The body of the three typed setters: the value references (arrays expanded, nValues checked),
/// the values, then the shared setter ([`values_glue::set`]: on any error nothing is stored and
/// the state is unchanged), `conv` reading the C value.
///
/// # Safety
/// `vr` (`nvr`) and `values` (`n_values`) are NULL or arrays of that many elements readable
/// during the call (module contract, "arrays").
unsafe fn set_typed<M: Model, T: Scalar, C: Copy>(
    inst: &mut Instance<M>,
    f: &str,
    (vr, nvr): (*const fmi3ValueReference, usize),
    (values, n_values): (*const C, usize),
    conv: impl Fn(C) -> T,
) -> fmi3Status {
    // SAFETY: the function's contract for `vr`.
    let vrs = match unsafe { value_refs(inst, f, (vr, nvr), n_values) } {
        Ok(v) => v,
        Err(s) => return s,
    };
    // SAFETY: the function's contract for `values`; `in_slice` refuses NULL and misalignment.
    let Some(vals) = (unsafe { in_slice(values, n_values) }) else {
        return inst.null_arg(f, "values[]", n_values);
    };
    values_glue::set(inst, f, &vrs, vals, conv)
}

/// # Safety
/// Module contract for `c`, `vr` (`nvr`) and `values` (`n_values`), input arrays.
pub unsafe fn set_float64<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3SetFloat64";
    on_instance!(c, f, masks::SET, |inst| {
        // SAFETY: the module contract for the arrays is `set_typed`'s.
        unsafe { set_typed(inst, f, (vr, nvr), (values, n_values), |x: f64| x) }
    })
}

/// # Safety
/// Module contract for `c`, `vr` (`nvr`) and `values` (`n_values`), input arrays.
pub unsafe fn set_int32<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3SetInt32";
    on_instance!(c, f, masks::SET, |inst| {
        // SAFETY: the module contract for the arrays is `set_typed`'s.
        unsafe { set_typed(inst, f, (vr, nvr), (values, n_values), |x: i32| x) }
    })
}

/// The importer's C `bool`s are read as bytes (any non-zero byte is true), so that a byte other
/// than 0/1 is an ordinary value, not an invalid `bool`.
///
/// # Safety
/// Module contract for `c`, `vr` (`nvr`) and `values` (`n_values`), input arrays.
pub unsafe fn set_boolean<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3SetBoolean";
    on_instance!(c, f, masks::SET, |inst| {
        // SAFETY: the module contract for the arrays is `set_typed`'s (C `bool` read as `u8`, size 1).
        unsafe { set_typed(inst, f, (vr, nvr), (values.cast::<u8>(), n_values), |x: u8| x != 0) }
    })
}

/// `nValues` against the sizes of the variables `vr` names ([`expand`]); a NULL `vr` is left
/// for the caller's NULL check.
///
/// # Safety
/// `vr` is NULL or an array of `nvr` value references readable during the call.
unsafe fn counts<M: Model>(
    inst: &Instance<M>,
    f: &str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> Result<(), fmi3Status> {
    // SAFETY: this function's contract.
    match unsafe { in_slice(vr, nvr) } {
        Some(vrs) => expand(inst, f, vrs, n_values).map(|_| ()),
        None => Ok(()),
    }
}

/// The refusal of a type no variable has: counts, NULL checks, then "unknown value reference"
/// or the first vr's real type.
fn no_such_type<M: Model>(
    inst: &Instance<M>,
    f: &str,
    type_name: &str,
    vrs: Option<&[fmi3ValueReference]>,
    values_ok: bool,
    n: usize,
) -> fmi3Status {
    let Some(vrs) = vrs else { return inst.null_arg(f, "valueReferences[]", n) };
    if !values_ok {
        return inst.null_arg(f, "values[]", n);
    }
    values_glue::no_such_type(inst, f, vrs, type_name)
}

/// get/set of a type without variables (`values` is only checked for NULL).
macro_rules! unsupported_type {
    ($get:ident, $set:ident, $name:literal, $t:ty) => {
        #[doc = concat!("`fmi3Get", $name, "`: no ", $name, " variable exists (refused unless empty).")]
        ///
        /// # Safety
        /// Module contract for `c` and `vr` (input, `nvr`); `values` is only compared with NULL.
        pub unsafe fn $get<M: Model>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> fmi3Status {
            let f = concat!("fmi3Get", $name);
            on_instance!(c, f, masks::GET, |inst| {
                // SAFETY: `vr` is NULL or an array of `nvr` elements (contract).
                if let Err(s) = unsafe { counts(inst, f, vr, nvr, n_values) } {
                    return s;
                }
                // SAFETY: `vr` is NULL or an array of `nvr` elements readable during the call
                // (contract, "arrays"); `in_slice` refuses NULL and misalignment.
                let vrs = unsafe { in_slice(vr, nvr) };
                no_such_type(inst, f, $name, vrs, nvr == 0 || !values.is_null(), nvr)
            })
        }

        #[doc = concat!("`fmi3Set", $name, "`: no ", $name, " variable exists (refused unless empty).")]
        ///
        /// # Safety
        /// Module contract for `c` and `vr` (input, `nvr`); `values` is only compared with NULL.
        pub unsafe fn $set<M: Model>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            nvr: usize,
            values: *const $t,
            n_values: usize,
        ) -> fmi3Status {
            let f = concat!("fmi3Set", $name);
            on_instance!(c, f, masks::SET, |inst| {
                // SAFETY: `vr` is NULL or an array of `nvr` elements (contract).
                if let Err(s) = unsafe { counts(inst, f, vr, nvr, n_values) } {
                    return s;
                }
                // SAFETY: as in the getter.
                let vrs = unsafe { in_slice(vr, nvr) };
                no_such_type(inst, f, $name, vrs, nvr == 0 || !values.is_null(), nvr)
            })
        }
    };
}

unsupported_type!(get_float32, set_float32, "Float32", fmi3Float32);
unsupported_type!(get_int8, set_int8, "Int8", fmi3Int8);
unsupported_type!(get_uint8, set_uint8, "UInt8", fmi3UInt8);
unsupported_type!(get_int16, set_int16, "Int16", fmi3Int16);
unsupported_type!(get_uint16, set_uint16, "UInt16", fmi3UInt16);
unsupported_type!(get_uint32, set_uint32, "UInt32", fmi3UInt32);
unsupported_type!(get_int64, set_int64, "Int64", fmi3Int64);
unsupported_type!(get_uint64, set_uint64, "UInt64", fmi3UInt64);
unsupported_type!(get_string, set_string, "String", fmi3String);

/// `fmi3GetBinary`: no Binary variable exists.
///
/// # Safety
/// Module contract for `c` and `vr` (input, `nvr`); `value_sizes` and `values` are only
/// compared with NULL.
pub unsafe fn get_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value_sizes: *mut usize,
    values: *mut fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3GetBinary";
    on_instance!(c, f, masks::GET, |inst| {
        // SAFETY: `vr` is NULL or an array of `nvr` elements (contract).
        if let Err(s) = unsafe { counts(inst, f, vr, nvr, n_values) } {
            return s;
        }
        // SAFETY: `vr` is NULL or an array of `nvr` elements readable during the call.
        let vrs = unsafe { in_slice(vr, nvr) };
        no_such_type(inst, f, "Binary", vrs, nvr == 0 || !(values.is_null() || value_sizes.is_null()), nvr)
    })
}

/// `fmi3SetBinary`: no Binary variable exists.
///
/// # Safety
/// Module contract for `c` and `vr` (input, `nvr`); `value_sizes` and `values` are only
/// compared with NULL.
pub unsafe fn set_binary<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value_sizes: *const usize,
    values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    let f = "fmi3SetBinary";
    on_instance!(c, f, masks::SET, |inst| {
        // SAFETY: `vr` is NULL or an array of `nvr` elements (contract).
        if let Err(s) = unsafe { counts(inst, f, vr, nvr, n_values) } {
            return s;
        }
        // SAFETY: `vr` is NULL or an array of `nvr` elements readable during the call.
        let vrs = unsafe { in_slice(vr, nvr) };
        no_such_type(inst, f, "Binary", vrs, nvr == 0 || !(values.is_null() || value_sizes.is_null()), nvr)
    })
}

/// `fmi3GetClock`: no clock exists (one value per value reference: no `nValues`).
///
/// # Safety
/// Module contract for `c` and `vr` (input, `nvr`); `values` is only compared with NULL.
pub unsafe fn get_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    let f = "fmi3GetClock";
    on_instance!(c, f, masks::GET_CLOCK, |inst| {
        // SAFETY: `vr` is NULL or an array of `nvr` elements readable during the call.
        let vrs = unsafe { in_slice(vr, nvr) };
        no_such_type(inst, f, "Clock", vrs, nvr == 0 || !values.is_null(), nvr)
    })
}

/// `fmi3SetClock`: no clock exists.
///
/// # Safety
/// Module contract for `c` and `vr` (input, `nvr`); `values` is only compared with NULL.
pub unsafe fn set_clock<M: Model>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    let f = "fmi3SetClock";
    on_instance!(c, f, masks::SET_CLOCK, |inst| {
        // SAFETY: `vr` is NULL or an array of `nvr` elements readable during the call.
        let vrs = unsafe { in_slice(vr, nvr) };
        no_such_type(inst, f, "Clock", vrs, nvr == 0 || !values.is_null(), nvr)
    })
}
