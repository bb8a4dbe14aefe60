//! The FMI 2.0 state machines of Co-Simulation (section 4.2.4) and Model Exchange (section
//! 3.2.3): the states, the allowed-state mask of each function, and which variables fmi2SetXXX
//! may set in which state. An instance is one or the other (its [`Interface`]); both share
//! instantiated, initializationMode, terminated, error and fatal, so each function has one mask
//! over all states plus the interfaces it belongs to ([`CS`](lv_fmu_core::abi::masks::CS), [`ME`](lv_fmu_core::abi::masks::ME)).

use lv_fmu_core::abi::AbiState;
use lv_fmu_core::settable::SetPhase;
use lv_fmu_core::Interface;

/// The FMI 2.0 states: Co-Simulation (section 4.2.4) and Model Exchange (section 3.2.3, the
/// last two); the numbering of the first nine is the serialized FMU-state format's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MachineState {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    /// Model Exchange: after fmi2ExitInitializationMode and fmi2EnterEventMode.
    EventMode,
    /// Model Exchange: after fmi2EnterContinuousTimeMode.
    ContinuousTimeMode,
}

impl MachineState {
    pub const ALL: [MachineState; 11] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepInProgress,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
        MachineState::EventMode,
        MachineState::ContinuousTimeMode,
    ];

    /// The states an instance of `interface` can be in.
    pub fn of(interface: Interface) -> impl Iterator<Item = MachineState> {
        Self::ALL.into_iter().filter(move |s| match s {
            MachineState::StepComplete
            | MachineState::StepInProgress
            | MachineState::StepFailed
            | MachineState::StepCanceled => interface == Interface::CoSimulation,
            MachineState::EventMode | MachineState::ContinuousTimeMode => interface == Interface::ModelExchange,
            _ => true,
        })
    }

    pub const fn bit(self) -> u32 {
        1 << (self as u32)
    }

    pub const fn name(self) -> &'static str {
        match self {
            MachineState::Instantiated => "instantiated",
            MachineState::InitializationMode => "initializationMode",
            MachineState::StepComplete => "stepComplete",
            MachineState::StepInProgress => "stepInProgress",
            MachineState::StepFailed => "stepFailed",
            MachineState::StepCanceled => "stepCanceled",
            MachineState::Terminated => "terminated",
            MachineState::Error => "error",
            MachineState::Fatal => "fatal",
            MachineState::EventMode => "eventMode",
            MachineState::ContinuousTimeMode => "continuousTimeMode",
        }
    }

    pub(crate) fn to_u8(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_u8(x: u8) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.to_u8() == x)
    }
}

/// Allowed-state masks, one per FMI function (after the standard's tables, sections 3.2.3 and
/// 4.2.4, and the Reference-FMUs), as bit sets of [`MachineState::bit`], plus the interface
/// bits [`CS`](lv_fmu_core::abi::masks::CS) / [`ME`](lv_fmu_core::abi::masks::ME) of the interfaces the function belongs to.
pub mod masks {
    use super::MachineState as S;
    use lv_fmu_core::abi::masks::{BOTH, CS, ME};

