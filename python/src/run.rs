//! `vscpid.run`: every controller of a scenario, with every column of the simulator's CSV.

use std::sync::atomic::AtomicBool;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vscpid_sim::metric_table::METRIC_COLUMNS;
use vscpid_sim::observer::MAX_RECORDED_SAMPLES;
use vscpid_sim::{ColumnRecorder, MetricNeeds, PreparedScenario, RunSummary, SimError};

use crate::errors::{runtime_error, value_error};
use crate::scenario::PyScenario;

/// A run's metrics and counters as a dict keyed like `metrics.csv`'s columns (`None` for an
/// undefined or never-reached metric), or `None` without a summary.
pub fn metrics_dict<'py>(
    py: Python<'py>,
    summary: Option<&RunSummary>,
) -> PyResult<Bound<'py, PyAny>> {
    let Some(s) = summary else {
        return Ok(py.None().into_bound(py));
    };
    let all = pythonize::pythonize(py, &s.metrics).map_err(runtime_error)?;
    let all = all.cast_into::<PyDict>().map_err(runtime_error)?;
    let stats = pythonize::pythonize(py, &s.stats).map_err(runtime_error)?;
    all.update(stats.cast::<PyDict>().map_err(runtime_error)?.as_mapping())?;
    // The library's metric table gives the keys and their order.
    let d = PyDict::new(py);
    for name in METRIC_COLUMNS {
        let v = all
            .get_item(name)?
            .ok_or_else(|| runtime_error(format!("internal: no metric {name}")))?;
        d.set_item(name, v)?;
    }
    Ok(d.into_any())
}

/// One controller's run, before conversion to Python objects.
struct RunData {
    name: String,
    status: String,
    summary: Option<RunSummary>,
    names: Vec<&'static str>,
    columns: Vec<Vec<f64>>,
}

fn run_one(
    prepared: &PreparedScenario,
    index: usize,
    stop: &AtomicBool,
) -> Result<RunData, SimError> {
    // The columns of `vscpid run`'s CSV, as numbers (no decimal round trip).
    let mut sink = ColumnRecorder::default();
    let mut stop = crate::interrupt::StopObserver(stop);
    let run = prepared.run_classified(index, MetricNeeds::ALL, &mut [&mut sink, &mut stop])?;
    Ok(RunData {
        name: prepared.scenario().controllers[index].name(),
        // The `status` column of `metrics.csv`.
        status: run.outcome.status(),
        summary: run.summary,
        names: sink.names,
        columns: sink.columns,
    })
}

/// Runs every controller of `scenario` (each separately, in parallel, the GIL released) and
/// returns, per controller in order, `(name, status, metrics, columns)`: `status` is `"ok"` or
/// `"failed: ..."`, `metrics` a dict of the run's metrics and counters (`None` when the run did
/// not reach its end), `columns` a dict of numpy arrays, one per column of the simulator's CSV.
#[pyfunction]
pub fn run_scenario<'py>(py: Python<'py>, scenario: &PyScenario) -> PyResult<Bound<'py, PyList>> {
    let s = &scenario.inner;
    // The CLI's guard of its per-sample CSVs: the columns of a longer run would not fit in
    // memory on an ordinary machine (a 1-hour run at 10 kHz: 36 million rows).
    let samples = s.run_config().samples();
    if samples > MAX_RECORDED_SAMPLES {
        return Err(value_error(format!(
            "scenario `{}` would record {samples} samples per controller (duration_s * \
             sample.rate_hz), above the limit of {MAX_RECORDED_SAMPLES}: shorten duration_s or \
             lower sample.rate_hz (or run it with the CLI's `vscpid run --csv-every N`)",
            s.name
        )));
    }
    // Ctrl-C stops every run within 1024 samples and raises KeyboardInterrupt.
    let results: Result<Vec<RunData>, SimError> = crate::interrupt::run(py, |stop| {
        let prepared = PreparedScenario::new(s)?;
        prepared
            .run_all_with(|p, i| run_one(p, i, stop))
            .into_iter()
            .collect()
    })?;
    let results = results.map_err(value_error)?;
    let out = PyList::empty(py);
    for r in results {
        let metrics = metrics_dict(py, r.summary.as_ref())?;
        let cols = PyDict::new(py);
        for (name, col) in r.names.into_iter().zip(r.columns) {
            cols.set_item(name, PyArray1::from_vec(py, col))?;
        }
        out.append((r.name, r.status, metrics, cols))?;
    }
    Ok(out)
}
