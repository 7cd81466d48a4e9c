//! `vscpid claims`: the claim map (`vscpid_paper::claim_map`): the six verdicts of `reproduce`
//! over many readings of what the paper leaves open. This module parses, writes and draws only.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use vscpid_paper::claim_map::{claim_map, planned_runs, Axis, ClaimMap, ClaimMapOptions};
use vscpid_paper::reproduce::MODELS;

use super::Context;
use crate::{plot, progress};
use vscpid_output::{self as output, Inputs};

/// The long help of `vscpid claims` (`--help`).
pub const LONG_ABOUT: &str = "The claim map: do the paper's six claims survive the choices it \
leaves open? Evaluates readings of the paper (controller output unit, sample rate or the \
continuous reading, switching function and width, RK4 substeps, load force, rise and time, \
dynamic amplitude and frequency, static set-point, the two-chamber valve, PID's Ki): the default \
reading (reproduce's), one-at-a-time sweeps around it on every axis, a seeded Latin hypercube of \
--runs joint readings, and a coordinate-ascent search for the reading under which the most claims \
hold. Each reading runs reproduce's 12 runs and is judged by reproduce's rules. Writes into --out
  claims.csv        one row per (reading, model, claim): every axis value, the verdict (holds / \
partly / does not hold / failed), the comparisons that decided it
  sweep_{axis}.svg  claims × the axis' levels (others at default), coloured by verdict
  summary.md        how often each claim holds, on which axes its verdict turns, the searched \
reading
The results do not depend on --threads. Every file is written under a temporary name and \
renamed when complete.";

/// Arguments of `vscpid claims`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing).
    #[arg(long, short, default_value = "out/claims")]
    pub out: PathBuf,
    /// Readings in the joint (Latin hypercube) sample, 0..=100000 (the sweeps come on top).
    #[arg(long, default_value_t = 160)]
    pub runs: usize,
    /// Seed of the joint sample.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = one per core; at most 4 per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Comma-separated axes to sweep, sample and search (default: all): output_unit,
    /// sample_rate, switching, substeps, load_force, load_rise, load_time, amplitude,
    /// frequency, setpoint, valve, pid_ki.
    #[arg(long, value_delimiter = ',')]
    pub axes: Option<Vec<String>>,
    /// Passes of the coordinate-ascent search, 0..=10 (0: no search).
    #[arg(long, default_value_t = 2)]
    pub search_passes: usize,
    /// Shorten every run to this many seconds (default: the built-ins' 2 s).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub duration: Option<f64>,
}

/// The options of `args`, checked.
fn options(args: &Args) -> Result<ClaimMapOptions> {
    super::identify::thread_count(Some(args.threads))?;
    let axes = match &args.axes {
        None => Axis::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| Axis::from_name(n.trim()))
            .collect::<Result<Vec<_>, _>>()
            .context("invalid `--axes`")?,
    };
    let opts = ClaimMapOptions {
        runs: args.runs,
        seed: args.seed,
        axes,
        search_passes: args.search_passes,
        duration_s: args.duration,
    };
    opts.validate().map_err(|e| match e {
        vscpid_paper::PaperError::Invalid {
            field: "runs",
            value,
            ..
        } => anyhow::anyhow!("invalid `--runs` = {value}: must be in 0..=100000"),
        other => anyhow::Error::new(other).context("invalid claims options"),
    })?;
    Ok(opts)
}

