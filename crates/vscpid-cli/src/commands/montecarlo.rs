//! `vscpid montecarlo`: a paired Monte Carlo study of a scenario's controllers (see
//! `docs/robustness.md`), and the robustness section of the reproduction report.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, Result};
use vscpid_study::output::study_inputs;
use vscpid_study::robustness::{robustness_verdict, RobustnessVerdict};
use vscpid_study::sim::{
    parse_study_scenario, robustness_scenario_toml, SimEvaluator, StudyScenario,
};
use vscpid_study::summary::{file_stem, g};
use vscpid_study::{run_study_in, RunOptions, Shard, Summary};

use super::Context;
use crate::progress;
use crate::report::Block;
use vscpid_output::OutputDir;

/// Arguments of `vscpid montecarlo`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Run every controller of a scenario on the same N random samples of \
the `[montecarlo]` section (uncertain ParameterScaling factors and load steps) and write:\n\n\
  runs.csv        one row per run: the sample and every controller's metrics\n\
  summary.csv     mean, std, p5/p50/p95, worst case per controller and metric\n\
  pairwise.csv    win rates and Wilcoxon signed-rank tests per controller pair and metric\n\
  summary.md      the same as tables; ecdf-<metric>.svg plots\n\
  study.toml      seed, runs, shard, scenario hash (used by `vscpid merge`)\n\n\
Run i draws from ChaCha8(seed) stream i: the files are identical whatever --threads and \
--shard. SCENARIO may be `robustness`, the built-in study of the paper's dynamic experiment \
on the two-chamber model."
)]
pub struct Args {
    /// Scenario TOML file with a `[montecarlo]` section, or `robustness`.
    pub scenario: PathBuf,
    /// Number of runs of the whole study (default: `[montecarlo] runs`).
    #[arg(long)]
    pub runs: Option<u64>,
    /// Study seed (default: `[montecarlo] seed`, else 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (0 = one per core; at most 4 per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Run only the K-th of N contiguous slices of the run indices (1-based), e.g. `2/8`.
    #[arg(long, default_value = "1/1")]
    pub shard: String,
    /// Output directory (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Simulate every run on its own (no lockstep batches): the same output files, for timing
    /// the batches against the scalar loop.
    #[arg(long)]
    pub scalar: bool,
}

/// Loads a study scenario file, or the built-in `robustness` study.
pub fn load_study(path: &Path) -> Result<StudyScenario> {
    if !path.exists() && path.to_str() == Some("robustness") {
        return Ok(parse_study_scenario(
            &robustness_scenario_toml()?,
            "robustness",
            None,
        )?);
    }
    if !path.exists() {
        let near = path
            .to_str()
            .and_then(|name| vscpid_output::suggest::did_you_mean(name, ["robustness"]));
        if let Some(near) = near {
            anyhow::bail!(
                "invalid study file {}: no such file, nor a built-in study; did you mean the \
                 built-in {near}?",
                path.display()
            );
        }
    }
    let text =
        vscpid_output::input::read_text(path, vscpid_output::input::Limit::TEXT, "scenario file")?;
    Ok(parse_study_scenario(
        &text,
        &path.display().to_string(),
        path.parent(),
    )?)
}

/// The evaluator of `study`'s runs; `batched` lets the study run lockstep batches where the
/// scenario allows (the same results).
fn evaluator(study: &StudyScenario, options: &RunOptions, batched: bool) -> Result<SimEvaluator> {
    Ok(
        SimEvaluator::new(study.scenario.clone(), &study.montecarlo, options.seed)?
            .batched(batched),
    )
}

