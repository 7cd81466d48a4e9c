//! Tuning: `vscpid.tune` (`vscpid_tune::tune`, what `vscpid tune` runs).

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vscpid_study::sim::MetricKind;
use vscpid_tune::constraints::NAMES;
use vscpid_tune::plants::IdentifiedParameter;
use vscpid_tune::{
    tune_with_cancel, Aggregate, Enforce, Evaluation, Limits, PlantSpread, TuneError, TuneOptions,
};

use crate::errors::{runtime_error, value_error};
use crate::scenario::PyScenario;

fn tune_error(e: TuneError) -> PyErr {
    value_error(e)
}

fn evaluation<'py>(py: Python<'py>, e: &Evaluation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("values", &e.values)?;
    d.set_item("objective", e.objective)?;
    d.set_item("feasible", e.feasible)?;
    d.set_item("violation", e.violation)?;
    d.set_item("plants", e.plants)?;
    d.set_item("all_met_fraction", e.all_met_fraction)?;
    d.set_item(
        "roughness_limit_strokes_per_s",
        e.roughness_limit_strokes_per_s,
    )?;
    d.set_item("mean_roughness_m_per_s", e.mean_roughness_m_per_s)?;
    let c = PyDict::new(py);
    for ((n, p), m) in NAMES.iter().zip(e.pass_fraction).zip(e.worst_margin) {
        let x = PyDict::new(py);
        x.set_item("pass_fraction", p)?;
        x.set_item("worst_margin", m)?;
        c.set_item(*n, x)?;
    }
    d.set_item("constraints", c)?;
    match e.linear {
        Some(l) => {
            let x = PyDict::new(py);
            x.set_item("crossover_rad_s", l.crossover_rad_s)?;
            x.set_item("gain_margin_db", l.gain_margin_db)?;
            x.set_item("phase_margin_deg", l.phase_margin_deg)?;
            d.set_item("linear", x)?;
        }
        None => d.set_item("linear", py.None())?,
    }
    Ok(d)
}

