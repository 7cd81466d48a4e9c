//! `vscpid scenario`: print a built-in scenario or a scenario file as complete TOML (a file
//! with its datasheet keys resolved into raw values), or list the built-ins.

use anyhow::{bail, Result};

use super::Context;

/// The long help of `vscpid scenario` (`--help`).
pub const LONG_ABOUT: &str =
    "Print a built-in scenario as complete TOML (every key, with its value), ready \
to edit and pass to `vscpid run` or `vscpid stability`; or list the built-ins with --list. \
With --resolved FILE, print a scenario file the same way, its datasheet keys (bore, rod, \
rated flow, ...) replaced by the raw values they give, and the design model the controllers \
use as a comment.\n
Examples: vscpid scenario paper-dynamic > my.toml\n          \
vscpid scenario --resolved examples/datasheet-cylinder.toml";

/// Arguments of `vscpid scenario`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The built-in to print (paper-static or paper-dynamic).
    #[arg(
        required_unless_present_any = ["list", "resolved"],
        conflicts_with_all = ["list", "resolved"]
    )]
    pub name: Option<String>,
    /// List the built-in scenarios with their descriptions.
    #[arg(long, conflicts_with = "resolved")]
    pub list: bool,
    /// A scenario file to print with every key resolved (datasheet keys as raw SI values).
    #[arg(long, value_name = "FILE")]
    pub resolved: Option<std::path::PathBuf>,
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    if args.list {
        let mut text = String::new();
        for name in vscpid_sim::builtin_names() {
            let s = vscpid_sim::builtin(name)?;
            text.push_str(&format!("{name}\t{}\n", s.description));
        }
        return crate::stdout::write(&text);
    }
    if let Some(path) = &args.resolved {
        let scenario = vscpid_sim::Scenario::from_toml_file(path)?;
        let design: String = scenario
            .plant
            .design_model_text()
            .lines()
            .map(|l| format!("# {l}\n"))
            .collect();
        return crate::stdout::write(&format!(
            "# {} resolved: every key with its value\n{design}{}",
            path.display(),
            scenario.to_toml_string()
        ));
    }
    let Some(name) = &args.name else {
        bail!("give a built-in name or --list");
    };
    let scenario = vscpid_sim::builtin(name)?;
    crate::stdout::write(&scenario.to_toml_string())
}
