//! Machinery shared by the commands that run simulations: loading scenarios, a controller's
//! run with its CSV and trace, metric tables and figures.

use std::path::Path;

use anyhow::{bail, Context as _, Result};
use vscpid_sim::metric_table::{metric_cells, METRIC_COLUMNS};
use vscpid_sim::outcome::{ClassifiedRun, RunOutcome};
use vscpid_sim::{
    CsvWriter, MetricNeeds, Observer, PreparedScenario, RunSummary, SampleRecord, Scenario,
};

use vscpid_output::suggest::did_you_mean;
use vscpid_output::{self as output, AtomicFile};

use crate::plot::{self, Trace};
use crate::report::{num, Block};

/// Loads a scenario from a TOML file, or a built-in by name when no such file exists, and
/// prints its plausibility warnings (`vscpid_sim::scenario::plausibility_warnings`) on stderr.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    let scenario = load_scenario_quietly(path)?;
    for w in vscpid_sim::scenario::plausibility_warnings(&scenario) {
        eprintln!("warning: {w}");
    }
    Ok(scenario)
}

fn load_scenario_quietly(path: &Path) -> Result<Scenario> {
    if !path.exists() {
        if let Some(name) = path.to_str() {
            if vscpid_sim::builtin_names().contains(&name) {
                return Ok(vscpid_sim::builtin(name)?);
            }
        }
        return Scenario::from_toml_file(path).with_context(|| {
            let near = path
                .to_str()
                .and_then(|name| did_you_mean(name, vscpid_sim::builtin_names().iter().copied()));
            match near {
                Some(near) => format!(
                    "invalid scenario file {}: no such file, nor a built-in; did you mean the \
                     built-in {near}?",
                    path.display()
                ),
                None => format!(
                    "invalid scenario file {}: no such file, nor a built-in (known: {})",
                    path.display(),
                    vscpid_sim::builtin_names().join(", ")
                ),
            }
        });
    }
    Scenario::from_toml_file(path).with_context(|| {
        // Read again through the same bounded reader (never a device).
        let study = vscpid_output::input::read_text(
            path,
            vscpid_output::input::Limit::TEXT,
            "scenario file",
        )
        .ok()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .is_some_and(|table| table.contains_key("montecarlo"));
        if study {
            format!(
                "invalid scenario file {}: it is a Monte Carlo study file (a `[montecarlo]` \
                 section), which only `vscpid montecarlo` reads",
                path.display()
            )
        } else {
            format!("invalid scenario file {}", path.display())
        }
    })
}

pub use vscpid_sim::scenario::file_stem;

/// The result of one controller's run.
#[derive(Clone, Debug)]
pub struct RunData {
    /// Controller display name.
    pub controller: String,
    /// Plant model name.
    pub model: String,
    /// The recorded signals (up to the failure, for a failed run).
    pub trace: Trace,
    /// The summary of a run that reached its end.
    pub summary: Option<RunSummary>,
    /// The classification (`vscpid_sim::outcome`).
    pub outcome: RunOutcome,
}

impl RunData {
    /// `ok`, or `failed: …`.
    pub fn status(&self) -> String {
        self.outcome.status()
    }
}

/// At most about this many samples per run are kept for the plots (which decimate further to a
/// few thousand points); the CSV has every sample unless `--csv-every` says otherwise.
const MAX_TRACE_SAMPLES: u64 = 200_000;

/// Collects what the plots need, without keeping whole sample records: every `stride`-th
/// sample (memory stays bounded whatever the duration and rate).
pub struct TraceObserver {
    trace: Trace,
    stride: u64,
}

impl TraceObserver {
    /// A trace named `label` of a run of `total_samples` samples.
    pub fn new(label: String, total_samples: u64) -> Self {
        Self {
            trace: Trace {
                label,
                ..Trace::default()
            },
            stride: total_samples.div_ceil(MAX_TRACE_SAMPLES).max(1),
        }
    }

    /// A trace of a run of `scenario`.
    pub fn for_scenario(label: String, scenario: &Scenario) -> Self {
        Self::new(label, scenario.run_config().last_sample().saturating_add(1))
    }

