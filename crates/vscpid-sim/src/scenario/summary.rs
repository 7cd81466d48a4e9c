//! What one run of a scenario's controller returns.

use crate::metrics::Metrics;
use crate::run_config::RunStats;

/// The result of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Controller display name.
    pub controller: String,
    /// Plant name.
    pub plant: &'static str,
    /// Metrics.
    pub metrics: Metrics,
    /// Counters.
    pub stats: RunStats,
}
