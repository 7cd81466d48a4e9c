//! Identification: `vscpid.identify` (`vscpid_identify::identify`, what `vscpid identify`
//! runs) and `vscpid.excite` (`vscpid_identify::excite`, what `vscpid excite` runs).

use std::collections::BTreeMap;
use std::path::PathBuf;

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use vscpid_identify::{
    excite, identify_with_cancel, ColumnMap, ExcitationKind, ExciteOptions, Identification,
    IdentifyError, IdentifyOptions, InputChoice, Record, Signal,
};

use crate::errors::{runtime_error, value_error};
use crate::scenario::PyScenario;

/// The exception for an identification's error: `RuntimeError` when the fit itself failed
/// (the model could not be simulated), `ValueError` with the library's text (naming the
/// file, line, column, key or option) for everything else.
fn identify_error(e: IdentifyError) -> PyErr {
    match e {
        IdentifyError::Fit(_) => runtime_error(e),
        _ => value_error(e),
    }
}

/// A column's values from Python (a numpy array or a sequence of numbers).
type Column<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;

/// One record as the Python side hands it over: a CSV path (`str`) or `(name, [(column,
/// values), ...])`.
fn record(item: &Bound<'_, PyAny>, map: &ColumnMap) -> PyResult<Record> {
    if item.is_instance_of::<PyString>() {
        let path: PathBuf = item.extract()?;
        return Record::from_csv_path(&path, map).map_err(identify_error);
    }
    let (name, columns): (String, Vec<(String, Column<'_>)>) = item.extract()?;
    let columns: Vec<(String, Vec<f64>)> = columns
        .into_iter()
        .map(|(c, v)| (c, v.as_array().to_vec()))
        .collect();
    Record::from_columns(&name, columns, map).map_err(identify_error)
}

/// `Some(n)` worker threads: at most `vscpid_study::max_threads()`; `None` or 0: every core.
pub(crate) fn thread_count(threads: Option<usize>) -> PyResult<usize> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = vscpid_study::max_threads();
    match threads {
        None | Some(0) => Ok(cores),
        Some(n) if n <= max => Ok(n),
        Some(n) => Err(value_error(format!(
            "invalid `threads` = {n}: must be in 0..={max} (0 = one per core; at most {} per \
             core on this machine)",
            vscpid_study::THREADS_PER_CORE
        ))),
    }
}

/// The library's options and column map from the keyword arguments of `vscpid.identify`.
#[allow(clippy::too_many_arguments)]
fn options(
    fit: Vec<String>,
    bounds: BTreeMap<String, (f64, f64)>,
    start: BTreeMap<String, f64>,
    starts: usize,
    seed: u64,
    input: &str,
    noise: BTreeMap<String, f64>,
    anchor_interval_s: f64,
    columns: Vec<String>,
) -> PyResult<(IdentifyOptions, ColumnMap)> {
    let input = match input {
        "auto" => InputChoice::Auto,
        "spool" => InputChoice::Spool,
        "command" => InputChoice::Command,
        other => {
            return Err(value_error(format!(
                "input = {other:?}: expected \"auto\", \"spool\" or \"command\""
            )))
        }
    };
    let mut o = IdentifyOptions {
        fit,
        bounds,
        start,
        starts,
        seed,
        input,
        anchor_interval_s,
        ..IdentifyOptions::default()
    };
    for (k, v) in noise {
        let s = Signal::from_column(&k).ok_or_else(|| {
            value_error(format!(
                "noise {k:?}: not a measured signal; one of {}",
                Signal::ALL.map(Signal::column).join(", ")
            ))
        })?;
        o.noise.insert(s, v);
    }
    let mut map = ColumnMap::default();
    for entry in &columns {
        map.parse_entry(entry).map_err(identify_error)?;
    }
    o.validate().map_err(identify_error)?;
    Ok((o, map))
}

fn role(validation: bool) -> &'static str {
    if validation {
        "validation"
    } else {
        "fit"
    }
}