    /// The trace, marked failed if `outcome` is.
    pub fn into_trace(self, outcome: &RunOutcome) -> Trace {
        let mut t = self.trace;
        t.failed = outcome.is_failed();
        if let RunOutcome::Failed { at_time_s, .. } = outcome {
            t.failed_at_s = *at_time_s;
        }
        t
    }
}

impl Observer for TraceObserver {
    fn on_sample(&mut self, s: &SampleRecord) {
        if !s.step.is_multiple_of(self.stride) {
            return;
        }
        let t = &mut self.trace;
        t.time_s.push(s.time_s);
        t.reference_m.push(s.reference.position_m);
        t.position_m.push(s.plant.position_m);
        t.control.push(s.control.u);
        t.spool_m.push(s.plant.spool_position_m);
        if let Some(p) = s.pressures() {
            t.pressures_pa.push(p);
        }
    }
}

/// The most rows a per-sample CSV gets without `--csv-every` or `--no-csv-limit`: the
/// library's [`vscpid_sim::observer::MAX_RECORDED_SAMPLES`] (about 3.3 GB at ~330 bytes per
/// row). Checked before anything runs.
pub const MAX_CSV_ROWS: u64 = vscpid_sim::observer::MAX_RECORDED_SAMPLES;

/// How the per-sample CSVs are written: every `every`-th sample; `unlimited` lifts
/// [`MAX_CSV_ROWS`].
#[derive(Clone, Copy, Debug, clap::Args)]
pub struct CsvOptions {
    /// Write every N-th controller sample to the per-sample CSVs (the simulation, its metrics
    /// and plots are unchanged).
    #[arg(long = "csv-every", value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// Write CSVs larger than the 10,000,000-row limit per file.
    #[arg(long = "no-csv-limit")]
    pub unlimited: bool,
}

impl Default for CsvOptions {
    fn default() -> Self {
        Self {
            every: 1,
            unlimited: false,
        }
    }
}

impl CsvOptions {
    /// Rows of the CSV of a run of `scenario`.
    pub fn rows(&self, scenario: &Scenario) -> u64 {
        scenario
            .run_config()
            .last_sample()
            .saturating_add(1)
            .div_ceil(self.every.max(1))
    }

    /// Refuses, before anything runs, a CSV above [`MAX_CSV_ROWS`] (unless `unlimited`), with
    /// the `--csv-every` that would bring it under the limit.
    pub fn check(&self, scenario: &Scenario) -> Result<()> {
        let rows = self.rows(scenario);
        if rows > MAX_CSV_ROWS && !self.unlimited {
            let samples = scenario.run_config().last_sample().saturating_add(1);
            bail!(
                "scenario `{}` would write {rows} rows (about {:.1} GB) into each per-sample \
                 CSV, above the limit of {MAX_CSV_ROWS} rows: give --csv-every {} (or more) to \
                 keep every N-th sample, or --no-csv-limit",
                scenario.name,
                rows as f64 * 330e-9,
                samples.div_ceil(MAX_CSV_ROWS)
            );
        }
        Ok(())
    }
}

/// Runs `run` (which drives the simulation with the observers it is given) with a CSV writer
/// into `csv_path` (written atomically, every `csv.every`-th sample) and a [`TraceObserver`];
/// returns the classified run and its trace. A failed run is an outcome, not an error; I/O
/// problems are errors.
pub fn with_csv_and_trace<E>(
    csv_path: &Path,
    label: String,
    scenario: &Scenario,
    csv_options: CsvOptions,
    run: impl FnOnce(&mut [&mut dyn Observer]) -> std::result::Result<ClassifiedRun, E>,
) -> Result<(ClassifiedRun, Trace)>
where
    anyhow::Error: From<E>,
{
    let mut tracer = TraceObserver::for_scenario(label, scenario);
    let mut file = AtomicFile::create(csv_path)?;
    let result = {
        let mut csv = CsvWriter::new(&mut file).every(csv_options.every);
        let result = run(&mut [&mut csv, &mut tracer]);
        csv.into_inner()
            .with_context(|| format!("cannot write {}", csv_path.display()))?;
        result
    };
    file.commit()?;
    let classified = result?;
    let trace = tracer.into_trace(&classified.outcome);
    Ok((classified, trace))
}

