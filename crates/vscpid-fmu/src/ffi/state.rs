//! FMU state: `fmi2GetFMUstate`, `fmi2SetFMUstate`, `fmi2FreeFMUstate` (a state is a copy of
//! the [`Instance`] kept in the [`registry`] under a handle), and its serialisation
//! (`Instance::serialize`).

use std::ffi::c_char;
use std::sync::Arc;

use super::*;

fn not_a_state(call: &str) -> CallError {
    CallError::error(format!(
        "{call}: FMUstate is not a live state of this FMU (freed, or never returned by \
         fmi2GetFMUstate / fmi2DeSerializeFMUstate)"
    ))
}

/// `fmi2GetFMUstate`: a copy of the instance's state (reusing `*state` if it is one).
///
/// # Safety
/// `state` is null or valid for reads and writes.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    with_component(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return comp.report(&CallError::error("fmi2GetFMUstate: FMUstate is null"));
        }
        let snapshot = comp.instance.clone();
        // SAFETY: `state` is valid for reads and writes (checked non-null, FMI contract).
        let old = unsafe { *state };
        if old.is_null() {
            // SAFETY: as above.
            unsafe { *state = registry::add_state(snapshot) };
        } else if !registry::replace_state(old, snapshot) {
            return comp.report(&not_a_state("fmi2GetFMUstate"));
        }
        OK
    })
}

/// `fmi2SetFMUstate`.
#[no_mangle]
pub extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    with_component(c, "fmi2SetFMUstate", |comp| {
        match registry::with_state(state, |snapshot| comp.instance.restore(snapshot)) {
            Some(r) => status_of(comp, r),
            None => comp.report(&not_a_state("fmi2SetFMUstate")),
        }
    })
}

/// `fmi2FreeFMUstate`: frees `*state` and sets it to null.
///
/// # Safety
/// `state` is null or valid for reads and writes.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with_component(c, "fmi2FreeFMUstate", |comp| {
        if state.is_null() {
            return OK;
        }
        // SAFETY: valid pointer (non-null, FMI contract).
        let s = unsafe { *state };
        if s.is_null() {
            return OK;
        }
        if !registry::remove_state(s) {
            return comp.report(&not_a_state("fmi2FreeFMUstate"));
        }
        // SAFETY: as above.
        unsafe { *state = std::ptr::null_mut() };
        OK
    })
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `size` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    with_component(c, "fmi2SerializedFMUstateSize", |comp| {
        if size.is_null() {
            return comp.report(&CallError::error(
                "fmi2SerializedFMUstateSize: null pointer",
            ));
        }
        let Some(n) = registry::with_state(state, |s| s.serialize().len()) else {
            return comp.report(&not_a_state("fmi2SerializedFMUstateSize"));
        };
        // SAFETY: `size` is valid for writes (checked non-null).
        unsafe { *size = n };
        OK
    })
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `bytes` is null or has room for `size` bytes.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    with_component(c, "fmi2SerializeFMUstate", |comp| {
        if bytes.is_null() {
            return comp.report(&CallError::error("fmi2SerializeFMUstate: null pointer"));
        }
        let Some(data) = registry::with_state(state, Instance::serialize) else {
            return comp.report(&not_a_state("fmi2SerializeFMUstate"));
        };
        if data.len() > size {
            return comp.report(&CallError::error(format!(
                "fmi2SerializeFMUstate: size = {size} is too small (needs {})",
                data.len()
            )));
        }
        // SAFETY: `bytes` has room for `size >= data.len()` bytes and does not overlap `data`.
        unsafe { std::ptr::copy_nonoverlapping(data.as_ptr(), bytes.cast::<u8>(), data.len()) };
        OK
    })
}

/// `fmi2DeSerializeFMUstate`: a new state in `*state`.
///
/// # Safety
/// `bytes` is null or holds `size` bytes; `state` is null or valid for writes.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    bytes: *const c_char,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    with_component(c, "fmi2DeSerializeFMUstate", |comp| {
        if bytes.is_null() || state.is_null() {
            return comp.report(&CallError::error("fmi2DeSerializeFMUstate: null pointer"));
        }
        // SAFETY: `bytes` holds `size` bytes (FMI contract, checked non-null).
        let data = unsafe { std::slice::from_raw_parts(bytes.cast::<u8>(), size) };
        let (config, table): (Arc<FmuConfig>, Arc<VarTable>) = comp.instance.shared();
        match Instance::deserialize(&config, &table, data) {
            Ok(inst) => {
                // SAFETY: `state` is valid for writes (checked non-null).
                unsafe { *state = registry::add_state(inst) };
                OK
            }
            Err(e) => comp.report(&e),
        }
    })
}
