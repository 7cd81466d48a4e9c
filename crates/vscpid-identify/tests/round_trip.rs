//! identify → identified scenario → `run` of it reproduces the record; an ideal valve; a
//! jittered record.

mod common;

use common::*;
use vscpid_identify::{excite, identify, ExciteOptions, Record, Signal};
use vscpid_sim::metrics::MetricNeeds;
use vscpid_sim::scenario::PreparedScenario;
use vscpid_sim::ColumnRecorder;

#[test]
fn the_identified_scenario_runs_and_reproduces_the_fit_record() {
    let truth = example("twochamber-dynamic.toml");
    let dir = tempfile::tempdir().unwrap();
    let ex = excite(&truth, &ExciteOptions::default(), "reference.csv").unwrap();
    std::fs::write(dir.path().join("reference.csv"), &ex.reference_csv).unwrap();
    let mut scenario = ex.scenario.clone();
    scenario.base_dir = Some(dir.path().to_path_buf());
    let id = identify(
        &scenario,
        std::slice::from_ref(&ex.record),
        &[],
        &options(&truth, [1.5, 0.5, 1.5], 1),
        &|_| {},
    )
    .unwrap();
    let reported = id
        .fits
        .iter()
        .find(|f| f.signal == Signal::Position)
        .unwrap()
        .fit_percent;
    // The identified scenario, through its TOML text as `identified.toml` holds it.
    let identified = vscpid_sim::scenario::Scenario::from_toml_str_in(
        &id.scenario.to_toml_string(),
        Some(dir.path()),
    )
    .unwrap();
    let prepared = PreparedScenario::new(&identified).unwrap();
    let mut cols = ColumnRecorder::default();
    prepared
        .run(0, MetricNeeds::CORE, &mut [&mut cols])
        .unwrap();
    let pos = cols.names.iter().position(|n| *n == "position_m").unwrap();
    let measured = ex.record.output(Signal::Position).unwrap();
    let simulated = &cols.columns[pos];
    assert_eq!(simulated.len(), measured.len());
    let run_fit = vscpid_identify::stats::fit_percent(measured, simulated);
    eprintln!("position fit: identify reports {reported:.2} %, vscpid run of identified.toml {run_fit:.2} %");
    assert!(run_fit >= reported - 0.5, "{run_fit} vs {reported}");
}

#[test]
fn an_ideal_valve_plant_is_recovered_from_the_spool_position() {
    let truth = example("twochamber-ideal-valve.toml");
    let fit = record(&truth, vscpid_identify::ExcitationKind::Multisine, 21);
    let mut o = options(&truth, [1.5, 0.5, 1.5], 1);
    o.input = vscpid_identify::InputChoice::Spool;
    let id = identify(&truth, &[fit], &[], &o, &|_| {}).unwrap();
    assert_eq!(id.input, vscpid_identify::InputKind::Spool);
    for (p, t) in id.parameters.iter().zip(truth_values(&truth)) {
        assert!(
            (p.estimate / t - 1.0).abs() < 0.03,
            "{} = {} vs {t}",
            p.key,
            p.estimate
        );
    }
}

#[test]
fn jittered_timestamps_are_replayed_at_the_measured_instants() {
    // A record logged at jittered instants (0.6 to 1.4 ms apart), the spool held between
    // them; the truth integrated independently with steps ten times finer than the replay's.
    use rand::{Rng, SeedableRng};
    use rand_distr::{Distribution, Normal};
    use vscpid_ode::{integrate_rk4, OdeSystem};
    use vscpid_plant::{Plant, PlantInput};
    use vscpid_sim::scenario::ScenarioPlants;

    struct Held<'a, P>(&'a P, PlantInput);
    impl<P: Plant<6>> OdeSystem<6> for Held<'_, P> {
        fn rhs(&self, t: f64, x: &[f64; 6], dx: &mut [f64; 6]) {
            self.0.derivatives(t, x, &self.1, dx);
        }
    }
    let truth = example("twochamber-ideal-valve.toml");
    let ScenarioPlants::TwoChamber(plants) = truth.build_plants().unwrap() else {
        panic!("two-chamber example");
    };
    let plant = &plants[0].plant;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
    let noise_y = Normal::new(0.0, 2e-6).unwrap();
    let noise_p = Normal::new(0.0, 2e4).unwrap();
    let (mut t, mut x) = (0.0f64, plant.rest_state(0.0, 0.0));
    let step = 1.0 / (truth.sample.rate_hz * truth.sample.substeps as f64) / 10.0;
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 5];
    while t < 4.0 {
        // A spool multisine with a weak centring term (the piston stays near mid-stroke).
        let spool = 2e-4
            * ((2.0 * std::f64::consts::PI * 1.3 * t).sin()
                + 0.7 * (2.0 * std::f64::consts::PI * 17.0 * t).sin()
                + 0.5 * (2.0 * std::f64::consts::PI * 71.0 * t).sin()
                + 0.4 * (2.0 * std::f64::consts::PI * 190.0 * t).sin())
            - 0.01 * x[0];
        let o = plant.outputs(&x, &PlantInput::default());
        for (c, v) in cols.iter_mut().zip([
            t,
            spool,
            o.position_m + noise_y.sample(&mut rng),
            o.cap_pressure_pa.unwrap() + noise_p.sample(&mut rng),
            o.rod_pressure_pa.unwrap() + noise_p.sample(&mut rng),
        ]) {
            c.push(v);
        }
        let dt = 1e-3 * rng.gen_range(0.6..1.4);
        let input = PlantInput {
            spool_command_m: spool,
            ..PlantInput::default()
        };
        let n = (dt / step).ceil() as usize;
        integrate_rk4(&Held(plant, input), t, t + dt, n, &mut x).unwrap();
        t += dt;
    }
    let names = ["time_s", "spool_m", "position_m", "p1_pa", "p2_pa"];
    let record = Record::from_columns(
        "jittered",
        names.iter().map(|n| n.to_string()).zip(cols).collect(),
        &Default::default(),
    )
    .unwrap();
    let o = options(&truth, [1.5, 0.5, 1.5], 1);
    let id = identify(&truth, &[record], &[], &o, &|_| {}).unwrap();
    for (p, t) in id.parameters.iter().zip(truth_values(&truth)) {
        assert!(
            (p.estimate / t - 1.0).abs() < 0.03,
            "{} = {} vs {t}",
            p.key,
            p.estimate
        );
    }
}

#[test]
fn the_replay_at_the_truth_reproduces_a_noise_free_record_of_the_closed_loop_run() {
    // `excite` records a `vscpid run` of the closed loop; the replay drives the plant open
    // loop with the logged command. Both integrate the same plant with the same steps, so at
    // the truth they must agree to rounding.
    let truth = example("twochamber-dynamic.toml");
    let o = ExciteOptions {
        noise_position_m: 0.0,
        noise_pressure_pa: 0.0,
        ..ExciteOptions::default()
    };
    let rec = excite(&truth, &o, "reference.csv").unwrap().record;
    let mut opt = options(&truth, [1.0, 1.0, 1.0], 1);
    opt.anchor_interval_s = 0.0;
    opt.patience = 1;
    let id = identify(&truth, &[rec], &[], &opt, &|_| {}).unwrap();
    for (s, y, m) in &id.comparisons[0].signals {
        let worst = y
            .iter()
            .zip(m)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let tol = match s {
            Signal::Position => 1e-12,
            _ => 1e-3,
        };
        assert!(worst < tol, "{s:?}: {worst:e}");
    }
}
