//! The prepared scenario, the stepper, the builder and the bounded file read, each checked
//! against an independent path to the same answer (the one-call run, the 8-argument runner, an
//! equivalent scenario).

use std::sync::Arc;

use vscpid_control::{ControlLaw, ControlOutput, Fault, TrackingSignals};
use vscpid_plant::{Plant, PlantInput, PlantOutputs};
use vscpid_sim::disturbance::DisturbanceSpec;
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::{PlantModelKind, MAX_SCENARIO_FILE_BYTES};
use vscpid_sim::sensing::SensingSpec;
use vscpid_sim::*;

fn short(name: &str) -> Scenario {
    let mut s = builtin(name).unwrap();
    s.duration_s = 0.3;
    s
}

/// A two-chamber scenario with a friction change (a plant schedule), realistic sensing (a
/// seeded, stateful sensor) and a load step: every per-run state a prepared scenario must reset.
fn stateful() -> Scenario {
    let mut s = short("paper-dynamic");
    s.plant.model = PlantModelKind::Twochamber;
    s.sensing = SensingSpec::Realistic {
        position_noise_std_m: 1e-6,
        position_resolution_m: 1e-6,
        estimator_bandwidth_hz: 200.0,
        pressure_sensing: true,
        pressure_noise_std_pa: 1e4,
        seed: 7,
        delay_samples: 0,
        acceleration: vscpid_sim::sensing::AccelerationSource::Differentiate,
    };
    s.disturbance = vec![
        DisturbanceSpec::LoadStep {
            time_s: 0.1,
            force_n: 2000.0,
            ramp_s: 1e-3,
        },
        DisturbanceSpec::FrictionChange {
            time_s: 0.15,
            factor: 3.0,
            coulomb_friction_n: 100.0,
            velocity_scale_m_s: 0.01,
        },
    ];
    s
}

fn records(p: &PreparedScenario, index: usize) -> Vec<SampleRecord> {
    let mut rec = Recorder::default();
    p.run(index, MetricNeeds::ALL, &mut [&mut rec]).unwrap();
    rec.records
}

#[test]
fn prepared_runs_equal_one_call_runs_and_repeat_exactly() {
    for s in [short("paper-static"), short("paper-dynamic"), stateful()] {
        let prepared = PreparedScenario::new(&s).unwrap();
        assert_eq!(prepared.controller_count(), s.controllers.len());
        for i in 0..s.controllers.len() {
            let mut rec = Recorder::default();
            let once = run_scenario(&s, i, &mut [&mut rec]).unwrap();
            // Twice from the same prepared scenario: the controller and sensor start afresh.
            for _ in 0..2 {
                let mut again = Recorder::default();
                let p = prepared
                    .run(i, MetricNeeds::ALL, &mut [&mut again])
                    .unwrap();
                // Debug prints NaN as NaN: the strings compare every metric, undefined ones too.
                assert_eq!(format!("{p:?}"), format!("{once:?}"), "{} #{i}", s.name);
                assert_eq!(again.records, rec.records, "{} #{i}", s.name);
            }
        }
        let all = prepared.run_all().unwrap();
        assert_eq!(format!("{all:?}"), format!("{:?}", run_all(&s).unwrap()));
    }
}

