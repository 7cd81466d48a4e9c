//! Streaming tracking metrics (O(1) memory except a small fixed ring buffer for the reversal
//! roughness window).
//!
//! Feed one [`MetricsSample`] per controller sample, in time order, then call
//! [`MetricsAccumulator::finish`]. The error is `e = y - x1d` (eq. (4)).
//!
//! Definitions (all stated so they can be checked by hand):
//! * **RMSE**, **max |e|**: over the samples.
//! * **IAE** `∫|e|dt`, **ISE** `∫e²dt`, **ITAE** `∫t|e|dt`: trapezoidal rule between samples.
//! * **Control effort** `∫u²dt`, `∫|u|dt`: exact for the zero-order-held `u` (`Σ u_k² Ts` over
//!   all samples but the last).
//! * **Chattering**: `Σ|u_k - u_{k-1}|` per second of run, and the number of sign changes of `u`
//!   (zeros skipped) per second.
//! * **Settling time** (step-like references, python-control `step_info` definition with the
//!   reference's final value as `final_output`): the first sample after the last one with
//!   `|y - r_final| >= 2 % * |r_final - r_initial|`, minus the step instant; `None` when the last
//!   sample is outside the band. **Overshoot** `= max(0, 100 * (max dev - |H|) / |H|)` with
//!   `dev = (y - r_initial) * sign(H)`, `H = r_final - r_initial`. Both are evaluated on
//!   `[t_step, t_d)` when a load event at `t_d > t_step` is declared, so the load response does
//!   not count (it has its own metrics).
//!   For **tracking** references the settling time is, likewise, the first sample after the last
//!   one with `|e| >= tracking_band_m` (on `[0, t_d)`), and there is no overshoot.
//! * **Steady-state error**: mean `e` over the samples with `t >= (1 - 0.1) * duration`.
//! * **Extension / retraction** max |e|: over samples with reference velocity `> 0` / `< 0`.
//! * **Disturbance peak error**: max |e| over `[t_d, end]`. **Recovery time**: the first sample
//!   after the last one in `[t_d, end]` with `|e| >= tolerance`, minus `t_d`, where the tolerance
//!   is the 2 % band of the step for step-like references and `tracking_band_m` otherwise.
//! * **Phase lag** (sinusoidal references, frequency `f`): single-bin DFT at `f` of the position and
//!   of the reference over the last whole number of periods that fits in `[phase_skip_s, end)`,
//!   `lag = -(arg Y - arg R)` in degrees, wrapped to `(-180, 180]` (positive = position lags).
//! * **Reversal roughness**: total variation `Σ|e_k - e_{k-1}|` over the samples within
//!   `±reversal_window_s` of each sign change of the reference velocity, divided by the time those
//!   windows cover (m/s); `None` when the reference never reverses.
//! * **Spool at its stop**: the fraction of the samples at which the spool position is within
//!   0.1 % of the valve's stroke limit, `|xv| >= 0.999 * spool_stroke_m`, and the
//!   fraction at which the spool command is (`|xv_cmd| >= 0.999 * spool_stroke_m`: the
//!   valve clips it, the loop is open); `None` for a plant without a stroke limit. A spool with
//!   dynamics reaches its stop less often than its command, and a command that changes sign
//!   every sample may keep it off the stop altogether. **Command at the controller limit**: the
//!   fraction of the samples at which the controller's own output limits clipped `u`.

use std::f64::consts::PI;

mod lanes;
pub(crate) use lanes::MetricLanes;
use lanes::RoughnessLanes;