/// Runs controller `index` of `prepared`, writing its CSV atomically into `csv_path`. A
/// failed run (`vscpid_sim::outcome`) is an outcome, not an error; I/O problems are errors.
pub fn run_controller(
    prepared: &PreparedScenario,
    index: usize,
    csv_path: &Path,
    csv: CsvOptions,
) -> Result<RunData> {
    let scenario = prepared.scenario();
    let controller = scenario.controllers[index].name();
    let (classified, trace) =
        with_csv_and_trace(csv_path, controller.clone(), scenario, csv, |obs| {
            prepared
                .run_classified(index, MetricNeeds::ALL, obs)
                .with_context(|| format!("scenario `{}`, controller {controller}", scenario.name))
        })?;
    Ok(RunData {
        controller,
        model: model_id(scenario).to_string(),
        trace,
        summary: classified.summary,
        outcome: classified.outcome,
    })
}

/// `paper` or `twochamber`.
pub fn model_id(scenario: &Scenario) -> &'static str {
    match scenario.plant.model {
        vscpid_sim::scenario::PlantModelKind::Paper => "paper",
        vscpid_sim::scenario::PlantModelKind::Twochamber => "twochamber",
    }
}

/// Writes `metrics.csv`: `key_names…, status, METRIC_COLUMNS…`, one row per run: its keys, its
/// outcome and its summary.
pub fn write_metrics_csv(
    path: &Path,
    key_names: &[&str],
    rows: &[(Vec<String>, &RunOutcome, Option<&RunSummary>)],
) -> Result<()> {
    output::write_with(path, |file| {
        let mut w = csv::Writer::from_writer(file);
        let mut header: Vec<&str> = key_names.to_vec();
        header.push("status");
        header.extend(METRIC_COLUMNS);
        w.write_record(&header)?;
        for (keys, outcome, summary) in rows {
            if keys.len() != key_names.len() {
                bail!(
                    "internal: {} key cells for {} key columns",
                    keys.len(),
                    key_names.len()
                );
            }
            let mut rec = keys.clone();
            rec.push(outcome.status());
            rec.extend(metric_cells(*summary));
            w.write_record(&rec)?;
        }
        w.flush()?;
        Ok(())
    })
    .with_context(|| format!("cannot write {}", path.display()))
}

fn mm(v: f64) -> String {
    num(v * 1e3)
}

/// A fraction as a percentage with one decimal, "–" where undefined.
fn percent(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or("–".into(), |x| format!("{:.1}", 100.0 * x))
}

/// Max |e| over the samples with the reference moving one way: the metric stays at its start
/// value 0 when the reference never moved that way (a step, a one-way ramp), shown as "–";
/// any sample in that direction gives |e| > 0.
fn phase_mm(v: f64) -> String {
    if v == 0.0 {
        "–".into()
    } else {
        mm(v)
    }
}

fn opt_s(v: Option<f64>, none: &str) -> String {
    v.map_or(none.to_string(), num)
}

/// One row of the report's metric table: controller, outcome, summary.
pub type TableRun<'a> = (&'a str, &'a RunOutcome, Option<&'a RunSummary>);

