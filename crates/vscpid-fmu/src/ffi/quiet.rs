//! Panics caught at the C boundary without a word on the host's stderr.
//!
//! `catch_unwind` stops an unwind, but the panic hook has already printed its message (and a
//! backtrace with `RUST_BACKTRACE`) on stderr by then, which is the host's. [`catch`] marks the
//! thread as inside an FMI call; the hook installed once by this module stays silent for such
//! a thread (the message is logged through the host's logger by the caller instead) and hands
//! every other panic to the hook that was installed before it, so a Rust host keeps its own
//! panic reports.

use std::any::Any;
use std::cell::Cell;
use std::panic::{self, UnwindSafe};
use std::sync::Once;

thread_local! {
    static INSIDE: Cell<bool> = const { Cell::new(false) };
}

static HOOK: Once = Once::new();

fn install() {
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if !INSIDE.with(Cell::get) {
                previous(info);
            }
        }));
    });
}

/// The text of a panic payload.
fn text(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f`, returning its result or the text of its panic; nothing is printed.
pub(super) fn catch<T>(f: impl FnOnce() -> T + UnwindSafe) -> Result<T, String> {
    install();
    let outer = INSIDE.with(|c| c.replace(true));
    let r = panic::catch_unwind(f);
    INSIDE.with(|c| c.set(outer));
    r.map_err(|p| text(&*p))
}
