//! The fit: Levenberg–Marquardt (the `levenberg-marquardt` crate) on the weighted output-error
//! residuals, from several starts, with the noise levels re-estimated from the residuals.
//!
//! 1. Each signal's residual is divided by its noise standard deviation `σ_j`: given by the
//!    user, or first 1 % of the signal's spread and then re-estimated as the root mean square
//!    of its residuals at the optimum (the maximum-likelihood estimate for independent
//!    Gaussian noise), after which the fit is resumed from the optimum, until the `σ_j` change
//!    by less than 2 % (at most three rounds).
//! 2. The optimiser works in the bounded internal coordinates of [`crate::params`]; the
//!    Jacobian is a forward difference (relative step `1e-6` of the internal range), its
//!    columns computed in parallel.
//! 3. `starts` starts: the user's start, and the `starts − 1` lowest-cost points of a
//!    screened spread around it (16 per start, a Halton sequence shifted by the seed, a factor
//!    of 4 either way inside the bounds). Each gets a short run, the best is run to
//!    convergence.

use std::collections::BTreeMap;

use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::{storage::Owned, DMatrix, DVector, Dyn};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::model::FitModel;
use crate::record::Signal;

/// Progress of a fit, for a front end's progress line.
#[derive(Clone, Debug, PartialEq)]
pub struct Progress {
    /// What runs: `start 2/4`, `noise round 2`, `statistics`, `validation`.
    pub stage: String,
    /// Model replays so far.
    pub replays: usize,
    /// The best cost so far (sum of squared weighted residuals).
    pub best_cost: f64,
}

/// The outcome of one start.
#[derive(Clone, Debug, PartialEq)]
pub struct StartOutcome {
    /// The start values.
    pub start: Vec<f64>,
    /// The values reached.
    pub estimate: Vec<f64>,
    /// Half the sum of squared weighted residuals there (the optimiser's objective).
    pub cost: f64,
    /// Why the optimiser stopped.
    pub termination: String,
    /// Residual evaluations.
    pub evaluations: usize,
}

struct Problem<'a> {
    model: &'a FitModel<'a>,
    sigma: [f64; 4],
    q: DVector<f64>,
    r: DVector<f64>,
    replays: &'a std::sync::atomic::AtomicUsize,
}

impl Problem<'_> {
    fn residuals_at(&self, q: &[f64]) -> Vec<f64> {
        self.replays
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let p = self.model.space.from_internal(q);
        self.model.weighted_residuals(&p, &self.sigma)
    }
}

/// Forward-difference step of an internal coordinate.
const FD_STEP: f64 = 1e-6;

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, q: &DVector<f64>) {
        self.q.copy_from(q);
        self.r = DVector::from_vec(self.residuals_at(q.as_slice()));
    }

    fn params(&self) -> DVector<f64> {
        self.q.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        Some(self.r.clone())
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let n = self.q.len();
        let m = self.r.len();
        let columns: Vec<Vec<f64>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let mut q = self.q.as_slice().to_vec();
                q[j] += FD_STEP;
                let r = self.residuals_at(&q);
                r.iter()
                    .zip(self.r.iter())
                    .map(|(a, b)| (a - b) / FD_STEP)
                    .collect()
            })
            .collect();
        let mut jac = DMatrix::zeros(m, n);
        for (j, col) in columns.iter().enumerate() {
            jac.column_mut(j).copy_from_slice(col);
        }
        Some(jac)
    }
}

fn termination_text(t: &TerminationReason) -> String {
    match t {
        TerminationReason::Converged { .. } => "converged".into(),
        TerminationReason::Orthogonal => "converged (gradient orthogonal)".into(),
        TerminationReason::ResidualsZero => "residuals zero".into(),
        TerminationReason::LostPatience => "iteration limit".into(),
        TerminationReason::NoImprovementPossible(w) => format!("no further improvement ({w})"),
        other => format!("{other:?}"),
    }
}

