//! `vscpid merge`: joins the shard folders of one Monte Carlo study.

use std::path::PathBuf;

use anyhow::Result;

use super::Context;

/// Arguments of `vscpid merge`.
#[derive(Debug, clap::Args)]
#[command(
    long_about = "Merge the output folders of `vscpid montecarlo --shard K/N` (K = 1..N, \
in any order) into one folder that is byte-identical to the unsharded run. The shards must come \
from the same study (same scenario hash, seed, runs and N, checked from each study.toml); a \
missing or duplicate shard is an error."
)]
pub struct Args {
    /// Shard output folders.
    #[arg(required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// Output directory for the merged study (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    // Every check of the shard folders (and that --out is none of them) before the output
    // folder is opened, which marks it incomplete.
    let plan = vscpid_study::MergePlan::new(&args.dirs, &args.out)?;
    let folder = vscpid_output::begin(&args.out, "merge", plan.inputs())?;
    let summary = plan.write(&folder)?;
    eprintln!(
        "merged {} shards, {} runs -> {}",
        args.dirs.len(),
        summary.runs,
        args.out.display()
    );
    for line in summary.failure_lines() {
        eprintln!("warning: {line}");
    }
    crate::stdout::write_then_finish(&summary.markdown_tables(), folder)
}
