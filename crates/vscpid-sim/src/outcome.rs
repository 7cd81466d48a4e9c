//! One classification of a run: [`RunOutcome`] (completed, or failed with a
//! [`FailureReason`], the time it was first seen and a readable detail).
//!
//! A run has *failed* when
//! * the plant state became non-finite, or the integrator refused the interval (the runner stops:
//!   [`SimError::NonFinite`], [`SimError::Ode`]);
//! * the controller reported a fault at some sample (it then output its safe value,
//!   `RunStats::controller_faults > 0`);
//! * the piston left the model's position bound ([`PositionBound`]): `|y| > 1.05 × stroke_m/2`
//!   on the two-chamber model (its end stops are penalty springs a piston presses slightly into),
//!   `|y| > [plant.paper] divergence_bound_m` on the paper model, which has no stroke (the bound
//!   is the oil column of (23)'s chamber volumes, see `docs/model.md`). A NaN position counts as
//!   outside.
//!
//! The run still goes to its end when it leaves the bound or faults (its metrics exist, and a
//! per-run table may show them), but a failed run never enters a comparison, mean, percentile or
//! win count as a number. Every front end (`vscpid run`, `reproduce`, `montecarlo`, `tune`, the
//! Python package, the FMUs) classifies through [`run_classified`] (or [`OutcomeObserver`] and
//! [`classify`] when it drives the runner itself).
//!
//! ```
//! use vscpid_sim::outcome::{run_classified, FailureReason, RunOutcome};
//! use vscpid_sim::{builtin, MetricNeeds};
//!
//! let s = builtin("paper-dynamic").unwrap();
//! // PID completes; VSPID with the paper's gains runs away on the paper model.
//! let pid = run_classified(&s, 0, MetricNeeds::CORE, &mut []).unwrap();
//! assert_eq!(pid.outcome, RunOutcome::Completed);
//! let vspid = run_classified(&s, 1, MetricNeeds::CORE, &mut []).unwrap();
//! assert!(vspid.outcome.is_failed());
//! ```

use std::fmt;

use crate::observer::{Observer, SampleRecord};
use crate::scenario::{PlantModelKind, PreparedScenario, RunSummary, Scenario};
use crate::{MetricNeeds, SimError};

/// Tolerance on the two-chamber model's half stroke before a run counts as having left the
/// cylinder.
pub const STROKE_TOLERANCE: f64 = 1.05;

/// Why a run failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FailureReason {
    /// A plant state became NaN or infinite (the run stopped).
    NonFiniteState,
    /// The integrator refused the interval or its configuration (the run stopped).
    IntegratorError,
    /// The controller reported a fault (non-finite input or invalid `dt`) at some sample.
    ControllerFault,
    /// `|y|` exceeded the model's [`PositionBound`].
    LeftPositionBound,
}

impl FailureReason {
    /// Every reason, in the order of [`FailureReason::id`]'s table.
    pub const ALL: [FailureReason; 4] = [
        FailureReason::NonFiniteState,
        FailureReason::IntegratorError,
        FailureReason::ControllerFault,
        FailureReason::LeftPositionBound,
    ];

    /// The identifier used in files (`runs.csv`, `summary.csv`).
    pub fn id(self) -> &'static str {
        match self {
            FailureReason::NonFiniteState => "non_finite_state",
            FailureReason::IntegratorError => "integrator_error",
            FailureReason::ControllerFault => "controller_fault",
            FailureReason::LeftPositionBound => "left_position_bound",
        }
    }

    /// The reason with identifier `id`.
    pub fn from_id(id: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|r| r.id() == id)
    }
}

impl fmt::Display for FailureReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.id())
    }
}

/// How one run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum RunOutcome {
    /// The run reached its end, finite, inside its position bound, without a controller fault.
    Completed,
    /// The run failed.
    Failed {
        /// Why.
        reason: FailureReason,
        /// When the failure was first seen (s): the substep end for a non-finite state, the first
        /// sample outside the bound or with a fault; `None` when the integrator gives no time.
        at_time_s: Option<f64>,
        /// A readable sentence, e.g. `diverged: |y| reached 2.5e16 m, …`.
        detail: String,
    },
}

