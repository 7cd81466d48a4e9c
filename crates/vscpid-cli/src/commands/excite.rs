//! `vscpid excite`: an excitation signal for identification and the plant's response to it.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use vscpid_identify::{excite, ExcitationKind, ExciteOptions};

use super::Context;
use vscpid_output as output;

/// The long help of `vscpid excite` (`--help`).
pub const LONG_ABOUT: &str = "Design an excitation for the scenario's plant (its band up to \
twice the hydraulic natural frequency sqrt(beta (A1^2/V1 + A2^2/V2)/M), applied to the spool \
through a slow position-holding loop so that the piston stays off the stroke ends), simulate \
the plant's response and write:
  FILE.csv                time_s, spool_command_m, spool_m, position_m (and p1_pa, p2_pa for \
the two-chamber model), with sensor noise on the position and the pressures
  FILE-reference.csv      the holding loop's reference table
  FILE-scenario.toml      the closed-loop scenario that reproduces FILE.csv with `vscpid run`, \
and the scenario to give `vscpid identify`\n
On a bench, play spool_command_m (or the same design) into the valve and log the same columns.";

/// Arguments of `vscpid excite`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file (or a built-in name): the plant to excite.
    pub scenario: PathBuf,
    /// The record to write (CSV); the reference table and the scenario go beside it.
    #[arg(long, short)]
    pub out: PathBuf,
    /// multisine, chirp, prbs or steps (spool pulses: trapezoid moves).
    #[arg(long, default_value = "multisine")]
    pub kind: String,
    /// Record length (s).
    #[arg(long, default_value_t = 8.0)]
    pub duration: f64,
    /// Peak spool amplitude as a fraction of the spool stroke, (0, 1].
    #[arg(long, default_value_t = 0.25)]
    pub amplitude: f64,
    /// Logging and control rate (Hz).
    #[arg(long, default_value_t = 1000.0)]
    pub rate: f64,
    /// Seed of the noise (and of the PRBS).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Position noise standard deviation (m).
    #[arg(long, default_value_t = 2e-6)]
    pub noise_position: f64,
    /// Pressure noise standard deviation (Pa).
    #[arg(long, default_value_t = 2e4)]
    pub noise_pressure: f64,
}

fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or("excitation".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}{suffix}"))
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    let scenario = super::common::load_scenario(&args.scenario)?;
    let Some(kind) = ExcitationKind::from_name(&args.kind) else {
        bail!(
            "--kind {}: one of {}",
            args.kind,
            ExcitationKind::NAMES.join(", ")
        );
    };
    if args.out.extension().and_then(|e| e.to_str()) != Some("csv") {
        bail!(
            "--out {}: the record's file name must end in .csv",
            args.out.display()
        );
    }
    let options = ExciteOptions {
        kind,
        duration_s: args.duration,
        amplitude: args.amplitude,
        rate_hz: args.rate,
        seed: args.seed,
        noise_position_m: args.noise_position,
        noise_pressure_pa: args.noise_pressure,
        ..ExciteOptions::default()
    };
    let reference = sibling(&args.out, "-reference.csv");
    let scenario_file = sibling(&args.out, "-scenario.toml");
    let reference_name = reference
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .context("--out has no file name")?;
    let ex = excite(&scenario, &options, &reference_name)?;
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        output::prepare_output_dir(dir)?;
    }
    let mut text = format!(
        "# Written by `vscpid excite {}`: the closed loop that produced {} ({} Hz band {:.2} to {:.1} Hz,\n# hydraulic natural frequency {:.1} Hz, peak spool {:.3} mm, holding gain {:.4e} m/m).\n",
        args.scenario.display(),
        args.out.display(),
        kind.name(),
        ex.band_hz.0,
        ex.band_hz.1,
        ex.natural_frequency_hz,
        ex.amplitude_m * 1e3,
        ex.hold_gain
    );
    text += &ex.scenario.to_toml_string();
    output::write_bytes(&reference, ex.reference_csv.as_bytes())?;
    output::write_bytes(&scenario_file, text.as_bytes())?;
    output::write_bytes(&args.out, ex.record_csv.as_bytes())?;
    println!(
        "{} excitation: band {:.2}-{:.1} Hz (f_h = {:.1} Hz), peak spool {:.3} mm, piston within ±{:.1} mm of its start, {} samples",
        kind.name(),
        ex.band_hz.0,
        ex.band_hz.1,
        ex.natural_frequency_hz,
        ex.amplitude_m * 1e3,
        ex.max_excursion_m * 1e3,
        ex.record.len()
    );
    println!(
        "wrote {}, {}, {}",
        args.out.display(),
        reference.display(),
        scenario_file.display()
    );
    Ok(())
}
