//! `vscpid tune`: a controller's gains under the constraints of a real valve and real oil,
//! robust over a spread of plants.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use vscpid_output::{self as output, Inputs};
use vscpid_sim::observer::Recorder;
use vscpid_sim::scenario::Scenario;
use vscpid_study::sim::MetricKind;
use vscpid_tune::constraints::NAMES;
use vscpid_tune::{
    tune, Aggregate, Enforce, Evaluation, Limits, PlantSpread, TuneOptions, TuneResult,
};

use super::Context;
use crate::plot::Trace;
use crate::report::{num, Block, Report};

/// The long help of `vscpid tune` (`--help`).
pub const LONG_ABOUT: &str = "Tune the keys of one controller of a scenario (any law: kp, ki, \
kd of a PID; kp, kd, lambda1, lambda2, h of VSPID/VSCPID; …) for the best robust value of a \
metric over a spread of plants, subject to constraints a real axis imposes: the spool at its \
stop for at most 2 % of the run, a control roughness of at most 25 spool strokes per second, \
chamber pressures above the floor by 2 % of supply and below the supply, the piston inside its \
stroke and no failed run, Theorem 1 for VSCPID, and gain and phase margins of at least 6 dB and \
45° of the loop linearised about mid-stroke with the sampling delay (docs/commissioning.md). The \
plants are the scenario's own, a Monte Carlo sample of a study file's [montecarlo] tables, or \
an identification's intervals (--fit-csv). Nelder-Mead (argmin) within bounds, common random \
numbers, an out-of-sample check on fresh plants. Writes into --out: tuned.toml (runnable), \
history.csv (every candidate with its metric and constraints), pareto.csv (with --pareto), \
summary.json, report.md, report.html.";

/// Arguments of `vscpid tune`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file, a study file with `[montecarlo]` tables (its plant spread), or a
    /// built-in name.
    pub scenario: PathBuf,
    /// The controller keys to tune, comma separated (kp,kd).
    #[arg(long, value_delimiter = ',', required = true)]
    pub tune: Vec<String>,
    /// The controller to tune (its name) [default: the first].
    #[arg(long)]
    pub controller: Option<String>,
    /// Bounds of a key: KEY=LO:HI (repeatable).
    #[arg(long = "bounds")]
    pub bounds: Vec<String>,
    /// Metric to minimise: rmse, max_abs, iae, ise, itae, … (docs/robustness.md).
    #[arg(long, default_value = "rmse")]
    pub metric: String,
    /// Aggregation over the plants: mean, p90 or worst.
    #[arg(long, default_value = "mean")]
    pub aggregate: String,
    /// In-sample plants (a study file or --fit-csv; the nominal plant alone otherwise).
    #[arg(long, default_value_t = 64)]
    pub plants: usize,
    /// Plants on which the linearised margins are judged: the in-sample plants and more drawn
    /// the same way (cheap: no run; the margins fail in a spread's tails).
    #[arg(long, default_value_t = 1024)]
    pub margin_plants: usize,
    /// Fresh plants of the out-of-sample check.
    #[arg(long, default_value_t = 200)]
    pub out_of_sample: usize,
    /// An identification's fit.csv: plants drawn from its estimates and standard errors.
    #[arg(long)]
    pub fit_csv: Option<PathBuf>,
    /// Seed of the plants.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Budget of candidate evaluations.
    #[arg(long, default_value_t = 60)]
    pub evaluations: usize,
    /// Largest fraction of the run with the spool at its stop.
    #[arg(long, default_value_t = 0.02)]
    pub spool_at_stop: f64,
    /// Largest control roughness, in spool strokes per second (Σ|Δxv| / T / stroke).
    #[arg(long, default_value_t = 25.0)]
    pub roughness: f64,
    /// Margin above the pressure floor, as a fraction of the supply pressure.
    #[arg(long, default_value_t = 0.02)]
    pub pressure_margin: f64,
    /// Largest chamber pressure, as a fraction of the supply pressure.
    #[arg(long, default_value_t = 1.0)]
    pub max_pressure: f64,
    /// Smallest relative margin of each Theorem 1 condition (VSCPID), in [0, 1).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub min_margin: f64,
    /// Smallest gain margin (dB) of the linearised loop.
    #[arg(long, default_value_t = 6.0)]
    pub gain_margin: f64,
    /// Smallest phase margin (degrees) of the linearised loop.
    #[arg(long, default_value_t = 45.0)]
    pub phase_margin: f64,
    /// The fraction of in-sample plants on which every run constraint must hold.
    #[arg(long, default_value_t = 1.0)]
    pub required_fraction: f64,
    /// Enforce no constraint (the unconstrained optimum, for comparison).
    #[arg(long)]
    pub no_constraints: bool,
    /// Constraints not to enforce, comma separated: spool, roughness, pressures, stroke,
    /// theorem1, margins (they are still reported).
    #[arg(long, value_delimiter = ',')]
    pub ignore: Vec<String>,
    /// The two-objective mode, tracking metric against control roughness: after the search,
    /// LEVELS − 1 further searches under roughness limits tightened in equal steps below the
    /// best candidate's (the ε-constraint method), each with the --evaluations budget; writes
    /// pareto.csv, the feasible candidates not dominated in (metric, mean roughness).
    /// `--pareto` alone: 5 levels; `--pareto 1`: pareto.csv from the one search.
    #[arg(long, value_name = "LEVELS", num_args = 0..=1, default_missing_value = "5")]
    pub pareto: Option<usize>,
    /// Worker threads (default: every core; at most 4 per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// The scenario and its plant spread.