/// The report's metric table (lengths in mm) for `runs`.
pub fn metrics_table(runs: &[TableRun<'_>], unit: &str) -> Block {
    let header = [
        "controller",
        "status",
        "RMSE [mm]",
        "max|e| [mm]",
        "IAE [mm·s]",
        "settling 2 % [s]",
        "overshoot [%]",
        "sse [mm]",
        "dist. peak |e| [mm]",
        "recovery [s]",
        "phase lag [deg]",
        "reversal roughness [mm/s]",
        "max|e| ext [mm]",
        "max|e| retr [mm]",
        &format!("Σ|Δu| per s [{unit}/s]"),
        &format!("∫u² dt [{unit}²·s]"),
        "spool command at stroke [%]",
        "spool at stop [%]",
        "u at limit [%]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows = runs
        .iter()
        .map(|&(controller, outcome, summary)| {
            let status = if outcome.is_failed() { "FAILED" } else { "ok" }.to_string();
            let Some(s) = summary else {
                let mut row = vec![controller.to_string(), status];
                row.extend(std::iter::repeat_n("–".to_string(), 17));
                return row;
            };
            let m = &s.metrics;
            let has_event = m.disturbance_peak_error_m.is_some();
            vec![
                controller.to_string(),
                status,
                mm(m.rmse_m),
                mm(m.max_abs_error_m),
                num(m.iae_m_s * 1e3),
                opt_s(m.settling_time_s, "never"),
                opt_s(m.overshoot_percent, "–"),
                mm(m.steady_state_error_m),
                m.disturbance_peak_error_m.map_or("–".into(), mm),
                opt_s(m.recovery_time_s, if has_event { "never" } else { "–" }),
                opt_s(m.phase_lag_deg, "–"),
                m.reversal_roughness_m_per_s.map_or("–".into(), mm),
                phase_mm(m.max_abs_error_extension_m),
                phase_mm(m.max_abs_error_retraction_m),
                format!("{:.4e}", m.chattering_u_per_s),
                format!("{:.4e}", m.effort_u2_s),
                percent(m.spool_command_at_stop_fraction),
                percent(m.spool_at_stop_fraction),
                percent(Some(m.control_at_limit_fraction)),
            ]
        })
        .collect();
    Block::Table { header, rows }
}

/// Notes on failed runs `(controller, model, outcome)`, for the report.
pub fn failure_notes(runs: &[(&str, &str, &RunOutcome)]) -> Option<Block> {
    let notes: Vec<String> = runs
        .iter()
        .filter_map(|(controller, model, outcome)| {
            outcome.detail().map(|f| {
                format!(
                    "{controller} on the {model} model {f}; it counts as losing every comparison."
                )
            })
        })
        .collect();
    (!notes.is_empty()).then_some(Block::List(notes))
}

/// Writes one SVG into `dir` and returns its report block.
pub fn figure(dir: &Path, file: &str, caption: &str, svg: String) -> Result<Block> {
    output::write_bytes(&dir.join(file), svg.as_bytes())?;
    Ok(Block::Figure {
        caption: caption.to_string(),
        file: file.to_string(),
        svg,
    })
}

/// Trajectory, error and control figures for `runs`, named `{stem}_{kind}.svg` unless
/// `names` gives `(trajectories, errors, control)` file names; returns their blocks.
pub fn standard_figures(
    dir: &Path,
    names: [String; 3],
    title: &str,
    traces: &[Trace],
    unit: &str,
) -> Result<Vec<Block>> {
    let [traj, err, ctl] = names;
    Ok(vec![
        figure(
            dir,
            &traj,
            &format!("{title}: reference and position"),
            plot::trajectories(&format!("{title}: reference and position"), traces)?,
        )?,
        figure(
            dir,
            &err,
            &format!("{title}: tracking error"),
            plot::errors(&format!("{title}: tracking error e1 = y − x1d"), traces)?,
        )?,
        figure(
            dir,
            &ctl,
            &format!("{title}: control output u"),
            plot::control(&format!("{title}: control output u"), traces, unit)?,
        )?,
    ])
}

/// The valve figure of `runs` (`plot::valve`): the spool against the stroke limit and, for
/// the two-chamber model, the chamber pressures against the floor and the supply.
pub fn valve_figure(
    dir: &Path,
    file: &str,
    scenario: &Scenario,
    traces: &[Trace],
) -> Result<Block> {
    use vscpid_sim::scenario::PlantModelKind;
    let limits = match scenario.plant.model {
        PlantModelKind::Twochamber => {
            let p = &scenario.plant.twochamber;
            plot::ValveLimits {
                spool_stroke_m: p.spool_saturation.then_some(p.spool_stroke_m),
                pressure_floor_pa: p.pressure_floor.then_some(p.pressure_floor_pa),
                supply_pressure_pa: p.supply_pressure_pa,
            }
        }
        PlantModelKind::Paper => plot::ValveLimits {
            spool_stroke_m: None,
            pressure_floor_pa: None,
            supply_pressure_pa: scenario.plant.paper_spec().supply_pressure_pa,
        },
    };
    let caption = format!(
        "{}: spool position against its stroke limit; chamber pressures against the floor and \
         the supply",
        scenario.name
    );
    let svg = plot::valve(&format!("{}: valve", scenario.name), traces, limits)?;
    figure(dir, file, &caption, svg)
}

/// The unit of `u` as written in plots.
pub fn output_unit(scenario: &Scenario) -> &'static str {
    if scenario.controller.output_unit.spool_m_per_unit() == 1.0 {
        "m of spool"
    } else {
        "mm of spool"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undefined_metrics_show_as_a_dash_and_defined_zeros_as_zero() {
        let summary = RunSummary {
            scenario: "s".into(),
            controller: "PID".into(),
            plant: "paper",
            metrics: vscpid_sim::Metrics {
                rmse_m: 1e-3,
                steady_state_error_m: 0.0,
                max_abs_error_extension_m: 0.0,
                max_abs_error_retraction_m: 2e-3,
                settling_time_s: Some(0.25),
                ..Default::default()
            },
            stats: Default::default(),
        };
        let Block::Table { header, rows } =
            metrics_table(&[("PID", &RunOutcome::Completed, Some(&summary))], "mm")
        else {
            panic!("not a table");
        };
        let cell = |name: &str| {
            let i = header.iter().position(|h| h == name).expect(name);
            rows[0][i].as_str()
        };
        // A step never extends: the extension column is undefined, not 0 mm.
        assert_eq!(cell("max|e| ext [mm]"), "–");
        assert_eq!(cell("max|e| retr [mm]"), "2.0000");
        assert_eq!(cell("overshoot [%]"), "–");
        assert_eq!(cell("dist. peak |e| [mm]"), "–");
        assert_eq!(cell("recovery [s]"), "–");
        assert_eq!(cell("phase lag [deg]"), "–");
        assert_eq!(cell("spool at stop [%]"), "–");
        // A defined zero stays a number.
        assert_eq!(cell("sse [mm]"), "0");
        assert_eq!(cell("u at limit [%]"), "0.0");
        assert_eq!(cell("RMSE [mm]"), "1.0000");
        assert_eq!(cell("settling 2 % [s]"), "0.2500");
    }

    #[test]
    fn file_stems_are_safe() {
        assert_eq!(file_stem("VSCPID"), "vscpid");
        assert_eq!(file_stem("my pid/2"), "my-pid-2");
        assert_eq!(file_stem("  "), "run");
    }

    #[test]
    fn the_trace_is_strided_but_the_peak_sees_every_sample() {
        let mut obs = TraceObserver::new("x".into(), 1_000_000);
        let s = vscpid_sim::builtin("paper-static").unwrap();
        let mut watch = vscpid_sim::outcome::OutcomeObserver::new(&s);
        assert_eq!(obs.stride, 5);
        let mut rec = SampleRecord {
            step: 0,
            time_s: 0.0,
            reference: Default::default(),
            plant: Default::default(),
            measured: Default::default(),
            control: vscpid_control::ControlOutput::safe(vscpid_control::Fault::None),
            spool_command_m: 0.0,
            load_force_n: 0.0,
        };
        for step in 0..1_000_000u64 {
            rec.step = step;
            rec.time_s = step as f64 * 1e-6;
            // One excursion on a sample the stride skips.
            rec.plant.position_m = if step == 123_457 { -0.5 } else { 0.01 };
            obs.on_sample(&rec);
            watch.on_sample(&rec);
        }
        assert_eq!(obs.trace.time_s.len(), 200_000);
        assert_eq!(watch.peak_abs_position_m, 0.5);
        assert!(!obs.trace.position_m.contains(&-0.5));
    }
}
