//! The instance logic against the library's own runs: the loop part equals `run_scenario`
//! sample for sample, the plant part driven by the controller part (a Gauss–Seidel master)
//! reproduces it, and bad values are reported with the scenario validation's words.

use vscpid_fmu::controller::controller_vr;
use vscpid_fmu::looped::FIRST_OUTPUT_VR;
use vscpid_fmu::variable::Value;
use vscpid_fmu::vars::plant_vr;
use vscpid_fmu::{FmuConfig, Instance, Part, Status};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{builtin, run_scenario, Recorder, Scenario};

fn scenario(model: PlantModelKind, duration_s: f64) -> Scenario {
    let mut s = builtin("paper-dynamic").unwrap();
    s.plant.model = model;
    s.duration_s = duration_s;
    s
}

fn real(fmu: &mut Instance, vr: u32) -> f64 {
    match fmu.get(vr, "Real").unwrap() {
        Value::Real(x) => x,
        other => panic!("{other:?}"),
    }
}

fn initialized(config: FmuConfig) -> Instance {
    let mut fmu = Instance::new(config);
    fmu.setup_experiment(0.0, None).unwrap();
    fmu.enter_initialization().unwrap();
    fmu.exit_initialization().unwrap();
    fmu
}

fn recorded(s: &Scenario, controller: usize) -> Recorder {
    let mut rec = Recorder::default();
    run_scenario(s, controller, &mut [&mut rec]).unwrap();
    rec
}

#[test]
fn loop_part_equals_run_scenario_sample_for_sample() {
    for model in [PlantModelKind::Paper, PlantModelKind::Twochamber] {
        let s = scenario(model, 0.3);
        let rec = recorded(&s, 2);
        let mut fmu = initialized(FmuConfig::new(&s, Part::Loop, Some("VSCPID")).unwrap());
        let ts = 1e-4;
        // Steps of 1, 2 and 3 samples.
        let mut k = 0usize;
        let mut m = 1;
        while k < rec.records.len() {
            let r = &rec.records[k];
            assert_eq!(real(&mut fmu, FIRST_OUTPUT_VR), r.time_s);
            assert_eq!(
                real(&mut fmu, FIRST_OUTPUT_VR + 3),
                r.plant.position_m,
                "{model:?} k={k}"
            );
            assert_eq!(real(&mut fmu, FIRST_OUTPUT_VR + 7), r.control.u);
            assert_eq!(real(&mut fmu, FIRST_OUTPUT_VR + 13), r.load_force_n);
            if k + m >= rec.records.len() {
                break;
            }
            fmu.do_step(k as f64 * ts, m as f64 * ts).unwrap();
            k += m;
            m = m % 3 + 1;
        }
        // Past the end: refused, the loop says it is terminated.
        let end = (rec.records.len() - 1) as f64 * ts;
        let mut at_end = Instance::clone(&fmu);
        while at_end.time() + 0.5 * ts < end {
            let t = at_end.time();
            at_end.do_step(t, ts).unwrap();
        }
        let e = at_end.do_step(end, ts).unwrap_err();
        assert_eq!(e.status, Status::Discard);
        assert!(
            e.message.contains("past the scenario's last sample"),
            "{}",
            e.message
        );
        assert!(at_end.terminated());
    }
}

#[test]
fn loop_part_refuses_steps_that_are_not_whole_samples() {
    let s = scenario(PlantModelKind::Paper, 0.1);
    let mut fmu = initialized(FmuConfig::new(&s, Part::Loop, None).unwrap());
    let e = fmu.do_step(0.0, 1.5e-4).unwrap_err();
    assert_eq!(e.status, Status::Error);
    assert!(
        e.message
            .contains("multiple of the scenario's sample period 0.0001 s"),
        "{}",
        e.message
    );
}