/// Runs the optimiser from `start` with weights `sigma`, at most `patience` evaluations per
/// parameter.
pub fn minimise(
    model: &FitModel,
    start: &[f64],
    sigma: [f64; 4],
    patience: usize,
    replays: &std::sync::atomic::AtomicUsize,
) -> StartOutcome {
    let q0 = DVector::from_vec(model.space.to_internal(start));
    let mut problem = Problem {
        model,
        sigma,
        q: q0.clone(),
        r: DVector::zeros(0),
        replays,
    };
    problem.set_params(&q0);
    let (problem, report) = LevenbergMarquardt::new()
        .with_ftol(1e-7)
        .with_xtol(1e-7)
        .with_gtol(1e-9)
        .with_patience(patience)
        .minimize(problem);
    let estimate = model.space.from_internal(problem.q.as_slice());
    let cost = 0.5 * problem.r.norm_squared();
    StartOutcome {
        start: start.to_vec(),
        estimate,
        cost,
        termination: termination_text(&report.termination),
        evaluations: report.number_of_evaluations,
    }
}

/// Candidates screened per extra start.
pub const SCREENED_PER_START: usize = 16;

/// The half-width of the spread of starts around the user's start, in the bounded
/// coordinate: a factor of 4 either way for a log-scaled parameter, a quarter of the bounds
/// for a linear one.
pub fn spread_half_width(p: &crate::params::FitParameter) -> f64 {
    if p.log_scale {
        4f64.ln()
    } else {
        (p.upper - p.lower) / 4.0
    }
}

/// The `k`-th point (`k >= 1`) of a deterministic spread around the user's start, inside the
/// bounds: the Halton point `k` (bases 2, 3, 5, …) shifted modulo 1 by a seeded random vector,
/// mapped onto `[c − w, c + w] ∩ [a, b]` of each bounded coordinate `c`
/// ([`spread_half_width`]).
pub fn spread_start(model: &FitModel, k: usize, seed: u64) -> Vec<f64> {
    const PRIMES: [usize; 12] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    model
        .space
        .params()
        .iter()
        .enumerate()
        .map(|(d, p)| {
            let shift: f64 = rng.gen();
            let u = (halton(k, PRIMES[d % PRIMES.len()]) + shift).fract();
            let coord = |v: f64| if p.log_scale { v.ln() } else { v };
            let (a, b) = (coord(p.lower), coord(p.upper));
            let w = spread_half_width(p);
            let c0 = coord(p.start);
            let (lo, hi) = ((c0 - w).max(a), (c0 + w).min(b));
            let c = lo + (hi - lo) * u;
            let v = if p.log_scale { c.exp() } else { c };
            v.clamp(p.lower, p.upper)
        })
        .collect()
}

/// The `n − 1` best of `SCREENED_PER_START·(n − 1)` spread points by their cost with weights
/// `sigma` (each one model replay, in parallel).
pub fn screened_starts(
    model: &FitModel,
    n: usize,
    seed: u64,
    sigma: &[f64; 4],
    replays: &std::sync::atomic::AtomicUsize,
) -> Vec<Vec<f64>> {
    if n <= 1 {
        return Vec::new();
    }
    let mut scored: Vec<(f64, Vec<f64>)> = (1..=SCREENED_PER_START * (n - 1))
        .into_par_iter()
        .map(|k| {
            let p = spread_start(model, k, seed);
            replays.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let cost: f64 = model
                .weighted_residuals(&p, sigma)
                .iter()
                .map(|r| r * r)
                .sum();
            (cost, p)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored.into_iter().take(n - 1).map(|(_, p)| p).collect()
}

fn halton(mut i: usize, base: usize) -> f64 {
    let (mut f, mut r) = (1.0, 0.0);
    while i > 0 {
        f /= base as f64;
        r += f * (i % base) as f64;
        i /= base;
    }
    r
}

/// Initial noise levels: the given ones, else 1 % of each signal's standard deviation over the
/// fit records (a floor of `1e-12` of its scale).
pub fn initial_sigma(model: &FitModel, given: &BTreeMap<Signal, f64>) -> [f64; 4] {
    let mut out = [1.0; 4];
    for s in Signal::ALL {
        if let Some(v) = given.get(&s) {
            out[s as usize] = *v;
            continue;
        }
        let values: Vec<f64> = model
            .records
            .iter()
            .filter_map(|r| r.output(s))
            .flatten()
            .copied()
            .collect();
        if values.is_empty() {
            continue;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n).sqrt();
        let scale = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        out[s as usize] = (0.01 * sd).max(1e-12 * scale).max(f64::MIN_POSITIVE);
    }
    out
}
