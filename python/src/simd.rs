//! The instruction set of the lockstep batches behind `vscpid.montecarlo` (`vscpid_sim::simd`).

use pyo3::prelude::*;
use vscpid_sim::simd::{requested_path, simd_path as process_path, SimdPath};

use crate::errors::value_error;

/// The path this process's lockstep batches run on (`"avx2"` or `"portable"`), its vector
/// instructions and its lanes per batch; the paths this CPU can run. `VSCPID_SIMD`
/// (`portable`, `avx2`, `native`) forces one; a value that names no path, or a path this CPU
/// lacks, raises `ValueError`.
#[pyfunction]
pub fn simd_info() -> PyResult<(String, String, usize, Vec<String>)> {
    requested_path().map_err(value_error)?;
    let path = process_path();
    let available = SimdPath::ALL
        .into_iter()
        .filter(|p| p.available())
        .map(|p| p.name().to_string())
        .collect();
    Ok((
        path.name().to_string(),
        path.instructions().to_string(),
        path.lanes(),
        available,
    ))
}