fn load(path: &Path, fit_csv: Option<&Path>) -> Result<(Scenario, PlantSpread)> {
    let is_study =
        vscpid_output::input::read_text(path, vscpid_output::input::Limit::TEXT, "scenario file")
            .ok()
            .and_then(|t| t.parse::<toml::Table>().ok())
            .is_some_and(|t| t.contains_key("montecarlo"));
    let (scenario, spread) = if is_study {
        let study = super::montecarlo::load_study(path)?;
        (
            study.scenario,
            PlantSpread::Study(Box::new(study.montecarlo)),
        )
    } else {
        (super::common::load_scenario(path)?, PlantSpread::Nominal)
    };
    match fit_csv {
        Some(f) if is_study => bail!(
            "--fit-csv {} and the study file's [montecarlo] tables both give a plant spread: use one",
            f.display()
        ),
        Some(f) => Ok((scenario, PlantSpread::from_fit_csv(f)?)),
        None => Ok((scenario, spread)),
    }
}

fn options(args: &Args) -> Result<TuneOptions> {
    let mut bounds = BTreeMap::new();
    for entry in &args.bounds {
        let (k, v) = entry
            .split_once('=')
            .with_context(|| format!("--bounds {entry}: expected KEY=LO:HI"))?;
        let (lo, hi) = v
            .split_once(':')
            .with_context(|| format!("--bounds {entry}: expected KEY=LO:HI"))?;
        let num = |t: &str| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .with_context(|| format!("--bounds {entry}: `{t}` is not a finite number"))
        };
        bounds.insert(k.trim().to_string(), (num(lo)?, num(hi)?));
    }
    let aggregate = Aggregate::from_name(&args.aggregate)
        .with_context(|| format!("--aggregate {}: mean, p90 or worst", args.aggregate))?;
    Ok(TuneOptions {
        controller: args.controller.clone(),
        keys: args.tune.clone(),
        bounds,
        metric: MetricKind::parse(&args.metric, "--metric")?,
        aggregate,
        plants: args.plants,
        margin_plants: args.margin_plants,
        pareto_levels: args.pareto.unwrap_or(0),
        out_of_sample: args.out_of_sample,
        seed: args.seed,
        evaluations: args.evaluations,
        limits: Limits {
            spool_at_stop_fraction: args.spool_at_stop,
            roughness_strokes_per_s: args.roughness,
            pressure_floor_margin: args.pressure_margin,
            max_pressure_fraction: args.max_pressure,
            theorem1_margin: args.min_margin,
            gain_margin_db: args.gain_margin,
            phase_margin_deg: args.phase_margin,
            enforce: enforce(args)?,
        },
        required_fraction: args.required_fraction,
    })
}