    const fn b(s: S) -> u32 {
        s.bit()
    }
    pub const NONE: u32 = 0;
    const ME_RUNNING: u32 = b(S::EventMode) | b(S::ContinuousTimeMode);
    pub const SET_DEBUG_LOGGING: u32 = BOTH
        | b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepInProgress)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error)
        | ME_RUNNING;
    /// FreeInstance is accepted in every state, fatal included, so memory is never leaked.
    pub const FREE_INSTANCE: u32 = SET_DEBUG_LOGGING | b(S::Fatal);
    pub const SETUP_EXPERIMENT: u32 = BOTH | b(S::Instantiated);
    pub const ENTER_INITIALIZATION_MODE: u32 = BOTH | b(S::Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = BOTH | b(S::InitializationMode);
    pub const TERMINATE: u32 = BOTH | b(S::StepComplete) | b(S::StepFailed) | ME_RUNNING;
    pub const RESET: u32 = BOTH
        | b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error)
        | ME_RUNNING;
    pub const GET: u32 = BOTH
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error)
        | ME_RUNNING;
    pub const SET_REAL: u32 = BOTH | b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete) | ME_RUNNING;
    pub const SET_OTHER: u32 = SET_REAL;
    pub const FMU_STATE: u32 = RESET;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = CS | b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete);
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        CS | b(S::StepComplete) | b(S::StepFailed) | b(S::StepCanceled) | b(S::Terminated) | b(S::Error);
    pub const DO_STEP: u32 = CS | b(S::StepComplete);
    pub const CANCEL_STEP: u32 = CS | b(S::StepInProgress);
    pub const GET_STATUS: u32 = CS | b(S::StepComplete) | b(S::StepInProgress) | b(S::StepFailed) | b(S::Terminated);
    // Model Exchange (section 3.2.3).
    pub const ENTER_EVENT_MODE: u32 = ME | ME_RUNNING;
    pub const NEW_DISCRETE_STATES: u32 = ME | b(S::EventMode);
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = ME | b(S::EventMode);
    pub const COMPLETED_INTEGRATOR_STEP: u32 = ME | b(S::ContinuousTimeMode);
    pub const SET_TIME: u32 = ME | ME_RUNNING;
    pub const SET_CONTINUOUS_STATES: u32 = ME | b(S::ContinuousTimeMode);
    pub const GET_EVENT_INDICATORS: u32 = ME | b(S::InitializationMode) | ME_RUNNING | b(S::Terminated) | b(S::Error);
    pub const GET_CONTINUOUS_STATES: u32 = GET_EVENT_INDICATORS;
    pub const GET_DERIVATIVES: u32 = ME | ME_RUNNING | b(S::Terminated) | b(S::Error);
    pub const GET_NOMINALS_OF_CONTINUOUS_STATES: u32 =
        ME | b(S::Instantiated) | ME_RUNNING | b(S::Terminated) | b(S::Error);

    /// The mask of each FMI function with an instance, by name (`None` for the three without:
    /// fmi2GetTypesPlatform, fmi2GetVersion, fmi2Instantiate).
    pub fn of(function: &str) -> Option<u32> {
        Some(match function {
            "fmi2SetDebugLogging" => SET_DEBUG_LOGGING,
            "fmi2FreeInstance" => FREE_INSTANCE,
            "fmi2SetupExperiment" => SETUP_EXPERIMENT,
            "fmi2EnterInitializationMode" => ENTER_INITIALIZATION_MODE,
            "fmi2ExitInitializationMode" => EXIT_INITIALIZATION_MODE,
            "fmi2Terminate" => TERMINATE,
            "fmi2Reset" => RESET,
            "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => GET,
            "fmi2SetReal" => SET_REAL,
            "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => SET_OTHER,
            "fmi2GetFMUstate"
            | "fmi2SetFMUstate"
            | "fmi2FreeFMUstate"
            | "fmi2SerializedFMUstateSize"
            | "fmi2SerializeFMUstate"
            | "fmi2DeSerializeFMUstate" => FMU_STATE,
            "fmi2GetDirectionalDerivative" => GET_DIRECTIONAL_DERIVATIVE,
            "fmi2SetRealInputDerivatives" => SET_REAL_INPUT_DERIVATIVES,
            "fmi2GetRealOutputDerivatives" => GET_REAL_OUTPUT_DERIVATIVES,
            "fmi2DoStep" => DO_STEP,
            "fmi2CancelStep" => CANCEL_STEP,
            "fmi2GetStatus"
            | "fmi2GetRealStatus"
            | "fmi2GetIntegerStatus"
            | "fmi2GetBooleanStatus"
            | "fmi2GetStringStatus" => GET_STATUS,
            "fmi2EnterEventMode" => ENTER_EVENT_MODE,
            "fmi2NewDiscreteStates" => NEW_DISCRETE_STATES,
            "fmi2EnterContinuousTimeMode" => ENTER_CONTINUOUS_TIME_MODE,
            "fmi2CompletedIntegratorStep" => COMPLETED_INTEGRATOR_STEP,
            "fmi2SetTime" => SET_TIME,
            "fmi2SetContinuousStates" => SET_CONTINUOUS_STATES,
            "fmi2GetDerivatives" => GET_DERIVATIVES,
            "fmi2GetEventIndicators" => GET_EVENT_INDICATORS,
            "fmi2GetContinuousStates" => GET_CONTINUOUS_STATES,
            "fmi2GetNominalsOfContinuousStates" => GET_NOMINALS_OF_CONTINUOUS_STATES,
            _ => return None,
        })
    }
}

impl MachineState {
    /// The setter rule of this state.
    pub const fn set_phase(self) -> SetPhase {
        match self {
            MachineState::Instantiated => SetPhase::Instantiated,
            MachineState::InitializationMode => SetPhase::Initialization,
            MachineState::StepComplete | MachineState::EventMode => SetPhase::Running,
            MachineState::ContinuousTimeMode => SetPhase::ContinuousTime,
            _ => SetPhase::Nothing,
        }
    }
}

impl AbiState for MachineState {
    const INSTANTIATED: Self = MachineState::Instantiated;
    const INITIALIZATION_MODE: Self = MachineState::InitializationMode;
    const CONTINUOUS_TIME_MODE: Self = MachineState::ContinuousTimeMode;
    const TERMINATED: Self = MachineState::Terminated;
    const FATAL: Self = MachineState::Fatal;
    const ALL: &'static [Self] = &MachineState::ALL;
    fn bit(self) -> u32 {
        MachineState::bit(self)
    }
    fn running(self) -> bool {
        matches!(self, MachineState::StepComplete | MachineState::EventMode | MachineState::ContinuousTimeMode)
    }
    fn set_phase(self) -> SetPhase {
        MachineState::set_phase(self)
    }
}
