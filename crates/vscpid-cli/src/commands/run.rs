//! `vscpid run`.

use anyhow::Result;

use super::Context;

/// Arguments of `vscpid run`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn execute(_ctx: &Context, _args: &Args) -> Result<()> {
    anyhow::bail!("`vscpid run` is not implemented yet")
}