/// Which of the optional metric groups an accumulator computes.
///
/// The core metrics — sample count, RMSE, max |e| and IAE — are always computed. Every other
/// group can be switched off by a caller that does not read it (the Monte Carlo study records a
/// few metrics of 20,000-sample runs, and the phase-lag DFT alone costs a `sin_cos` per sample).
/// A group that is off leaves its fields of [`Metrics`] at `NaN` (plain numbers) or `None`
/// (optional ones); the groups that are on give bit-identical values to [`MetricNeeds::ALL`],
/// because each group only reads the sample and its own state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MetricNeeds {
    /// `ise_m2_s`, `itae_m_s2`.
    pub error_integrals: bool,
    /// `effort_u2_s`, `effort_abs_u_s`, `chattering_u_per_s`, `zero_crossings_per_s`.
    pub control: bool,
    /// `steady_state_error_m`.
    pub steady_state: bool,
    /// `max_abs_error_extension_m`, `max_abs_error_retraction_m`.
    pub direction: bool,
    /// `settling_time_s`, `overshoot_percent`.
    pub settling: bool,
    /// `disturbance_peak_error_m`, `recovery_time_s`.
    pub disturbance: bool,
    /// `phase_lag_deg` (a `sin_cos` per sample inside the DFT window).
    pub phase_lag: bool,
    /// `reversal_roughness_m_per_s` (a ring buffer of the reversal window).
    pub reversal_roughness: bool,
    /// `spool_at_stop_fraction`, `spool_command_at_stop_fraction`,
    /// `control_at_limit_fraction` (they read the plant's spool
    /// position, which a lockstep batch with ideal sensing otherwise does not compute).
    pub saturation: bool,
}

impl MetricNeeds {
    /// Every metric (the default everywhere).
    pub const ALL: MetricNeeds = MetricNeeds {
        error_integrals: true,
        control: true,
        steady_state: true,
        direction: true,
        settling: true,
        disturbance: true,
        phase_lag: true,
        reversal_roughness: true,
        saturation: true,
    };

    /// Only the core metrics: samples, RMSE, max |e|, IAE.
    pub const CORE: MetricNeeds = MetricNeeds {
        error_integrals: false,
        control: false,
        steady_state: false,
        direction: false,
        settling: false,
        disturbance: false,
        phase_lag: false,
        reversal_roughness: false,
        saturation: false,
    };

    /// The union of two sets.
    pub fn union(self, o: MetricNeeds) -> MetricNeeds {
        MetricNeeds {
            error_integrals: self.error_integrals || o.error_integrals,
            control: self.control || o.control,
            steady_state: self.steady_state || o.steady_state,
            direction: self.direction || o.direction,
            settling: self.settling || o.settling,
            disturbance: self.disturbance || o.disturbance,
            phase_lag: self.phase_lag || o.phase_lag,
            reversal_roughness: self.reversal_roughness || o.reversal_roughness,
            saturation: self.saturation || o.saturation,
        }
    }
}

impl Default for MetricNeeds {
    fn default() -> Self {
        Self::ALL
    }
}

/// What the metrics need to know before the run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricsConfig {
    /// Run length (s), for the steady-state window and the per-second rates.
    pub duration_s: f64,
    /// `(time_s, initial_m, final_m)` of a step-like reference.
    pub step: Option<(f64, f64, f64)>,
    /// Settling band as a fraction of the step height (0.02).
    pub settling_fraction: f64,
    /// Band (m) for tracking references' settling time and recovery tolerance.
    pub tracking_band_m: f64,
    /// Instant of the first load event, for the disturbance metrics.
    pub disturbance_time_s: Option<f64>,
    /// Frequency of a sinusoidal reference (Hz), for the phase lag.
    pub sinusoid_frequency_hz: Option<f64>,
    /// Earliest start of the phase-lag window (s).
    pub phase_skip_s: f64,
    /// Half-width of the windows around velocity reversals (s).
    pub reversal_window_s: f64,
    /// Controller sample period (s), to size the reversal ring buffer.
    pub sample_period_s: f64,
    /// The valve's spool stroke limit (m), `None` for a plant without one.
    pub spool_stroke_m: Option<f64>,
    /// The optional metric groups to compute (default [`MetricNeeds::ALL`]).
    pub needs: MetricNeeds,
}

impl MetricsConfig {
    /// Defaults: 2 % band, 0.1 mm tracking band, 20 ms reversal windows, no events.
    pub fn new(duration_s: f64, sample_period_s: f64) -> Self {
        Self {
            duration_s,
            step: None,
            settling_fraction: 0.02,
            tracking_band_m: 1e-4,
            disturbance_time_s: None,
            sinusoid_frequency_hz: None,
            phase_skip_s: 0.0,
            reversal_window_s: 0.02,
            sample_period_s,
            spool_stroke_m: None,
            needs: MetricNeeds::ALL,
        }
    }
}

