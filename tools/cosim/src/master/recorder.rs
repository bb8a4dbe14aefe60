//! [`Recorder`]: the fmi-rs logger (FMI 2.0 and 3.0) of the masters and their tests.

use fmi_rs::fmi2::log::Logger;
use fmi_rs::fmi2::types::fmi2Status;
use fmi_rs::fmi3::types::fmi3Status;
use std::sync::Mutex;

/// The fmi-rs logger of the tool and its tests: keeps the last 64 messages an FMU logs, to
/// attach them to errors.
#[derive(Default)]
pub struct Recorder(Mutex<Vec<String>>);

impl Recorder {
    /// The kept messages, `Status [category] message`, oldest first.
    pub fn messages(&self) -> Vec<String> {
        self.0.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// Forgets the kept messages (a reused instance starts a new log).
    pub fn clear(&self) {
        if let Ok(mut v) = self.0.lock() {
            v.clear();
        }
    }

    /// `FMU log: m1 | m2 …`, or `(the FMU logged nothing)`.
    pub fn text(&self) -> String {
        let v = self.messages();
        if v.is_empty() {
            "(the FMU logged nothing)".into()
        } else {
            format!("FMU log: {}", v.join(" | "))
        }
    }

    fn push(&self, line: String) {
        if let Ok(mut v) = self.0.lock() {
            if v.len() >= 64 {
                v.remove(0);
            }
            v.push(line);
        }
    }
}

impl Logger for Recorder {
    fn log_call(&self, _status: fmi2Status, _message: &str) {}
    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        self.push(format!("{status:?} [{category}] {message}"));
    }
}

impl fmi_rs::fmi3::log::Logger for Recorder {
    fn log_call(&self, _status: fmi3Status, _message: &str) {}
    fn log_message(&self, status: fmi3Status, category: &str, message: &str) {
        self.push(format!("{status:?} [{category}] {message}"));
    }
}
