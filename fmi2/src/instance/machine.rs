//! The FMI 2.0 Co-Simulation state machine: the states, the allowed-state mask of each function,
//! and which variables fmi2SetXXX may set in which state.

use lv_model_description::{Causality, Initial, VarDef, Variability};

/// The FMI 2.0 Co-Simulation states (standard, section 4.2.4).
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
}

impl MachineState {
    pub const ALL: [MachineState; 9] = [
        MachineState::Instantiated,
        MachineState::InitializationMode,
        MachineState::StepComplete,
        MachineState::StepInProgress,
        MachineState::StepFailed,
        MachineState::StepCanceled,
        MachineState::Terminated,
        MachineState::Error,
        MachineState::Fatal,
    ];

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
        }
    }

    pub(crate) fn to_u8(self) -> u8 {
        self as u8
    }

    pub(crate) fn from_u8(x: u8) -> Option<Self> {
        Self::ALL.iter().copied().find(|s| s.to_u8() == x)
    }
}

/// Allowed-state masks, one per FMI function (after the standard's tables and the
/// Reference-FMUs), as bit sets of [`MachineState::bit`].
pub mod masks {
    use super::MachineState as S;

    const fn b(s: S) -> u32 {
        s.bit()
    }
    pub const NONE: u32 = 0;
    pub const SET_DEBUG_LOGGING: u32 = b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepInProgress)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    /// FreeInstance is accepted in every state, fatal included, so memory is never leaked.
    pub const FREE_INSTANCE: u32 = SET_DEBUG_LOGGING | b(S::Fatal);
    pub const SETUP_EXPERIMENT: u32 = b(S::Instantiated);
    pub const ENTER_INITIALIZATION_MODE: u32 = b(S::Instantiated);
    pub const EXIT_INITIALIZATION_MODE: u32 = b(S::InitializationMode);
    pub const TERMINATE: u32 = b(S::StepComplete) | b(S::StepFailed);
    pub const RESET: u32 = b(S::Instantiated)
        | b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    pub const GET: u32 = b(S::InitializationMode)
        | b(S::StepComplete)
        | b(S::StepFailed)
        | b(S::StepCanceled)
        | b(S::Terminated)
        | b(S::Error);
    pub const SET_REAL: u32 = b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete);
    pub const SET_OTHER: u32 = SET_REAL;
    pub const FMU_STATE: u32 = RESET;
    pub const GET_DIRECTIONAL_DERIVATIVE: u32 = GET;
    pub const SET_REAL_INPUT_DERIVATIVES: u32 = b(S::Instantiated) | b(S::InitializationMode) | b(S::StepComplete);
    pub const GET_REAL_OUTPUT_DERIVATIVES: u32 =
        b(S::StepComplete) | b(S::StepFailed) | b(S::StepCanceled) | b(S::Terminated) | b(S::Error);
    pub const DO_STEP: u32 = b(S::StepComplete);
    pub const CANCEL_STEP: u32 = b(S::StepInProgress);
    pub const GET_STATUS: u32 = b(S::StepComplete) | b(S::StepInProgress) | b(S::StepFailed) | b(S::Terminated);
    /// Model Exchange functions: a Co-Simulation instance is never in an ME state.
    pub const MODEL_EXCHANGE: u32 = NONE;
}

/// Names of the states in `mask`, for messages.
pub fn mask_states(mask: u32) -> String {
    let v: Vec<&str> = MachineState::ALL.iter().filter(|s| mask & s.bit() != 0).map(|s| s.name()).collect();
    if v.is_empty() {
        "none".to_string()
    } else {
        v.join(", ")
    }
}