/// The signals one sample contributes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MetricsSample {
    /// Sample instant (s).
    pub time_s: f64,
    /// Reference position (m).
    pub reference_m: f64,
    /// Reference velocity (m/s).
    pub reference_velocity_m_s: f64,
    /// True plant position (m).
    pub position_m: f64,
    /// Controller output `u` (controller units).
    pub control: f64,
    /// Actual spool position `xv` (m).
    pub spool_position_m: f64,
    /// Spool command applied from this sample on (m).
    pub spool_command_m: f64,
    /// Whether the controller's own output limits clipped `u`.
    pub control_at_limit: bool,
}

/// The results. Units follow the field names; `u` is in controller units.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// Number of samples.
    pub samples: u64,
    /// Root-mean-square error (m).
    pub rmse_m: f64,
    /// Max |e| (m).
    pub max_abs_error_m: f64,
    /// `∫|e|dt` (m·s).
    pub iae_m_s: f64,
    /// `∫e²dt` (m²·s).
    pub ise_m2_s: f64,
    /// `∫t|e|dt` (m·s²).
    pub itae_m_s2: f64,
    /// Settling time (s), `None` if not settled.
    pub settling_time_s: Option<f64>,
    /// Overshoot (%), step-like references only.
    pub overshoot_percent: Option<f64>,
    /// Mean e over the last 10 % of the run (m).
    pub steady_state_error_m: f64,
    /// `∫u²dt`.
    pub effort_u2_s: f64,
    /// `∫|u|dt`.
    pub effort_abs_u_s: f64,
    /// `Σ|Δu|` per second.
    pub chattering_u_per_s: f64,
    /// Sign changes of u per second.
    pub zero_crossings_per_s: f64,
    /// Max |e| while the reference extends (m).
    pub max_abs_error_extension_m: f64,
    /// Max |e| while the reference retracts (m).
    pub max_abs_error_retraction_m: f64,
    /// Max |e| after the load event (m).
    pub disturbance_peak_error_m: Option<f64>,
    /// Recovery time after the load event (s), `None` if not recovered.
    pub recovery_time_s: Option<f64>,
    /// Phase lag of the position behind a sinusoidal reference (degrees).
    pub phase_lag_deg: Option<f64>,
    /// Error total variation near velocity reversals per second (m/s).
    pub reversal_roughness_m_per_s: Option<f64>,
    /// Fraction of the samples with the spool at its stroke limit (0–1), `None` for a plant
    /// without one.
    pub spool_at_stop_fraction: Option<f64>,
    /// Fraction of the samples with the spool command at or beyond the stroke limit (0–1),
    /// `None` for a plant without one.
    pub spool_command_at_stop_fraction: Option<f64>,
    /// Fraction of the samples at which the controller's output limits clipped `u` (0–1).
    pub control_at_limit_fraction: f64,
}

/// "First sample after the last one outside the band" tracker.
#[derive(Clone, Copy, Debug, Default)]
struct Settle {
    seen: bool,
    candidate: Option<f64>,
}

impl Settle {
    fn push(&mut self, t: f64, outside: bool) {
        self.seen = true;
        if outside {
            self.candidate = None;
        } else if self.candidate.is_none() {
            self.candidate = Some(t);
        }
    }
}

/// The spool counts as at its stop from this fraction of the stroke on (first-order spool
/// dynamics approach the limit only asymptotically).
pub const SPOOL_STOP_FRACTION: f64 = 0.999;

/// `count / n`, 0 without samples.
fn fraction(count: u64, n: u64) -> f64 {
    if n > 0 {
        count as f64 / n as f64
    } else {
        0.0
    }
}

/// The IAE's trapezoid between samples `e_{k-1}` (`pe`) and `|e_k|` (`ae`), `dt` apart.
#[inline(always)]
fn iae_step(pe: f64, ae: f64, dt: f64) -> f64 {
    0.5 * (pe.abs() + ae) * dt
}

