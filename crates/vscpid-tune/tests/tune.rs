//! Tuning under constraints: the spool limit rejects the unconstrained optimum, tuned gains
//! hold out of sample, identify → tune closes the loop on a true plant, a delay lowers the
//! gains, and bad input is refused.

mod common;

use common::*;
use vscpid_study::sim::MetricKind;
use vscpid_tune::constraints::{ConstraintObserver, PlantLimits};
use vscpid_tune::{tune, Enforce, Limits, PlantSpread, TuneError, TuneOptions};

/// examples/tune-twochamber.toml: its scenario and the plant spread of its `[montecarlo]`
/// tables.
fn example_study() -> (vscpid_sim::scenario::Scenario, PlantSpread) {
    let study = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/tune-twochamber.toml"),
    )
    .unwrap();
    let parsed =
        vscpid_study::sim::parse_study_scenario(&study, "tune-twochamber.toml", None).unwrap();
    (
        parsed.scenario,
        PlantSpread::Study(Box::new(parsed.montecarlo)),
    )
}

fn opts(controller: &str, keys: &[&str], enforce: Enforce) -> TuneOptions {
    TuneOptions {
        controller: Some(controller.into()),
        keys: keys.iter().map(|k| k.to_string()).collect(),
        limits: Limits {
            enforce,
            ..Limits::default()
        },
        evaluations: 40,
        ..TuneOptions::default()
    }
}

#[test]
fn the_spool_limit_rejects_the_unconstrained_optimum_and_is_reported_as_binding() {
    let s = vscpid_sim::builtin("paper-dynamic").unwrap();
    let mut o = opts("PID", &["kp"], Enforce::NONE);
    o.bounds.insert("kp".into(), (10.0, 200_000.0));
    let free = tune(&s, &PlantSpread::Nominal, &o, Some(&theorem1), &|_| {}).unwrap();
    let kp_free = free.best.values[0];
    assert!(
        kp_free > 5e4,
        "the unconstrained optimum is a very high gain: {kp_free}"
    );
    // The same optimum judged with the spool constraint: at the stop far beyond 2 % of the run.
    o.limits.enforce = Enforce {
        spool: true,
        ..Enforce::NONE
    };
    let limited = tune(&s, &PlantSpread::Nominal, &o, Some(&theorem1), &|_| {}).unwrap();
    let free_judged = limited
        .history
        .iter()
        .find(|e| e.values[0] >= kp_free * 0.9)
        .map(|e| e.pass_fraction[0]);
    let kp = limited.best.values[0];
    assert!(kp < 0.5 * kp_free, "{kp} vs {kp_free}");
    assert!(limited.best.feasible);
    assert_eq!(
        limited.best.binding(&o.limits.enforce).unwrap().0,
        "spool_at_stop"
    );
    if let Some(pass) = free_judged {
        assert_eq!(
            pass, 0.0,
            "a gain near the unconstrained optimum violates the spool limit"
        );
    }
    assert!(limited.best.objective > free.best.objective);
}