#[test]
fn a_prepared_scenario_reads_its_csv_reference_once() {
    let dir = std::env::temp_dir().join(format!("vscpid-prepared-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("ref.csv");
    std::fs::write(
        &csv,
        "time_s,position_m\n0,0\n0.1,0.01\n0.2,0.01\n0.3,0.0\n",
    )
    .unwrap();
    let mut s = short("paper-static");
    s.reference = ReferenceSpec::Csv {
        path: csv.display().to_string(),
    };
    let prepared = PreparedScenario::new(&s).unwrap();
    let before = records(&prepared, 2);
    // With the file gone, the one-call run fails (it reads the file) but the prepared
    // scenario runs on, from the table it read.
    std::fs::remove_file(&csv).unwrap();
    assert!(matches!(
        run_scenario(&s, 2, &mut []),
        Err(SimError::Scenario(ScenarioError::File {
            key: "reference.path",
            ..
        }))
    ));
    assert_eq!(records(&prepared, 2), before);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn stepping_a_prepared_scenario_gives_the_run_bit_for_bit() {
    let s = stateful();
    let prepared = Arc::new(PreparedScenario::new(&s).unwrap());
    for i in 0..s.controllers.len() {
        let expected = records(&prepared, i);
        let stats = prepared.run(i, MetricNeeds::CORE, &mut []).unwrap().stats;
        // Owned (an `Arc`, as a front end keeps it) and borrowed steppers.
        let mut owned = ScenarioSimulation::new(Arc::clone(&prepared), i).unwrap();
        let mut borrowed = prepared.simulation(i).unwrap();
        assert_eq!(owned.time_s(), 0.0);
        assert_eq!(owned.state().len(), 6);
        let mut k = 0usize;
        while !owned.is_finished() {
            let a = owned.step().unwrap();
            let b = borrowed.step().unwrap();
            assert_eq!(a, expected[k], "#{i} k={k}");
            assert_eq!(b, expected[k], "#{i} k={k}");
            assert_eq!(owned.time_s(), a.time_s);
            assert_eq!(owned.next_sample(), k as u64 + 1);
            k += 1;
        }
        assert_eq!(k, expected.len());
        assert!(borrowed.is_finished());
        assert_eq!(owned.stats(), stats);
        assert_eq!(owned.last_sample(), 3000);
        // Past the end: an error, not a panic or a silent extra sample.
        assert!(matches!(
            owned.step(),
            Err(SimError::Finished { final_time_s }) if final_time_s == 0.3
        ));
    }
}

#[test]
fn an_external_load_equals_the_same_load_as_a_scenario_step() {
    // A load step at t = 0 with no ramp is `FL = F`, `FL' = 0` throughout (and the paper
    // model's rest state does not depend on the load): the same loop as a held external force.
    let force_n = 1500.0;
    let mut with_step = short("paper-dynamic");
    with_step.disturbance = vec![DisturbanceSpec::LoadStep {
        time_s: 0.0,
        force_n,
        ramp_s: 0.0,
    }];
    let mut without = with_step.clone();
    without.disturbance.clear();
    let expected = records(&PreparedScenario::new(&with_step).unwrap(), 2);
    let prepared = PreparedScenario::new(&without).unwrap();
    let mut sim = prepared.simulation(2).unwrap();
    sim.set_load_force_n(Some(force_n));
    let mut got = Vec::new();
    while !sim.is_finished() {
        got.push(sim.step().unwrap());
    }
    assert_eq!(got, expected);
    // And without the override it is the unloaded loop, which differs.
    assert_ne!(records(&prepared, 2), expected);
}

#[test]
fn an_external_reference_equals_the_same_reference_in_the_scenario() {
    let mut constant = short("paper-static");
    constant.reference = ReferenceSpec::Constant { position_m: 0.01 };
    let expected = records(&PreparedScenario::new(&constant).unwrap(), 0);
    let prepared = PreparedScenario::new(&short("paper-dynamic")).unwrap();
    let mut sim = prepared.simulation(0).unwrap();
    sim.set_reference(Some(ReferenceSample::at_rest(0.01)));
    let mut got = Vec::new();
    while !sim.is_finished() {
        got.push(sim.step().unwrap());
    }
    assert_eq!(got, expected);
}

/// `x' = v`, `v' = (k·xv - v)/τ`: a velocity-controlled axis (the spool sets the velocity).
#[derive(Clone, Copy)]
struct Axis {
    gain_m_s_per_m: f64,
    tau_s: f64,
}

impl Plant<2> for Axis {
    fn name(&self) -> &'static str {
        "axis"
    }
    fn state_names(&self) -> [&'static str; 2] {
        ["x", "v"]
    }
    fn rest_state(&self, position_m: f64, _: f64) -> [f64; 2] {
        [position_m, 0.0]
    }
    fn derivatives(&self, _: f64, x: &[f64; 2], input: &PlantInput, dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = (self.gain_m_s_per_m * input.spool_command_m - x[1]) / self.tau_s;
    }
    fn outputs(&self, x: &[f64; 2], input: &PlantInput) -> PlantOutputs {
        PlantOutputs {
            position_m: x[0],
            velocity_m_s: x[1],
            acceleration_m_s2: (self.gain_m_s_per_m * input.spool_command_m - x[1]) / self.tau_s,
            ..PlantOutputs::default()
        }
    }
}

/// `u = kp (r - y)`.
#[derive(Clone, Copy)]
struct Proportional(f64);

impl ControlLaw<f64> for Proportional {
    fn update(&mut self, s: &TrackingSignals<f64>, _: f64) -> ControlOutput<f64> {
        let mut out = ControlOutput::safe(Fault::None);
        out.u = self.0 * (s.reference_position - s.position);
        out
    }
    fn reset(&mut self) {}
}

#[test]
fn the_builder_is_the_runner_with_defaults() {
    let plant = Axis {
        gain_m_s_per_m: 20.0,
        tau_s: 0.01,
    };
    let reference = Reference::Step {
        time_s: 0.0,
        initial_m: 0.0,
        height_m: 0.01,
    };
    let mut rec = Recorder::default();
    let built = ClosedLoop::builder()
        .plant(plant)
        .controller(Proportional(5.0))
        .reference(reference.clone())
        .duration_s(0.2)
        .run(&mut [&mut rec])
        .unwrap();
    // The documented defaults, given to the 8-argument runner.
    let mut direct = Recorder::default();
    let stats = run(
        &[PlantPhase {
            start_s: f64::NEG_INFINITY,
            plant,
        }],
        [0.0, 0.0],
        &reference,
        &Disturbance::none(),
        &mut Sensing::Ideal,
        &mut Proportional(5.0),
        &RunConfig {
            sample_rate_hz: 10_000.0,
            substeps: 4,
            duration_s: 0.2,
            output_unit: OutputUnit::Millimetre,
        },
        &mut [&mut direct],
    )
    .unwrap();
    assert_eq!(built.stats, stats);
    assert_eq!(rec.records, direct.records);
    assert_eq!(built.stats.samples, 2001);
    // `u` in mm: the spool command is 1e-3 u.
    let s = &rec.records[10];
    assert_eq!(s.spool_command_m, s.control.u * 1e-3);
    // The metrics are those of the records: RMSE from the recorded errors.
    let n = rec.records.len() as f64;
    let rmse = (rec.records.iter().map(|r| r.error_m().powi(2)).sum::<f64>() / n).sqrt();
    assert!(
        (built.metrics.rmse_m - rmse).abs() <= 1e-12 * rmse,
        "{rmse}"
    );
}

#[test]
fn the_builder_rejects_a_bad_configuration_and_reports_a_blow_up() {
    let plant = Axis {
        gain_m_s_per_m: 20.0,
        tau_s: 0.01,
    };
    let bad = ClosedLoop::builder()
        .plant(plant)
        .controller(Proportional(1.0))
        .rate_hz(0.0)
        .run(&mut []);
    assert!(matches!(
        bad,
        Err(SimError::InvalidConfig {
            field: "sample_rate_hz",
            ..
        })
    ));
    // A huge gain at a slow rate: the sampled loop is unstable and the state overflows.
    let mut sim_setup = ClosedLoop::builder()
        .plant(plant)
        .controller(Proportional(1e9))
        .reference(Reference::Constant { position_m: 1.0 })
        .rate_hz(100.0)
        .duration_s(100.0);
    sim_setup = sim_setup.output_unit(OutputUnit::Metre);
    let mut sim = sim_setup.simulation().unwrap();
    let err = loop {
        match sim.step() {
            Ok(_) => assert!(!sim.is_finished(), "finished without blowing up"),
            Err(e) => break e,
        }
    };
    assert!(
        matches!(err, SimError::NonFinite { plant: "axis", .. }),
        "{err}"
    );
    assert!(sim.has_failed());
    assert!(matches!(sim.step(), Err(SimError::Finished { .. })));
}

fn temp_file(name: &str, contents: &[u8]) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("vscpid-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

fn load_err(path: &std::path::Path) -> String {
    match Scenario::from_toml_file(path) {
        Ok(s) => panic!("{} accepted: {s:?}", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn scenario_files_are_bounded_regular_and_say_what_they_are() {
    // A device that never ends: refused before reading, at once.
    let t = std::time::Instant::now();
    let e = load_err(std::path::Path::new("/dev/zero"));
    assert!(e.contains("not a regular file"), "{e}");
    assert!(t.elapsed().as_secs_f64() < 1.0);
    // A folder.
    let e = load_err(&std::env::temp_dir());
    assert!(e.contains("not a regular file"), "{e}");
    // One byte over the limit (a valid scenario padded with a comment).
    let mut big = "name = \"big\"\nduration_s = 1.0\n#"
        .to_string()
        .into_bytes();
    big.resize(MAX_SCENARIO_FILE_BYTES as usize + 1, b'x');
    let p = temp_file("big.toml", &big);
    let e = load_err(&p);
    assert!(e.contains("big.toml"), "{e}");
    assert!(e.contains("larger than the 1 MiB limit"), "{e}");
    // At the limit it is read.
    big.truncate(MAX_SCENARIO_FILE_BYTES as usize);
    let p = temp_file("at-limit.toml", &big);
    assert_eq!(Scenario::from_toml_file(&p).unwrap().name, "big");
    // Empty, or without one of the keys that say what it is.
    for (file, text, missing) in [
        ("empty.toml", "", "`name`"),
        ("no-duration.toml", "name = \"x\"\n", "`duration_s`"),
        ("no-name.toml", "duration_s = 1.0\n", "`name`"),
        (
            "other.toml",
            "[package]\nname = \"x\"\n",
            "unknown field `package`",
        ),
    ] {
        let e = load_err(&temp_file(file, text.as_bytes()));
        assert!(e.contains(missing), "{file}: {e}");
    }
    // Not UTF-8.
    let e = load_err(&temp_file(
        "latin1.toml",
        b"name = \"caf\xe9\"\nduration_s = 1.0\n",
    ));
    assert!(e.contains("UTF-8"), "{e}");
    // What `to_toml_string` writes is a valid file, for every built-in.
    for name in builtin_names() {
        let s = builtin(name).unwrap();
        let p = temp_file(&format!("{name}.toml"), s.to_toml_string().as_bytes());
        let mut back = Scenario::from_toml_file(&p).unwrap();
        back.base_dir = None;
        assert_eq!(back, s);
    }
    std::fs::remove_dir_all(
        std::env::temp_dir().join(format!("vscpid-load-{}", std::process::id())),
    )
    .unwrap();
}

/// An observer that asks to stop ends a run at the next check with `SimError::Interrupted`,
/// after a whole number of checks' worth of samples, long before the end.
#[test]
fn an_observer_can_interrupt_a_run() {
    struct StopAt(u64, u64);
    impl Observer for StopAt {
        fn on_sample(&mut self, s: &SampleRecord) {
            self.1 = s.step;
        }
        fn interrupted(&self) -> bool {
            self.1 >= self.0
        }
    }
    let s = short("paper-dynamic");
    let mut stop = StopAt(1500, 0);
    let e = run_scenario(&s, 0, &mut [&mut stop]).unwrap_err();
    let every = vscpid_sim::observer::INTERRUPT_CHECK_SAMPLES;
    let expected = 1500u64.div_ceil(every) * every;
    assert_eq!(stop.1, expected, "{e}");
    let SimError::Interrupted { time_s } = e else {
        panic!("{e:?}");
    };
    assert!((time_s - expected as f64 / s.sample.rate_hz).abs() < 1e-12);
}
