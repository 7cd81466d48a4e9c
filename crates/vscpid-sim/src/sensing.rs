//! What the controller sees: ideal full-state sensing or a realistic position sensor with an
//! estimator.
//!
//! * [`Sensing::Ideal`]: exact `y`, `y'`, `y''` at the sample instant (the paper assumes `e2`, `e3`
//!   are known).
//! * [`Sensing::Realistic`]: only the sampled position is measured, with seeded Gaussian noise
//!   (ChaCha8, deterministic per seed) and quantisation to `position_resolution_m`; velocity and
//!   acceleration come from a discrete **α-β-γ tracking filter** (a steady-state Luenberger observer
//!   of the triple integrator `y''' = 0` sampled at `Ts`), with its three closed-loop poles placed at
//!   `z = exp(-2π·bandwidth_hz·Ts)`. For that triple pole the gains are (derived in the code)
//!   `α = 1 - p³`, `β = 1.5 (1-p)² (1+p)`, `γ = (1-p)³`, with the correction
//!   `[α, β/Ts, γ/Ts²]·(y_meas - ŷ⁻)`. The filter is unbiased for any quadratic-in-time position.
//!   Chamber pressures may also be "measured" with noise (recorded only; the laws use positions).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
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

/// The α-β-γ (triple-integrator observer) gains for a triple pole `p` (see the module docs).
///
/// Derivation: in scaled coordinates `w = (y, Ts y', Ts² y''/2)` the error matrix is
/// `(I - L'H) F'` with `F' = [[1,1,1],[0,1,2],[0,0,1]]`, `L' = (a, b, c)`. Its determinant is
/// `1 - a`, its trace `3 - a - b - c`, and its principal 2×2 minors sum to `2(1-a) + 1 - b + c`;
/// equating with `p³`, `3p`, `3p²` gives `a = 1-p³`, `c = (1-p)³/2`, `b = 1.5(1-p)²(1+p)`,
/// and `L = (a, b/Ts, 2c/Ts²)`.
pub fn abg_gains(pole: f64, ts: f64) -> [f64; 3] {
    let q = 1.0 - pole;
    [
        1.0 - pole * pole * pole,
        1.5 * q * q * (1.0 + pole) / ts,
        q * q * q / (ts * ts),
    ]
}

/// The α-β-γ estimator state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AbgFilter {
    gains: [f64; 3],
    ts: f64,
    x: [f64; 3],
    initialised: bool,
}

impl AbgFilter {
    /// A filter for sample period `ts` (s) and bandwidth `bandwidth_hz`.
    pub fn new(bandwidth_hz: f64, ts: f64) -> Self {
        let pole = (-2.0 * std::f64::consts::PI * bandwidth_hz * ts).exp();
        Self {
            gains: abg_gains(pole, ts),
            ts,
            x: [0.0; 3],
            initialised: false,
        }
    }

    /// Predicts one period ahead and corrects with `y_meas`; returns `(y, y', y'')`. The first
    /// call initialises at rest at `y_meas`.
    pub fn update(&mut self, y_meas: f64) -> [f64; 3] {
        if !self.initialised {
            self.x = [y_meas, 0.0, 0.0];
            self.initialised = true;
            return self.x;
        }
        let t = self.ts;
        let [p, v, a] = self.x;
        let pp = p + t * v + 0.5 * t * t * a;
        let vp = v + t * a;
        let r = y_meas - pp;
        self.x = [
            pp + self.gains[0] * r,
            vp + self.gains[1] * r,
            a + self.gains[2] * r,
        ];
        self.x
    }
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
    filter: AbgFilter,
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
                filter: AbgFilter::new(estimator_bandwidth_hz, ts),
            })),
        }
    }

    /// Measures the plant outputs at one sample (no allocation).
    pub fn measure(&mut self, truth: &PlantOutputs) -> Measured {
        match self {
            Self::Ideal => Measured {
                position_m: truth.position_m,
                velocity_m_s: truth.velocity_m_s,
                acceleration_m_s2: truth.acceleration_m_s2,
                cap_pressure_pa: truth.cap_pressure_pa,
                rod_pressure_pa: truth.rod_pressure_pa,
            },
            Self::Realistic(s) => {
                let mut y = truth.position_m;
                if let Some(n) = &s.noise {
                    y += n.sample(&mut s.rng);
                }
                if s.resolution_m > 0.0 {
                    y = (y / s.resolution_m).round() * s.resolution_m;
                }
                let [_, v, a] = s.filter.update(y);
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eigen_check(pole: f64, ts: f64) {
        // Characteristic polynomial of (I - L H) F compared with (z - p)^3 via trace, minors, det.
        let l = abg_gains(pole, ts);
        let f = [[1.0, ts, 0.5 * ts * ts], [0.0, 1.0, ts], [0.0, 0.0, 1.0]];
        let mut m = [[0.0; 3]; 3];
        for j in 0..3 {
            m[0][j] = (1.0 - l[0]) * f[0][j];
            m[1][j] = f[1][j] - l[1] * f[0][j];
            m[2][j] = f[2][j] - l[2] * f[0][j];
        }
        let tr = m[0][0] + m[1][1] + m[2][2];
        let minors = m[0][0] * m[1][1] - m[0][1] * m[1][0] + m[0][0] * m[2][2] - m[0][2] * m[2][0]
            + m[1][1] * m[2][2]
            - m[1][2] * m[2][1];
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        assert!((tr - 3.0 * pole).abs() < 1e-9);
        assert!((minors - 3.0 * pole * pole).abs() < 1e-9);
        assert!((det - pole.powi(3)).abs() < 1e-9);
    }

    #[test]
    fn abg_poles_are_where_placed() {
        eigen_check(0.9, 1e-3);
        eigen_check(0.5, 1e-4);
        eigen_check(0.99, 1e-2);
    }

    #[test]
    fn abg_is_exact_for_a_quadratic_after_the_transient() {
        // y = 0.01 + 0.2 t - 1.5 t²: y' = 0.2 - 3 t, y'' = -3.
        let ts = 1e-3;
        let mut f = AbgFilter::new(50.0, ts);
        let mut last = [0.0; 3];
        for k in 0..=2000 {
            let t = k as f64 * ts;
            last = f.update(0.01 + 0.2 * t - 1.5 * t * t);
        }
        let t = 2.0;
        assert!((last[0] - (0.01 + 0.2 * t - 1.5 * t * t)).abs() < 1e-9);
        assert!((last[1] - (0.2 - 3.0 * t)).abs() < 1e-7);
        assert!((last[2] + 3.0).abs() < 1e-5);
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
