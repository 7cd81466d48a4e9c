//! The user's convergence check against the sample-rate study and against RK4's order.

use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::{
    builtin, convergence_check, convergence_study, run_scenario_with_metrics, MetricNeeds,
};

#[test]
fn the_rate_row_is_the_sample_rate_study_and_the_step_row_shrinks_at_rk4_order() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.2;
    s.sample.rate_hz = 10_000.0;
    s.sample.substeps = 2;
    s.controllers
        .retain(|c| matches!(c, ControllerSpec::Pid(_)));
    let rows = convergence_check(&s).unwrap();
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert_eq!(r.controller, "PID");
    // The rate row: the study's first entry (the same instants, the same runs).
    let study = convergence_study(&s, 1).unwrap();
    assert_eq!(r.rate_doubled.max_abs_position_m, study[0].1);
    // The RMSE is the run's own metric, and the RMSE change that of a run at twice the rate.
    let m = run_scenario_with_metrics(&s, 0, MetricNeeds::CORE, &mut []).unwrap();
    assert_eq!(r.rmse_m, m.metrics.rmse_m);
    let mut fast = s.clone();
    fast.sample.rate_hz *= 2.0;
    let mf = run_scenario_with_metrics(&fast, 0, MetricNeeds::CORE, &mut []).unwrap();
    assert_eq!(
        r.rate_doubled.rmse_change_m,
        mf.metrics.rmse_m - m.metrics.rmse_m
    );
    // The step row: RK4's error is fourth order in the step, so halving it from 2 to 4
    // substeps changes the position far less than doubling the (first-order, zero-order
    // hold) loop rate does.
    assert!(r.step_halved.max_abs_position_m.is_finite());
    assert!(
        r.step_halved.max_abs_position_m < 1e-2 * r.rate_doubled.max_abs_position_m,
        "{r:?}"
    );
    let mut two = s.clone();
    two.sample.substeps = 4;
    let r2 = &convergence_check(&two).unwrap()[0];
    // 4 → 8 substeps: the change shrinks by at least about 2⁴ (order 3.5 or more; this stiff
    // plant is still pre-asymptotic at these steps, where the ratio runs higher), while the
    // rate row, first order in the sample period, stays put.
    let ratio = r.step_halved.max_abs_position_m / r2.step_halved.max_abs_position_m;
    assert!(ratio > 2f64.powf(3.5), "{ratio}: {r:?} {r2:?}");
    let rate_ratio = r.rate_doubled.max_abs_position_m / r2.rate_doubled.max_abs_position_m;
    assert!((rate_ratio - 1.0).abs() < 0.01, "{rate_ratio}");
}

#[test]
fn a_diverged_run_gives_nan_changes_not_an_error() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.2;
    s.sample.rate_hz = 5000.0;
    s.sample.substeps = 1;
    s.controllers
        .retain(|c| matches!(c, ControllerSpec::Pid(_)));
    let r = &convergence_check(&s).unwrap()[0];
    assert!(
        r.rmse_m.is_nan() && r.step_halved.max_abs_position_m.is_nan(),
        "{r:?}"
    );
}

#[test]
fn a_halved_step_past_the_substep_limit_is_the_validation_error() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.01;
    s.sample.substeps = 600;
    let e = convergence_check(&s).unwrap_err();
    assert!(e.to_string().contains("substeps"), "{e}");
}