impl RunOutcome {
    /// The exit rule of `vscpid run`, `reproduce` and `montecarlo`: a set of runs fails as a
    /// whole (the command exits non-zero, after writing its outputs) when it has runs and every
    /// one of them failed; one completed run makes it succeed, its failed runs reported beside.
    pub fn all_failed<'a>(outcomes: impl IntoIterator<Item = &'a RunOutcome>) -> bool {
        let mut any = false;
        for o in outcomes {
            if !o.is_failed() {
                return false;
            }
            any = true;
        }
        any
    }

    /// Whether the run failed.
    pub fn is_failed(&self) -> bool {
        matches!(self, RunOutcome::Failed { .. })
    }

    /// The reason of a failed run.
    pub fn reason(&self) -> Option<FailureReason> {
        match self {
            RunOutcome::Completed => None,
            RunOutcome::Failed { reason, .. } => Some(*reason),
        }
    }

    /// The detail of a failed run.
    pub fn detail(&self) -> Option<&str> {
        match self {
            RunOutcome::Completed => None,
            RunOutcome::Failed { detail, .. } => Some(detail),
        }
    }

    /// The `status` column of `metrics.csv` (and `status` of a Python run): `ok`, or
    /// `failed: {detail}`.
    ///
    /// ```
    /// use vscpid_sim::outcome::{FailureReason, RunOutcome};
    /// assert_eq!(RunOutcome::Completed.status(), "ok");
    /// let failed = RunOutcome::Failed {
    ///     reason: FailureReason::LeftPositionBound,
    ///     at_time_s: Some(0.3),
    ///     detail: "|y| = 0.2 m beyond the bound".into(),
    /// };
    /// assert_eq!(failed.status(), "failed: |y| = 0.2 m beyond the bound");
    /// ```
    pub fn status(&self) -> String {
        match self.detail() {
            None => "ok".into(),
            Some(why) => format!("failed: {why}"),
        }
    }

    /// One line for files: `"{reason}: {detail}"` (e.g. `runs.csv`'s error column); parse it back
    /// with [`parse_reason`].
    pub fn to_record(&self) -> String {
        match self {
            RunOutcome::Completed => String::new(),
            RunOutcome::Failed { reason, detail, .. } => {
                format!("{reason}: {}", detail.replace(['\n', '\r'], " "))
            }
        }
    }
}

/// The reason of a line written by [`RunOutcome::to_record`] (`None` for any other text).
pub fn parse_reason(record: &str) -> Option<FailureReason> {
    record
        .split_once(": ")
        .and_then(|(id, _)| FailureReason::from_id(id))
}

/// The largest `|y|` (m) a run of a model may reach, and where the number comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionBound {
    /// The bound on `|y|` (m, from `y = 0`).
    pub limit_m: f64,
    /// Which model the bound is for.
    pub model: PlantModelKind,
    /// The model's half stroke (two-chamber) or `divergence_bound_m` (paper), m.
    pub stated_m: f64,
}

impl PositionBound {
    /// The bound of `scenario`'s plant model: `1.05 × stroke_m/2` (`[plant.twochamber]`), or
    /// `divergence_bound_m` (`[plant.paper]`).
    pub fn of(scenario: &Scenario) -> Self {
        match scenario.plant.model {
            PlantModelKind::Twochamber => {
                let half = 0.5 * scenario.plant.twochamber.stroke_m;
                Self {
                    limit_m: STROKE_TOLERANCE * half,
                    model: PlantModelKind::Twochamber,
                    stated_m: half,
                }
            }
            PlantModelKind::Paper => {
                let b = scenario.plant.paper_spec().divergence_bound_m;
                Self {
                    limit_m: b,
                    model: PlantModelKind::Paper,
                    stated_m: b,
                }
            }
        }
    }

    /// Whether `|y| = abs_position_m` is outside (NaN is).
    pub fn exceeded_by(&self, abs_position_m: f64) -> bool {
        abs_position_m.is_nan() || abs_position_m > self.limit_m
    }

