//! The continuous-time reading (`vscpid_sim::continuous`): the sampled runs of the paper model
//! with PID approach it as the sample rate rises.

use vscpid_plant::Plant;
use vscpid_sim::disturbance::DisturbanceSpec;
use vscpid_sim::scenario::ScenarioPlants;
use vscpid_sim::*;

/// The paper's dynamic experiment (PID, eq. (23) model), 1.2 s with the 2000 N load at 1 s, at
/// `rate_hz`; the ideal step variant with `ramp_s = 0`.
fn scenario(rate_hz: f64, ramp_s: f64) -> Scenario {
    let mut s = builtin("paper-dynamic").unwrap();
    s.duration_s = 1.2;
    s.sample.rate_hz = rate_hz;
    s.disturbance = vec![DisturbanceSpec::LoadStep {
        time_s: 1.0,
        force_n: 2000.0,
        ramp_s,
    }];
    s
}

fn positions(s: &Scenario, continuous: Option<&ContinuousConfig>) -> Vec<f64> {
    let ScenarioPlants::Paper(plants) = s.build_plants().unwrap() else {
        panic!("paper model")
    };
    let x0 = plants[0].plant.rest_state(s.initial_position_m, 0.0);
    let mut law = s.build_law(0).unwrap();
    assert_eq!(s.controllers[0].name(), "PID");
    let reference = s.build_reference().unwrap();
    let disturbance = s.build_disturbance();
    let mut rec = Recorder::default();
    match continuous {
        Some(c) => run_continuous(
            &plants,
            x0,
            &reference,
            &disturbance,
            &mut law,
            &s.run_config(),
            c,
            &mut [&mut rec],
        )
        .unwrap(),
        None => run(
            &plants,
            x0,
            &reference,
            &disturbance,
            &mut Sensing::Ideal,
            &mut law,
            &s.run_config(),
            &mut [&mut rec],
        )
        .unwrap(),
    };
    rec.records.iter().map(|r| r.plant.position_m).collect()
}

/// max |y_sampled - y_continuous| on the 10 kHz output grid, for each rate.
fn errors(reference: &[f64], ramp_s: f64) -> Vec<(f64, f64)> {
    [10_000.0, 20_000.0, 50_000.0, 100_000.0, 200_000.0]
        .iter()
        .map(|&rate| {
            let y = positions(&scenario(rate, ramp_s), None);
            let m = (rate / 10_000.0) as usize;
            let worst = reference
                .iter()
                .enumerate()
                .map(|(k, yc)| (y[k * m] - yc).abs())
                .fold(0.0, f64::max);
            (rate, worst)
        })
        .collect()
}

#[test]
fn sampled_pid_runs_converge_to_the_continuous_reading() {
    // The ideal load step at 1 s (a jump in both modes).
    let ramp_s = 0.0;
    let solver = |rtol: f64| ContinuousConfig {
        rtol,
        atol: rtol * 1e-3,
        ..ContinuousConfig::default()
    };
    let tight = positions(&scenario(10_000.0, ramp_s), Some(&solver(1e-11)));
    let loose = positions(&scenario(10_000.0, ramp_s), Some(&solver(1e-9)));
    // The continuous reading is converged in the tolerance (measured: 2.5e-13 m).
    let tol = tight
        .iter()
        .zip(&loose)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max);
    assert!(tol < 1e-11, "{tol}");
    let e = errors(&tight, ramp_s);
    eprintln!("max |Δy| against the rate: {e:?}");
    // The error falls with the rate at every step of the table.
    for w in e.windows(2) {
        assert!(w[1].1 < w[0].1, "{e:?}");
    }
    // Least-squares order over 20..200 kHz (10 kHz is off the line: its largest deviation is
    // at t = 0.86 s, 24 times the 20 kHz one). Measured: 1.2 (a zero-order hold: order 1).
    let pts: Vec<(f64, f64)> = e[1..].iter().map(|&(r, d)| (r.ln(), d.ln())).collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    eprintln!("observed order {:.3}", -slope);
    assert!((0.8..=1.8).contains(&-slope), "order {}", -slope);
    // And 200 kHz is at least 100 times closer than 10 kHz.
    assert!(e[4].1 * 100.0 < e[0].1, "{e:?}");
}