/// The command line that reproduces `args` (printed in the summary).
fn command_line(args: &Args) -> String {
    let mut c = format!("vscpid claims --runs {} --seed {}", args.runs, args.seed);
    if let Some(a) = &args.axes {
        c += &format!(" --axes {}", a.join(","));
    }
    if args.search_passes != 2 {
        c += &format!(" --search-passes {}", args.search_passes);
    }
    if let Some(d) = args.duration {
        c += &format!(" --duration {d}");
    }
    c
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let opts = options(args)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()
        .with_context(|| format!("cannot start {} worker threads", args.threads))?;
    let total = planned_runs(&opts)?;
    let inputs = Inputs::new().with("command_line", command_line(args));
    let folder = output::begin(&args.out, "claims", inputs)?;
    let bar = progress::bar(total as u64, "claims", ctx.quiet);
    let t0 = std::time::Instant::now();
    let map = pool.install(|| claim_map(&opts, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let elapsed = t0.elapsed().as_secs_f64();

    let csv_path = args.out.join("claims.csv");
    output::write_with(&csv_path, |file| {
        let mut w = csv::Writer::from_writer(file);
        w.write_record(ClaimMap::csv_header())?;
        for row in map.csv_rows() {
            w.write_record(&row)?;
        }
        w.flush()?;
        anyhow::Ok(())
    })
    .with_context(|| format!("cannot write {}", csv_path.display()))?;

    let mut figures = Vec::new();
    for &axis in &opts.axes {
        let file = format!("sweep_{axis}.svg");
        output::write_bytes(&args.out.join(&file), sweep_figure(&map, axis)?.as_bytes())?;
        figures.push(file);
    }
    let mut md = map.summary_markdown(&command_line(args));
    md += &format!(
        "\n## Figures\n\nOne per axis: the six claims × two models against the axis' levels \
         (every other axis at its default; the default level in brackets), green holds, amber \
         partly, red does not hold, grey failed.\n\n{}\n",
        figures
            .iter()
            .map(|f| format!("- [{f}]({f})"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    output::write_bytes(&args.out.join("summary.md"), md.as_bytes())?;
    let best = map.search.as_ref().map_or("no search".to_string(), |s| {
        format!(
            "best found: {} of 12 hold ({})",
            s.best_score.holds,
            s.best.describe()
        )
    });
    eprintln!(
        "{} readings ({} runs) in {elapsed:.1} s; default: {} of 12 hold; {best}; wrote {}",
        map.results.len(),
        map.results.len() * 12,
        map.default_result().score().holds,
        args.out.display()
    );
    Ok(folder.finish()?)
}

/// The sweep figure of `axis`.
fn sweep_figure(map: &ClaimMap, axis: Axis) -> Result<String> {
    let sweep = map.sweep(axis);
    let columns: Vec<String> = sweep
        .iter()
        .map(|(l, _)| {
            if *l == axis.default_level() {
                format!("[{}]", axis.label(*l))
            } else {
                axis.label(*l)
            }
        })
        .collect();
    let mut rows = Vec::new();
    let mut cells = Vec::new();
    for (mi, m) in MODELS.iter().enumerate() {
        for number in 1..=6u8 {
            rows.push(format!("claim {number} {}", m.id));
            cells.push(
                sweep
                    .iter()
                    .map(|(_, e)| e.verdict(mi, number).index())
                    .collect(),
            );
        }
    }
    plot::verdict_grid(
        &format!("Claims against {axis} (others at the default reading)"),
        axis.name(),
        &columns,
        &rows,
        &cells,
        &["holds", "partly", "no", "failed"],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(runs: usize, axes: Option<&str>, threads: usize) -> Args {
        Args {
            out: PathBuf::from("unused"),
            runs,
            seed: 1,
            threads,
            axes: axes.map(|a| a.split(',').map(String::from).collect()),
            search_passes: 2,
            duration: None,
        }
    }

    #[test]
    fn bad_arguments_are_named() {
        let e = options(&args(100_001, None, 0)).unwrap_err().to_string();
        assert!(
            e.contains("`--runs` = 100001") && e.contains("0..=100000"),
            "{e}"
        );
        let e = format!(
            "{:#}",
            options(&args(10, Some("valve,rate"), 0)).unwrap_err()
        );
        assert!(e.contains("`--axes`") && e.contains("`rate`"), "{e}");
        assert!(e.contains("sample_rate"), "{e}");
        let e = format!(
            "{:#}",
            options(&args(10, Some("valve,valve"), 0)).unwrap_err()
        );
        assert!(e.contains("`valve` twice"), "{e}");
        let e = options(&args(10, None, 5000)).unwrap_err().to_string();
        assert!(e.contains("`--threads` = 5000"), "{e}");
        let o = options(&args(10, Some("valve, pid_ki"), 0)).unwrap();
        assert_eq!(o.axes, vec![Axis::Valve, Axis::PidKi]);
    }
}
