//! Lockstep batches give the bits of the scalar runs, lane by lane.

use vscpid_sim::batch::{
    lockstep_unsupported, run_classified_prepared, run_lockstep, run_lockstep_on, LANES,
};
use vscpid_sim::disturbance::DisturbanceSpec;
use vscpid_sim::scenario::{
    AntiWindupKind, ControllerSpec, DerivativeKind, PidSpec, PlantModelKind,
};
use vscpid_sim::sensing::SensingSpec;
use vscpid_sim::simd::SimdPath;
use vscpid_sim::{builtin, MetricNeeds, PreparedScenario, Scenario};

/// `paper-dynamic`, shortened to 0.4 s, with drawn-like factors and a load step at `load_time_s`.
fn variant(j: usize, load_time_s: f64) -> Scenario {
    let mut s = builtin("paper-dynamic").unwrap();
    s.duration_s = 0.4;
    let f = j as f64;
    s.uncertainty.mass = 0.5 + 0.09 * f;
    s.uncertainty.bulk_modulus = 0.8 + 0.03 * f;
    s.uncertainty.supply_pressure = 1.1 - 0.02 * f;
    s.disturbance = vec![DisturbanceSpec::LoadStep {
        time_s: load_time_s,
        force_n: 300.0 * f,
        ramp_s: 1e-3,
    }];
    if j % 4 == 1 {
        s.sensing = SensingSpec::Realistic {
            position_noise_std_m: 1e-6,
            position_resolution_m: 1e-6,
            estimator_bandwidth_hz: 200.0,
            pressure_sensing: false,
            pressure_noise_std_pa: 1e4,
            seed: j as u64,
            delay_samples: 0,
            acceleration: vscpid_sim::sensing::AccelerationSource::Differentiate,
        };
    }
    if j == 5 {
        // A stiff oil column that 4 RK4 substeps at 10 kHz cannot integrate: the lane diverges.
        s.uncertainty.bulk_modulus = 400.0;
    }
    if j == 7 {
        // A bound inside the reference's ±0.05 m: the run leaves it (a failed outcome with the
        // instant it first did).
        s.plant.paper_mut().divergence_bound_m = 0.03;
        // Such a reference is refused unless allowed.
        s.allow_out_of_stroke = true;
    }
    // PIDs with an integral in play (per-lane gains): conditional integration with the measured
    // rate (controller 0), and back-calculation with a filtered derivative (controller 3).
    let ControllerSpec::Pid(pid) = &mut s.controllers[0] else {
        panic!("paper-dynamic's first controller is its PID");
    };
    pid.ki = 400.0 * f;
    s.controllers.push(ControllerSpec::Pid(PidSpec {
        name: "PID filtered".into(),
        ki: 400.0 * f,
        derivative: DerivativeKind::Filtered,
        derivative_time_constant_s: 1e-3 * (1.0 + f),
        anti_windup: AntiWindupKind::BackCalculation,
        tracking_time_s: 0.01,
        ..PidSpec::default()
    }));
    s
}

/// Runs `scenarios` batched and one by one and compares them bit for bit: the controllers mixed
/// within a batch (lane `j` runs controller `j % 4`: the lanes' laws update one by one), then
/// every lane running the same controller, for each of the four (as a study batches them: the
/// lanes' laws update together, `PidLanes`, `VspidLanes`, `VscpidLanes`). Returns the failed
/// runs of the first.
fn check(scenarios: &[Scenario], needs: MetricNeeds) -> usize {
    let prepared: Vec<PreparedScenario> = scenarios
        .iter()
        .map(|s| PreparedScenario::new(s).unwrap())
        .collect();
    for p in &prepared {
        assert_eq!(lockstep_unsupported(p), None);
    }
    let names = prepared[0].scenario().controllers.clone();
    assert_eq!(names[1].name(), "VSPID");
    assert_eq!(names[2].name(), "VSCPID");
    assert_eq!(names[3].name(), "PID filtered");
    let mixed = check_layout(&prepared, |j| j % 4, needs);
    for controller in 0..4 {
        check_layout(&prepared, |_| controller, needs);
    }
    mixed
}

fn check_layout(
    prepared: &[PreparedScenario],
    controller: impl Fn(usize) -> usize,
    needs: MetricNeeds,
) -> usize {
    let lanes: Vec<(&PreparedScenario, usize)> = prepared
        .iter()
        .enumerate()
        .map(|(j, p)| (p, controller(j)))
        .collect();
    let want: Vec<_> = lanes
        .iter()
        .map(|(p, i)| run_classified_prepared(p, *i, needs))
        .collect();
    // Every instruction-set path this CPU has (each with its own lane count).
    for path in SimdPath::ALL.into_iter().filter(|p| p.available()) {
        let batched = run_lockstep_on(path, &lanes, needs);
        assert_eq!(batched.len(), lanes.len());
        for (j, (got, want)) in batched.iter().zip(&want).enumerate() {
            // `Debug` prints every f64 in its shortest round-trip form: equal text, equal bits.
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "{path}: lane {j}");
        }
    }
    want.iter()
        .filter(|w| w.as_ref().unwrap().outcome.is_failed())
        .count()
}

