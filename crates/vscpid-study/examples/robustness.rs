//! Runs the built-in robustness study: `cargo run --release -p vscpid-study --example robustness
//! -- RUNS THREADS OUT_DIR` (a benchmark helper; the CLI's `vscpid robustness` is the real entry).

use std::time::Instant;

use vscpid_study::sim::{parse_study_scenario, robustness_scenario_toml, SimEvaluator};
use vscpid_study::{run_study, RunOptions, Shard};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let runs: u64 = args.get(1).map_or(Ok(100), |s| s.parse())?;
    let threads: usize = args.get(2).map_or(Ok(0), |s| s.parse())?;
    let out = args
        .get(3)
        .cloned()
        .unwrap_or_else(|| "robustness-out".into());
    let st = parse_study_scenario(&robustness_scenario_toml()?, "robustness", None)?;
    let ev = SimEvaluator::new(st.scenario.clone(), &st.montecarlo, 1)?;
    let t0 = Instant::now();
    let summary = run_study(
        out.as_ref(),
        &st.canonical,
        &st.montecarlo,
        &ev,
        RunOptions {
            seed: 1,
            runs,
            threads,
            shard: Shard::WHOLE,
        },
        &|_| {},
    )?;
    eprintln!(
        "{runs} runs x {} controllers, {threads} threads: {:.2} s",
        summary.controllers.len(),
        t0.elapsed().as_secs_f64()
    );
    print!("{}", summary.markdown_tables());
    Ok(())
}
