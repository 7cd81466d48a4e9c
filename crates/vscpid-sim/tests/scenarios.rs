//! Scenario parsing, validation, round trips, examples and end-to-end runs.

use std::path::PathBuf;

use proptest::prelude::*;
use vscpid_sim::disturbance::DisturbanceSpec;
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::{
    ControllerSpec, OutputUnit, PidSpec, PlantModelKind, SmcSpec, SwitchingKind, VsSpec,
};
use vscpid_sim::sensing::SensingSpec;
use vscpid_sim::*;

fn examples_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

#[test]
fn builtins_round_trip_and_are_valid() {
    assert_eq!(builtin_names(), ["paper-static", "paper-dynamic"]);
    for name in builtin_names() {
        let s = builtin(name).unwrap();
        s.validate().unwrap();
        let text = s.to_toml_string();
        assert_eq!(Scenario::from_toml_str(&text).unwrap(), s, "{name}");
        // Complete: a sample of keys from every section is written out.
        for key in [
            "duration_s",
            "rate_hz",
            "substeps",
            "model = \"paper\"",
            "[plant.paper]",
            "[plant.twochamber]",
            "coulomb_friction_n",
            "[plant.twochamber.valve_dynamics]",
            "[uncertainty]",
            "leakage",
            "[sensing]",
            "[reference]",
            "[[disturbance]]",
            "output_unit = \"mm\"",
            "min_u",
            "[[controllers]]",
            "lambda1",
            "switching_width",
            "[metrics]",
        ] {
            assert!(text.contains(key), "{name}: `{key}` missing");
        }
    }
    assert!(matches!(
        builtin("nope"),
        Err(ScenarioError::UnknownBuiltin { .. })
    ));
}

#[test]
fn paper_builtins_match_the_brief() {
    let s = builtin("paper-static").unwrap();
    assert_eq!(s.duration_s, 2.0);
    assert_eq!(
        s.reference,
        ReferenceSpec::Step {
            time_s: 0.0,
            initial_m: 0.0,
            height_m: 0.02
        }
    );
    assert_eq!(
        s.disturbance,
        vec![DisturbanceSpec::LoadStep {
            time_s: 1.0,
            force_n: 2000.0,
            ramp_s: 1e-3
        }]
    );
    assert_eq!(s.controller.output_unit, OutputUnit::Millimetre);
    assert_eq!((s.sample.rate_hz, s.sample.substeps), (10_000.0, 4));
    let names: Vec<String> = s.controllers.iter().map(ControllerSpec::name).collect();
    assert_eq!(names, ["PID", "VSPID", "VSCPID"]);
    match &s.controllers[0] {
        ControllerSpec::Pid(p) => assert_eq!((p.kp, p.ki, p.kd), (1000.0, 0.0, 80.0)),
        other => panic!("{other:?}"),
    }
    for c in &s.controllers[1..] {
        match c {
            ControllerSpec::Vspid(v) | ControllerSpec::Vscpid(v) => {
                assert_eq!(
                    (v.kp, v.kd, v.lambda1, v.lambda2, v.h),
                    (1000.0, 80.0, 200.0, 1.0, 2.0)
                );
                assert_eq!(v.switching, SwitchingKind::Sign);
            }
            other => panic!("{other:?}"),
        }
    }
    let d = builtin("paper-dynamic").unwrap();
    assert_eq!(
        d.reference,
        ReferenceSpec::Sinusoid {
            offset_m: 0.0,
            amplitude_m: 0.05,
            frequency_hz: 1.0,
            phase_rad: 0.0
        }
    );
}

