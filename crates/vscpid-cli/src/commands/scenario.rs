//! `vscpid scenario`.

use anyhow::Result;

use super::Context;

/// Arguments of `vscpid scenario`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn execute(_ctx: &Context, _args: &Args) -> Result<()> {
    anyhow::bail!("`vscpid scenario` is not implemented yet")
}
