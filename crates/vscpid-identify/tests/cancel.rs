//! A cancel flag set during a fit stops it within a second: no replay starts after it and the
//! call returns `IdentifyError::Cancelled`.

mod common;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use common::*;
use vscpid_identify::{identify_with_cancel, ExcitationKind, IdentifyError};

#[test]
fn a_cancel_flag_stops_the_fit_within_a_second() {
    let truth = example("twochamber-dynamic.toml");
    let fit = record(&truth, ExcitationKind::Chirp, 3);
    let mut o = options(&truth, [1.5, 0.5, 1.5], 4);
    // A fit of many evaluations: far longer than the bound below without the flag.
    o.patience = 400;
    let cancel = AtomicBool::new(false);
    let set_at = std::sync::Mutex::new(None::<Instant>);
    let started = Instant::now();
    let r = std::thread::scope(|scope| {
        scope.spawn(|| {
            std::thread::sleep(Duration::from_millis(500));
            *set_at.lock().unwrap() = Some(Instant::now());
            cancel.store(true, Ordering::SeqCst);
        });
        identify_with_cancel(
            &truth,
            std::slice::from_ref(&fit),
            &[],
            &o,
            &|_| {},
            &cancel,
        )
    });
    let set = set_at
        .lock()
        .unwrap()
        .expect("the flag was set while the fit ran");
    let after = set.elapsed();
    assert!(matches!(r, Err(IdentifyError::Cancelled)), "{r:?}");
    assert!(
        after < Duration::from_secs(1),
        "returned {after:?} after the flag"
    );
    assert!(started.elapsed() >= Duration::from_millis(500));
    assert_eq!(
        r.unwrap_err().to_string(),
        "the identification was cancelled"
    );
}
