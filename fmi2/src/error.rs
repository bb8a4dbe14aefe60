//! Errors of the model callbacks ([`ModelError`]) and of the value accessors ([`ValueError`]).
//! The glue only prints them (into the FMI log, with the function name), so each one reads as
//! a full sentence naming the variable.

use lv_model_description::{Causality, VarDef, VarType};

/// Why a [`Values`](crate::Values) accessor failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    #[error("unknown value reference {0}")]
    UnknownVr(u32),
    #[error("value reference {vr} (\"{name}\") is {is}, not {wanted}", is = .is.as_str(), wanted = .wanted.as_str())]
    WrongType { vr: u32, name: &'static str, is: VarType, wanted: VarType },
    #[error("internal error: no storage for value reference {0}")]
    NoStorage(u32),
}

/// Why a [`Model`](crate::Model) callback failed (the instance goes to state *error*, or the
/// fmi2SetXXX is refused).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A value the model does not accept: "parameter `kp` = -1 is not allowed: expected kp > 0".
    #[error("{kind} `{name}` = {value} is not allowed: expected {expected}")]
    Refused {
        /// "input" or "parameter".
        kind: &'static str,
        name: &'static str,
        value: f64,
        expected: String,
    },
    #[error(transparent)]
    Value(#[from] ValueError),
    /// Anything else, as a sentence.
    #[error("{0}")]
    Message(String),
}

impl ModelError {
    /// `var` = `value` refused, `expected` saying what is allowed.
    pub fn refused(var: &VarDef, value: f64, expected: impl Into<String>) -> Self {
        let kind = if var.causality == Causality::Input { "input" } else { "parameter" };
        ModelError::Refused { kind, name: var.name, value, expected: expected.into() }
    }

    /// Checks `value` against the variable's table entry ([`VarDef::refusal`]: finite, and its
    /// rule if it has one).
    pub fn check(var: &VarDef, value: f64) -> Result<(), Self> {
        match var.refusal(value) {
            None => Ok(()),
            Some(why) => Err(Self::refused(var, value, why)),
        }
    }
}

impl From<String> for ModelError {
    fn from(s: String) -> Self {
        ModelError::Message(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> Self {
        ModelError::Message(s.to_string())
    }
}
