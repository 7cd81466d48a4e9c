//! The linearised loop against independent checks: the crossover of simulated step responses
//! in each direction, the phase of a pure delay, and the simulated closed-loop frequency
//! response of PID, VSCPID and VSPID (with boundary layers) against `L/(1 + L)`.

use nalgebra::Complex;
use vscpid_control::Direction;
use vscpid_sim::observer::Recorder;
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::sensing::SensingSpec;
use vscpid_tune::linear::{margins_in, open_loop};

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
    // ω_c = K·Kv, the flow gain of the direction of motion.
    let s = p_only(2.0); // 2 mm of spool per m of error
    let tau_out = step_time_constant(&s, 1e-3);
    let expected = 1.0 / tau_out;
    let m = margins_in(&s, 0, Direction::Extension).unwrap();
    assert!(
        (m.crossover_rad_s / expected - 1.0).abs() < 0.03,
        "crossover {} rad/s, from the extending step response {expected} (τ {tau_out} s)",
        m.crossover_rad_s
    );
    let tau_in = step_time_constant(&s, -1e-3);
    let retracting = margins_in(&s, 0, Direction::Retraction).unwrap();
    assert!(
        (retracting.crossover_rad_s * tau_in - 1.0).abs() < 0.03,
        "crossover {} rad/s, from the retracting step response {} (τ {tau_in} s)",
        retracting.crossover_rad_s,
        1.0 / tau_in
    );
    // The two directions of the asymmetric cylinder differ.
    let ratio = retracting.crossover_rad_s / m.crossover_rad_s;
    assert!((ratio - 1.0).abs() > 0.05, "{ratio}");
    // An integrator far below the resonance: 90° of phase margin less the hold's half sample.
    let hold = (m.crossover_rad_s * 0.5 / s.sample.rate_hz).to_degrees();
    assert!((m.phase_margin_deg - (90.0 - hold)).abs() < 1.0, "{m:?}");
}

#[test]
fn a_delay_of_two_samples_takes_its_phase_from_the_margin() {
    let s = p_only(2.0);
    let mut d = s.clone();
    d.sensing = SensingSpec::Ideal {
        delay_samples: 2,
        acceleration: Default::default(),
    };
    let m0 = margins_in(&s, 0, Direction::Extension).unwrap();
    let m2 = margins_in(&d, 0, Direction::Extension).unwrap();
    assert!((m2.crossover_rad_s / m0.crossover_rad_s - 1.0).abs() < 1e-6);
    let expected = (m0.crossover_rad_s * 2.0 / s.sample.rate_hz).to_degrees();
    assert!(
        ((m0.phase_margin_deg - m2.phase_margin_deg) - expected).abs() < 0.01,
        "{} - {} vs {expected}",
        m0.phase_margin_deg,
        m2.phase_margin_deg
    );
}

/// A symmetric two-chamber cylinder (equal areas and volumes, no Coulomb or static friction)
/// at 10 kHz, with `controller` (a TOML `[[controllers]]` body): both directions of motion
/// have one flow gain, so a small sinusoid about mid-stroke stays in the linear regime.
fn symmetric(controller: &str) -> vscpid_sim::scenario::Scenario {
    let text = format!(
        r#"
name = "symmetric"
duration_s = 3.0
[plant]
model = "twochamber"
[plant.twochamber]
rod_side_area_m2 = 1.96e-3
rod_side_volume_m3 = 2e-4
coulomb_friction_n = 0.0
static_friction_n = 0.0
[reference]
kind = "sinusoid"
amplitude_m = 2e-4
frequency_hz = 1.0
[[controllers]]
{controller}
"#
    );
    vscpid_sim::scenario::Scenario::from_toml_str(&text).unwrap()
}

