//! `vscpid reproduce`: the paper's two experiments on both plant models with the three laws,
//! Figures 3–6, a Theorem 1 check and computed verdicts on the six claims.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::Scenario;

use super::common::{self, law_of, Job, RunData};
use super::stability::theorem1;
use super::Context;
use crate::atomic;
use crate::report::{self, Block, Report};
use crate::verdict::{self, ClaimOutcome, ExperimentRuns, Law};

/// The long help of `vscpid reproduce` (`--help`).
pub const LONG_ABOUT: &str = "Reproduce the paper: the static (paper-static) and dynamic \
(paper-dynamic) experiments × the paper and two-chamber plant models × PID, VSPID and VSCPID: \
12 runs, written into --out as
  {static|dynamic}_{paper|twochamber}_{pid|vspid|vscpid}.csv   per-sample signals
  metrics.csv            one row per run (experiment, model, controller, every metric)
  fig3_static_trajectories_{model}.svg   fig4_static_errors_{model}.svg
  fig5_dynamic_trajectories_{model}.svg  fig6_dynamic_errors_{model}.svg
  control_{static|dynamic}_{model}.svg
  report.md, report.html  metric tables, Theorem 1 check, verdicts on the six claims\n
The verdicts (holds / partly / does not hold) are computed from the metrics by the rules \
printed in the report. Every file is written under a temporary name and renamed when complete \
(--fsync: and flushed to disk first).";

/// Arguments of `vscpid reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, short, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Also run the built-in robustness study (`vscpid montecarlo robustness`) with this many
    /// runs into `<out>/robustness` and add its summary and verdict to the report.
    #[arg(long, value_name = "RUNS")]
    pub robustness: Option<u64>,
    /// Seed of the robustness study.
    #[arg(long, default_value_t = 1)]
    pub robustness_seed: u64,
}

/// The two experiments: file-name key, built-in scenario, figure numbers.
const EXPERIMENTS: [(&str, &str, u8, u8); 2] = [
    ("static", "paper-static", 3, 4),
    ("dynamic", "paper-dynamic", 5, 6),
];

/// The two plant models.
const MODELS: [(&str, PlantModelKind); 2] = [
    ("paper", PlantModelKind::Paper),
    ("twochamber", PlantModelKind::Twochamber),
];

/// Where one run sits in the grid.
#[derive(Clone, Copy, Debug)]
struct Key {
    experiment: usize,
    model: usize,
    law: Law,
}

fn scenario_for(builtin: &str, model: PlantModelKind) -> Result<Scenario> {
    let mut s = vscpid_sim::builtin(builtin)?;
    s.plant.model = model;
    Ok(s)
}

fn controller_index(s: &Scenario, law: Law) -> Result<usize> {
    s.controllers
        .iter()
        .position(|c| law_of(c) == Some(law))
        .with_context(|| format!("built-in `{}` has no {} controller", s.name, law.label()))
}