#[test]
fn stop_time_sets_the_loop_duration() {
    let s = scenario(PlantModelKind::Paper, 0.01);
    let mut fmu = Instance::new(FmuConfig::new(&s, Part::Loop, None).unwrap());
    fmu.setup_experiment(0.0, Some(0.02)).unwrap();
    fmu.enter_initialization().unwrap();
    fmu.exit_initialization().unwrap();
    for k in 0..200 {
        fmu.do_step(k as f64 * 1e-4, 1e-4).unwrap();
    }
    assert_eq!(real(&mut fmu, FIRST_OUTPUT_VR), 0.02);
    let mut longer = s.clone();
    longer.duration_s = 0.02;
    let rec = recorded(&longer, 2);
    assert_eq!(
        real(&mut fmu, FIRST_OUTPUT_VR + 3),
        rec.records[200].plant.position_m
    );
}

/// A Gauss–Seidel master over the plant and controller parts: at each sample the controller
/// takes the reference and the plant's outputs and steps, then the plant steps under its `u`.
/// A Gauss–Seidel master of the plant and controller parts; `with_rate`: it also sets the
/// load's rate `load_force_rate_n_per_s` (else the load force alone, as FMI masters do).
fn co_simulate(s: &Scenario, controller: &str, with_rate: bool) -> Vec<f64> {
    let reference = s.build_reference().unwrap();
    let disturbance = s.build_disturbance();
    let (f0, _) = disturbance.evaluate(&Default::default());
    // The plant starts at rest holding the load set before the end of initialization.
    let mut plant = Instance::new(FmuConfig::new(s, Part::Plant, None).unwrap());
    plant.enter_initialization().unwrap();
    plant.set(plant_vr::LOAD_FORCE, Value::Real(f0)).unwrap();
    plant.exit_initialization().unwrap();
    let mut ctrl = initialized(FmuConfig::new(s, Part::Controller, Some(controller)).unwrap());
    let ts = 1.0 / s.sample.rate_hz;
    let last = s.run_config().last_sample();
    let mut positions = Vec::new();
    for k in 0..=last {
        // The master's grid t_k = k Ts and steps h_k = t_{k+1} - t_k (as FMPy computes them):
        // then t_k + h_k is t_{k+1} exactly (Sterbenz), the instants the loop integrates between.
        let t = k as f64 * ts;
        let h = (k + 1) as f64 * ts - t;
        let (f, df) = disturbance.evaluate(&vscpid_sim::disturbance::LoadContext {
            time_s: t,
            ..Default::default()
        });
        plant.set(plant_vr::LOAD_FORCE, Value::Real(f)).unwrap();
        if with_rate {
            plant
                .set(plant_vr::LOAD_FORCE_RATE, Value::Real(df))
                .unwrap();
        }
        let y = [
            real(&mut plant, plant_vr::POSITION),
            real(&mut plant, plant_vr::VELOCITY),
            real(&mut plant, plant_vr::ACCELERATION),
        ];
        let r = reference.sample(t);
        let inputs = [
            r.position_m,
            r.velocity_m_s,
            r.acceleration_m_s2,
            r.jerk_m_s3,
            y[0],
            y[1],
            y[2],
        ];
        for (i, x) in inputs.iter().enumerate() {
            ctrl.set(controller_vr::FIRST_INPUT + i as u32, Value::Real(*x))
                .unwrap();
        }
        ctrl.do_step(t, h).unwrap();
        let u = real(&mut ctrl, controller_vr::U);
        positions.push(y[0]);
        if k < last {
            let spool = u * s.controller.output_unit.spool_m_per_unit();
            plant
                .set(plant_vr::SPOOL_COMMAND, Value::Real(spool))
                .unwrap();
            plant.do_step(t, h).unwrap();
        }
    }
    positions
}

fn worst(positions: &[f64], rec: &Recorder, samples: usize) -> f64 {
    assert_eq!(positions.len(), rec.records.len());
    positions
        .iter()
        .zip(&rec.records)
        .take(samples)
        .map(|(y, r)| (y - r.plant.position_m).abs())
        .fold(0.0, f64::max)
}

