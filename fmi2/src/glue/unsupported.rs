//! Functions this FMU does not provide: directional derivatives and every Model Exchange
//! function (the instance can only be a Co-Simulation one). Each logs why and returns fmi2Error.

use crate::instance::masks;
use crate::types::*;
use crate::Model;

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
