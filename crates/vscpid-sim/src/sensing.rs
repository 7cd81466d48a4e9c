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
//!   Chamber pressures may also be "measured" with noise (recorded only; the laws use positions).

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
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum SensingSpec {
    /// `kind = "ideal"` (the default).
    #[default]
    Ideal,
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
        /// Whether chamber pressures are sensed (recorded only); default false.
        #[serde(default)]
        pressure_sensing: bool,
        /// Standard deviation of the pressure noise (Pa), `>= 0`; default 1e4.
        #[serde(default = "d_pnoise")]
        pressure_noise_std_pa: f64,
        /// Noise seed; default 0.
        #[serde(default)]
        seed: u64,
    },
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
            SensingSpec::Ideal => Self::Ideal,
            SensingSpec::Realistic {
                position_noise_std_m,
                position_resolution_m,
                estimator_bandwidth_hz,
                pressure_sensing,
                pressure_noise_std_pa,
                seed,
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

    #[test]
    fn realistic_noise_is_seeded_and_quantised() {
        let spec = SensingSpec::Realistic {
            position_noise_std_m: 1e-6,
            position_resolution_m: 1e-6,
            estimator_bandwidth_hz: 100.0,
            pressure_sensing: true,
            pressure_noise_std_pa: 1e4,
            seed: 42,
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
        let mut ideal = Sensing::from_spec(&SensingSpec::Ideal, 1e-4);
        assert_eq!(ideal.measure(&truth).position_m, truth.position_m);
    }
}
