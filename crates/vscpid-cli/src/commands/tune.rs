//! `vscpid tune`: VSCPID gains that minimise a metric subject to Theorem 1.

use std::path::PathBuf;

use std::io::Write as _;

use anyhow::{Context as _, Result};
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::Scenario;
use vscpid_study::sim::MetricKind;
use vscpid_study::tune::{tune, TuneOptions, TuneTarget};

use super::common::load_scenario;
use super::Context;

/// Arguments of `vscpid tune`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Search the gains Kp, Kd, λ1, λ2, h of the first VSCPID controller \
(and the boundary-layer width of a saturation/tanh/smooth switching function) that minimise a \
metric, averaged over the given scenarios, subject to the three conditions of Theorem 1 \
(eq. (10)) as checked by `vscpid stability`: a point where any condition fails in any scenario \
is rejected. Nelder–Mead (argmin) in the logarithms of the gains, initial simplex from --seed. \
Prints the start and best gains, the metric and the theorem's relative margins."
)]
pub struct Args {
    /// Scenario TOML files or built-in names; all start from the first one's VSCPID gains.
    #[arg(required = true, num_args = 1..)]
    pub scenarios: Vec<PathBuf>,
    /// Metric to minimise: rmse, max_abs, iae, ise, itae, disturbance_peak, … (see docs/robustness.md).
    #[arg(long, default_value = "rmse")]
    pub metric: String,
    /// Seed of the initial simplex.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Nelder–Mead iterations.
    #[arg(long, default_value_t = 100)]
    pub iterations: u64,
    /// Smallest relative margin every condition must keep, in [0, 1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub min_margin: f64,
    /// Write the first scenario with the tuned gains to this TOML file.
    #[arg(long)]
    pub write_scenario: Option<PathBuf>,
}

/// Theorem 1's relative margins `[C1, C2, C3]`, worst over both directions, as `vscpid
/// stability` computes them.
fn margins(s: &Scenario) -> std::result::Result<[f64; 3], String> {
    vscpid_paper::theorem1(s)
        .map(|t| t.worst_relative_margins())
        .map_err(|e| e.to_string())
}

fn fmt_margins(m: &[f64; 3]) -> String {
    format!("C1 {:+.4}, C2 {:+.4}, C3 {:+.4}", m[0], m[1], m[2])
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    let metric = MetricKind::parse(&args.metric, "--metric")?;
    let targets = args
        .scenarios
        .iter()
        .map(|p| Ok(TuneTarget::first_vscpid(load_scenario(p)?)?))
        .collect::<Result<Vec<_>>>()?;
    let opts = TuneOptions {
        metric,
        iterations: args.iterations,
        seed: args.seed,
        min_relative_margin: args.min_margin,
    };
    // Check the output before the tuning runs: an unwritable path fails now, not after it.
    let out_file = match &args.write_scenario {
        Some(path) => Some(
            vscpid_output::AtomicFile::create(path)
                .with_context(|| format!("cannot write --write-scenario {}", path.display()))?,
        ),
        None => None,
    };
    let r = tune(&targets, opts, &margins)?;
    let names = r.start.names();
    println!(
        "VSCPID gains tuned for {} over {} scenario(s), seed {}:",
        metric.name(),
        targets.len(),
        args.seed
    );
    println!("  {:<16} {:>14} {:>14}", "gain", "start", "tuned");
    for ((n, a), b) in names.iter().zip(r.start.values()).zip(r.best.values()) {
        println!("  {n:<16} {a:>14.6} {b:>14.6}");
    }
    let note = if r.start_feasible {
        ""
    } else {
        " (the start violates Theorem 1)"
    };
    match r.start_metric {
        Some(s0) => println!(
            "  {}: {:.6e} -> {:.6e} ({:+.2} %){note}",
            metric.name(),
            s0,
            r.best_metric,
            100.0 * (r.best_metric - s0) / s0
        ),
        None => println!(
            "  {}: the start does not simulate{note} -> {:.6e}",
            metric.name(),
            r.best_metric
        ),
    }
    println!(
        "  Theorem 1 relative margins, start: {}",
        fmt_margins(&r.start_margins)
    );
    println!(
        "  Theorem 1 relative margins, tuned: {} ({})",
        fmt_margins(&r.best_margins),
        if r.best_margins.iter().all(|&m| m > args.min_margin) {
            "all conditions hold"
        } else {
            "VIOLATED"
        }
    );
    println!(
        "  {} iterations, {} evaluations ({} rejected by Theorem 1)",
        r.iterations, r.evaluations, r.rejected
    );
    if let (Some(path), Some(mut file)) = (&args.write_scenario, out_file) {
        let s = targets[0].with_gains(&r.best);
        debug_assert!(matches!(
            s.controllers[targets[0].controller],
            ControllerSpec::Vscpid(_)
        ));
        file.write_all(s.to_toml_string().as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        file.commit()?;
        println!("  tuned scenario written to {}", path.display());
    }
    Ok(())
}
