//! The shipped study scenarios (`examples/montecarlo-*.toml`) parse, validate and run.

use std::path::PathBuf;

use vscpid_study::sim::{parse_study_scenario, SimEvaluator};
use vscpid_study::{Evaluator, Sampler};

#[test]
fn shipped_study_scenarios_run() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut count = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !(name.starts_with("montecarlo-") && name.ends_with(".toml")) {
            continue;
        }
        count += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        let mut st = parse_study_scenario(&text, &path.display().to_string(), path.parent())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        st.scenario.duration_s = 1.3; // past the latest load step
        let seed = st.montecarlo.seed.unwrap_or(1);
        let ev = SimEvaluator::new(st.scenario.clone(), &st.montecarlo, seed).unwrap();
        let sampler = Sampler::new(st.montecarlo.clone(), seed);
        for i in 0..2 {
            for (c, o) in ev.controllers().iter().zip(ev.evaluate(&sampler.sample(i))) {
                let v = o.unwrap_or_else(|e| panic!("{} {c} run {i}: {e}", path.display()));
                assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{c}: {v:?}");
            }
        }
    }
    assert!(count >= 1);
}