    /// The detail of a run that reached `peak_m`, first outside the bound at `first_s`.
    fn detail(&self, peak_m: f64, first_s: Option<f64>) -> String {
        let when = first_s.map_or(String::new(), |t| {
            format!(
                " (first beyond {} m at t = {} s)",
                fmt_num(self.limit_m),
                fmt_num(t)
            )
        });
        let what = match self.model {
            PlantModelKind::Twochamber => format!(
                "diverged: |y| reached {} m, outside the cylinder (stroke/2 = {} m)",
                fmt_num(peak_m),
                fmt_num(self.stated_m)
            ),
            PlantModelKind::Paper => format!(
                "diverged: |y| reached {} m, beyond the paper model's bound \
                 ([plant.paper] divergence_bound_m = {} m)",
                fmt_num(peak_m),
                fmt_num(self.stated_m)
            ),
        };
        what + &when
    }
}

/// What [`classify`] needs from the samples of a run: the peak `|y|` (NaN counts as infinite),
/// the first sample outside the bound, the first controller fault. Cheap: a few comparisons per
/// sample.
#[derive(Clone, Debug)]
pub struct OutcomeObserver {
    bound: PositionBound,
    /// The largest `|y|` over every sample (m; `+inf` once a NaN was seen).
    pub peak_abs_position_m: f64,
    /// Time of the first sample outside the bound (s).
    pub first_outside_s: Option<f64>,
    /// Time of the first sample with a controller fault (s).
    pub first_fault_s: Option<f64>,
}

impl OutcomeObserver {
    /// An observer for runs of `scenario`.
    pub fn new(scenario: &Scenario) -> Self {
        Self::with_bound(PositionBound::of(scenario))
    }

    /// An observer with an explicit bound (a user's own plant).
    pub fn with_bound(bound: PositionBound) -> Self {
        Self {
            bound,
            peak_abs_position_m: 0.0,
            first_outside_s: None,
            first_fault_s: None,
        }
    }

    /// The bound this observer checks.
    pub fn bound(&self) -> PositionBound {
        self.bound
    }

    /// What it reads of one sample: its instant, the true position, the controller's fault.
    #[inline]
    fn observe(&mut self, time_s: f64, position_m: f64, fault: vscpid_control::Fault) {
        let y = position_m.abs();
        self.peak_abs_position_m = if y.is_nan() {
            f64::INFINITY
        } else {
            self.peak_abs_position_m.max(y)
        };
        if self.first_outside_s.is_none() && self.bound.exceeded_by(y) {
            self.first_outside_s = Some(time_s);
        }
        if self.first_fault_s.is_none() && fault != vscpid_control::Fault::None {
            self.first_fault_s = Some(time_s);
        }
    }
}

impl Observer for OutcomeObserver {
    #[inline]
    fn on_sample(&mut self, s: &SampleRecord) {
        self.observe(s.time_s, s.plant.position_m, s.control.fault);
    }
}

/// A classified run: its outcome, and its summary when the run reached its end (also for a run
/// that failed by leaving its bound or by a controller fault).
#[derive(Clone, Debug, PartialEq)]
pub struct ClassifiedRun {
    /// The classification.
    pub outcome: RunOutcome,
    /// The metrics and counters of a run that reached its end.
    pub summary: Option<RunSummary>,
}

/// Classifies a run from the runner's result and what `watch` saw. A non-finite state or an
/// integrator error is a failed run; a controller fault takes precedence over leaving the bound
/// (it comes first in a run that faults because its state ran away).
///
/// # Errors
/// Errors that are not a property of the run (an invalid scenario or configuration, no such
/// controller) are returned unchanged.
pub fn classify(
    result: Result<RunSummary, SimError>,
    watch: &OutcomeObserver,
) -> Result<ClassifiedRun, SimError> {
    match result {
        Ok(summary) => {
            let outcome = if summary.stats.controller_faults > 0 {
                RunOutcome::Failed {
                    reason: FailureReason::ControllerFault,
                    at_time_s: watch.first_fault_s,
                    detail: format!(
                        "the controller faulted at {} samples",
                        summary.stats.controller_faults
                    ),
                }
            } else if watch.bound.exceeded_by(watch.peak_abs_position_m) {
                RunOutcome::Failed {
                    reason: FailureReason::LeftPositionBound,
                    at_time_s: watch.first_outside_s,
                    detail: watch
                        .bound
                        .detail(watch.peak_abs_position_m, watch.first_outside_s),
                }
            } else {
                RunOutcome::Completed
            };
            Ok(ClassifiedRun {
                outcome,
                summary: Some(summary),
            })
        }
        Err(e @ SimError::NonFinite { time_s, .. }) => Ok(ClassifiedRun {
            outcome: RunOutcome::Failed {
                reason: FailureReason::NonFiniteState,
                at_time_s: Some(time_s),
                detail: format!("diverged: {e}"),
            },
            summary: None,
        }),
        Err(e @ SimError::Ode(_)) => Ok(ClassifiedRun {
            outcome: RunOutcome::Failed {
                reason: FailureReason::IntegratorError,
                at_time_s: None,
                detail: format!("diverged: {e}"),
            },
            summary: None,
        }),
        Err(e) => Err(e),
    }
}

