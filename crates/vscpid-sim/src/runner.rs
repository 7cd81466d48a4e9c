//! The sampled-data runner: a discrete controller in closed loop with a continuous plant.
//!
//! At each sample instant `t_k = k*Ts` (computed from `k`, never accumulated), `k = 0..=K`:
//! 1. the true outputs are read (`Plant::outputs` under the spool command held up to `t_k`),
//!    the reference is evaluated at `t_k`, the sensor produces the measured signals;
//! 2. the controller computes `u_k` (controller units) and the spool command
//!    `xv_k = u_k * spool_m_per_unit` ([`RunConfig::output_unit`]) is held (zero-order hold)
//!    on `[t_k, t_{k+1})`; there is no computation delay unless the loop has one
//!    ([`crate::LoopOptions`]: `xv_{k-d}` held instead, 0 for `k < d`);
//! 3. the observers receive the [`SampleRecord`](crate::observer::SampleRecord);
//! 4. the plant is integrated from `t_k` to `t_{k+1}` with `substeps` RK4 steps that land exactly
//!    on `t_{k+1}` ([`vscpid_ode::integrate_rk4`]). The load force is evaluated continuously inside
//!    the right-hand side (see [`crate::disturbance`]).
//!
//! `K = ceil(duration_s * rate_hz - 1e-9)`, so the run ends at the first sample instant
//! `>= duration_s`. A plant change (friction change on the two-chamber model) takes effect at the
//! first sample instant `>= ` its time. Nothing is allocated inside the loop.
//!
//! [`run`] is a loop over [`Simulation::step`]; [`crate::ClosedLoop`] builds the same loop with
//! defaults.

use vscpid_control::{ControlLaw, ControlOutput, OutputUnit, TrackingSignals};
use vscpid_plant::Plant;

use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::observer::Observer;
use crate::reference::Reference;
use crate::sensing::Sensing;
use crate::simulation::Simulation;

/// The largest number of controller samples a run may have (`duration_s * sample_rate_hz`).
///
/// Bounds the run time and whatever an observer keeps per sample (a [`crate::Recorder`] holds a
/// few hundred bytes a sample): without it a huge but finite duration would loop for ever or
/// exhaust memory. Scenarios use the same limit.
pub const MAX_SAMPLES: f64 = 1e8;

/// The largest number of RK4 substeps per sample period.
pub const MAX_SUBSTEPS: usize = 1000;

/// Timing and units of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// Controller sample rate (Hz), `Ts = 1/rate_hz`.
    pub sample_rate_hz: f64,
    /// RK4 steps per sample period, in `[1, MAX_SUBSTEPS]`.
    pub substeps: usize,
    /// Run length (s), finite, `> 0`, with `duration_s * sample_rate_hz <= MAX_SAMPLES`.
    pub duration_s: f64,
    /// What one unit of controller output is in spool travel (mm or m).
    pub output_unit: OutputUnit,
}

impl RunConfig {
    /// The sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// The index `K` of the last sample.
    pub fn last_sample(&self) -> u64 {
        (self.duration_s * self.sample_rate_hz - 1e-9)
            .ceil()
            .max(0.0) as u64
    }

    /// The samples of a run, `t = 0` included: `last_sample() + 1`.
    pub fn samples(&self) -> u64 {
        self.last_sample().saturating_add(1)
    }

    pub(crate) fn check(&self) -> Result<(), SimError> {
        let bad = |field, value, allowed| {
            Err(SimError::InvalidConfig {
                field,
                value,
                allowed,
            })
        };
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return bad("sample_rate_hz", self.sample_rate_hz, "finite and > 0");
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return bad(
                "substeps",
                self.substeps as f64,
                "in [1, 1000] (MAX_SUBSTEPS)",
            );
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad("duration_s", self.duration_s, "finite and > 0");
        }
        // Both factors are finite and positive here; an overflow gives +inf, also rejected.
        if self.duration_s * self.sample_rate_hz > MAX_SAMPLES {
            return bad(
                "duration_s",
                self.duration_s,
                "such that duration_s * sample_rate_hz <= 1e8 samples (MAX_SAMPLES)",
            );
        }
        Ok(())
    }
}

