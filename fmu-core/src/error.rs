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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refusals_name_the_variable_and_its_kind() {
        let u = VarDef::input("u", 0, 0.0, "").check(|x| x.abs() <= 1.0, "|{name}| <= 1");
        let k = VarDef::fixed("k", 1, 1.0, "").check(|x| x > 0.0, "{name} > 0");
        assert_eq!(ModelError::check(&u, 0.5), Ok(()));
        assert_eq!(
            ModelError::check(&u, 2.0).unwrap_err().to_string(),
            "input `u` = 2 is not allowed: expected |u| <= 1"
        );
        assert_eq!(
            ModelError::check(&k, 0.0).unwrap_err().to_string(),
            "parameter `k` = 0 is not allowed: expected k > 0"
        );
        let e = ModelError::check(&k, f64::NAN).unwrap_err().to_string();
        assert_eq!(e, "parameter `k` = NaN is not allowed: expected a finite number");
        // Without a rule only finiteness is checked.
        let w = VarDef::fixed("w", 2, 1.0, "");
        assert_eq!(ModelError::check(&w, -1e300), Ok(()));
        assert!(ModelError::check(&w, f64::INFINITY).is_err());
    }

    #[test]
    fn value_errors_read_as_before() {
        let e =
            ModelError::from(ValueError::WrongType { vr: 3, name: "n", is: VarType::Integer, wanted: VarType::Real });
        assert_eq!(e.to_string(), "value reference 3 (\"n\") is Integer, not Real");
        assert_eq!(ModelError::from(ValueError::UnknownVr(9)).to_string(), "unknown value reference 9");
        assert_eq!(ModelError::from("plain").to_string(), "plain");
    }
}
