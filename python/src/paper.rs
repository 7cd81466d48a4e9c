//! The paper's experiments: `vscpid.reproduce` (the claims' verdicts) and `vscpid.stability`
//! (Theorem 1 for a scenario's VSCPID gains), over the `vscpid-paper` crate.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vscpid_output::{AtomicFile, Inputs};
use vscpid_paper::reproduce::{reproduce, reproduce_with, Options, EXPERIMENTS, MODELS};
use vscpid_paper::{theorem1, PaperError, Theorem1};
use vscpid_sim::CsvWriter;
use vscpid_stability::{ConditionResult, DirectionReport, OperatingPoint};

use crate::errors::{output_error, value_error};
use crate::run::metrics_dict;
use crate::scenario::PyScenario;

fn point<'py>(py: Python<'py>, p: &OperatingPoint) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("load_pressure_pa", p.load_pressure_pa)?;
    d.set_item("spool_m", p.spool_m)?;
    Ok(d)
}

fn condition<'py>(py: Python<'py>, c: &ConditionResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", c.name)?;
    d.set_item("lhs", c.lhs)?;
    d.set_item("rhs", c.rhs)?;
    d.set_item("margin", c.margin)?;
    d.set_item("relative_margin", c.relative_margin)?;
    d.set_item("holds", c.holds)?;
    d.set_item("worst_point", point(py, &c.worst_point)?)?;
    Ok(d)
}

fn direction<'py>(py: Python<'py>, r: &DirectionReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("holds", r.holds())?;
    let conditions = PyList::empty(py);
    for c in &r.conditions {
        conditions.append(condition(py, c)?)?;
    }
    d.set_item("conditions", conditions)?;
    d.set_item("h_min", r.h_min)?;
    d.set_item("worst_point", point(py, &r.worst_point)?)?;
    d.set_item("q_min", r.q_min)?;
    d.set_item("g_min", r.g_min)?;
    Ok(d)
}

fn theorem1_dict<'py>(py: Python<'py>, t: &Theorem1) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let g = &t.inputs.gains;
    let a = &t.inputs.bounds;
    let e = &t.inputs.envelope;
    d.set_item("controller", &t.controller)?;
    d.set_item("holds", t.report.holds())?;
    let gains = PyDict::new(py);
    gains.set_item("kp", g.kp)?;
    gains.set_item("kd", g.kd)?;
    gains.set_item("lambda1", g.lambda1)?;
    gains.set_item("lambda2", g.lambda2)?;
    gains.set_item("h", g.h)?;
    d.set_item("gains", gains)?;
    d.set_item("spool_m_per_unit", t.inputs.spool_m_per_unit)?;
    let alphas = PyDict::new(py);
    alphas.set_item("a1_m", a.a1_m)?;
    alphas.set_item("a2_m_per_s", a.a2_m_per_s)?;
    alphas.set_item("a3_m_per_s2", a.a3_m_per_s2)?;
    alphas.set_item("a4_m_per_s3", a.a4_m_per_s3)?;
    alphas.set_item("a5_m_per_s3", a.a5_m_per_s3)?;
    d.set_item("alphas", alphas)?;
    let envelope = PyDict::new(py);
    envelope.set_item("load_pressure_min_pa", e.load_pressure_min_pa)?;
    envelope.set_item("load_pressure_max_pa", e.load_pressure_max_pa)?;
    envelope.set_item("spool_max_m", e.spool_max_m)?;
    d.set_item("envelope", envelope)?;
    d.set_item("max_load_force_n", t.load_max.0)?;
    d.set_item("max_load_force_rate_n_per_s", t.load_max.1)?;
    d.set_item("extension", direction(py, &t.report.extension)?)?;
    d.set_item("retraction", direction(py, &t.report.retraction)?)?;
    d.set_item(
        "worst_relative_margins",
        t.worst_relative_margins().to_vec(),
    )?;
    d.set_item("text", t.to_text())?;
    Ok(d)
}

/// Theorem 1 (eq. (10)) for the first VSCPID controller of `scenario` (`vscpid stability`).
#[pyfunction]
pub fn stability<'py>(py: Python<'py>, scenario: &PyScenario) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.inner.clone();
    let t = py.detach(|| theorem1(&s)).map_err(value_error)?;
    theorem1_dict(py, &t)
}