#[test]
fn bad_keys_bounds_and_an_infeasible_limit_are_refused_with_the_closest_candidate() {
    let s = example("twochamber-dynamic.toml");
    let e = tune(
        &s,
        &PlantSpread::Nominal,
        &opts("PID", &["kpp"], Enforce::ALL),
        None,
        &|_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("did you mean `kp`"), "{e}");
    let e = tune(
        &s,
        &PlantSpread::Nominal,
        &opts("PDI", &["kp"], Enforce::ALL),
        None,
        &|_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("did you mean `PID`"), "{e}");
    let mut o = opts("PID", &["kp"], Enforce::ALL);
    o.bounds.insert("kp".into(), (1.0, 10.0));
    let e = tune(&s, &PlantSpread::Nominal, &o, None, &|_| {})
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("the start 1000 lies outside the bounds 1:10"),
        "{e}"
    );
    // No gain keeps the pressures above 99 % of supply: infeasible, with the closest
    // candidate and the binding constraint named.
    let mut o = opts("PID", &["kp"], Enforce::ALL);
    o.limits.pressure_floor_margin = 0.99;
    o.evaluations = 8;
    match tune(&s, &PlantSpread::Nominal, &o, None, &|_| {}) {
        Err(TuneError::Infeasible(m)) => {
            assert!(m.contains("the closest is kp = "), "{m}");
            assert!(m.contains("pressure_floor"), "{m}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_two_sample_delay_lowers_the_tuned_gain_and_the_margins() {
    let mut s = example("twochamber-dynamic.toml");
    if let vscpid_sim::scenario::ControllerSpec::Pid(p) = &mut s.controllers[0] {
        p.kd = 0.0;
    }
    // A phase margin of 89° binds with the delay (the other constraints are reported, not
    // enforced): the delay's phase ω_c·T·(d + ½) grows with the crossover, so the largest
    // admissible gain falls.
    let mut o = opts(
        "PID",
        &["kp"],
        Enforce {
            margins: true,
            stroke: true,
            ..Enforce::NONE
        },
    );
    o.limits.phase_margin_deg = 89.0;
    let t0 = tune(&s, &PlantSpread::Nominal, &o, None, &|_| {}).unwrap();
    let mut d = s.clone();
    d.sensing = vscpid_sim::sensing::SensingSpec::Ideal {
        delay_samples: 2,
        acceleration: Default::default(),
    };
    let t2 = tune(&d, &PlantSpread::Nominal, &o, None, &|_| {}).unwrap();
    let (k0, k2) = (t0.best.values[0], t2.best.values[0]);
    eprintln!("kp: {k0} without delay, {k2} with 2 samples");
    assert!(k2 < k0, "{k2} vs {k0}");
    // At the same gain the delay costs phase margin.
    let same = vscpid_tune::linear::margins(&t0.keys.apply(&d, &[k0]).unwrap(), 0).unwrap();
    assert!(same.phase_margin_deg < t0.best.linear.unwrap().phase_margin_deg);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build; CI runs it with --release"
)]
fn tuned_pid_meets_every_constraint_out_of_sample_and_beats_the_scenario_gains() {
    let (scenario, spread) = example_study();
    // Tuned with the velocity feedforward: a loop robust on every plant of the spread has
    // a low crossover (the resonance at the valve's null is lightly damped on the low-leakage
    // plants), and the feedforward supplies the speed the loop cannot.
    let o = TuneOptions {
        plants: 64,
        out_of_sample: 200,
        evaluations: 60,
        ..opts("PID", &["kp", "kd", "velocity_feedforward"], Enforce::ALL)
    };
    let r = tune(&scenario, &spread, &o, Some(&theorem1), &|_| {}).unwrap();
    let met = r.best_out_of_sample.all_met_fraction;
    eprintln!(
        "PID {:?}: rmse in-sample {} (start {}), out-of-sample {} (start {}); every constraint met on {:.1} % of 200 out-of-sample plants",
        r.best.values, r.best.objective, r.start.objective, r.best_out_of_sample.objective, r.start_out_of_sample.objective, 100.0 * met
    );
    assert!(!r.start.feasible);
    assert!(met >= 0.95, "{met}");
    assert!(r.best_out_of_sample.objective < r.start_out_of_sample.objective);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build; CI runs it with --release"
)]
fn excite_identify_tune_and_the_tuned_gains_hold_on_the_true_plant() {
    use vscpid_identify::{excite, identify, ExciteOptions, IdentifyOptions};
    // A truth unlike the defaults: thinner oil with air, more damping, a worn valve.
    let mut truth = example("twochamber-dynamic.toml");
    truth.plant.twochamber.bulk_modulus_pa = 0.9e9;
    truth.plant.twochamber.viscous_damping_n_s_per_m = 600.0;
    truth.plant.twochamber.discharge_coefficient = 0.55;
    let record = excite(&truth, &ExciteOptions::default(), "r.csv")
        .unwrap()
        .record;
    // The engineer's scenario: the datasheet values (the defaults).
    let model = example("twochamber-dynamic.toml");
    let keys = [
        "plant.twochamber.bulk_modulus_pa",
        "plant.twochamber.viscous_damping_n_s_per_m",
        "plant.twochamber.discharge_coefficient",
    ];
    let id = identify(
        &model,
        &[record],
        &[],
        &IdentifyOptions {
            fit: keys.iter().map(|k| k.to_string()).collect(),
            ..IdentifyOptions::default()
        },
        &|_| {},
    )
    .unwrap();
    let spread = PlantSpread::Identified(
        id.parameters
            .iter()
            .map(|p| vscpid_tune::plants::IdentifiedParameter {
                key: p.key.clone(),
                estimate: p.estimate,
                std_error: p.std_error,
            })
            .collect(),
    );
    let o = TuneOptions {
        plants: 8,
        out_of_sample: 16,
        ..opts("PID", &["kp", "kd"], Enforce::ALL)
    };
    let r = tune(&model, &spread, &o, None, &|_| {}).unwrap();
    // The tuned controller on the true plant.
    let on_truth = r.keys.apply(&truth, &r.best.values).unwrap();
    let limits = PlantLimits::of(&on_truth);
    let mut obs = ConstraintObserver::new(limits.spool_stroke_m);
    let run = vscpid_sim::outcome::run_classified(
        &on_truth,
        r.keys.controller,
        MetricKind::Rmse.needs(),
        &mut [&mut obs],
    )
    .unwrap();
    let margins = obs
        .result(run.outcome == vscpid_sim::outcome::RunOutcome::Completed)
        .margins(&Limits::default(), &limits);
    eprintln!(
        "tuned {:?} on the truth: margins {margins:?}",
        r.best.values
    );
    assert!(margins.iter().all(|m| *m >= 0.0), "{margins:?}");
    let lin = vscpid_tune::linear::margins(&on_truth, r.keys.controller).unwrap();
    assert!(
        lin.gain_margin_db >= 6.0 && lin.phase_margin_deg >= 45.0,
        "{lin:?}"
    );
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build; CI runs it with --release"
)]
fn tuned_vscpid_meets_every_constraint_out_of_sample_and_beats_the_scenario_gains() {
    // The scenario's VSCPID (the paper's gains with a 1 m/s² boundary layer) chatters the
    // spool at its stops; tuned with Theorem 1 enforced (`h` kept above the theorem's
    // `h_min`), the boundary layer widens until the switching term stays smooth.
    let (scenario, spread) = example_study();
    let o = TuneOptions {
        plants: 64,
        out_of_sample: 200,
        evaluations: 120,
        ..opts(
            "VSCPID",
            &["kp", "kd", "h", "switching_width"],
            Enforce::ALL,
        )
    };
    let r = tune(&scenario, &spread, &o, Some(&theorem1), &|_| {}).unwrap();
    let met = r.best_out_of_sample.all_met_fraction;
    eprintln!(
        "VSCPID {:?}: rmse in-sample {} (start {}), out-of-sample {} (start {}); every constraint met on {:.1} % of 200 out-of-sample plants (start {:.1} %)",
        r.best.values, r.best.objective, r.start.objective, r.best_out_of_sample.objective,
        r.start_out_of_sample.objective, 100.0 * met, 100.0 * r.start_out_of_sample.all_met_fraction
    );
    assert!(!r.start.feasible);
    assert!(met >= 0.95, "{met}");
    assert!(r.best_out_of_sample.objective < r.start_out_of_sample.objective);
    // Theorem 1 holds for the tuned gains.
    assert!(r.best.worst_margin[5] >= 0.0, "{:?}", r.best.worst_margin);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "minutes in a debug build; CI runs it with --release"
)]
fn the_two_objective_mode_trades_tracking_for_smoothness_along_its_front() {
    // ε-constraint: each level's candidates are feasible under its tighter roughness limit,
    // and the front falls in roughness as the metric rises.
    let s = example("twochamber-dynamic.toml");
    let mut o = opts("PID", &["kp", "kd", "velocity_feedforward"], Enforce::ALL);
    o.evaluations = 30;
    o.pareto_levels = 4;
    let r = tune(&s, &PlantSpread::Nominal, &o, None, &|_| {}).unwrap();
    let limits: std::collections::BTreeSet<u64> = r
        .history
        .iter()
        .map(|e| e.roughness_limit_strokes_per_s.to_bits())
        .collect();
    assert_eq!(limits.len(), 4, "one roughness limit per level");
    for e in r.history.iter().filter(|e| e.feasible) {
        let stroke = vscpid_tune::constraints::PlantLimits::of(&s).spool_stroke_m;
        let rough = e.mean_roughness_m_per_s / stroke;
        assert!(
            rough <= e.roughness_limit_strokes_per_s * (1.0 + 1e-9),
            "{rough} > {}",
            e.roughness_limit_strokes_per_s
        );
    }
    let front: Vec<(f64, f64)> = r
        .pareto
        .iter()
        .map(|&i| (r.history[i].objective, r.history[i].mean_roughness_m_per_s))
        .collect();
    eprintln!("front (rmse m, roughness m/s): {front:?}");
    assert!(front.len() >= 3, "{front:?}");
    for w in front.windows(2) {
        assert!(w[1].0 >= w[0].0 && w[1].1 < w[0].1, "{front:?}");
    }
}
