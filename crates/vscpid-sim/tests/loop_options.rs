//! `[sensing]`'s loop options: the delay of whole samples between a controller output and its
//! application, and the acceleration estimated from the measured chamber pressures; checked on
//! the scalar run, the stepper, the lockstep batch and the scenario's validation.

use vscpid_sim::batch::{lockstep_unsupported, run_classified_prepared, run_lockstep};
use vscpid_sim::scenario::{ControllerSpec, PidSpec, PlantModelKind};
use vscpid_sim::sensing::{AccelerationSource, SensingSpec};
use vscpid_sim::{builtin, CsvWriter, MetricNeeds, PreparedScenario, Recorder, SampleRecord};
use vscpid_sim::{Scenario, ScenarioSimulation};

/// `paper-static`, 0.2 s, with one proportional controller (`kp` only) and ideal sensing
/// delayed by `delay` samples.
fn proportional(delay: u32) -> Scenario {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.2;
    s.controllers = vec![ControllerSpec::Pid(PidSpec {
        name: "P".into(),
        kp: 1000.0,
        ki: 0.0,
        kd: 0.0,
        ..PidSpec::default()
    })];
    s.sensing = SensingSpec::Ideal {
        delay_samples: delay,
        acceleration: AccelerationSource::Differentiate,
    };
    s
}

fn records(s: &Scenario, index: usize) -> Vec<SampleRecord> {
    let p = PreparedScenario::new(s).unwrap();
    let mut rec = Recorder::default();
    p.run(index, MetricNeeds::ALL, &mut [&mut rec]).unwrap();
    rec.records
}

/// Within one run, the spool command applied at sample `k` is the controller output of sample
/// `k - d` (times the output unit), bit for bit, and 0 (valve closed) before the first output
/// arrives; without a delay it is the output of the same sample.
#[test]
fn a_delay_of_d_samples_shifts_the_applied_command_by_d() {
    for d in [0_usize, 1, 2, 7] {
        let s = proportional(d as u32);
        let unit = s.controller.output_unit.spool_m_per_unit();
        let rec = records(&s, 0);
        assert_eq!(rec.len(), 2001);
        for (k, r) in rec.iter().enumerate() {
            let want = if k < d {
                0.0
            } else {
                rec[k - d].control.u * unit
            };
            assert_eq!(
                r.spool_command_m.to_bits(),
                want.to_bits(),
                "d = {d}, k = {k}"
            );
        }
        // The controller acts from the first sample (a 20 mm step at t = 0).
        assert!(rec[0].control.u.abs() > 0.0);
    }
    // The plant feels the delay: the delayed loop moves later.
    let (now, late) = (records(&proportional(0), 0), records(&proportional(2), 0));
    assert!(late[2].plant.position_m.abs() < now[2].plant.position_m.abs());
    assert_ne!(now.last().unwrap().plant, late.last().unwrap().plant);
}

/// The stepper (the FMU's loop) gives the run's bits with a delay and the pressure-based
/// acceleration.
#[test]
fn the_stepper_runs_the_same_delayed_loop() {
    for s in [proportional(3), pressures_ideal(), pressures_realistic()] {
        let want = records(&s, 0);
        let p = PreparedScenario::new(&s).unwrap();
        let mut sim = ScenarioSimulation::new(&p, 0).unwrap();
        let mut got = Vec::new();
        while !sim.is_finished() {
            got.push(sim.step().unwrap());
        }
        assert_eq!(got, want);
    }
}

/// `paper-dynamic` on the two-chamber plant, 0.2 s, VSCPID first, ideal sensing with the
/// acceleration from the pressures.
fn pressures_ideal() -> Scenario {
    let mut s = builtin("paper-dynamic").unwrap();
    s.duration_s = 0.2;
    s.plant.model = PlantModelKind::Twochamber;
    s.controllers.rotate_left(2);
    assert_eq!(s.controllers[0].name(), "VSCPID");
    s.sensing = SensingSpec::Ideal {
        delay_samples: 0,
        acceleration: AccelerationSource::Pressures,
    };
    s
}

