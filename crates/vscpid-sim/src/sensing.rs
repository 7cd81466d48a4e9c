//! What the controller sees: ideal full-state sensing or a realistic position sensor with an
//! estimator.
//!
//! * [`Sensing::Ideal`]: exact `y`, `y'`, `y''` at the sample instant (the paper assumes `e2`, `e3`
//!   are known).
//! * [`Sensing::Realistic`]: only the sampled position is measured, with seeded Gaussian noise
//!   (ChaCha8, deterministic per seed) and quantisation to `position_resolution_m`; velocity and
//!   acceleration come from the control crate's **α-β-γ tracking filter**
//!   ([`vscpid_control::AbgFilter`]: a steady-state Luenberger observer of the triple integrator
//!   `y''' = 0` sampled at `Ts`, its three poles at `z = exp(-2π·bandwidth_hz·Ts)`), the same
//!   filter a firmware runs.
//!   Chamber pressures may also be "measured" with noise (recorded; the laws use them only with
//!   `acceleration = "pressures"`).
//!
//! Both kinds also say what the loop around the sensor does ([`SensingSpec::delay_samples`],
//! [`SensingSpec::acceleration`]): a delay of whole samples between a controller output and its
//! application, and an acceleration estimated from the measured chamber pressures
//! ([`PressureAcceleration`]) in place of the sensor's own.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use vscpid_control::{AbgConfig, AbgFilter};
use vscpid_plant::PlantOutputs;

/// The measured (or estimated) signals at one sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Measured {
    /// Position seen by the controller (m).
    pub position_m: f64,
    /// Velocity seen by the controller (m/s).
    pub velocity_m_s: f64,
    /// Acceleration seen by the controller (m/s²).
    pub acceleration_m_s2: f64,
    /// Measured cap-side pressure (Pa), when sensed.
    pub cap_pressure_pa: Option<f64>,
    /// Measured rod-side pressure (Pa), when sensed.
    pub rod_pressure_pa: Option<f64>,
}

/// Sensing as written in a scenario (`[sensing] kind = ...`).
///
/// Both kinds take the loop's timing and acceleration options, `delay_samples` and
/// `acceleration` (see [`SensingSpec::delay_samples`], [`SensingSpec::acceleration`]); a dump
/// ([`crate::Scenario::to_toml_string`]) writes them only when they differ from their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum SensingSpec {
    /// `kind = "ideal"` (the default).
    Ideal {
        /// Whole samples between a controller output and its application; default 0.
        #[serde(
            default,
            skip_serializing_if = "is_zero",
            deserialize_with = "delay_samples"
        )]
        delay_samples: u32,
        /// Where the controller's acceleration comes from; default `"differentiate"`.
        #[serde(default, skip_serializing_if = "AccelerationSource::is_default")]
        acceleration: AccelerationSource,
    },
    /// `kind = "realistic"`.
    Realistic {
        /// Standard deviation of the position noise (m), `>= 0`; default 1e-6.
        #[serde(default = "d_noise")]
        position_noise_std_m: f64,
        /// Quantisation step (m), `>= 0` (0 = none); default 1e-6 (a 1 µm encoder).
        #[serde(default = "d_resolution")]
        position_resolution_m: f64,
        /// Bandwidth of the α-β-γ estimator (Hz), `> 0` and `< rate_hz / 2`; default 200.
        #[serde(default = "d_bandwidth")]
        estimator_bandwidth_hz: f64,
        /// Whether chamber pressures are sensed; default false. Recorded, and used by the
        /// controller only with `acceleration = "pressures"`.
        #[serde(default)]
        pressure_sensing: bool,
        /// Standard deviation of the pressure noise (Pa), `>= 0`; default 1e4.
        #[serde(default = "d_pnoise")]
        pressure_noise_std_pa: f64,
        /// Noise seed; default 0.
        #[serde(default)]
        seed: u64,
        /// Whole samples between a controller output and its application; default 0.
        #[serde(
            default,
            skip_serializing_if = "is_zero",
            deserialize_with = "delay_samples"
        )]
        delay_samples: u32,
        /// Where the controller's acceleration comes from; default `"differentiate"`.
        #[serde(default, skip_serializing_if = "AccelerationSource::is_default")]
        acceleration: AccelerationSource,
    },
}

