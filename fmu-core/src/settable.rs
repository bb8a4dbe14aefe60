//! Which variables a setter may set in which state: FMI 2.0's rules (section 4.2.4), which FMI
//! 3.0 keeps for its corresponding states; each ABI crate names its state and its rule.

use lv_model_description::{Causality, Initial, VarDef, Variability};

/// Why a setter may not set a variable ([`settable`]). The message names the variable, its
/// causality/variability/initial and the rule of the standard.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum NotSettable {
    /// variability = constant: never settable.
    #[error("{} is a constant and can never be set", describe(.0))]
    Constant(&'static VarDef),
    /// causality = independent (time): never settable.
    #[error("{} is the independent variable and can never be set", describe(.0))]
    Independent(&'static VarDef),
    /// Not settable in this state (named `state`, with the setter rule `phase`).
    #[error("{}", in_state(.var, .state, *.phase))]
    InState { var: &'static VarDef, state: &'static str, phase: SetPhase },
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

fn state_rule(phase: SetPhase) -> &'static str {
    match phase {
        SetPhase::Instantiated => "only variables with initial=exact or approx can be set before initialization",
        SetPhase::Initialization => "only inputs and variables with initial=exact can be set in initialization mode",
        SetPhase::Running => "only inputs and tunable parameters can be set after initialization",
        SetPhase::ContinuousTime => "only continuous inputs can be set in continuous-time mode",
        SetPhase::Nothing => "no variable can be set in this state",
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

/// Which variables a setter may set in a state: the FMI 2.0 rule of section 4.2.4, which FMI
/// 3.0 keeps for its corresponding states (each ABI crate maps its states onto these).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SetPhase {
    /// Before initialization: variability ≠ constant and initial exact/approx (inputs count as
    /// exact).
    Instantiated,
    /// Initialization mode: variability ≠ constant and initial exact, or input.
    Initialization,
    /// After initialization (stepComplete / stepMode, eventMode): inputs and tunable parameters.
    Running,
    /// Continuous-time mode: continuous inputs.
    ContinuousTime,
    /// No variable (terminated, error, …).
    Nothing,
}

fn phase_allows(var: &VarDef, phase: SetPhase) -> bool {
    let ini = var.effective_initial();
    match phase {
        SetPhase::Instantiated => matches!(ini, Some(Initial::Exact | Initial::Approx)),
        SetPhase::Initialization => var.causality == Causality::Input || matches!(ini, Some(Initial::Exact)),
        SetPhase::Running => {
            var.causality == Causality::Input
                || (var.causality == Causality::Parameter && var.variability == Variability::Tunable)
        }
        SetPhase::ContinuousTime => var.causality == Causality::Input && var.variability == Variability::Continuous,
        SetPhase::Nothing => false,
    }
}

/// The message of a variable not settable in a state (named `state_name`) with rule `phase`.
fn in_state(var: &VarDef, state_name: &str, phase: SetPhase) -> String {
    format!("{} cannot be set in state {state_name}: {}{}", describe(var), state_rule(phase), computed_hint(var))
}

/// Whether `var` may be set in the state named `state` whose setter rule is `phase` (FMI 2.0
/// section 4.2.4, conditions on fmi2SetXXX, kept by FMI 3.0). `Err` explains why not.
pub fn settable(var: &'static VarDef, state: &'static str, phase: SetPhase) -> Result<(), NotSettable> {
    if var.variability == Variability::Constant {
        return Err(NotSettable::Constant(var));
    }
    if var.causality == Causality::Independent {
        return Err(NotSettable::Independent(var));
    }
    if phase_allows(var, phase) {
        Ok(())
    } else {
        Err(NotSettable::InState { var, state, phase })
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
        let e = settable(&Y, "stepComplete", SetPhase::Running).unwrap_err();
        assert_eq!(e, NotSettable::InState { var: &Y, state: "stepComplete", phase: SetPhase::Running });
        assert_eq!(
            e.to_string(),
            format!(
                "{} cannot be set in state stepComplete: only inputs and tunable parameters can be set after \
                 initialization (its value is computed by the FMU)",
                describe(&Y)
            )
        );
        assert!(describe(&Y).starts_with("\"y\" (vr 1, causality=output, variability="), "{}", describe(&Y));
        let e = settable(&K, "instantiated", SetPhase::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is a constant and can never be set", describe(&K)));
        let e = settable(&T, "instantiated", SetPhase::Instantiated).unwrap_err();
        assert_eq!(e.to_string(), format!("{} is the independent variable and can never be set", describe(&T)));
        assert_eq!(
            settable(&Y, "terminated", SetPhase::Nothing).unwrap_err().to_string().split(": ").nth(1),
            Some("no variable can be set in this state (its value is computed by the FMU)")
        );
    }
}
