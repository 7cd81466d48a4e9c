//! The per-sample part of a lockstep batch in lane form, for the common case of a study: every
//! lane's law has a lane form and the lanes' runs share their metrics' configuration but for
//! the load event ([`MetricLanes`]).
//!
//! [`LoopLanes`] holds what [`crate::simulation::LoopCore`] and the observers change from one
//! sample to the next (the counters of [`RunStats`], the held spool command, the outcome watch,
//! the metrics), one array per field, and updates every lane at once with the operations of
//! `LoopCore::advance`, `OutcomeObserver::observe` and
//! [`crate::metrics::MetricsAccumulator::push`] in the same order: each lane's counters, outcome
//! and metrics are the bits of its scalar run, which the batch tests check. With ideal sensing in
//! every lane, the controller's signals are written from the lanes' kinematics directly
//! ([`LoopLanes::ideal_signals`]: what [`crate::sensing::Sensing::measure`] copies); other
//! sensing goes through each lane's `LoopCore`.

use vscpid_control::lanes::{OutputLanes, SignalLanes};
use vscpid_control::Fault;

use crate::metrics::{MetricLanes, MetricsAccumulator, MetricsConfig};
use crate::outcome::{OutcomeObserver, PositionBound};
use crate::reference::ReferenceSample;
use crate::runner::{RunConfig, RunStats};

/// `L` loops' counters, held spool commands, outcome watches and metrics (see the module
/// docs). A lane that failed goes on with meaningless values that are never read.
pub(super) struct LoopLanes<const L: usize> {
    spool_m_per_unit: f64,
    /// Samples taken, RK4 steps, the last sample's instant: the same in every lane alive.
    samples: u64,
    rk4_steps: u64,
    final_time_s: f64,
    controller_faults: [u64; L],
    control_at_limit_samples: [u64; L],
    max_abs_spool_command_m: [f64; L],
    held_spool_m: [f64; L],
    bound_m: [f64; L],
    peak_abs_position_m: [f64; L],
    /// The first instants outside the bound and of a fault, NaN for none yet (so that the lanes
    /// update with selects; sample instants are never NaN).
    first_outside_s: [f64; L],
    first_fault_s: [f64; L],
    metrics: MetricLanes<L>,
}

impl<const L: usize> LoopLanes<L> {
    /// Loops of `config` (every lane's) whose outcomes are judged against `bounds` and whose
    /// metrics `metrics` computes.
    pub(super) fn new(
        config: &RunConfig,
        bounds: &[PositionBound],
        metrics: MetricLanes<L>,
    ) -> Self {
        Self {
            spool_m_per_unit: config.output_unit.spool_m_per_unit(),
            samples: 0,
            rk4_steps: 0,
            final_time_s: 0.0,
            controller_faults: [0; L],
            control_at_limit_samples: [0; L],
            max_abs_spool_command_m: [0.0; L],
            held_spool_m: [0.0; L],
            bound_m: core::array::from_fn(|i| bounds.get(i).map_or(f64::INFINITY, |b| b.limit_m)),
            peak_abs_position_m: [0.0; L],
            first_outside_s: [f64::NAN; L],
            first_fault_s: [f64::NAN; L],
            metrics,
        }
    }

    /// The spool commands (m) held since the last sample.
    pub(super) fn held_spool_m(&self) -> &[f64; L] {
        &self.held_spool_m
    }

    /// The signals of ideal sensing in every lane: the reference and each lane's true position,
    /// velocity and acceleration (`kinematics`, see `PlantLanes::kinematics`).
    #[inline(always)]
    pub(super) fn ideal_signals(
        reference: &ReferenceSample,
        kinematics: &[[f64; L]; 3],
        signals: &mut SignalLanes<f64, L>,
    ) {
        signals.reference_position = [reference.position_m; L];
        signals.reference_velocity = [reference.velocity_m_s; L];
        signals.reference_acceleration = [reference.acceleration_m_s2; L];
        signals.reference_jerk = [reference.jerk_m_s3; L];
        let [position, velocity, acceleration] = kinematics;
        signals.position = *position;
        signals.velocity = *velocity;
        signals.acceleration = *acceleration;
    }