/// The streaming accumulator.
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    cfg: MetricsConfig,
    n: u64,
    sum_e2: f64,
    max_e: f64,
    iae: f64,
    ise: f64,
    itae: f64,
    effort2: f64,
    effort1: f64,
    tv_u: f64,
    crossings: u64,
    last_sign_u: f64,
    prev: Option<MetricsSample>,
    ss_sum: f64,
    ss_n: u64,
    ext_max: f64,
    ret_max: f64,
    settle: Settle,
    dev_max: f64,
    dist_peak: f64,
    recover: Settle,
    phase_start: Option<f64>,
    phase_end: f64,
    dft_y: (f64, f64),
    dft_r: (f64, f64),
    /// The reversal roughness (one lane of the batch's form).
    roughness: RoughnessLanes<1>,
    spool_at_stop: u64,
    spool_command_at_stop: u64,
    control_at_limit: u64,
}

impl MetricsAccumulator {
    /// A fresh accumulator (allocates the reversal ring buffer once).
    pub fn new(cfg: MetricsConfig) -> Self {
        let ts = if cfg.sample_period_s > 0.0 {
            cfg.sample_period_s
        } else {
            1.0
        };
        let w = (cfg.reversal_window_s.max(0.0) / ts).round();
        let w = if !cfg.needs.reversal_roughness {
            0
        } else if w.is_finite() {
            (w as usize).min(1 << 20)
        } else {
            0
        };
        let (phase_start, phase_end) =
            match cfg.sinusoid_frequency_hz.filter(|_| cfg.needs.phase_lag) {
                Some(f) if f > 0.0 && f.is_finite() => {
                    let span = cfg.duration_s - cfg.phase_skip_s.max(0.0);
                    let periods = (span * f + 1e-9).floor();
                    if periods >= 1.0 {
                        (Some(cfg.duration_s - periods / f), cfg.duration_s)
                    } else {
                        (None, 0.0)
                    }
                }
                _ => (None, 0.0),
            };
        Self {
            cfg,
            n: 0,
            sum_e2: 0.0,
            max_e: 0.0,
            iae: 0.0,
            ise: 0.0,
            itae: 0.0,
            effort2: 0.0,
            effort1: 0.0,
            tv_u: 0.0,
            crossings: 0,
            last_sign_u: 0.0,
            prev: None,
            ss_sum: 0.0,
            ss_n: 0,
            ext_max: 0.0,
            ret_max: 0.0,
            settle: Settle::default(),
            dev_max: f64::NEG_INFINITY,
            dist_peak: 0.0,
            recover: Settle::default(),
            phase_start,
            phase_end,
            dft_y: (0.0, 0.0),
            dft_r: (0.0, 0.0),
            roughness: RoughnessLanes::new(w),
            spool_at_stop: 0,
            spool_command_at_stop: 0,
            control_at_limit: 0,
        }
    }