/// `sign(s)` inside the right-hand side: the step control cannot cross `s = 0` (the error
/// estimate does not shrink with the step), so the solver spends its budget at the surface; a
/// boundary layer makes the law continuous and the run finishes.
#[test]
fn sign_switching_collapses_the_step_and_a_boundary_layer_finishes() {
    use vscpid_sim::scenario::{ControllerSpec, SwitchingKind};
    let solver = ContinuousConfig {
        rtol: 1e-6,
        atol: 1e-9,
        max_step_s: f64::INFINITY,
        max_steps_per_interval: 20_000,
    };
    for (kind, finishes) in [(SwitchingKind::Sign, false), (SwitchingKind::Tanh, true)] {
        let mut s = builtin("paper-dynamic").unwrap();
        s.duration_s = 0.2;
        for c in s.controllers.iter_mut() {
            if let ControllerSpec::Vspid(v) | ControllerSpec::Vscpid(v) = c {
                v.switching = kind;
                v.switching_width = 10.0;
            }
        }
        let ScenarioPlants::Paper(plants) = s.build_plants().unwrap() else {
            panic!("paper model")
        };
        let x0 = plants[0].plant.rest_state(s.initial_position_m, 0.0);
        for index in [1, 2] {
            let mut law = s.build_law(index).unwrap();
            let result = run_continuous(
                &plants,
                x0,
                &s.build_reference().unwrap(),
                &s.build_disturbance(),
                &mut law,
                &s.run_config(),
                &solver,
                &mut [],
            );
            eprintln!("{} {kind:?}: {result:?}", s.controllers[index].name());
            match result {
                Ok(stats) => {
                    assert!(finishes, "{kind:?} finished");
                    assert_eq!(stats.samples, 2001);
                }
                Err(e) => {
                    assert!(!finishes, "{kind:?}: {e}");
                    assert!(
                        matches!(e, SimError::Ode(vscpid_ode::OdeError::TooManySteps { .. })),
                        "{e}"
                    );
                }
            }
        }
    }
}

/// `y' = xv` under `u = kp (r - y)` in metres, `r = 1`: `y = 1 - exp(-kp t)` exactly when the law
/// is inside the right-hand side (a zero-order hold would lag it).
#[test]
fn a_proportional_loop_on_an_integrator_is_the_exponential() {
    use vscpid_control::{ControlLaw, ControlOutput, Fault, OutputUnit, TrackingSignals};
    use vscpid_plant::{PlantInput, PlantOutputs};
    #[derive(Clone, Copy)]
    struct Integrator;
    impl Plant<1> for Integrator {
        fn name(&self) -> &'static str {
            "integrator"
        }
        fn state_names(&self) -> [&'static str; 1] {
            ["y"]
        }
        fn rest_state(&self, position_m: f64, _: f64) -> [f64; 1] {
            [position_m]
        }
        fn derivatives(&self, _: f64, _: &[f64; 1], input: &PlantInput, dx: &mut [f64; 1]) {
            dx[0] = input.spool_command_m;
        }
        fn outputs(&self, x: &[f64; 1], input: &PlantInput) -> PlantOutputs {
            PlantOutputs {
                position_m: x[0],
                velocity_m_s: input.spool_command_m,
                ..PlantOutputs::default()
            }
        }
    }
    #[derive(Clone, Copy)]
    struct P(f64);
    impl ControlLaw<f64> for P {
        fn update(&mut self, s: &TrackingSignals<f64>, _: f64) -> ControlOutput<f64> {
            let mut out = ControlOutput::safe(Fault::None);
            out.u = self.0 * (s.reference_position - s.position);
            out
        }
        fn reset(&mut self) {}
    }
    let kp = 20.0;
    let config = RunConfig {
        sample_rate_hz: 100.0,
        substeps: 1,
        duration_s: 0.5,
        output_unit: OutputUnit::Metre,
    };
    let mut rec = Recorder::default();
    run_continuous(
        &[PlantPhase {
            start_s: f64::NEG_INFINITY,
            plant: Integrator,
        }],
        [0.0],
        &Reference::Constant { position_m: 1.0 },
        &Disturbance::none(),
        &mut P(kp),
        &config,
        &ContinuousConfig {
            rtol: 1e-12,
            atol: 1e-14,
            ..ContinuousConfig::default()
        },
        &mut [&mut rec],
    )
    .unwrap();
    assert_eq!(rec.records.len(), 51);
    for r in &rec.records {
        let exact = 1.0 - (-kp * r.time_s).exp();
        assert!((r.plant.position_m - exact).abs() < 1e-10, "{}", r.time_s);
    }
}

