//! Shared set-up of the identification tests: the shipped two-chamber example as the truth.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::PathBuf;

use vscpid_identify::{excite, ExcitationKind, ExciteOptions, IdentifyOptions, Record};
use vscpid_sim::scenario::Scenario;

/// The repository's examples folder.
pub fn examples() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// A shipped example scenario.
pub fn example(name: &str) -> Scenario {
    Scenario::from_toml_file(&examples().join(name)).expect("example scenario")
}

/// The three parameters of the recovery test.
pub const KEYS: [&str; 3] = [
    "plant.twochamber.bulk_modulus_pa",
    "plant.twochamber.viscous_damping_n_s_per_m",
    "plant.twochamber.discharge_coefficient",
];

/// An excitation record of `truth` (8 s, 1 kHz, 2 µm / 20 kPa noise) with `seed`.
pub fn record(truth: &Scenario, kind: ExcitationKind, seed: u64) -> Record {
    let o = ExciteOptions {
        kind,
        seed,
        ..ExciteOptions::default()
    };
    excite(truth, &o, "reference.csv").expect("excite").record
}

/// Fit options for `KEYS`, starting at `factors` times the truth.
pub fn options(truth: &Scenario, factors: [f64; 3], starts: usize) -> IdentifyOptions {
    let t = &truth.plant.twochamber;
    let values = [
        t.bulk_modulus_pa,
        t.viscous_damping_n_s_per_m,
        t.discharge_coefficient,
    ];
    let mut start = BTreeMap::new();
    for ((k, v), f) in KEYS.iter().zip(values).zip(factors) {
        start.insert(k.to_string(), v * f);
    }
    IdentifyOptions {
        fit: KEYS.iter().map(|k| k.to_string()).collect(),
        start,
        starts,
        ..IdentifyOptions::default()
    }
}

/// The truth's values of `KEYS`.
pub fn truth_values(truth: &Scenario) -> [f64; 3] {
    let t = &truth.plant.twochamber;
    [
        t.bulk_modulus_pa,
        t.viscous_damping_n_s_per_m,
        t.discharge_coefficient,
    ]
}