impl Default for SensingSpec {
    /// Ideal sensing, no delay, the acceleration as sensed.
    fn default() -> Self {
        Self::Ideal {
            delay_samples: 0,
            acceleration: AccelerationSource::Differentiate,
        }
    }
}

impl SensingSpec {
    /// The largest `delay_samples` a scenario may ask for.
    pub const MAX_DELAY_SAMPLES: u32 = 1000;

    /// `sensing.delay_samples`: the computation-and-transport delay in whole controller samples.
    /// The output computed at sample `k` is applied to the plant (held by the zero-order hold)
    /// from sample `k + delay_samples` on; before the first output arrives the applied spool
    /// command is 0 (valve closed).
    pub fn delay_samples(&self) -> u32 {
        match *self {
            Self::Ideal { delay_samples, .. } | Self::Realistic { delay_samples, .. } => {
                delay_samples
            }
        }
    }

    /// `sensing.acceleration`: where the acceleration given to the controller comes from.
    pub fn acceleration(&self) -> AccelerationSource {
        match *self {
            Self::Ideal { acceleration, .. } | Self::Realistic { acceleration, .. } => acceleration,
        }
    }

    /// Whether the loop needs more than the sensor: a delay or the pressure-based acceleration.
    pub fn has_loop_options(&self) -> bool {
        self.delay_samples() > 0 || self.acceleration() != AccelerationSource::Differentiate
    }
}

/// `sensing.acceleration`: the acceleration the controller is given (the VS laws use it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelerationSource {
    /// `"differentiate"` (the default): the sensor's own acceleration, exact with ideal
    /// sensing, the α-β-γ filter's (a differentiation of the measured position) with realistic
    /// sensing.
    #[default]
    Differentiate,
    /// `"pressures"`: from the measured chamber pressures, velocity and position through the
    /// design model's force balance ([`PressureAcceleration`]); needs the two-chamber plant.
    Pressures,
}

impl AccelerationSource {
    fn is_default(&self) -> bool {
        *self == Self::Differentiate
    }
}

fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// Reads `delay_samples`, naming the key in the error for a negative, fractional or
/// non-numeric value (the range [0, 1000] is [`SensingSpec::validate`]'s).
fn delay_samples<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u32, D::Error> {
    struct Samples;
    impl serde::de::Visitor<'_> for Samples {
        type Value = u32;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("sensing.delay_samples: an integer in [0, 1000] (controller samples)")
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u32, E> {
            u32::try_from(v).map_err(|_| {
                E::custom(format!(
                    "sensing.delay_samples = {v} is out of range (allowed: an integer in \
                     [0, 1000] (controller samples))"
                ))
            })
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<u32, E> {
            self.visit_i64(i64::try_from(v).unwrap_or(i64::MAX))
        }
    }
    d.deserialize_any(Samples)
}

/// The design model of the pressure-based acceleration: the piston's force balance without
/// friction other than viscous, end stops or load,
/// `a = (A1·p1 − A2·p2 − B·ẏ − K·y) / M`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureAcceleration {
    /// Cap-side area `A1` (m²).
    pub cap_area_m2: f64,
    /// Rod-side annulus area `A2` (m²).
    pub rod_side_area_m2: f64,
    /// Viscous damping `B` (N·s/m).
    pub viscous_damping_n_s_per_m: f64,
    /// Stiffness `K` (N/m).
    pub stiffness_n_per_m: f64,
    /// Moving mass `M` (kg).
    pub mass_kg: f64,
}

impl PressureAcceleration {
    /// The design model of a two-chamber parameter set (its nominal values).
    pub fn from_spec(spec: &vscpid_plant::TwoChamberSpec) -> Self {
        Self {
            cap_area_m2: spec.cap_area_m2,
            rod_side_area_m2: spec.rod_side_area_m2,
            viscous_damping_n_s_per_m: spec.viscous_damping_n_s_per_m,
            stiffness_n_per_m: spec.stiffness_n_per_m,
            mass_kg: spec.mass_kg,
        }
    }

