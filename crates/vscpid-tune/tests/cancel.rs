//! A cancel flag set during a tuning stops it within a second: no plant run starts after it
//! and the call returns `TuneError::Cancelled`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use vscpid_tune::{tune_with_cancel, Enforce, Limits, PlantSpread, TuneError, TuneOptions};

#[test]
fn a_cancel_flag_stops_the_tuning_within_a_second() {
    let s = vscpid_sim::builtin("paper-dynamic").unwrap();
    // 2000 evaluations of a 2 s run each: minutes without the flag.
    let o = TuneOptions {
        controller: Some("PID".into()),
        keys: vec!["kp".into(), "kd".into()],
        limits: Limits {
            enforce: Enforce::NONE,
            ..Limits::default()
        },
        evaluations: 2000,
        ..TuneOptions::default()
    };
    let cancel = AtomicBool::new(false);
    let set_at = std::sync::Mutex::new(None::<Instant>);
    let evaluations = std::sync::atomic::AtomicUsize::new(0);
    // The flag is set from the progress callback after the third evaluation: the same point
    // of the search whatever the machine's speed (a search may also end early by converging).
    let r = tune_with_cancel(
        &s,
        &PlantSpread::Nominal,
        &o,
        None,
        &|m| {
            if m.starts_with("evaluation ") && evaluations.fetch_add(1, Ordering::SeqCst) == 2 {
                *set_at.lock().unwrap() = Some(Instant::now());
                cancel.store(true, Ordering::SeqCst);
            }
        },
        &cancel,
    );
    let after = set_at.lock().unwrap().expect("the flag was set").elapsed();
    assert!(
        matches!(r, Err(TuneError::Cancelled)),
        "{:?}",
        r.map(|_| ())
    );
    assert!(
        after < Duration::from_secs(1),
        "returned {after:?} after the flag"
    );
    let n = evaluations.load(Ordering::Relaxed);
    assert!(n <= 4, "{n} evaluations: the search went on after the flag");
    assert_eq!(TuneError::Cancelled.to_string(), "the tuning was cancelled");
}