    /// The rest of sample `t` once the laws gave `out`: counters and held spool commands
    /// (`LoopCore::advance`), outcome (`OutcomeObserver::observe`) and metrics of every
    /// lane at true positions `position` and spool positions `spool` (m, read only by the
    /// saturation metrics); `rk4_steps` were taken since the previous sample.
    #[inline(always)]
    pub(super) fn complete(
        &mut self,
        t: f64,
        rk4_steps: u64,
        reference: &ReferenceSample,
        (position, spool): (&[f64; L], &[f64; L]),
        out: &OutputLanes<f64, L>,
    ) {
        self.rk4_steps += rk4_steps;
        self.samples += 1;
        self.final_time_s = t;
        for i in 0..L {
            self.controller_faults[i] += u64::from(out.fault[i] != Fault::None);
            self.control_at_limit_samples[i] += u64::from(out.saturated[i]);
            let spool = out.u[i] * self.spool_m_per_unit;
            self.max_abs_spool_command_m[i] = self.max_abs_spool_command_m[i].max(spool.abs());
            self.held_spool_m[i] = spool;
        }
        for (i, p) in position.iter().enumerate() {
            let y = p.abs();
            let peak = self.peak_abs_position_m[i].max(y);
            self.peak_abs_position_m[i] = if y.is_nan() { f64::INFINITY } else { peak };
            // `PositionBound::exceeded_by`.
            let outside = y.is_nan() | (y > self.bound_m[i]);
            let first = self.first_outside_s[i];
            self.first_outside_s[i] = if first.is_nan() & outside { t } else { first };
            let first = self.first_fault_s[i];
            let fault = out.fault[i] != Fault::None;
            self.first_fault_s[i] = if first.is_nan() & fault { t } else { first };
        }
        self.metrics.push(
            t,
            position,
            reference.position_m,
            reference.velocity_m_s,
            &out.u,
            (spool, &self.held_spool_m),
            &out.saturated,
        );
    }

    /// Lane `lane`'s counters, as `LoopCore::stats` gives them.
    pub(super) fn stats(&self, lane: usize) -> RunStats {
        RunStats {
            samples: self.samples,
            rk4_steps: self.rk4_steps,
            rhs_evaluations: 4 * self.rk4_steps,
            final_time_s: self.final_time_s,
            controller_faults: self.controller_faults[lane],
            control_at_limit_samples: self.control_at_limit_samples[lane],
            max_abs_spool_command_m: self.max_abs_spool_command_m[lane],
        }
    }

    /// Lane `lane`'s outcome watch, as an [`OutcomeObserver`] with `bound` would have left it.
    pub(super) fn watch(&self, lane: usize, bound: PositionBound) -> OutcomeObserver {
        let mut watch = OutcomeObserver::with_bound(bound);
        watch.peak_abs_position_m = self.peak_abs_position_m[lane];
        let instant = |t: f64| (!t.is_nan()).then_some(t);
        watch.first_outside_s = instant(self.first_outside_s[lane]);
        watch.first_fault_s = instant(self.first_fault_s[lane]);
        watch
    }

