//! [`export_fmi3!`](crate::export_fmi3): the 75 FMI 3.0 C functions for one model.

/// Defines all 75 FMI 3.0 functions (`#[no_mangle] extern "C"`, the header's signatures) for
/// the model type given, each delegating to the generic function of [`glue`](crate::glue).
/// Invoke it once, in the `cdylib` crate of the FMU: `lv_fmi3::export_fmi3!(MyModel);` (not
/// together with `lv_fmi2::export_fmi2!` in the same build: one FMI version per binary).
///
/// It also refuses to compile the FMU crate with `panic = "abort"` (the FMI functions contain
/// panics with `catch_unwind`, which that setting disables).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__core::require_unwind!("lv_fmi3::export_fmi3!", "fmi3Fatal");

        #[allow(non_snake_case)]
        mod __lv_fmi3_exports {
            use super::*;
            use $crate::types::*;

            /// `fmi3GetVersion`: "3.0".
            #[no_mangle]
            pub extern "C" fn fmi3GetVersion() -> *const fmi3Char {
                $crate::glue::get_version()
            }

            $crate::__lv_fmi3_forward! { $model;
            fmi3SetDebugLogging(c: fmi3Instance, loggingOn: fmi3Boolean, nCategories: usize, categories: *const fmi3String)
                -> fmi3Status = set_debug_logging(c, loggingOn, nCategories, categories);
            fmi3InstantiateModelExchange(
                instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String,
                visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: Option<fmi3LogMessageCallback>,
            ) -> fmi3Instance = instantiate_model_exchange(
                instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage);
            fmi3InstantiateCoSimulation(
                instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String,
                visible: fmi3Boolean, loggingOn: fmi3Boolean, eventModeUsed: fmi3Boolean, earlyReturnAllowed: fmi3Boolean,
                requiredIntermediateVariables: *const fmi3ValueReference, nRequiredIntermediateVariables: usize,
                instanceEnvironment: fmi3InstanceEnvironment, logMessage: Option<fmi3LogMessageCallback>,
                intermediateUpdate: Option<fmi3IntermediateUpdateCallback>,
            ) -> fmi3Instance = instantiate_co_simulation(
                instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed,
                requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage,
                intermediateUpdate);
            fmi3InstantiateScheduledExecution(
                instanceName: fmi3String, instantiationToken: fmi3String, resourcePath: fmi3String,
                visible: fmi3Boolean, loggingOn: fmi3Boolean, instanceEnvironment: fmi3InstanceEnvironment,
                logMessage: Option<fmi3LogMessageCallback>, clockUpdate: Option<fmi3ClockUpdateCallback>,
                lockPreemption: Option<fmi3LockPreemptionCallback>, unlockPreemption: Option<fmi3UnlockPreemptionCallback>,
            ) -> fmi3Instance = instantiate_scheduled_execution(
                instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment, logMessage,
                clockUpdate, lockPreemption, unlockPreemption);
            fmi3FreeInstance(c: fmi3Instance) = free_instance(c);
            fmi3EnterInitializationMode(c: fmi3Instance, toleranceDefined: fmi3Boolean, tolerance: fmi3Float64,
                startTime: fmi3Float64, stopTimeDefined: fmi3Boolean, stopTime: fmi3Float64)
                -> fmi3Status = enter_initialization_mode(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
            fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status = exit_initialization_mode(c);
            fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status = enter_event_mode(c);
            fmi3Terminate(c: fmi3Instance) -> fmi3Status = terminate(c);
            fmi3Reset(c: fmi3Instance) -> fmi3Status = reset(c);
            }
            $crate::__lv_fmi3_values! { $model;
                (Float32, fmi3Float32, get_float32, set_float32),
                (Float64, fmi3Float64, get_float64, set_float64),
                (Int8, fmi3Int8, get_int8, set_int8),
                (UInt8, fmi3UInt8, get_uint8, set_uint8),
                (Int16, fmi3Int16, get_int16, set_int16),
                (UInt16, fmi3UInt16, get_uint16, set_uint16),
                (Int32, fmi3Int32, get_int32, set_int32),
                (UInt32, fmi3UInt32, get_uint32, set_uint32),
                (Int64, fmi3Int64, get_int64, set_int64),
                (UInt64, fmi3UInt64, get_uint64, set_uint64),
                (Boolean, fmi3Boolean, get_boolean, set_boolean),
                (String, fmi3String, get_string, set_string),
            }
            $crate::__lv_fmi3_forward! { $model;
            fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, valueSizes: *mut usize,
                values: *mut fmi3Binary, nValues: usize) -> fmi3Status = get_binary(c, vr, nvr, valueSizes, values, nValues);
            fmi3GetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut fmi3Clock)
                -> fmi3Status = get_clock(c, vr, nvr, values);
            fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, valueSizes: *const usize,
                values: *const fmi3Binary, nValues: usize) -> fmi3Status = set_binary(c, vr, nvr, valueSizes, values, nValues);
            fmi3SetClock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const fmi3Clock)
                -> fmi3Status = set_clock(c, vr, nvr, values);
            fmi3GetNumberOfVariableDependencies(c: fmi3Instance, valueReference: fmi3ValueReference, nDependencies: *mut usize)
                -> fmi3Status = get_number_of_variable_dependencies(c, valueReference, nDependencies);
            fmi3GetVariableDependencies(c: fmi3Instance, dependent: fmi3ValueReference, elementIndicesOfDependent: *mut usize,
                independents: *mut fmi3ValueReference, elementIndicesOfIndependents: *mut usize,
                dependencyKinds: *mut fmi3DependencyKind, nDependencies: usize)
                -> fmi3Status = get_variable_dependencies(c, dependent, elementIndicesOfDependent, independents,
                    elementIndicesOfIndependents, dependencyKinds, nDependencies);
            fmi3GetFMUState(c: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status = get_fmu_state(c, FMUState);
            fmi3SetFMUState(c: fmi3Instance, FMUState: fmi3FMUState) -> fmi3Status = set_fmu_state(c, FMUState);
            fmi3FreeFMUState(c: fmi3Instance, FMUState: *mut fmi3FMUState) -> fmi3Status = free_fmu_state(c, FMUState);
            fmi3SerializedFMUStateSize(c: fmi3Instance, FMUState: fmi3FMUState, size: *mut usize)
                -> fmi3Status = serialized_fmu_state_size(c, FMUState, size);
            fmi3SerializeFMUState(c: fmi3Instance, FMUState: fmi3FMUState, serializedState: *mut fmi3Byte, size: usize)
                -> fmi3Status = serialize_fmu_state(c, FMUState, serializedState, size);
            fmi3DeserializeFMUState(c: fmi3Instance, serializedState: *const fmi3Byte, size: usize, FMUState: *mut fmi3FMUState)
                -> fmi3Status = deserialize_fmu_state(c, serializedState, size, FMUState);
            fmi3GetDirectionalDerivative(c: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize,
                knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize,
                sensitivity: *mut fmi3Float64, nSensitivity: usize)
                -> fmi3Status = get_directional_derivative(c, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed,
                    sensitivity, nSensitivity);
            fmi3GetAdjointDerivative(c: fmi3Instance, unknowns: *const fmi3ValueReference, nUnknowns: usize,
                knowns: *const fmi3ValueReference, nKnowns: usize, seed: *const fmi3Float64, nSeed: usize,
                sensitivity: *mut fmi3Float64, nSensitivity: usize)
                -> fmi3Status = get_adjoint_derivative(c, unknowns, nUnknowns, knowns, nKnowns, seed, nSeed,
                    sensitivity, nSensitivity);
            fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status = enter_configuration_mode(c);
            fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status = exit_configuration_mode(c);
            fmi3GetIntervalDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64,
                qualifiers: *mut fmi3IntervalQualifier) -> fmi3Status = get_interval_decimal(c, vr, nvr, intervals, qualifiers);
            fmi3GetIntervalFraction(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier)
                -> fmi3Status = get_interval_fraction(c, vr, nvr, counters, resolutions, qualifiers);
            fmi3GetShiftDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64)
                -> fmi3Status = get_shift_decimal(c, vr, nvr, shifts);
            fmi3GetShiftFraction(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64) -> fmi3Status = get_shift_fraction(c, vr, nvr, counters, resolutions);
            fmi3SetIntervalDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, intervals: *const fmi3Float64)
                -> fmi3Status = set_interval_decimal(c, vr, nvr, intervals);
            fmi3SetIntervalFraction(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64) -> fmi3Status = set_interval_fraction(c, vr, nvr, counters, resolutions);
            fmi3SetShiftDecimal(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64)
                -> fmi3Status = set_shift_decimal(c, vr, nvr, shifts);
            fmi3SetShiftFraction(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64) -> fmi3Status = set_shift_fraction(c, vr, nvr, counters, resolutions);
            fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status = evaluate_discrete_states(c);
            fmi3UpdateDiscreteStates(c: fmi3Instance, discreteStatesNeedUpdate: *mut fmi3Boolean,
                terminateSimulation: *mut fmi3Boolean, nominalsOfContinuousStatesChanged: *mut fmi3Boolean,
                valuesOfContinuousStatesChanged: *mut fmi3Boolean, nextEventTimeDefined: *mut fmi3Boolean,
                nextEventTime: *mut fmi3Float64)
                -> fmi3Status = update_discrete_states(c, discreteStatesNeedUpdate, terminateSimulation,
                    nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime);
            fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status = enter_continuous_time_mode(c);
            fmi3CompletedIntegratorStep(c: fmi3Instance, noSetFMUStatePriorToCurrentPoint: fmi3Boolean,
                enterEventMode: *mut fmi3Boolean, terminateSimulation: *mut fmi3Boolean)
                -> fmi3Status = completed_integrator_step(c, noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation);
            fmi3SetTime(c: fmi3Instance, time: fmi3Float64) -> fmi3Status = set_time(c, time);
            fmi3SetContinuousStates(c: fmi3Instance, continuousStates: *const fmi3Float64, nContinuousStates: usize)
                -> fmi3Status = set_continuous_states(c, continuousStates, nContinuousStates);
            fmi3GetContinuousStateDerivatives(c: fmi3Instance, derivatives: *mut fmi3Float64, nContinuousStates: usize)
                -> fmi3Status = get_continuous_state_derivatives(c, derivatives, nContinuousStates);
            fmi3GetEventIndicators(c: fmi3Instance, eventIndicators: *mut fmi3Float64, nEventIndicators: usize)
                -> fmi3Status = get_event_indicators(c, eventIndicators, nEventIndicators);
            fmi3GetContinuousStates(c: fmi3Instance, continuousStates: *mut fmi3Float64, nContinuousStates: usize)
                -> fmi3Status = get_continuous_states(c, continuousStates, nContinuousStates);
            fmi3GetNominalsOfContinuousStates(c: fmi3Instance, nominals: *mut fmi3Float64, nContinuousStates: usize)
                -> fmi3Status = get_nominals_of_continuous_states(c, nominals, nContinuousStates);
            fmi3GetNumberOfEventIndicators(c: fmi3Instance, nEventIndicators: *mut usize)
                -> fmi3Status = get_number_of_event_indicators(c, nEventIndicators);
            fmi3GetNumberOfContinuousStates(c: fmi3Instance, nContinuousStates: *mut usize)
                -> fmi3Status = get_number_of_continuous_states(c, nContinuousStates);
            fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status = enter_step_mode(c);
            fmi3GetOutputDerivatives(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32,
                values: *mut fmi3Float64, nValues: usize) -> fmi3Status = get_output_derivatives(c, vr, nvr, orders, values, nValues);
            fmi3DoStep(c: fmi3Instance, currentCommunicationPoint: fmi3Float64, communicationStepSize: fmi3Float64,
                noSetFMUStatePriorToCurrentPoint: fmi3Boolean, eventHandlingNeeded: *mut fmi3Boolean,
                terminateSimulation: *mut fmi3Boolean, earlyReturn: *mut fmi3Boolean, lastSuccessfulTime: *mut fmi3Float64)
                -> fmi3Status = do_step(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint,
                    eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime);
            fmi3ActivateModelPartition(c: fmi3Instance, clockReference: fmi3ValueReference, activationTime: fmi3Float64)
                -> fmi3Status = activate_model_partition(c, clockReference, activationTime);
            }
        }
        pub use __lv_fmi3_exports::*;
    };
}

