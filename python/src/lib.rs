//! Python bindings of vscpid (the `vscpid._vscpid` extension module of the `vscpid` package).
//!
//! Every function here calls one library function of the vscpid crates; the Python package
//! (`python/vscpid/`) adds only the optional pandas / matplotlib conveniences.

mod analyze;
mod control;
mod errors;
mod identify;
mod interrupt;
mod paper;
mod plant;
mod run;
mod scenario;
mod simd;
mod study;
mod tune;

use pyo3::prelude::*;

/// The native part of the `vscpid` package (use `vscpid`, not this module).
#[pymodule]
fn _vscpid(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_function(wrap_pyfunction!(scenario::py_dict_to_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_scenario, m)?)?;
    m.add_class::<control::PyControlOutput>()?;
    m.add_class::<control::PyPid>()?;
    m.add_class::<control::PyVspid>()?;
    m.add_class::<control::PyVscpid>()?;
    m.add_class::<control::PySmc>()?;
    m.add_class::<plant::PyPaperModel>()?;
    m.add_class::<plant::PyTwoChamberModel>()?;
    m.add_function(wrap_pyfunction!(study::robustness_study_toml, m)?)?;
    m.add_function(wrap_pyfunction!(study::montecarlo_into, m)?)?;
    m.add_function(wrap_pyfunction!(study::read_scenario_file, m)?)?;
    m.add_function(wrap_pyfunction!(study::merge, m)?)?;
    m.add_function(wrap_pyfunction!(paper::stability, m)?)?;
    m.add_function(wrap_pyfunction!(paper::reproduce_paper, m)?)?;
    m.add_function(wrap_pyfunction!(paper::claim_map_table, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify_records, m)?)?;
    m.add_function(wrap_pyfunction!(identify::excite_record, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune_controller, m)?)?;
    m.add_function(wrap_pyfunction!(analyze::analyze_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simd::simd_info, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
