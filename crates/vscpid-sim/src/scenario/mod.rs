//! Scenario files (TOML), built-in scenarios, and the entry points the front ends use.
//!
//! * [`schema`]: the serde structs of a scenario file (`[sample]`, `[plant]`, `[[controllers]]`,
//!   …) with the checks of each section beside it; [`Scenario::validate`] checks a whole
//!   scenario;
//! * [`builtin`], [`builtin_names`]: the paper's experiments;
//! * [`Scenario::from_toml_file`], [`Scenario::from_toml_str`], [`Scenario::to_toml_string`]:
//!   reading (bounded to [`MAX_SCENARIO_FILE_BYTES`]) and writing;
//! * [`PreparedScenario`]: validated once, reference, plants and controllers built once, reused
//!   by every run; [`ScenarioSimulation`] steps one of its controllers sample by sample;
//! * [`run_scenario`], [`run_scenario_with_metrics`], [`run_all`]: one-call runs;
//! * [`convergence_study`]: the sample-rate study of `docs/scenarios.md`; [`convergence_check`]:
//!   the user's check of a scenario's step and rate (`vscpid analyze`).

mod build;
mod builtins;
mod convergence;
pub mod datasheet;
mod keys;
mod load;
mod plausibility;
mod prepared;
mod run;
pub mod schema;
mod summary;
mod validate;

pub use build::{BoxedLaw, ScenarioLaw, ScenarioPlants};
pub use builtins::{builtin, builtin_names};
pub use convergence::{convergence_check, convergence_study, ConvergenceDelta, ConvergenceRow};
pub use load::{toml_error_line, MAX_SCENARIO_FILE_BYTES, REQUIRED_FILE_KEYS};
pub use plausibility::plausibility_warnings;
pub use prepared::{PreparedScenario, ScenarioSimulation};
pub use run::{run_all, run_scenario, run_scenario_with_metrics};
pub use schema::{
    AntiWindupKind, ControllerSection, ControllerSpec, DerivativeKind, DesignModelSource,
    MetricsSection, OutputUnit, PidSpec, PlantModelKind, PlantSection, SampleMode, SampleSpec,
    Scenario, SmcSpec, SwitchingKind, VsSpec,
};
pub use summary::RunSummary;
pub use validate::file_stem;
