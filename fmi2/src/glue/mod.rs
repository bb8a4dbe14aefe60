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
//!
//! # Layout
//! All public functions are re-exported here (`lv_fmi2::glue::<fn>`), from one file per concern:
//! - `lifecycle`: platform/version, instantiate, free, logging, setup, initialization, terminate,
//!   reset;
//! - `values`: fmi2GetXXX / fmi2SetXXX;
//! - `state`: FMU state (get, set, free, serialize, deserialize);
//! - `cosim`: Co-Simulation (input/output derivatives, doStep, cancelStep, status queries);
//! - `me`: Model Exchange and directional derivatives;
//! - `ptr`: the importer's pointers as references (`in_slice`, `out_slice`, `out_ref`,
//!   `inout_ref`, `opt_str`), each with its safety contract;
//! - this file: `on_instance!`, [`log_all`] and [`instance`].

use crate::instance::Instance;
use crate::types::*;
use lv_fmu_core::log::CAT_ALL;
use lv_fmu_core::Model;

const OK: fmi2Status = fmi2Status::fmi2OK;
const ERR: fmi2Status = fmi2Status::fmi2Error;
const DISCARD: fmi2Status = fmi2Status::fmi2Discard;
/// The shared glue's instance type for FMI 2.0.
type Abi = crate::instance::Fmi2;

/// `on_instance!(c, function, mask, |inst| body)`: lv-fmu-core's
/// [`on_instance!`](lv_fmu_core::on_instance) for [`Fmi2`](crate::instance::Fmi2): runs `body`
/// on the instance behind `c` (NULL/foreign pointer → fmi2Error, state not in `mask` →
/// fmi2Error, panic → fmi2Fatal). For the glue functions, whose contract covers `c`.
macro_rules! on_instance {
    ($($t:tt)*) => { lv_fmu_core::on_instance!(unsafe crate::instance::Fmi2, $($t)*) };
}

// Declared after `on_instance!`, which they use (textual macro scope).
mod cosim;
mod lifecycle;
mod me;
mod state;
mod values;

pub use cosim::*;
pub use lifecycle::*;
pub use me::*;
pub use state::*;
pub use values::*;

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
