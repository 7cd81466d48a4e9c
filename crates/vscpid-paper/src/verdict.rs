//! What the claims compare: the three laws ([`Law`]), the metrics of one run in the verdicts'
//! view ([`RunMetrics`], [`RunResult`]), the runs of one experiment ([`ExperimentRuns`]), and
//! what a claim gives back ([`ClaimOutcome`], [`Check`], [`Verdict`]).
//!
//! Conventions, applied by [`better`]:
//! * a run that failed ([`RunResult::Failed`], classified by `vscpid_sim::outcome`) loses every
//!   comparison it is in;
//! * a metric that was never reached (e.g. a settling time for a run that never settles) is
//!   `+inf` and loses against any finite value; `NaN` (undefined) never wins;
//! * error-like metrics are compared by absolute value.

use std::fmt;

use vscpid_output::suggest::short_num;
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::{Metrics, RunOutcome};

/// The controllers compared by the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Law {
    /// Traditional PID, gains (24).
    Pid,
    /// Variable structure PID, eq. (26).
    Vspid,
    /// Variable structure compensation PID, eq. (8).
    Vscpid,
}

impl Law {
    /// All three, in the paper's order.
    pub const ALL: [Law; 3] = [Law::Pid, Law::Vspid, Law::Vscpid];

    /// The lower-case identifier used in file names and scenarios.
    pub fn id(self) -> &'static str {
        match self {
            Law::Pid => "pid",
            Law::Vspid => "vspid",
            Law::Vscpid => "vscpid",
        }
    }

    /// The display name.
    pub fn label(self) -> &'static str {
        match self {
            Law::Pid => "PID",
            Law::Vspid => "VSPID",
            Law::Vscpid => "VSCPID",
        }
    }

    /// The paper law a scenario's controller implements, if any.
    pub fn of(spec: &ControllerSpec) -> Option<Law> {
        match spec {
            ControllerSpec::Pid(_) => Some(Law::Pid),
            ControllerSpec::Vspid(_) => Some(Law::Vspid),
            ControllerSpec::Vscpid(_) => Some(Law::Vscpid),
            _ => None,
        }
    }
}

/// The subset of a run's metrics the verdicts use (SI units: m, s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunMetrics {
    /// Root-mean-square tracking error (m).
    pub rmse_m: f64,
    /// 2 % settling time (s); `+inf` when never settled.
    pub settling_time_s: f64,
    /// Steady-state error (m), signed.
    pub steady_state_error_m: f64,
    /// Peak |e| after the disturbance step (m).
    pub disturbance_peak_error_m: f64,
    /// Time from the disturbance step until |e| is back in band (s); `+inf` when never.
    pub disturbance_recovery_time_s: f64,
    /// Phase lag of the position behind a sinusoidal reference (deg; compared by |·|).
    pub phase_lag: f64,
    /// Error roughness near motion reversals (m/s: total variation of e per second).
    pub reversal_roughness: f64,
    /// max |e| while extending (m).
    pub max_abs_error_extension_m: f64,
    /// max |e| while retracting (m).
    pub max_abs_error_retraction_m: f64,
}

impl RunMetrics {
    /// `max/min` of the extension and retraction max|e|; 1 means symmetric tracking.
    pub fn extension_retraction_ratio(&self) -> f64 {
        let a = self.max_abs_error_extension_m.abs();
        let b = self.max_abs_error_retraction_m.abs();
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        if lo > 0.0 {
            hi / lo
        } else if hi > 0.0 {
            f64::INFINITY
        } else {
            1.0
        }
    }
}

impl RunMetrics {
    /// The verdicts' view of the simulator's metrics: never settled / never recovered is
    /// `+inf`, undefined (no load event, no sinusoid, no reversal) is `NaN`.
    pub fn from_metrics(m: &Metrics) -> Self {
        let has_event = m.disturbance_peak_error_m.is_some();
        Self {
            rmse_m: m.rmse_m,
            settling_time_s: m.settling_time_s.unwrap_or(f64::INFINITY),
            steady_state_error_m: m.steady_state_error_m,
            disturbance_peak_error_m: m.disturbance_peak_error_m.unwrap_or(f64::NAN),
            disturbance_recovery_time_s: match m.recovery_time_s {
                Some(t) => t,
                None if has_event => f64::INFINITY,
                None => f64::NAN,
            },
            phase_lag: m.phase_lag_deg.unwrap_or(f64::NAN),
            reversal_roughness: m.reversal_roughness_m_per_s.unwrap_or(f64::NAN),
            max_abs_error_extension_m: m.max_abs_error_extension_m,
            max_abs_error_retraction_m: m.max_abs_error_retraction_m,
        }
    }
}

/// One run as the claims see it.
#[derive(Clone, Debug, PartialEq)]
pub enum RunResult {
    /// The run completed; its metrics.
    Ok(RunMetrics),
    /// The run failed; why (the outcome's detail).
    Failed(String),
}

impl RunResult {
    /// From a classified run: completed with a summary → its metrics, else failed.
    pub fn from_run(outcome: &RunOutcome, metrics: Option<&Metrics>) -> Self {
        match (outcome, metrics) {
            (RunOutcome::Completed, Some(m)) => RunResult::Ok(RunMetrics::from_metrics(m)),
            (RunOutcome::Failed { detail, .. }, _) => RunResult::Failed(detail.clone()),
            (RunOutcome::Completed, None) => RunResult::Failed("no result".into()),
        }
    }