    /// Adds one sample (no allocation).
    pub fn push(&mut self, s: &MetricsSample) {
        let cfg = &self.cfg;
        let needs = cfg.needs;
        let e = s.position_m - s.reference_m;
        let ae = e.abs();
        let k = self.n;
        self.n += 1;
        self.sum_e2 += e * e;
        self.max_e = self.max_e.max(ae);
        let mut de = 0.0;
        if let Some(p) = self.prev {
            let dt = s.time_s - p.time_s;
            let pe = p.position_m - p.reference_m;
            self.iae += iae_step(pe, ae, dt);
            if needs.error_integrals {
                self.ise += 0.5 * (pe * pe + e * e) * dt;
                self.itae += 0.5 * (p.time_s * pe.abs() + s.time_s * ae) * dt;
            }
            if needs.control {
                self.effort2 += p.control * p.control * dt;
                self.effort1 += p.control.abs() * dt;
                self.tv_u += (s.control - p.control).abs();
            }
            de = (e - pe).abs();
        }
        if needs.control {
            let su = if s.control > 0.0 {
                1.0
            } else if s.control < 0.0 {
                -1.0
            } else {
                0.0
            };
            if su != 0.0 {
                if self.last_sign_u != 0.0 && su != self.last_sign_u {
                    self.crossings += 1;
                }
                self.last_sign_u = su;
            }
        }
        if needs.steady_state && s.time_s >= 0.9 * cfg.duration_s - 1e-12 {
            self.ss_sum += e;
            self.ss_n += 1;
        }
        if needs.direction {
            if s.reference_velocity_m_s > 0.0 {
                self.ext_max = self.ext_max.max(ae);
            } else if s.reference_velocity_m_s < 0.0 {
                self.ret_max = self.ret_max.max(ae);
            }
        }
        // Settling and overshoot on [t_start, t_d).
        if needs.settling {
            let before_event = cfg.disturbance_time_s.is_none_or(|td| s.time_s < td);
            match cfg.step {
                Some((t0, r0, r1)) => {
                    if s.time_s >= t0 && before_event {
                        let h = r1 - r0;
                        self.settle.push(
                            s.time_s,
                            (s.position_m - r1).abs() >= cfg.settling_fraction * h.abs(),
                        );
                        self.dev_max = self.dev_max.max((s.position_m - r0) * h.signum());
                    }
                }
                None => {
                    if before_event {
                        self.settle.push(s.time_s, ae >= cfg.tracking_band_m);
                    }
                }
            }
        }
        if needs.disturbance {
            if let Some(td) = cfg.disturbance_time_s {
                if s.time_s >= td {
                    self.dist_peak = self.dist_peak.max(ae);
                    self.recover.push(s.time_s, ae >= self.tolerance());
                }
            }
        }
        // `phase_start` is `None` when the phase lag is not needed.
        if let (Some(start), Some(f)) = (self.phase_start, cfg.sinusoid_frequency_hz) {
            let half = 0.5 * cfg.sample_period_s;
            if s.time_s >= start - half && s.time_s < self.phase_end - half {
                let (sn, cs) = libm::sincos(2.0 * PI * f * s.time_s);
                self.dft_y.0 += s.position_m * cs;
                self.dft_y.1 -= s.position_m * sn;
                self.dft_r.0 += s.reference_m * cs;
                self.dft_r.1 -= s.reference_m * sn;
            }
        }
        if needs.reversal_roughness {
            self.roughness.push(k, s.reference_velocity_m_s, &[de]);
        }
        if needs.saturation {
            let stop = cfg.spool_stroke_m.unwrap_or(f64::INFINITY) * SPOOL_STOP_FRACTION;
            self.spool_at_stop += u64::from(s.spool_position_m.abs() >= stop);
            self.spool_command_at_stop += u64::from(s.spool_command_m.abs() >= stop);
            self.control_at_limit += u64::from(s.control_at_limit);
        }
        self.prev = Some(*s);
    }

    fn tolerance(&self) -> f64 {
        match self.cfg.step {
            Some((_, r0, r1)) => self.cfg.settling_fraction * (r1 - r0).abs(),
            None => self.cfg.tracking_band_m,
        }
    }

    /// The metrics so far.
    pub fn finish(&self) -> Metrics {
        let cfg = &self.cfg;
        let dur = cfg.duration_s.max(f64::MIN_POSITIVE);
        let settling_time_s = match (cfg.step, self.settle.candidate) {
            (Some((t0, _, _)), Some(t)) => Some(t - t0),
            (None, Some(t)) => Some(t),
            _ => None,
        };
        let overshoot_percent = cfg.step.and_then(|(_, r0, r1)| {
            let h = (r1 - r0).abs();
            self.settle
                .seen
                .then(|| (100.0 * (self.dev_max - h) / h).max(0.0))
        });
        let phase_lag_deg = self.phase_start.and_then(|_| {
            let ay = libm::atan2(self.dft_y.1, self.dft_y.0);
            let ar = libm::atan2(self.dft_r.1, self.dft_r.0);
            if libm::hypot(self.dft_r.0, self.dft_r.1) == 0.0 {
                return None;
            }
            let mut lag = -(ay - ar).to_degrees();
            while lag > 180.0 {
                lag -= 360.0;
            }
            while lag <= -180.0 {
                lag += 360.0;
            }
            Some(lag)
        });
        let ts = cfg.sample_period_s;
        let m = Metrics {
            samples: self.n,
            rmse_m: if self.n > 0 {
                (self.sum_e2 / self.n as f64).sqrt()
            } else {
                0.0
            },
            max_abs_error_m: self.max_e,
            iae_m_s: self.iae,
            ise_m2_s: self.ise,
            itae_m_s2: self.itae,
            settling_time_s,
            overshoot_percent,
            steady_state_error_m: if self.ss_n > 0 {
                self.ss_sum / self.ss_n as f64
            } else {
                0.0
            },
            effort_u2_s: self.effort2,
            effort_abs_u_s: self.effort1,
            chattering_u_per_s: self.tv_u / dur,
            zero_crossings_per_s: self.crossings as f64 / dur,
            max_abs_error_extension_m: self.ext_max,
            max_abs_error_retraction_m: self.ret_max,
            disturbance_peak_error_m: cfg
                .disturbance_time_s
                .and(self.recover.seen.then_some(self.dist_peak)),
            recovery_time_s: match (cfg.disturbance_time_s, self.recover.candidate) {
                (Some(td), Some(t)) => Some(t - td),
                _ => None,
            },
            phase_lag_deg,
            reversal_roughness_m_per_s: self.roughness.per_second(0, ts),
            spool_at_stop_fraction: cfg
                .spool_stroke_m
                .map(|_| fraction(self.spool_at_stop, self.n)),
            spool_command_at_stop_fraction: cfg
                .spool_stroke_m
                .map(|_| fraction(self.spool_command_at_stop, self.n)),
            control_at_limit_fraction: fraction(self.control_at_limit, self.n),
        };
        Self::blank_skipped(m, cfg.needs)
    }

