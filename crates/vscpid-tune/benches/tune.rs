//! The tuning benchmark: kp, ki, kd of the PID of examples/tune-twochamber.toml over 64 plants
//! of its spread, 60 candidate evaluations, no out-of-sample check. Prints the wall time on
//! the current rayon pool (every core unless `RAYON_NUM_THREADS` says otherwise).
//!
//! `cargo bench -p vscpid-tune --bench tune`

use std::path::PathBuf;
use std::time::Instant;

use vscpid_tune::{tune, PlantSpread, TuneOptions};

fn main() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/tune-twochamber.toml");
    let text = std::fs::read_to_string(&path).expect("example");
    let study =
        vscpid_study::sim::parse_study_scenario(&text, "tune-twochamber.toml", path.parent())
            .expect("study file");
    let spread = PlantSpread::Study(Box::new(study.montecarlo));
    let options = TuneOptions {
        controller: Some("PID".into()),
        keys: vec!["kp".into(), "ki".into(), "kd".into()],
        plants: 64,
        out_of_sample: 0,
        evaluations: 60,
        ..TuneOptions::default()
    };
    let t0 = Instant::now();
    let r = tune(&study.scenario, &spread, &options, None, &|_| {}).expect("tune");
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "tune: 3 gains x 64 plants, {} evaluations, {} threads: {wall:.1} s wall ({:.1} ms per plant run)",
        r.history.len(),
        rayon::current_num_threads(),
        1e3 * wall * rayon::current_num_threads() as f64 / (r.history.len() * 64) as f64
    );
    println!(
        "  kp = {:.4e}, ki = {:.4e}, kd = {:.4e}: mean rmse {:.4e} m (start {:.4e} m)",
        r.best.values[0], r.best.values[1], r.best.values[2], r.best.objective, r.start.objective
    );
}
