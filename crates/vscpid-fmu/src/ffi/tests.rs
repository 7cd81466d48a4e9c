//! The C API called as a host would: instantiate from resources, step, log, state, reset.

use super::lifecycle::*;
use super::state::*;
use super::step::*;
use super::values::*;
use super::*;
use crate::config::Part;
use crate::vars::plant_vr;

/// Writes the resources of `config` into a folder whose name needs percent-encoding and
/// returns (folder guard, `file://` URI, GUID).
fn resources(config: &FmuConfig) -> (tempfile::TempDir, CString, CString) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("my fmu").join("resources");
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in config.resource_files() {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let uri = format!("file://{}", dir.display()).replace(' ', "%20");
    (
        tmp,
        CString::new(uri).unwrap(),
        CString::new(config.guid()).unwrap(),
    )
}

fn callbacks() -> Fmi2CallbackFunctions {
    Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    }
}

fn instantiate(uri: &CStr, guid: &CStr, fmu_type: c_int) -> Fmi2Component {
    let cb = callbacks();
    // SAFETY: valid NUL-terminated strings and callback struct for the call.
    unsafe {
        fmi2Instantiate(
            c"test".as_ptr(),
            fmu_type,
            guid.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            0,
        )
    }
}

fn get_real(c: Fmi2Component, vr: u32) -> (Fmi2Status, f64) {
    let mut v = f64::NAN;
    // SAFETY: one value reference and one output slot.
    let s = unsafe { fmi2GetReal(c, &vr, 1, &mut v) };
    (s, v)
}

fn set_real(c: Fmi2Component, vr: u32, v: f64) -> Fmi2Status {
    // SAFETY: one value reference and one value.
    unsafe { fmi2SetReal(c, &vr, 1, &v) }
}

fn plant_config() -> FmuConfig {
    FmuConfig::new(
        &vscpid_sim::builtin("paper-static").unwrap(),
        Part::Plant,
        None,
    )
    .unwrap()
}

#[test]
fn null_and_foreign_arguments_are_errors_not_crashes() {
    assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 0), ERROR);
    assert_eq!(fmi2EnterInitializationMode(std::ptr::null_mut()), ERROR);
    fmi2FreeInstance(std::ptr::null_mut());
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    // Model Exchange, a wrong GUID, a bad URI, no callbacks: no instance.
    assert!(instantiate(&uri, &guid, 0).is_null());
    assert!(instantiate(&uri, c"{not-this-fmu}", 1).is_null());
    assert!(instantiate(c"http://example.invalid/r", &guid, 1).is_null());
    assert!(instantiate(c"file:///nonexistent/resources", &guid, 1).is_null());
    // SAFETY: null callbacks are checked.
    let c = unsafe {
        fmi2Instantiate(
            c"x".as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());

    let c = instantiate(&uri, &guid, 1);
    assert!(!c.is_null());
    // Null arrays with n > 0, unknown references, outputs before initialization.
    // SAFETY: null arrays are checked.
    assert_eq!(
        unsafe { fmi2GetReal(c, std::ptr::null(), 1, std::ptr::null_mut()) },
        ERROR
    );
    assert_eq!(get_real(c, 9999).0, ERROR);
    fmi2FreeInstance(c);
}