/// Checks a run configuration and that the plant schedule is not empty.
pub(crate) fn check_loop(plants: usize, config: &RunConfig) -> Result<(), SimError> {
    config.check()?;
    if plants == 0 {
        return Err(SimError::InvalidConfig {
            field: "plants",
            value: 0.0,
            allowed: "at least one plant",
        });
    }
    Ok(())
}

/// One plant of a schedule, active from the first sample instant `>= start_s`.
#[derive(Clone, Debug)]
pub struct PlantPhase<P> {
    /// Start time (s); the first phase should start at or before 0.
    pub start_s: f64,
    /// The plant.
    pub plant: P,
}

/// Counters of a run (no wall-clock times, so runs compare bit for bit).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunStats {
    /// Number of controller samples (`K + 1`).
    pub samples: u64,
    /// RK4 steps taken (`K * substeps`).
    pub rk4_steps: u64,
    /// Right-hand-side evaluations (4 per RK4 step).
    pub rhs_evaluations: u64,
    /// Final time (s).
    pub final_time_s: f64,
    /// Samples at which the controller reported a fault (and output its safe value).
    pub controller_faults: u64,
    /// Samples at which the controller's output limits were active.
    pub saturated_samples: u64,
    /// Largest |spool command| (m).
    pub max_abs_spool_command_m: f64,
}

/// A `&mut` controller as an owned one (lets [`run`] lend its caller's controller to a
/// [`Simulation`]).
struct LawRef<'a, C: ?Sized>(&'a mut C);

impl<C: ControlLaw<f64> + ?Sized> ControlLaw<f64> for LawRef<'_, C> {
    fn update(&mut self, signals: &TrackingSignals<f64>, dt: f64) -> ControlOutput<f64> {
        self.0.update(signals, dt)
    }

    fn reset(&mut self) {
        self.0.reset();
    }
}

/// Runs one closed loop from `x0` and feeds every sample to `observers`: a loop over
/// [`Simulation::step`]. `sensing` and `controller` are left in their state after the run.
///
/// # Errors
/// [`SimError::InvalidConfig`] for a bad [`RunConfig`] or an empty plant schedule,
/// [`SimError::NonFinite`] naming the state and time when the plant state blows up.
#[allow(clippy::too_many_arguments)]
pub fn run<P, C, const N: usize>(
    plants: &[PlantPhase<P>],
    x0: [f64; N],
    reference: &Reference,
    disturbance: &Disturbance,
    sensing: &mut Sensing,
    controller: &mut C,
    config: &RunConfig,
    observers: &mut [&mut dyn Observer],
) -> Result<RunStats, SimError>
where
    P: Plant<N>,
    C: ControlLaw<f64> + ?Sized,
{
    // Checked before the sensor is lent out, so that a rejected run leaves it untouched.
    check_loop(plants.len(), config)?;
    let owned_sensing = std::mem::replace(sensing, Sensing::Ideal);
    let mut sim = Simulation::new(
        plants,
        x0,
        reference,
        disturbance,
        owned_sensing,
        LawRef(controller),
        *config,
    )?;
    let result = drive(&mut sim, observers);
    let (used_sensing, _) = sim.into_parts();
    *sensing = used_sensing;
    result
}