    /// Lane `lane`'s metrics accumulator (`cfg` as given to `MetricLanes::try_new` for it).
    pub(super) fn metrics(&self, lane: usize, cfg: MetricsConfig) -> MetricsAccumulator {
        self.metrics.accumulator(lane, cfg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observer::{MetricsObserver, Observer, SampleRecord};
    use crate::scenario::PlantModelKind;
    use vscpid_control::{ControlOutput, OutputUnit};
    use vscpid_plant::PlantOutputs;

    /// Every lane's counters, outcome watch and metrics against the scalar observers fed the
    /// same samples, and against counts by hand: faults, saturation, NaN and out-of-bound
    /// positions at chosen samples; for the core metrics, all of them and one group.
    #[test]
    fn lanes_equal_the_scalar_observers_and_counters() {
        use crate::metrics::MetricNeeds;
        for needs in [
            MetricNeeds::CORE,
            MetricNeeds::ALL,
            MetricNeeds {
                control: true,
                ..MetricNeeds::CORE
            },
        ] {
            check_lanes(needs);
        }
    }

    #[allow(clippy::needless_range_loop)] // lane `i` of several arrays at once
    fn check_lanes(needs: crate::metrics::MetricNeeds) {
        const L: usize = 4;
        let config = RunConfig {
            sample_rate_hz: 1000.0,
            substeps: 2,
            duration_s: 0.05,
            output_unit: OutputUnit::Millimetre,
        };
        let bounds: [PositionBound; L] = core::array::from_fn(|i| PositionBound {
            limit_m: 0.01 * (i + 1) as f64,
            model: PlantModelKind::Paper,
            stated_m: 0.01 * (i + 1) as f64,
        });
        let ts = config.sample_period_s();
        let mut cfg = MetricsConfig::new(config.duration_s, ts);
        cfg.needs = needs;
        cfg.spool_stroke_m = Some(2e-3);
        let metric_lanes = MetricLanes::try_new(&[cfg]).expect("lane groups");
        let mut lanes = LoopLanes::<L>::new(&config, &bounds, metric_lanes);
        let mut watches = bounds.map(OutcomeObserver::with_bound);
        let mut metrics: [MetricsObserver; L] = core::array::from_fn(|_| MetricsObserver::new(cfg));
        let (mut faults, mut saturated, mut max_spool) = ([0u64; L], [0u64; L], [0.0f64; L]);
        for k in 0..=config.last_sample() {
            let t = k as f64 * ts;
            let reference = ReferenceSample {
                position_m: 0.02 * (40.0 * t).sin(),
                // Both signs and zero (the per-direction errors).
                velocity_m_s: if k % 11 == 0 {
                    0.0
                } else {
                    0.8 * (40.0 * t).cos()
                },
                ..ReferenceSample::default()
            };
            let mut truth = [PlantOutputs::default(); L];
            let mut out = OutputLanes {
                u: [0.0; L],
                pd_term: [0.0; L],
                integral_term: [0.0; L],
                switching_term: [0.0; L],
                equivalent_term: [0.0; L],
                s: [0.0; L],
                saturated: [false; L],
                fault: [Fault::None; L],
            };
            for i in 0..L {
                // Lanes 0-2 beyond their bounds at times, lane 3 (±0.03 m, bound 0.04) never.
                let amplitude = if i == 3 { 0.03 } else { 0.015 * (i + 1) as f64 };
                truth[i].position_m = amplitude * (30.0 * t + i as f64).sin();
                if i == 2 && k == 17 {
                    truth[i].position_m = f64::NAN;
                }
                // Sign changes, and zeros that keep the last sign (the zero crossings).
                out.u[i] = if (k + i as u64).is_multiple_of(6) {
                    0.0
                } else {
                    5.0 * (50.0 * t - i as f64).cos()
                };
                out.saturated[i] = (k + i as u64).is_multiple_of(5);
                truth[i].spool_position_m = (0.5e-3 * out.u[i]).clamp(-2e-3, 2e-3);
                if i == 1 && (k == 9 || k == 30) {
                    out.fault[i] = Fault::NonFiniteInput;
                }
            }
            let position = truth.map(|o| o.position_m);
            let spool = truth.map(|o| o.spool_position_m);
            let kinematics = (&position, &spool);
            lanes.complete(t, if k > 0 { 2 } else { 0 }, &reference, kinematics, &out);
            for i in 0..L {
                let record = SampleRecord {
                    step: k,
                    time_s: t,
                    reference,
                    plant: truth[i],
                    measured: Default::default(),
                    control: ControlOutput {
                        fault: out.fault[i],
                        ..out.lane(i)
                    },
                    spool_command_m: out.u[i] * 1e-3,
                    load_force_n: 0.0,
                };
                watches[i].on_sample(&record);
                metrics[i].on_sample(&record);
                faults[i] += u64::from(out.fault[i] != Fault::None);
                saturated[i] += u64::from(out.saturated[i]);
                max_spool[i] = max_spool[i].max((out.u[i] * 1e-3).abs());
            }
        }
        for i in 0..L {
            let got = lanes.watch(i, bounds[i]);
            assert_eq!(
                format!(
                    "{:?}",
                    (
                        got.peak_abs_position_m,
                        got.first_outside_s,
                        got.first_fault_s
                    )
                ),
                format!(
                    "{:?}",
                    (
                        watches[i].peak_abs_position_m,
                        watches[i].first_outside_s,
                        watches[i].first_fault_s
                    )
                ),
                "lane {i}"
            );
            assert_eq!(
                format!("{:?}", lanes.metrics(i, cfg).finish()),
                format!("{:?}", metrics[i].metrics()),
                "lane {i}"
            );
            let stats = lanes.stats(i);
            assert_eq!(stats.samples, config.last_sample() + 1);
            assert_eq!(stats.rk4_steps, 2 * config.last_sample());
            assert_eq!(stats.rhs_evaluations, 8 * config.last_sample());
            assert_eq!(stats.final_time_s, config.last_sample() as f64 * ts);
            assert_eq!(stats.controller_faults, faults[i]);
            assert_eq!(stats.control_at_limit_samples, saturated[i]);
            assert_eq!(stats.max_abs_spool_command_m, max_spool[i]);
        }
        // The cases are there: a fault, a NaN, a lane that never left its bound.
        assert_eq!(lanes.watch(1, bounds[1]).first_fault_s, Some(9.0 * ts));
        assert_eq!(lanes.watch(2, bounds[2]).peak_abs_position_m, f64::INFINITY);
        assert!(lanes.watch(0, bounds[0]).first_outside_s.is_some());
        assert_eq!(lanes.watch(3, bounds[3]).first_outside_s, None);
    }
}
