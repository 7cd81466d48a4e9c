//! Instance life cycle: `fmi2Instantiate`, `fmi2FreeInstance`, `fmi2SetDebugLogging`,
//! `fmi2SetupExperiment`, initialization mode, `fmi2Terminate`, `fmi2Reset`.

use std::ffi::{c_char, c_int};

use super::*;

/// `fmi2Instantiate`: reads the definition from `fmuResourceLocation`; `NULL` on failure (with
/// a logged message).
///
/// # Safety
/// Pointers as in FMI 2.0: strings NUL-terminated or null, `functions` null or valid for the
/// instance's lifetime.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    fmu_guid: *const c_char,
    fmu_resource_location: *const c_char,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let r = quiet::catch(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null and, per FMI 2.0, valid while the instance lives; fields are read
        // by value.
        let (logger, env) = unsafe { ((*functions).logger, (*functions).component_environment) };
        let env = env.expose_provenance();
        // SAFETY: FMI strings are NUL-terminated or null.
        let name = unsafe { opt_str(instance_name) }.unwrap_or("vscpid");
        let cname = c_string(name);
        let fail = |msg: &str| {
            log_to(logger, env, &cname, Status::Error, "logStatusError", msg);
            std::ptr::null_mut()
        };
        if fmu_type != 1 {
            return fail("fmi2Instantiate: this FMU supports Co-Simulation only (fmuType = fmi2CoSimulation)");
        }
        // SAFETY: as above.
        let Some(location) = (unsafe { opt_str(fmu_resource_location) }) else {
            return fail("fmi2Instantiate: fmuResourceLocation is null or not UTF-8");
        };
        // SAFETY: as above.
        let guid = unsafe { opt_str(fmu_guid) };
        let config =
            match path_from_uri(location).and_then(|dir| FmuConfig::from_resources(&dir, guid)) {
                Ok(c) => c,
                Err(e) => return fail(&format!("fmi2Instantiate: {e}")),
            };
        registry::add_component(Component {
            instance: Instance::new(config),
            name: cname.clone(),
            logger,
            env,
            debug: logging_on != 0,
            categories: None,
        })
    });
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: a handle that is not live (null, already freed, foreign) is ignored.
#[no_mangle]
pub extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if let Some(comp) = registry::remove_component(c) {
        let _ = quiet::catch(AssertUnwindSafe(move || drop(comp)));
    }
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` points to `n` NUL-terminated strings (or `n == 0`).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    logging_on: Fmi2Boolean,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    with_component(c, "fmi2SetDebugLogging", |comp| {
        comp.debug = logging_on != 0;
        if n == 0 {
            comp.categories = None;
            return OK;
        }
        if categories.is_null() {
            return comp.report(&CallError::error("fmi2SetDebugLogging: categories is null"));
        }
        // SAFETY: the host passes `n` valid pointers.
        let list = unsafe { std::slice::from_raw_parts(categories, n) };
        let mut names = Vec::with_capacity(n);
        for &p in list {
            // SAFETY: each is a NUL-terminated string or null.
            match unsafe { opt_str(p) } {
                Some(s) if crate::log::CATEGORIES.iter().any(|(c, _)| *c == s) => {
                    names.push(s.to_string());
                }
                other => {
                    return comp.report(&CallError::error(format!(
                        "fmi2SetDebugLogging: unknown log category {other:?}"
                    )))
                }
            }
        }
        comp.categories = Some(names);
        OK
    })
}

/// `fmi2SetupExperiment`.
#[no_mangle]
pub extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Fmi2Boolean,
    stop_time: f64,
) -> Fmi2Status {
    with_component(c, "fmi2SetupExperiment", |comp| {
        let stop = (stop_time_defined != 0).then_some(stop_time);
        let r = comp.instance.setup_experiment(start_time, stop);
        status_of(comp, r)
    })
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_component(c, "fmi2EnterInitializationMode", |comp| {
        let r = comp.instance.enter_initialization();
        status_of(comp, r)
    })
}

/// `fmi2ExitInitializationMode`.
#[no_mangle]
pub extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    with_component(c, "fmi2ExitInitializationMode", |comp| {
        let r = comp.instance.exit_initialization();
        if r.is_ok() {
            comp.log(Status::Ok, "logEvents", "initialized");
        }
        status_of(comp, r)
    })
}

/// `fmi2Terminate`.
#[no_mangle]
pub extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    with_component(c, "fmi2Terminate", |comp| {
        let r = comp.instance.terminate();
        status_of(comp, r)
    })
}

/// `fmi2Reset`.
#[no_mangle]
pub extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    with_component(c, "fmi2Reset", |comp| {
        comp.instance.reset();
        comp.log(Status::Ok, "logEvents", "reset");
        OK
    })
}
