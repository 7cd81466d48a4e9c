//! `vscpid identify`: estimate plant parameters from measured records.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use vscpid_identify::{
    identify, ColumnMap, Identification, IdentifyOptions, InputChoice, Record, Signal,
};
use vscpid_sim::scenario::Scenario;

use super::Context;
use crate::report::{num, Block, Report};
use vscpid_output::{self as output, Inputs};

/// The long help of `vscpid identify` (`--help`).
pub const LONG_ABOUT: &str = "Estimate plant parameters of a scenario from measured records \
(output-error replay of the record's valve input through the scenario's own plant, \
Levenberg-Marquardt within bounds, multi-start), with standard errors, 95 % confidence \
intervals, the correlation matrix, fit percentages, residual whiteness and an \
identifiability report. Writes into --out:
  identified.toml   the scenario with the estimates written in (runnable by every command)
  fit.csv           parameter, unit, start, estimate, std_error, ci95_low, ci95_high, at_bound
  correlation.csv   the correlation matrix of the estimates
  residuals.csv     record, time_s, signal, measured, model, residual (pure simulation)
  validation.csv    record, role, signal, fit_percent, rmse, residual whiteness
  summary.json      all of the above and the findings, for scripts
  report.md, report.html   measured-vs-model plots and the findings in words\n
Records are CSV files with a header: time_s, the valve input (spool_m: the measured spool \
position; spool_command_m: the valve command, through the scenario's valve dynamics), \
position_m and optionally p1_pa, p2_pa, velocity_m_per_s, load_force_n. --column maps and \
scales a bench log's columns (position_m=x_mm*0.001). Every option can also be given in an \
[identify] table of the scenario file (docs/identification.md); the command line wins.";

/// Arguments of `vscpid identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file: the plant structure and the known values (or a built-in name).
    pub scenario: PathBuf,
    /// Fit record(s) (CSV); repeat for several experiments.
    #[arg(long = "data")]
    pub data: Vec<PathBuf>,
    /// Validation record(s) (CSV), not used in the fit.
    #[arg(long = "validate")]
    pub validate: Vec<PathBuf>,
    /// The scenario keys to estimate, comma separated (plant.twochamber.bulk_modulus_pa,...).
    #[arg(long, value_delimiter = ',')]
    pub fit: Vec<String>,
    /// Bounds of a key: KEY=LO:HI (repeatable).
    #[arg(long = "bounds")]
    pub bounds: Vec<String>,
    /// Start value of a key: KEY=VALUE (repeatable); default the scenario's value.
    #[arg(long = "start")]
    pub start: Vec<String>,
    /// Number of starts (the scenario's values, then a deterministic spread in the bounds).
    #[arg(long)]
    pub starts: Option<usize>,
    /// Seed of the spread of starts.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: every core; at most 4 per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Column map: CANONICAL=SOURCE or CANONICAL=SOURCE*FACTOR (repeatable), e.g. position_m=x_mm*0.001.
    #[arg(long = "column")]
    pub column: Vec<String>,
    /// The model's input: auto, spool (the measured spool position) or command.
    #[arg(long)]
    pub input: Option<String>,
    /// A known noise standard deviation: SIGNAL=SIGMA in SI (repeatable), e.g. position_m=2e-6.
    #[arg(long = "noise")]
    pub noise: Vec<String>,
    /// Re-anchoring interval of the position in the fit's cost (s); 0: pure simulation.
    #[arg(long)]
    pub anchor: Option<f64>,
    /// Output directory (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// What the `[identify]` table of a scenario file may hold.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct IdentifyTable {
    data: Option<Vec<PathBuf>>,
    validate: Option<Vec<PathBuf>>,
    fit: Option<Vec<String>>,
    bounds: Option<BTreeMap<String, [f64; 2]>>,
    start: Option<BTreeMap<String, f64>>,
    starts: Option<usize>,
    seed: Option<u64>,
    threads: Option<usize>,
    columns: Option<BTreeMap<String, String>>,
    input: Option<String>,
    noise: Option<BTreeMap<String, f64>>,
    anchor_interval_s: Option<f64>,
}

