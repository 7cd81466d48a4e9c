//! `vscpid`: reproduce the VSCPID paper, run scenarios, check Theorem 1.
//!
//! Commands live one per module under `commands/`; this file only parses the command line and
//! reports errors (on stderr, with a non-zero exit code).

mod bode;
mod commands;
mod plot;
mod progress;
mod report;
mod stdout;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Simulate and control a valve-controlled asymmetrical hydraulic cylinder and reproduce the
/// paper "Variable structure compensation PID control of asymmetrical hydraulic cylinder
/// trajectory tracking" (PID vs VSPID vs VSCPID).
#[derive(Debug, Parser)]
#[command(name = "vscpid", version, propagate_version = true)]
struct Cli {
    /// Do not show progress bars (they are also hidden when stderr is not a terminal).
    #[arg(long, short, global = true)]
    quiet: bool,

    /// Flush every output file to disk (`fsync`) before it appears under its final name, so
    /// it survives power loss. Without it, files are still never left half-written by a
    /// failed or killed process (atomic rename), only power-loss durability is left to the OS.
    #[arg(long, global = true)]
    fsync: bool,

    /// What to do.
    #[command(subcommand)]
    command: Command,
}

/// The commands. Each variant's arguments live in its module under `commands/`.
#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper: 2 experiments × 2 plant models × 3 controllers, with CSVs, metrics,
    /// Figures 3–6 as SVG, a Theorem 1 check and a verdict on each of the paper's six claims.
    #[command(long_about = commands::reproduce::LONG_ABOUT)]
    Reproduce(commands::reproduce::Args),
    /// The claim map: the six verdicts over many readings of what the paper leaves open
    /// (sweeps, a seeded joint sample, a search for the reading under which most hold).
    #[command(long_about = commands::claims::LONG_ABOUT)]
    Claims(commands::claims::Args),
    /// Run every controller of a scenario file and write CSVs, metrics, plots and a report.
    #[command(long_about = commands::run::LONG_ABOUT)]
    Run(commands::run::Args),
    /// Print the Theorem 1 (eq. (10)) check of a scenario's VSCPID gains.
    #[command(long_about = commands::stability::LONG_ABOUT)]
    Stability(commands::stability::Args),
    /// Print a built-in scenario as complete TOML, or list the built-ins.
    #[command(long_about = commands::scenario::LONG_ABOUT)]
    Scenario(commands::scenario::Args),
    /// Measure the simulator on this machine (Markdown table; `--cost-model` for the scaling).
    #[command(long_about = commands::bench::LONG_ABOUT)]
    Bench(commands::bench::Args),
    /// Paired Monte Carlo study of a scenario's controllers under parameter and load uncertainty
    /// (`robustness`: the built-in study), optionally one shard of it.
    Montecarlo(commands::montecarlo::Args),
    /// Merge the shard folders of one Monte Carlo study into the unsharded result.
    Merge(commands::merge::Args),
    /// Tune a controller's gains under the valve's, the oil's and the loop's constraints, over a spread of plants.
    #[command(long_about = commands::tune::LONG_ABOUT)]
    Tune(commands::tune::Args),
    /// Estimate plant parameters from measured records, with intervals and an identifiability report.
    #[command(long_about = commands::identify::LONG_ABOUT)]
    Identify(commands::identify::Args),
    /// Write an excitation signal for identification and the plant's simulated response to it.
    #[command(long_about = commands::excite::LONG_ABOUT)]
    Excite(commands::excite::Args),
    /// Linear analysis: hydraulic frequency across the stroke, valve gains, Bode plots with
    /// margins, a Kp range and sample rate, and a convergence check of step and rate.
    #[command(long_about = commands::analyze::LONG_ABOUT)]
    Analyze(commands::analyze::Args),
    /// Write an FMI 2.0 Co-Simulation FMU of a scenario's plant, controller or closed loop.
    #[command(long_about = commands::fmu::LONG_ABOUT)]
    Fmu(commands::fmu::Args),
}

fn main() -> ExitCode {
    stdout::install_panic_hook();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => with_flag_suggestion(e).exit(),
    };
    vscpid_output::set_durable(cli.fsync);
    let ctx = commands::Context { quiet: cli.quiet };
    // A `VSCPID_SIMD` the batches cannot use is refused before any work (the library alone
    // would warn and run the best path this CPU has).
    if let Err(err) = vscpid_sim::simd::requested_path() {
        eprintln!("error: {err}");
        return ExitCode::FAILURE;
    }
    let result = match cli.command {
        Command::Reproduce(args) => commands::reproduce::execute(&ctx, &args),
        Command::Claims(args) => commands::claims::execute(&ctx, &args),
        Command::Run(args) => commands::run::execute(&ctx, &args),
        Command::Stability(args) => commands::stability::execute(&ctx, &args),
        Command::Scenario(args) => commands::scenario::execute(&ctx, &args),
        Command::Bench(args) => commands::bench::execute(&ctx, &args),
        Command::Montecarlo(args) => commands::montecarlo::execute(&ctx, &args),
        Command::Merge(args) => commands::merge::execute(&ctx, &args),
        Command::Tune(args) => commands::tune::execute(&ctx, &args),
        Command::Fmu(args) => commands::fmu::execute(&ctx, &args),
        Command::Analyze(args) => commands::analyze::execute(&ctx, &args),
        Command::Identify(args) => commands::identify::execute(&ctx, &args),
        Command::Excite(args) => commands::excite::execute(&ctx, &args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of stdout stopped reading (`| head`): nothing to report.
        Err(err) if stdout::is_closed(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            // Library errors often repeat their source in their own message: print each cause
            // only when it adds something.
            let mut last = err.to_string();
            for cause in err.chain().skip(1) {
                let text = cause.to_string();
                if !last.contains(&text) {
                    eprintln!("  caused by: {text}");
                }
                last = text;
            }
            ExitCode::FAILURE
        }
    }
}

/// An unknown `--flag` with a near miss among the long flags of its command and the global
/// ones, by edit distance (clap's own similarity measure misses transpositions such as
/// `--otu`): the error with that suggestion.
fn with_flag_suggestion(mut e: clap::Error) -> clap::Error {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    use clap::CommandFactory;
    if e.kind() != ErrorKind::UnknownArgument || e.get(ContextKind::SuggestedArg).is_some() {
        return e;
    }
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return e;
    };
    let Some(flag) = arg.strip_prefix("--") else {
        return e;
    };
    let flag = flag.split('=').next().unwrap_or(flag).to_string();
    let root = Cli::command();
    let sub = std::env::args()
        .skip(1)
        .find_map(|a| root.find_subcommand(&a).cloned());
    let longs: Vec<String> = sub
        .iter()
        .flat_map(|c| c.get_arguments())
        .chain(root.get_arguments())
        .filter_map(|a| a.get_long().map(str::to_string))
        .collect();
    if let Some(near) =
        vscpid_output::suggest::did_you_mean(&flag, longs.iter().map(String::as_str))
    {
        e.insert(
            ContextKind::SuggestedArg,
            ContextValue::String(format!("--{near}")),
        );
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }
}