/// `[sample] mode = "continuous"` in a scenario file runs [`run_continuous`] through the one
/// classified path (`run_classified`): the PID run is the direct call's, bit for bit; `sign(s)`
/// VSPID is a failed run (integrator), not an error; bad settings name their key.
#[test]
fn the_continuous_mode_of_a_scenario_is_run_continuous() {
    use vscpid_sim::scenario::SampleMode;
    let base = builtin("paper-dynamic").unwrap().to_toml_string();
    let text = base.replacen(
        "[sample]\n",
        "[sample]\nmode = \"continuous\"\nrtol = 1e-7\natol = 1e-10\n",
        1,
    );
    let mut s = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(s.sample.mode, SampleMode::Continuous);
    s.duration_s = 0.05;
    let via_scenario = run_classified(&s, 0, MetricNeeds::CORE, &mut []).unwrap();
    assert_eq!(via_scenario.outcome, RunOutcome::Completed);
    let solver = ContinuousConfig {
        rtol: 1e-7,
        atol: 1e-10,
        ..ContinuousConfig::default()
    };
    let direct = positions(&s, Some(&solver));
    let mut rec = Recorder::default();
    run_classified(&s, 0, MetricNeeds::CORE, &mut [&mut rec]).unwrap();
    let y: Vec<f64> = rec.records.iter().map(|r| r.plant.position_m).collect();
    assert_eq!(y, direct);
    // The sampled default is unchanged by the new keys: they are not even printed.
    assert!(
        !base.contains("\nmode =") && !base.contains("rtol"),
        "{base}"
    );
    // sign(s) inside the solver: a failed run.
    let vspid = run_classified(&s, 1, MetricNeeds::CORE, &mut []).unwrap();
    assert_eq!(
        vspid.outcome.reason(),
        Some(FailureReason::IntegratorError),
        "{:?}",
        vspid.outcome
    );
    for (key, value, needle) in [
        ("rtol", "0.5", "sample.rtol"),
        ("atol", "-1.0", "sample.atol"),
    ] {
        let bad = base.replacen(
            "[sample]\n",
            &format!("[sample]\nmode = \"continuous\"\n{key} = {value}\n"),
            1,
        );
        let e = Scenario::from_toml_str(&bad).unwrap_err();
        assert!(e.to_string().contains(needle), "{e}");
    }
    let bad = base.replacen("[sample]\n", "[sample]\nmode = \"ode45\"\n", 1);
    assert!(Scenario::from_toml_str(&bad).is_err());
    // Noisy sensing has no continuous reading.
    let mut noisy = s.clone();
    noisy.sensing = vscpid_sim::sensing::SensingSpec::Realistic {
        position_noise_std_m: 1e-6,
        position_resolution_m: 1e-6,
        estimator_bandwidth_hz: 200.0,
        pressure_sensing: false,
        pressure_noise_std_pa: 1e4,
        seed: 0,
        delay_samples: 0,
        acceleration: vscpid_sim::sensing::AccelerationSource::Differentiate,
    };
    let e = noisy.validate().unwrap_err();
    assert!(e.to_string().contains("sample.mode"), "{e}");
}

/// A stepped simulation has no continuous reading: it refuses it, naming the key.
#[test]
fn a_stepped_simulation_refuses_the_continuous_mode() {
    let mut s = builtin("paper-static").unwrap();
    s.sample.mode = vscpid_sim::scenario::SampleMode::Continuous;
    let p = PreparedScenario::new(&s).unwrap();
    let e = p.simulation(0).unwrap_err().to_string();
    assert!(e.contains("sample.mode = continuous"), "{e}");
}
