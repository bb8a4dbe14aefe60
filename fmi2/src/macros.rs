//! [`export_fmi2!`](crate::export_fmi2): the 44 FMI 2.0 C functions for one model.

/// Defines all 44 FMI 2.0 functions (`#[no_mangle] extern "C"`, official signatures) for the
/// model type given, each delegating to the generic function of [`glue`](crate::glue). Invoke
/// it once, in the `cdylib` crate of the FMU: `lv_fmi2::export_fmi2!(MyModel);`.
///
/// It also refuses to compile the FMU crate with `panic = "abort"` (the FMI functions contain
/// panics with `catch_unwind`, which that setting disables).
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        // The profile of the FMU crate decides the panic strategy of the whole binary, so the
        // check of lv-fmu-core itself (panic.rs) is repeated where the cdylib is compiled.
        $crate::__core::require_unwind!("lv_fmi2::export_fmi2!", "fmi2Fatal");

        #[allow(non_snake_case)]
        mod __lv_fmi2_exports {
            use super::*;
            use $crate::types::*;

            // ---- the two functions without pointer arguments (safe) ------------------------
            /// `fmi2GetTypesPlatform`: "default".
            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const fmi2Char {
                $crate::glue::get_types_platform()
            }
            /// `fmi2GetVersion`: "2.0".
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const fmi2Char {
                $crate::glue::get_version()
            }

            $crate::__lv_fmi2_forward! { $model;
            // ---- common functions -------------------------------------------------------
            fmi2SetDebugLogging(
                c: fmi2Component,
                loggingOn: fmi2Boolean,
                nCategories: usize,
                categories: *const fmi2String,
            ) -> fmi2Status = set_debug_logging(c, loggingOn, nCategories, categories);
            fmi2Instantiate(
                instanceName: fmi2String,
                fmuType: fmi2Type,
                fmuGUID: fmi2String,
                fmuResourceLocation: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                loggingOn: fmi2Boolean,
            ) -> fmi2Component = instantiate(
                instanceName,
                fmuType,
                fmuGUID,
                fmuResourceLocation,
                functions,
                visible,
                loggingOn
            );
            fmi2FreeInstance(c: fmi2Component) = free_instance(c);
            fmi2SetupExperiment(
                c: fmi2Component,
                toleranceDefined: fmi2Boolean,
                tolerance: fmi2Real,
                startTime: fmi2Real,
                stopTimeDefined: fmi2Boolean,
                stopTime: fmi2Real,
            ) -> fmi2Status = setup_experiment(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
            fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status = enter_initialization_mode(c);
            fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status = exit_initialization_mode(c);
            fmi2Terminate(c: fmi2Component) -> fmi2Status = terminate(c);
            fmi2Reset(c: fmi2Component) -> fmi2Status = reset(c);
            fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Real)
                -> fmi2Status = get_real(c, vr, nvr, value);
            fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Integer)
                -> fmi2Status = get_integer(c, vr, nvr, value);
            fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2Boolean)
                -> fmi2Status = get_boolean(c, vr, nvr, value);
            fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *mut fmi2String)
                -> fmi2Status = get_string(c, vr, nvr, value);
            fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Real)
                -> fmi2Status = set_real(c, vr, nvr, value);
            fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Integer)
                -> fmi2Status = set_integer(c, vr, nvr, value);
            fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2Boolean)
                -> fmi2Status = set_boolean(c, vr, nvr, value);
            fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, nvr: usize, value: *const fmi2String)
                -> fmi2Status = set_string(c, vr, nvr, value);
            fmi2GetFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status = get_fmu_state(c, FMUstate);
            fmi2SetFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate) -> fmi2Status = set_fmu_state(c, FMUstate);
            fmi2FreeFMUstate(c: fmi2Component, FMUstate: *mut fmi2FMUstate) -> fmi2Status = free_fmu_state(c, FMUstate);
            fmi2SerializedFMUstateSize(c: fmi2Component, FMUstate: fmi2FMUstate, size: *mut usize)
                -> fmi2Status = serialized_fmu_state_size(c, FMUstate, size);
            fmi2SerializeFMUstate(c: fmi2Component, FMUstate: fmi2FMUstate, serializedState: *mut fmi2Byte, size: usize)
                -> fmi2Status = serialize_fmu_state(c, FMUstate, serializedState, size);
            fmi2DeSerializeFMUstate(
                c: fmi2Component,
                serializedState: *const fmi2Byte,
                size: usize,
                FMUstate: *mut fmi2FMUstate,
            ) -> fmi2Status = de_serialize_fmu_state(c, serializedState, size, FMUstate);
            fmi2GetDirectionalDerivative(
                c: fmi2Component,
                vUnknown_ref: *const fmi2ValueReference,
                nUnknown: usize,
                vKnown_ref: *const fmi2ValueReference,
                nKnown: usize,
                dvKnown: *const fmi2Real,
                dvUnknown: *mut fmi2Real,
            ) -> fmi2Status = get_directional_derivative(c, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown);

            // ---- Model Exchange ------------------------------------------------------------
            fmi2EnterEventMode(c: fmi2Component) -> fmi2Status = enter_event_mode(c);
            fmi2NewDiscreteStates(c: fmi2Component, fmi2eventInfo: *mut fmi2EventInfo)
                -> fmi2Status = new_discrete_states(c, fmi2eventInfo);
            fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status = enter_continuous_time_mode(c);
            fmi2CompletedIntegratorStep(
                c: fmi2Component,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
                enterEventMode: *mut fmi2Boolean,
                terminateSimulation: *mut fmi2Boolean,
            ) -> fmi2Status = completed_integrator_step(c, noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation);
            fmi2SetTime(c: fmi2Component, time: fmi2Real) -> fmi2Status = set_time(c, time);
            fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, nx: usize)
                -> fmi2Status = set_continuous_states(c, x, nx);
            fmi2GetDerivatives(c: fmi2Component, derivatives: *mut fmi2Real, nx: usize)
                -> fmi2Status = get_derivatives(c, derivatives, nx);
            fmi2GetEventIndicators(c: fmi2Component, eventIndicators: *mut fmi2Real, ni: usize)
                -> fmi2Status = get_event_indicators(c, eventIndicators, ni);
            fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, nx: usize)
                -> fmi2Status = get_continuous_states(c, x, nx);
            fmi2GetNominalsOfContinuousStates(c: fmi2Component, x_nominal: *mut fmi2Real, nx: usize)
                -> fmi2Status = get_nominals_of_continuous_states(c, x_nominal, nx);

            // ---- Co-Simulation -----------------------------------------------------------
            fmi2SetRealInputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *const fmi2Real,
            ) -> fmi2Status = set_real_input_derivatives(c, vr, nvr, order, value);
            fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                order: *const fmi2Integer,
                value: *mut fmi2Real,
            ) -> fmi2Status = get_real_output_derivatives(c, vr, nvr, order, value);
            fmi2DoStep(
                c: fmi2Component,
                currentCommunicationPoint: fmi2Real,
                communicationStepSize: fmi2Real,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
            ) -> fmi2Status = do_step(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint);
            fmi2CancelStep(c: fmi2Component) -> fmi2Status = cancel_step(c);
            fmi2GetStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status = get_status(c, s, value);
            fmi2GetRealStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Real)
                -> fmi2Status = get_real_status(c, s, value);
            fmi2GetIntegerStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Integer)
                -> fmi2Status = get_integer_status(c, s, value);
            fmi2GetBooleanStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2Boolean)
                -> fmi2Status = get_boolean_status(c, s, value);
            fmi2GetStringStatus(c: fmi2Component, s: fmi2StatusKind, value: *mut fmi2String)
                -> fmi2Status = get_string_status(c, s, value);
            }
        }
        pub use __lv_fmi2_exports::*;
    };
}