/// The simulated closed-loop response `y/r` at `w` rad/s: the library's loop tracking a
/// 0.2 mm sinusoid, the complex gain from the last two seconds (whole periods).
fn simulated_closed_loop(s: &vscpid_sim::scenario::Scenario, w: f64) -> Complex<f64> {
    let mut s = s.clone();
    let periods = (2.0 * w / (2.0 * std::f64::consts::PI)).ceil();
    let window = periods * 2.0 * std::f64::consts::PI / w;
    s.duration_s = 1.0 + window;
    s.reference = ReferenceSpec::Sinusoid {
        amplitude_m: 2e-4,
        frequency_hz: w / (2.0 * std::f64::consts::PI),
        offset_m: 0.0,
        phase_rad: 0.0,
    };
    let mut rec = Recorder::default();
    vscpid_sim::outcome::run_classified(&s, 0, vscpid_sim::MetricNeeds::CORE, &mut [&mut rec])
        .unwrap();
    let (mut y, mut r) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
    for k in &rec.records {
        if k.time_s >= s.duration_s - window {
            let e = Complex::from_polar(1.0, -w * k.time_s);
            y += e * k.plant.position_m;
            r += e * k.reference.position_m;
        }
    }
    y / r
}

/// Asserts that the simulated closed-loop response of `controller` at `frequencies` is
/// `L/(1 + L)` within 3 % and 2°; returns the largest relative difference between the
/// simulation and the prediction of `other` (a different controller's `L`).
fn assert_closed_loop_matches(controller: &str, other: Option<&str>, frequencies: &[f64]) -> f64 {
    let s = symmetric(controller);
    let mut apart: f64 = 0.0;
    for &w in frequencies {
        let l = open_loop(&s, 0, Direction::Extension, w).unwrap();
        let predicted = l / (l + 1.0);
        let simulated = simulated_closed_loop(&s, w);
        if let Some(o) = other {
            let lo = open_loop(&symmetric(o), 0, Direction::Extension, w).unwrap();
            apart = apart.max((simulated / (lo / (lo + 1.0)) - 1.0).norm());
        }
        let (gain, phase) = (
            simulated.norm() / predicted.norm(),
            (simulated / predicted).arg().to_degrees(),
        );
        eprintln!(
            "{controller:?} at {w} rad/s: |T| {:.4} simulated, {:.4} linearised; phase difference {phase:.2}°",
            simulated.norm(),
            predicted.norm()
        );
        assert!(
            (gain - 1.0).abs() < 0.03,
            "{controller} at {w} rad/s: gain ratio {gain}"
        );
        assert!(
            phase.abs() < 2.0,
            "{controller} at {w} rad/s: phase {phase}°"
        );
    }
    apart
}

#[test]
fn the_linearised_pid_loop_predicts_the_simulated_closed_loop_response() {
    assert_closed_loop_matches(
        "kind = \"pid\"\nkp = 300.0\nkd = 0.2",
        None,
        &[20.0, 60.0, 200.0],
    );
}

#[test]
fn a_boundary_layer_makes_the_vs_laws_linear_with_the_gain_the_margins_use() {
    // Inside the layer `h·sat(s/w)` is `(h/w)·(λ1·e1 + λ2·e2 + e3)`: position, velocity and
    // acceleration feedback, which the simulated response must show.
    let pd = "kind = \"pid\"\nkp = 200.0\nkd = 0.1";
    let apart = assert_closed_loop_matches(
        "kind = \"vscpid\"\nkp = 200.0\nkd = 0.1\nlambda1 = 400.0\nlambda2 = 20.0\nh = 2.0\nswitching = \"saturation\"\nswitching_width = 5000.0",
        Some(pd),
        &[20.0, 200.0, 400.0],
    );
    // The PD part alone (the switching term left out) mispredicts it.
    assert!(apart > 0.1, "{apart}");
    let apart = assert_closed_loop_matches(
        "kind = \"vspid\"\nkp = 0.0\nkd = 0.0\nlambda1 = 500000.0\nlambda2 = 250.0\nh = 2.0\nswitching = \"tanh\"\nswitching_width = 5000.0",
        Some(pd),
        &[20.0, 200.0, 400.0],
    );
    assert!(apart > 0.1, "{apart}");
}