#[test]
fn plant_driven_by_the_controller_part_reproduces_the_loop() {
    // paper-dynamic (load ramp 0 -> 2000 N over [1, 1.001] s) on the two-chamber model, whose
    // right-hand side uses the load force only: the first-order hold of the load over each step
    // is the loop's continuous load (a linear ramp between samples), so the trajectories agree.
    for (controller, index) in [("VSCPID", 2), ("PID", 0)] {
        let s = scenario(PlantModelKind::Twochamber, 2.0);
        let w = worst(
            &co_simulate(&s, controller, true),
            &recorded(&s, index),
            usize::MAX,
        );
        assert!(w <= 1e-12, "twochamber {controller}: {w}");
    }
    // The paper model with a constant 2000 N load (held from t = 0).
    let mut s = scenario(PlantModelKind::Paper, 2.0);
    s.disturbance = vec![vscpid_sim::disturbance::DisturbanceSpec::LoadStep {
        time_s: 0.0,
        force_n: 2000.0,
        ramp_s: 0.0,
    }];
    let w = worst(
        &co_simulate(&s, "VSCPID", true),
        &recorded(&s, 2),
        usize::MAX,
    );
    assert!(w <= 1e-12, "paper, constant load: {w}");
    // paper-dynamic on the paper model up to the load ramp. From there the two differ by design:
    // eq. (3) takes FL', and the loop, evaluating the load inside the RK4 stages, sees the ramp's
    // rate already at the last stage of [0.9999, 1] s (t = 1 s exactly), which no master holding
    // inputs from the step's start can give (docs/fmu.md).
    let s = scenario(PlantModelKind::Paper, 1.2);
    let w = worst(&co_simulate(&s, "VSCPID", true), &recorded(&s, 2), 10_001);
    assert!(w <= 1e-12, "paper, before the load: {w}");
}

#[test]
fn a_load_step_given_as_the_force_alone_gives_the_loops_motion() {
    // paper-dynamic with an ideal 2 kN step at 1 s (ramp_s = 0): the master sets the spool and
    // the load force, never its rate. The plant part takes the change of the held load as the
    // jump of the physics (the paper model's y'' by -ΔF/M at a continuous load pressure), as
    // the loop does at the step's instant, so the trajectories agree through the step.
    for (model, controller, index) in [
        (PlantModelKind::Paper, "VSCPID", 2),
        (PlantModelKind::Paper, "PID", 0),
        (PlantModelKind::Twochamber, "VSCPID", 2),
    ] {
        let mut s = scenario(model, 2.0);
        s.disturbance = vec![vscpid_sim::disturbance::DisturbanceSpec::LoadStep {
            time_s: 1.0,
            force_n: 2000.0,
            ramp_s: 0.0,
        }];
        let rec = recorded(&s, index);
        let positions = co_simulate(&s, controller, false);
        let w = worst(&positions, &rec, usize::MAX);
        assert!(w <= 1e-7, "{model:?} {controller}: {w} m");
        // The step moved the rod: the agreement is not that of two runs without a load.
        let mut unloaded = s.clone();
        unloaded.disturbance.clear();
        let free = worst(&positions, &recorded(&unloaded, index), usize::MAX);
        assert!(
            free > 1e3 * w.max(1e-12),
            "{model:?} {controller}: {free} m"
        );
        eprintln!("{model:?} {controller}: max |dy| = {w:.3e} m (load effect {free:.3e} m)");
    }
}