#[test]
fn a_panic_inside_an_entry_point_is_an_error_and_resets_the_instance() {
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    let c = instantiate(&uri, &guid, 1);
    assert!(!c.is_null());
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    // In initialization mode a second fmi2EnterInitializationMode is refused ...
    assert_eq!(fmi2EnterInitializationMode(c), ERROR);
    assert_eq!(fmi2Reset(c), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    // ... a panic inside a call is caught at the boundary and returned as fmi2Error; the
    // instance was reset and is in the error state, left with fmi2Reset.
    let status = with_component(c, "test", |_| panic!("deliberate panic of the test"));
    assert_eq!(status, ERROR);
    assert_eq!(fmi2EnterInitializationMode(c), ERROR);
    assert_eq!(fmi2Reset(c), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    assert_eq!(fmi2DoStep(c, 0.0, 1e-3, 0), OK);
    fmi2FreeInstance(c);
}

#[test]
fn plant_cycle_through_the_c_api_with_rollback() {
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    let c = instantiate(&uri, &guid, 1);
    assert!(!c.is_null());
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1.0), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    // At rest at 0 with no load and a closed valve (the plant's rest state).
    assert_eq!(get_real(c, plant_vr::POSITION), (OK, 0.0));
    assert_eq!(set_real(c, plant_vr::SPOOL_COMMAND, 1e-4), OK);
    let h = 1e-4;
    for k in 0..50 {
        assert_eq!(fmi2DoStep(c, k as f64 * h, h, 1), OK);
    }
    let mut state: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: valid out-pointer.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, OK);
    let mut size = 0usize;
    // SAFETY: live state, valid out-pointer.
    assert_eq!(
        unsafe { fmi2SerializedFMUstateSize(c, state, &mut size) },
        OK
    );
    let mut bytes = vec![0 as c_char; size];
    // SAFETY: `bytes` has `size` bytes.
    assert_eq!(
        unsafe { fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr(), size) },
        OK
    );
    let run = |c: Fmi2Component| -> Vec<f64> {
        (50..100)
            .map(|k| {
                assert_eq!(fmi2DoStep(c, k as f64 * h, h, 0), OK);
                get_real(c, plant_vr::VELOCITY).1
            })
            .collect()
    };
    let first = run(c);
    assert!(
        first.iter().all(|v| *v > 0.0),
        "the valve is open: the rod extends"
    );
    assert_eq!(fmi2SetFMUstate(c, state), OK);
    assert_eq!(run(c), first);
    let mut restored: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: `bytes` holds the serialized state.
    assert_eq!(
        unsafe { fmi2DeSerializeFMUstate(c, bytes.as_ptr(), size, &mut restored) },
        OK
    );
    assert_eq!(fmi2SetFMUstate(c, restored), OK);
    assert_eq!(run(c), first);
    // A non-finite input is an error naming it; the error state is left with fmi2Reset.
    assert_eq!(set_real(c, plant_vr::LOAD_FORCE, f64::NAN), ERROR);
    assert_eq!(fmi2DoStep(c, 100.0 * h, h, 0), ERROR);
    assert_eq!(fmi2Reset(c), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    assert_eq!(fmi2DoStep(c, 0.0, h, 0), OK);
    // SAFETY: live states, freed once each.
    unsafe {
        assert_eq!(fmi2FreeFMUstate(c, &mut state), OK);
        assert!(state.is_null());
        assert_eq!(fmi2FreeFMUstate(c, &mut restored), OK);
    }
    assert_eq!(fmi2Terminate(c), OK);
    fmi2FreeInstance(c);
}

#[test]
fn loop_through_the_c_api_equals_the_library_run() {
    let mut scenario = vscpid_sim::builtin("paper-static").unwrap();
    scenario.duration_s = 0.05;
    let mut rec = vscpid_sim::Recorder::default();
    vscpid_sim::run_scenario(&scenario, 2, &mut [&mut rec]).unwrap();
    let config = FmuConfig::new(&scenario, Part::Loop, Some("VSCPID")).unwrap();
    let (_tmp, uri, guid) = resources(&config);
    let c = instantiate(&uri, &guid, 1);
    assert!(!c.is_null());
    assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    let position = crate::looped::FIRST_OUTPUT_VR + 3;
    let control = crate::looped::FIRST_OUTPUT_VR + 7;
    let ts = 1e-4;
    for k in (0..rec.records.len()).step_by(10) {
        let r = &rec.records[k];
        assert_eq!(get_real(c, position), (OK, r.plant.position_m), "k = {k}");
        assert_eq!(get_real(c, control), (OK, r.control.u), "k = {k}");
        if k + 10 < rec.records.len() {
            assert_eq!(fmi2DoStep(c, k as f64 * ts, 10.0 * ts, 1), OK);
        }
    }
    // Not a whole number of samples: an error, the instance then needs a reset.
    assert_eq!(fmi2DoStep(c, 0.05, 0.5 * ts, 1), ERROR);
    let mut terminated: Fmi2Boolean = 1;
    // SAFETY: valid out-pointer.
    assert_eq!(unsafe { fmi2GetBooleanStatus(c, 3, &mut terminated) }, OK);
    assert_eq!(terminated, 0);
    fmi2FreeInstance(c);
}

