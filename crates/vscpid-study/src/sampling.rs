//! Reproducible per-run sampling.
//!
//! Run `i` of a study with seed `S` draws from ChaCha8 seeded with `seed_from_u64(S)`, on stream
//! `i` (`set_stream(i)`): its sample depends only on `(S, i)`, never on the thread that computes
//! it, the chunk it falls in or the shard that runs it. Inside a run, quantity number `k` (the
//! seven factors in [`ScalingFactor::ALL`] order, then the load size, then the load time) starts at
//! word `k·2³²` of that stream, so changing the distribution of one quantity leaves the draws of
//! every other quantity unchanged (common random numbers across study variants).

use rand::RngCore;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use vscpid_plant::ScalingFactor;

use crate::normal::truncated_std_normal;
use crate::spec::{Distribution, MonteCarloSpec};

/// Slot of the load size in the per-run stream (after the seven factors).
const SLOT_LOAD_FORCE: u64 = 7;
/// Slot of the load time.
const SLOT_LOAD_TIME: u64 = 8;

/// The random generator of quantity `slot` of run `index`.
pub fn run_rng(seed: u64, index: u64, slot: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng.set_word_pos(u128::from(slot) << 32);
    rng
}

/// A uniform draw in the open interval `(0, 1)`: `(k + ½)/2⁵²` with `k` the top 52 bits of a
/// 64-bit word, so the inverse CDFs below never see 0 or 1.
pub fn open_unit(rng: &mut impl RngCore) -> f64 {
    let k = rng.next_u64() >> 12;
    (k as f64 + 0.5) / (1u64 << 52) as f64
}

fn clamp_opt(x: f64, low: Option<f64>, high: Option<f64>) -> f64 {
    let x = low.map_or(x, |l| x.max(l));
    high.map_or(x, |h| x.min(h))
}

impl Distribution {
    /// One draw from the (validated) distribution using one word pair of `rng`.
    pub fn draw(&self, rng: &mut impl RngCore) -> f64 {
        let u = open_unit(rng);
        match *self {
            Distribution::Fixed { value } => value,
            Distribution::Uniform { low, high } => low + u * (high - low),
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                if std == 0.0 {
                    return mean;
                }
                let z = truncated_std_normal(
                    u,
                    low.map(|l| (l - mean) / std),
                    high.map(|h| (h - mean) / std),
                );
                clamp_opt(mean + std * z, low, high)
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                if sigma == 0.0 {
                    return median;
                }
                let mu = median.ln();
                let z = truncated_std_normal(
                    u,
                    low.map(|l| (l.ln() - mu) / sigma),
                    high.map(|h| (h.ln() - mu) / sigma),
                );
                clamp_opt((mu + sigma * z).exp(), low, high)
            }
        }
    }
}

/// The drawn size of the load step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LoadForce {
    /// Fraction of the nominal maximum force `ps·A1`.
    FractionOfMax(f64),
    /// Newtons.
    Newtons(f64),
}

/// A drawn load step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadDraw {
    /// Size of the step.
    pub force: LoadForce,
    /// Time of the step in seconds.
    pub time_s: f64,
}

/// Everything drawn for one run; every controller of the study runs on the same sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Run index in `0..runs`.
    pub index: u64,
    /// The seven `ParameterScaling` factors in [`ScalingFactor::ALL`] order (1.0 when not uncertain).
    pub factors: [f64; 7],
    /// The load step, when the study draws one.
    pub load: Option<LoadDraw>,
}

impl Sample {
    /// The factor `f`.
    pub fn factor(&self, f: ScalingFactor) -> f64 {
        self.factors[f as usize]
    }
}

/// Draws samples of a validated [`MonteCarloSpec`] for one seed.
#[derive(Clone, Debug)]
pub struct Sampler {
    spec: MonteCarloSpec,
    seed: u64,
}

impl Sampler {
    /// A sampler for `spec` (which must have passed [`MonteCarloSpec::validate`]).
    pub fn new(spec: MonteCarloSpec, seed: u64) -> Self {
        Self { spec, seed }
    }

