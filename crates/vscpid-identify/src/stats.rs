//! Statistics at the optimum: the covariance `s²·(JᵀJ)⁻¹`, standard errors, 95 % confidence
//! intervals (Student's t), the correlation matrix; fit percentages and residual whiteness.

use nalgebra::DMatrix;
use rayon::prelude::*;
use statrs::distribution::{ChiSquared, ContinuousCDF, StudentsT};

use crate::model::FitModel;

/// The relative step of the central differences of the final Jacobian.
pub const JACOBIAN_STEP: f64 = 1e-5;

/// The linearised statistics of an estimate.
#[derive(Clone, Debug)]
pub struct Covariance {
    /// The Jacobian of the weighted residuals with respect to each parameter (m × p).
    pub jacobian: DMatrix<f64>,
    /// `s² = Σr²/(m − p − k)` of the weighted residuals (about 1 when the noise levels are right).
    pub s2: f64,
    /// Degrees of freedom `m − p − k` (`k` position offsets of the re-anchoring).
    pub dof: usize,
    /// `s²·(JᵀJ)⁻¹`, `None` when `JᵀJ` is singular to working precision.
    pub covariance: Option<DMatrix<f64>>,
    /// The two-sided 95 % quantile of Student's t with `dof` degrees of freedom.
    pub t95: f64,
    /// The smallest singular value of the column-normalised Jacobian over its largest.
    pub conditioning: f64,
    /// The singular vector of the smallest singular value (column-normalised coordinates).
    pub weakest_direction: Vec<f64>,
}

