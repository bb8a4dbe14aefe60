//! What the C interfaces of the FMI versions share, written once over a version's [`FmiAbi`]
//! (its status type, machine state, logger and names): the instance behind the C pointer
//! ([`Instance`]: magic number, logger, logging switches, machine state, [`Core`](crate::Core)),
//! the boundary wrapper [`with_instance`] (NULL / foreign pointer, allowed-state mask, the
//! version's reaction to an error, panic containment) and the function bodies both versions
//! have: FMU state ([`fmu_state_glue`]), Model Exchange ([`me_glue`]), logging, free, terminate
//! and reset ([`lifecycle_glue`]), the getters' and setters' bodies ([`values_glue`]). An ABI crate keeps its `#[repr(C)]` types, its exported
//! functions (each naming its C function and its mask, then calling one of these), its masks
//! and what only its version does.
//!
//! # Safety
//! The `unsafe fn`s of the glue modules take the version's C arguments as raw pointers and
//! require the FMI standard's contract for them, as the ABI crates' glue modules state it:
//! - **instance** `c`: NULL or an instance created by the ABI crate for the same `A` and `M`
//!   ([`Instance::into_ptr`]) and not yet freed, not used by another call at the same time;
//! - **arrays**: NULL, or valid for reading (input arrays) / writing (output arrays) the number
//!   of elements given next to them, for the call's duration;
//! - **strings**: NULL or NUL-terminated and readable during the call;
//! - **out-pointers** (one value): NULL or writable; the `*FMUstate` arguments of get,
//!   deserialize and free are also readable and hold NULL or an FMU state of this FMU;
//! - **FMU states**: NULL or a state returned by this FMU and not yet freed.

pub mod fmu_state_glue;
mod instance;
pub mod lifecycle_glue;
pub mod me_glue;
pub mod values_glue;
mod version;

pub use instance::{with_instance, Instance};
pub use version::{masks, AbiState, FmiAbi};

/// `on_instance!(unsafe Abi, c, function, mask, |inst| body)`: runs `body` (returning the
/// version's status) on the instance behind `c` through [`with_instance`]. For glue functions
/// whose contract covers `c` and that are generic over a model type named `M`; an ABI crate wraps
/// it in its own `on_instance!` that names its [`FmiAbi`]. The `unsafe` token is part of the
/// syntax: the macro dereferences `c`, so a caller states in writing that it holds the contract
/// (`c` NULL or a live instance of `Abi` and `M`) — no crate can reach the raw pointer from safe
/// code without writing `unsafe`.
#[doc(hidden)]
#[macro_export]
macro_rules! on_instance {
    (unsafe $abi:ty, $c:expr, $function:expr, $mask:expr, |$inst:tt| $body:expr) => {{
        let (c, function, mask) = ($c, $function, $mask);
        // Built outside the unsafe block below, so that unsafe operations in `body` need (and
        // document) their own unsafe blocks.
        let body = |$inst: &mut $crate::abi::Instance<$abi, M>| -> <$abi as $crate::abi::FmiAbi>::Status { $body };
        // SAFETY: `with_instance` requires `c` to be NULL or a live instance of `$abi` and `M`:
        // every glue function using this macro has that clause in its contract ("instance") and
        // passes its own `c` unchanged; `with_instance` refuses NULL, misaligned and magic-less
        // pointers and runs `body` inside `catch_unwind`.
        unsafe { $crate::abi::with_instance::<$abi, M>(c, function, mask, body) }
    }};
}

/// `require_unwind!("lv_fmi2::export_fmi2!", "fmi2Fatal")`: a compile error where the FMU crate
/// is built with `panic = "abort"` (its profile decides the strategy of the whole binary, and the
/// FMI functions contain panics with `catch_unwind`, which that setting disables).
#[doc(hidden)]
#[macro_export]
macro_rules! require_unwind {
    ($export:literal, $fatal:literal) => {
        #[cfg(panic = "abort")]
        compile_error!(concat!(
            "an FMU built with ",
            $export,
            " must use panic = \"unwind\": its FMI functions catch panics with catch_unwind and turn them into ",
            $fatal,
            ", which does nothing under panic = \"abort\" (a panic would kill the simulation tool). Remove \
             `panic = \"abort\"` from the profile / `-C panic=abort` from RUSTFLAGS."
        ));
    };
}

/// A model without variables, for the ABI crates' tests of their export macros.
#[doc(hidden)]
pub mod null_model {
    use crate::{Model, ModelError, ModelInfo, Values};

    static INFO: ModelInfo = ModelInfo { model_name: "null", model_identifier: "null", ..ModelInfo::DEFAULT };

    #[derive(Clone)]
    pub struct NullModel;

    impl Model for NullModel {
        fn info() -> &'static ModelInfo {
            &INFO
        }
        fn new(_: &Values) -> Self {
            NullModel
        }
        fn initialize(&mut self, _: &mut Values, _: f64, _: Option<f64>) -> Result<(), ModelError> {
            Ok(())
        }
        fn do_step(&mut self, _: &mut Values, _: f64, _: f64) -> Result<(), ModelError> {
            Ok(())
        }
    }
}
