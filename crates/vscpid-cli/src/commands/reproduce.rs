//! `vscpid reproduce`: the paper's two experiments on both plant models with the three laws,
//! Figures 3–6, a Theorem 1 check and computed verdicts on the six claims.

use std::path::PathBuf;

use anyhow::Result;
use vscpid_paper::reproduce::{reproduce_with, Options, PlannedRun, EXPERIMENTS, MODELS};
use vscpid_paper::verdict::{ClaimOutcome, Verdict};

use super::common::{self, TableRun};
use super::Context;
use crate::plot::Trace;
use crate::progress;
use crate::report::{self, Block, Report};
use vscpid_output::{self as output, Inputs};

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
(--fsync: and flushed to disk first); .vscpid-manifest.toml lists the files and says whether \
the run completed (a rerun replaces the previous results as a whole; a non-empty folder not \
written by vscpid is refused).";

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
    /// Per-sample CSV options.
    #[command(flatten)]
    pub csv: common::CsvOptions,
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let out = &args.out;
    if args.robustness == Some(0) {
        return Err(vscpid_study::StudyError::invalid(
            "--robustness",
            0,
            "must be >= 1 (Monte Carlo runs)",
        )
        .into());
    }
    let command = if args.robustness.is_some() {
        "reproduce --robustness"
    } else {
        "reproduce"
    };
    let inputs = match args.robustness {
        Some(runs) => Inputs::new()
            .with("robustness_runs", runs.to_string())
            .with("robustness_seed", args.robustness_seed.to_string()),
        None => Inputs::new(),
    };
    let folder = output::begin(out, command, inputs)?;

    let bar = progress::bar(12, "reproduce", ctx.quiet);
    let (rep, traces) = reproduce_with(&Options::default(), |p: &PlannedRun| {
        let csv = out.join(format!("{}.csv", p.key.stem()));
        let r = common::with_csv_and_trace(
            &csv,
            p.key.law.label().to_string(),
            &p.scenario,
            args.csv,
            |obs| p.run(obs),
        );
        bar.inc(1);
        r
    })?;
    bar.finish_and_clear();
    let scenarios = &rep.scenarios;
    let runs = &rep.runs;
    let claims = &rep.claims;

    // metrics.csv
    let rows: Vec<_> = runs
        .iter()
        .map(|r| {
            (
                vec![
                    r.key.experiment().id.to_string(),
                    r.key.model().id.to_string(),
                    r.key.law.id().to_string(),
                ],
                &r.outcome,
                r.summary.as_ref(),
            )
        })
        .collect();
    common::write_metrics_csv(
        &out.join("metrics.csv"),
        &["experiment", "model", "controller"],
        &rows,
    )?;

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
        .zip(claims)
        .map(|(m, c)| (m.id, c.as_slice()))
        .collect();
    report.push(report::verdict_summary(&models));
    let failed: Vec<String> = rep
        .failed()
        .filter_map(|r| {
            r.outcome.detail().map(|why| {
                format!(
                    "{} in the {} experiment on the {} model {why}: it loses every comparison it is in.",
                    r.key.law.label(),
                    r.key.experiment().id,
                    r.key.model().id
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

    for (ei, e) in EXPERIMENTS.iter().enumerate() {
        let (exp, builtin, [fig_traj, fig_err]) = (e.id, e.builtin, e.figures);
        report.push(Block::Heading(2, format!("{exp} experiment ({builtin})")));
        report.push(Block::Para(scenarios[ei][0].description.clone()));
        report.push(Block::Heading(
            3,
            "Theorem 1 check of the paper's gains".into(),
        ));
        match &rep.theorem1[ei] {
            Ok(t) => report.push(Block::Pre(t.to_text())),
            Err(e) => report.push(Block::Para(format!("Not evaluated: {e}"))),
        }
        for (mi, m) in MODELS.iter().enumerate() {
            let model = m.id;
            let idx: Vec<usize> = (0..runs.len())
                .filter(|&i| runs[i].key.experiment == ei && runs[i].key.model == mi)
                .collect();
            let table: Vec<TableRun<'_>> = idx
                .iter()
                .map(|&i| {
                    (
                        runs[i].key.law.label(),
                        &runs[i].outcome,
                        runs[i].summary.as_ref(),
                    )
                })
                .collect();
            let these: Vec<Trace> = idx.iter().map(|&i| traces[i].clone()).collect();
            report.push(Block::Heading(3, format!("{exp}, {model} model")));
            report.push(common::metrics_table(&table, unit));
            let notes: Vec<(&str, &str, &_)> = idx
                .iter()
                .map(|&i| (runs[i].key.law.label(), model, &runs[i].outcome))
                .collect();
            if let Some(notes) = common::failure_notes(&notes) {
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
    for (m, model_claims) in MODELS.iter().zip(claims) {
        report.push(Block::Heading(3, format!("{} model", m.id)));
        for c in model_claims {
            report.blocks.extend(report::claim_blocks(m.id, c));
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
            &folder,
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
    report.blocks.extend(robustness_of_verdicts(&rep.claims)?);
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
    output::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    output::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;

    let mut text = String::new();
    for (m, c) in MODELS.iter().zip(claims) {
        let model = m.id;
        let v: Vec<String> = c
            .iter()
            .map(|c| format!("{}: {}", c.number, c.verdict))
            .collect();
        text += &format!("{model:>10} model: {}\n", v.join(", "));
    }
    let [h, p, n] = report::count_verdicts(claims.iter().flatten());
    text += &format!(
        "{h} holds, {p} partly, {n} does not hold; wrote {}\n",
        out.display()
    );
    let all_failed = vscpid_sim::RunOutcome::all_failed(rep.runs.iter().map(|r| &r.outcome));
    crate::stdout::write_then_finish(&text, folder)?;
    if all_failed {
        anyhow::bail!(
            "every run of the reproduction failed (the outputs in {} say why)",
            out.display()
        );
    }
    Ok(())
}

/// "How robust are these verdicts?": a pointer to `vscpid claims` and a quick map (the default
/// reading and five single changes, `vscpid_paper::claim_map::quick_map`).
fn robustness_of_verdicts(claims: &[Vec<ClaimOutcome>]) -> Result<Vec<Block>> {
    use vscpid_paper::claim_map::{quick_map, MapVerdict};
    let quick = quick_map(&Options::default())?;
    let mut blocks = vec![
        Block::Heading(2, "How robust are these verdicts?".into()),
        Block::Para(
            "The verdicts above are those of one reading of the paper: u in mm of spool, 10 kHz \
             zero-order hold, sign(s), a 2000 N load over 1 ms at 1 s, 50 mm / 1 Hz, a 20 mm \
             set-point, the two-chamber model's 100 Hz valve, PID without integral action. The \
             paper states none of these. `vscpid claims --out DIR` evaluates the six verdicts \
             over sweeps of every such choice, a seeded joint sample of a few hundred readings \
             and a search for the reading under which the most claims hold (claims.csv, one \
             figure per axis, summary.md; docs/paper-notes.md has the findings of its default \
             run). A quick map, one choice changed at a time:"
                .into(),
        ),
    ];
    let mut rows = Vec::new();
    for e in &quick {
        let label = if e.reading.is_default() {
            "this report's reading".to_string()
        } else {
            e.reading.describe()
        };
        let mut row = vec![label];
        let mut changed = Vec::new();
        for (mi, m) in MODELS.iter().enumerate() {
            let holds = (1..=6u8)
                .filter(|&n| e.verdict(mi, n) == MapVerdict::Judged(Verdict::Holds))
                .count();
            row.push(format!("{holds} of 6"));
            for c in &claims[mi] {
                let v = e.verdict(mi, c.number);
                if v != MapVerdict::Judged(c.verdict) {
                    changed.push(format!("{} {}: {v}", m.id, c.number));
                }
            }
        }
        row.push(if changed.is_empty() {
            "none".into()
        } else {
            changed.join(", ")
        });
        rows.push(row);
    }
    blocks.push(Block::Table {
        header: vec![
            "reading".into(),
            "claims holding, paper model".into(),
            "claims holding, two-chamber".into(),
            "verdicts that differ from this report's".into(),
        ],
        rows,
    });
    Ok(blocks)
}
