//! Machinery shared by the commands that run simulations: loading scenarios, running jobs in
//! parallel with CSV output, metric tables and figures.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use rayon::prelude::*;
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::{CsvWriter, Metrics, Observer, RunSummary, SampleRecord, Scenario, SimError};

use crate::atomic::{self, AtomicFile};
use crate::plot::{self, Trace};
use crate::progress;
use crate::report::{num, Block};
use crate::verdict::{Law, RunMetrics, RunOutcome};

/// Loads a scenario from a TOML file, or a built-in by name when no such file exists.
pub fn load_scenario(path: &Path) -> Result<Scenario> {
    if !path.exists() {
        if let Some(name) = path.to_str() {
            if vscpid_sim::builtin_names().contains(&name) {
                return Ok(vscpid_sim::builtin(name)?);
            }
        }
    }
    Scenario::from_toml_file(path)
        .with_context(|| format!("invalid scenario file {}", path.display()))
}

/// The paper law a controller spec implements, if any.
pub fn law_of(spec: &ControllerSpec) -> Option<Law> {
    match spec {
        ControllerSpec::Pid(_) => Some(Law::Pid),
        ControllerSpec::Vspid(_) => Some(Law::Vspid),
        ControllerSpec::Vscpid(_) => Some(Law::Vscpid),
        _ => None,
    }
}

/// A name safe for file names: lower case, `[a-z0-9_-]`, other characters as `-`.
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .trim()
        .to_lowercase()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if s.is_empty() {
        "run".into()
    } else {
        s
    }
}

/// One simulation to run.
#[derive(Clone, Debug)]
pub struct Job {
    /// The scenario (plant model already chosen).
    pub scenario: Scenario,
    /// Index into `scenario.controllers`.
    pub controller_index: usize,
    /// Where the per-sample CSV goes.
    pub csv_path: PathBuf,
}

/// The result of one job.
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
    /// Why the run counts as failed (diverged or the controller faulted), if it does.
    pub failure: Option<String>,
}

impl RunData {
    /// `ok`, or `failed: …`.
    pub fn status(&self) -> String {
        match &self.failure {
            None => "ok".into(),
            Some(why) => format!("failed: {why}"),
        }
    }

    /// The outcome the verdicts use.
    pub fn outcome(&self) -> RunOutcome {
        match (&self.failure, &self.summary) {
            (None, Some(s)) => RunOutcome::Ok(to_run_metrics(&s.metrics)),
            (Some(why), _) => RunOutcome::Failed(why.clone()),
            (None, None) => RunOutcome::Failed("no result".into()),
        }
    }
}

/// At most about this many samples per run are kept for the plots (which decimate further to a
/// few thousand points); the CSV always has every sample.
const MAX_TRACE_SAMPLES: u64 = 200_000;

/// Collects what the plots need, without keeping whole sample records: every `stride`-th
/// sample (memory stays bounded whatever the duration and rate), and the peak |y| over all of
/// them (NaN counts as infinite), for the divergence check.
struct TraceObserver {
    trace: Trace,
    stride: u64,
    peak_abs_position_m: f64,
}

impl TraceObserver {
    fn new(label: String, total_samples: u64) -> Self {
        Self {
            trace: Trace {
                label,
                ..Trace::default()
            },
            stride: total_samples.div_ceil(MAX_TRACE_SAMPLES).max(1),
            peak_abs_position_m: 0.0,
        }
    }
}

impl Observer for TraceObserver {
    fn on_sample(&mut self, s: &SampleRecord) {
        let y = s.plant.position_m;
        self.peak_abs_position_m = if y.is_nan() {
            f64::INFINITY
        } else {
            self.peak_abs_position_m.max(y.abs())
        };
        if s.step % self.stride != 0 {
            return;
        }
        let t = &mut self.trace;
        t.time_s.push(s.time_s);
        t.reference_m.push(s.reference.position_m);
        t.position_m.push(y);
        t.control.push(s.control.u);
    }
}

