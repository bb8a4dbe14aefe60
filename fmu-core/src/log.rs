//! The logging policy both FMI versions share: the categories every FMU has, and which message
//! goes to the importer's logger (the call itself is each version's).

pub const CAT_ERROR: &str = "logStatusError";
pub const CAT_WARNING: &str = "logStatusWarning";
pub const CAT_ALL: &str = "logAll";

/// How severe a message is, for the logging policy ([`LogSwitches::sends`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Severity {
    /// OK / trace messages: sent when their category or `logAll` is on.
    Info,
    /// Sent when `logStatusWarning` or `logAll` is on.
    Warning,
    /// Errors and fatal errors: always sent.
    Error,
}

/// The log categories that are on (parallel to the table's `log_categories`) and the logging
/// policy shared by the FMI 2.0 and FMI 3.0 instances: errors and fatal errors always (the
/// standard requires the FMU to explain an error through the logger; SetDebugLogging only
/// filters the rest), warnings when `logStatusWarning` or `logAll` is on, other messages when
/// their category or `logAll` is on.
#[derive(Debug, Clone)]
pub struct LogSwitches {
    categories: &'static [lv_model_description::LogCategory],
    on: Vec<bool>,
}

impl LogSwitches {
    /// Every category of `info` on or off (Instantiate's `loggingOn`).
    pub fn new(info: &'static lv_model_description::ModelInfo, on: bool) -> Self {
        LogSwitches { categories: info.log_categories, on: vec![on; info.log_categories.len()] }
    }

    pub fn category_on(&self, name: &str) -> bool {
        self.categories.iter().zip(&self.on).any(|(c, on)| *on && c.name == name)
    }

    /// Whether a message of `severity` in `category` goes to the logger.
    pub fn sends(&self, severity: Severity, category: &str) -> bool {
        match severity {
            Severity::Error => true,
            Severity::Warning => self.category_on(CAT_WARNING) || self.category_on(CAT_ALL),
            Severity::Info => self.category_on(category) || self.category_on(CAT_ALL),
        }
    }

    /// SetDebugLogging: no category → all of them on/off, else the listed ones; an unknown
    /// category is refused (nothing changed) with a message naming it and the known ones.
    pub fn set(&mut self, on: bool, names: &[String]) -> Result<(), String> {
        let mut idx = Vec::with_capacity(names.len());
        for name in names {
            match self.categories.iter().position(|k| k.name == name) {
                Some(k) => idx.push(k),
                None => {
                    let known: Vec<&str> = self.categories.iter().map(|k| k.name).collect();
                    return Err(format!("unknown log category \"{name}\" (known: {})", known.join(", ")));
                }
            }
        }
        if idx.is_empty() {
            self.on.iter_mut().for_each(|x| *x = on);
        } else {
            for k in idx {
                if let Some(x) = self.on.get_mut(k) {
                    *x = on;
                }
            }
        }
        Ok(())
    }
}
