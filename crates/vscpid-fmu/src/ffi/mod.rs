//! The FMI 2.0 Co-Simulation C API (`fmi2Functions.h`), over [`crate::Instance`].
//!
//! Types follow `fmi2TypesPlatform.h` ("default" platform: `fmi2Real = double`,
//! `fmi2Integer = int`, `fmi2Boolean = int`, `fmi2ValueReference = unsigned int`) and
//! `fmi2FunctionTypes.h` (callback struct, status and kind enums, all `int`-sized in C).
//!
//! Every entry point checks its pointers, catches any unwind (a panic becomes `fmi2Error` with a
//! logged message, never an abort across the C boundary) and logs each failure through the
//! host's logger with the category of its status.
//!
//! The entry points are grouped by what they do: [`lifecycle`] (instantiate, set-up,
//! initialization, terminate, reset, free), [`values`] (get and set variables, the derivative
//! functions these FMUs do not provide), [`state`] (FMU state get/set/free and serialisation),
//! [`step`] (`fmi2DoStep` and the status queries). Every `unsafe` block in them states its
//! reason in a `// SAFETY:` comment.
#![allow(unsafe_code)]

use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::AssertUnwindSafe;
use std::sync::PoisonError;

use crate::config::{path_from_uri, FmuConfig};
use crate::instance::Instance;
use crate::log::{category_of, CallError, Status};
use crate::variable::Value;
use crate::vars::VarTable;

type Fmi2Status = c_int;
type Fmi2Component = *mut c_void;
type Fmi2FmuState = *mut c_void;
type Fmi2ValueReference = c_uint;
type Fmi2Boolean = c_int;

const OK: Fmi2Status = Status::Ok as c_int;
const ERROR: Fmi2Status = Status::Error as c_int;

/// `fmi2CallbackLogger`: `(env, instanceName, status, category, message, ...)`.
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Fmi2CallbackFunctions {
    logger: Option<Logger>,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    component_environment: *mut c_void,
}

/// What the C side holds behind an `fmi2Component` (in the [`registry`], never behind the
/// handle itself).
struct Component {
    instance: Instance,
    name: CString,
    logger: Option<Logger>,
    /// The host's `componentEnvironment`, passed back to the logger as given (an address, never
    /// dereferenced here).
    env: usize,
    /// `fmi2SetDebugLogging` / `loggingOn`: the enabled categories (`None`: all).
    debug: bool,
    categories: Option<Vec<String>>,
}

impl Component {
    fn enabled(&self, category: &str) -> bool {
        match category {
            // Failures are always reported.
            "logStatusDiscard" | "logStatusError" | "logStatusFatal" => true,
            _ => {
                self.debug
                    && self
                        .categories
                        .as_ref()
                        .is_none_or(|c| c.iter().any(|x| x == category))
            }
        }
    }

    fn log(&self, status: Status, category: &str, message: &str) {
        if !self.enabled(category) {
            return;
        }
        log_to(self.logger, self.env, &self.name, status, category, message);
    }

    /// Logs a failure and returns its status; `fmi2Error` or worse moves the instance to the
    /// FMI error state.
    fn report(&mut self, e: &CallError) -> Fmi2Status {
        if e.status >= Status::Error {
            self.instance.enter_error_state();
        }
        self.log(
            e.status,
            category_of(e.status).unwrap_or("logStatusError"),
            &e.message,
        );
        e.status as c_int
    }
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn log_to(
    logger: Option<Logger>,
    env: usize,
    name: &CStr,
    status: Status,
    category: &str,
    message: &str,
) {
    let Some(logger) = logger else { return };
    let category = c_string(category);
    let message = c_string(message);
    // SAFETY: `logger` is the host's `fmi2CallbackLogger`; every string is a valid
    // NUL-terminated C string that outlives the call, and the message goes through a "%s"
    // format so that no `%` in it is interpreted.
    unsafe {
        logger(
            std::ptr::with_exposed_provenance_mut::<c_void>(env),
            name.as_ptr(),
            status as c_int,
            category.as_ptr(),
            c"%s".as_ptr(),
            message.as_ptr(),
        );
    }
}

/// Runs `f` on the component behind the handle `c`, catching panics.
///
/// `c` is looked up in the [`registry`]: a null, freed or foreign handle is `fmi2Error` (there
/// is no instance to log it through) and is never dereferenced.
fn with_component(
    c: Fmi2Component,
    call: &str,
    f: impl FnOnce(&mut Component) -> Fmi2Status,
) -> Fmi2Status {
    let Some(component) = registry::component(c) else {
        return ERROR;
    };
    // A panic inside `f` poisons the lock; the instance is reset below, so the data is usable.
    let mut guard = component.lock().unwrap_or_else(PoisonError::into_inner);
    let comp = &mut *guard;
    if comp.enabled("logCalls") {
        comp.log(Status::Ok, "logCalls", call);
    }
    let result = quiet::catch(AssertUnwindSafe(|| f(&mut *comp)));
    match result {
        Ok(status) => status,
        Err(what) => {
            // The instance may be half-updated: back to its start values, then in the error
            // state, so that nothing computed from a broken state is ever returned and only
            // fmi2Reset (or a stored state) continues.
            comp.instance.reset();
            comp.report(&CallError::error(format!(
                "{call}: internal error ({what}); the instance was reset and is in the error \
                 state"
            )))
        }
    }
}

fn status_of(comp: &mut Component, r: Result<(), CallError>) -> Fmi2Status {
    match r {
        Ok(()) => OK,
        Err(e) => comp.report(&e),
    }
}

/// # Safety
/// `p` is null or a NUL-terminated string.
unsafe fn opt_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: guaranteed by the caller.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// `fmi2GetTypesPlatform`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

mod lifecycle;
mod quiet;
mod registry;
mod state;
mod step;
mod values;

#[cfg(test)]
mod tests;