fn initialized_plant(uri: &CStr, guid: &CStr) -> Fmi2Component {
    let c = instantiate(uri, guid, 1);
    assert!(!c.is_null());
    assert_eq!(fmi2EnterInitializationMode(c), OK);
    assert_eq!(fmi2ExitInitializationMode(c), OK);
    c
}

#[test]
fn freed_and_foreign_handles_are_errors_and_a_second_free_is_ignored() {
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    let live = initialized_plant(&uri, &guid);
    let freed = initialized_plant(&uri, &guid);
    fmi2FreeInstance(freed);
    // A second free of the same handle, and frees of handles never issued, do nothing.
    fmi2FreeInstance(freed);
    let mut local = 0u64;
    let garbage: [Fmi2Component; 4] = [
        freed,
        std::ptr::without_provenance_mut(0xdead_beef),
        std::ptr::without_provenance_mut(usize::MAX),
        (&raw mut local).cast(),
    ];
    for &c in &garbage {
        assert_eq!(fmi2DoStep(c, 0.0, 1e-4, 0), ERROR, "{c:?}");
        assert_eq!(get_real(c, plant_vr::POSITION).0, ERROR, "{c:?}");
        assert_eq!(set_real(c, plant_vr::SPOOL_COMMAND, 1e-4), ERROR, "{c:?}");
        assert_eq!(fmi2Reset(c), ERROR, "{c:?}");
        let mut s: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: a valid out-pointer; the component handle is what is under test.
        assert_eq!(unsafe { fmi2GetFMUstate(c, &mut s) }, ERROR, "{c:?}");
        assert!(s.is_null());
        fmi2FreeInstance(c);
    }
    // The stack variable behind one of them was not written through.
    assert_eq!(local, 0);
    // The live instance beside them is untouched.
    assert_eq!(set_real(live, plant_vr::SPOOL_COMMAND, 1e-4), OK);
    assert_eq!(fmi2DoStep(live, 0.0, 1e-4, 0), OK);
    assert!(get_real(live, plant_vr::VELOCITY).1 > 0.0);
    fmi2FreeInstance(live);
    assert_eq!(fmi2DoStep(live, 1e-4, 1e-4, 0), ERROR);
}

#[test]
fn freed_and_foreign_states_are_errors_that_put_the_instance_in_the_error_state() {
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    let c = initialized_plant(&uri, &guid);
    let mut state: Fmi2FmuState = std::ptr::null_mut();
    // SAFETY: valid out-pointer.
    assert_eq!(unsafe { fmi2GetFMUstate(c, &mut state) }, OK);
    let stale = state;
    // SAFETY: valid pointer to a live state.
    assert_eq!(unsafe { fmi2FreeFMUstate(c, &mut state) }, OK);
    assert!(state.is_null());
    let mut local = 0u64;
    let foreign: Fmi2FmuState = (&raw mut local).cast();
    for s in [stale, foreign] {
        assert_eq!(fmi2SetFMUstate(c, s), ERROR);
        // The error state: the step is refused until fmi2Reset.
        assert_eq!(fmi2DoStep(c, 0.0, 1e-4, 0), ERROR);
        let mut size = 0usize;
        // SAFETY: valid out-pointer.
        assert_eq!(
            unsafe { fmi2SerializedFMUstateSize(c, s, &mut size) },
            ERROR
        );
        let mut again = s;
        // SAFETY: valid pointer; its content is what is under test.
        assert_eq!(unsafe { fmi2FreeFMUstate(c, &mut again) }, ERROR);
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-4, 0), OK);
        assert_eq!(fmi2Reset(c), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
    }
    assert_eq!(local, 0);
    fmi2FreeInstance(c);
}

