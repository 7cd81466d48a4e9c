//! `vscpid fmu`: an FMI 2.0 Co-Simulation FMU of a scenario's plant, controller or closed loop.

use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};
use vscpid_fmu::{package, FmuConfig, Part};
use vscpid_sim::scenario::PlantModelKind;

use super::common;
use super::Context;

/// The long help of `vscpid fmu` (`--help`).
pub const LONG_ABOUT: &str = "Write an FMI 2.0 Co-Simulation FMU (a zip: modelDescription.xml, \
binaries/linux64/<modelIdentifier>.so, resources/) of a scenario's part:
  plant       the true plant: spool_command_m, load_force_n in; position_m, ... out
  controller  one controller, sampled at the communication step: tracking signals in, u out
  loop        the whole closed loop with one controller: the CSV columns of `vscpid run` out\n
The scenario's values are the parameters' start values. The shared library is the one built \
with this executable (target/<profile>/deps/libvscpid_fmu.so); VSCPID_FMU_LIBRARY overrides it. \
See docs/fmu.md.\n
Example: vscpid fmu paper-dynamic --part loop --out loop.fmu";

/// Arguments of `vscpid fmu`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file (or the name of a built-in: paper-static, paper-dynamic).
    pub scenario: PathBuf,
    /// Which part: plant, controller or loop.
    #[arg(long, value_parser = ["plant", "controller", "loop"])]
    pub part: String,
    /// The controller (display name) of the controller and loop parts [default: the first
    /// VSCPID controller, else the first].
    #[arg(long)]
    pub controller: Option<String>,
    /// Override the scenario's plant model.
    #[arg(long, value_parser = ["paper", "twochamber"])]
    pub model: Option<String>,
    /// The FMU file to write.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        bail!("vscpid fmu packages binaries/linux64 only: build it on x86_64 Linux");
    }
    let mut scenario = common::load_scenario(&args.scenario)?;
    match args.model.as_deref() {
        Some("paper") => scenario.plant.model = PlantModelKind::Paper,
        Some("twochamber") => scenario.plant.model = PlantModelKind::Twochamber,
        _ => {}
    }
    let part: Part = args.part.parse()?;
    if part == Part::Plant && args.controller.is_some() {
        bail!("--controller applies to --part controller and --part loop only");
    }
    let config = FmuConfig::new(&scenario, part, args.controller.as_deref())?;
    let exe = std::env::current_exe().context("locating the vscpid executable")?;
    let lib_path = package::find_library(&exe)?;
    let library =
        std::fs::read(&lib_path).with_context(|| format!("reading {}", lib_path.display()))?;
    let bytes = package::fmu_archive(&config, &library)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        vscpid_output::prepare_output_dir(dir)?;
    }
    vscpid_output::write_bytes(&args.out, &bytes)?;
    let what = match config.controller {
        Some(i) => format!(" with controller {}", config.scenario.controllers[i].name()),
        None => String::new(),
    };
    println!(
        "wrote {} ({} part of {}{what}, modelIdentifier {}, library {})",
        args.out.display(),
        part.name(),
        config.scenario.name,
        part.model_identifier(),
        lib_path.display()
    );
    Ok(())
}
