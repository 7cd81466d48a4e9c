//! The plants a candidate is judged on: the nominal plant, a Monte Carlo sample of a study's
//! `[montecarlo.parameters]`, or the confidence intervals of an identification (`fit.csv`).
//!
//! Plant `i` is a pure function of `(seed, i)`, so every candidate meets the same plants
//! (common random numbers: the comparison between candidates is paired). The out-of-sample
//! plants are drawn with another seed.

use std::path::Path;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use vscpid_identify::params::ParameterSpace;
use vscpid_sim::scenario::Scenario;
use vscpid_study::sampling::Sampler;
use vscpid_study::sim::scenario_for_sample;
use vscpid_study::spec::MonteCarloSpec;

use crate::error::TuneError;

/// One identified parameter: its key, estimate and standard error.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifiedParameter {
    /// The scenario key (`plant.twochamber.bulk_modulus_pa`).
    pub key: String,
    /// The estimate.
    pub estimate: f64,
    /// Its standard error (`NaN`: fixed at the estimate).
    pub std_error: f64,
}

/// Where the plants come from.
#[derive(Clone, Debug)]
pub enum PlantSpread {
    /// The scenario's plant alone.
    Nominal,
    /// The distributions of a study file's `[montecarlo]` tables.
    Study(Box<MonteCarloSpec>),
    /// An identification: each parameter normal about its estimate with its standard error,
    /// truncated at ±3 standard errors and at 0.
    Identified(Vec<IdentifiedParameter>),
}

impl PlantSpread {
    /// Reads an identification's `fit.csv` (`parameter, unit, start, estimate, std_error, …`).
    ///
    /// # Errors
    /// [`TuneError::File`] naming the file for an unreadable file, a missing column or a value
    /// that is not a number.
    pub fn from_fit_csv(path: &Path) -> Result<Self, TuneError> {
        let file = path.display().to_string();
        let err = |m: String| TuneError::File {
            file: file.clone(),
            message: m,
        };
        let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot read: {e}")))?;
        if !meta.is_file() || meta.len() > 1 << 20 {
            return Err(err(
                "not a regular file of at most 1 MiB (an identification's fit.csv)".into(),
            ));
        }
        let mut rdr = csv::Reader::from_path(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let headers = rdr.headers().map_err(|e| err(e.to_string()))?.clone();
        let col = |name: &str| {
            headers
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| err(format!("no column `{name}` (an identification's fit.csv has parameter, estimate, std_error)")))
        };
        let (ck, ce, cs) = (col("parameter")?, col("estimate")?, col("std_error")?);
        let mut out = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| err(e.to_string()))?;
            let line = i + 2;
            let num = |c: usize, what: &str| -> Result<f64, TuneError> {
                let s = rec.get(c).unwrap_or("").trim();
                if s.is_empty() && what == "std_error" {
                    return Ok(f64::NAN);
                }
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| err(format!("line {line}: {what} `{s}` is not a finite number")))
            };
            out.push(IdentifiedParameter {
                key: rec.get(ck).unwrap_or("").to_string(),
                estimate: num(ce, "estimate")?,
                std_error: num(cs, "std_error")?,
            });
        }
        if out.is_empty() {
            return Err(err("no parameter rows".into()));
        }
        Ok(Self::Identified(out))
    }
}

/// `n` plants of `base` (one for [`PlantSpread::Nominal`]), plant `i` from `(seed, i)`.
///
/// # Errors
/// [`TuneError::Identify`] when an identified key is not a parameter of `base`'s plant.
pub fn plants(
    base: &Scenario,
    spread: &PlantSpread,
    n: usize,
    seed: u64,
) -> Result<Vec<Scenario>, TuneError> {
    match spread {
        PlantSpread::Nominal => Ok(vec![base.clone()]),
        PlantSpread::Study(spec) => {
            let sampler = Sampler::new((**spec).clone(), seed);
            Ok((0..n as u64)
                .map(|i| scenario_for_sample(base, &sampler.sample(i), seed))
                .collect())
        }
        PlantSpread::Identified(params) => {
            let keys: Vec<String> = params.iter().map(|p| p.key.clone()).collect();
            let space = ParameterSpace::new(base, &keys, &Default::default(), &Default::default())?;
            let normal = Normal::new(0.0, 1.0).expect("unit normal");
            (0..n as u64)
                .map(|i| {
                    let values: Vec<f64> = params
                        .iter()
                        .enumerate()
                        .map(|(k, p)| {
                            if !p.std_error.is_finite() || p.std_error <= 0.0 {
                                return p.estimate;
                            }
                            let mut rng = vscpid_study::sampling::run_rng(seed, i, 1000 + k as u64);
                            let z: f64 = loop {
                                let z: f64 = normal.sample(&mut rng);
                                if z.abs() <= 3.0 {
                                    break z;
                                }
                            };
                            (p.estimate + z * p.std_error).max(0.0)
                        })
                        .collect();
                    Ok(space.scenario_at(&values)?)
                })
                .collect()
        }
    }
}

/// The spread's nominal plant: the identified estimates written into `base`, or `base`.
///
/// # Errors
/// [`TuneError::Identify`] when an identified key is not a parameter of `base`'s plant.
pub fn center(base: &Scenario, spread: &PlantSpread) -> Result<Scenario, TuneError> {
    match spread {
        PlantSpread::Identified(params) => {
            let keys: Vec<String> = params.iter().map(|p| p.key.clone()).collect();
            let space = ParameterSpace::new(base, &keys, &Default::default(), &Default::default())?;
            let values: Vec<f64> = params.iter().map(|p| p.estimate).collect();
            Ok(space.scenario_at(&values)?)
        }
        _ => Ok(base.clone()),
    }
}

/// The seed of the out-of-sample plants of a tuning seeded with `seed`.
pub fn out_of_sample_seed(seed: u64) -> u64 {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x6f75_745f_6f66_5f73);
    rand::RngCore::next_u64(&mut rng)
}