#[test]
fn every_rejected_call_enters_the_error_state_where_only_reset_free_state_and_gets_work() {
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    type Call = fn(Fmi2Component) -> Fmi2Status;
    let rejected: [(&str, Call); 8] = [
        ("null array", |c| {
            // SAFETY: null arrays with n = 1 are what is under test (checked).
            unsafe { fmi2GetReal(c, std::ptr::null(), 1, std::ptr::null_mut()) }
        }),
        ("unknown reference", |c| get_real(c, 9999).0),
        ("non-finite input", |c| {
            set_real(c, plant_vr::SPOOL_COMMAND, f64::NAN)
        }),
        ("wrong time", |c| fmi2DoStep(c, 5.0, 1e-4, 0)),
        ("setup after init", |c| {
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)
        }),
        ("cancel", |c| fmi2CancelStep(c)),
        ("input derivatives", |c| {
            fmi2SetRealInputDerivatives(c, std::ptr::null(), 0, std::ptr::null(), std::ptr::null())
        }),
        ("null state", |c| {
            // SAFETY: a null out-pointer is what is under test (checked).
            unsafe { fmi2GetFMUstate(c, std::ptr::null_mut()) }
        }),
    ];
    for (what, call) in rejected {
        let c = initialized_plant(&uri, &guid);
        assert_eq!(set_real(c, plant_vr::SPOOL_COMMAND, 1e-4), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 1e-4, 0), OK);
        let mut good: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: valid out-pointer.
        assert_eq!(unsafe { fmi2GetFMUstate(c, &mut good) }, OK, "{what}");
        assert_eq!(call(c), ERROR, "{what}");
        // Refused in the error state: steps, sets, initialization, terminate.
        assert_eq!(fmi2DoStep(c, 1e-4, 1e-4, 0), ERROR, "{what}");
        assert_eq!(set_real(c, plant_vr::SPOOL_COMMAND, 0.0), ERROR, "{what}");
        assert_eq!(fmi2EnterInitializationMode(c), ERROR, "{what}");
        assert_eq!(fmi2Terminate(c), ERROR, "{what}");
        // Allowed: gets (for debugging), a state copy, and restoring a stored state ...
        let (s, y) = get_real(c, plant_vr::POSITION);
        assert_eq!(s, OK, "{what}");
        assert!(y > 0.0, "{what}: the position after one open step, {y}");
        let mut copy: Fmi2FmuState = std::ptr::null_mut();
        // SAFETY: valid out-pointer.
        assert_eq!(unsafe { fmi2GetFMUstate(c, &mut copy) }, OK, "{what}");
        assert_eq!(fmi2SetFMUstate(c, good), OK, "{what}");
        // ... which leaves the error state: the step is taken from the stored point.
        assert_eq!(fmi2DoStep(c, 1e-4, 1e-4, 0), OK, "{what}");
        // A restored copy taken in the error state is in the error state again.
        assert_eq!(fmi2SetFMUstate(c, copy), OK, "{what}");
        assert_eq!(fmi2DoStep(c, 1e-4, 1e-4, 0), ERROR, "{what}");
        // SAFETY: valid pointers to live states.
        unsafe {
            assert_eq!(fmi2FreeFMUstate(c, &mut good), OK);
            assert_eq!(fmi2FreeFMUstate(c, &mut copy), OK);
        }
        assert_eq!(fmi2Reset(c), OK, "{what}");
        assert_eq!(fmi2EnterInitializationMode(c), OK, "{what}");
        fmi2FreeInstance(c);
    }
}

/// The child half of `a_caught_panic_prints_nothing_on_stderr` (run only by it: `--ignored`
/// with `VSCPID_FMU_PANIC_CHILD` set): one panic inside an entry point, then one outside.
#[test]
#[ignore = "run as a child process by a_caught_panic_prints_nothing_on_stderr"]
fn panic_child() {
    if std::env::var_os("VSCPID_FMU_PANIC_CHILD").is_none() {
        return;
    }
    let config = plant_config();
    let (_tmp, uri, guid) = resources(&config);
    let c = instantiate(&uri, &guid, 1);
    let status = with_component(c, "test", |_| panic!("panic inside the entry point"));
    assert_eq!(status, ERROR);
    fmi2FreeInstance(c);
    let r = std::panic::catch_unwind(|| panic!("panic outside any entry point"));
    assert!(r.is_err());
}

#[test]
fn a_caught_panic_prints_nothing_on_stderr() {
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "ffi::tests::panic_child",
            "--ignored",
            "--nocapture",
        ])
        .args(["--test-threads", "1"])
        .env("VSCPID_FMU_PANIC_CHILD", "1")
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("1 passed"), "{stdout}");
    assert!(!stderr.contains("inside the entry point"), "{stderr}");
    // The hook before this library's still reports panics outside it (and this check can
    // see stderr).
    assert!(stderr.contains("panic outside any entry point"), "{stderr}");
}