    /// Sets the fields of the groups that were not computed to `NaN` / `None`.
    fn blank_skipped(mut m: Metrics, needs: MetricNeeds) -> Metrics {
        let nan = f64::NAN;
        if !needs.error_integrals {
            m.ise_m2_s = nan;
            m.itae_m_s2 = nan;
        }
        if !needs.control {
            m.effort_u2_s = nan;
            m.effort_abs_u_s = nan;
            m.chattering_u_per_s = nan;
            m.zero_crossings_per_s = nan;
        }
        if !needs.steady_state {
            m.steady_state_error_m = nan;
        }
        if !needs.direction {
            m.max_abs_error_extension_m = nan;
            m.max_abs_error_retraction_m = nan;
        }
        if !needs.settling {
            m.settling_time_s = None;
            m.overshoot_percent = None;
        }
        if !needs.disturbance {
            m.disturbance_peak_error_m = None;
            m.recovery_time_s = None;
        }
        if !needs.phase_lag {
            m.phase_lag_deg = None;
        }
        if !needs.reversal_roughness {
            m.reversal_roughness_m_per_s = None;
        }
        if !needs.saturation {
            m.spool_at_stop_fraction = None;
            m.spool_command_at_stop_fraction = None;
            m.control_at_limit_fraction = nan;
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds `n + 1` samples at `dt` with the given signals.
    fn run(
        cfg: MetricsConfig,
        n: usize,
        dt: f64,
        f: impl Fn(f64) -> (f64, f64, f64, f64),
    ) -> Metrics {
        let mut acc = MetricsAccumulator::new(cfg);
        for k in 0..=n {
            let t = k as f64 * dt;
            let (r, v, y, u) = f(t);
            acc.push(&MetricsSample {
                time_s: t,
                reference_m: r,
                reference_velocity_m_s: v,
                position_m: y,
                control: u,
                ..Default::default()
            });
        }
        acc.finish()
    }

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
    }

    #[test]
    fn sine_error_integrals() {
        // e = sin(2πt) over one period: RMS 1/√2, IAE 2/π, ISE 1/2, ITAE 1/π, max 1.
        let dt = 1e-4;
        let m = run(MetricsConfig::new(1.0, dt), 10_000, dt, |t| {
            (0.0, 0.0, (2.0 * PI * t).sin(), 0.0)
        });
        close(m.rmse_m, 0.5f64.sqrt(), 1e-4);
        close(m.max_abs_error_m, 1.0, 1e-6);
        close(m.iae_m_s, 2.0 / PI, 1e-6);
        close(m.ise_m2_s, 0.5, 1e-6);
        close(m.itae_m_s2, 1.0 / PI, 1e-6);
        assert_eq!(m.samples, 10_001);
    }

    #[test]
    fn first_order_step_settling_and_no_overshoot() {
        // y = 1 - exp(-t/τ): |y - 1| < 0.02 from t = τ ln 50 on.
        let (dt, tau) = (1e-4, 0.1);
        let mut cfg = MetricsConfig::new(1.0, dt);
        cfg.step = Some((0.0, 0.0, 1.0));
        let m = run(cfg, 10_000, dt, |t| (1.0, 0.0, 1.0 - (-t / tau).exp(), 0.0));
        close(m.settling_time_s.unwrap(), tau * 50f64.ln(), dt);
        assert_eq!(m.overshoot_percent, Some(0.0));
        // Steady-state error: mean of -exp(-t/τ) over [0.9, 1] = -(τ/0.1)(e^-9 - e^-10).
        let expect = -(tau / 0.1) * ((-9.0f64).exp() - (-10.0f64).exp());
        close(m.steady_state_error_m, expect, 1e-7);
    }

    #[test]
    fn second_order_overshoot_matches_formula() {
        let (dt, zeta, wn) = (1e-5, 0.3f64, 20.0f64);
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let mut cfg = MetricsConfig::new(2.0, dt);
        // A downward step from 0.05 to 0.03 exercises the sign handling.
        cfg.step = Some((0.0, 0.05, 0.03));
        let m = run(cfg, 200_000, dt, |t| {
            let unit = 1.0
                - (-zeta * wn * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
            (0.03, 0.0, 0.05 - 0.02 * unit, 0.0)
        });
        let expect = 100.0 * (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp();
        close(m.overshoot_percent.unwrap(), expect, 1e-3);
    }

    #[test]
    fn unsettled_step_reports_none() {
        let dt = 1e-3;
        let mut cfg = MetricsConfig::new(1.0, dt);
        cfg.step = Some((0.0, 0.0, 1.0));
        let m = run(cfg, 1000, dt, |t| (1.0, 0.0, 0.5 * t, 0.0));
        assert_eq!(m.settling_time_s, None);
    }

    #[test]
    fn control_effort_and_chattering() {
        // u alternating ±1 every sample at 1 kHz over 1 s: ∫u² = 1, ∫|u| = 1,
        // Σ|Δu| = 2 per sample → 2000 /s, 1000 sign changes /s.
        let dt = 1e-3;
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |t| {
            let k = (t / dt).round() as i64;
            (0.0, 0.0, 0.0, if k % 2 == 0 { 1.0 } else { -1.0 })
        });
        close(m.effort_u2_s, 1.0, 1e-9);
        close(m.effort_abs_u_s, 1.0, 1e-9);
        close(m.chattering_u_per_s, 2000.0, 1e-6);
        close(m.zero_crossings_per_s, 1000.0, 1e-6);
        // Constant u = 2: ∫u² = 4, ∫|u| = 2, no chattering.
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |_| {
            (0.0, 0.0, 0.0, 2.0)
        });
        close(m.effort_u2_s, 4.0, 1e-9);
        close(m.effort_abs_u_s, 2.0, 1e-9);
        assert_eq!(m.chattering_u_per_s, 0.0);
    }

    #[test]
    fn phase_lag_of_a_pure_delay() {
        // y(t) = x1d(t - τ): lag = 360 f τ degrees, offsets irrelevant.
        let (dt, f, tau) = (1e-3, 1.0, 0.01);
        let mut cfg = MetricsConfig::new(2.0, dt);
        cfg.sinusoid_frequency_hz = Some(f);
        let m = run(cfg, 2000, dt, |t| {
            let w = 2.0 * PI * f;
            (
                0.1 + 0.05 * (w * t).sin(),
                0.0,
                0.1 + 0.03 * (w * (t - tau)).sin(),
                0.0,
            )
        });
        close(m.phase_lag_deg.unwrap(), 3.6, 1e-9);
    }

    #[test]
    fn disturbance_peak_and_recovery() {
        // e = 0 before 1 s, then 10 mm·exp(-(t-1)/0.1): peak 10 mm, |e| < 1 mm after 0.1·ln 10.
        let dt = 1e-4;
        let mut cfg = MetricsConfig::new(2.0, dt);
        cfg.disturbance_time_s = Some(1.0);
        cfg.tracking_band_m = 1e-3;
        let m = run(cfg, 20_000, dt, |t| {
            let e = if t >= 1.0 {
                0.01 * (-(t - 1.0) / 0.1).exp()
            } else {
                0.0
            };
            (0.0, 0.0, e, 0.0)
        });
        close(m.disturbance_peak_error_m.unwrap(), 0.01, 1e-12);
        close(m.recovery_time_s.unwrap(), 0.1 * 10f64.ln(), dt);
        // The settling time is computed before the event only: settled at t = 0.
        assert_eq!(m.settling_time_s, Some(0.0));
    }

    #[test]
    fn extension_retraction_split() {
        // Reference velocity cos(2πt): extending on [0,0.25) ∪ (0.75,1], retracting between.
        // With e = t, the max |e| while extending is 1 (t = 1) and while retracting ≈ 0.75.
        let dt = 1e-3;
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |t| {
            (0.0, (2.0 * PI * t).cos(), t, 0.0)
        });
        close(m.max_abs_error_extension_m, 1.0, 1e-12);
        close(m.max_abs_error_retraction_m, 0.75, 1.5e-3);
    }

