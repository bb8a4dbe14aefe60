//! The FMI 3.0 functions, generic over the [`Model`].
//! [`export_fmi3!`](crate::export_fmi3) generates `#[no_mangle] extern "C"` wrappers that call
//! these, so the logic is written (and tested) once.
//!
//! # Safety
//! Every `unsafe fn` of this module requires the FMI 3.0 standard's contract for its arguments:
//! - **instance** `c`: NULL or an instance returned by one of this module's instantiate
//!   functions for the same `M` and not yet freed, not used by another call at the same time;
//! - **arrays**: NULL, or valid for reading (input arrays) / writing (output arrays) the number
//!   of elements given next to them (`nValueReferences`, `nValues`, …), for the call's duration;
//! - **strings**: NULL or NUL-terminated and readable during the call;
//! - **out-pointers** (one value): NULL or writable; `*FMUState` arguments of
//!   fmi3GetFMUState / fmi3DeserializeFMUState / fmi3FreeFMUState are also readable and hold
//!   NULL or an FMU state of this FMU;
//! - **FMU states** (`fmi3FMUState`): NULL or a state returned by this FMU and not yet freed;
//! - **callbacks**: NULL or callable with the header's signature while the instance lives.
//!
//! NULL and misaligned pointers, wrong counts, foreign instances / states (best effort, by a
//! magic number), wrong states and unknown value references are reported as fmi3Error. The
//! pointer helpers are lv-fmu-core's ([`lv_fmu_core::ptr`]).
//!
//! # Layout
//! - `lifecycle`: version, logging, instantiate, free, initialization, event/step modes,
//!   terminate, reset, configuration mode;
//! - `values`: get/set of the 13 value types and clocks;
//! - `state`: FMU state;
//! - `me`: Model Exchange, discrete states, partial derivatives, variable dependencies;
//! - `cosim`: doStep, output derivatives, clocks' intervals and shifts, model partitions.

/// `on_instance!(c, function, mask, |inst| body)`: lv-fmu-core's
/// [`on_instance!`](lv_fmu_core::on_instance) for [`Fmi3`](crate::instance::Fmi3): runs `body`
/// on the instance behind `c` (NULL/foreign pointer → fmi3Error, state not in `mask` →
/// fmi3Error, every fmi3Error → terminated, panic → fmi3Fatal). For the glue functions, whose
/// contract covers `c`.
macro_rules! on_instance {
    ($($t:tt)*) => { lv_fmu_core::on_instance!(unsafe crate::instance::Fmi3, $($t)*) };
}

mod arrays;
mod cosim;
mod lifecycle;
mod me;
mod partial;
mod state;
mod values;

pub use cosim::*;
pub use lifecycle::*;
pub use me::*;
pub use partial::*;
pub use state::*;
pub use values::*;

use crate::instance::Instance;
use crate::types::*;
use lv_fmu_core::Model;

const OK: fmi3Status = fmi3Status::fmi3OK;
/// The shared glue's instance type for FMI 3.0.
type Abi = crate::instance::Fmi3;

/// The instance behind `c` (for tests and tools in Rust).
///
/// # Safety
/// Module contract for `c`; the instance is neither freed nor passed to an FMI function while
/// the returned borrow is in use.
pub unsafe fn instance<'a, M: Model>(c: fmi3Instance) -> Option<&'a Instance<M>> {
    // SAFETY: `c` is NULL or a live instance of `M` (contract); `from_ptr` refuses NULL,
    // misaligned and magic-less pointers; the shared borrow lives as long as the caller's `'a`.
    unsafe { Instance::<M>::from_ptr(c) }.map(|i| &*i)
}