/// Implementation detail of [`export_fmi2!`](crate::export_fmi2): for each
/// `name(args) -> ret = glue_fn(pass);` line, one `#[no_mangle] pub unsafe extern "C" fn name`
/// that forwards its arguments unchanged to `lv_fmi2::glue::glue_fn::<Model>`.
#[doc(hidden)]
#[macro_export]
macro_rules! __lv_fmi2_forward {
    ($model:ty; $( $name:ident ( $($arg:ident : $ty:ty),* $(,)? ) $(-> $ret:ty)? = $glue:ident ( $($pass:expr),* $(,)? ); )*) => {
        $(
            #[doc = concat!("`", stringify!($name), "` (FMI 2.0), forwarded to `lv_fmi2::glue::", stringify!($glue), "`.")]
            #[doc = ""]
            #[doc = "# Safety"]
            #[doc = "The FMI 2.0 caller contract for the arguments (`lv_fmi2::glue`, module docs, \"Safety\")."]
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: this function's caller (the importer) must meet the FMI 2.0 contract for
                // these arguments (# Safety above), which is exactly the contract of the glue
                // function it forwards to, with the arguments passed on unchanged. For `c` that
                // contract says "a component of this `M`": this binary exports one model only, so
                // every component it hands out was made by `instantiate::<M>` for this `M`.
                unsafe { $crate::glue::$glue::<$model>($($pass),*) }
            }
        )*
    };
}

/// Expands [`export_fmi2!`](crate::export_fmi2) inside this crate: clippy does not lint code
/// expanded from another crate's macro (the FMU crates), so this is where
/// `clippy::undocumented_unsafe_blocks` and `clippy::missing_safety_doc` check the macro body.
#[cfg(test)]
mod tests {
    use crate::types::{fmi2Status, fmi2Type};
    use lv_fmu_core::abi::null_model::NullModel;
    use std::ptr::{null, null_mut};

    crate::export_fmi2!(NullModel);

    #[test]
    fn exported_functions_forward_to_the_glue() {
        // SAFETY: fmi2GetVersion returns a pointer to a static NUL-terminated string.
        assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) }, c"2.0");
        // SAFETY: NULL strings and NULL callbacks are allowed by the contract (and refused).
        let c = unsafe { fmi2Instantiate(null(), fmi2Type::fmi2CoSimulation, null(), null(), null(), 0, 0) };
        assert!(c.is_null());
        // SAFETY: a NULL component is allowed by the contract (and refused).
        assert_eq!(unsafe { fmi2DoStep(null_mut(), 0.0, 1.0, 0) }, fmi2Status::fmi2Error);
    }
}