/// Reads a scenario file that may carry an `[identify]` table (or a built-in).
fn load(path: &Path) -> Result<(Scenario, IdentifyTable, Option<PathBuf>)> {
    if !path.exists() {
        return Ok((
            super::common::load_scenario(path)?,
            IdentifyTable::default(),
            None,
        ));
    }
    let meta =
        std::fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    if !meta.is_file() || meta.len() > vscpid_sim::scenario::MAX_SCENARIO_FILE_BYTES {
        return Ok((
            super::common::load_scenario(path)?,
            IdentifyTable::default(),
            None,
        ));
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let base = path.parent().map(Path::to_path_buf);
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        anyhow::anyhow!(
            "invalid scenario file {}: {}",
            path.display(),
            vscpid_sim::scenario::toml_error_line(&text, &e)
        )
    })?;
    let Some(id) = table.remove("identify") else {
        return Ok((
            super::common::load_scenario(path)?,
            IdentifyTable::default(),
            base,
        ));
    };
    let id: IdentifyTable = id
        .try_into()
        .map_err(|e: toml::de::Error| anyhow::anyhow!("{}: [identify]: {e}", path.display()))?;
    let rest = toml::to_string(&table)?;
    let scenario = Scenario::from_toml_str_in(&rest, base.as_deref())
        .with_context(|| format!("invalid scenario file {}", path.display()))?;
    Ok((scenario, id, base))
}

fn split_pair<'a>(option: &str, entry: &'a str, form: &str) -> Result<(&'a str, &'a str)> {
    entry
        .split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .with_context(|| format!("{option} {entry}: expected {form}"))
}

fn number(option: &str, entry: &str, text: &str) -> Result<f64> {
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .with_context(|| format!("{option} {entry}: `{text}` is not a finite number"))
}