/// Tunes the keys `keys` of one controller of `scenario`, as `vscpid tune` does, with the GIL
/// released: over the plants of `study` (a study file's path, its `[montecarlo]` tables the
/// spread), of `identified` (`(key, estimate, std_error)` triples, e.g. from
/// `vscpid.identify`), of `fit_csv` (an identification's `fit.csv`), or the nominal plant.
/// `limits` holds the constraints' limits by name; `ignore` the constraints not enforced.
/// Returns a dict of the results (the fields of `vscpid.TuneResult`). Bad input, and a
/// constraint no candidate can meet, raise `ValueError` with the library's message.
#[pyfunction]
#[pyo3(signature = (scenario, keys, controller, bounds, metric, aggregate, plants, margin_plants, out_of_sample, seed, evaluations, study, identified, fit_csv, limits, ignore, required_fraction, pareto_levels, threads))]
#[allow(clippy::too_many_arguments)]
pub fn tune_controller<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    keys: Vec<String>,
    controller: Option<String>,
    bounds: BTreeMap<String, (f64, f64)>,
    metric: &str,
    aggregate: &str,
    plants: usize,
    margin_plants: usize,
    out_of_sample: usize,
    seed: u64,
    evaluations: usize,
    study: Option<PathBuf>,
    identified: Vec<(String, f64, f64)>,
    fit_csv: Option<PathBuf>,
    limits: BTreeMap<String, f64>,
    ignore: Vec<String>,
    required_fraction: f64,
    pareto_levels: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let given = [study.is_some(), !identified.is_empty(), fit_csv.is_some()];
    if given.iter().filter(|g| **g).count() > 1 {
        return Err(value_error(
            "study, identified and fit_csv each give a plant spread: use one",
        ));
    }
    let mut base = scenario.inner.clone();
    let spread = if let Some(path) = study {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| value_error(format!("study {}: {e}", path.display())))?;
        let parsed = vscpid_study::sim::parse_study_scenario(
            &text,
            &path.display().to_string(),
            path.parent(),
        )
        .map_err(value_error)?;
        base = parsed.scenario;
        PlantSpread::Study(Box::new(parsed.montecarlo))
    } else if !identified.is_empty() {
        PlantSpread::Identified(
            identified
                .into_iter()
                .map(|(key, estimate, std_error)| IdentifiedParameter {
                    key,
                    estimate,
                    std_error,
                })
                .collect(),
        )
    } else if let Some(path) = fit_csv {
        PlantSpread::from_fit_csv(&path).map_err(tune_error)?
    } else {
        PlantSpread::Nominal
    };
    let mut l = Limits::default();
    for (k, v) in &limits {
        match k.as_str() {
            "spool_at_stop" => l.spool_at_stop_fraction = *v,
            "roughness" => l.roughness_strokes_per_s = *v,
            "pressure_margin" => l.pressure_floor_margin = *v,
            "max_pressure" => l.max_pressure_fraction = *v,
            "min_margin" => l.theorem1_margin = *v,
            "gain_margin" => l.gain_margin_db = *v,
            "phase_margin" => l.phase_margin_deg = *v,
            other => {
                return Err(value_error(format!(
                    "limits: unknown limit {other:?}; one of spool_at_stop, roughness, pressure_margin, max_pressure, min_margin, gain_margin, phase_margin"
                )))
            }
        }
    }
    let mut enforce = Enforce::ALL;
    for name in &ignore {
        match name.as_str() {
            "spool" => enforce.spool = false,
            "roughness" => enforce.roughness = false,
            "pressures" => enforce.pressures = false,
            "stroke" => enforce.stroke = false,
            "theorem1" => enforce.theorem1 = false,
            "margins" => enforce.margins = false,
            "all" => enforce = Enforce::NONE,
            other => {
                return Err(value_error(format!(
                    "ignore: {other:?} is not a constraint; one of spool, roughness, pressures, stroke, theorem1, margins, all"
                )))
            }
        }
    }
    l.enforce = enforce;
    let options = TuneOptions {
        controller,
        keys,
        bounds,
        metric: MetricKind::parse(metric, "metric").map_err(value_error)?,
        aggregate: Aggregate::from_name(aggregate).ok_or_else(|| {
            value_error(format!(
                "aggregate = {aggregate:?}: \"mean\", \"p90\" or \"worst\""
            ))
        })?,
        plants,
        margin_plants,
        out_of_sample,
        seed,
        evaluations,
        limits: l,
        required_fraction,
        pareto_levels,
    };
    let threads = crate::identify::thread_count(threads)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(runtime_error)?;
    // Ctrl-C stops the tuning within one plant run (KeyboardInterrupt).
    let r = crate::interrupt::run(py, |stop| {
        pool.install(|| {
            tune_with_cancel(
                &base,
                &spread,
                &options,
                Some(&vscpid_paper::theorem1_margins),
                &|_| {},
                stop,
            )
        })
    })?
    .map_err(tune_error)?;
    let d = PyDict::new(py);
    d.set_item("controller", &r.keys.controller_name)?;
    d.set_item(
        "keys",
        r.keys
            .params
            .iter()
            .map(|p| p.key.as_str())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "bounds",
        r.keys
            .params
            .iter()
            .map(|p| (p.lower, p.upper))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("metric", r.metric.name())?;
    d.set_item("aggregate", r.aggregate.name())?;
    d.set_item("start", evaluation(py, &r.start)?)?;
    d.set_item("tuned", evaluation(py, &r.best)?)?;
    d.set_item(
        "start_out_of_sample",
        evaluation(py, &r.start_out_of_sample)?,
    )?;
    d.set_item(
        "tuned_out_of_sample",
        evaluation(py, &r.best_out_of_sample)?,
    )?;
    d.set_item("binding", r.best.binding(&r.limits.enforce))?;
    let history = PyList::empty(py);
    for e in &r.history {
        history.append(evaluation(py, e)?)?;
    }
    d.set_item("history", history)?;
    d.set_item("pareto", &r.pareto)?;
    d.set_item(
        "scenario",
        Bound::new(py, PyScenario { inner: r.scenario })?,
    )?;
    Ok(d)
}
