//! Error conversion: the library's errors become Python exceptions with the library's own text.

use pyo3::exceptions::{PyFileExistsError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::{PyErr, PyResult};

/// A `ValueError` with `e`'s text (for invalid input: the text names the key path, the value
/// and the allowed range, as the CLI prints it).
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// `x` if it is finite, else a `ValueError` naming the argument `name` and its value (every
/// float a Python entry takes goes through this or through the library's own range check, so
/// a NaN or an infinity is an error, not a NaN result).
pub fn finite(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(value_error(format!(
            "`{name}` = {x}: must be a finite number"
        )))
    }
}

/// Every element of `xs` finite, else a `ValueError` naming `name[i]` and its value.
pub fn all_finite<'a>(name: &str, xs: impl IntoIterator<Item = &'a f64>) -> PyResult<()> {
    for (i, x) in xs.into_iter().enumerate() {
        if !x.is_finite() {
            return Err(value_error(format!(
                "`{name}[{i}]` = {x}: must be a finite number"
            )));
        }
    }
    Ok(())
}

/// The exception for an output writer's error, with its text: `FileExistsError` for a
/// non-empty folder vscpid did not write or a folder another writer holds, `OSError` for the
/// others (a special file under an output name, an unwritable folder, ...).
pub fn output_error(e: &vscpid_output::OutputError) -> PyErr {
    use vscpid_output::OutputError as E;
    match e {
        E::ForeignFolder { .. } | E::Busy { .. } => PyFileExistsError::new_err(e.to_string()),
        _ => PyOSError::new_err(e.to_string()),
    }
}

/// A study's error: the output writer's as [`output_error`], the others as [`value_error`].
pub fn study_error(e: vscpid_study::StudyError) -> PyErr {
    match &e {
        vscpid_study::StudyError::Output(o) => output_error(o),
        _ => value_error(e),
    }
}

/// A `RuntimeError` with `e`'s text (for failures that are not the caller's input).
pub fn runtime_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}
