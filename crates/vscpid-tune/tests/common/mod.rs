//! Shared set-up of the tuning tests.

#![allow(dead_code)]

use std::path::PathBuf;

use vscpid_sim::scenario::Scenario;

/// A shipped example scenario.
pub fn example(name: &str) -> Scenario {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::from_toml_file(&p).expect("example scenario")
}

/// The Theorem 1 margins as `vscpid stability` computes them, for a VSCPID controller.
pub fn theorem1(s: &Scenario, index: usize) -> Result<[f64; 3], String> {
    let mut one = s.clone();
    one.controllers = vec![s.controllers[index].clone()];
    vscpid_paper::theorem1(&one)
        .map(|t| t.worst_relative_margins())
        .map_err(|e| e.to_string())
}
