//! The identification benchmark: an 8 s, 1 kHz multisine record of
//! examples/twochamber-dynamic.toml with 2 µm / 20 kPa noise; bulk modulus, viscous damping
//! and discharge coefficient started 50 % off; 4 starts. Prints the wall time of the fit on
//! the current rayon pool (all cores unless `RAYON_NUM_THREADS` says otherwise).
//!
//! `cargo bench -p vscpid-identify --bench identify`

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use vscpid_identify::{excite, identify, ExciteOptions, IdentifyOptions};
use vscpid_sim::scenario::Scenario;

fn main() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/twochamber-dynamic.toml");
    let truth = Scenario::from_toml_file(&path).expect("example");
    let record = excite(&truth, &ExciteOptions::default(), "reference.csv")
        .expect("excite")
        .record;
    let t = &truth.plant.twochamber;
    let keys = [
        ("plant.twochamber.bulk_modulus_pa", t.bulk_modulus_pa * 1.5),
        (
            "plant.twochamber.viscous_damping_n_s_per_m",
            t.viscous_damping_n_s_per_m * 0.5,
        ),
        (
            "plant.twochamber.discharge_coefficient",
            t.discharge_coefficient * 1.5,
        ),
    ];
    let options = IdentifyOptions {
        fit: keys.iter().map(|(k, _)| k.to_string()).collect(),
        start: keys
            .iter()
            .map(|(k, v)| (k.to_string(), *v))
            .collect::<BTreeMap<_, _>>(),
        starts: 4,
        ..IdentifyOptions::default()
    };
    let t0 = Instant::now();
    let id = identify(
        &truth,
        std::slice::from_ref(&record),
        &[],
        &options,
        &|_| {},
    )
    .expect("identify");
    let wall = t0.elapsed().as_secs_f64();
    println!(
        "identify: 8 s record at 1 kHz, 3 parameters, 4 starts, {} threads: {wall:.2} s wall, {} model replays ({:.1} ms each)",
        rayon::current_num_threads(),
        id.replays,
        1e3 * wall / id.replays as f64 * rayon::current_num_threads() as f64
    );
    for p in &id.parameters {
        println!(
            "  {} = {:.6e} ± {:.2e} {}",
            p.key, p.estimate, p.std_error, p.unit
        );
    }
}