    /// The study seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The spec.
    pub fn spec(&self) -> &MonteCarloSpec {
        &self.spec
    }

    /// The sample of run `index`: a pure function of `(seed, index)`.
    pub fn sample(&self, index: u64) -> Sample {
        let mut factors = [1.0; 7];
        for (slot, f) in ScalingFactor::ALL.into_iter().enumerate() {
            if let Some(d) = self.spec.parameters.get(f) {
                factors[slot] = d.draw(&mut run_rng(self.seed, index, slot as u64));
            }
        }
        let load = self.spec.load_step.as_ref().map(|ls| {
            let time_s = ls
                .time_s
                .draw(&mut run_rng(self.seed, index, SLOT_LOAD_TIME));
            let mut rng = run_rng(self.seed, index, SLOT_LOAD_FORCE);
            let force = match (&ls.force_fraction, &ls.force_n) {
                (Some(d), _) => LoadForce::FractionOfMax(d.draw(&mut rng)),
                (None, Some(d)) => LoadForce::Newtons(d.draw(&mut rng)),
                (None, None) => LoadForce::Newtons(0.0),
            };
            LoadDraw { force, time_s }
        });
        Sample {
            index,
            factors,
            load,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{LoadStepSpec, Parameters};

    fn moments(xs: &[f64]) -> (f64, f64) {
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    fn draws(d: &Distribution, n: u64) -> Vec<f64> {
        (0..n).map(|i| d.draw(&mut run_rng(42, i, 0))).collect()
    }

    const N: u64 = 40_000;

    #[test]
    fn uniform_mean_and_std() {
        let xs = draws(
            &Distribution::Uniform {
                low: 0.8,
                high: 1.2,
            },
            N,
        );
        let (m, s) = moments(&xs);
        let sd = 0.4 / 12f64.sqrt(); // (b − a)/√12
        assert!((m - 1.0).abs() < 4.0 * sd / (N as f64).sqrt(), "{m}");
        assert!((s - sd).abs() < 0.01 * sd, "{s}");
        assert!(xs.iter().all(|&x| (0.8..=1.2).contains(&x)));
    }

    #[test]
    fn normal_mean_and_std() {
        let xs = draws(
            &Distribution::Normal {
                mean: 2.0,
                std: 0.5,
                low: None,
                high: None,
            },
            N,
        );
        let (m, s) = moments(&xs);
        assert!((m - 2.0).abs() < 4.0 * 0.5 / (N as f64).sqrt(), "{m}");
        assert!((s - 0.5).abs() < 0.015, "{s}");
    }

    #[test]
    fn truncated_normal_mean_matches_closed_form() {
        // Standard normal truncated to [0, ∞) (half-normal): mean √(2/π), var 1 − 2/π.
        let xs = draws(
            &Distribution::Normal {
                mean: 0.0,
                std: 1.0,
                low: Some(0.0),
                high: None,
            },
            N,
        );
        let (m, s) = moments(&xs);
        let m_ref = (2.0 / std::f64::consts::PI).sqrt();
        let s_ref = (1.0 - 2.0 / std::f64::consts::PI).sqrt();
        assert!(
            (m - m_ref).abs() < 4.0 * s_ref / (N as f64).sqrt(),
            "{m} vs {m_ref}"
        );
        assert!((s - s_ref).abs() < 0.01, "{s} vs {s_ref}");
        assert!(xs.iter().all(|&x| x >= 0.0));
        // Upper-tail truncation far out still lands inside the interval.
        let far = draws(
            &Distribution::Normal {
                mean: 0.0,
                std: 1.0,
                low: Some(6.0),
                high: Some(7.0),
            },
            100,
        );
        assert!(far.iter().all(|&x| (6.0..=7.0).contains(&x)), "{far:?}");
    }

    #[test]
    fn log_normal_mean_is_exp_mu_plus_half_sigma_squared() {
        let (median, sigma): (f64, f64) = (1.5, 0.3);
        let xs = draws(
            &Distribution::LogNormal {
                median,
                sigma,
                low: None,
                high: None,
            },
            N,
        );
        let (m, s) = moments(&xs);
        let m_ref = (median.ln() + sigma * sigma / 2.0).exp();
        let s_ref = m_ref * ((sigma * sigma).exp() - 1.0).sqrt();
        assert!(
            (m - m_ref).abs() < 4.0 * s_ref / (N as f64).sqrt(),
            "{m} vs {m_ref}"
        );
        assert!((s - s_ref).abs() < 0.02 * s_ref, "{s} vs {s_ref}");
    }

    #[test]
    fn degenerate_distributions_return_their_centre() {
        let mut rng = run_rng(1, 2, 3);
        assert_eq!(
            Distribution::Normal {
                mean: 1.1,
                std: 0.0,
                low: None,
                high: None
            }
            .draw(&mut rng),
            1.1
        );
        assert_eq!(
            Distribution::LogNormal {
                median: 0.7,
                sigma: 0.0,
                low: None,
                high: None
            }
            .draw(&mut rng),
            0.7
        );
        assert_eq!(Distribution::Fixed { value: 3.0 }.draw(&mut rng), 3.0);
    }

    fn spec() -> MonteCarloSpec {
        MonteCarloSpec {
            parameters: Parameters {
                bulk_modulus: Some(Distribution::Uniform {
                    low: 0.8,
                    high: 1.2,
                }),
                mass: Some(Distribution::Uniform {
                    low: 0.5,
                    high: 1.5,
                }),
                ..Parameters::default()
            },
            load_step: Some(LoadStepSpec {
                force_fraction: Some(Distribution::Uniform {
                    low: 0.0,
                    high: 0.3,
                }),
                force_n: None,
                time_s: Distribution::Fixed { value: 1.0 },
            }),
            ..MonteCarloSpec::default()
        }
    }

    #[test]
    fn a_sample_depends_only_on_seed_and_index() {
        let s = Sampler::new(spec(), 7);
        let forward: Vec<Sample> = (0..50).map(|i| s.sample(i)).collect();
        let backward: Vec<Sample> = (0..50).rev().map(|i| s.sample(i)).collect();
        assert!(forward.iter().eq(backward.iter().rev()));
        assert_ne!(s.sample(0), s.sample(1));
        assert_ne!(Sampler::new(spec(), 8).sample(0), s.sample(0));
        assert_eq!(s.sample(3).factor(ScalingFactor::SupplyPressure), 1.0);
    }

    #[test]
    fn changing_one_quantity_leaves_the_others_alone() {
        let a = Sampler::new(spec(), 7);
        let mut sp = spec();
        sp.parameters.bulk_modulus = Some(Distribution::Normal {
            mean: 1.0,
            std: 0.05,
            low: Some(0.5),
            high: None,
        });
        sp.parameters.stiffness = Some(Distribution::Uniform {
            low: 0.9,
            high: 1.1,
        });
        let b = Sampler::new(sp, 7);
        for i in 0..20 {
            assert_eq!(
                a.sample(i).factor(ScalingFactor::Mass),
                b.sample(i).factor(ScalingFactor::Mass)
            );
            assert_eq!(a.sample(i).load, b.sample(i).load);
            assert_ne!(
                a.sample(i).factor(ScalingFactor::BulkModulus),
                b.sample(i).factor(ScalingFactor::BulkModulus)
            );
        }
    }

    #[test]
    fn open_unit_is_strictly_inside() {
        struct Const(u64);
        impl RngCore for Const {
            fn next_u32(&mut self) -> u32 {
                self.0 as u32
            }
            fn next_u64(&mut self) -> u64 {
                self.0
            }
            fn fill_bytes(&mut self, _: &mut [u8]) {}
            fn try_fill_bytes(&mut self, _: &mut [u8]) -> Result<(), rand::Error> {
                Ok(())
            }
        }
        assert!(open_unit(&mut Const(0)) > 0.0);
        assert!(open_unit(&mut Const(u64::MAX)) < 1.0);
    }
}