/// Runs controller `controller_index` of `scenario` (as
/// [`crate::run_scenario_with_metrics`]) with an [`OutcomeObserver`] beside `observers`, and classifies
/// it. To run several controllers of one scenario, prepare it once and use
/// [`PreparedScenario::run_classified`].
///
/// # Errors
/// As [`classify`].
pub fn run_classified(
    scenario: &Scenario,
    controller_index: usize,
    needs: MetricNeeds,
    observers: &mut [&mut dyn Observer],
) -> Result<ClassifiedRun, SimError> {
    if controller_index >= scenario.controllers.len() {
        return Err(SimError::NoSuchController {
            index: controller_index,
            count: scenario.controllers.len(),
        });
    }
    PreparedScenario::new(scenario)?.run_classified(controller_index, needs, observers)
}

impl PreparedScenario {
    /// [`PreparedScenario::run`] with an [`OutcomeObserver`] beside `observers`, classified.
    ///
    /// # Errors
    /// As [`classify`].
    pub fn run_classified(
        &self,
        index: usize,
        needs: MetricNeeds,
        observers: &mut [&mut dyn Observer],
    ) -> Result<ClassifiedRun, SimError> {
        let mut watch = OutcomeObserver::new(self.scenario());
        let result = {
            let mut all: Vec<&mut dyn Observer> = Vec::with_capacity(observers.len() + 1);
            all.push(&mut watch);
            for o in observers.iter_mut() {
                all.push(&mut **o);
            }
            self.run(index, needs, &mut all)
        };
        classify(result, &watch)
    }
}

