//! The linearised margins against independent checks: the velocity gain of a simulated
//! open-loop step, and the phase of a pure delay.

use vscpid_sim::observer::Recorder;
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::ControllerSpec;
use vscpid_tune::linear::margins;

/// The time constant of the closed P loop's response to a reference step of `step_m` from
/// rest: the time at which 63.2 % of the step is reached (simulated by the library's loop).
fn step_time_constant(s: &vscpid_sim::scenario::Scenario, step_m: f64) -> f64 {
    let mut s = s.clone();
    s.disturbance.clear();
    s.duration_s = 6.0;
    s.reference = ReferenceSpec::Constant { position_m: step_m };
    let mut rec = Recorder::default();
    vscpid_sim::outcome::run_classified(&s, 0, vscpid_sim::MetricNeeds::CORE, &mut [&mut rec])
        .unwrap();
    let target = (1.0 - (-1.0f64).exp()) * step_m;
    let w = rec
        .records
        .windows(2)
        .find(|w| (w[1].plant.position_m - target) * step_m.signum() >= 0.0)
        .unwrap();
    // Linear interpolation between the two samples around the crossing.
    let (a, b) = (w[0].plant.position_m, w[1].plant.position_m);
    w[0].time_s + (target - a) / (b - a) * (w[1].time_s - w[0].time_s)
}

fn p_only(kp: f64) -> vscpid_sim::scenario::Scenario {
    let mut s = vscpid_sim::builtin("paper-dynamic").unwrap();
    s.controllers.truncate(1);
    if let ControllerSpec::Pid(p) = &mut s.controllers[0] {
        p.kp = kp;
        p.kd = 0.0;
        p.ki = 0.0;
    }
    s
}

#[test]
fn a_slow_p_loop_crosses_over_where_the_simulated_step_responses_say() {
    // K·Kv far below the hydraulic resonance: the closed loop is first order with bandwidth
    // ω_c = K·Kv; the linearisation is that of extending motion (the rest state's pressures
    // are those of slow extension).
    let s = p_only(2.0); // 2 mm of spool per m of error
    let tau_out = step_time_constant(&s, 1e-3);
    let expected = 1.0 / tau_out;
    let m = margins(&s, 0, 0).unwrap();
    assert!(
        (m.crossover_rad_s / expected - 1.0).abs() < 0.03,
        "crossover {} rad/s, from the extending step response {expected} (τ {tau_out} s)",
        m.crossover_rad_s
    );
    // An integrator far below the resonance: 90° of phase margin less the hold's half sample.
    let hold = (m.crossover_rad_s * 0.5 / s.sample.rate_hz).to_degrees();
    assert!((m.phase_margin_deg - (90.0 - hold)).abs() < 1.0, "{m:?}");
}

#[test]
fn a_delay_of_two_samples_takes_its_phase_from_the_margin() {
    let s = p_only(2.0);
    let m0 = margins(&s, 0, 0).unwrap();
    let m2 = margins(&s, 0, 2).unwrap();
    assert!((m2.crossover_rad_s / m0.crossover_rad_s - 1.0).abs() < 1e-6);
    let expected = (m0.crossover_rad_s * 2.0 / s.sample.rate_hz).to_degrees();
    assert!(
        ((m0.phase_margin_deg - m2.phase_margin_deg) - expected).abs() < 0.01,
        "{} - {} vs {expected}",
        m0.phase_margin_deg,
        m2.phase_margin_deg
    );
}
