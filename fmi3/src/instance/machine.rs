//! The FMI 3.0 state machine (standard section 2.3; Co-Simulation 4.2, Model Exchange 3.2): the
//! states, the allowed-state mask of each function, and which setter rule applies in which state.
//! Each mask is the list of "Allowed Function Calls" of FMI 3.0.2 for the function, state by
//! state; an fmi3Error in the super state FMU State Settable enters terminated (section 2.3.1,
//! done once for every function by [`with_instance`](super::with_instance)).
//! An instance is Co-Simulation or Model Exchange (lv-fmu-core's [`Interface`]); each mask holds the
//! state bits plus the bits of the interfaces the function belongs to ([`CS`](lv_fmu_core::abi::masks::CS),
//! [`ME`](lv_fmu_core::abi::masks::ME)). Scheduled Execution is not supported, so its states (and
//! configuration/reconfiguration, intermediate update, clock activation: no structural
//! parameters, no intermediate updates, no clocks) are never entered, but they exist so that the
//! masks say what the standard says.

use lv_fmu_core::abi::AbiState;
use lv_fmu_core::fmu_state::SnapshotState;
use lv_fmu_core::settable::SetPhase;
use lv_fmu_core::{FmiVersion, Interface};

/// The FMI 3.0 states. The numbering is the serialized FMU-state format's (FMI 3.0 blobs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Instantiated,
    ConfigurationMode,
    InitializationMode,
    EventMode,
    /// Co-Simulation.
    StepMode,
    /// Model Exchange.
    ContinuousTimeMode,
    ReconfigurationMode,
    ClockActivationMode,
    IntermediateUpdateMode,
    Terminated,
    /// Not a state of FMI 3.0.2 (an fmi3Error enters terminated) and never entered; the variant
    /// keeps the FMU-state numbering, and a blob labelled error (written by lv-fmi3 before it
    /// followed section 2.3.1) is restored as terminated.
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 12] = [
        State::Instantiated,
        State::ConfigurationMode,
        State::InitializationMode,
        State::EventMode,
        State::StepMode,
        State::ContinuousTimeMode,
        State::ReconfigurationMode,
        State::ClockActivationMode,
        State::IntermediateUpdateMode,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    /// The states an instance of `interface` can actually enter (with this FMU: no
    /// configuration, clocks or intermediate updates; never error).
    pub fn reachable(interface: Interface) -> impl Iterator<Item = State> {
        Self::ALL.into_iter().filter(move |s| match s {
            State::StepMode => interface == Interface::CoSimulation,
            State::ContinuousTimeMode => interface == Interface::ModelExchange,
            State::ConfigurationMode
            | State::ReconfigurationMode
            | State::ClockActivationMode
            | State::IntermediateUpdateMode
            | State::Error => false,
            _ => true,
        })
    }

    pub const fn bit(self) -> u32 {
        1 << (self as u32)
    }

    pub const fn name(self) -> &'static str {
        match self {
            State::Instantiated => "instantiated",
            State::ConfigurationMode => "configurationMode",
            State::InitializationMode => "initializationMode",
            State::EventMode => "eventMode",
            State::StepMode => "stepMode",
            State::ContinuousTimeMode => "continuousTimeMode",
            State::ReconfigurationMode => "reconfigurationMode",
            State::ClockActivationMode => "clockActivationMode",
            State::IntermediateUpdateMode => "intermediateUpdateMode",
            State::Terminated => "terminated",
            State::Error => "error",
            State::Fatal => "fatal",
        }
    }

    /// The setter rule of this state (FMI 2.0's rules for the corresponding states: stepMode
    /// and eventMode as stepComplete, continuousTimeMode continuous inputs only).
    pub const fn set_phase(self) -> SetPhase {
        match self {
            State::Instantiated => SetPhase::Instantiated,
            State::InitializationMode => SetPhase::Initialization,
            State::EventMode | State::StepMode => SetPhase::Running,
            State::ContinuousTimeMode => SetPhase::ContinuousTime,
            _ => SetPhase::Nothing,
        }
    }

    /// States after initialization in which outputs follow the inputs (getters recompute them).
    pub const fn running(self) -> bool {
        matches!(self, State::EventMode | State::StepMode | State::ContinuousTimeMode)
    }
}

impl AbiState for State {
    const INSTANTIATED: Self = State::Instantiated;
    const INITIALIZATION_MODE: Self = State::InitializationMode;
    const CONTINUOUS_TIME_MODE: Self = State::ContinuousTimeMode;
    const TERMINATED: Self = State::Terminated;
    const FATAL: Self = State::Fatal;
    const ALL: &'static [Self] = &State::ALL;
    fn bit(self) -> u32 {
        State::bit(self)
    }
    fn running(self) -> bool {
        State::running(self)
    }
    fn set_phase(self) -> SetPhase {
        State::set_phase(self)
    }
}