/// A number for messages and tables: 4 decimals in `[1e-3, 1e5)`, scientific outside, `0` for
/// zero, `NaN`, `inf`.
pub fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.into()
    } else if (1e-3..1e5).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin;

    fn watch_with_peak(s: &Scenario, peak: f64) -> OutcomeObserver {
        let mut w = OutcomeObserver::new(s);
        w.peak_abs_position_m = peak;
        w
    }

    fn summary() -> RunSummary {
        RunSummary {
            scenario: "x".into(),
            controller: "c".into(),
            plant: "p",
            metrics: Default::default(),
            stats: Default::default(),
        }
    }

    #[test]
    fn the_bound_is_the_stroke_or_the_paper_models_own() {
        let mut s = builtin("paper-static").unwrap();
        s.plant.model = PlantModelKind::Twochamber;
        let b = PositionBound::of(&s);
        // stroke 0.18 m: |y| up to 1.05 × 0.09 m is inside.
        assert_eq!(b.stated_m, 0.09);
        assert!(!b.exceeded_by(0.09) && !b.exceeded_by(0.0945));
        assert!(b.exceeded_by(0.0946) && b.exceeded_by(f64::INFINITY) && b.exceeded_by(f64::NAN));
        s.plant.model = PlantModelKind::Paper;
        let b = PositionBound::of(&s);
        assert_eq!((b.limit_m, b.stated_m), (0.1, 0.1));
        // The paper model's bound does not follow the two-chamber stroke.
        s.plant.twochamber.stroke_m = 0.02;
        assert_eq!(PositionBound::of(&s).limit_m, 0.1);
        s.plant.paper_mut().divergence_bound_m = 0.5;
        assert_eq!(PositionBound::of(&s).limit_m, 0.5);
    }

    #[test]
    fn classification_of_each_case() {
        let mut s = builtin("paper-static").unwrap();
        s.plant.model = PlantModelKind::Twochamber;
        let ok = classify(Ok(summary()), &watch_with_peak(&s, 0.05)).unwrap();
        assert_eq!(ok.outcome, RunOutcome::Completed);
        assert!(ok.summary.is_some());
        let out = classify(Ok(summary()), &watch_with_peak(&s, 1e6)).unwrap();
        assert_eq!(out.outcome.reason(), Some(FailureReason::LeftPositionBound));
        assert_eq!(
            out.outcome.detail().unwrap(),
            "diverged: |y| reached 1.000e6 m, outside the cylinder (stroke/2 = 0.0900 m)"
        );
        let mut w = watch_with_peak(&s, 1e6);
        w.first_outside_s = Some(1.9944);
        let out = classify(Ok(summary()), &w).unwrap();
        assert_eq!(
            out.outcome.detail().unwrap(),
            "diverged: |y| reached 1.000e6 m, outside the cylinder (stroke/2 = 0.0900 m) \
             (first beyond 0.0945 m at t = 1.9944 s)"
        );
        let mut faulted = summary();
        faulted.stats.controller_faults = 3;
        let f = classify(Ok(faulted), &watch_with_peak(&s, 1e3)).unwrap();
        assert_eq!(f.outcome.reason(), Some(FailureReason::ControllerFault));
        assert!(f.outcome.detail().unwrap().contains("3 samples"));
        let nf = classify(
            Err(SimError::NonFinite {
                plant: "p",
                state: "y",
                time_s: 0.25,
            }),
            &watch_with_peak(&s, 0.0),
        )
        .unwrap();
        assert_eq!(nf.outcome.reason(), Some(FailureReason::NonFiniteState));
        assert!(nf.summary.is_none());
        match &nf.outcome {
            RunOutcome::Failed { at_time_s, .. } => assert_eq!(*at_time_s, Some(0.25)),
            RunOutcome::Completed => unreachable!(),
        }
        // Not a property of the run: an error.
        let e = classify(
            Err(SimError::NoSuchController { index: 9, count: 3 }),
            &watch_with_peak(&s, 0.0),
        );
        assert!(matches!(e, Err(SimError::NoSuchController { .. })));
    }

    #[test]
    fn records_round_trip_their_reason() {
        for r in FailureReason::ALL {
            let o = RunOutcome::Failed {
                reason: r,
                at_time_s: None,
                detail: "a\nb: c".into(),
            };
            let line = o.to_record();
            assert!(!line.contains('\n'));
            assert_eq!(parse_reason(&line), Some(r));
            assert_eq!(FailureReason::from_id(r.id()), Some(r));
        }
        assert_eq!(parse_reason("metric phase_lag is undefined"), None);
        assert_eq!(RunOutcome::Completed.to_record(), "");
    }

    #[test]
    fn the_observer_times_the_first_excursion_and_fault() {
        let s = builtin("paper-static").unwrap(); // paper model, bound 0.1 m
        let mut w = OutcomeObserver::new(&s);
        let mut rec = SampleRecord {
            step: 0,
            time_s: 0.0,
            reference: Default::default(),
            plant: Default::default(),
            measured: Default::default(),
            control: vscpid_control::ControlOutput::safe(vscpid_control::Fault::None),
            spool_command_m: 0.0,
            load_force_n: 0.0,
        };
        for (k, y) in [0.01, 0.2, 0.05, f64::NAN, 0.0].into_iter().enumerate() {
            rec.step = k as u64;
            rec.time_s = k as f64 * 0.1;
            rec.plant.position_m = -y;
            if k == 2 {
                rec.control.fault = vscpid_control::Fault::NonFiniteInput;
            } else {
                rec.control.fault = vscpid_control::Fault::None;
            }
            w.on_sample(&rec);
        }
        assert_eq!(w.first_outside_s, Some(0.1));
        assert_eq!(w.first_fault_s, Some(0.2));
        assert_eq!(w.peak_abs_position_m, f64::INFINITY);
    }

    #[test]
    fn numbers_for_messages() {
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(0.09), "0.0900");
        assert_eq!(fmt_num(2.5e16), "2.500e16");
        assert_eq!(fmt_num(f64::NAN), "NaN");
        assert_eq!(fmt_num(f64::NEG_INFINITY), "-inf");
    }
}