/// Implementation detail of [`export_fmi3!`](crate::export_fmi3): for each
/// `name(args) -> ret = glue_fn(pass);` line, one `#[no_mangle] pub unsafe extern "C" fn name`
/// forwarding its arguments unchanged to `lv_fmi3::glue::glue_fn::<Model>`.
#[doc(hidden)]
#[macro_export]
macro_rules! __lv_fmi3_forward {
    ($model:ty; $( $name:ident ( $($arg:ident : $ty:ty),* $(,)? ) $(-> $ret:ty)? = $glue:ident ( $($pass:expr),* $(,)? ); )*) => {
        $(
            #[doc = concat!("`", stringify!($name), "` (FMI 3.0), forwarded to `lv_fmi3::glue::", stringify!($glue), "`.")]
            #[doc = ""]
            #[doc = "# Safety"]
            #[doc = "The FMI 3.0 caller contract for the arguments (`lv_fmi3::glue`, module docs, \"Safety\")."]
            #[no_mangle]
            pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
                // SAFETY: the importer must meet the FMI 3.0 contract for these arguments
                // (# Safety above), which is exactly the contract of the glue function they are
                // passed to unchanged. For `c` ("an instance of this `M`"): this binary exports
                // one model only, so every instance it hands out was made for this `M`.
                unsafe { $crate::glue::$glue::<$model>($($pass),*) }
            }
        )*
    };
}

/// Implementation detail of [`export_fmi3!`](crate::export_fmi3): the getter and setter of each
/// `(TypeName, cType, get_fn, set_fn)` with the common signature `(instance, valueReferences,
/// nValueReferences, values, nValues)`.
#[doc(hidden)]
#[macro_export]
macro_rules! __lv_fmi3_values {
    ($model:ty; $( ($t:ident, $cty:ty, $get:ident, $set:ident) ),* $(,)?) => {
        $crate::pastey::paste! {
            $crate::__lv_fmi3_forward! { $model;
                $(
                [<fmi3Get $t>](c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *mut $cty, nValues: usize)
                    -> fmi3Status = $get(c, vr, nvr, values, nValues);
                )*
                $(
                [<fmi3Set $t>](c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize, values: *const $cty, nValues: usize)
                    -> fmi3Status = $set(c, vr, nvr, values, nValues);
                )*
            }
        }
    };
}