/// A scenario with a non-default value in every section round-trips exactly, so nothing is
/// silently dropped by `to_toml_string`.
#[test]
fn non_default_values_round_trip() {
    let mut s = builtin("paper-dynamic").unwrap();
    s.name = "all".into();
    s.description = "every section changed".into();
    s.duration_s = 0.75;
    s.initial_position_m = 0.01;
    s.sample.rate_hz = 5000.0;
    s.sample.substeps = 3;
    s.plant.model = PlantModelKind::Twochamber;
    s.plant.paper_mut().mass_kg = 120.0;
    s.plant.twochamber.coulomb_friction_n = 55.0;
    s.plant.twochamber.static_friction_n = 70.0;
    s.uncertainty.bulk_modulus = 0.8;
    s.uncertainty.leakage = 2.0;
    s.sensing = SensingSpec::Realistic {
        position_noise_std_m: 2e-6,
        position_resolution_m: 5e-7,
        estimator_bandwidth_hz: 150.0,
        pressure_sensing: true,
        pressure_noise_std_pa: 3e4,
        seed: 9,
        delay_samples: 0,
        acceleration: vscpid_sim::sensing::AccelerationSource::Differentiate,
    };
    s.reference = ReferenceSpec::SmoothStep {
        start_s: 0.1,
        duration_s: 0.3,
        initial_m: 0.01,
        height_m: -0.02,
    };
    s.disturbance = vec![
        DisturbanceSpec::LoadStep {
            time_s: 0.5,
            force_n: -300.0,
            ramp_s: 0.002,
        },
        DisturbanceSpec::Ramp {
            start_s: 0.1,
            end_s: 0.2,
            rate_n_per_s: 100.0,
        },
        DisturbanceSpec::Sinusoid {
            start_s: 0.0,
            amplitude_n: 10.0,
            frequency_hz: 5.0,
            phase_rad: 0.5,
        },
        DisturbanceSpec::Random {
            start_s: 0.2,
            std_n: 20.0,
            bandwidth_hz: 30.0,
            components: 8,
            seed: 4,
        },
        DisturbanceSpec::FrictionChange {
            time_s: 0.4,
            factor: 2.0,
            coulomb_friction_n: 80.0,
            velocity_scale_m_s: 0.02,
        },
    ];
    s.controller.output_unit = OutputUnit::Metre;
    s.controller.min_u = -0.004;
    s.controller.max_u = 0.003;
    s.controllers = vec![
        ControllerSpec::Pid(PidSpec {
            ki: 0.5,
            ..PidSpec::default()
        }),
        ControllerSpec::Vspid(VsSpec {
            switching: SwitchingKind::Tanh,
            switching_width: 3.0,
            ..VsSpec::default()
        }),
        ControllerSpec::Vscpid(VsSpec {
            h: 0.002,
            ..VsSpec::default()
        }),
        ControllerSpec::Smc(SmcSpec {
            switching: SwitchingKind::Saturation,
            ..SmcSpec::default()
        }),
    ];
    s.metrics.tracking_band_m = 2e-4;
    s.metrics.phase_skip_s = 0.25;
    let text = s.to_toml_string();
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
}

