//! The valve-saturation metrics of the shipped two-chamber dynamic example against counts over
//! its recorded samples, and the figures the documentation quotes.

use std::path::PathBuf;

use vscpid_sim::metrics::SPOOL_STOP_FRACTION;
use vscpid_sim::{run_scenario, Recorder, Scenario};

#[test]
fn twochamber_dynamic_reports_the_spool_at_its_stop() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/twochamber-dynamic.toml");
    let s = Scenario::from_toml_file(&path).unwrap();
    let stroke = s.plant.twochamber.spool_stroke_m;
    assert_eq!(stroke, 2e-3);
    // Measured figures (docs/robustness.md): the command at or beyond the 2 mm stroke for
    // 87.8 % (PID), 100 % (VSPID) and 88.5 % (VSCPID) of the run; the spool itself, behind
    // its 100 Hz dynamics, at the stop for 22.2 %, 0 % (a command that changes sign every
    // sample) and 17.3 %.
    let figures = [
        ("PID", 0.878, 0.222),
        ("VSPID", 1.0, 0.0),
        ("VSCPID", 0.885, 0.173),
    ];
    for (i, (name, command, spool)) in figures.into_iter().enumerate() {
        assert_eq!(s.controllers[i].name(), name);
        let mut rec = Recorder::default();
        let run = run_scenario(&s, i, &mut [&mut rec]).unwrap();
        let m = run.metrics;
        let n = rec.records.len() as f64;
        let stop = SPOOL_STOP_FRACTION * stroke;
        let count = |f: &dyn Fn(&vscpid_sim::SampleRecord) -> bool| {
            rec.records.iter().filter(|r| f(r)).count() as f64 / n
        };
        let by_hand_command = count(&|r| r.spool_command_m.abs() >= stop);
        let by_hand_spool = count(&|r| r.plant.spool_position_m.abs() >= stop);
        assert_eq!(
            m.spool_command_at_stop_fraction,
            Some(by_hand_command),
            "{name}"
        );
        assert_eq!(m.spool_at_stop_fraction, Some(by_hand_spool), "{name}");
        assert!(
            (by_hand_command - command).abs() < 0.005,
            "{name}: {by_hand_command}"
        );
        assert!(
            (by_hand_spool - spool).abs() < 0.005,
            "{name}: {by_hand_spool}"
        );
        // The controller's own ±1e6 limit is never reached: the valve saturates, not u.
        assert_eq!(m.control_at_limit_fraction, 0.0, "{name}");
        assert_eq!(run.stats.control_at_limit_samples, 0, "{name}");
        assert!(run.stats.max_abs_spool_command_m > 25.0 * stroke, "{name}");
    }
}

#[test]
fn the_paper_plant_has_no_spool_stop_and_counts_the_controller_limit() {
    let mut s = vscpid_sim::builtin("paper-static").unwrap();
    s.duration_s = 0.05;
    // A tight controller limit that the step's first samples hit.
    s.controller.max_u = 0.5;
    s.controller.min_u = -0.5;
    let mut rec = Recorder::default();
    let run = run_scenario(&s, 0, &mut [&mut rec]).unwrap();
    assert_eq!(run.metrics.spool_at_stop_fraction, None);
    assert_eq!(run.metrics.spool_command_at_stop_fraction, None);
    let clipped = rec.records.iter().filter(|r| r.control.saturated).count() as u64;
    assert!(clipped > 0);
    assert_eq!(run.stats.control_at_limit_samples, clipped);
    assert_eq!(
        run.metrics.control_at_limit_fraction,
        clipped as f64 / rec.records.len() as f64
    );
}
