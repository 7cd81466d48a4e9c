//! Linear analysis: `vscpid.analyze` (`vscpid_tune::analyze`, what `vscpid analyze` runs).

use pyo3::prelude::*;
use pyo3::types::PyDict;
use vscpid_tune::analysis::{LoopAnalysis, StrokePoint};
use vscpid_tune::linear::LinearMargins;
use vscpid_tune::{analyze, AnalysisOptions};

use crate::errors::value_error;
use crate::scenario::PyScenario;

fn stroke_point<'py>(py: Python<'py>, p: &StrokePoint) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("position_m", p.position_m)?;
    d.set_item("natural_frequency_rad_s", p.natural_frequency_rad_s)?;
    d.set_item("damping_ratio", p.damping_ratio)?;
    d.set_item("formula_rad_s", p.formula_rad_s)?;
    Ok(d)
}

fn margins<'py>(py: Python<'py>, m: &LinearMargins) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("crossover_rad_s", m.crossover_rad_s)?;
    d.set_item("phase_margin_deg", m.phase_margin_deg)?;
    d.set_item("phase_crossover_rad_s", m.phase_crossover_rad_s)?;
    d.set_item("gain_margin_db", m.gain_margin_db)?;
    Ok(d)
}

fn loop_dict<'py>(py: Python<'py>, l: &LoopAnalysis) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("controller", &l.controller)?;
    d.set_item("index", l.index)?;
    d.set_item("kp", l.kp)?;
    d.set_item("extension", margins(py, &l.margins[0])?)?;
    d.set_item("retraction", margins(py, &l.margins[1])?)?;
    d.set_item("worse", margins(py, &l.worse())?)?;
    d.set_item(
        "closed_loop_bandwidth_rad_s",
        l.closed_loop_bandwidth_rad_s.to_vec(),
    )?;
    for (name, ol) in ["open_loop_extension", "open_loop_retraction"]
        .iter()
        .zip(&l.open_loop)
    {
        d.set_item(*name, ol.iter().map(|c| (c.re, c.im)).collect::<Vec<_>>())?;
    }
    match l.kp_range {
        Some(r) => {
            let x = PyDict::new(py);
            x.set_item("lowest", r.lowest)?;
            x.set_item("highest", r.highest)?;
            x.set_item("lowest_at_scan_edge", r.lowest_at_scan_edge)?;
            x.set_item("highest_at_scan_edge", r.highest_at_scan_edge)?;
            x.set_item("contiguous", r.contiguous)?;
            d.set_item("kp_range", x)?;
        }
        None => d.set_item("kp_range", py.None())?,
    }
    Ok(d)
}

/// The linear analysis of `scenario`, as `vscpid analyze` computes it, with the GIL released.
/// Returns a dict (see `vscpid.analyze`); bad options raise `ValueError` with the library's
/// message naming the option, its value and what is allowed.
#[pyfunction]
#[pyo3(signature = (scenario, position_m, spool_opening_m, stroke_points, gain_margin_db, phase_margin_deg, convergence))]
#[allow(clippy::too_many_arguments)]
pub fn analyze_scenario<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    position_m: f64,
    spool_opening_m: f64,
    stroke_points: usize,
    gain_margin_db: f64,
    phase_margin_deg: f64,
    convergence: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.inner.clone();
    let options = AnalysisOptions {
        position_m,
        spool_opening_m,
        stroke_points,
        gain_margin_db,
        phase_margin_deg,
        convergence,
    };
    // The analysis runs for seconds (its convergence check reruns the scenario twice); Ctrl-C
    // is raised when it returns.
    let a = crate::interrupt::run(py, |_| analyze(&s, &options))?.map_err(value_error)?;
    let d = PyDict::new(py);
    d.set_item("scenario", &a.scenario)?;
    d.set_item("plant", a.plant)?;
    d.set_item("operating_point", stroke_point(py, &a.operating_point)?)?;
    d.set_item(
        "stroke",
        a.stroke
            .iter()
            .map(|p| stroke_point(py, p))
            .collect::<PyResult<Vec<_>>>()?,
    )?;
    d.set_item("lowest", stroke_point(py, &a.lowest)?)?;
    match &a.valve {
        Some(v) => {
            let list = v
                .iter()
                .zip(["extension", "retraction"])
                .map(|(c, dir)| {
                    let x = PyDict::new(py);
                    x.set_item("direction", dir)?;
                    x.set_item("cap_pressure_pa", c.cap_pressure_pa)?;
                    x.set_item("kq_m2_per_s", c.flow_gain_m2_per_s)?;
                    x.set_item("kc_m3_per_s_pa", c.flow_pressure_m3_per_s_pa)?;
                    x.set_item("velocity_gain_per_s", c.velocity_gain_per_s)?;
                    Ok(x)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("valve", list)?;
        }
        None => d.set_item("valve", py.None())?,
    }
    d.set_item("leakage_m3_per_s_pa", a.leakage_m3_per_s_pa)?;
    d.set_item("frequencies_rad_s", &a.frequencies_rad_s)?;
    for (name, p) in ["plant_extension", "plant_retraction"]
        .iter()
        .zip(&a.plant_response)
    {
        d.set_item(*name, p.iter().map(|c| (c.re, c.im)).collect::<Vec<_>>())?;
    }
    d.set_item(
        "loops",
        a.loops
            .iter()
            .map(|l| loop_dict(py, l))
            .collect::<PyResult<Vec<_>>>()?,
    )?;
    d.set_item("without_linear_part", &a.without_linear_part)?;
    d.set_item("p_only", loop_dict(py, &a.p_only)?)?;
    let sr = PyDict::new(py);
    sr.set_item("suggested_hz", a.sample_rate.suggested_hz)?;
    sr.set_item("from_crossover_hz", a.sample_rate.from_crossover_hz)?;
    sr.set_item("from_hydraulic_hz", a.sample_rate.from_hydraulic_hz)?;
    sr.set_item("scenario_hz", a.sample_rate.scenario_hz)?;
    d.set_item("sample_rate", sr)?;
    match &a.convergence {
        Some(rows) => {
            let list = rows
                .iter()
                .map(|r| {
                    let x = PyDict::new(py);
                    x.set_item("controller", &r.controller)?;
                    x.set_item("rmse_m", r.rmse_m)?;
                    x.set_item(
                        "step_halved_max_abs_position_m",
                        r.step_halved.max_abs_position_m,
                    )?;
                    x.set_item("step_halved_rmse_change_m", r.step_halved.rmse_change_m)?;
                    x.set_item(
                        "rate_doubled_max_abs_position_m",
                        r.rate_doubled.max_abs_position_m,
                    )?;
                    x.set_item("rate_doubled_rmse_change_m", r.rate_doubled.rmse_change_m)?;
                    Ok(x)
                })
                .collect::<PyResult<Vec<_>>>()?;
            d.set_item("convergence", list)?;
        }
        None => d.set_item("convergence", py.None())?,
    }
    Ok(d)
}