/// The library's options from the table and the command line (the command line wins).
fn options(args: &Args, table: &IdentifyTable) -> Result<(IdentifyOptions, ColumnMap)> {
    let mut o = IdentifyOptions {
        fit: if args.fit.is_empty() {
            table.fit.clone().unwrap_or_default()
        } else {
            args.fit.clone()
        },
        ..IdentifyOptions::default()
    };
    for (k, [lo, hi]) in table.bounds.clone().unwrap_or_default() {
        o.bounds.insert(k, (lo, hi));
    }
    for entry in &args.bounds {
        let (k, v) = split_pair("--bounds", entry, "KEY=LO:HI")?;
        let (lo, hi) = v
            .split_once(':')
            .with_context(|| format!("--bounds {entry}: expected KEY=LO:HI"))?;
        o.bounds.insert(
            k.to_string(),
            (
                number("--bounds", entry, lo)?,
                number("--bounds", entry, hi)?,
            ),
        );
    }
    o.start = table.start.clone().unwrap_or_default();
    for entry in &args.start {
        let (k, v) = split_pair("--start", entry, "KEY=VALUE")?;
        o.start.insert(k.to_string(), number("--start", entry, v)?);
    }
    if let Some(n) = args.starts.or(table.starts) {
        o.starts = n;
    }
    if let Some(s) = args.seed.or(table.seed) {
        o.seed = s;
    }
    if let Some(a) = args.anchor.or(table.anchor_interval_s) {
        o.anchor_interval_s = a;
    }
    let input = args.input.clone().or_else(|| table.input.clone());
    o.input = match input.as_deref() {
        None | Some("auto") => InputChoice::Auto,
        Some("spool") => InputChoice::Spool,
        Some("command") => InputChoice::Command,
        Some(other) => bail!("--input {other}: expected auto, spool or command"),
    };
    let mut noise: Vec<(String, f64)> = table
        .noise
        .clone()
        .unwrap_or_default()
        .into_iter()
        .collect();
    for entry in &args.noise {
        let (k, v) = split_pair("--noise", entry, "SIGNAL=SIGMA")?;
        noise.push((k.to_string(), number("--noise", entry, v)?));
    }
    for (k, v) in noise {
        let s = Signal::from_column(&k).with_context(|| {
            format!(
                "--noise {k}: not a measured signal; one of {}",
                Signal::ALL.map(Signal::column).join(", ")
            )
        })?;
        o.noise.insert(s, v);
    }
    let mut map = ColumnMap::default();
    for (k, v) in table.columns.clone().unwrap_or_default() {
        map.parse_entry(&format!("{k}={v}"))?;
    }
    for entry in &args.column {
        map.parse_entry(entry)?;
    }
    o.validate()?;
    Ok((o, map))
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let (scenario, table, base) = load(&args.scenario)?;
    let (options, map) = options(args, &table)?;
    let resolve = |p: &PathBuf, from_table: bool| -> PathBuf {
        match (&base, from_table && p.is_relative()) {
            (Some(b), true) => b.join(p),
            _ => p.clone(),
        }
    };
    let data: Vec<PathBuf> = if args.data.is_empty() {
        table
            .data
            .iter()
            .flatten()
            .map(|p| resolve(p, true))
            .collect()
    } else {
        args.data.clone()
    };
    let validate: Vec<PathBuf> = if args.validate.is_empty() {
        table
            .validate
            .iter()
            .flatten()
            .map(|p| resolve(p, true))
            .collect()
    } else {
        args.validate.clone()
    };
    if data.is_empty() {
        bail!("no fit record: give --data FILE.csv (or `data = [...]` in the scenario's [identify] table)");
    }
    if options.fit.is_empty() {
        bail!("no parameter to fit: give --fit KEY[,KEY...] (or `fit = [...]` in [identify]), e.g. --fit plant.twochamber.bulk_modulus_pa");
    }
    let threads = args.threads.or(table.threads);
    let threads = thread_count(threads)?;
    let read = |paths: &[PathBuf]| -> Result<Vec<Record>> {
        paths
            .iter()
            .map(|p| Ok(Record::from_csv_path(p, &map)?))
            .collect()
    };
    let fit_records = read(&data)?;
    let val_records = read(&validate)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let quiet = ctx.quiet;
    let started = std::time::Instant::now();
    let progress = move |p: &vscpid_identify::Progress| {
        if !quiet {
            eprintln!(
                "identify: {} done, {} model replays, cost {:.4e}, {:.1} s",
                p.stage,
                p.replays,
                p.best_cost,
                started.elapsed().as_secs_f64()
            );
        }
    };
    // Everything is checked before the folder is created: a failed set-up leaves nothing.
    let id =
        pool.install(|| identify(&scenario, &fit_records, &val_records, &options, &progress))?;
    let mut inputs = Inputs::new().with("scenario", args.scenario.display().to_string());
    for (i, p) in data.iter().enumerate() {
        inputs = inputs.with(&format!("data{}", i + 1), p.display().to_string());
    }
    for (i, p) in validate.iter().enumerate() {
        inputs = inputs.with(&format!("validate{}", i + 1), p.display().to_string());
    }
    let folder = output::begin(&args.out, "identify", inputs)?;
    write_outputs(&args.out, &args.scenario, &id)?;
    let text = summary_text(&id) + &format!("wrote {}\n", args.out.display());
    crate::stdout::write_then_finish(&text, folder)
}

/// `x` to the digits its standard error `se` resolves (two significant digits of `se`).
fn resolved(x: f64, se: f64) -> String {
    if !(x.is_finite() && se.is_finite() && se > 0.0) {
        return num(x);
    }
    let digits =
        (x.abs().max(se).log10().floor() - se.log10().floor() + 2.0).clamp(1.0, 15.0) as usize;
    format!("{:.*e}", digits - 1, x)
}

