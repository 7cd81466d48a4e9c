//! The run entry points over a [`Scenario`]: each prepares the scenario
//! ([`PreparedScenario`]) and runs it. To run one scenario several times, prepare it once.

use super::prepared::PreparedScenario;
use super::schema::Scenario;
use super::summary::RunSummary;
use crate::error::SimError;
use crate::metrics::MetricNeeds;
use crate::observer::Observer;

/// Runs controller `controller_index` of `scenario` on its true plant (scaled by
/// `[uncertainty]`), feeding `observers`; the metrics are always computed.
///
/// ```
/// use vscpid_sim::{builtin, run_scenario};
///
/// let scenario = builtin("paper-static")?;
/// let vscpid = run_scenario(&scenario, 2, &mut [])?;
/// assert_eq!(vscpid.controller, "VSCPID");
/// assert_eq!(vscpid.stats.samples, 20_001); // 2 s at 10 kHz, both ends included
/// assert!(vscpid.metrics.rmse_m.is_finite());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`SimError::NoSuchController`], [`SimError::Scenario`] for an invalid scenario,
/// [`SimError::NonFinite`] when the plant blows up.
pub fn run_scenario(
    scenario: &Scenario,
    controller_index: usize,
    observers: &mut [&mut dyn Observer],
) -> Result<RunSummary, SimError> {
    run_scenario_with_metrics(scenario, controller_index, MetricNeeds::ALL, observers)
}

/// [`run_scenario`] computing only the optional metric groups in `needs` (the core metrics
/// always; see [`MetricNeeds`]): the simulation is the same, the metrics that are computed are
/// bit-identical to [`run_scenario`]'s, the others are `NaN` / `None`.
///
/// # Errors
/// As [`run_scenario`].
pub fn run_scenario_with_metrics(
    scenario: &Scenario,
    controller_index: usize,
    needs: MetricNeeds,
    observers: &mut [&mut dyn Observer],
) -> Result<RunSummary, SimError> {
    if controller_index >= scenario.controllers.len() {
        return Err(SimError::NoSuchController {
            index: controller_index,
            count: scenario.controllers.len(),
        });
    }
    PreparedScenario::new(scenario)?.run(controller_index, needs, observers)
}

/// Runs every controller of `scenario` and returns their summaries (in order).
///
/// # Errors
/// The first run's error.
pub fn run_all(scenario: &Scenario) -> Result<Vec<RunSummary>, SimError> {
    if scenario.controllers.is_empty() {
        return Ok(Vec::new());
    }
    PreparedScenario::new(scenario)?.run_all()
}