fn result_dict<'py>(py: Python<'py>, id: Identification) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("input", id.input.column())?;
    let parameters = PyList::empty(py);
    for p in &id.parameters {
        let e = PyDict::new(py);
        e.set_item("key", &p.key)?;
        e.set_item("unit", p.unit)?;
        e.set_item("start", p.start)?;
        e.set_item("estimate", p.estimate)?;
        e.set_item("std_error", p.std_error)?;
        e.set_item("ci95", p.ci95)?;
        e.set_item("at_bound", p.at_bound)?;
        e.set_item("bounds", p.bounds)?;
        parameters.append(e)?;
    }
    d.set_item("parameters", parameters)?;
    d.set_item(
        "parameter_names",
        id.parameters
            .iter()
            .map(|p| p.key.as_str())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "correlation",
        PyArray2::from_vec2(py, &id.correlation).map_err(runtime_error)?,
    )?;
    let noise = PyDict::new(py);
    for (s, n) in &id.noise {
        let e = PyDict::new(py);
        e.set_item("sigma", n.sigma)?;
        e.set_item("estimated", n.estimated)?;
        noise.set_item(s.column(), e)?;
    }
    d.set_item("noise", noise)?;
    let fits = PyList::empty(py);
    for f in &id.fits {
        let e = PyDict::new(py);
        e.set_item("record", &f.record)?;
        e.set_item("role", role(f.validation))?;
        e.set_item("signal", f.signal.column())?;
        e.set_item("fit_percent", f.fit_percent)?;
        e.set_item("rmse", f.rmse)?;
        e.set_item("residual_lag1_autocorrelation", f.whiteness.lag1)?;
        e.set_item("ljung_box_p", f.whiteness.ljung_box_p)?;
        e.set_item("residuals_white", f.whiteness.is_white())?;
        fits.append(e)?;
    }
    d.set_item("fits", fits)?;
    let findings = PyList::empty(py);
    for f in &id.findings {
        let e = PyDict::new(py);
        e.set_item("kind", format!("{:?}", f.kind))?;
        e.set_item("parameters", &f.parameters)?;
        e.set_item("message", &f.message)?;
        findings.append(e)?;
    }
    d.set_item("findings", findings)?;
    let starts = PyList::empty(py);
    for s in &id.starts {
        let e = PyDict::new(py);
        e.set_item("start", &s.start)?;
        e.set_item("estimate", &s.estimate)?;
        e.set_item("cost", s.cost)?;
        e.set_item("termination", &s.termination)?;
        e.set_item("evaluations", s.evaluations)?;
        starts.append(e)?;
    }
    d.set_item("starts", starts)?;
    d.set_item("best_start", id.best_start)?;
    d.set_item("s2", id.s2)?;
    d.set_item("dof", id.dof)?;
    d.set_item("residual_count", id.residual_count)?;
    d.set_item("replays", id.replays)?;
    d.set_item("max_step_s", id.max_step_s)?;
    d.set_item("anchor_interval_s", id.anchor_interval_s)?;
    let comparisons = PyList::empty(py);
    for c in id.comparisons {
        let e = PyDict::new(py);
        e.set_item("record", &c.record)?;
        e.set_item("role", role(c.validation))?;
        e.set_item("time_s", PyArray1::from_vec(py, c.time_s))?;
        e.set_item("input_m", PyArray1::from_vec(py, c.input_m))?;
        let measured = PyDict::new(py);
        let model = PyDict::new(py);
        for (s, y, m) in c.signals {
            measured.set_item(s.column(), PyArray1::from_vec(py, y))?;
            model.set_item(s.column(), PyArray1::from_vec(py, m))?;
        }
        e.set_item("measured", measured)?;
        e.set_item("model", model)?;
        match c.model_pressures_pa {
            Some((p1, p2)) => {
                e.set_item("model_p1_pa", PyArray1::from_vec(py, p1))?;
                e.set_item("model_p2_pa", PyArray1::from_vec(py, p2))?;
            }
            None => {
                e.set_item("model_p1_pa", py.None())?;
                e.set_item("model_p2_pa", py.None())?;
            }
        }
        e.set_item("spool_saturated_fraction", c.spool_saturated_fraction)?;
        e.set_item("pressure_floor_fraction", c.pressure_floor_fraction)?;
        comparisons.append(e)?;
    }
    d.set_item("comparisons", comparisons)?;
    d.set_item(
        "scenario",
        Bound::new(py, PyScenario { inner: id.scenario })?,
    )?;
    Ok(d)
}