    /// `(A1·p1 − A2·p2 − B·v − K·y) / M` (m/s²) for pressures `p1`, `p2` (Pa), velocity `v`
    /// (m/s) and position `y` (m), evaluated in that order.
    pub fn estimate(&self, p1: f64, p2: f64, v: f64, y: f64) -> f64 {
        (self.cap_area_m2 * p1
            - self.rod_side_area_m2 * p2
            - self.viscous_damping_n_s_per_m * v
            - self.stiffness_n_per_m * y)
            / self.mass_kg
    }

    /// [`PressureAcceleration::estimate`] of a measurement (its pressures, velocity and
    /// position); NaN without measured pressures, so that a law using it faults.
    pub fn of_measured(&self, m: &Measured) -> f64 {
        match (m.cap_pressure_pa, m.rod_pressure_pa) {
            (Some(p1), Some(p2)) => self.estimate(p1, p2, m.velocity_m_s, m.position_m),
            _ => f64::NAN,
        }
    }
}

fn d_noise() -> f64 {
    1e-6
}
fn d_resolution() -> f64 {
    1e-6
}
fn d_bandwidth() -> f64 {
    200.0
}
fn d_pnoise() -> f64 {
    1e4
}

/// A sensor chain, ready to run (owns its noise generator and estimator).
#[derive(Clone, Debug)]
pub enum Sensing {
    /// Exact full state.
    Ideal,
    /// Noisy, quantised position with an α-β-γ estimator.
    Realistic(Box<RealisticSensor>),
}

/// The realistic sensor chain.
#[derive(Clone, Debug)]
pub struct RealisticSensor {
    noise: Option<Normal<f64>>,
    resolution_m: f64,
    pressure_noise: Option<Normal<f64>>,
    pressure_sensing: bool,
    rng: ChaCha8Rng,
    /// `None` only when the control crate rejects the estimator configuration (a spec that did
    /// not pass the scenario's validation); velocity and acceleration are then NaN, so every law
    /// reports `Fault::NonFiniteInput` instead of running on a silently wrong estimate.
    filter: Option<AbgFilter<f64>>,
}

impl Sensing {
    /// Builds the chain for sample period `ts` from a validated spec.
    pub fn from_spec(spec: &SensingSpec, ts: f64) -> Self {
        match *spec {
            SensingSpec::Ideal { .. } => Self::Ideal,
            SensingSpec::Realistic {
                position_noise_std_m,
                position_resolution_m,
                estimator_bandwidth_hz,
                pressure_sensing,
                pressure_noise_std_pa,
                seed,
                ..
            } => Self::Realistic(Box::new(RealisticSensor {
                noise: (position_noise_std_m > 0.0)
                    .then(|| Normal::new(0.0, position_noise_std_m).ok())
                    .flatten(),
                resolution_m: position_resolution_m,
                pressure_noise: (pressure_noise_std_pa > 0.0)
                    .then(|| Normal::new(0.0, pressure_noise_std_pa).ok())
                    .flatten(),
                pressure_sensing,
                rng: ChaCha8Rng::seed_from_u64(seed),
                filter: AbgConfig::try_new(estimator_bandwidth_hz, ts)
                    .ok()
                    .map(AbgFilter::new),
            })),
        }
    }

    /// Measures the plant outputs at one sample (no allocation).
    ///
    /// Inlined, so that ideal sensing is a few register moves in the caller: out of line, the
    /// caller re-read the returned struct with wider loads than the callee's stores, which the
    /// CPU cannot forward (a measured stall of most of `finish_sample`'s time in a batch).
    #[inline]
    pub fn measure(&mut self, truth: &PlantOutputs) -> Measured {
        match self {
            Self::Ideal => Measured {
                position_m: truth.position_m,
                velocity_m_s: truth.velocity_m_s,
                acceleration_m_s2: truth.acceleration_m_s2,
                cap_pressure_pa: truth.cap_pressure_pa,
                rod_pressure_pa: truth.rod_pressure_pa,
            },
            Self::Realistic(s) => Self::measure_realistic(s, truth),
        }
    }