fn parse_err(text: &str) -> String {
    match Scenario::from_toml_str(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    for (text, key) in [
        ("duraton_s = 1.0", "duraton_s"),
        ("[sample]\nrate = 1000.0", "rate"),
        ("[plant]\nmodle = \"paper\"", "modle"),
        ("[plant.twochamber]\nmass = 1.0", "mass"),
        ("[plant.paper]\nbeta = 1.0", "beta"),
        ("[uncertainty]\ntemperature = 1.0", "temperature"),
        ("[sensing]\nkind = \"realistic\"\nnoise = 1.0", "noise"),
        ("[reference]\nkind = \"step\"\nhieght_m = 0.01", "hieght_m"),
        (
            "[[disturbance]]\nkind = \"load_step\"\ntime_s = 1.0\nforse_n = 1.0",
            "forse_n",
        ),
        ("[controller]\nunit = \"mm\"", "unit"),
        ("[[controllers]]\nkind = \"pid\"\nkpp = 1.0", "kpp"),
        (
            "[[controllers]]\nkind = \"vscpid\"\nlambda3 = 1.0",
            "lambda3",
        ),
        ("[metrics]\nband = 1.0", "band"),
    ] {
        let msg = parse_err(text);
        assert!(msg.contains(key), "`{key}` not named in: {msg}");
    }
    let msg = parse_err("[[controllers]]\nkind = \"lqr\"");
    assert!(msg.contains("lqr"), "{msg}");
    let msg = parse_err("[controller]\noutput_unit = \"inch\"");
    assert!(msg.contains("inch"), "{msg}");
}

#[test]
fn invalid_values_name_path_value_and_range() {
    for (text, needles) in [
        (
            "[plant.twochamber]\nmass_kg = -1.0",
            &["plant.twochamber", "mass_kg", "-1", "> 0"][..],
        ),
        (
            "[plant.paper]\nbulk_modulus_pa = 0.0",
            &["plant.paper", "bulk_modulus_pa", "0"][..],
        ),
        ("duration_s = 0.0", &["duration_s", "0", "(0, 3600]"][..]),
        (
            "[sample]\nrate_hz = 0.5",
            &["sample.rate_hz", "0.5", "[1, 1e6]"][..],
        ),
        (
            "[sample]\nsubsteps = 0",
            &["sample.substeps", "0", "[1, 1000]"][..],
        ),
        (
            "[uncertainty]\nmass = -2.0",
            &["uncertainty.mass", "-2", "> 0"][..],
        ),
        (
            "[sensing]\nkind = \"realistic\"\nestimator_bandwidth_hz = 9000.0",
            &["sensing.estimator_bandwidth_hz", "9000", "rate_hz / 2"][..],
        ),
        (
            "[reference]\nkind = \"smooth_step\"\nduration_s = -1.0\nheight_m = 0.01",
            &["reference.duration_s", "-1", "> 0"][..],
        ),
        (
            "[[disturbance]]\nkind = \"load_step\"\ntime_s = -1.0\nforce_n = 1.0",
            &["disturbance[0].time_s", "-1", ">= 0"][..],
        ),
        (
            "[controller]\nmin_u = 1.0\nmax_u = -1.0",
            &["controller.max_u", "min < max"][..],
        ),
        (
            "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"vscpid\"\nlambda1 = 0.0",
            &["controllers[1].lambda1", "0", "> 0"][..],
        ),
        (
            "[[controllers]]\nkind = \"pid\"\nkp = -5.0",
            &["controllers[0].kp", "-5", ">= 0"][..],
        ),
        (
            "[[controllers]]\nkind = \"vspid\"\nswitching = \"tanh\"\nswitching_width = 0.0",
            &["controllers[0].switching_width", "> 0"][..],
        ),
        ("controllers = []", &["controllers", "at least one"][..]),
        (
            "[metrics]\nsettling_fraction = 1.5",
            &["metrics.settling_fraction", "1.5", "(0, 1)"][..],
        ),
        (
            "[reference]\nkind = \"csv\"\npath = \"/nonexistent/x.csv\"",
            &["reference", "x.csv"][..],
        ),
    ] {
        let msg = parse_err(text);
        for n in needles {
            assert!(msg.contains(n), "`{n}` missing in: {msg}");
        }
    }
}

#[test]
fn every_example_loads_and_runs() {
    let mut count = 0;
    for entry in std::fs::read_dir(examples_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        // Study files (a `[montecarlo]` section, docs/robustness.md) are run by vscpid-study.
        let text = std::fs::read_to_string(&path).unwrap();
        if text
            .lines()
            .any(|l| l.trim_start().starts_with("[montecarlo"))
        {
            continue;
        }
        count += 1;
        let mut s =
            Scenario::from_toml_file(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        s.duration_s = s.duration_s.min(0.3);
        for i in 0..s.controllers.len() {
            let r = run_scenario(&s, i, &mut []);
            let r = r.unwrap_or_else(|e| panic!("{} controller {i}: {e}", path.display()));
            assert!(r.stats.samples > 1);
        }
    }
    assert!(count >= 5, "only {count} examples");
}

#[test]
fn output_units_are_interchangeable_with_scaled_gains() {
    // u in mm with Kp = 1000 ≡ u in m with Kp = 1 (and Kd 80 ≡ 0.08): identical spool commands.
    let mut mm = builtin("paper-static").unwrap();
    mm.duration_s = 0.2;
    mm.controllers = vec![ControllerSpec::Pid(PidSpec::default())];
    let mut m = mm.clone();
    m.controller.output_unit = OutputUnit::Metre;
    m.controller.min_u = -1e3;
    m.controller.max_u = 1e3;
    m.controllers = vec![ControllerSpec::Pid(PidSpec {
        kp: 1.0,
        kd: 0.08,
        ..PidSpec::default()
    })];
    let (mut a, mut b) = (Recorder::default(), Recorder::default());
    run_scenario(&mm, 0, &mut [&mut a]).unwrap();
    run_scenario(&m, 0, &mut [&mut b]).unwrap();
    assert_eq!(a.records.len(), b.records.len());
    // Equal up to rounding (the PD sum cancels near zero crossings, so compare absolutely
    // against the 20 mm peak spool command).
    for (x, y) in a.records.iter().zip(&b.records) {
        assert!(
            (x.spool_command_m - y.spool_command_m).abs() < 1e-13,
            "t = {}",
            x.time_s
        );
        assert!((x.plant.position_m - y.plant.position_m).abs() < 1e-12);
    }
}

#[test]
fn uncertainty_changes_the_truth_not_the_nominal_model() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.3;
    s.controllers.push(ControllerSpec::Smc(SmcSpec::default()));
    let nominal = s.nominal_model().unwrap();
    let mut heavy = s.clone();
    heavy.uncertainty.mass = 2.0;
    assert_eq!(heavy.nominal_model().unwrap(), nominal);
    let a = run_scenario(&s, 0, &mut []).unwrap();
    let b = run_scenario(&heavy, 0, &mut []).unwrap();
    assert_ne!(a.metrics.iae_m_s, b.metrics.iae_m_s);
}

#[test]
fn csv_writer_columns_and_rows() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.01;
    let mut w = CsvWriter::new(Vec::new());
    let r = run_scenario(&s, 2, &mut [&mut w]).unwrap();
    let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "time_s",
        "reference_m",
        "position_m",
        "velocity_m_s",
        "error_m",
        "control",
        "sliding_surface",
        "acceleration_m_s2",
        "spool_m",
        "load_force_n",
        "load_pressure_pa",
        "p1_pa",
        "p2_pa",
    ] {
        assert!(header.contains(&col), "{col}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() as u64, r.stats.samples);
    assert!(rows.iter().all(|l| l.split(',').count() == header.len()));
    // First row: t = 0, reference 0.02 (step at 0), position 0, error -0.02.
    let first: Vec<f64> = rows[0].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!((first[0], first[1], first[3]), (0.0, 0.02, 0.0));
    assert_eq!(first[6], -0.02);
}

#[test]
fn runs_are_deterministic_and_metrics_match_the_recording() {
    let mut s: Scenario =
        Scenario::from_toml_file(&examples_dir().join("realistic-sensing.toml")).unwrap();
    s.duration_s = 0.2;
    let (mut a, mut b) = (Recorder::default(), Recorder::default());
    let ra = run_scenario(&s, 1, &mut [&mut a]).unwrap();
    let rb = run_scenario(&s, 1, &mut [&mut b]).unwrap();
    assert_eq!(ra, rb);
    assert_eq!(a.records, b.records);
    // Independent recomputation of two metrics from the recording.
    let n = a.records.len() as f64;
    let rmse = (a.records.iter().map(|r| r.error_m().powi(2)).sum::<f64>() / n).sqrt();
    let maxe = a
        .records
        .iter()
        .map(|r| r.error_m().abs())
        .fold(0.0, f64::max);
    assert!((ra.metrics.rmse_m - rmse).abs() < 1e-15);
    assert_eq!(ra.metrics.max_abs_error_m, maxe);
}

#[test]
fn controller_index_out_of_range() {
    let s = builtin("paper-static").unwrap();
    assert!(matches!(
        run_scenario(&s, 7, &mut []),
        Err(SimError::NoSuchController { index: 7, count: 3 })
    ));
}

#[test]
fn convergence_study_reports_each_rate() {
    let mut s = builtin("paper-static").unwrap();
    s.duration_s = 0.2;
    s.sample.rate_hz = 5000.0;
    s.controllers.truncate(1);
    let study = convergence_study(&s, 2).unwrap();
    assert_eq!(
        study.iter().map(|p| p.0).collect::<Vec<_>>(),
        [5000.0, 10000.0]
    );
    // PD loop: halving Ts roughly halves the change (first-order in Ts from the ZOH).
    assert!(study[1].1 < study[0].1, "{study:?}");
}

/// Replaces the value of numeric key `key` in `text` (first occurrence).
fn replace_value(text: &str, line_no: usize, value: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            if i == line_no {
                let k = l.split('=').next().unwrap_or("").trim();
                format!("{k} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn numeric_lines(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            l.split_once('=')
                .is_some_and(|(_, v)| v.trim().parse::<f64>().is_ok())
        })
        .map(|(i, _)| i)
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Random byte-level mutations of a complete scenario never panic.
    #[test]
    fn mutated_toml_never_panics(edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0u8..3), 1..6)) {
        let mut bytes = builtin("paper-dynamic").unwrap().to_toml_string().into_bytes();
        for (idx, byte, op) in edits {
            if bytes.is_empty() { break; }
            let i = idx.index(bytes.len());
            match op {
                0 => bytes[i] = byte,
                1 => { bytes.remove(i); }
                _ => bytes.insert(i, byte),
            }
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = Scenario::from_toml_str(&text);
    }

    /// Any numeric key set to an extreme value is either rejected or runs without panicking.
    #[test]
    fn extreme_values_are_rejected_or_run(
        line in any::<prop::sample::Index>(),
        value in prop::sample::select(vec![
            "nan", "inf", "-inf", "-1.0", "0.0", "1e300", "-1e300", "1e-300", "0", "-3", "7", "1e9"
        ]),
        model in prop::sample::select(vec!["paper", "twochamber"]),
    ) {
        let mut base = builtin("paper-dynamic").unwrap();
        base.plant.model = if model == "paper" { PlantModelKind::Paper } else { PlantModelKind::Twochamber };
        let text = base.to_toml_string();
        let lines = numeric_lines(&text);
        let l = lines[line.index(lines.len())];
        let mutated = replace_value(&text, l, value);
        if let Ok(mut s) = Scenario::from_toml_str(&mutated) {
            s.duration_s = s.duration_s.min(0.002);
            s.sample.rate_hz = s.sample.rate_hz.min(20_000.0);
            for i in 0..s.controllers.len() {
                let _ = run_scenario(&s, i, &mut []);
            }
        }
    }
}