/// Estimates the scenario keys `fit` of `scenario`'s plant from the records `data` (and
/// compares the result with the records `validate`), as `vscpid identify` does, with the GIL
/// released during the fit. Each record is a CSV path (`str`) or `(name, [(column, values),
/// ...])`; `columns` are column-map entries `CANONICAL=SOURCE[*FACTOR]`, `noise` known noise
/// standard deviations per signal column (SI). Returns a dict of the results (the fields of
/// `vscpid.Identification`). Raises `ValueError` with the library's message (naming the file,
/// line, column, key or option) for bad input, `RuntimeError` when the model cannot be
/// simulated along any start.
#[pyfunction]
#[pyo3(signature = (scenario, data, validate, fit, bounds, start, starts, seed, input, noise, anchor_interval_s, columns, threads))]
#[allow(clippy::too_many_arguments)]
pub fn identify_records<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    data: Vec<Bound<'py, PyAny>>,
    validate: Vec<Bound<'py, PyAny>>,
    fit: Vec<String>,
    bounds: BTreeMap<String, (f64, f64)>,
    start: BTreeMap<String, f64>,
    starts: usize,
    seed: u64,
    input: &str,
    noise: BTreeMap<String, f64>,
    anchor_interval_s: f64,
    columns: Vec<String>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let (options, map) = options(
        fit,
        bounds,
        start,
        starts,
        seed,
        input,
        noise,
        anchor_interval_s,
        columns,
    )?;
    if options.fit.is_empty() {
        return Err(value_error(
            "fit = []: name the scenario keys to estimate, e.g. fit=[\"plant.twochamber.bulk_modulus_pa\"]",
        ));
    }
    if data.is_empty() {
        return Err(value_error(
            "data: no fit record (give a CSV path, a dict of columns, a DataFrame or a list of them)",
        ));
    }
    let threads = thread_count(threads)?;
    let fit_records = data
        .iter()
        .map(|r| record(r, &map))
        .collect::<PyResult<Vec<_>>>()?;
    let val_records = validate
        .iter()
        .map(|r| record(r, &map))
        .collect::<PyResult<Vec<_>>>()?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(runtime_error)?;
    let s = scenario.inner.clone();
    // Ctrl-C stops the fit within one model replay (KeyboardInterrupt).
    let id = crate::interrupt::run(py, |stop| {
        pool.install(|| {
            identify_with_cancel(&s, &fit_records, &val_records, &options, &|_| {}, stop)
        })
    })?
    .map_err(identify_error)?;
    result_dict(py, id)
}

/// Designs an excitation for `scenario`'s plant and simulates it (`vscpid excite`), with the
/// GIL released: returns a dict with `record` (column name -> numpy array, the values of
/// `record_csv` parsed back), `record_csv`, `reference_csv` (the `time_s,position_m` table the
/// closed-loop `scenario` reads as `reference_file`), `scenario`, `band_hz`,
/// `natural_frequency_hz`, `amplitude_m`, `hold_gain`, `max_excursion_m`. Raises `ValueError`
/// naming an option out of range.
#[pyfunction]
#[pyo3(signature = (scenario, kind, duration_s, amplitude, rate_hz, seed, noise_position_m, noise_pressure_pa, reference_file))]
#[allow(clippy::too_many_arguments)]
pub fn excite_record<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    kind: &str,
    duration_s: f64,
    amplitude: f64,
    rate_hz: f64,
    seed: u64,
    noise_position_m: f64,
    noise_pressure_pa: f64,
    reference_file: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = ExcitationKind::from_name(kind).ok_or_else(|| {
        value_error(format!(
            "kind = {kind:?}: one of {}",
            ExcitationKind::NAMES.join(", ")
        ))
    })?;
    let options = ExciteOptions {
        kind,
        duration_s,
        amplitude,
        rate_hz,
        seed,
        noise_position_m,
        noise_pressure_pa,
        ..ExciteOptions::default()
    };
    let s = &scenario.inner;
    let e = py
        .detach(|| excite(s, &options, reference_file))
        .map_err(identify_error)?;
    let d = PyDict::new(py);
    let r = &e.record;
    let record = PyDict::new(py);
    record.set_item("time_s", PyArray1::from_slice(py, &r.time_s))?;
    if let Some(v) = &r.spool_command_m {
        record.set_item("spool_command_m", PyArray1::from_slice(py, v))?;
    }
    if let Some(v) = &r.spool_m {
        record.set_item("spool_m", PyArray1::from_slice(py, v))?;
    }
    if let Some(v) = &r.load_force_n {
        record.set_item("load_force_n", PyArray1::from_slice(py, v))?;
    }
    for (s, v) in &r.outputs {
        record.set_item(s.column(), PyArray1::from_slice(py, v))?;
    }
    d.set_item("record", record)?;
    d.set_item("record_csv", &e.record_csv)?;
    d.set_item("reference_csv", &e.reference_csv)?;
    d.set_item("reference_file", reference_file)?;
    d.set_item(
        "scenario",
        Bound::new(py, PyScenario { inner: e.scenario })?,
    )?;
    d.set_item("band_hz", e.band_hz)?;
    d.set_item("natural_frequency_hz", e.natural_frequency_hz)?;
    d.set_item("amplitude_m", e.amplitude_m)?;
    d.set_item("hold_gain", e.hold_gain)?;
    d.set_item("max_excursion_m", e.max_excursion_m)?;
    Ok(d)
}
