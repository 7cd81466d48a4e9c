//! `vscpid stability`.

use anyhow::Result;

use super::Context;

/// Arguments of `vscpid stability`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs the command.
pub fn execute(_ctx: &Context, _args: &Args) -> Result<()> {
    anyhow::bail!("`vscpid stability` is not implemented yet")
}