    /// [`Sensing::measure`] of realistic sensing.
    #[inline(never)]
    fn measure_realistic(s: &mut RealisticSensor, truth: &PlantOutputs) -> Measured {
        let mut y = truth.position_m;
        if let Some(n) = &s.noise {
            y += n.sample(&mut s.rng);
        }
        if s.resolution_m > 0.0 {
            y = (y / s.resolution_m).round() * s.resolution_m;
        }
        // A non-finite `y` (from a non-finite plant state) leaves the filter as it was;
        // the controller then sees the non-finite position and faults.
        let (v, a) = match s.filter.as_mut().map(|f| f.update(y)) {
            Some(Ok(e)) => (e.velocity, e.acceleration),
            _ => (f64::NAN, f64::NAN),
        };
        let (p1, p2) = if s.pressure_sensing {
            let mut noisy = |p: Option<f64>| {
                p.map(|p| {
                    p + s
                        .pressure_noise
                        .as_ref()
                        .map_or(0.0, |n| n.sample(&mut s.rng))
                })
            };
            (noisy(truth.cap_pressure_pa), noisy(truth.rod_pressure_pa))
        } else {
            (None, None)
        };
        // The controller sees the measured (noisy, quantised) position itself, and the
        // estimator's velocity and acceleration.
        Measured {
            position_m: y,
            velocity_m_s: v,
            acceleration_m_s2: a,
            cap_pressure_pa: p1,
            rod_pressure_pa: p2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(A1·p1 − A2·p2 − B·v − K·y)/M` on numbers worked by hand:
    /// `(2e-3·5e6 − 1e-3·2e6 − 500·0.1 − 1e4·0.01)/50 = (10000 − 2000 − 50 − 100)/50 = 157`.
    #[test]
    fn pressure_acceleration_is_the_design_force_balance() {
        let model = PressureAcceleration {
            cap_area_m2: 2e-3,
            rod_side_area_m2: 1e-3,
            viscous_damping_n_s_per_m: 500.0,
            stiffness_n_per_m: 1e4,
            mass_kg: 50.0,
        };
        assert!((model.estimate(5e6, 2e6, 0.1, 0.01) - 157.0).abs() < 1e-9);
        let m = Measured {
            position_m: 0.01,
            velocity_m_s: 0.1,
            acceleration_m_s2: -1.0,
            cap_pressure_pa: Some(5e6),
            rod_pressure_pa: Some(2e6),
        };
        assert_eq!(model.of_measured(&m), model.estimate(5e6, 2e6, 0.1, 0.01));
        // Without measured pressures the estimate is NaN (a law using it faults).
        let blind = Measured {
            rod_pressure_pa: None,
            ..m
        };
        assert!(model.of_measured(&blind).is_nan());
        let spec = vscpid_plant::TwoChamberSpec::default();
        let from = PressureAcceleration::from_spec(&spec);
        assert_eq!(from.cap_area_m2, spec.cap_area_m2);
        assert_eq!(from.mass_kg, spec.mass_kg);
    }

    #[test]
    fn realistic_noise_is_seeded_and_quantised() {
        let spec = SensingSpec::Realistic {
            position_noise_std_m: 1e-6,
            position_resolution_m: 1e-6,
            estimator_bandwidth_hz: 100.0,
            pressure_sensing: true,
            pressure_noise_std_pa: 1e4,
            seed: 42,
            delay_samples: 0,
            acceleration: AccelerationSource::Differentiate,
        };
        let truth = PlantOutputs {
            position_m: 0.0123456,
            cap_pressure_pa: Some(3e6),
            rod_pressure_pa: Some(1e6),
            ..PlantOutputs::default()
        };
        let mut a = Sensing::from_spec(&spec, 1e-4);
        let mut b = Sensing::from_spec(&spec, 1e-4);
        for _ in 0..100 {
            let (ma, mb) = (a.measure(&truth), b.measure(&truth));
            assert_eq!(ma, mb);
            let q = ma.position_m / 1e-6;
            assert!((q - q.round()).abs() < 1e-6);
            assert!((ma.position_m - truth.position_m).abs() < 1e-5);
            assert!(ma.cap_pressure_pa.unwrap() != 3e6);
        }
        let mut ideal = Sensing::from_spec(&SensingSpec::default(), 1e-4);
        assert_eq!(ideal.measure(&truth).position_m, truth.position_m);
    }
}
