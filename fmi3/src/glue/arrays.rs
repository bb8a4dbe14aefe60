//! FMI 3.0 arrays ([`lv_model_description::ArrayElement`]) in get/set: the value reference of
//! an array (its element 0's) stands for its `len` values, the other elements' value
//! references are unknown in FMI 3.0, and `nValues` is the sum of the sizes of the requested
//! variables (FMI 3.0, section 2.2.6.2).

use crate::instance::Instance;
use crate::types::{fmi3Status, fmi3ValueReference};
use lv_fmu_core::Model;
use std::borrow::Cow;

/// The scalar value references a request `vrs` stands for (an array's value reference → its
/// elements', in order), checked against `n_values`; `vrs` itself when it names no array
/// (no allocation on the masters' per-step calls). `Err`: the refusal (fmi3Error, logged)
/// of a later array element or of `n_values` ≠ the sum of the sizes. Unknown value references
/// are passed on for lv-fmu-core's check to name.
pub(crate) fn expand<'a, M: Model>(
    inst: &Instance<M>,
    f: &str,
    vrs: &'a [fmi3ValueReference],
    n_values: usize,
) -> Result<Cow<'a, [fmi3ValueReference]>, fmi3Status> {
    let index = inst.core.values.var_index();
    let mut total = 0usize;
    let mut arrays = false;
    for &vr in vrs {
        match index.slot(vr).and_then(|s| s.var.array) {
            None => total += 1,
            Some(a) if a.index == 0 => {
                arrays = true;
                total += a.array.len as usize;
            }
            Some(a) => {
                return Err(inst.error(&format!(
                    "{f}: unknown value reference {vr} (in FMI 3.0 it is element {} of the array `{}`, whose value \
                     reference is {}: get/set the array)",
                    a.index,
                    a.array.name,
                    u64::from(vr) - u64::from(a.index)
                )))
            }
        }
    }
    if total != n_values {
        return Err(inst.error(&format!(
            "{f}: nValues = {n_values} but nValueReferences = {} stand for {total} value(s) (nValues is the sum of \
             the variables' sizes: an array counts its elements, a scalar 1)",
            vrs.len()
        )));
    }
    if !arrays {
        return Ok(Cow::Borrowed(vrs));
    }
    let mut out = Vec::with_capacity(total);
    for &vr in vrs {
        match index.slot(vr).and_then(|s| s.var.array) {
            Some(a) => out.extend((0..a.array.len).map(|k| vr.wrapping_add(k))),
            None => out.push(vr),
        }
    }
    Ok(Cow::Owned(out))
}
