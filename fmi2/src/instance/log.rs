//! The importer's logger: the one call through the FMI 2.0 C callback (the categories and the
//! policy are lv-fmu-core's [`log`](lv_fmu_core::log)).

use crate::types::*;
use std::ffi::CString;

fn c_string(s: &str) -> CString {
    // Interior NULs would truncate the message; replace them.
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

/// Calls the importer's logger as `logger(env, name, status, category, "%s", message)`, so the
/// message never goes through printf formatting.
pub(crate) fn call_logger(
    callbacks: &fmi2CallbackFunctions,
    instance_name: &std::ffi::CStr,
    status: fmi2Status,
    category: &str,
    message: &str,
) {
    if let Some(logger) = callbacks.logger {
        let cat = c_string(category);
        let msg = c_string(message);
        // SAFETY: `logger` is the importer's non-NULL `fmi2CallbackLogger` (checked by the
        // `if let`), which the FMI contract requires to be callable with this signature for the
        // instance's lifetime, with the importer's own `componentEnvironment` as first argument.
        // The name, category, format and message are NUL-terminated C strings that live until
        // after the call, and the format "%s" consumes exactly the one variadic argument passed
        // (`msg`), so the message itself is never interpreted as a format.
        unsafe {
            logger(
                callbacks.componentEnvironment,
                instance_name.as_ptr(),
                status,
                cat.as_ptr(),
                c"%s".as_ptr(),
                msg.as_ptr(),
            );
        }
    }
}