/// The reproduction (`vscpid reproduce`'s 12 runs, classified and judged) as Python objects;
/// with `out_dir`, each run's per-sample CSV is written there as `{experiment}_{model}_{law}.csv`
/// through vscpid's one output writer (a non-empty folder it did not write is refused with
/// `FileExistsError`; its `.vscpid-manifest.toml` says `complete = true` once every CSV is
/// written).
#[pyfunction]
#[pyo3(signature = (out_dir = None, duration_s = None))]
pub fn reproduce_paper<'py>(
    py: Python<'py>,
    out_dir: Option<PathBuf>,
    duration_s: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = Options { duration_s };
    // Opened before the runs: a refused folder fails at once, with the writer's exception.
    let folder = match &out_dir {
        None => None,
        Some(dir) => {
            let inputs = Inputs::new().with(
                "duration_s",
                duration_s.map_or("default".to_string(), |d| d.to_string()),
            );
            Some(
                py.detach(|| vscpid_output::begin(dir, "python reproduce", inputs))
                    .map_err(|e| output_error(&e))?,
            )
        }
    };
    let r = py
        .detach(|| match &out_dir {
            None => reproduce(&opts),
            Some(dir) => reproduce_with(&opts, |p| {
                // Written under a temporary name, renamed when complete (the one output
                // writer: special files refused, no temporary left on an error).
                let path = dir.join(format!("{}.csv", p.key.stem()));
                let io = |e: String| PaperError::Invalid {
                    field: "out_dir",
                    value: format!("{}: {e}", path.display()),
                    allowed: "a writable folder",
                };
                let file = AtomicFile::create(&path).map_err(|e| io(e.to_string()))?;
                let mut csv = CsvWriter::new(file);
                let run = p.run(&mut [&mut csv])?;
                let file = csv.into_inner().map_err(|e| io(e.to_string()))?;
                file.commit().map_err(|e| io(e.to_string()))?;
                Ok((run, ()))
            })
            .map(|(r, _)| r),
        })
        .map_err(value_error)?;
    if let Some(folder) = folder {
        py.detach(|| folder.finish())
            .map_err(|e| output_error(&e))?;
    }
    let out = PyDict::new(py);
    let claims = PyDict::new(py);
    for (model, list) in MODELS.iter().zip(&r.claims) {
        let l = PyList::empty(py);
        for c in list {
            let d = PyDict::new(py);
            d.set_item("number", c.number)?;
            d.set_item("title", c.title)?;
            d.set_item("rule", c.rule)?;
            d.set_item("verdict", c.verdict.to_string())?;
            let checks = PyList::empty(py);
            for k in &c.checks {
                checks.append((k.description.as_str(), k.passed))?;
            }
            d.set_item("checks", checks)?;
            d.set_item("notes", c.notes.clone())?;
            l.append(d)?;
        }
        claims.set_item(model.id, l)?;
    }
    out.set_item("claims", claims)?;
    let runs = PyList::empty(py);
    for run in &r.runs {
        let d = PyDict::new(py);
        d.set_item("experiment", run.key.experiment().id)?;
        d.set_item("model", run.key.model().id)?;
        d.set_item("controller", run.key.law.label())?;
        d.set_item("status", run.status())?;
        d.set_item("metrics", metrics_dict(py, run.summary.as_ref())?)?;
        runs.append(d)?;
    }
    out.set_item("runs", runs)?;
    let t1 = PyDict::new(py);
    for (e, t) in EXPERIMENTS.iter().zip(&r.theorem1) {
        match t {
            Ok(t) => t1.set_item(e.id, theorem1_dict(py, t)?)?,
            Err(err) => t1.set_item(e.id, err.to_string())?,
        }
    }
    out.set_item("theorem1", t1)?;
    Ok(out)
}

/// The claim map (`vscpid claims`): the paper's six claims judged over many readings of what
/// the paper leaves open. Returns `(header, rows, summary)`: the columns and rows of
/// `claims.csv` (strings, as the CLI writes them) and `summary.md`'s text.
#[pyfunction]
#[pyo3(signature = (runs = 160, seed = 1, axes = None, search_passes = 2, duration_s = None))]
pub fn claim_map_table(
    py: Python<'_>,
    runs: usize,
    seed: u64,
    axes: Option<Vec<String>>,
    search_passes: usize,
    duration_s: Option<f64>,
) -> PyResult<(Vec<String>, Vec<Vec<String>>, String)> {
    use vscpid_paper::claim_map::{claim_map, Axis, ClaimMap, ClaimMapOptions};
    let axes = match axes {
        None => Axis::ALL.to_vec(),
        Some(names) => names
            .iter()
            .map(|n| Axis::from_name(n.trim()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(value_error)?,
    };
    let opts = ClaimMapOptions {
        runs,
        seed,
        axes,
        search_passes,
        duration_s,
    };
    let map = py
        .detach(|| claim_map(&opts, &|| {}))
        .map_err(value_error)?;
    let call = format!(
        "vscpid.claims(runs={runs}, seed={seed}, search_passes={search_passes}, duration_s={})",
        duration_s.map_or("None".to_string(), |d| d.to_string())
    );
    Ok((
        ClaimMap::csv_header(),
        map.csv_rows(),
        map.summary_markdown(&call),
    ))
}
