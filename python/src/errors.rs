//! Error conversion: the library's errors become Python exceptions with the library's own text.

use pyo3::exceptions::{PyFileExistsError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

/// A `ValueError` with `e`'s text (for invalid input: the text names the key path, the value
/// and the allowed range, as the CLI prints it).
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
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
