//! Panic containment: no panic crosses the FMI boundary ([`guard`]).

use std::cell::{Cell, RefCell};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Once;

// With `panic = "abort"` a panic ends the importer's whole process before `catch_unwind` (in
// `guard`) can turn it into fmi2Fatal: the containment below would compile but silently do
// nothing. `export_fmi2!` repeats this check in each FMU crate (whose profile decides).
#[cfg(panic = "abort")]
compile_error!(
    "lv-fmu-core must be built with panic = \"unwind\": the FMI functions catch panics with \
     catch_unwind and turn them into fmi2Fatal, which does nothing under panic = \"abort\" (a \
     panic would kill the simulation tool). Remove `panic = \"abort\"` from the profile / \
     `-C panic=abort` from RUSTFLAGS."
);

thread_local! {
    static IN_FMI_CALL: Cell<bool> = const { Cell::new(false) };
    static PANIC_MESSAGE: RefCell<Option<String>> = const { RefCell::new(None) };
}
static HOOK: Once = Once::new();

/// Installs (once) a panic hook that, inside an FMI call, records the panic message instead of
/// printing it to stderr (an FMU never prints); outside FMI calls it defers to the previous hook.
fn install_panic_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if IN_FMI_CALL.with(Cell::get) {
                let msg = info.to_string();
                PANIC_MESSAGE.with(|m| {
                    if let Ok(mut m) = m.try_borrow_mut() {
                        *m = Some(msg);
                    }
                });
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f`, catching any panic; `Err` carries the panic message.
pub fn guard<R>(f: impl FnOnce() -> R) -> Result<R, String> {
    install_panic_hook();
    let was = IN_FMI_CALL.with(|c| c.replace(true));
    let r = catch_unwind(AssertUnwindSafe(f));
    IN_FMI_CALL.with(|c| c.set(was));
    r.map_err(|payload| {
        let recorded = PANIC_MESSAGE.with(|m| m.try_borrow_mut().ok().and_then(|mut m| m.take()));
        let msg = recorded.unwrap_or_else(|| {
            if let Some(s) = payload.downcast_ref::<&str>() {
                (*s).to_string()
            } else if let Some(s) = payload.downcast_ref::<String>() {
                s.clone()
            } else {
                "unknown panic payload".to_string()
            }
        });
        // Dropping a payload can itself panic; forget it instead.
        std::mem::forget(payload);
        msg
    })
}