impl Covariance {
    /// Standard errors (`NaN` where not determined).
    pub fn std_errors(&self) -> Vec<f64> {
        let p = self.jacobian.ncols();
        match &self.covariance {
            Some(c) => (0..p)
                .map(|i| {
                    if c[(i, i)] >= 0.0 {
                        c[(i, i)].sqrt()
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
            None => vec![f64::NAN; p],
        }
    }

    /// The correlation matrix (`NaN` where not determined).
    pub fn correlation(&self) -> Vec<Vec<f64>> {
        let p = self.jacobian.ncols();
        let se = self.std_errors();
        (0..p)
            .map(|i| {
                (0..p)
                    .map(|j| match &self.covariance {
                        Some(c) if i == j => 1.0,
                        Some(c) => (c[(i, j)] / (se[i] * se[j])).clamp(-1.0, 1.0),
                        None => f64::NAN,
                    })
                    .collect()
            })
            .collect()
    }
}

/// The statistics of `estimate` (weights `sigma`): a central-difference Jacobian in the
/// parameters themselves (relative step [`JACOBIAN_STEP`], each column in parallel).
pub fn covariance(model: &FitModel, estimate: &[f64], sigma: &[f64; 4]) -> Covariance {
    let p = estimate.len();
    let r0 = model.weighted_residuals(estimate, sigma);
    let m = r0.len();
    let columns: Vec<Vec<f64>> = (0..p)
        .into_par_iter()
        .map(|j| {
            let par = &model.space.params()[j];
            let scale = estimate[j].abs().max(1e-3 * (par.upper - par.lower).abs());
            let mut h = JACOBIAN_STEP * scale;
            // Keep both evaluation points inside the bounds.
            h = h.min((par.upper - estimate[j]).max(0.0).max(1e-300));
            h = h.min((estimate[j] - par.lower).max(0.0).max(1e-300));
            let mut up = estimate.to_vec();
            let mut down = estimate.to_vec();
            up[j] += h;
            down[j] -= h;
            let ru = model.weighted_residuals(&up, sigma);
            let rd = model.weighted_residuals(&down, sigma);
            ru.iter()
                .zip(&rd)
                .map(|(a, b)| (a - b) / (2.0 * h))
                .collect()
        })
        .collect();
    let mut jac = DMatrix::zeros(m, p);
    for (j, col) in columns.iter().enumerate() {
        jac.column_mut(j).copy_from_slice(col);
    }
    let ssr: f64 = r0.iter().map(|r| r * r).sum();
    let dof = m.saturating_sub(p + model.nuisance_count()).max(1);
    let s2 = ssr / dof as f64;
    // Column-normalised Jacobian for the conditioning and the weakest direction.
    let norms: Vec<f64> = (0..p).map(|j| jac.column(j).norm()).collect();
    let mut jn = jac.clone();
    for (j, n) in norms.iter().enumerate() {
        if *n > 0.0 {
            jn.column_mut(j).unscale_mut(*n);
        }
    }
    let svd = jn.svd(false, true);
    let sv = svd.singular_values.clone();
    let (imax, imin) = (sv.imax(), sv.imin());
    let conditioning = if sv[imax] > 0.0 {
        sv[imin] / sv[imax]
    } else {
        0.0
    };
    let weakest_direction = svd
        .v_t
        .as_ref()
        .map(|vt| vt.row(imin).iter().copied().collect())
        .unwrap_or_else(|| vec![0.0; p]);
    let jtj = jac.transpose() * &jac;
    let covariance = if conditioning > 1e-10 && norms.iter().all(|n| *n > 0.0) {
        jtj.try_inverse().map(|inv| inv * s2)
    } else {
        None
    };
    let t95 = StudentsT::new(0.0, 1.0, dof as f64)
        .map(|t| t.inverse_cdf(0.975))
        .unwrap_or(1.959_963_984_540_054);
    Covariance {
        jacobian: jac,
        s2,
        dof,
        covariance,
        t95,
        conditioning,
        weakest_direction,
    }
}

/// MATLAB `compare`'s fit: `100·(1 − ‖y − ŷ‖/‖y − ȳ‖)` (%); `NaN` for a constant signal.
pub fn fit_percent(measured: &[f64], model: &[f64]) -> f64 {
    let n = measured.len() as f64;
    let mean = measured.iter().sum::<f64>() / n;
    let err: f64 = measured
        .iter()
        .zip(model)
        .map(|(y, m)| (y - m) * (y - m))
        .sum::<f64>()
        .sqrt();
    let spread: f64 = measured
        .iter()
        .map(|y| (y - mean) * (y - mean))
        .sum::<f64>()
        .sqrt();
    if spread > 0.0 {
        100.0 * (1.0 - err / spread)
    } else {
        f64::NAN
    }
}

/// Root mean square of `measured − model`.
pub fn rmse(measured: &[f64], model: &[f64]) -> f64 {
    let n = measured.len() as f64;
    (measured
        .iter()
        .zip(model)
        .map(|(y, m)| (y - m) * (y - m))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// Lags of the whiteness test.
pub const WHITENESS_LAGS: usize = 25;

/// The autocorrelation of residuals at lags `1..=WHITENESS_LAGS`.
#[derive(Clone, Debug, PartialEq)]
pub struct Whiteness {
    /// The autocorrelation at lag 1.
    pub lag1: f64,
    /// The largest |autocorrelation| over the lags.
    pub max_abs: f64,
    /// The fraction of lags outside the 95 % band `±1.96/√N` of white noise.
    pub outside_fraction: f64,
    /// The p-value of the Ljung–Box statistic `Q = N(N+2) Σ ρ_k²/(N−k)` over the lags,
    /// χ² with [`WHITENESS_LAGS`] degrees of freedom for white residuals.
    pub ljung_box_p: f64,
}

/// The Ljung–Box p-value below which residuals are reported as not white.
pub const WHITENESS_P: f64 = 0.01;

impl Whiteness {
    /// Whether the residuals look white: the Ljung–Box test does not reject whiteness at the
    /// 1 % level (white residuals are reported as not white in 1 % of records).
    pub fn is_white(&self) -> bool {
        self.ljung_box_p.is_nan() || self.ljung_box_p >= WHITENESS_P
    }
}

/// The residual autocorrelation of `r`.
pub fn whiteness(r: &[f64]) -> Whiteness {
    let n = r.len();
    let mean = r.iter().sum::<f64>() / n as f64;
    let c0: f64 = r.iter().map(|v| (v - mean) * (v - mean)).sum();
    let band = 1.96 / (n as f64).sqrt();
    let mut lag1 = 0.0;
    let mut max_abs = 0.0f64;
    let mut outside = 0;
    let mut q = 0.0;
    let lags = WHITENESS_LAGS.min(n.saturating_sub(1));
    for lag in 1..=lags {
        let c: f64 = (0..n - lag)
            .map(|i| (r[i] - mean) * (r[i + lag] - mean))
            .sum();
        let rho = if c0 > 0.0 { c / c0 } else { 0.0 };
        if lag == 1 {
            lag1 = rho;
        }
        max_abs = max_abs.max(rho.abs());
        if rho.abs() > band {
            outside += 1;
        }
        q += rho * rho / (n - lag) as f64;
    }
    let q = n as f64 * (n as f64 + 2.0) * q;
    let ljung_box_p = ChiSquared::new(lags.max(1) as f64).map_or(f64::NAN, |c| 1.0 - c.cdf(q));
    Whiteness {
        lag1,
        max_abs,
        outside_fraction: outside as f64 / WHITENESS_LAGS as f64,
        ljung_box_p,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn fit_percent_is_matlab_compare_s() {
        let y = [1.0, 2.0, 3.0];
        assert_eq!(fit_percent(&y, &y), 100.0);
        // ŷ = ȳ gives 0 %.
        assert!(fit_percent(&y, &[2.0, 2.0, 2.0]).abs() < 1e-12);
        // ‖y − ŷ‖ = 0.5·‖y − ȳ‖ gives 50 %.
        let spread = 2f64.sqrt();
        let m = [1.0 + 0.5 * spread, 2.0, 3.0];
        assert!((fit_percent(&y, &m) - 50.0).abs() < 1e-12);
    }

    #[test]
    fn white_noise_is_white_and_a_random_walk_is_not() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let normal = Normal::new(0.0, 1.0).unwrap();
        let e: Vec<f64> = (0..5000).map(|_| normal.sample(&mut rng)).collect();
        assert!(whiteness(&e).is_white(), "{:?}", whiteness(&e));
        let walk: Vec<f64> = e
            .iter()
            .scan(0.0, |s, v| {
                *s += v;
                Some(*s)
            })
            .collect();
        let w = whiteness(&walk);
        assert!(!w.is_white() && w.lag1 > 0.9, "{w:?}");
    }
}