fn enforce(args: &Args) -> Result<Enforce> {
    if args.no_constraints {
        return Ok(Enforce::NONE);
    }
    let mut e = Enforce::ALL;
    for name in &args.ignore {
        match name.trim() {
            "spool" => e.spool = false,
            "roughness" => e.roughness = false,
            "pressures" => e.pressures = false,
            "stroke" => e.stroke = false,
            "theorem1" => e.theorem1 = false,
            "margins" => e.margins = false,
            other => bail!(
                "--ignore {other}: one of spool, roughness, pressures, stroke, theorem1, margins"
            ),
        }
    }
    Ok(e)
}

/// Runs the command.
pub fn execute(ctx: &Context, args: &Args) -> Result<()> {
    let (scenario, spread) = load(&args.scenario, args.fit_csv.as_deref())?;
    let options = options(args)?;
    // An --out that cannot become a folder fails now, not after the search.
    if args.out.exists() && !args.out.is_dir() {
        bail!("--out {}: exists and is not a folder", args.out.display());
    }
    let threads = super::identify::thread_count(args.threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let quiet = ctx.quiet;
    let started = std::time::Instant::now();
    let progress = move |m: &str| {
        if !quiet {
            eprintln!("tune: {m} ({:.1} s)", started.elapsed().as_secs_f64());
        }
    };
    // Everything is checked, and the search done, before the folder is created.
    let result = pool.install(|| {
        tune(
            &scenario,
            &spread,
            &options,
            Some(&vscpid_paper::theorem1_margins),
            &progress,
        )
    })?;
    let mut inputs = Inputs::new().with("scenario", args.scenario.display().to_string());
    if let Some(f) = &args.fit_csv {
        inputs = inputs.with("fit_csv", f.display().to_string());
    }
    let folder = output::begin(&args.out, "tune", inputs)?;
    write_outputs(&args.out, args, &scenario, &result)?;
    let text = summary_text(&result) + &format!("wrote {}\n", args.out.display());
    crate::stdout::write_then_finish(&text, folder)
}

fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn summary_text(r: &TuneResult) -> String {
    let mut t = String::new();
    let names: Vec<&str> = r.keys.params.iter().map(|p| p.key.as_str()).collect();
    let _ = writeln!(
        t,
        "controller {}: {}",
        r.keys.controller_name,
        names.join(", ")
    );
    for (i, n) in names.iter().enumerate() {
        let _ = writeln!(
            t,
            "  {n}: {} -> {}",
            num(r.start.values[i]),
            num(r.best.values[i])
        );
    }
    let _ = writeln!(
        t,
        "{} {}: start {} (in-sample, {} plants) / {} (out-of-sample, {}), tuned {} / {}",
        r.aggregate.name(),
        r.metric.name(),
        num(r.start.objective),
        r.start.plants,
        num(r.start_out_of_sample.objective),
        r.start_out_of_sample.plants,
        num(r.best.objective),
        num(r.best_out_of_sample.objective)
    );
    let _ = writeln!(
        t,
        "constraints met on every plant: start {}, tuned {} (in-sample); out-of-sample: tuned meets all on {:.1} % of plants",
        r.start.feasible,
        r.best.feasible,
        100.0 * r.best_out_of_sample.all_met_fraction
    );
    if let Some((n, m)) = r.best.binding(&r.limits.enforce) {
        let _ = writeln!(
            t,
            "binding constraint: {n} (relative margin {m:+.3} on the worst plant)"
        );
    }
    t
}

fn history_header(r: &TuneResult) -> String {
    let mut h = String::from("evaluation");
    for p in &r.keys.params {
        h.push(',');
        h += &p.key;
    }
    h += ",objective,feasible,violation,roughness_limit_strokes_per_s,mean_roughness_m_per_s";
    for n in NAMES {
        let _ = write!(h, ",{n}_pass_fraction,{n}_worst_margin");
    }
    h += ",crossover_hz,gain_margin_db,phase_margin_deg\n";
    h
}

fn history_row(i: usize, e: &Evaluation) -> String {
    let mut row = format!("{i}");
    for v in &e.values {
        let _ = write!(row, ",{v}");
    }
    let _ = write!(
        row,
        ",{},{},{},{},{}",
        cell(e.objective),
        e.feasible,
        cell(e.violation),
        cell(e.roughness_limit_strokes_per_s),
        cell(e.mean_roughness_m_per_s)
    );
    for (p, m) in e.pass_fraction.iter().zip(e.worst_margin) {
        let _ = write!(row, ",{},{}", cell(*p), cell(m));
    }
    match e.linear {
        Some(l) => {
            let _ = write!(
                row,
                ",{},{},{}",
                cell(l.crossover_rad_s / (2.0 * std::f64::consts::PI)),
                cell(l.gain_margin_db),
                cell(l.phase_margin_deg)
            );
        }
        None => row += ",,,",
    }
    row.push('\n');
    row
}

fn json_eval(e: &Evaluation) -> serde_json::Value {
    let f = |x: f64| {
        if x.is_finite() {
            serde_json::json!(x)
        } else {
            serde_json::Value::Null
        }
    };
    serde_json::json!({
        "values": e.values, "objective": f(e.objective), "feasible": e.feasible,
        "violation": f(e.violation), "plants": e.plants, "all_met_fraction": f(e.all_met_fraction),
        "mean_roughness_m_per_s": f(e.mean_roughness_m_per_s),
        "constraints": NAMES.iter().zip(e.pass_fraction).zip(e.worst_margin).map(|((n, p), m)| (n.to_string(), serde_json::json!({"pass_fraction": f(p), "worst_margin": f(m)}))).collect::<serde_json::Map<_, _>>(),
        "linear": e.linear.map(|l| serde_json::json!({"crossover_rad_s": f(l.crossover_rad_s), "gain_margin_db": f(l.gain_margin_db), "phase_margin_deg": f(l.phase_margin_deg)})),
    })
}

fn trace(s: &Scenario, index: usize, label: &str) -> Result<Trace> {
    let mut rec = Recorder::default();
    let r = vscpid_sim::outcome::run_classified(
        s,
        index,
        vscpid_sim::MetricNeeds::CORE,
        &mut [&mut rec],
    )?;
    Ok(Trace {
        label: label.to_string(),
        time_s: rec.records.iter().map(|x| x.time_s).collect(),
        reference_m: rec.records.iter().map(|x| x.reference.position_m).collect(),
        position_m: rec.records.iter().map(|x| x.plant.position_m).collect(),
        control: rec
            .records
            .iter()
            .map(|x| x.spool_command_m * 1e3)
            .collect(),
        failed: r.outcome != vscpid_sim::outcome::RunOutcome::Completed,
        ..Trace::default()
    })
}

fn write_outputs(out: &Path, args: &Args, base: &Scenario, r: &TuneResult) -> Result<()> {
    let mut toml_text = format!(
        "# Tuned by `vscpid tune {}`: controller {} with {} written in.\n",
        args.scenario.display(),
        r.keys.controller_name,
        r.keys
            .params
            .iter()
            .zip(&r.best.values)
            .map(|(p, v)| format!("{} = {v}", p.key))
            .collect::<Vec<_>>()
            .join(", ")
    );
    toml_text += &r.scenario.to_toml_string();
    output::write_bytes(&out.join("tuned.toml"), toml_text.as_bytes())?;
    let mut h = history_header(r);
    for (i, e) in r.history.iter().enumerate() {
        h += &history_row(i, e);
    }
    output::write_bytes(&out.join("history.csv"), h.as_bytes())?;
    if args.pareto.is_some() {
        let mut p = history_header(r);
        for &i in &r.pareto {
            p += &history_row(i, &r.history[i]);
        }
        output::write_bytes(&out.join("pareto.csv"), p.as_bytes())?;
    }
    let json = serde_json::json!({
        "scenario": args.scenario.display().to_string(),
        "controller": r.keys.controller_name,
        "keys": r.keys.params.iter().map(|p| serde_json::json!({"key": p.key, "start": p.start, "bounds": [p.lower, p.upper]})).collect::<Vec<_>>(),
        "metric": r.metric.name(), "aggregate": r.aggregate.name(),
        "start": json_eval(&r.start), "tuned": json_eval(&r.best),
        "start_out_of_sample": json_eval(&r.start_out_of_sample), "tuned_out_of_sample": json_eval(&r.best_out_of_sample),
        "binding": r.best.binding(&r.limits.enforce).map(|(n, m)| serde_json::json!({"constraint": n, "worst_margin": m})),
        "evaluations": r.history.len(),
        "pareto": r.pareto,
    });
    output::write_bytes(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;

    let mut report = Report::new(format!("vscpid tune: {}", base.name));
    report.push(Block::Para(format!(
        "Controller {} of {}: {} of {} minimised ({} evaluations), over {} in-sample plants; checked on {} fresh out-of-sample plants.",
        r.keys.controller_name,
        args.scenario.display(),
        r.aggregate.name(),
        r.metric.name(),
        r.history.len(),
        r.start.plants,
        r.best_out_of_sample.plants
    )));
    report.push(Block::Heading(2, "Gains".into()));
    report.push(Block::Table {
        header: ["key", "bounds", "start", "tuned"]
            .map(String::from)
            .to_vec(),
        rows: r
            .keys
            .params
            .iter()
            .zip(&r.best.values)
            .map(|(p, v)| {
                vec![
                    p.key.clone(),
                    format!("{} .. {}", num(p.lower), num(p.upper)),
                    num(p.start),
                    num(*v),
                ]
            })
            .collect(),
    });
    report.push(Block::Heading(2, "Metric and constraints".into()));
    let mut rows = vec![vec![
        format!("{} {}", r.aggregate.name(), r.metric.name()),
        num(r.start.objective),
        num(r.best.objective),
        num(r.start_out_of_sample.objective),
        num(r.best_out_of_sample.objective),
    ]];
    for (c, n) in NAMES.iter().enumerate() {
        let show = |e: &Evaluation| {
            if e.pass_fraction[c].is_finite() {
                format!(
                    "{:.0} % met, worst {:+.3}",
                    100.0 * e.pass_fraction[c],
                    e.worst_margin[c]
                )
            } else {
                "–".into()
            }
        };
        rows.push(vec![
            n.to_string(),
            show(&r.start),
            show(&r.best),
            show(&r.start_out_of_sample),
            show(&r.best_out_of_sample),
        ]);
    }
    report.push(Block::Table {
        header: [
            "",
            "start (in-sample)",
            "tuned (in-sample)",
            "start (out-of-sample)",
            "tuned (out-of-sample)",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    if let Some((n, m)) = r.best.binding(&r.limits.enforce) {
        report.push(Block::Para(format!(
            "The binding constraint is {n}: its relative margin on the worst in-sample plant is {m:+.3}."
        )));
    }
    for (label, e) in [("start", &r.start), ("tuned", &r.best)] {
        if let Some(l) = e.linear {
            report.push(Block::Para(format!(
                "Linearised loop ({label}): crossover {} Hz, gain margin {} dB, phase margin {}°.",
                num(l.crossover_rad_s / (2.0 * std::f64::consts::PI)),
                num(l.gain_margin_db),
                num(l.phase_margin_deg)
            )));
        }
    }
    report.push(Block::Heading(2, "Responses on the nominal plant".into()));
    let idx = r.keys.controller;
    let start_scn = r.keys.apply(base, &r.start.values)?;
    let traces = vec![
        trace(&start_scn, idx, "start")?,
        trace(&r.scenario, idx, "tuned")?,
    ];
    for (file, svg, caption) in [
        (
            "trajectories.svg",
            crate::plot::trajectories(&base.name, &traces)?,
            "reference and position",
        ),
        (
            "spool.svg",
            crate::plot::control(&base.name, &traces, "mm of spool")?,
            "spool command",
        ),
    ] {
        output::write_bytes(&out.join(file), svg.as_bytes())?;
        report.push(Block::Figure {
            caption: format!("{caption}: start and tuned gains"),
            file: file.into(),
            svg,
        });
    }
    output::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    output::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;
    Ok(())
}
