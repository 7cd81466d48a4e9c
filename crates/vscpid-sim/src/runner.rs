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

use vscpid_control::{ControlLaw, ControlOutput, TrackingSignals};
use vscpid_plant::Plant;

use crate::disturbance::Disturbance;
use crate::error::SimError;
use crate::observer::Observer;
use crate::reference::Reference;
use crate::sensing::Sensing;
use crate::simulation::Simulation;

/// The run's configuration types, defined in [`crate::run_config`].
pub use crate::run_config::{PlantPhase, RunConfig, RunStats, MAX_SAMPLES, MAX_SUBSTEPS};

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
    crate::run_config::check_loop(plants.len(), config)?;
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
    use vscpid_control::OutputUnit;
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

    /// The [`Lag`] from rest under `u = gain (r - y)`, every sample recorded.
    fn lag_loop(tau: f64, gain: f64, r: f64, config: &RunConfig) -> Recorder {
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
            config,
            &mut [&mut rec],
        )
        .unwrap();
        rec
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
            let rec = lag_loop(tau, gain, r, &cfg(1.0 / ts, 0.5, unit));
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

    /// The least-squares slope of `log err` against `log h`.
    fn loglog_slope(h: &[f64], err: &[f64]) -> f64 {
        let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
        let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
        let n = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
        sxy / sxx
    }

    #[test]
    fn the_runners_rk4_converges_at_fourth_order_in_the_substeps() {
        // The loop of `zoh_rk4_matches_the_exact_discrete_closed_loop` with a sample period as
        // long as the lag's time constant, so that the substeps' RK4 error stands well above
        // rounding: against the exact sampled loop `x_k = x_ss + (x_0 - x_ss) q^k`, the largest
        // error over the samples falls as `(Ts / substeps)^4`.
        let (tau, ts, kp, r) = (0.01f64, 0.01f64, 1.0f64, 0.02f64);
        let a = (-ts / tau).exp();
        let q = a - (1.0 - a) * kp;
        let xss = kp * r / (1.0 + kp);
        let mut hs = Vec::new();
        let mut errs = Vec::new();
        for substeps in [2usize, 4, 8, 16] {
            let config = RunConfig {
                substeps,
                ..cfg(1.0 / ts, 0.3, OutputUnit::Metre)
            };
            let rec = lag_loop(tau, kp, r, &config);
            assert_eq!(rec.records.len(), 31);
            let err = rec
                .records
                .iter()
                .map(|s| (s.plant.position_m - (xss - xss * q.powi(s.step as i32))).abs())
                .fold(0.0, f64::max);
            hs.push(ts / substeps as f64);
            errs.push(err);
        }
        let order = loglog_slope(&hs, &errs);
        assert!(
            (order - 4.0).abs() < 0.3,
            "observed order {order}, errors {errs:?}"
        );
        // Far above rounding at the finest step, so the slope is the method's.
        assert!(errs[3] > 1e-12, "errors {errs:?}");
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