#[test]
fn a_bad_parameter_is_reported_as_the_scenario_validation_reports_it() {
    let s = scenario(PlantModelKind::Paper, 0.1);
    // Independent expectation: the scenario with the same value, validated by vscpid-sim.
    let mut bad = s.clone();
    bad.plant.paper_mut().mass_kg = -1.0;
    let expected = bad.validate().unwrap_err().to_string();
    assert!(expected.contains("plant.paper.mass_kg = -1"), "{expected}");
    for part in [Part::Plant, Part::Loop] {
        let config = FmuConfig::new(&s, part, None).unwrap();
        let vr = config
            .variables()
            .vars
            .iter()
            .find(|v| v.name == "plant.paper.mass_kg")
            .unwrap()
            .vr;
        let mut fmu = Instance::new(config);
        fmu.enter_initialization().unwrap();
        fmu.set(vr, Value::Real(-1.0)).unwrap();
        let e = fmu.exit_initialization().unwrap_err();
        assert_eq!(e.status, Status::Error);
        assert!(e.message.contains(&expected), "{part:?}: {}", e.message);
    }
    let mut bad = s.clone();
    if let vscpid_sim::scenario::ControllerSpec::Vscpid(v) = &mut bad.controllers[2] {
        v.lambda1 = 0.0;
    }
    let expected = bad.validate().unwrap_err().to_string();
    let config = FmuConfig::new(&s, Part::Controller, Some("VSCPID")).unwrap();
    let mut fmu = Instance::new(config);
    fmu.enter_initialization().unwrap();
    fmu.set(1304, Value::Real(0.0)).unwrap(); // controllers[2].lambda1
    let e = fmu.exit_initialization().unwrap_err();
    assert!(e.message.contains(&expected), "{}", e.message);
    assert!(
        e.message.contains("controllers[2].lambda1"),
        "{}",
        e.message
    );
}

#[test]
fn a_plant_step_that_blows_up_is_discarded_and_names_the_state() {
    let s = scenario(PlantModelKind::Paper, 0.1);
    let mut fmu = Instance::new(FmuConfig::new(&s, Part::Plant, None).unwrap());
    fmu.enter_initialization().unwrap();
    fmu.set(plant_vr::SUBSTEPS, Value::Integer(1)).unwrap();
    fmu.exit_initialization().unwrap();
    fmu.set(plant_vr::SPOOL_COMMAND, Value::Real(1e-3)).unwrap();
    // Explicit RK4 with 1 s steps on a plant whose hydraulic eigenvalues are ~1e2–1e3 rad/s.
    let mut t = 0.0;
    for _ in 0..100 {
        let before = real(&mut fmu, plant_vr::POSITION);
        match fmu.do_step(t, 1.0) {
            Ok(()) => t += 1.0,
            Err(e) => {
                assert_eq!(e.status, Status::Discard);
                assert!(e.message.contains("state `"), "{}", e.message);
                assert!(e.message.contains("not finite"), "{}", e.message);
                // The step was not taken.
                assert_eq!(real(&mut fmu, plant_vr::POSITION), before);
                assert_eq!(fmu.time(), t);
                return;
            }
        }
    }
    panic!("no blow-up in 100 steps of 1 s");
}

#[test]
fn non_finite_inputs_and_wrong_references_are_errors() {
    let s = scenario(PlantModelKind::Paper, 0.1);
    let mut fmu = initialized(FmuConfig::new(&s, Part::Controller, None).unwrap());
    let e = fmu
        .set(controller_vr::FIRST_INPUT + 4, Value::Real(f64::NAN))
        .unwrap_err();
    assert_eq!(e.status, Status::Error);
    assert!(e.message.contains("input position = NaN"), "{}", e.message);
    let mut fmu = initialized(FmuConfig::new(&s, Part::Controller, None).unwrap());
    assert!(fmu.get(4242, "Real").is_err());
    assert!(fmu.get(controller_vr::U, "Boolean").is_err());
    assert!(fmu.set(controller_vr::U, Value::Real(1.0)).is_err());
    // A parameter after initialization.
    let mut fmu = initialized(FmuConfig::new(&s, Part::Controller, None).unwrap());
    let e = fmu.set(1301, Value::Real(10.0)).unwrap_err();
    assert!(e.message.contains("fixed"), "{}", e.message);
}

