//! Identification recovers a known truth from noisy excitation records.

mod common;

use common::*;
use vscpid_identify::{identify, ExcitationKind, Signal};

#[test]
fn three_parameters_started_half_off_are_recovered_within_three_percent() {
    let truth = example("twochamber-dynamic.toml");
    let fit = record(&truth, ExcitationKind::Multisine, 11);
    let val = record(&truth, ExcitationKind::Steps, 12);
    let t0 = std::time::Instant::now();
    let id = identify(
        &truth,
        std::slice::from_ref(&fit),
        std::slice::from_ref(&val),
        &options(&truth, [1.5, 0.5, 1.5], 1),
        &|p| eprintln!("{p:?}"),
    )
    .unwrap();
    eprintln!(
        "{:.2} s, {} replays",
        t0.elapsed().as_secs_f64(),
        id.replays
    );
    for (p, t) in id.parameters.iter().zip(truth_values(&truth)) {
        eprintln!("{} = {} ± {} (truth {t})", p.key, p.estimate, p.std_error);
        assert!(
            (p.estimate / t - 1.0).abs() < 0.03,
            "{} = {} vs {t}",
            p.key,
            p.estimate
        );
    }
    for f in &id.fits {
        eprintln!("{} {} {:.2} %", f.record, f.signal.column(), f.fit_percent);
    }
    for f in &id.findings {
        eprintln!("{:?}: {}", f.kind, f.message);
    }
    let val_fit = |s: Signal| {
        id.fits
            .iter()
            .find(|f| f.validation && f.signal == s)
            .unwrap()
            .fit_percent
    };
    assert!(val_fit(Signal::Position) >= 95.0);
    assert!(val_fit(Signal::CapPressure) >= 90.0);
    assert!(val_fit(Signal::RodPressure) >= 90.0);
}