/// Runs a study with a progress bar into `out`, a folder inside `folder`.
fn run(
    ctx: &Context,
    study: &StudyScenario,
    ev: &SimEvaluator,
    options: RunOptions,
    out: &Path,
    folder: &OutputDir,
) -> Result<Summary> {
    let (first, end) = options.shard.range(options.runs);
    let pb = progress::bar(end - first, "montecarlo", ctx.quiet);
    let summary = run_study_in(
        folder,
        out,
        &study.canonical,
        &study.montecarlo,
        ev,
        options,
        &|done| pb.set_position(done),
    );
    pb.finish_and_clear();
    Ok(summary?)
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let shard = Shard::parse(&args.shard)?;
    let study = load_study(&args.scenario)?;
    let options = study.run_options(args.runs, args.seed, args.threads, shard)?;
    let runs = options.runs;
    let t0 = std::time::Instant::now();
    let inputs = study_inputs(&study.canonical, &options)
        .with("scenario", args.scenario.display().to_string());
    // The scenario's simulation setup is checked before the folder is opened.
    let ev = evaluator(&study, &options, !args.scalar)?;
    let folder = vscpid_output::begin(&args.out, "montecarlo", inputs)?;
    let summary = run(ctx, &study, &ev, options, &args.out, &folder)?;
    let (first, end) = shard.range(runs);
    eprintln!(
        "{} runs ({first}..{end} of {runs}) x {} controllers in {:.1} s -> {}",
        end - first,
        summary.controllers.len(),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    // Some failed runs (a study with none valid is the library's error): how many, and why.
    for line in summary.failure_lines() {
        eprintln!("warning: {line}");
    }
    crate::stdout::write_then_finish(&summary.markdown_tables(), folder)
}

/// Runs the built-in robustness study (`runs` runs, `seed`) into `dir` and returns the blocks of
/// the reproduction report's robustness section; figures are referenced as `rel_dir/…`.
pub fn robustness_blocks(
    ctx: &Context,
    runs: u64,
    seed: u64,
    dir: &Path,
    rel_dir: &str,
    folder: &OutputDir,
) -> Result<Vec<Block>> {
    let study = load_study(Path::new("robustness"))?;
    let options = study.run_options(Some(runs), Some(seed), 0, Shard::WHOLE)?;
    let ev = evaluator(&study, &options, true)?;
    let summary = run(ctx, &study, &ev, options, dir, folder)?;
    let mut b = vec![
        Block::Heading(2, "Robustness (Monte Carlo)".into()),
        Block::Para(format!(
            "The dynamic experiment (paper-dynamic) on the two-chamber model, {runs} runs with seed {seed}: \
             βe, ps and M scaled by U(0.8, 1.2), U(0.9, 1.1) and U(0.5, 1.5), and a load step at 1 s of \
             U(0, 0.3)·ps·A1 (nominal ps·A1 = {} N). Every controller runs on the same samples. Percentiles \
             are type 7; the paired test is Wilcoxon's signed-rank test (normal approximation). Files: {rel_dir}/.",
            g(vscpid_study::sim::max_force_n(&study.scenario))
        )),
    ];
    for m in &summary.metrics {
        b.push(Block::Heading(
            3,
            format!("{m} [{}]", vscpid_study::summary::metric_unit(m)),
        ));
        b.push(Block::Table {
            header: [
                "controller",
                "mean",
                "std",
                "p5",
                "p50",
                "p95",
                "worst (run)",
                "failed",
            ]
            .map(String::from)
            .to_vec(),
            rows: summary
                .stats
                .iter()
                .filter(|s| &s.metric == m)
                .map(|s| {
                    vec![
                        s.controller.clone(),
                        g(s.mean),
                        g(s.std),
                        g(s.p05),
                        g(s.p50),
                        g(s.p95),
                        format!(
                            "{} ({})",
                            g(s.worst),
                            s.worst_index.map_or("-".into(), |i| i.to_string())
                        ),
                        s.failed.to_string(),
                    ]
                })
                .collect(),
        });
        b.push(Block::Table {
            header: [
                "a vs b",
                "a wins",
                "ties",
                "b wins",
                "a win rate",
                "median(a − b)",
                "Wilcoxon p",
            ]
            .map(String::from)
            .to_vec(),
            rows: summary
                .pairs
                .iter()
                .filter(|p| &p.metric == m)
                .map(|p| {
                    vec![
                        format!("{} vs {}", p.a, p.b),
                        p.wins.a_wins.to_string(),
                        p.wins.ties.to_string(),
                        p.wins.b_wins.to_string(),
                        format!("{:.3}", p.wins.win_rate()),
                        g(p.median_diff),
                        vscpid_study::summary::pval(p.wilcoxon.p_value),
                    ]
                })
                .collect(),
        });
        let file = format!("ecdf-{}.svg", file_stem(m));
        let svg = std::fs::read_to_string(dir.join(&file))
            .with_context(|| format!("cannot read {}", dir.join(&file).display()))?;
        b.push(Block::Figure {
            caption: format!("Empirical CDF of {m} over {runs} runs"),
            file: format!("{rel_dir}/{file}"),
            svg,
        });
    }
    let (v, reasons) = robustness_verdict(&summary, "VSCPID");
    b.push(Block::Para(format!(
        "Verdict on the robustness claim (VSCPID best under parameter and load uncertainty): {}.{}",
        v.word(),
        if v == RobustnessVerdict::Supported {
            ""
        } else {
            " Reasons:"
        }
    )));
    b.push(Block::List(reasons));
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(shard: &str, runs: Option<u64>, out: &Path) -> Args {
        Args {
            scenario: PathBuf::from("robustness"),
            runs,
            seed: Some(3),
            threads: 1,
            shard: shard.into(),
            out: out.to_path_buf(),
            scalar: false,
        }
    }

    #[test]
    fn bad_command_lines_are_errors_naming_the_value() {
        let t = tempfile::tempdir().unwrap();
        let ctx = Context { quiet: true };
        for (shard, needle) in [
            ("0/4", "1..=4"),
            ("5/4", "1..=4"),
            ("1/0", ">= 1"),
            ("x", "K/N"),
        ] {
            let e = execute(&ctx, &args(shard, Some(10), t.path())).unwrap_err();
            let msg = format!("{e:#}");
            assert!(
                msg.contains("--shard") && msg.contains(needle),
                "{shard}: {msg}"
            );
        }
        let e = execute(&ctx, &args("1/1", None, t.path())).unwrap_err();
        assert!(format!("{e:#}").contains("--runs"), "{e:#}");
        let e = execute(&ctx, &args("1/1", Some(0), t.path())).unwrap_err();
        assert!(format!("{e:#}").contains("--runs"));
        // Nothing was written.
        assert_eq!(std::fs::read_dir(t.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_bad_montecarlo_section_is_an_error_naming_the_key() {
        let t = tempfile::tempdir().unwrap();
        let path = t.path().join("s.toml");
        std::fs::write(
            &path,
            "[montecarlo.parameters]\nmass = { distribution = \"uniform\", low = 1.5, high = 0.5 }\n",
        )
        .unwrap();
        let e = load_study(&path).unwrap_err();
        let msg = format!("{e:#}");
        assert!(
            msg.contains("montecarlo.parameters.mass.low") && msg.contains("reversed"),
            "{msg}"
        );
    }
}
