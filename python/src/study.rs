//! Studies: the paired Monte Carlo study (`vscpid montecarlo`) and the merge of its shards.

use std::path::PathBuf;

use pyo3::prelude::*;
use vscpid_study::sim::{parse_study_scenario, robustness_scenario_toml, SimEvaluator};
use vscpid_study::{run_study, Shard};

use crate::errors::{study_error, value_error};

/// The text of a study scenario file, read as every vscpid input is (a regular file of at most
/// 1 MiB: a fifo or `/dev/zero` is refused at once); `ValueError` naming the file otherwise.
#[pyfunction]
pub fn read_scenario_file(path: PathBuf) -> PyResult<String> {
    vscpid_output::input::read_text(&path, vscpid_output::input::Limit::TEXT, "scenario file")
        .map_err(value_error)
}

/// The text of the built-in `robustness` study scenario (the CLI's `vscpid montecarlo
/// robustness`): `paper-dynamic` on the two-chamber model with its `[montecarlo]` section.
#[pyfunction]
pub fn robustness_study_toml() -> PyResult<String> {
    robustness_scenario_toml().map_err(value_error)
}

/// Runs (a shard of) the Monte Carlo study whose scenario file text is `text` into `out_dir`
/// (`runs.csv`, `summary.csv`, `pairwise.csv`, `summary.md`, `ecdf-*.svg`, `scenario.toml`,
/// `study.toml`), exactly as `vscpid montecarlo` does, with the GIL released. `what` names the
/// text in error messages, `base_dir` resolves a relative CSV reference. `runs` and `seed`
/// default to the `[montecarlo]` section's (`seed` then to 1); `shard` is `"K/N"`. Returns the
/// run indices `(first, end)` of the shard. The folder goes through vscpid's one output writer:
/// a non-empty folder it did not write is refused (`FileExistsError`), as is a folder another
/// writer holds; its `.vscpid-manifest.toml` says `complete = true` once the study succeeded.
#[pyfunction]
#[pyo3(signature = (text, what, base_dir, out_dir, runs = None, seed = None, threads = 0, shard = None))]
#[allow(clippy::too_many_arguments)]
pub fn montecarlo_into(
    py: Python<'_>,
    text: &str,
    what: &str,
    base_dir: Option<PathBuf>,
    out_dir: PathBuf,
    runs: Option<u64>,
    seed: Option<u64>,
    threads: usize,
    shard: Option<&str>,
) -> PyResult<(u64, u64)> {
    let shard = match shard {
        None => Shard::WHOLE,
        Some(s) => Shard::parse(s).map_err(value_error)?,
    };
    let study = parse_study_scenario(text, what, base_dir.as_deref()).map_err(value_error)?;
    let options = study
        .run_options(runs, seed, threads, shard)
        .map_err(value_error)?;
    // Ctrl-C stops the study within one group of runs (KeyboardInterrupt; the folder's
    // manifest stays `complete = false` and no temporary is left).
    crate::interrupt::run(py, |stop| {
        let ev = SimEvaluator::new(study.scenario.clone(), &study.montecarlo, options.seed)?;
        let ev = crate::interrupt::StopEvaluator {
            inner: &ev,
            flag: stop,
        };
        run_study(
            &out_dir,
            &study.canonical,
            &study.montecarlo,
            &ev,
            options,
            &|_| {},
        )
        .map(|_| shard.range(options.runs))
    })?
    .map_err(study_error)
}

/// Merges the shard folders `dirs` of one study into `out_dir` (`vscpid merge`): the result
/// equals the unsharded study's folder file for file. Every shard must be complete (its
/// `.vscpid-manifest.toml` says so); `out_dir` follows the output writer's rules, as in
/// `montecarlo_into`.
#[pyfunction]
pub fn merge(py: Python<'_>, dirs: Vec<PathBuf>, out_dir: PathBuf) -> PyResult<()> {
    py.detach(|| vscpid_study::merge(&dirs, &out_dir))
        .map(|_| ())
        .map_err(study_error)
}
