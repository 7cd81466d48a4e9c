//! The real simulator through the study machinery: `--threads 1` and `--threads 2` give the
//! same bytes, and merged shards equal the unsharded run, on the built-in robustness study
//! (shortened to keep the test quick), and on the same study on the paper model, whose runs go
//! through lockstep batches (`vscpid_sim::batch`): batched, with `--scalar`, any threads, any
//! shards, the same bytes.

use std::fs;
use std::path::Path;

use vscpid_sim::scenario::PlantModelKind;
use vscpid_study::sim::{parse_study_scenario, robustness_scenario_toml, SimEvaluator};
use vscpid_study::{merge, run_study, RunOptions, Shard};

fn study_on(model: &str) -> vscpid_study::sim::StudyScenario {
    let mut text = robustness_scenario_toml()
        .unwrap()
        .replace("duration_s = 2.0", "duration_s = 1.1")
        .replace("model = \"twochamber\"", &format!("model = \"{model}\""));
    if model == "paper" {
        // The paper's 4 substeps: with the two-chamber study's single RK4 step per sample every
        // paper-model run leaves the state's finite range at about 0.2 s (no valid run).
        text = text.replace("substeps = 1\n", "substeps = 4\n");
    }
    let st = parse_study_scenario(&text, "robustness-short", None).unwrap();
    assert_eq!(st.scenario.duration_s, 1.1);
    st
}

fn run(dir: &Path, threads: usize, shard: Shard) {
    run_on(dir, "twochamber", 10, threads, shard, true);
}

fn run_on(dir: &Path, model: &str, runs: u64, threads: usize, shard: Shard, batched: bool) {
    let st = study_on(model);
    let ev = SimEvaluator::new(st.scenario.clone(), &st.montecarlo, 9)
        .unwrap()
        .batched(batched);
    run_study(
        dir,
        &st.canonical,
        &st.montecarlo,
        &ev,
        RunOptions {
            seed: 9,
            runs,
            threads,
            shard,
        },
        &|_| {},
    )
    .unwrap();
}

/// The study's file names in `dir` (the output writer's `.vscpid-…` manifest and lock, which
/// name the command and its inputs, left out).
fn study_files(dir: &Path) -> Vec<std::ffi::OsString> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| !n.to_string_lossy().starts_with(".vscpid-"))
        .collect()
}

fn same(a: &Path, b: &Path) {
    let mut names = study_files(a);
    names.sort();
    let mut names_b = study_files(b);
    names_b.sort();
    assert_eq!(names, names_b);
    for n in names {
        assert!(
            fs::read(a.join(&n)).unwrap() == fs::read(b.join(&n)).unwrap(),
            "{n:?} differs"
        );
    }
}

#[test]
fn simulated_study_is_thread_and_shard_invariant() {
    let t = tempfile::tempdir().unwrap();
    let p = t.path();
    run(&p.join("t1"), 1, Shard::WHOLE);
    run(&p.join("t2"), 2, Shard::WHOLE);
    same(&p.join("t1"), &p.join("t2"));
    let runs = fs::read_to_string(p.join("t1/runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 11);
    assert!(!runs.contains("NaN"), "a run failed:\n{runs}");
    for k in 1..=3 {
        run(&p.join(format!("s{k}")), 2, Shard::try_new(k, 3).unwrap());
    }
    let shards: Vec<_> = (1..=3).map(|k| p.join(format!("s{k}"))).collect();
    merge(&shards, &p.join("merged")).unwrap();
    same(&p.join("t1"), &p.join("merged"));
}

#[test]
fn batched_paper_model_study_is_thread_shard_and_batch_invariant() {
    // 19 runs: two full lockstep groups and a partial one; shards of 7, 6, 6 regroup them.
    let t = tempfile::tempdir().unwrap();
    let p = t.path();
    assert_eq!(
        study_on("paper").scenario.plant.model,
        PlantModelKind::Paper
    );
    run_on(&p.join("scalar"), "paper", 19, 1, Shard::WHOLE, false);
    run_on(&p.join("b1"), "paper", 19, 1, Shard::WHOLE, true);
    run_on(&p.join("b2"), "paper", 19, 2, Shard::WHOLE, true);
    same(&p.join("scalar"), &p.join("b1"));
    same(&p.join("scalar"), &p.join("b2"));
    let runs = fs::read_to_string(p.join("b1/runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 20);
    // Most runs complete (PID and VSCPID), so the comparison covers metric values, not only
    // failure records.
    let summary = fs::read_to_string(p.join("b1/summary.csv")).unwrap();
    // Columns: controller, metric, runs (with a value), failed, ...
    let ok_runs = |controller: &str| -> u64 {
        summary
            .lines()
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|c| c[0] == controller)
            .map(|c| c[2].parse::<u64>().unwrap())
            .min()
            .unwrap()
    };
    assert!(ok_runs("PID") > 10 && ok_runs("VSCPID") > 10, "{summary}");
    for k in 1..=3 {
        let shard = Shard::try_new(k, 3).unwrap();
        run_on(&p.join(format!("s{k}")), "paper", 19, 2, shard, true);
    }
    let shards: Vec<_> = (1..=3).map(|k| p.join(format!("s{k}"))).collect();
    merge(&shards, &p.join("merged")).unwrap();
    same(&p.join("scalar"), &p.join("merged"));
}

/// A controller or metric listed twice in `[montecarlo]` is rejected, naming both positions.
#[test]
fn duplicate_montecarlo_entries_are_rejected() {
    let base =
        "duration_s = 0.01\n[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"vscpid\"\n";
    let cases = [
        (
            "[montecarlo]\ncontrollers = [\"PID\", \"VSCPID\", \"PID\"]\n",
            "montecarlo.controllers[2]",
            "montecarlo.controllers[0]",
        ),
        (
            "[montecarlo]\nmetrics = [\"ise\", \"iae\", \"iae\"]\n",
            "montecarlo.metrics[2]",
            "montecarlo.metrics[1]",
        ),
    ];
    for (mc, at, first) in cases {
        let st = parse_study_scenario(&format!("{base}{mc}"), "dup", None).unwrap();
        let e = match SimEvaluator::new(st.scenario.clone(), &st.montecarlo, 1) {
            Ok(_) => panic!("accepted {mc}"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(at) && e.contains(first), "{e}");
    }
    let ok = format!("{base}[montecarlo]\ncontrollers = [\"VSCPID\", \"PID\"]\n");
    let st = parse_study_scenario(&ok, "ok", None).unwrap();
    SimEvaluator::new(st.scenario.clone(), &st.montecarlo, 1).unwrap();
}