    pub(crate) fn metrics(&self) -> Option<&RunMetrics> {
        match self {
            RunResult::Ok(m) => Some(m),
            RunResult::Failed(_) => None,
        }
    }
}

/// The three runs of one experiment on one model.
#[derive(Clone, Debug, PartialEq)]
pub struct ExperimentRuns {
    /// PID run.
    pub pid: RunResult,
    /// VSPID run.
    pub vspid: RunResult,
    /// VSCPID run.
    pub vscpid: RunResult,
    /// Height of the reference step (m), final minus initial reference (signed), for claim 2's
    /// 1 % threshold and its wrong-way check (static only).
    pub setpoint_height_m: f64,
}

impl ExperimentRuns {
    /// The run of `law`.
    pub fn get(&self, law: Law) -> &RunResult {
        match law {
            Law::Pid => &self.pid,
            Law::Vspid => &self.vspid,
            Law::Vscpid => &self.vscpid,
        }
    }
}

/// A verdict on one claim.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Every check passes.
    Holds,
    /// Some, not all, checks pass.
    Partly,
    /// No check passes.
    DoesNotHold,
}

impl Verdict {
    /// From the number of passed checks out of `total`.
    pub fn from_counts(passed: usize, total: usize) -> Self {
        if total > 0 && passed == total {
            Verdict::Holds
        } else if passed > 0 {
            Verdict::Partly
        } else {
            Verdict::DoesNotHold
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "holds",
            Verdict::Partly => "partly",
            Verdict::DoesNotHold => "does not hold",
        })
    }
}

/// One comparison with the numbers that decide it.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// E.g. `static disturbance peak |e|: VSPID 0.12 mm < PID 0.80 mm`.
    pub description: String,
    /// Whether it passed.
    pub passed: bool,
}

/// The verdict on one claim for one model.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimOutcome {
    /// 1..=6.
    pub number: u8,
    /// Short title.
    pub title: &'static str,
    /// The rule, as printed in the report.
    pub rule: &'static str,
    /// The verdict.
    pub verdict: Verdict,
    /// The comparisons.
    pub checks: Vec<Check>,
    /// Notes, e.g. which runs failed.
    pub notes: Vec<String>,
}

/// How a metric is shown in a check's description.
#[derive(Clone, Copy)]
pub(crate) enum Unit {
    /// Metres shown as millimetres.
    Mm,
    /// Seconds.
    S,
    /// Metres per second shown as mm/s.
    MmPerS,
    /// Degrees.
    Deg,
    /// Plain number.
    Plain,
}

/// A value of a check sentence: 4 significant digits and the unit
/// ([`vscpid_output::suggest::short_num`]), `∞` for a time never reached (with its unit),
/// "(failed run)" for a run that diverged or faulted, "(undefined)" for a metric without a
/// value.
pub(crate) fn show(v: Option<f64>, unit: Unit) -> String {
    let (scale, suffix) = match unit {
        Unit::Mm => (1e3, " mm"),
        Unit::S => (1.0, " s"),
        Unit::MmPerS => (1e3, " mm/s"),
        Unit::Deg => (1.0, " deg"),
        Unit::Plain => (1.0, ""),
    };
    match v {
        None => "(failed run)".to_string(),
        Some(x) if x.is_nan() => "(undefined)".to_string(),
        Some(x) if x.is_infinite() => {
            format!("{}∞{suffix}", if x < 0.0 { "−" } else { "" })
        }
        Some(x) => format!("{}{suffix}", short_num(x * scale)),
    }
}

/// `true` when `a * factor < b`: `a` wins. `None` is a failed run (loses everything); a non-finite
/// value never wins and loses against any finite one.
pub fn better(a: Option<f64>, b: Option<f64>, factor: f64) -> bool {
    match (a, b) {
        (None, _) => false,
        (Some(_), None) => true,
        (Some(a), Some(b)) => {
            if !a.is_finite() {
                false
            } else if !b.is_finite() {
                true
            } else {
                a * factor < b
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_metrics_map_missing_values() {
        let m = Metrics {
            settling_time_s: None,
            disturbance_peak_error_m: Some(1e-3),
            recovery_time_s: None,
            ..Metrics::default()
        };
        let r = RunMetrics::from_metrics(&m);
        assert!(r.settling_time_s.is_infinite());
        assert!(r.disturbance_recovery_time_s.is_infinite());
        assert!(r.phase_lag.is_nan());
        let m = Metrics::default();
        assert!(RunMetrics::from_metrics(&m)
            .disturbance_recovery_time_s
            .is_nan());
    }

    #[test]
    fn a_failed_or_missing_run_is_failed_for_the_claims() {
        let m = Metrics::default();
        assert!(matches!(
            RunResult::from_run(&RunOutcome::Completed, Some(&m)),
            RunResult::Ok(_)
        ));
        let failed = RunOutcome::Failed {
            reason: vscpid_sim::FailureReason::LeftPositionBound,
            at_time_s: Some(0.4),
            detail: "diverged: far".into(),
        };
        // A failed run's metrics exist but never reach a claim.
        assert_eq!(
            RunResult::from_run(&failed, Some(&m)),
            RunResult::Failed("diverged: far".into())
        );
        assert_eq!(
            RunResult::from_run(&RunOutcome::Completed, None),
            RunResult::Failed("no result".into())
        );
        assert_eq!(
            Law::of(&vscpid_sim::builtin("paper-static").unwrap().controllers[2]),
            Some(Law::Vscpid)
        );
    }
}
