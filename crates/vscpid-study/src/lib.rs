//! # vscpid-study
//!
//! Robustness studies for vscpid (see `docs/robustness.md`):
//!
//! * [`spec`]: the `[montecarlo]` section of a scenario file ([`MonteCarloSpec`]): distributions
//!   on the `ParameterScaling` factors and on a load step, validated with errors that name the
//!   key, the value and the allowed range;
//! * [`sampling`]: per-run samples that depend only on `(seed, run index)`;
//! * [`exec`]: chunked parallel execution on an own rayon pool, streaming rows in index order;
//! * [`runs`], [`manifest`], [`output`]: `runs.csv`, `study.toml`, shards and their merge, all
//!   written through [`vscpid_output`] (atomic files, the folder's manifest and lock);
//! * [`stats`], [`summary`], [`plot`]: mean, std, type-7 percentiles, worst case, pairwise win
//!   rates, Wilcoxon signed-rank tests and ECDF plots.
//!
//! The numerics never print: progress is reported through a callback.
//!
//! A short study of the built-in robustness scenario (the CLI's `vscpid montecarlo`):
//!
//! ```
//! use vscpid_study::sim::{parse_study_scenario, robustness_scenario_toml, SimEvaluator};
//! use vscpid_study::{run_study, RunOptions, Shard};
//!
//! // 0.05 s of the paper's dynamic experiment on the two-chamber model, 4 parameter draws.
//! let text = robustness_scenario_toml()?.replace("duration_s = 2.0", "duration_s = 0.05");
//! let study = parse_study_scenario(&text, "doc", None)?;
//! let evaluator = SimEvaluator::new(study.scenario.clone(), &study.montecarlo, 7)?;
//! let dir = std::env::temp_dir().join(format!("vscpid-study-doc-{}", std::process::id()));
//! let options = RunOptions { seed: 7, runs: 4, threads: 1, shard: Shard::WHOLE };
//! let summary = run_study(&dir, &study.canonical, &study.montecarlo, &evaluator, options, &|_| {})?;
//! assert_eq!(summary.runs, 4);
//! assert_eq!(summary.controllers, ["PID", "VSPID", "VSCPID"]);
//! // Every run of every controller either has a value or is counted as failed, never both.
//! for m in &summary.stats {
//!     assert_eq!(m.ok + m.failed, 4);
//!     assert!(m.ok == 0 || (m.mean.is_finite() && m.p05 <= m.p50 && m.p50 <= m.p95));
//! }
//! assert!(dir.join("runs.csv").is_file() && dir.join("study.toml").is_file());
//! // The folder went through vscpid's one writer: its manifest says the run completed.
//! assert!(vscpid_study::vscpid_output::Manifest::read(&dir)?.unwrap().complete);
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
pub mod exec;
pub mod manifest;
mod normal;
pub mod output;
pub mod plot;
pub mod robustness;
pub mod runs;
pub mod sampling;
pub mod sim;
pub mod spec;
pub mod stats;
pub mod summary;

pub use error::StudyError;
pub use exec::Evaluator;
pub use manifest::{Manifest, Shard};
pub use output::{merge, run_study, run_study_in, MergePlan, RunOptions};
pub use sampling::{Sample, Sampler};
pub use sim::{max_threads, THREADS_PER_CORE};
pub use spec::{split_scenario, Distribution, MonteCarloSpec};
pub use summary::Summary;
/// vscpid's one output writer, which every study folder goes through.
pub use vscpid_output;
pub use vscpid_plant::ScalingFactor;