    #[test]
    fn spool_at_stop_and_control_at_limit_fractions() {
        // 1001 samples of a command 3 mm·sin(2πt) against a 2 mm stroke: at the stop where
        // |sin| >= 0.999·2/3, i.e. for 1 - 2·asin(0.666)/π = 0.5361 of the period; the spool
        // (clipped to half the command) never; u clipped at every 4th sample (k = 0, 4, …,
        // 1000: 251 of 1001).
        let dt = 1e-3;
        let mut cfg = MetricsConfig::new(1.0, dt);
        cfg.spool_stroke_m = Some(2e-3);
        let mut acc = MetricsAccumulator::new(cfg);
        let mut free = MetricsAccumulator::new(MetricsConfig::new(1.0, dt));
        for k in 0..=1000u64 {
            let t = k as f64 * dt;
            let s = MetricsSample {
                time_s: t,
                spool_command_m: 3e-3 * (2.0 * PI * t).sin(),
                spool_position_m: (1.5e-3 * (2.0 * PI * t).sin()).clamp(-2e-3, 2e-3),
                control_at_limit: k % 4 == 0,
                ..Default::default()
            };
            acc.push(&s);
            free.push(&s);
        }
        let m = acc.finish();
        let expect = 1.0 - 2.0 * (0.999f64 * 2.0 / 3.0).asin() / PI;
        close(m.spool_command_at_stop_fraction.unwrap(), expect, 2e-3);
        assert_eq!(m.spool_at_stop_fraction, Some(0.0));
        close(m.control_at_limit_fraction, 251.0 / 1001.0, 1e-15);
        // No stroke limit: no spool metric; the limit fraction is the controller's alone.
        let m = free.finish();
        assert_eq!(m.spool_at_stop_fraction, None);
        assert_eq!(m.spool_command_at_stop_fraction, None);
        close(m.control_at_limit_fraction, 251.0 / 1001.0, 1e-15);
    }

