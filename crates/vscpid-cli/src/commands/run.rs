//! `vscpid run`: every controller of a scenario file, with CSVs, metrics, plots and a report.

use std::path::PathBuf;

use anyhow::Result;

use vscpid_paper::theorem1;

use vscpid_sim::PreparedScenario;

use super::common::{self, file_stem, TableRun};
use super::Context;
use crate::progress;
use crate::report::{Block, Report};
use vscpid_output::{self as output, Inputs};

/// The long help of `vscpid run` (`--help`).
pub const LONG_ABOUT: &str =
    "Run every controller of a scenario file (each separately, in parallel) \
and write into --out:
  {scenario}_{controller}.csv   one row per controller sample (the simulator's CSV columns)
  metrics.csv                   one row per controller: every metric, SI units
  {scenario}_trajectories.svg, {scenario}_errors.svg, {scenario}_control.svg,
  {scenario}_valve.svg (spool against its stroke, chamber pressures against floor and supply)
  report.md, report.html        metric table, figures and the Theorem 1 check (for VSCPID)\n
Every file is written under a temporary name and renamed when complete; .vscpid-manifest.toml \
lists the files and says whether the run completed (a rerun replaces the previous results as a \
whole; a non-empty folder not written by vscpid is refused). A CSV above 10 million rows needs \
--csv-every N or --no-csv-limit.";

/// Arguments of `vscpid run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file (or the name of a built-in: paper-static, paper-dynamic).
    pub scenario: PathBuf,
    /// Output directory (created if missing) [default: out/run/{scenario}].
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Per-sample CSV options.
    #[command(flatten)]
    pub csv: common::CsvOptions,
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let scenario = common::load_scenario(&args.scenario)?;
    let stem = if scenario.name.trim().is_empty() {
        args.scenario
            .file_stem()
            .map_or("scenario".to_string(), |s| file_stem(&s.to_string_lossy()))
    } else {
        file_stem(&scenario.name)
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out/run").join(&stem));
    args.csv.check(&scenario)?;
    let inputs = Inputs::new().with("scenario", args.scenario.display().to_string());
    let folder = output::begin(&out, "run", inputs)?;

    let prepared = PreparedScenario::new(&scenario)?;
    let csv_paths: Vec<PathBuf> = scenario
        .controllers
        .iter()
        .map(|c| out.join(format!("{stem}_{}.csv", file_stem(&c.name()))))
        .collect();
    let bar = progress::bar(csv_paths.len() as u64, "running", ctx.quiet);
    let runs = prepared.run_all_with(|p, i| {
        let run = common::run_controller(p, i, &csv_paths[i], args.csv);
        bar.inc(1);
        run
    });
    bar.finish_and_clear();
    let runs = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let rows: Vec<_> = runs
        .iter()
        .map(|r| {
            (
                vec![scenario.name.clone(), r.model.clone(), r.controller.clone()],
                &r.outcome,
                r.summary.as_ref(),
            )
        })
        .collect();
    common::write_metrics_csv(
        &out.join("metrics.csv"),
        &["scenario", "model", "controller"],
        &rows,
    )?;

    let unit = common::output_unit(&scenario);
    let mut report = Report::new(format!("vscpid run: {}", scenario.name));
    report.push(Block::Para(scenario.description.clone()));
    report.push(Block::Para(format!(
        "Plant model: {}. Duration {} s, controller rate {} Hz, {} RK4 substeps. Controller output u in {unit}.",
        runs.first().map_or("?", |r| r.model.as_str()),
        scenario.duration_s,
        scenario.sample.rate_hz,
        scenario.sample.substeps
    )));
    report.push(Block::Heading(2, "Metrics".into()));
    let table: Vec<TableRun<'_>> = runs
        .iter()
        .map(|r| (r.controller.as_str(), &r.outcome, r.summary.as_ref()))
        .collect();
    report.push(common::metrics_table(&table, unit));
    let notes: Vec<(&str, &str, &_)> = runs
        .iter()
        .map(|r| (r.controller.as_str(), r.model.as_str(), &r.outcome))
        .collect();
    if let Some(notes) = common::failure_notes(&notes) {
        report.push(notes);
    }
    report.push(Block::Heading(2, "Theorem 1".into()));
    match theorem1(&scenario) {
        Ok(t) => {
            report.push(Block::Pre(t.to_text()));
            let run = runs
                .iter()
                .find(|r| r.controller == t.controller)
                .and_then(|r| r.summary.as_ref());
            report.push(Block::Para(t.saturation_caveat(run.map(|s| &s.metrics))));
        }
        Err(e) => report.push(Block::Para(format!("Not evaluated: {e}"))),
    }
    report.push(Block::Heading(2, "Figures".into()));
    report.blocks.extend(common::standard_figures(
        &out,
        [
            format!("{stem}_trajectories.svg"),
            format!("{stem}_errors.svg"),
            format!("{stem}_control.svg"),
        ],
        &scenario.name,
        &runs.iter().map(|r| r.trace.clone()).collect::<Vec<_>>(),
        unit,
    )?);
    report.push(common::valve_figure(
        &out,
        &format!("{stem}_valve.svg"),
        &scenario,
        &runs.iter().map(|r| r.trace.clone()).collect::<Vec<_>>(),
    )?);
    report.push(Block::Heading(2, "Scenario".into()));
    report.push(Block::Pre(scenario.to_toml_string()));
    output::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    output::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;

    let mut text = String::new();
    for r in &runs {
        text += &format!("{:>10}: {}\n", r.controller, r.status());
    }
    text += &format!("wrote {}\n", out.display());
    let all_failed = vscpid_sim::RunOutcome::all_failed(runs.iter().map(|r| &r.outcome));
    crate::stdout::write_then_finish(&text, folder)?;
    if all_failed {
        anyhow::bail!(
            "every controller of {} failed (the outputs in {} say why)",
            args.scenario.display(),
            out.display()
        );
    }
    Ok(())
}