/// [`check`] on the scenarios `make(j, load_time_s)`: 11 runs (one full batch and a padded one)
/// with the load at `load_time_s` in every lane (the uniform load path) and every metric, of which
/// at least one but not all diverge; then one batch with the load at `first_s + step_s · j` in
/// lane `j` (the per-lane load path): core metrics, some optional groups, and every metric of
/// runs that do not share their metrics' configuration.
fn check_batches(
    make: impl Fn(usize, f64) -> Scenario,
    load_time_s: f64,
    (first_s, step_s): (f64, f64),
) {
    let scenarios: Vec<Scenario> = (0..11).map(|j| make(j, load_time_s)).collect();
    let failed = check(&scenarios, MetricNeeds::ALL);
    assert!(failed >= 1, "the diverging lane must be covered");
    assert!(failed < scenarios.len());
    let scenarios: Vec<Scenario> = (0..LANES)
        .map(|j| make(j, first_s + step_s * j as f64))
        .collect();
    check(&scenarios, MetricNeeds::CORE);
    // Some of the optional groups, computed for all lanes together (`metrics::MetricLanes`).
    check(
        &scenarios,
        MetricNeeds {
            error_integrals: true,
            control: true,
            settling: true,
            disturbance: true,
            ..MetricNeeds::CORE
        },
    );
    // Runs whose metrics differ in more than the load event (a tracking band of their own):
    // the laws update together, each lane's record goes through its scalar observers.
    let mut varied = scenarios;
    varied[3].metrics.tracking_band_m = 2e-4;
    check(&varied, MetricNeeds::ALL);
}

#[test]
fn batched_runs_equal_single_runs_bit_for_bit() {
    check_batches(variant, 0.2, (0.1, 0.02));
}

/// The same with every step and ramp end strictly inside a sample interval (the batch takes a
/// load that is constant over an interval once per interval, and evaluates it at every
/// right-hand side in the intervals that hold a kink), and a ramp end one tolerance away from a
/// sample instant.
#[test]
fn batched_runs_equal_single_runs_with_kinks_inside_intervals() {
    check_batches(variant, 0.200_03, (0.100_07, 0.020_011));
    check_batches(variant, 0.2 - 1e-3 + 1e-13, (0.1 - 1e-3 - 1e-13, 0.02));
}

/// The two-chamber model in lockstep: every lane equals its scalar run bit for bit (drawn
/// parameters, load instants, realistic sensing, a diverging lane).
#[test]
fn batched_two_chamber_runs_equal_single_runs_bit_for_bit() {
    let two_chamber = |j: usize, load_time_s: f64| {
        let mut s = variant(j, load_time_s);
        s.plant.model = PlantModelKind::Twochamber;
        s.duration_s = 0.3;
        s.uncertainty.coulomb_friction = 0.5 + 0.1 * j as f64;
        if j == 5 {
            // An oil column far too stiff for 4 RK4 substeps at 10 kHz: the lane diverges.
            s.plant.twochamber.bulk_modulus_pa = 1e15;
        }
        s
    };
    check_batches(two_chamber, 0.15, (0.1, 0.01));
}

#[test]
fn unsupported_scenarios_say_why_and_still_agree() {
    let mut ideal = variant(3, 0.2);
    ideal.disturbance = vec![DisturbanceSpec::LoadStep {
        time_s: 0.2,
        force_n: 500.0,
        ramp_s: 0.0,
    }];
    let q = PreparedScenario::new(&ideal).unwrap();
    assert!(lockstep_unsupported(&q).unwrap().contains("load"));
    let mut s = variant(2, 0.2);
    s.plant.model = PlantModelKind::Twochamber;
    let p = PreparedScenario::new(&s).unwrap();
    assert_eq!(lockstep_unsupported(&p), None);
    // Two-chamber lanes of different structure (end stops off in one) cannot share a batch.
    let mut t = s.clone();
    t.plant.twochamber.end_stops = false;
    let t = PreparedScenario::new(&t).unwrap();
    let r = PreparedScenario::new(&variant(4, 0.2)).unwrap();
    // Mixed models, an unsupported load, mixed structures: everything falls back, with the
    // same results.
    for lanes in [
        vec![(&p, 0), (&q, 1), (&r, 2), (&r, 0)],
        vec![(&p, 0), (&r, 1)],
        vec![(&p, 0), (&t, 1), (&p, 2)],
    ] {
        let got = run_lockstep(&lanes, MetricNeeds::CORE);
        for ((p, i), got) in lanes.iter().zip(&got) {
            let want = run_classified_prepared(p, *i, MetricNeeds::CORE);
            assert_eq!(format!("{got:?}"), format!("{want:?}"));
        }
    }
}
