//! # vscpid-sim
//!
//! The sampled-data simulator of vscpid: a discrete controller (from `vscpid-control`) in closed
//! loop with a continuous plant (from `vscpid-plant`), integrated by RK4 (`vscpid-ode`) under a
//! zero-order hold, with references, disturbances, sensing, parameter uncertainty, observers and
//! metrics, driven by TOML scenarios.
//!
//! * [`ClosedLoop::builder`]: any [`vscpid_plant::Plant`] with any control law, with defaults;
//! * [`Simulation`]: one closed loop advanced a controller sample at a time; [`runner::run`] is
//!   a loop over it;
//! * [`scenario`]: [`Scenario`], [`builtin`], [`PreparedScenario`] (validated and built once,
//!   run many times), [`ScenarioSimulation`], [`run_scenario`], [`convergence_study`];
//! * [`reference`](mod@reference), [`disturbance`], [`sensing`]: the signals;
//! * [`observer`], [`metrics`]: recording and evaluation, outside the numerics;
//! * [`outcome`]: the one classification of a run ([`RunOutcome`]) every front end uses;
//! * [`batch`]: many runs of one model in lockstep (structure of arrays) for studies, bit-equal
//!   to the runs one by one;
//! * [`simd`]: the instruction set the batches' lane kernels run on (AVX2 or the portable
//!   baseline), chosen once per process at run time, with the same results on every path.
//!
//! ```
//! use vscpid_sim::{builtin, run_all};
//!
//! // The paper's dynamic experiment (Figures 5-6): PID, VSPID and VSCPID on eq. (23)'s plant.
//! let summaries = run_all(&builtin("paper-dynamic")?)?;
//! let names: Vec<&str> = summaries.iter().map(|s| s.controller.as_str()).collect();
//! assert_eq!(names, ["PID", "VSPID", "VSCPID"]);
//! for s in &summaries {
//!     // 2 s at 10 kHz, both ends included, 4 RK4 steps per sample period.
//!     assert_eq!((s.stats.samples, s.stats.rk4_steps), (20_001, 80_000));
//! }
//! // VSCPID follows the 50 mm sinusoid to within a few millimetres.
//! assert!(summaries[2].metrics.max_abs_error_m < 5e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod batch;
mod check;
pub mod closed_loop;
pub mod continuous;
pub mod disturbance;
pub mod error;
mod gains;
pub mod metric_table;
pub mod metrics;
pub mod observer;
pub mod outcome;
pub mod reference;
pub mod run_config;
pub mod runner;
pub mod scenario;
pub mod sensing;
// The workspace's only `unsafe`: calls of the lane kernels compiled for a CPU's instructions,
// each after the run-time check that the CPU has them.
#[allow(unsafe_code)]
pub mod simd;
pub mod simulation;

pub use closed_loop::{ClosedLoop, ClosedLoopBuilder, LoopResult, NoController, NoPlant};
pub use continuous::{run_continuous, ContinuousConfig};
pub use disturbance::Disturbance;
pub use error::{ScenarioError, SimError};
pub use metrics::{MetricNeeds, Metrics, MetricsConfig};
pub use observer::{
    Column, ColumnRecorder, ColumnUnit, CsvWriter, MetricsObserver, Observer, Recorder,
    SampleRecord,
};
pub use outcome::{run_classified, ClassifiedRun, FailureReason, RunOutcome};
pub use reference::{Reference, ReferenceSample};
pub use run_config::{PlantPhase, RunConfig, RunStats};
pub use runner::{drive, run};
pub use scenario::{
    builtin, builtin_names, convergence_check, convergence_study, run_all, run_scenario,
    run_scenario_with_metrics, OutputUnit, PreparedScenario, RunSummary, Scenario, ScenarioLaw,
    ScenarioSimulation,
};
pub use sensing::Sensing;
pub use simulation::{LoopOptions, Simulation};