/// Why fmi2SetXXX may not set a variable ([`settable`]). The message names the variable, its
/// causality/variability/initial and the rule of the standard.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NotSettable {
    /// variability = constant: never settable.
    #[error("{} is a constant and can never be set", describe(.0))]
    Constant(&'static VarDef),
    /// causality = independent (time): never settable.
    #[error("{} is the independent variable and can never be set", describe(.0))]
    Independent(&'static VarDef),
    /// Not settable in this state (FMI 2.0 section 4.2.4).
    #[error("{} cannot be set in state {}: {}{}", describe(.var), .state.name(), state_rule(*.state), computed_hint(.var))]
    InState { var: &'static VarDef, state: MachineState },
}

fn describe(var: &VarDef) -> String {
    format!(
        "\"{}\" (vr {}, causality={}, variability={}{})",
        var.name,
        var.vr,
        var.causality.as_str(),
        var.variability.as_str(),
        var.effective_initial().map(|i| format!(", initial={}", i.as_str())).unwrap_or_default()
    )
}

fn state_rule(state: MachineState) -> &'static str {
    match state {
        MachineState::Instantiated => "only variables with initial=exact or approx can be set before initialization",
        MachineState::InitializationMode => {
            "only inputs and variables with initial=exact can be set in initialization mode"
        }
        MachineState::StepComplete => "only inputs and tunable parameters can be set after initialization",
        _ => "no variable can be set in this state",
    }
}

fn computed_hint(var: &VarDef) -> &'static str {
    match var.causality {
        Causality::Output | Causality::CalculatedParameter | Causality::Local
            if !matches!(var.effective_initial(), Some(Initial::Exact | Initial::Approx)) =>
        {
            " (its value is computed by the FMU)"
        }
        _ => "",
    }
}

/// Whether `var` may be set in `state` (FMI 2.0 section 4.2.4, conditions on fmi2SetXXX):
/// instantiated: variability ≠ constant and initial exact/approx (inputs count as exact);
/// initializationMode: variability ≠ constant and initial exact, or input;
/// stepComplete: inputs and tunable parameters. `Err` explains why not.
pub fn settable(var: &'static VarDef, state: MachineState) -> Result<(), NotSettable> {
    if var.variability == Variability::Constant {
        return Err(NotSettable::Constant(var));
    }
    if var.causality == Causality::Independent {
        return Err(NotSettable::Independent(var));
    }
    let ini = var.effective_initial();
    let ok = match state {
        MachineState::Instantiated => matches!(ini, Some(Initial::Exact | Initial::Approx)),
        MachineState::InitializationMode => var.causality == Causality::Input || matches!(ini, Some(Initial::Exact)),
        MachineState::StepComplete => {
            var.causality == Causality::Input
                || (var.causality == Causality::Parameter && var.variability == Variability::Tunable)
        }
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(NotSettable::InState { var, state })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static Y: VarDef = VarDef { name: "y", vr: 1, causality: Causality::Output, ..VarDef::DEFAULT };
    static K: VarDef = VarDef {
        name: "k",
        vr: 2,
        causality: Causality::Parameter,
        variability: Variability::Constant,
        start: Some(1.0),
        ..VarDef::DEFAULT
    };
    static T: VarDef = VarDef { name: "time", vr: 0, causality: Causality::Independent, ..VarDef::DEFAULT };

    #[test]
    fn not_settable_says_which_variable_and_which_rule() {
        let e = settable(&Y, MachineState::StepComplete).unwrap_err();
        assert_eq!(e, NotSettable::InState { var: &Y, state: MachineState::StepComplete });
        assert_eq!(
            e.to_string(),
            format!(
                "{} cannot be set in state stepComplete: only inputs and tunable parameters can be set after \
                 initialization (its value is computed by the FMU)",
                describe(&Y)
            )
        );
        assert!(describe(&Y).starts_with("\"y\" (vr 1, causality=output, variability="), "{}", describe(&Y));
        let e = settable(&K, MachineState::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is a constant and can never be set", describe(&K)));
        let e = settable(&T, MachineState::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is the independent variable and can never be set", describe(&T)));
        assert_eq!(
            settable(&Y, MachineState::Terminated).unwrap_err().to_string().split(": ").nth(1),
            Some("no variable can be set in this state (its value is computed by the FMU)")
        );
    }
}
