//! What a closed-loop run is given and what it counts: its timing and output unit
//! ([`RunConfig`]), its plant schedule ([`PlantPhase`]) and its counters ([`RunStats`]),
//! shared by the sample-at-a-time [`crate::Simulation`], the [`crate::runner`] loop, the
//! continuous-time reference and the batch.

use vscpid_control::OutputUnit;

use crate::error::SimError;

/// The largest number of controller samples a run may have (`duration_s * sample_rate_hz`).
///
/// Bounds the run time and whatever an observer keeps per sample (a [`crate::Recorder`] holds a
/// few hundred bytes a sample): without it a huge but finite duration would loop for ever or
/// exhaust memory. Scenarios use the same limit.
pub const MAX_SAMPLES: f64 = 1e8;

/// The largest number of RK4 substeps per sample period.
pub const MAX_SUBSTEPS: usize = 1000;

/// Timing and units of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConfig {
    /// Controller sample rate (Hz), `Ts = 1/rate_hz`.
    pub sample_rate_hz: f64,
    /// RK4 steps per sample period, in `[1, MAX_SUBSTEPS]`.
    pub substeps: usize,
    /// Run length (s), finite, `> 0`, with `duration_s * sample_rate_hz <= MAX_SAMPLES`.
    pub duration_s: f64,
    /// What one unit of controller output is in spool travel (mm or m).
    pub output_unit: OutputUnit,
}

impl RunConfig {
    /// The sample period (s).
    pub fn sample_period_s(&self) -> f64 {
        1.0 / self.sample_rate_hz
    }

    /// The index `K` of the last sample.
    pub fn last_sample(&self) -> u64 {
        (self.duration_s * self.sample_rate_hz - 1e-9)
            .ceil()
            .max(0.0) as u64
    }

    /// The samples of a run, `t = 0` included: `last_sample() + 1`.
    pub fn samples(&self) -> u64 {
        self.last_sample().saturating_add(1)
    }

    pub(crate) fn check(&self) -> Result<(), SimError> {
        let bad = |field, value, allowed| {
            Err(SimError::InvalidConfig {
                field,
                value,
                allowed,
            })
        };
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return bad("sample_rate_hz", self.sample_rate_hz, "finite and > 0");
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return bad(
                "substeps",
                self.substeps as f64,
                "in [1, 1000] (MAX_SUBSTEPS)",
            );
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return bad("duration_s", self.duration_s, "finite and > 0");
        }
        // Both factors are finite and positive here; an overflow gives +inf, also rejected.
        if self.duration_s * self.sample_rate_hz > MAX_SAMPLES {
            return bad(
                "duration_s",
                self.duration_s,
                "such that duration_s * sample_rate_hz <= 1e8 samples (MAX_SAMPLES)",
            );
        }
        Ok(())
    }
}

/// Checks a run configuration and that the plant schedule is not empty.
pub(crate) fn check_loop(plants: usize, config: &RunConfig) -> Result<(), SimError> {
    config.check()?;
    if plants == 0 {
        return Err(SimError::InvalidConfig {
            field: "plants",
            value: 0.0,
            allowed: "at least one plant",
        });
    }
    Ok(())
}

/// One plant of a schedule, active from the first sample instant `>= start_s`.
#[derive(Clone, Debug)]
pub struct PlantPhase<P> {
    /// Start time (s); the first phase should start at or before 0.
    pub start_s: f64,
    /// The plant.
    pub plant: P,
}

/// Counters of a run (no wall-clock times, so runs compare bit for bit).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct RunStats {
    /// Number of controller samples (`K + 1`).
    pub samples: u64,
    /// RK4 steps taken (`K * substeps`).
    pub rk4_steps: u64,
    /// Right-hand-side evaluations (4 per RK4 step).
    pub rhs_evaluations: u64,
    /// Final time (s).
    pub final_time_s: f64,
    /// Samples at which the controller reported a fault (and output its safe value).
    pub controller_faults: u64,
    /// Samples at which the controller's own output limits (`[controller] min_u`/`max_u`)
    /// clipped `u`. Not the valve: a command beyond the spool's stroke is clipped by the plant,
    /// counted by the `spool_at_stop_fraction` metric.
    pub control_at_limit_samples: u64,
    /// Largest |spool command| (m).
    pub max_abs_spool_command_m: f64,
}