fn summary_text(id: &Identification) -> String {
    let mut text = String::new();
    for p in &id.parameters {
        let _ = writeln!(
            text,
            "{:>52} = {} ± {} {} (95 %: {} .. {}){}",
            p.key,
            resolved(p.estimate, p.std_error),
            if p.std_error.is_finite() {
                format!("{:.2e}", p.std_error)
            } else {
                "– (not determined)".into()
            },
            p.unit,
            resolved(p.ci95.0, p.std_error),
            resolved(p.ci95.1, p.std_error),
            if p.at_bound { " AT BOUND" } else { "" }
        );
    }
    for f in &id.fits {
        let _ = writeln!(
            text,
            "{:>52}   {} {}: fit {:.2} %",
            f.record,
            if f.validation { "validation" } else { "fit" },
            f.signal.column(),
            f.fit_percent
        );
    }
    for f in &id.findings {
        let _ = writeln!(text, "finding: {}", f.message);
    }
    text
}

/// `x` for a CSV cell: shortest round-trip decimal, empty when not finite.
fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn write_outputs(out: &Path, scenario_path: &Path, id: &Identification) -> Result<()> {
    // identified.toml
    let mut toml_text = format!(
        "# Identified by `vscpid identify` from {}: the estimates below replace the scenario's\n# values; [uncertainty] is reset to 1 (the estimates are the plant itself).\n",
        scenario_path.display()
    );
    for p in &id.parameters {
        let _ = writeln!(
            toml_text,
            "#   {} = {} ± {:.2e} {} (95 %: {} .. {})",
            p.key,
            resolved(p.estimate, p.std_error),
            p.std_error,
            p.unit,
            resolved(p.ci95.0, p.std_error),
            resolved(p.ci95.1, p.std_error)
        );
    }
    // A CSV reference relative to the input scenario's folder would not be found beside
    // identified.toml: write its absolute path.
    let mut identified = id.scenario.clone();
    if let Some(full) = identified
        .reference
        .csv_path(identified.base_dir.as_deref())
    {
        if let Ok(abs) = std::fs::canonicalize(&full) {
            identified.reference = vscpid_sim::reference::ReferenceSpec::Csv {
                path: abs.display().to_string(),
            };
        }
    }
    toml_text += &identified.to_toml_string();
    output::write_bytes(&out.join("identified.toml"), toml_text.as_bytes())?;

    // fit.csv
    let mut fit =
        String::from("parameter,unit,start,estimate,std_error,ci95_low,ci95_high,at_bound\n");
    for p in &id.parameters {
        let _ = writeln!(
            fit,
            "{},{},{},{},{},{},{},{}",
            p.key,
            p.unit,
            cell(p.start),
            cell(p.estimate),
            cell(p.std_error),
            cell(p.ci95.0),
            cell(p.ci95.1),
            p.at_bound
        );
    }
    output::write_bytes(&out.join("fit.csv"), fit.as_bytes())?;

    // correlation.csv
    let mut corr = String::from("parameter");
    for p in &id.parameters {
        corr.push(',');
        corr += &p.key;
    }
    corr.push('\n');
    for (p, row) in id.parameters.iter().zip(&id.correlation) {
        corr += &p.key;
        for v in row {
            corr.push(',');
            corr += &cell(*v);
        }
        corr.push('\n');
    }
    output::write_bytes(&out.join("correlation.csv"), corr.as_bytes())?;

    // residuals.csv
    let mut res = String::from("record,time_s,signal,measured,model,residual\n");
    for c in &id.comparisons {
        for (s, y, m) in &c.signals {
            for ((t, y), m) in c.time_s.iter().zip(y).zip(m) {
                let _ = writeln!(res, "{},{t},{},{y},{m},{}", c.record, s.column(), y - m);
            }
        }
    }
    output::write_bytes(&out.join("residuals.csv"), res.as_bytes())?;

    // validation.csv
    let mut val = String::from(
        "record,role,signal,fit_percent,rmse,residual_lag1_autocorrelation,ljung_box_p,residuals_white\n",
    );
    for f in &id.fits {
        let _ = writeln!(
            val,
            "{},{},{},{},{},{},{},{}",
            f.record,
            if f.validation { "validation" } else { "fit" },
            f.signal.column(),
            cell(f.fit_percent),
            cell(f.rmse),
            cell(f.whiteness.lag1),
            cell(f.whiteness.ljung_box_p),
            f.whiteness.is_white()
        );
    }
    output::write_bytes(&out.join("validation.csv"), val.as_bytes())?;

    // summary.json
    let json = serde_json::json!({
        "scenario": scenario_path.display().to_string(),
        "input": id.input.column(),
        "parameters": id.parameters.iter().map(|p| serde_json::json!({
            "key": p.key, "unit": p.unit, "start": finite(p.start), "estimate": finite(p.estimate),
            "std_error": finite(p.std_error), "ci95": [finite(p.ci95.0), finite(p.ci95.1)],
            "at_bound": p.at_bound, "bounds": [p.bounds.0, p.bounds.1],
        })).collect::<Vec<_>>(),
        "correlation": id.correlation.iter().map(|r| r.iter().map(|v| finite(*v)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "noise": id.noise.iter().map(|(s, n)| (s.column().to_string(), serde_json::json!({"sigma": n.sigma, "estimated": n.estimated}))).collect::<serde_json::Map<_, _>>(),
        "fits": id.fits.iter().map(|f| serde_json::json!({
            "record": f.record, "role": if f.validation { "validation" } else { "fit" },
            "signal": f.signal.column(), "fit_percent": finite(f.fit_percent), "rmse": finite(f.rmse),
            "residual_lag1_autocorrelation": finite(f.whiteness.lag1), "ljung_box_p": finite(f.whiteness.ljung_box_p), "residuals_white": f.whiteness.is_white(),
        })).collect::<Vec<_>>(),
        "findings": id.findings.iter().map(|f| serde_json::json!({
            "kind": format!("{:?}", f.kind), "parameters": f.parameters, "message": f.message,
        })).collect::<Vec<_>>(),
        "starts": id.starts.iter().map(|s| serde_json::json!({
            "start": s.start, "estimate": s.estimate, "cost": finite(s.cost), "termination": s.termination, "evaluations": s.evaluations,
        })).collect::<Vec<_>>(),
        "best_start": id.best_start,
        "s2": finite(id.s2), "dof": id.dof, "residuals": id.residual_count, "replays": id.replays,
        "max_step_s": id.max_step_s, "anchor_interval_s": id.anchor_interval_s,
    });
    output::write_bytes(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;

    // report
    let mut report = Report::new("vscpid identify");
    report.push(Block::Para(format!(
        "Scenario {} ({} plant), driven by the record's {} column; {} residuals, s² = {:.3} (about 1 when the noise levels are right), {} model replays, integration step {} s, position re-anchored every {} s in the cost.",
        scenario_path.display(),
        vscpid_identify::params::model_name(id.scenario.plant.model),
        id.input.column(),
        id.residual_count,
        id.s2,
        id.replays,
        num(id.max_step_s),
        num(id.anchor_interval_s)
    )));
    report.push(Block::Heading(2, "Estimates".into()));
    report.push(Block::Table {
        header: [
            "parameter",
            "unit",
            "start",
            "estimate",
            "std error",
            "95 % interval",
            "at bound",
        ]
        .map(String::from)
        .to_vec(),
        rows: id
            .parameters
            .iter()
            .map(|p| {
                vec![
                    p.key.clone(),
                    p.unit.to_string(),
                    num(p.start),
                    resolved(p.estimate, p.std_error),
                    if p.std_error.is_finite() {
                        format!("{:.2e}", p.std_error)
                    } else {
                        "–".into()
                    },
                    if p.std_error.is_finite() {
                        format!(
                            "{} .. {}",
                            resolved(p.ci95.0, p.std_error),
                            resolved(p.ci95.1, p.std_error)
                        )
                    } else {
                        "–".into()
                    },
                    if p.at_bound {
                        "yes".into()
                    } else {
                        "no".into()
                    },
                ]
            })
            .collect(),
    });
    report.push(Block::Heading(2, "Identifiability".into()));
    if id.findings.is_empty() {
        report.push(Block::Para("No finding: every parameter is excited, no pair is correlated beyond ±0.95, every relative standard error is below 50 %, no estimate is at a bound, the spool and the chambers stay off their limits, and the residuals are white.".into()));
    } else {
        report.push(Block::List(
            id.findings.iter().map(|f| f.message.clone()).collect(),
        ));
    }
    report.push(Block::Heading(2, "Correlation".into()));
    let mut header = vec!["".to_string()];
    header.extend(id.parameters.iter().map(|p| short(&p.key)));
    report.push(Block::Table {
        header,
        rows: id
            .parameters
            .iter()
            .zip(&id.correlation)
            .map(|(p, r)| {
                let mut row = vec![short(&p.key)];
                row.extend(r.iter().map(|v| {
                    if v.is_finite() {
                        format!("{v:+.3}")
                    } else {
                        "–".into()
                    }
                }));
                row
            })
            .collect(),
    });
    report.push(Block::Heading(2, "Fit and validation".into()));
    report.push(Block::Table {
        header: [
            "record",
            "role",
            "signal",
            "fit %",
            "RMSE",
            "residual lag-1 autocorrelation",
        ]
        .map(String::from)
        .to_vec(),
        rows: id
            .fits
            .iter()
            .map(|f| {
                vec![
                    f.record.clone(),
                    if f.validation {
                        "validation".into()
                    } else {
                        "fit".into()
                    },
                    f.signal.column().into(),
                    if f.fit_percent.is_finite() {
                        format!("{:.2}", f.fit_percent)
                    } else {
                        "–".into()
                    },
                    format!("{} {}", num(f.rmse), f.signal.unit()),
                    format!("{:+.3}", f.whiteness.lag1),
                ]
            })
            .collect(),
    });
    report.push(Block::Heading(2, "Measured and simulated".into()));
    for (k, c) in id.comparisons.iter().enumerate() {
        let panels: Vec<(String, f64, &[f64], &[f64])> = c
            .signals
            .iter()
            .map(|(s, y, m)| {
                let (label, scale) = match s {
                    Signal::Position => ("position [mm]".to_string(), 1e3),
                    Signal::Velocity => ("velocity [mm/s]".to_string(), 1e3),
                    Signal::CapPressure => ("p1 [bar]".to_string(), 1e-5),
                    Signal::RodPressure => ("p2 [bar]".to_string(), 1e-5),
                };
                (label, scale, y.as_slice(), m.as_slice())
            })
            .collect();
        let role = if c.validation { "validation" } else { "fit" };
        let title = format!("{} ({role})", c.record);
        let svg = crate::plot::measured_vs_model(&title, &c.time_s, &panels)?;
        let file = format!("record{}_{role}.svg", k + 1);
        output::write_bytes(&out.join(&file), svg.as_bytes())?;
        report.push(Block::Figure {
            caption: format!(
                "{title}: measured (grey) and the model's pure simulation at the estimate (blue)"
            ),
            file,
            svg,
        });
    }
    output::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    output::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;
    Ok(())
}

fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

fn short(key: &str) -> String {
    key.rsplit('.').next().unwrap_or(key).to_string()
}

/// `--threads`: default (and 0) every core, at most [`vscpid_study::max_threads`]
/// ([`vscpid_study::THREADS_PER_CORE`] per core), the rule of every command that takes it.
pub fn thread_count(threads: Option<usize>) -> Result<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = vscpid_study::max_threads();
    match threads {
        None | Some(0) => Ok(cores),
        Some(n) if n <= max => Ok(n),
        Some(n) => bail!(
            "invalid `--threads` = {n}: must be in 0..={max} (0 = one per core; at most {} per \
             core on this machine)",
            vscpid_study::THREADS_PER_CORE
        ),
    }
}