impl SnapshotState for State {
    const VERSION: FmiVersion = FmiVersion::Fmi3;
    const MAGIC: u64 = 0x4c56_464d_5533_5354; // "LVFMU3ST"
    fn to_u8(self) -> u8 {
        self as u8
    }
    fn from_u8(x: u8) -> Option<Self> {
        match Self::ALL.into_iter().find(|s| *s as u8 == x)? {
            // Blobs of the earlier error state: FMI 3.0.2 calls that state terminated.
            State::Error => Some(State::Terminated),
            s => Some(s),
        }
    }
    fn name(self) -> &'static str {
        State::name(self)
    }
    fn restorable(self, interface: Interface) -> bool {
        self != State::Fatal && State::reachable(interface).any(|s| s == self)
    }
}

/// Allowed-state masks, one per FMI 3.0 function with an instance, as bit sets of
/// [`State::bit`] plus the interface bits: the states whose "Allowed Function Calls" list the
/// function in FMI 3.0.2 (section 2.3 for the common states, 3.2 for continuous-time mode, 4.2
/// for step mode; the super state FMU State Settable for the functions it lists). Where a
/// function is allowed but not provided by these FMUs, the function refuses it, naming why.
pub mod masks {
    use super::State as S;
    use lv_fmu_core::abi::masks::{BOTH, CS, ME};

