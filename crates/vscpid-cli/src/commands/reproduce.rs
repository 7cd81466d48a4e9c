//! `vscpid reproduce`.

use anyhow::Result;

use super::Context;

/// Arguments of `vscpid reproduce`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn execute(_ctx: &Context, _args: &Args) -> Result<()> {
    anyhow::bail!("`vscpid reproduce` is not implemented yet")
}