/// Steps `sim` to its end, feeding `observers`; [`Observer::finish`] after the last sample.
///
/// # Errors
/// The first failed step's error; [`SimError::Interrupted`] when an observer asks to stop
/// ([`Observer::interrupted`]).
pub fn drive<P, C, const N: usize>(
    sim: &mut Simulation<'_, P, C, N>,
    observers: &mut [&mut dyn Observer],
) -> Result<RunStats, SimError>
where
    P: Plant<N>,
    C: ControlLaw<f64>,
{
    while !sim.is_finished() {
        let record = sim.step()?;
        for o in observers.iter_mut() {
            o.on_sample(&record);
        }
        if record.step % crate::observer::INTERRUPT_CHECK_SAMPLES == 0
            && observers.iter().any(|o| o.interrupted())
        {
            return Err(SimError::Interrupted {
                time_s: record.time_s,
            });
        }
    }
    for o in observers.iter_mut() {
        o.finish();
    }
    Ok(sim.stats())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disturbance::DisturbanceSpec;
    use crate::observer::Recorder;
    use vscpid_plant::{PlantInput, PlantOutputs};

    /// `x0' = (xv - x0)/τ` (a first-order lag driven by the spool), `x1' = FL` (integrates the load).
    struct Lag {
        tau: f64,
    }

    impl Plant<2> for Lag {
        fn name(&self) -> &'static str {
            "lag"
        }
        fn state_names(&self) -> [&'static str; 2] {
            ["x", "load_integral"]
        }
        fn rest_state(&self, position_m: f64, _: f64) -> [f64; 2] {
            [position_m, 0.0]
        }
        fn derivatives(&self, _: f64, x: &[f64; 2], input: &PlantInput, dx: &mut [f64; 2]) {
            dx[0] = (input.spool_command_m - x[0]) / self.tau;
            dx[1] = input.load_force_n;
        }
        fn outputs(&self, x: &[f64; 2], input: &PlantInput) -> PlantOutputs {
            PlantOutputs {
                position_m: x[0],
                velocity_m_s: (input.spool_command_m - x[0]) / self.tau,
                acceleration_m_s2: x[1],
                spool_position_m: input.spool_command_m,
                ..PlantOutputs::default()
            }
        }
    }

    /// `x' = x²`: blows up at `t = 1/x0`.
    struct Blowup;

    impl Plant<1> for Blowup {
        fn name(&self) -> &'static str {
            "blowup"
        }
        fn state_names(&self) -> [&'static str; 1] {
            ["x"]
        }
        fn rest_state(&self, p: f64, _: f64) -> [f64; 1] {
            [p]
        }
        fn derivatives(&self, _: f64, x: &[f64; 1], _: &PlantInput, dx: &mut [f64; 1]) {
            dx[0] = x[0] * x[0];
        }
        fn outputs(&self, x: &[f64; 1], _: &PlantInput) -> PlantOutputs {
            PlantOutputs {
                position_m: x[0],
                ..PlantOutputs::default()
            }
        }
    }

    /// `u = kp (r - y)`.
    struct Proportional(f64);

    impl ControlLaw<f64> for Proportional {
        fn update(&mut self, s: &TrackingSignals<f64>, _: f64) -> ControlOutput<f64> {
            let mut out = ControlOutput::safe(vscpid_control::Fault::None);
            out.u = self.0 * (s.reference_position - s.position);
            out.pd_term = out.u;
            out
        }
        fn reset(&mut self) {}
    }

    fn cfg(rate: f64, duration: f64, unit: OutputUnit) -> RunConfig {
        RunConfig {
            sample_rate_hz: rate,
            substeps: 4,
            duration_s: duration,
            output_unit: unit,
        }
    }

    #[test]
    fn zoh_rk4_matches_the_exact_discrete_closed_loop() {
        // Exact ZOH discretisation: x_{k+1} = a x_k + (1-a) u_k, a = exp(-Ts/τ), u_k = kp (r - x_k),
        // so x_k = x_ss + (x_0 - x_ss) q^k with q = a - (1-a) kp, x_ss = kp r / (1 + kp).
        let (tau, ts, kp, r) = (0.05f64, 1e-3f64, 3.0f64, 0.02f64);
        let a = (-ts / tau).exp();
        let q = a - (1.0 - a) * kp;
        let xss = kp * r / (1.0 + kp);
        for (unit, gain) in [(OutputUnit::Metre, kp), (OutputUnit::Millimetre, kp * 1e3)] {
            let mut rec = Recorder::default();
            run(
                &[PlantPhase {
                    start_s: 0.0,
                    plant: Lag { tau },
                }],
                [0.0, 0.0],
                &Reference::Constant { position_m: r },
                &Disturbance::none(),
                &mut Sensing::Ideal,
                &mut Proportional(gain),
                &cfg(1.0 / ts, 0.5, unit),
                &mut [&mut rec],
            )
            .unwrap();
            assert_eq!(rec.records.len(), 501);
            for s in &rec.records {
                let exact = xss + (0.0 - xss) * q.powi(s.step as i32);
                assert!(
                    (s.plant.position_m - exact).abs() < 1e-12,
                    "k={} {}",
                    s.step,
                    s.plant.position_m
                );
                assert!((s.spool_command_m - kp * (r - s.plant.position_m)).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn samples_land_exactly_on_k_ts() {
        let rate = 3000.0;
        let ts = 1.0 / rate;
        let mut rec = Recorder::default();
        let stats = run(
            &[PlantPhase {
                start_s: 0.0,
                plant: Lag { tau: 0.1 },
            }],
            [0.0, 0.0],
            &Reference::Constant { position_m: 0.0 },
            &Disturbance::none(),
            &mut Sensing::Ideal,
            &mut Proportional(1.0),
            &cfg(rate, 0.1, OutputUnit::Metre),
            &mut [&mut rec],
        )
        .unwrap();
        assert_eq!(stats.samples, 301);
        assert_eq!(stats.rk4_steps, 1200);
        for (k, s) in rec.records.iter().enumerate() {
            assert_eq!(s.time_s, k as f64 * ts);
        }
        assert_eq!(stats.final_time_s, 300.0 * ts);
    }

    #[test]
    fn load_is_evaluated_continuously_inside_the_rhs() {
        // ∫ A sin(ωt) dt = A (1 - cos ωt)/ω; a load held at the samples would be off by O(Ts).
        let (amp, f) = (50.0, 7.0);
        let w = 2.0 * std::f64::consts::PI * f;
        let dist = Disturbance::from_specs(
            &[DisturbanceSpec::Sinusoid {
                start_s: 0.0,
                amplitude_n: amp,
                frequency_hz: f,
                phase_rad: 0.0,
            }],
            true,
        );
        let mut rec = Recorder::default();
        run(
            &[PlantPhase {
                start_s: 0.0,
                plant: Lag { tau: 0.1 },
            }],
            [0.0, 0.0],
            &Reference::Constant { position_m: 0.0 },
            &dist,
            &mut Sensing::Ideal,
            &mut Proportional(0.0),
            &cfg(100.0, 1.0, OutputUnit::Metre),
            &mut [&mut rec],
        )
        .unwrap();
        for s in &rec.records {
            let exact = amp * (1.0 - (w * s.time_s).cos()) / w;
            assert!(
                (s.plant.acceleration_m_s2 - exact).abs() < 1e-6,
                "t={}",
                s.time_s
            );
            assert!((s.load_force_n - amp * (w * s.time_s).sin()).abs() < 1e-12);
        }
    }

    #[test]
    fn plant_schedule_switches_at_the_first_sample_at_or_after_its_time() {
        // τ changes at 0.2049 s → takes effect at the sample 0.205 s (rate 1 kHz).
        let ts = 1e-3;
        let plants = [
            PlantPhase {
                start_s: 0.0,
                plant: Lag { tau: 0.05 },
            },
            PlantPhase {
                start_s: 0.2049,
                plant: Lag { tau: 0.01 },
            },
        ];
        let mut rec = Recorder::default();
        run(
            &plants,
            [0.0, 0.0],
            &Reference::Constant { position_m: 1.0 },
            &Disturbance::none(),
            &mut Sensing::Ideal,
            &mut Proportional(1.0),
            &cfg(1.0 / ts, 0.3, OutputUnit::Metre),
            &mut [&mut rec],
        )
        .unwrap();
        let (a1, a2) = ((-ts / 0.05f64).exp(), (-ts / 0.01f64).exp());
        let mut x = 0.0;
        for s in &rec.records {
            assert!((s.plant.position_m - x).abs() < 1e-11, "k={}", s.step);
            let a = if s.step >= 205 { a2 } else { a1 };
            x = a * x + (1.0 - a) * (1.0 - x);
        }
    }

    #[test]
    fn blow_up_names_the_state_and_time() {
        let err = run(
            &[PlantPhase {
                start_s: 0.0,
                plant: Blowup,
            }],
            [1.0],
            &Reference::Constant { position_m: 0.0 },
            &Disturbance::none(),
            &mut Sensing::Ideal,
            &mut Proportional(0.0),
            &cfg(100.0, 3.0, OutputUnit::Metre),
            &mut [],
        )
        .unwrap_err();
        match err {
            SimError::NonFinite {
                plant,
                state,
                time_s,
            } => {
                assert_eq!((plant, state), ("blowup", "x"));
                assert!((0.95..1.5).contains(&time_s), "{time_s}");
            }
            other => panic!("{other:?}"),
        }
        assert!(err.to_string().contains("state `x`"));
    }

    #[test]
    fn invalid_run_config_is_rejected() {
        let bad = run(
            &[PlantPhase {
                start_s: 0.0,
                plant: Blowup,
            }],
            [1.0],
            &Reference::Constant { position_m: 0.0 },
            &Disturbance::none(),
            &mut Sensing::Ideal,
            &mut Proportional(0.0),
            &RunConfig {
                sample_rate_hz: 0.0,
                substeps: 1,
                duration_s: 1.0,
                output_unit: OutputUnit::Metre,
            },
            &mut [],
        );
        assert!(matches!(
            bad,
            Err(SimError::InvalidConfig {
                field: "sample_rate_hz",
                ..
            })
        ));
        // Finite but absurd: 1e300 s would loop for ever (and grow any recording observer
        // without bound); a huge substep count would overflow the step counter.
        let base = RunConfig {
            sample_rate_hz: 1e4,
            substeps: 4,
            duration_s: 1.0,
            output_unit: OutputUnit::Metre,
        };
        for (cfg, field) in [
            (
                RunConfig {
                    duration_s: 1e300,
                    ..base
                },
                "duration_s",
            ),
            (
                RunConfig {
                    duration_s: 1e4 + 1.0,
                    ..base
                },
                "duration_s",
            ),
            (
                RunConfig {
                    sample_rate_hz: f64::MAX,
                    ..base
                },
                "duration_s",
            ),
            (
                RunConfig {
                    substeps: usize::MAX,
                    ..base
                },
                "substeps",
            ),
            (
                RunConfig {
                    substeps: 0,
                    ..base
                },
                "substeps",
            ),
        ] {
            let r = run(
                &[PlantPhase {
                    start_s: 0.0,
                    plant: Blowup,
                }],
                [0.0],
                &Reference::Constant { position_m: 0.0 },
                &Disturbance::none(),
                &mut Sensing::Ideal,
                &mut Proportional(0.0),
                &cfg,
                &mut [],
            );
            match r {
                Err(SimError::InvalidConfig { field: f, .. }) => assert_eq!(f, field, "{cfg:?}"),
                other => panic!("{cfg:?}: {other:?}"),
            }
        }
        // The limit itself is allowed (checked without running it).
        let at_limit = RunConfig {
            duration_s: MAX_SAMPLES / 1e4,
            ..base
        };
        assert!(at_limit.check().is_ok());
    }
}