/// The verdict inputs for one experiment on one model.
fn experiment_runs(
    keys: &[Key],
    runs: &[RunData],
    experiment: usize,
    model: usize,
    scenario: &Scenario,
) -> Result<ExperimentRuns> {
    let get = |law: Law| {
        keys.iter()
            .zip(runs)
            .find(|(k, _)| k.experiment == experiment && k.model == model && k.law == law)
            .map(|(_, r)| r.outcome())
            .context("internal: missing run")
    };
    let height = scenario
        .build_reference()?
        .step_info()
        .map_or(0.0, |(_, initial, fin)| (fin - initial).abs());
    Ok(ExperimentRuns {
        pid: get(Law::Pid)?,
        vspid: get(Law::Vspid)?,
        vscpid: get(Law::Vscpid)?,
        setpoint_height_m: height,
    })
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let out = &args.out;
    atomic::prepare_output_dir(out)?;

    let mut jobs = Vec::new();
    let mut keys = Vec::new();
    let mut scenarios = Vec::new();
    for (ei, (exp, builtin, _, _)) in EXPERIMENTS.iter().enumerate() {
        let mut row = Vec::new();
        for (mi, (model, kind)) in MODELS.iter().enumerate() {
            let scenario = scenario_for(builtin, *kind)?;
            for law in Law::ALL {
                jobs.push(Job {
                    controller_index: controller_index(&scenario, law)?,
                    scenario: scenario.clone(),
                    csv_path: out.join(format!("{exp}_{model}_{}.csv", law.id())),
                });
                keys.push(Key {
                    experiment: ei,
                    model: mi,
                    law,
                });
            }
            row.push(scenario);
        }
        scenarios.push(row);
    }

    let runs = common::execute_jobs(&jobs, "reproduce", ctx.quiet)?;

    // metrics.csv
    let rows: Vec<(Vec<String>, &RunData)> = keys
        .iter()
        .zip(&runs)
        .map(|(k, r)| {
            (
                vec![
                    EXPERIMENTS[k.experiment].0.to_string(),
                    MODELS[k.model].0.to_string(),
                    k.law.id().to_string(),
                ],
                r,
            )
        })
        .collect();
    common::write_metrics_csv(
        &out.join("metrics.csv"),
        &["experiment", "model", "controller"],
        &rows,
    )?;

    // Verdicts per model.
    let mut claims: Vec<Vec<ClaimOutcome>> = Vec::new();
    for (mi, (stat_scenario, dyn_scenario)) in scenarios[0].iter().zip(&scenarios[1]).enumerate() {
        let stat = experiment_runs(&keys, &runs, 0, mi, stat_scenario)?;
        let dynamic = experiment_runs(&keys, &runs, 1, mi, dyn_scenario)?;
        claims.push(verdict::all_claims(&stat, &dynamic));
    }

    let unit = common::output_unit(&scenarios[0][0]);
    let mut report = Report::new("vscpid: reproduction of the VSCPID paper");
    report.push(Block::Para(format!(
        "Two experiments (static: built-in paper-static, Figures 3–4; dynamic: paper-dynamic, \
         Figures 5–6) × two plant models (paper: the third-order model (1)–(4); twochamber: the \
         two-chamber model with valve dynamics) × PID, VSPID (26) and VSCPID (8) with the paper's \
         gains (24)–(25): {} runs. Controller output u in {unit}; controller rate {} Hz. The \
         verdicts below are computed from the metrics by the rules printed with each claim; a \
         run that diverged or faulted loses every comparison it is in.",
        runs.len(),
        scenarios[0][0].sample.rate_hz,
    )));
    report.push(Block::Heading(2, "Verdicts".into()));
    let models: Vec<(&str, &[ClaimOutcome])> = MODELS
        .iter()
        .zip(&claims)
        .map(|((m, _), c)| (*m, c.as_slice()))
        .collect();
    report.push(report::verdict_summary(&models));
    let failed: Vec<String> = keys
        .iter()
        .zip(&runs)
        .filter_map(|(k, r)| {
            r.failure.as_ref().map(|why| {
                format!(
                    "{} in the {} experiment on the {} model {why}: it loses every comparison it is in.",
                    k.law.label(),
                    EXPERIMENTS[k.experiment].0,
                    MODELS[k.model].0
                )
            })
        })
        .collect();
    if failed.is_empty() {
        report.push(Block::Para(
            "Every run reached its end inside the cylinder's stroke without a controller fault."
                .into(),
        ));
    } else {
        report.push(Block::Para("Failed runs:".into()));
        report.push(Block::List(failed));
    }

    for (ei, (exp, builtin, fig_traj, fig_err)) in EXPERIMENTS.iter().enumerate() {
        report.push(Block::Heading(2, format!("{exp} experiment ({builtin})")));
        report.push(Block::Para(scenarios[ei][0].description.clone()));
        report.push(Block::Heading(
            3,
            "Theorem 1 check of the paper's gains".into(),
        ));
        match theorem1(&scenarios[ei][0]) {
            Ok(t) => report.push(Block::Pre(t.to_text())),
            Err(e) => report.push(Block::Para(format!("Not evaluated: {e:#}"))),
        }
        for (mi, (model, _)) in MODELS.iter().enumerate() {
            let these: Vec<&RunData> = keys
                .iter()
                .zip(&runs)
                .filter(|(k, _)| k.experiment == ei && k.model == mi)
                .map(|(_, r)| r)
                .collect();
            report.push(Block::Heading(3, format!("{exp}, {model} model")));
            report.push(common::metrics_table(&these, unit));
            if let Some(notes) = common::failure_notes(&these) {
                report.push(notes);
            }
            let title = format!("{exp} experiment, {model} model");
            report.blocks.extend(common::standard_figures(
                out,
                [
                    format!("fig{fig_traj}_{exp}_trajectories_{model}.svg"),
                    format!("fig{fig_err}_{exp}_errors_{model}.svg"),
                    format!("control_{exp}_{model}.svg"),
                ],
                &title,
                &these,
                unit,
            )?);
        }
    }

    report.push(Block::Heading(2, "The six claims".into()));
    for ((model, _), model_claims) in MODELS.iter().zip(&claims) {
        report.push(Block::Heading(3, format!("{model} model")));
        for c in model_claims {
            report.blocks.extend(report::claim_blocks(model, c));
        }
    }
    if let Some(runs) = args.robustness {
        let dir = out.join("robustness");
        let blocks = super::montecarlo::robustness_blocks(
            ctx,
            runs,
            args.robustness_seed,
            &dir,
            "robustness",
        )?;
        report.blocks.extend(blocks);
    } else {
        report.push(Block::Heading(2, "Robustness".into()));
        report.push(Block::Para(
            "Claim 6's \"robust\" is judged above only on the two nominal runs, as in the paper. \
             `vscpid reproduce --robustness N` adds the built-in paired Monte Carlo study (dynamic \
             experiment, two-chamber model, βe ±20 %, ps ±10 %, M ±50 %, load steps 0–30 % of \
             ps·A1) with its summary and verdict to this report; docs/robustness.md has a \
             10,000-run result."
                .into(),
        ));
    }
    report.push(Block::Heading(2, "Metric definitions".into()));
    report.push(Block::Para(
        "As computed by vscpid-sim (see its metrics module): e = y − x1d; settling time is the \
         first sample after the last one outside the 2 % band of the step (evaluated before the \
         load event); steady-state error is the mean e over the last 10 % of the run; \
         disturbance peak error is max |e| after the load event and recovery time the time until \
         |e| is back in band; phase lag is from a single-bin DFT at the reference frequency \
         (degrees, positive = position lags); reversal roughness is the total variation of e \
         near reference-velocity reversals per second."
            .into(),
    ));
    atomic::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    atomic::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;

    for ((model, _), c) in MODELS.iter().zip(&claims) {
        let v: Vec<String> = c
            .iter()
            .map(|c| format!("{}: {}", c.number, c.verdict))
            .collect();
        println!("{model:>10} model: {}", v.join(", "));
    }
    let [h, p, n] = report::count_verdicts(claims.iter().flatten());
    println!(
        "{h} holds, {p} partly, {n} does not hold; wrote {}",
        out.display()
    );
    Ok(())
}