/// [`pressures_ideal`] with realistic sensing: noisy position and pressures, a delay of 1.
fn pressures_realistic() -> Scenario {
    let mut s = pressures_ideal();
    s.sensing = SensingSpec::Realistic {
        position_noise_std_m: 1e-6,
        position_resolution_m: 1e-6,
        estimator_bandwidth_hz: 200.0,
        pressure_sensing: true,
        pressure_noise_std_pa: 1e4,
        seed: 3,
        delay_samples: 1,
        acceleration: AccelerationSource::Pressures,
    };
    s
}

/// `(A1·p1 − A2·p2 − B·ẏ − K·y)/M` with the scenario's `[plant.twochamber]` values, by hand.
fn by_hand(s: &Scenario, p1: f64, p2: f64, v: f64, y: f64) -> f64 {
    let t = &s.plant.twochamber;
    (t.cap_area_m2 * p1
        - t.rod_side_area_m2 * p2
        - t.viscous_damping_n_s_per_m * v
        - t.stiffness_n_per_m * y)
        / t.mass_kg
}

/// The pressure-based acceleration estimate equals a hand computation from the recorded
/// pressures: from the run's CSV (ideal sensing: the measured pressures are the `p1_pa`,
/// `p2_pa` columns), and from the records' noisy measured pressures (realistic sensing).
#[test]
fn the_pressure_based_acceleration_is_the_force_balance_of_the_recorded_pressures() {
    let s = pressures_ideal();
    let p = PreparedScenario::new(&s).unwrap();
    let mut csv = CsvWriter::new(Vec::new());
    p.run(0, MetricNeeds::ALL, &mut [&mut csv]).unwrap();
    let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ip1, ip2) = (col("p1_pa"), col("p2_pa"));
    let (iy, iv, ia) = (
        col("measured_position_m"),
        col("measured_velocity_m_s"),
        col("measured_acceleration_m_s2"),
    );
    let (itrue, mut rows, mut differs) = (col("acceleration_m_s2"), 0, 0);
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let want = by_hand(&s, v[ip1], v[ip2], v[iv], v[iy]);
        assert_eq!(v[ia].to_bits(), want.to_bits(), "row {rows}: {line}");
        rows += 1;
        // Not the plant's own acceleration (friction, load and end stops are not in the
        // design model).
        if v[ia] != v[itrue] {
            differs += 1;
        }
    }
    assert_eq!(rows, 2001);
    assert!(differs > 1000, "{differs}");

    let s = pressures_realistic();
    let rec = records(&s, 0);
    for r in &rec {
        let m = &r.measured;
        let (p1, p2) = (m.cap_pressure_pa.unwrap(), m.rod_pressure_pa.unwrap());
        // The pressures are noisy: not the plant's.
        assert_ne!(p1, r.plant.cap_pressure_pa.unwrap());
        let want = by_hand(&s, p1, p2, m.velocity_m_s, m.position_m);
        assert_eq!(m.acceleration_m_s2.to_bits(), want.to_bits());
    }
}

/// A small study with a delay of 2 samples (and one with the pressure-based acceleration)
/// gives the same per-run results batched and one by one.
#[test]
fn delayed_runs_batched_equal_scalar_runs() {
    let studies: [Box<dyn Fn(usize) -> Scenario>; 2] = [
        Box::new(|j| {
            let mut s = builtin("paper-dynamic").unwrap();
            s.duration_s = 0.3;
            s.uncertainty.mass = 0.8 + 0.05 * j as f64;
            s.sensing = SensingSpec::Ideal {
                delay_samples: 2,
                acceleration: AccelerationSource::Differentiate,
            };
            if j % 3 == 1 {
                s.sensing = SensingSpec::Realistic {
                    position_noise_std_m: 1e-6,
                    position_resolution_m: 1e-6,
                    estimator_bandwidth_hz: 200.0,
                    pressure_sensing: false,
                    pressure_noise_std_pa: 1e4,
                    seed: j as u64,
                    delay_samples: 2,
                    acceleration: AccelerationSource::Differentiate,
                };
            }
            s
        }),
        Box::new(|j| {
            let mut s = pressures_ideal();
            s.uncertainty.mass = 0.8 + 0.05 * j as f64;
            if j % 3 == 1 {
                s = pressures_realistic();
                s.uncertainty.bulk_modulus = 0.9 + 0.02 * j as f64;
            }
            s
        }),
    ];
    for make in &studies {
        let prepared: Vec<PreparedScenario> = (0..5)
            .map(|j| PreparedScenario::new(&make(j)).unwrap())
            .collect();
        // They run in lanes (the plants integrated together; each lane's sample ends in the
        // loop's own code).
        for p in &prepared {
            assert_eq!(lockstep_unsupported(p), None);
        }
        for controller in 0..3 {
            let lanes: Vec<(&PreparedScenario, usize)> =
                prepared.iter().map(|p| (p, controller)).collect();
            let batched = run_lockstep(&lanes, MetricNeeds::ALL);
            for (j, ((p, i), got)) in lanes.iter().zip(&batched).enumerate() {
                let want = run_classified_prepared(p, *i, MetricNeeds::ALL);
                // `Debug` prints every f64 in its shortest round-trip form: equal text, equal
                // bits.
                assert_eq!(format!("{got:?}"), format!("{want:?}"), "lane {j}");
            }
        }
    }
    // The delay changes the runs (the study above is not the undelayed one).
    let mut plain = builtin("paper-dynamic").unwrap();
    plain.duration_s = 0.3;
    let mut delayed = plain.clone();
    delayed.sensing = SensingSpec::Ideal {
        delay_samples: 2,
        acceleration: AccelerationSource::Differentiate,
    };
    let a = PreparedScenario::new(&plain).unwrap().run_all().unwrap();
    let b = PreparedScenario::new(&delayed).unwrap().run_all().unwrap();
    assert_ne!(a[0].metrics.rmse_m, b[0].metrics.rmse_m);
}

