//! `vscpid.Scenario`: `vscpid_sim::Scenario` with its TOML and dict forms.

use std::path::PathBuf;

use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use vscpid_sim::Scenario;

use crate::errors::value_error;

/// A complete simulation scenario (the schema of `docs/scenarios.md`), validated.
///
/// Build one with `Scenario.builtin(name)`, `Scenario.from_toml(text)`,
/// `Scenario.from_file(path)` or `Scenario.from_dict(d)`; every constructor validates, and a bad
/// key or value raises `ValueError` naming the key path, the value and the allowed range (the
/// text the `vscpid` CLI prints). All quantities are SI, the unit in each key's name
/// (`duration_s`, `initial_position_m`, `plant.paper.supply_pressure_pa`, ...); controller
/// gains are in controller units (`u` in mm of spool by default, `[controller] output_unit`).
#[pyclass(name = "Scenario", module = "vscpid", frozen)]
#[derive(Clone)]
pub struct PyScenario {
    /// The library's scenario.
    pub inner: Scenario,
}

/// Parses and validates TOML text (the library's parser, so unknown keys and bad values give
/// its messages).
pub fn parse_toml(text: &str) -> PyResult<Scenario> {
    Scenario::from_toml_str(text).map_err(value_error)
}

/// The deepest nesting of dicts and lists a scenario dict may have: a scenario is four levels
/// deep (`plant.twochamber.valve_dynamics.kind`); the limit keeps a dict that contains itself,
/// or one nested thousands deep, from exhausting the converter's stack.
pub const MAX_DICT_DEPTH: usize = 32;

/// Refuses a value nested deeper than [`MAX_DICT_DEPTH`] (a dict containing itself is
/// infinitely deep), naming the key path where the limit was passed. Iterative: the check
/// itself cannot overflow the stack.
fn check_depth(d: &Bound<'_, PyAny>) -> PyResult<()> {
    use pyo3::types::{PyList as List, PyTuple as Tuple};
    let mut stack: Vec<(Bound<'_, PyAny>, usize, String)> = vec![(d.clone(), 0, String::new())];
    while let Some((v, depth, path)) = stack.pop() {
        let children: Vec<(Bound<'_, PyAny>, String)> = if let Ok(m) = v.cast::<PyDict>() {
            m.iter()
                .map(|(k, x)| {
                    let key = k.str().map(|s| s.to_string()).unwrap_or_default();
                    let p = if path.is_empty() {
                        key
                    } else {
                        format!("{path}.{key}")
                    };
                    (x, p)
                })
                .collect()
        } else if let Ok(l) = v.cast::<List>() {
            l.iter()
                .enumerate()
                .map(|(i, x)| (x, format!("{path}[{i}]")))
                .collect()
        } else if let Ok(t) = v.cast::<Tuple>() {
            t.iter()
                .enumerate()
                .map(|(i, x)| (x, format!("{path}[{i}]")))
                .collect()
        } else {
            continue;
        };
        if depth >= MAX_DICT_DEPTH && !children.is_empty() {
            return Err(value_error(format!(
                "the scenario dict is nested deeper than {MAX_DICT_DEPTH} levels at `{path}` \
                 (a scenario is 4 levels deep; does the dict contain itself?)"
            )));
        }
        stack.extend(children.into_iter().map(|(x, p)| (x, depth + 1, p)));
    }
    Ok(())
}

/// A Python value (dicts, lists, str, int, float, bool) as a TOML value, through serde; nested
/// at most [`MAX_DICT_DEPTH`] deep.
pub fn dict_to_value(d: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    check_depth(d)?;
    pythonize::depythonize(d).map_err(value_error)
}

/// A dict (or any mapping of TOML-compatible values) as TOML text.
pub fn dict_to_toml(d: &Bound<'_, PyAny>) -> PyResult<String> {
    toml::to_string(&dict_to_value(d)?).map_err(value_error)
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario: `"paper-static"` (Figures 3-4) or `"paper-dynamic"` (Figures 5-6).
    ///
    /// Raises `ValueError` for an unknown name (the message lists the known ones).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        Ok(Self {
            inner: vscpid_sim::builtin(name).map_err(value_error)?,
        })
    }

    /// The names `Scenario.builtin` accepts.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        vscpid_sim::builtin_names().to_vec()
    }

    /// Parses and validates scenario TOML text (a relative CSV reference path resolves against
    /// the working directory).
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: parse_toml(text)?,
        })
    }

    /// Reads, parses and validates a scenario file (a relative CSV reference path resolves
    /// against the file's folder).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Scenario::from_toml_file(&path).map_err(value_error)?,
        })
    }

    /// Builds and validates a scenario from a dict with the TOML file's structure (the form
    /// `to_dict` returns); missing keys take their defaults.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(Self {
            inner: parse_toml(&dict_to_toml(d)?)?,
        })
    }

    /// The complete TOML of this scenario (every key), which parses back to an equal scenario.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// The scenario as nested dicts and lists (every key, as in `to_toml`).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pythonize::pythonize(py, &self.inner).map_err(value_error)
    }

    /// Short identifier (`name`).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// Free text (`description`).
    #[getter]
    fn description(&self) -> &str {
        &self.inner.description
    }

    /// Run length (s).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s
    }

    /// Controller sample rate (Hz).
    #[getter]
    fn sample_rate_hz(&self) -> f64 {
        self.inner.sample.rate_hz
    }

    /// The display names of the `[[controllers]]`, in order (the keys of `vscpid.run`'s result).
    #[getter]
    fn controller_names(&self) -> Vec<String> {
        self.inner.controllers.iter().map(|c| c.name()).collect()
    }

    /// The reference trajectory at the times `times_s` (s): a dict of numpy arrays
    /// `position_m`, `velocity_m_s`, `acceleration_m_s2`, `jerk_m_s3` (the values the simulator
    /// feeds the controller at those instants).
    fn reference<'py>(
        &self,
        py: Python<'py>,
        times_s: PyArrayLike1<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let reference = self.inner.build_reference().map_err(value_error)?;
        let times = times_s.as_array();
        crate::errors::all_finite("times_s", times.iter())?;
        let samples: Vec<_> = times.iter().map(|&t| reference.sample(t)).collect();
        let d = PyDict::new(py);
        let col = |f: fn(&vscpid_sim::reference::ReferenceSample) -> f64| {
            PyArray1::from_vec(py, samples.iter().map(f).collect())
        };
        d.set_item("position_m", col(|s| s.position_m))?;
        d.set_item("velocity_m_s", col(|s| s.velocity_m_s))?;
        d.set_item("acceleration_m_s2", col(|s| s.acceleration_m_s2))?;
        d.set_item("jerk_m_s3", col(|s| s.jerk_m_s3))?;
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyScenario>()
            .is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, duration_s={}, controllers={:?})",
            self.inner.name,
            self.inner.duration_s,
            self.controller_names()
        )
    }

    /// Pickling (for process pools and clusters) goes through the TOML text.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyScenario>().getattr("from_toml")?;
        PyTuple::new(
            py,
            [
                ctor,
                PyTuple::new(py, [self.inner.to_toml_string()])?.into_any(),
            ],
        )
    }
}

/// A dict as TOML text (the form of a scenario file's tables).
#[pyfunction(name = "dict_to_toml")]
pub fn py_dict_to_toml(d: &Bound<'_, PyAny>) -> PyResult<String> {
    dict_to_toml(d)
}