    #[test]
    fn reversal_roughness_of_a_ramp_is_its_slope() {
        // e = 0.3 t: total variation per second inside any window is 0.3 m/s.
        let dt = 1e-3;
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |t| {
            (0.0, (2.0 * PI * t).cos(), 0.3 * t, 0.0)
        });
        close(m.reversal_roughness_m_per_s.unwrap(), 0.3, 1e-9);
        // Jitter only far from the reversals (0.25 s, 0.75 s) does not count.
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |t| {
            let k = (t / dt).round() as i64;
            let jitter = (0.45..0.55).contains(&t) && k % 2 == 0;
            (
                0.0,
                (2.0 * PI * t).cos(),
                if jitter { 1e-3 } else { 0.0 },
                0.0,
            )
        });
        close(m.reversal_roughness_m_per_s.unwrap(), 0.0, 1e-15);
        // Jitter of ±a every sample inside the windows: 2a per sample → 2a/dt.
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |t| {
            let k = (t / dt).round() as i64;
            (
                0.0,
                (2.0 * PI * t).cos(),
                if k % 2 == 0 { 1e-4 } else { -1e-4 },
                0.0,
            )
        });
        close(m.reversal_roughness_m_per_s.unwrap(), 2e-4 / dt, 1e-9);
        // No reversal: None.
        let m = run(MetricsConfig::new(1.0, dt), 1000, dt, |_| {
            (0.0, 1.0, 0.0, 0.0)
        });
        assert_eq!(m.reversal_roughness_m_per_s, None);
    }
}