fn err(text: &str) -> String {
    Scenario::from_toml_str(text).unwrap_err().to_string()
}

#[test]
fn out_of_range_options_are_refused_naming_their_key() {
    let e = err("[sensing]\nkind = \"ideal\"\ndelay_samples = 1001\n");
    assert!(e.contains("sensing.delay_samples = 1001"), "{e}");
    assert!(e.contains("[0, 1000]"), "{e}");
    let e = err("[sensing]\nkind = \"realistic\"\ndelay_samples = 5000\n");
    assert!(e.contains("sensing.delay_samples = 5000"), "{e}");
    for bad in ["-1", "2.5", "\"2\""] {
        let e = err(&format!(
            "[sensing]\nkind = \"ideal\"\ndelay_samples = {bad}\n"
        ));
        assert!(e.contains("delay_samples"), "{e}");
    }
    let e = err("[sensing]\nkind = \"ideal\"\nacceleration = \"integrate\"\n");
    assert!(
        e.contains("`integrate`, expected `differentiate` or `pressures`"),
        "{e}"
    );
    // The paper model has no chamber pressures.
    let e = err("[sensing]\nkind = \"ideal\"\nacceleration = \"pressures\"\n");
    assert!(
        e.contains("sensing.acceleration") && e.contains("twochamber"),
        "{e}"
    );
    // Realistic sensing must measure them.
    let e = err(
        "[plant]\nmodel = \"twochamber\"\n[sensing]\nkind = \"realistic\"\n\
         acceleration = \"pressures\"\n",
    );
    assert!(
        e.contains("sensing.acceleration") && e.contains("pressure_sensing"),
        "{e}"
    );
    // The continuous reading measures ideally, at once.
    let e =
        err("[sample]\nmode = \"continuous\"\n[sensing]\nkind = \"ideal\"\ndelay_samples = 1\n");
    assert!(e.contains("sample.mode"), "{e}");
    // The bounds and the defaults are accepted; a dump writes the options only when set.
    let s = Scenario::from_toml_str("[sensing]\nkind = \"ideal\"\ndelay_samples = 1000\n").unwrap();
    assert_eq!(s.sensing.delay_samples(), 1000);
    assert!(s.to_toml_string().contains("delay_samples = 1000"));
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
    let s = Scenario::from_toml_str(
        "[plant]\nmodel = \"twochamber\"\n[sensing]\nkind = \"realistic\"\n\
         pressure_sensing = true\nacceleration = \"pressures\"\ndelay_samples = 0\n",
    )
    .unwrap();
    assert_eq!(s.sensing.acceleration(), AccelerationSource::Pressures);
    let text = s.to_toml_string();
    assert!(text.contains("acceleration = \"pressures\""), "{text}");
    assert!(!text.contains("delay_samples"), "{text}");
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
    assert!(!Scenario::default()
        .to_toml_string()
        .contains("delay_samples"));
}
