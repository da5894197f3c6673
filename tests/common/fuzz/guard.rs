//! Panic capture: an input runs under `catch_unwind` with the panic hook quiet, so a panic
//! becomes a finding with its message instead of noise on stderr.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, Once};

static CATCHING: AtomicBool = AtomicBool::new(false);
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Runs `f`, returning a panic as its message and location. While a fuzz input runs, the panic
/// hook records instead of printing (a finding goes to a file); any other panic of the process
/// (another test) still prints as usual.
pub fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if CATCHING.load(Ordering::Relaxed) {
                let text = format!("{info}");
                if let Ok(mut last) = LAST_PANIC.lock() {
                    *last = Some(text);
                }
            } else {
                previous(info);
            }
        }));
    });
    CATCHING.store(true, Ordering::Relaxed);
    let result = catch_unwind(AssertUnwindSafe(f));
    CATCHING.store(false, Ordering::Relaxed);
    result.map_err(|payload| {
        let recorded = LAST_PANIC.lock().ok().and_then(|mut l| l.take());
        recorded.unwrap_or_else(|| {
            payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic without a message".to_owned())
        })
    })
}

/// The variant name of an error's `Debug` form, the outcome class of an error.
pub(super) fn variant(e: &impl std::fmt::Debug) -> String {
    let d = format!("{e:?}");
    d.split([' ', '(', '{']).next().unwrap_or("").to_owned()
}