/// Tolerance on the half stroke before a run counts as having left the cylinder.
const STROKE_TOLERANCE: f64 = 1.05;

/// A run whose piston leaves the cylinder (`|y| > 1.05 × stroke/2`, `[plant.twochamber]
/// stroke_m`, 0 at mid-stroke) has diverged even if its state stayed finite: the paper model has
/// no end stops.
fn left_stroke(scenario: &Scenario, peak: f64) -> Option<String> {
    let half = 0.5 * scenario.plant.twochamber.stroke_m;
    (peak > STROKE_TOLERANCE * half).then(|| {
        format!(
            "diverged: |y| reached {} m, outside the cylinder (stroke/2 = {} m)",
            num(peak),
            num(half)
        )
    })
}

/// Runs one job, writing its CSV atomically. Simulation divergence is a *failed run*, not an
/// error; I/O problems and invalid scenarios are errors.
fn execute_job(job: &Job) -> Result<RunData> {
    let spec = job
        .scenario
        .controllers
        .get(job.controller_index)
        .with_context(|| format!("no controller #{}", job.controller_index))?;
    let controller = spec.name();
    let mut tracer = TraceObserver::new(
        controller.clone(),
        job.scenario.run_config().last_sample().saturating_add(1),
    );
    let mut file = AtomicFile::create(&job.csv_path)?;
    let result = {
        let mut csv = CsvWriter::new(&mut file);
        let result = vscpid_sim::run_scenario(
            &job.scenario,
            job.controller_index,
            &mut [&mut csv, &mut tracer],
        );
        csv.into_inner()
            .with_context(|| format!("cannot write {}", job.csv_path.display()))?;
        result
    };
    file.commit()?;
    let model = match job.scenario.plant.model {
        vscpid_sim::scenario::PlantModelKind::Paper => "paper",
        vscpid_sim::scenario::PlantModelKind::Twochamber => "twochamber",
    }
    .to_string();
    let (summary, failure) = match result {
        Ok(summary) => {
            let failure = if summary.stats.controller_faults > 0 {
                Some(format!(
                    "the controller faulted at {} samples",
                    summary.stats.controller_faults
                ))
            } else {
                left_stroke(&job.scenario, tracer.peak_abs_position_m)
            };
            (Some(summary), failure)
        }
        Err(e @ (SimError::NonFinite { .. } | SimError::Ode(_))) => {
            (None, Some(format!("diverged: {e}")))
        }
        Err(e) => {
            return Err(e).with_context(|| {
                format!("scenario `{}`, controller {controller}", job.scenario.name)
            })
        }
    };
    let mut trace = tracer.trace;
    trace.failed = failure.is_some();
    Ok(RunData {
        controller,
        model,
        trace,
        summary,
        failure,
    })
}

