//! The sample-rate convergence study of a scenario (`docs/scenarios.md`).

use super::prepared::PreparedScenario;
use super::schema::Scenario;
use crate::error::SimError;
use crate::metrics::MetricNeeds;
use crate::observer::{Observer, SampleRecord};

/// Keeps the true position of every sample.
struct PositionRecorder(Vec<f64>);

impl Observer for PositionRecorder {
    fn on_sample(&mut self, sample: &SampleRecord) {
        self.0.push(sample.plant.position_m);
    }
}

/// Sample-rate convergence study: reruns every controller of `scenario` at the scenario's rate
/// `r` and at `2r`, `4r`, … (`doublings` times, substeps unchanged) and reports, for each rate
/// `r_i`, the largest `|y_{r_i}(t) - y_{2 r_i}(t)|` over the common sample instants of rate `r_i`
/// and over all controllers: `(r_i, max_abs_diff_m)`. The whole sampled-data loop (controller
/// included) changes with the rate, so this measures how close the discrete loop at `r_i` is to
/// its fast-sampling limit.
///
/// # Errors
/// The first run's error.
pub fn convergence_study(
    scenario: &Scenario,
    doublings: usize,
) -> Result<Vec<(f64, f64)>, SimError> {
    // Not `with_capacity(doublings)`: `doublings` is caller data, and every rate past the
    // scenario limit (`sample.rate_hz <= 1e6`) is an error anyway.
    let mut out = Vec::new();
    // One prepared scenario per rate (the controllers and the CSV reference built once each).
    let prepare = |rate: f64| -> Result<PreparedScenario, SimError> {
        let mut s = scenario.clone();
        s.sample.rate_hz = rate;
        PreparedScenario::new(&s)
    };
    let positions = |prepared: &PreparedScenario, index: usize| -> Result<Vec<f64>, SimError> {
        // Only the positions (8 bytes a sample), not whole `SampleRecord`s.
        let mut rec = PositionRecorder(Vec::new());
        prepared.run(index, MetricNeeds::CORE, &mut [&mut rec])?;
        Ok(rec.0)
    };
    for i in 0..doublings {
        let rate = scenario.sample.rate_hz * 2f64.powi(i32::try_from(i).unwrap_or(i32::MAX));
        let mut worst: f64 = 0.0;
        if !scenario.controllers.is_empty() {
            let (cs, fs) = (prepare(rate)?, prepare(2.0 * rate)?);
            for c in 0..scenario.controllers.len() {
                let coarse = positions(&cs, c)?;
                let fine = positions(&fs, c)?;
                for (k, y) in coarse.iter().enumerate() {
                    if let Some(yf) = fine.get(2 * k) {
                        worst = worst.max((y - yf).abs());
                    }
                }
            }
        }
        out.push((rate, worst));
    }
    Ok(out)
}

/// How much one controller's run changes under a finer discretisation
/// ([`convergence_check`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceDelta {
    /// The largest `|y_fine(t) − y(t)|` over the common sample instants (m).
    pub max_abs_position_m: f64,
    /// `RMSE_fine − RMSE` of the tracking error (m).
    pub rmse_change_m: f64,
}

/// The convergence check of one controller of a scenario ([`convergence_check`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ConvergenceRow {
    /// The controller's display name.
    pub controller: String,
    /// The RMSE of the tracking error at the scenario's own step and rate (m).
    pub rmse_m: f64,
    /// The integration step halved: twice the `substeps` in sampled mode, `rtol` and `atol`
    /// divided by 32 in continuous mode (DOPRI5's error is fifth order in the step).
    pub step_halved: ConvergenceDelta,
    /// The control rate doubled (`substeps` unchanged, so the step halves too).
    pub rate_doubled: ConvergenceDelta,
}

/// The user's check of a scenario's discretisation: reruns every controller with the
/// integration step halved and with the control rate doubled, and reports how far the position
/// and the tracking RMSE move. A change that is small against the tolerances of interest says
/// that the scenario's step and rate resolve the result; the rate row also measures the
/// sampled-data loop's own dependence on its rate (the controller changes with it).
///
/// # Errors
/// The first run's error other than a diverged state (which gives NaN changes); a halved step past the scenario limits (`substeps <= 1000`,
/// `rtol >= 1e-14`, `atol >= 1e-18`) or a doubled rate past `rate_hz <= 1e6` is the validation
/// error naming that key.
pub fn convergence_check(scenario: &Scenario) -> Result<Vec<ConvergenceRow>, SimError> {
    let base = PreparedScenario::new(scenario)?;
    let mut fine_step = scenario.clone();
    match fine_step.sample.mode {
        super::schema::SampleMode::Sampled => fine_step.sample.substeps *= 2,
        super::schema::SampleMode::Continuous => {
            fine_step.sample.rtol /= 32.0;
            fine_step.sample.atol /= 32.0;
        }
    }
    let fine_step = PreparedScenario::new(&fine_step)?;
    let mut fast = scenario.clone();
    fast.sample.rate_hz *= 2.0;
    let fast = PreparedScenario::new(&fast)?;
    // A run whose state left the finite numbers gives NaN changes (the check says "did not
    // converge"), not an error for the whole scenario.
    let run = |p: &PreparedScenario, index: usize| -> Result<(Vec<f64>, f64), SimError> {
        let mut rec = PositionRecorder(Vec::new());
        match p.run(index, MetricNeeds::CORE, &mut [&mut rec]) {
            Ok(summary) => Ok((rec.0, summary.metrics.rmse_m)),
            Err(SimError::NonFinite { .. }) => Ok((vec![f64::NAN], f64::NAN)),
            Err(e) => Err(e),
        }
    };
    let delta = |(y, r): &(Vec<f64>, f64), (yf, rf): &(Vec<f64>, f64), stride: usize| {
        let mut worst: f64 = 0.0;
        for (k, v) in y.iter().enumerate() {
            if let Some(f) = yf.get(stride * k) {
                // A NaN position (a diverged run) makes the change NaN, not 0.
                let d = (v - f).abs();
                worst = if d.is_nan() { f64::NAN } else { worst.max(d) };
            }
        }
        ConvergenceDelta {
            max_abs_position_m: worst,
            rmse_change_m: rf - r,
        }
    };
    (0..scenario.controllers.len())
        .map(|c| {
            let b = run(&base, c)?;
            let s = run(&fine_step, c)?;
            let f = run(&fast, c)?;
            Ok(ConvergenceRow {
                controller: scenario.controllers[c].name(),
                rmse_m: b.1,
                step_halved: delta(&b, &s, 1),
                rate_doubled: delta(&b, &f, 2),
            })
        })
        .collect()
}