/// The sample-rate study quoted in docs/scenarios.md (its table is this test's output with
/// `-- --nocapture`): the PID loop converges as the rate doubles, at first order in `Ts` on
/// the static test (the zero-order hold); the `sign(s)` laws do not (their limit cycle changes
/// with `Ts`).
#[test]
fn the_pid_loop_converges_with_the_sample_rate_and_the_sign_laws_do_not() {
    for name in ["paper-static", "paper-dynamic"] {
        let s = builtin(name).unwrap();
        for c in &s.controllers {
            let mut one = s.clone();
            one.controllers = vec![c.clone()];
            let study = convergence_study(&one, 3).unwrap();
            let mm: Vec<f64> = study.iter().map(|&(_, d)| d * 1e3).collect();
            println!("{name}, {}: changes {mm:.4?} mm", c.name());
            match c {
                ControllerSpec::Pid(_) => {
                    assert!(mm.windows(2).all(|w| w[1] < w[0]), "{name} PID {mm:?}");
                    if name == "paper-static" {
                        for w in mm.windows(2) {
                            let order = (w[0] / w[1]).log2();
                            assert!((0.7..1.3).contains(&order), "order {order}, {mm:?}");
                        }
                        assert!(mm[0] < 0.2, "{mm:?}");
                    }
                }
                // The chattering spool's residual grows at the last doubling.
                ControllerSpec::Vscpid(_) => assert!(mm[2] > mm[1], "{name} VSCPID {mm:?}"),
                ControllerSpec::Vspid(_) => assert!(mm[2] > 10.0, "{name} VSPID {mm:?}"),
                _ => {}
            }
        }
    }
}

#[test]
fn the_full_example_in_the_docs_parses_and_runs() {
    let doc = std::fs::read_to_string(examples_dir().join("../docs/scenarios.md")).unwrap();
    let start =
        doc.find("## Full example\n```toml\n").unwrap() + "## Full example\n```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let mut s = Scenario::from_toml_str(&doc[start..end]).unwrap();
    s.duration_s = 0.05;
    for i in 0..s.controllers.len() {
        run_scenario(&s, i, &mut []).unwrap();
    }
}
