//! Partial derivatives (directional and adjoint, from the model's analytic Jacobian through
//! lv-fmu-core's [`Core`](lv_fmu_core::Core)) and the variable dependencies (from the table's
//! `outputs_depend_on` / `derivatives_depend_on`).

use super::OK;
use crate::instance::{masks, State};
use crate::types::*;
use lv_fmu_core::ptr::{in_slice, out_ref, out_slice};
use lv_fmu_core::Model;

/// Which product: J·seed or seedᵀ·J.
#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Directional,
    Adjoint,
}

/// # Safety
/// Module contract for `c` and the four arrays.
#[allow(clippy::too_many_arguments)]
unsafe fn derivative<M: Model>(
    kind: Kind,
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let f = match kind {
        Kind::Directional => "fmi3GetDirectionalDerivative",
        Kind::Adjoint => "fmi3GetAdjointDerivative",
    };
    on_instance!(c, f, masks::DERIVATIVE, |inst| {
        if inst.state == State::InitializationMode {
            return inst.error(&format!(
                "{f}: not provided in initialization mode (no partials with respect to parameters and start values)"
            ));
        }
        // All variables are scalars: the seed has one entry per known (directional) or unknown
        // (adjoint), the sensitivity one per unknown (directional) or known (adjoint).
        let (seed_n, sens_n, seed_of, sens_of) = match kind {
            Kind::Directional => (n_knowns, n_unknowns, "nKnowns", "nUnknowns"),
            Kind::Adjoint => (n_unknowns, n_knowns, "nUnknowns", "nKnowns"),
        };
        if n_seed != seed_n {
            return inst.error(&format!("{f}: nSeed = {n_seed} but {seed_of} = {seed_n} (all variables are scalars)"));
        }
        if n_sensitivity != sens_n {
            return inst.error(&format!(
                "{f}: nSensitivity = {n_sensitivity} but {sens_of} = {sens_n} (all variables are scalars)"
            ));
        }
        // SAFETY: the input arrays are NULL or readable for their counts and `sensitivity` NULL
        // or writable for `n_sensitivity` elements during the call (contract, "arrays").
        let (us, ks, sd, out) = unsafe {
            (
                in_slice(unknowns, n_unknowns),
                in_slice(knowns, n_knowns),
                in_slice(seed, n_seed),
                out_slice(sensitivity, n_sensitivity),
            )
        };
        let Some(us) = us else { return inst.null_arg(f, "unknowns[]", n_unknowns) };
        let Some(ks) = ks else { return inst.null_arg(f, "knowns[]", n_knowns) };
        let Some(sd) = sd else { return inst.null_arg(f, "seed[]", n_seed) };
        let Some(out) = out else { return inst.null_arg(f, "sensitivity[]", n_sensitivity) };
        let names = ("unknowns", "knowns", "seed");
        let r = match kind {
            Kind::Directional => inst.core.directional(us, ks, sd, out, names),
            Kind::Adjoint => inst.core.adjoint(us, ks, sd, out, names),
        };
        match r {
            Ok(()) => OK,
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// `fmi3GetDirectionalDerivative`: sensitivity = J · seed (lv-fmu-core's unknown/known sets:
/// outputs and, ME, derivatives × inputs and, ME, states). Not in initialization mode.
///
/// # Safety
/// Module contract for `c`, the input arrays `unknowns` (`n_unknowns`), `knowns` (`n_knowns`),
/// `seed` (`n_seed`) and the output array `sensitivity` (`n_sensitivity`).
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Model>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    // SAFETY: this function's contract is `derivative`'s.
    unsafe {
        derivative::<M>(
            Kind::Directional,
            c,
            unknowns,
            n_unknowns,
            knowns,
            n_knowns,
            seed,
            n_seed,
            sensitivity,
            n_sensitivity,
        )
    }
}

/// `fmi3GetAdjointDerivative`: sensitivity = seedᵀ · J (the transpose of the same Jacobian).
///
/// # Safety
/// As [`get_directional_derivative`] (`seed` over the unknowns, `sensitivity` over the knowns).
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Model>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    // SAFETY: this function's contract is `derivative`'s.
    unsafe {
        derivative::<M>(
            Kind::Adjoint,
            c,
            unknowns,
            n_unknowns,
            knowns,
            n_knowns,
            seed,
            n_seed,
            sensitivity,
            n_sensitivity,
        )
    }
}

/// The table's dependencies of `vr` (an output or a state derivative), or the message.
fn dependencies<M: Model>(vr: u32) -> Result<&'static [u32], String> {
    let info = M::info();
    let found = info.outputs_depend_on.iter().chain(info.derivatives_depend_on).find(|(u, _)| *u == vr);
    match (found, info.var(vr)) {
        (Some((_, deps)), _) => Ok(deps),
        (None, None) => Err(format!("unknown value reference {vr}")),
        (None, Some(v)) => Err(format!(
            "\"{}\" (vr {vr}) is not an output or a state derivative: its dependencies are not declared",
            v.name
        )),
    }
}

/// `fmi3GetNumberOfVariableDependencies` of an output or state derivative (the table's
/// declaration, as in the modelDescription.xml's ModelStructure).
///
/// # Safety
/// Module contract for `c` and the out-pointer `n_dependencies`.
pub unsafe fn get_number_of_variable_dependencies<M: Model>(
    c: fmi3Instance,
    value_reference: fmi3ValueReference,
    n_dependencies: *mut usize,
) -> fmi3Status {
    let f = "fmi3GetNumberOfVariableDependencies";
    on_instance!(c, f, masks::VARIABLE_DEPENDENCIES, |inst| {
        // SAFETY: NULL or writable during the call (contract, "out-pointers").
        let Some(out) = (unsafe { out_ref(n_dependencies) }) else {
            return inst.error(&format!("{f}: nDependencies is NULL"));
        };
        match dependencies::<M>(value_reference) {
            Ok(d) => {
                out.write(d.len());
                OK
            }
            Err(e) => inst.error(&format!("{f}: {e}")),
        }
    })
}

/// `fmi3GetVariableDependencies`: the independents of `dependent` (scalars: element index 0),
/// each of kind fmi3Dependent (no finer kind is declared).
///
/// # Safety
/// Module contract for `c` and the four output arrays of `n_dependencies` elements.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_variable_dependencies<M: Model>(
    c: fmi3Instance,
    dependent: fmi3ValueReference,
    element_indices_of_dependent: *mut usize,
    independents: *mut fmi3ValueReference,
    element_indices_of_independents: *mut usize,
    dependency_kinds: *mut fmi3DependencyKind,
    n_dependencies: usize,
) -> fmi3Status {
    let f = "fmi3GetVariableDependencies";
    on_instance!(c, f, masks::VARIABLE_DEPENDENCIES, |inst| {
        let deps = match dependencies::<M>(dependent) {
            Ok(d) => d,
            Err(e) => return inst.error(&format!("{f}: {e}")),
        };
        if n_dependencies != deps.len() {
            return inst.error(&format!(
                "{f}: nDependencies = {n_dependencies} but vr {dependent} has {} (see fmi3GetNumberOfVariableDependencies)",
                deps.len()
            ));
        }
        let n = n_dependencies;
        // SAFETY: each is NULL or writable for `n` elements during the call (contract, "arrays").
        let (a, b, d, k) = unsafe {
            (
                out_slice(element_indices_of_dependent, n),
                out_slice(independents, n),
                out_slice(element_indices_of_independents, n),
                out_slice(dependency_kinds, n),
            )
        };
        let Some(a) = a else { return inst.null_arg(f, "elementIndicesOfDependent[]", n) };
        let Some(b) = b else { return inst.null_arg(f, "independents[]", n) };
        let Some(d) = d else { return inst.null_arg(f, "elementIndicesOfIndependents[]", n) };
        let Some(k) = k else { return inst.null_arg(f, "dependencyKinds[]", n) };
        for (i, &vr) in deps.iter().enumerate() {
            if let (Some(a), Some(b), Some(d), Some(k)) = (a.get_mut(i), b.get_mut(i), d.get_mut(i), k.get_mut(i)) {
                a.write(0);
                b.write(vr);
                d.write(0);
                k.write(fmi3DependencyKind::fmi3Dependent);
            }
        }
        OK
    })
}