/// Runs `jobs` in parallel (results in the order of `jobs`), with a progress bar.
pub fn execute_jobs(jobs: &[Job], prefix: &str, quiet: bool) -> Result<Vec<RunData>> {
    let bar = progress::bar(jobs.len() as u64, prefix, quiet);
    let results: Vec<Result<RunData>> = jobs
        .par_iter()
        .map(|job| {
            let r = execute_job(job);
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    results.into_iter().collect()
}

/// Converts the simulator's metrics to the verdicts' view: never settled / never recovered is
/// `+inf`, undefined (no load event, no sinusoid, no reversal) is `NaN`.
pub fn to_run_metrics(m: &Metrics) -> RunMetrics {
    let has_event = m.disturbance_peak_error_m.is_some();
    RunMetrics {
        rmse_m: m.rmse_m,
        settling_time_s: m.settling_time_s.unwrap_or(f64::INFINITY),
        steady_state_error_m: m.steady_state_error_m,
        disturbance_peak_error_m: m.disturbance_peak_error_m.unwrap_or(f64::NAN),
        disturbance_recovery_time_s: match m.recovery_time_s {
            Some(t) => t,
            None if has_event => f64::INFINITY,
            None => f64::NAN,
        },
        phase_lag: m.phase_lag_deg.unwrap_or(f64::NAN),
        reversal_roughness: m.reversal_roughness_m_per_s.unwrap_or(f64::NAN),
        max_abs_error_extension_m: m.max_abs_error_extension_m,
        max_abs_error_retraction_m: m.max_abs_error_retraction_m,
    }
}

/// Columns of `metrics.csv` after the key columns and `status` (SI units in the names).
pub const METRIC_COLUMNS: [&str; 22] = [
    "samples",
    "rmse_m",
    "max_abs_error_m",
    "iae_m_s",
    "ise_m2_s",
    "itae_m_s2",
    "settling_time_s",
    "overshoot_percent",
    "steady_state_error_m",
    "effort_u2_s",
    "effort_abs_u_s",
    "chattering_u_per_s",
    "zero_crossings_per_s",
    "max_abs_error_extension_m",
    "max_abs_error_retraction_m",
    "disturbance_peak_error_m",
    "recovery_time_s",
    "phase_lag_deg",
    "reversal_roughness_m_per_s",
    "controller_faults",
    "saturated_samples",
    "max_abs_spool_command_m",
];

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The cells of [`METRIC_COLUMNS`] for a run (empty for a failed run's missing values and for
/// metrics that are undefined or never reached).
pub fn metric_cells(run: &RunData) -> Vec<String> {
    let Some(s) = &run.summary else {
        return vec![String::new(); METRIC_COLUMNS.len()];
    };
    let m = &s.metrics;
    vec![
        m.samples.to_string(),
        m.rmse_m.to_string(),
        m.max_abs_error_m.to_string(),
        m.iae_m_s.to_string(),
        m.ise_m2_s.to_string(),
        m.itae_m_s2.to_string(),
        opt(m.settling_time_s),
        opt(m.overshoot_percent),
        m.steady_state_error_m.to_string(),
        m.effort_u2_s.to_string(),
        m.effort_abs_u_s.to_string(),
        m.chattering_u_per_s.to_string(),
        m.zero_crossings_per_s.to_string(),
        m.max_abs_error_extension_m.to_string(),
        m.max_abs_error_retraction_m.to_string(),
        opt(m.disturbance_peak_error_m),
        opt(m.recovery_time_s),
        opt(m.phase_lag_deg),
        opt(m.reversal_roughness_m_per_s),
        s.stats.controller_faults.to_string(),
        s.stats.saturated_samples.to_string(),
        s.stats.max_abs_spool_command_m.to_string(),
    ]
}

/// Writes `metrics.csv`: `key_names…, status, METRIC_COLUMNS…`, one row per run.
pub fn write_metrics_csv(
    path: &Path,
    key_names: &[&str],
    rows: &[(Vec<String>, &RunData)],
) -> Result<()> {
    atomic::write_with(path, |file| {
        let mut w = csv::Writer::from_writer(file);
        let mut header: Vec<&str> = key_names.to_vec();
        header.push("status");
        header.extend(METRIC_COLUMNS);
        w.write_record(&header)?;
        for (keys, run) in rows {
            if keys.len() != key_names.len() {
                bail!(
                    "internal: {} key cells for {} key columns",
                    keys.len(),
                    key_names.len()
                );
            }
            let mut rec = keys.clone();
            rec.push(run.status());
            rec.extend(metric_cells(run));
            w.write_record(&rec)?;
        }
        w.flush()?;
        Ok(())
    })
}

fn mm(v: f64) -> String {
    num(v * 1e3)
}

fn opt_s(v: Option<f64>, none: &str) -> String {
    v.map_or(none.to_string(), num)
}

/// The report's metric table (lengths in mm) for `runs`.
pub fn metrics_table(runs: &[&RunData], unit: &str) -> Block {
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
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let rows = runs
        .iter()
        .map(|r| {
            let status = if r.failure.is_some() { "FAILED" } else { "ok" }.to_string();
            let Some(s) = &r.summary else {
                let mut row = vec![r.controller.clone(), status];
                row.extend(std::iter::repeat_n("–".to_string(), 14));
                return row;
            };
            let m = &s.metrics;
            let has_event = m.disturbance_peak_error_m.is_some();
            vec![
                r.controller.clone(),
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
                mm(m.max_abs_error_extension_m),
                mm(m.max_abs_error_retraction_m),
                format!("{:.4e}", m.chattering_u_per_s),
                format!("{:.4e}", m.effort_u2_s),
            ]
        })
        .collect();
    Block::Table { header, rows }
}

/// Notes on failed runs, for the report.
pub fn failure_notes(runs: &[&RunData]) -> Option<Block> {
    let notes: Vec<String> = runs
        .iter()
        .filter_map(|r| {
            r.failure.as_ref().map(|f| {
                format!(
                    "{} on the {} model {f}; it counts as losing every comparison.",
                    r.controller, r.model
                )
            })
        })
        .collect();
    (!notes.is_empty()).then_some(Block::List(notes))
}

/// Writes one SVG into `dir` and returns its report block.
pub fn figure(dir: &Path, file: &str, caption: &str, svg: String) -> Result<Block> {
    atomic::write_bytes(&dir.join(file), svg.as_bytes())?;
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
    runs: &[&RunData],
    unit: &str,
) -> Result<Vec<Block>> {
    let traces: Vec<Trace> = runs.iter().map(|r| r.trace.clone()).collect();
    let [traj, err, ctl] = names;
    Ok(vec![
        figure(
            dir,
            &traj,
            &format!("{title}: reference and position"),
            plot::trajectories(&format!("{title}: reference and position"), &traces)?,
        )?,
        figure(
            dir,
            &err,
            &format!("{title}: tracking error"),
            plot::errors(&format!("{title}: tracking error e1 = y − x1d"), &traces)?,
        )?,
        figure(
            dir,
            &ctl,
            &format!("{title}: control output u"),
            plot::control(&format!("{title}: control output u"), &traces, unit)?,
        )?,
    ])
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
    fn file_stems_are_safe() {
        assert_eq!(file_stem("VSCPID"), "vscpid");
        assert_eq!(file_stem("my pid/2"), "my-pid-2");
        assert_eq!(file_stem("  "), "run");
    }

    #[test]
    fn leaving_the_stroke_is_a_divergence() {
        let s = vscpid_sim::builtin("paper-static").unwrap();
        // stroke 0.18 m: |y| up to 1.05 × 0.09 m is inside.
        assert_eq!(left_stroke(&s, 0.09), None);
        assert!(left_stroke(&s, 1e3).unwrap().contains("diverged"));
        assert!(left_stroke(&s, f64::INFINITY).is_some());
    }

    #[test]
    fn the_trace_is_strided_but_the_peak_sees_every_sample() {
        let mut obs = TraceObserver::new("x".into(), 1_000_000);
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
        }
        assert_eq!(obs.trace.time_s.len(), 200_000);
        assert_eq!(obs.peak_abs_position_m, 0.5);
        assert!(!obs.trace.position_m.contains(&-0.5));
    }

    #[test]
    fn run_metrics_map_missing_values() {
        let m = Metrics {
            settling_time_s: None,
            disturbance_peak_error_m: Some(1e-3),
            recovery_time_s: None,
            ..Metrics::default()
        };
        let r = to_run_metrics(&m);
        assert!(r.settling_time_s.is_infinite());
        assert!(r.disturbance_recovery_time_s.is_infinite());
        assert!(r.phase_lag.is_nan());
        let m = Metrics::default();
        assert!(to_run_metrics(&m).disturbance_recovery_time_s.is_nan());
    }
}
