//! The per-run metric table: the columns every `metrics.csv` carries after its key columns and
//! `status` ([`METRIC_COLUMNS`], SI units in the names), and the cells of one run
//! ([`metric_cells`]).
//!
//! ```
//! use vscpid_sim::metric_table::{metric_cells, METRIC_COLUMNS};
//! let mut s = vscpid_sim::builtin("paper-static").unwrap();
//! s.duration_s = 0.05;
//! let run = vscpid_sim::run_scenario(&s, 0, &mut []).unwrap();
//! let cells = metric_cells(Some(&run));
//! assert_eq!(cells.len(), METRIC_COLUMNS.len());
//! assert_eq!(cells[0], run.metrics.samples.to_string());
//! // A run without a summary (it stopped early) has empty cells.
//! assert!(metric_cells(None).iter().all(String::is_empty));
//! ```

use crate::scenario::RunSummary;

/// Columns of `metrics.csv` after the key columns and `status` (SI units in the names).
pub const METRIC_COLUMNS: [&str; 25] = [
    "samples",
    "rmse_m",
    "max_abs_error_m",
    "iae_m_s",
    "ise_m2_s",
    "itae_m_s2",
    "settling_time_s",
    "overshoot_percent",
    "steady_state_error_m",
    "effort_u2_s",
    "effort_abs_u_s",
    "chattering_u_per_s",
    "zero_crossings_per_s",
    "max_abs_error_extension_m",
    "max_abs_error_retraction_m",
    "disturbance_peak_error_m",
    "recovery_time_s",
    "phase_lag_deg",
    "reversal_roughness_m_per_s",
    "spool_at_stop_fraction",
    "spool_command_at_stop_fraction",
    "control_at_limit_fraction",
    "controller_faults",
    "control_at_limit_samples",
    "max_abs_spool_command_m",
];

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// The cells of [`METRIC_COLUMNS`] for a run, numbers in Rust's shortest round-trip form: empty
/// for a run without a summary (it stopped early) and for metrics that are undefined or never
/// reached.
pub fn metric_cells(summary: Option<&RunSummary>) -> Vec<String> {
    let Some(s) = summary else {
        return vec![String::new(); METRIC_COLUMNS.len()];
    };
    let m = &s.metrics;
    vec![
        m.samples.to_string(),
        m.rmse_m.to_string(),
        m.max_abs_error_m.to_string(),
        m.iae_m_s.to_string(),
        m.ise_m2_s.to_string(),
        m.itae_m_s2.to_string(),
        opt(m.settling_time_s),
        opt(m.overshoot_percent),
        m.steady_state_error_m.to_string(),
        m.effort_u2_s.to_string(),
        m.effort_abs_u_s.to_string(),
        m.chattering_u_per_s.to_string(),
        m.zero_crossings_per_s.to_string(),
        m.max_abs_error_extension_m.to_string(),
        m.max_abs_error_retraction_m.to_string(),
        opt(m.disturbance_peak_error_m),
        opt(m.recovery_time_s),
        opt(m.phase_lag_deg),
        opt(m.reversal_roughness_m_per_s),
        opt(m.spool_at_stop_fraction),
        opt(m.spool_command_at_stop_fraction),
        m.control_at_limit_fraction.to_string(),
        s.stats.controller_faults.to_string(),
        s.stats.control_at_limit_samples.to_string(),
        s.stats.max_abs_spool_command_m.to_string(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_follow_the_columns() {
        let mut s = RunSummary {
            scenario: "s".into(),
            controller: "c".into(),
            plant: "p",
            metrics: Default::default(),
            stats: Default::default(),
        };
        s.metrics.rmse_m = 0.1 + 0.2;
        s.metrics.settling_time_s = None;
        s.metrics.phase_lag_deg = Some(-3.5);
        s.stats.controller_faults = 7;
        let cells = metric_cells(Some(&s));
        let at = |name: &str| &cells[METRIC_COLUMNS.iter().position(|c| *c == name).unwrap()];
        assert_eq!(at("rmse_m"), "0.30000000000000004");
        assert_eq!(at("settling_time_s"), "");
        assert_eq!(at("phase_lag_deg"), "-3.5");
        assert_eq!(at("controller_faults"), "7");
        let mut names = METRIC_COLUMNS.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRIC_COLUMNS.len());
    }
}
