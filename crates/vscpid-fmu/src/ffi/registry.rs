//! The live instances and FMU states, by handle.
//!
//! An `fmi2Component` or `fmi2FMUstate` this library hands out is a *handle*: a number that
//! names an entry here, not the address of anything. Every entry point looks its handle up
//! before doing anything, so a freed handle, one of another library, or garbage finds no entry
//! and the call returns `fmi2Error` (a second `fmi2FreeInstance` is ignored) — nothing behind
//! a host-provided handle is ever dereferenced. Handles are never reused within a process (a
//! 64-bit counter), so a stale handle cannot reach a newer instance that happens to sit at
//! the same address.

use std::collections::HashMap;
use std::ffi::c_void;
use std::sync::{Arc, Mutex, PoisonError};

use super::Component;
use crate::instance::Instance;

/// Handles are `FIRST + STRIDE * n`: non-null, aligned like a pointer (hosts may assume it),
/// and far from the small integers a host's uninitialised or garbage value often is.
const FIRST: usize = 0x5c51_d000;
const STRIDE: usize = 16;

#[derive(Default)]
struct Registry {
    issued: usize,
    components: HashMap<usize, Arc<Mutex<Component>>>,
    states: HashMap<usize, Box<Instance>>,
}

static REGISTRY: Mutex<Option<Registry>> = Mutex::new(None);

fn with<T>(f: impl FnOnce(&mut Registry) -> T) -> T {
    let mut guard = REGISTRY.lock().unwrap_or_else(PoisonError::into_inner);
    f(guard.get_or_insert_with(Registry::default))
}

fn issue(r: &mut Registry) -> usize {
    r.issued += 1;
    FIRST.wrapping_add(STRIDE.wrapping_mul(r.issued))
}

fn handle(key: usize) -> *mut c_void {
    std::ptr::without_provenance_mut(key)
}

fn key(handle: *const c_void) -> usize {
    handle.addr()
}

/// Registers `component` and returns its new handle.
pub(super) fn add_component(component: Component) -> *mut c_void {
    with(|r| {
        let k = issue(r);
        r.components.insert(k, Arc::new(Mutex::new(component)));
        handle(k)
    })
}

/// The live component of handle `c` (`None`: null, freed or never issued).
pub(super) fn component(c: *const c_void) -> Option<Arc<Mutex<Component>>> {
    with(|r| r.components.get(&key(c)).cloned())
}

/// Removes the component of handle `c`; `None` if it is not live (a second free).
pub(super) fn remove_component(c: *const c_void) -> Option<Arc<Mutex<Component>>> {
    with(|r| r.components.remove(&key(c)))
}

/// Registers the FMU state `state` and returns its new handle.
pub(super) fn add_state(state: Instance) -> *mut c_void {
    with(|r| {
        let k = issue(r);
        r.states.insert(k, Box::new(state));
        handle(k)
    })
}

/// Replaces the FMU state of handle `s` (`false`: not a live state).
pub(super) fn replace_state(s: *const c_void, state: Instance) -> bool {
    with(|r| match r.states.get_mut(&key(s)) {
        Some(slot) => {
            **slot = state;
            true
        }
        None => false,
    })
}

/// Runs `f` on the FMU state of handle `s` (`None`: not a live state).
pub(super) fn with_state<T>(s: *const c_void, f: impl FnOnce(&Instance) -> T) -> Option<T> {
    // The state is cloned out so that `f` (a restore, a serialisation) runs without the lock.
    let state = with(|r| r.states.get(&key(s)).map(|b| (**b).clone()))?;
    Some(f(&state))
}

/// Frees the FMU state of handle `s` (`false`: not a live state).
pub(super) fn remove_state(s: *const c_void) -> bool {
    with(|r| r.states.remove(&key(s)).is_some())
}