#[test]
fn serialized_states_restore_bit_identical_instances() {
    for part in [Part::Plant, Part::Controller, Part::Loop] {
        let s = scenario(PlantModelKind::Twochamber, 0.2);
        let mut fmu = initialized(FmuConfig::new(&s, part, None).unwrap());
        let drive = |fmu: &mut Instance, k: usize| {
            let t = k as f64 * 1e-4;
            match part {
                Part::Plant => fmu
                    .set(
                        plant_vr::SPOOL_COMMAND,
                        Value::Real(2e-4 * (40.0 * t).sin()),
                    )
                    .unwrap(),
                Part::Controller => fmu
                    .set(
                        controller_vr::FIRST_INPUT,
                        Value::Real(0.01 * (9.0 * t).sin()),
                    )
                    .unwrap(),
                Part::Loop => {}
            }
            fmu.do_step(t, 1e-4).unwrap();
        };
        let outputs: Vec<u32> = fmu
            .variables()
            .vars
            .iter()
            .filter(|v| {
                v.causality == vscpid_fmu::variable::Causality::Output
                    && matches!(v.ty, vscpid_fmu::variable::VarType::Real { .. })
            })
            .map(|v| v.vr)
            .collect();
        for k in 0..250 {
            drive(&mut fmu, k);
        }
        let bytes = fmu.serialize();
        let (config, table) = fmu.shared();
        let mut copy = Instance::deserialize(&config, &table, &bytes).unwrap();
        for k in 250..400 {
            drive(&mut fmu, k);
            drive(&mut copy, k);
            for vr in &outputs {
                assert_eq!(
                    real(&mut fmu, *vr).to_bits(),
                    real(&mut copy, *vr).to_bits(),
                    "{part:?} vr {vr}"
                );
            }
        }
        // Bytes of another FMU are refused.
        let other = Instance::new(
            FmuConfig::new(&scenario(PlantModelKind::Paper, 0.2), part, None).unwrap(),
        );
        let (config, table) = other.shared();
        assert!(Instance::deserialize(&config, &table, &bytes).is_err());
    }
}

/// The resources an FMU reads at instantiation are bounded like every input: a
/// `scenario.toml` or `reference.csv` replaced by a link to `/dev/zero` or by a fifo is
/// refused at once, naming the file (instantiation neither blocks nor grows the host).
#[cfg(unix)]
#[test]
fn resources_replaced_by_devices_or_fifos_are_refused_at_once() {
    use vscpid_sim::reference::ReferenceSpec;
    let t = tempfile::tempdir().unwrap();
    let csv = t.path().join("move.csv");
    std::fs::write(&csv, "time_s,position_m\n0,0\n0.5,0.01\n1,0\n").unwrap();
    let mut s = scenario(PlantModelKind::Paper, 0.01);
    s.reference = ReferenceSpec::Csv {
        path: csv.display().to_string(),
    };
    let config = FmuConfig::new(&s, Part::Loop, None).unwrap();
    let resources = |name: &str| {
        let dir = t.path().join(name);
        std::fs::create_dir_all(&dir).unwrap();
        for (file, bytes) in config.resource_files() {
            std::fs::write(dir.join(file), bytes).unwrap();
        }
        dir
    };
    let intact = resources("intact");
    assert!(FmuConfig::from_resources(&intact, None).is_ok());
    let start = std::time::Instant::now();
    for file in ["scenario.toml", "reference.csv"] {
        for hostile in ["zero", "fifo"] {
            let dir = resources(&format!("{file}-{hostile}"));
            let path = dir.join(file);
            std::fs::remove_file(&path).unwrap();
            if hostile == "zero" {
                std::os::unix::fs::symlink("/dev/zero", &path).unwrap();
            } else {
                assert!(std::process::Command::new("mkfifo")
                    .arg(&path)
                    .status()
                    .unwrap()
                    .success());
            }
            let e = FmuConfig::from_resources(&dir, None)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains(&path.display().to_string()),
                "{file} {hostile}: {e}"
            );
            assert!(e.contains("not a regular file"), "{file} {hostile}: {e}");
        }
    }
    assert!(start.elapsed() < std::time::Duration::from_secs(10));
}