    const fn b(s: S) -> u32 {
        s.bit()
    }
    const ALL_STATES: u32 = (1 << 12) - 1;
    /// The super state FMU State Settable: every state but fatal (section 2.3.1).
    const SETTABLE: u32 = ALL_STATES & !b(S::Fatal);
    /// Every state, fatal included (FreeInstance: memory is never leaked).
    pub const FREE_INSTANCE: u32 = BOTH | ALL_STATES;
    // Section 2.3.1: the functions of the super state FMU State Settable.
    pub const SET_DEBUG_LOGGING: u32 = BOTH | SETTABLE;
    pub const RESET: u32 = BOTH | SETTABLE;
    pub const FMU_STATE: u32 = BOTH | SETTABLE;
    /// Section 2.2.10 describes them without a state restriction.
    pub const VARIABLE_DEPENDENCIES: u32 = BOTH | SETTABLE;
    pub const ENTER_INITIALIZATION_MODE: u32 = BOTH | b(S::Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = BOTH | b(S::InitializationMode);
    /// ME from continuousTimeMode; CS from stepMode (only with eventModeUsed, checked by the
    /// function).
    pub const ENTER_EVENT_MODE: u32 = BOTH | b(S::ContinuousTimeMode) | b(S::StepMode);
    /// The super state Initialized (section 2.3.4) and, in Scheduled Execution, its states.
    pub const TERMINATE: u32 = BOTH
        | b(S::EventMode)
        | b(S::StepMode)
        | b(S::ContinuousTimeMode)
        | b(S::ClockActivationMode)
        | b(S::ReconfigurationMode);
    const RUNNING: u32 = b(S::EventMode) | b(S::StepMode) | b(S::ContinuousTimeMode);
    /// fmi3Get{VariableType}: initialization mode, the running states, terminated.
    pub const GET: u32 = BOTH
        | b(S::InitializationMode)
        | b(S::ConfigurationMode)
        | b(S::ReconfigurationMode)
        | RUNNING
        | b(S::ClockActivationMode)
        | b(S::IntermediateUpdateMode)
        | b(S::Terminated);
    /// fmi3Set{VariableType}: from instantiated to the running states, not in terminated.
    pub const SET: u32 = BOTH
        | b(S::Instantiated)
        | b(S::ConfigurationMode)
        | b(S::ReconfigurationMode)
        | b(S::InitializationMode)
        | RUNNING
        | b(S::ClockActivationMode)
        | b(S::IntermediateUpdateMode);
    pub const GET_CLOCK: u32 = BOTH | b(S::EventMode) | b(S::ClockActivationMode);
    pub const SET_CLOCK: u32 = GET_CLOCK;
    pub const GET_INTERVAL: u32 = BOTH | b(S::InitializationMode) | b(S::EventMode) | b(S::ClockActivationMode);
    /// FMI 3.0 section 2.3.3 lists the shift getters and the interval and shift setters in
    /// initialization mode only (event mode lists fmi3GetInterval* alone).
    pub const GET_SHIFT: u32 = BOTH | b(S::InitializationMode) | b(S::ClockActivationMode);
    pub const SET_INTERVAL: u32 = BOTH | b(S::InitializationMode) | b(S::ClockActivationMode);
    pub const SET_SHIFT: u32 = BOTH | b(S::InitializationMode);
    /// Initialization mode, event mode, step mode, continuous-time mode, terminated (the
    /// function refuses initialization mode: the partials with respect to parameters and start
    /// values are not provided).
    pub const DERIVATIVE: u32 = BOTH | b(S::InitializationMode) | RUNNING | b(S::Terminated);
    pub const ENTER_CONFIGURATION_MODE: u32 =
        BOTH | b(S::Instantiated) | b(S::StepMode) | b(S::EventMode) | b(S::ClockActivationMode);
    pub const EXIT_CONFIGURATION_MODE: u32 = BOTH | b(S::ConfigurationMode) | b(S::ReconfigurationMode);
    /// FMI 3.0 section 2.3.5 (Event Mode) is the only state listing fmi3EvaluateDiscreteStates.
    pub const EVALUATE_DISCRETE_STATES: u32 = BOTH | b(S::EventMode);
    pub const UPDATE_DISCRETE_STATES: u32 = BOTH | b(S::EventMode);
    // Model Exchange.
    pub const ENTER_CONTINUOUS_TIME_MODE: u32 = ME | b(S::EventMode);
    // Section 3.2.1 (continuous-time mode) lists these three; event mode does not.
    pub const COMPLETED_INTEGRATOR_STEP: u32 = ME | b(S::ContinuousTimeMode);
    pub const SET_TIME: u32 = ME | b(S::ContinuousTimeMode);
    pub const SET_CONTINUOUS_STATES: u32 = ME | b(S::ContinuousTimeMode);
    /// Initialization mode, event mode, continuous-time mode and terminated list the
    /// derivatives, the event indicators, the states (and, through the super state Initialized,
    /// the nominals).
    pub const GET_DERIVATIVES: u32 =
        ME | b(S::InitializationMode) | b(S::EventMode) | b(S::ContinuousTimeMode) | b(S::Terminated);
    pub const GET_EVENT_INDICATORS: u32 = GET_DERIVATIVES;
    pub const GET_CONTINUOUS_STATES: u32 = GET_DERIVATIVES;
    pub const GET_NOMINALS: u32 = GET_DERIVATIVES;
    /// Instantiated (section 2.3.2) and event mode (2.3.5) list them.
    pub const GET_NUMBER_OF: u32 = ME | b(S::Instantiated) | b(S::EventMode);
    // Co-Simulation.
    pub const ENTER_STEP_MODE: u32 = CS | b(S::EventMode);
    pub const GET_OUTPUT_DERIVATIVES: u32 = CS | b(S::StepMode) | b(S::Terminated);
    pub const DO_STEP: u32 = CS | b(S::StepMode);
    /// Scheduled Execution only: never an instance of this FMU, refused by the function in every
    /// state.
    pub const ACTIVATE_MODEL_PARTITION: u32 = BOTH | ALL_STATES;

    /// The mask of each FMI 3.0 function with an instance, by name (`None` for fmi3GetVersion
    /// and the three Instantiate functions).
    pub fn of(function: &str) -> Option<u32> {
        let f = function.strip_prefix("fmi3")?;
        Some(match f {
            "GetVersion" => return None,
            "SetDebugLogging" => SET_DEBUG_LOGGING,
            "FreeInstance" => FREE_INSTANCE,
            "EnterInitializationMode" => ENTER_INITIALIZATION_MODE,
            "ExitInitializationMode" => EXIT_INITIALIZATION_MODE,
            "EnterEventMode" => ENTER_EVENT_MODE,
            "Terminate" => TERMINATE,
            "Reset" => RESET,
            "GetClock" => GET_CLOCK,
            "SetClock" => SET_CLOCK,
            "GetNumberOfVariableDependencies" | "GetVariableDependencies" => VARIABLE_DEPENDENCIES,
            "GetFMUState"
            | "SetFMUState"
            | "FreeFMUState"
            | "SerializedFMUStateSize"
            | "SerializeFMUState"
            | "DeserializeFMUState" => FMU_STATE,
            "GetDirectionalDerivative" | "GetAdjointDerivative" => DERIVATIVE,
            "EnterConfigurationMode" => ENTER_CONFIGURATION_MODE,
            "ExitConfigurationMode" => EXIT_CONFIGURATION_MODE,
            "GetIntervalDecimal" | "GetIntervalFraction" => GET_INTERVAL,
            "GetShiftDecimal" | "GetShiftFraction" => GET_SHIFT,
            "SetIntervalDecimal" | "SetIntervalFraction" => SET_INTERVAL,
            "SetShiftDecimal" | "SetShiftFraction" => SET_SHIFT,
            "EvaluateDiscreteStates" => EVALUATE_DISCRETE_STATES,
            "UpdateDiscreteStates" => UPDATE_DISCRETE_STATES,
            "EnterContinuousTimeMode" => ENTER_CONTINUOUS_TIME_MODE,
            "CompletedIntegratorStep" => COMPLETED_INTEGRATOR_STEP,
            "SetTime" => SET_TIME,
            "SetContinuousStates" => SET_CONTINUOUS_STATES,
            "GetContinuousStateDerivatives" => GET_DERIVATIVES,
            "GetEventIndicators" => GET_EVENT_INDICATORS,
            "GetContinuousStates" => GET_CONTINUOUS_STATES,
            "GetNominalsOfContinuousStates" => GET_NOMINALS,
            "GetNumberOfEventIndicators" | "GetNumberOfContinuousStates" => GET_NUMBER_OF,
            "EnterStepMode" => ENTER_STEP_MODE,
            "GetOutputDerivatives" => GET_OUTPUT_DERIVATIVES,
            "DoStep" => DO_STEP,
            "ActivateModelPartition" => ACTIVATE_MODEL_PARTITION,
            g if g.starts_with("Get") => GET,
            s if s.starts_with("Set") => SET,
            _ => return None,
        })
    }
}
