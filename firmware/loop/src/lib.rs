//! # vscpid-firmware
//!
//! The paper's dynamic experiment (the built-in `paper-dynamic` scenario: Figures 5–6,
//! `x1d = 0.05 sin(2πt)` m, a 2000 N load step at 1 s ramped over 1 ms, the eq. (23) plant,
//! 10 kHz sampling, the eq. (24)–(25) gains) as one `no_std`, allocation-free closed loop that
//! the microcontroller binary (`mcu/`) and the host check (`host-check/`) both run, so the two
//! execute the same code:
//!
//! * the plant is the library's [`PaperModel`] (eq. (1)–(4)) integrated in `f64` with the
//!   library's RK4 ([`integrate_rk4`], 4 substeps per sample), the load applied inside the
//!   integrator as the simulator does;
//! * only the position is measured, quantised to [`POSITION_RESOLUTION_M`] (a 1 µm encoder; no
//!   noise, so that the runs are deterministic), and the control crate's [`AbgFilter`]
//!   (200 Hz) turns it into the velocity and acceleration that give `e2`, `e3` (eq. (4));
//! * the law (PID, VSPID or VSCPID) runs in `T` (`f32` or `f64`); its output `u` is in mm of
//!   spool ([`SPOOL_M_PER_UNIT`]).
//!
//! The reference uses `libm`'s `sin`/`cos` so that host and target compute the same bits.
//!
//! ```
//! use vscpid_firmware::{run, LawKind};
//! // 0.1 s of the experiment with VSCPID in f32.
//! let s = run::<f32, _>(LawKind::Vscpid, 1001, None, |_, _, _| {}).unwrap();
//! assert_eq!(s.samples, 1001);
//! // It tracks: an RMS error of a few mm against the 50 mm sinusoid, no fault.
//! assert!(s.diverged_at_s.is_none() && s.faults == 0 && s.rmse_m < 5e-3);
//! ```
#![no_std]

use core::fmt;
use vscpid_control::{
    AbgConfig, AbgFilter, AntiWindup, ConfigError, ControlLaw, ControlOutput, DerivativeMode,
    Fault, Law, OutputLimits, Pid, PidConfig, PidGains, Real, Switching, TrackingSignals, VsGains,
    Vscpid, VscpidConfig, Vspid, VspidConfig,
};
use vscpid_ode::{integrate_rk4, OdeSystem};
use vscpid_plant::{PaperModel, PaperParams, PaperParamsSpec, ParamError, Plant, PlantInput};

/// Duration of the paper's dynamic experiment (s).
pub const DURATION_S: f64 = 2.0;
/// Controller sample rate (Hz).
pub const RATE_HZ: f64 = 10_000.0;
/// Samples of the full experiment: `t = 0, 1/RATE_HZ, …, DURATION_S`.
pub const SAMPLES: usize = 20_001;
/// RK4 substeps per sample.
pub const SUBSTEPS: usize = 4;
/// Reference amplitude (m) of `x1d = A sin(2π f t)`.
pub const AMPLITUDE_M: f64 = 0.05;
/// Reference frequency (Hz).
pub const FREQUENCY_HZ: f64 = 1.0;
/// Instant of the load step (s).
pub const LOAD_STEP_TIME_S: f64 = 1.0;
/// Size of the load step (N), opposing extension.
pub const LOAD_STEP_FORCE_N: f64 = 2000.0;
/// Ramp time of the load step (s).
pub const LOAD_STEP_RAMP_S: f64 = 0.001;
/// Spool displacement per controller output unit (m): `u` is in mm of spool, the unit in which
/// the paper's gains are stated.
pub const SPOOL_M_PER_UNIT: f64 = 1e-3;
/// Output limits of every law (mm of spool), as in the `paper-dynamic` scenario (the paper has
/// none).
pub const OUTPUT_LIMIT_UNITS: f64 = 1e6;
/// Position quantisation of the sensor (m).
pub const POSITION_RESOLUTION_M: f64 = 1e-6;
/// Bandwidth of the α-β-γ estimator (Hz).
pub const ESTIMATOR_BANDWIDTH_HZ: f64 = 200.0;
/// The paper model has no stroke: a run whose `|y|` exceeds this bound (m) counts as diverged
/// (20 times the reference amplitude).
pub const DIVERGENCE_BOUND_M: f64 = 1.0;

/// The sample period (s).
pub fn sample_period_s() -> f64 {
    1.0 / RATE_HZ
}

/// The three laws of the paper's comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LawKind {
    /// The PID baseline with the eq. (24) gains.
    Pid,
    /// Jafarov's VSPID, eq. (26), with the eq. (24)–(25) gains.
    Vspid,
    /// The paper's VSCPID, eq. (8), with the eq. (24)–(25) gains.
    Vscpid,
}

impl LawKind {
    /// All three, in the paper's order.
    pub const ALL: [LawKind; 3] = [LawKind::Pid, LawKind::Vspid, LawKind::Vscpid];

    /// The name printed in reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pid => "PID",
            Self::Vspid => "VSPID",
            Self::Vscpid => "VSCPID",
        }
    }

    /// The kind named `name` (as printed by [`LawKind::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The law `kind` in precision `T`, configured as the `paper-dynamic` scenario configures it:
/// the paper's gains ([`PidGains::paper`], eq. (24); [`VsGains::paper`], eq. (24)–(25)), the
/// measured velocity as the PID's derivative, `sign(s)` switching, and
/// [`OUTPUT_LIMIT_UNITS`].
///
/// # Errors
/// A [`ConfigError`] if a gain is rejected (never for the paper's).
pub fn paper_law<T: Real>(kind: LawKind) -> Result<Law<T>, ConfigError> {
    let r = T::from_f64;
    let limits = OutputLimits::try_new(r(-OUTPUT_LIMIT_UNITS), r(OUTPUT_LIMIT_UNITS))?;
    Ok(match kind {
        LawKind::Pid => Law::Pid(Pid::new(PidConfig::try_new(
            PidGains::paper(),
            DerivativeMode::MeasuredRate,
            limits,
            AntiWindup::Conditional,
        )?)),
        LawKind::Vspid => Law::Vspid(Vspid::new(VspidConfig::try_new(
            VsGains::paper(),
            Switching::Sign,
            limits,
        )?)),
        LawKind::Vscpid => Law::Vscpid(Vscpid::new(VscpidConfig::try_new(
            VsGains::paper(),
            Switching::Sign,
            limits,
        )?)),
    })
}

/// The plant model of eq. (23).
///
/// Without `std`, a [`ParamError`] carries its message in a fixed 320-byte buffer; it exists
/// only at start-up, so its size on the stack does not matter.
///
/// # Errors
/// A [`ParamError`] if the parameters are rejected (never for eq. (23)).
#[allow(clippy::result_large_err)]
pub fn paper_plant() -> Result<PaperModel, ParamError> {
    Ok(PaperModel::new(PaperParams::try_new(
        PaperParamsSpec::paper_eq23(),
    )?))
}

/// The reference `[x1d, x2d, x3d, x3d']` at `t_s` (m, m/s, m/s², m/s³).
pub fn reference(t_s: f64) -> [f64; 4] {
    let w = 2.0 * core::f64::consts::PI * FREQUENCY_HZ;
    let (s, c) = (libm::sin(w * t_s), libm::cos(w * t_s));
    [
        AMPLITUDE_M * s,
        AMPLITUDE_M * w * c,
        -AMPLITUDE_M * w * w * s,
        -AMPLITUDE_M * w * w * w * c,
    ]
}

/// The load force (N) and its rate (N/s) at `t_s`: the ramped step.
pub fn load(t_s: f64) -> (f64, f64) {
    load_in_segment(t_s, f64::INFINITY)
}

/// The load at `t_s` inside an integration segment ending at `segment_end_s`, as the library's
/// simulator takes it (`vscpid_sim::disturbance::LoadContext::segment_end_s`): at the segment's
/// end (within 1e-12 s), a kink lying there (the ramp's start or end) is taken from the left.
pub fn load_in_segment(t_s: f64, segment_end_s: f64) -> (f64, f64) {
    let lo = segment_end_s - 1e-12 * segment_end_s.abs().max(1.0);
    let at_end = t_s >= lo;
    let reached = |k: f64| if at_end { k < lo } else { t_s >= k };
    let before = |k: f64| if at_end { k >= lo } else { t_s < k };
    if reached(LOAD_STEP_TIME_S) {
        if before(LOAD_STEP_TIME_S + LOAD_STEP_RAMP_S) {
            (
                LOAD_STEP_FORCE_N * (t_s - LOAD_STEP_TIME_S) / LOAD_STEP_RAMP_S,
                LOAD_STEP_FORCE_N / LOAD_STEP_RAMP_S,
            )
        } else {
            (LOAD_STEP_FORCE_N, 0.0)
        }
    } else {
        (0.0, 0.0)
    }
}

/// The sensor: the position quantised to [`POSITION_RESOLUTION_M`].
pub fn measure(position_m: f64) -> f64 {
    libm::round(position_m / POSITION_RESOLUTION_M) * POSITION_RESOLUTION_M
}

/// The plant with the spool held over one sample and the load evaluated at each RK4 stage.
struct ClosedLoop<'a> {
    plant: &'a PaperModel,
    spool_m: f64,
    /// The end of the sample interval being integrated.
    segment_end_s: f64,
}

impl OdeSystem<3> for ClosedLoop<'_> {
    fn rhs(&self, t: f64, x: &[f64; 3], dx: &mut [f64; 3]) {
        let (f, df) = load_in_segment(t, self.segment_end_s);
        let input = PlantInput {
            spool_command_m: self.spool_m,
            load_force_n: f,
            load_force_rate_n_per_s: df,
        };
        self.plant.derivatives(t, x, &input, dx);
    }
}

/// What one closed-loop run gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// The law.
    pub law: LawKind,
    /// Samples taken (fewer than asked if the run diverged).
    pub samples: usize,
    /// RMS of the tracking error `y - x1d` over the samples (m).
    pub rmse_m: f64,
    /// Largest `|y - x1d|` (m).
    pub max_abs_error_m: f64,
    /// The plant state `[y, y', y'']` at the last sample (m, m/s, m/s²).
    pub final_state: [f64; 3],
    /// The last control output (mm of spool).
    pub final_u: f64,
    /// Samples at which the law returned its safe output.
    pub faults: usize,
    /// The first such sample and its fault.
    pub first_fault: Option<(usize, Fault)>,
    /// When the state left `|y| <= DIVERGENCE_BOUND_M` or became non-finite (s).
    pub diverged_at_s: Option<f64>,
}

/// Why a run could not start (only at start-up: its size does not matter).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum SetupError {
    /// The plant parameters were rejected.
    Plant(ParamError),
    /// A controller or estimator configuration was rejected.
    Control(ConfigError),
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Plant(e) => write!(f, "plant: {e}"),
            Self::Control(e) => write!(f, "controller: {e}"),
        }
    }
}

impl From<ParamError> for SetupError {
    fn from(e: ParamError) -> Self {
        Self::Plant(e)
    }
}

impl From<ConfigError> for SetupError {
    fn from(e: ConfigError) -> Self {
        Self::Control(e)
    }
}

/// Runs `samples` samples of the experiment with law `kind` in precision `T`, from rest at
/// `y = 0`. At sample `nan_at` (if any) the sensor returns NaN: the estimator refuses it, the
/// law gets a non-finite position and returns its safe output ([`ControlOutput::safe`]:
/// `u = 0`, the valve centred, `Fault::NonFiniteInput`), and the loop goes on.
///
/// `observe(k, signals, output)` sees every sample's controller input and output.
///
/// # Errors
/// [`SetupError`] if the plant, estimator or law rejects its configuration.
#[allow(clippy::result_large_err)]
pub fn run<T, F>(
    kind: LawKind,
    samples: usize,
    nan_at: Option<usize>,
    observe: F,
) -> Result<Summary, SetupError>
where
    T: Real,
    F: FnMut(usize, &TrackingSignals<T>, &ControlOutput<T>),
{
    let sense = |k: usize, y: f64| {
        if nan_at == Some(k) {
            f64::NAN
        } else {
            measure(y)
        }
    };
    run_with(kind, samples, sense, observe)
}

/// [`run`] with the sensor given as `sense(k, y)`: the measured position at sample `k` when the
/// true position is `y` (m). [`run`] uses [`measure`]; a study of the loop's sensitivity may
/// perturb it.
///
/// # Errors
/// [`SetupError`] if the plant, estimator or law rejects its configuration.
#[allow(clippy::result_large_err)]
pub fn run_with<T, S, F>(
    kind: LawKind,
    samples: usize,
    mut sense: S,
    mut observe: F,
) -> Result<Summary, SetupError>
where
    T: Real,
    S: FnMut(usize, f64) -> f64,
    F: FnMut(usize, &TrackingSignals<T>, &ControlOutput<T>),
{
    let plant = paper_plant()?;
    let ts = sample_period_s();
    let dt = T::from_f64(ts);
    let mut estimator =
        AbgFilter::new(AbgConfig::try_new(T::from_f64(ESTIMATOR_BANDWIDTH_HZ), dt)?);
    let mut law = paper_law::<T>(kind)?;
    let mut x = plant.rest_state(0.0, 0.0);
    let mut summary = Summary {
        law: kind,
        samples: 0,
        rmse_m: 0.0,
        max_abs_error_m: 0.0,
        final_state: x,
        final_u: 0.0,
        faults: 0,
        first_fault: None,
        diverged_at_s: None,
    };
    let mut sum_e2 = 0.0;
    let (mut velocity, mut acceleration) = (T::ZERO, T::ZERO);
    for k in 0..samples {
        let t = k as f64 * ts;
        let [x1d, x2d, x3d, jerk] = reference(t);
        let e = x[0] - x1d;
        sum_e2 += e * e;
        summary.max_abs_error_m = summary.max_abs_error_m.max(e.abs());
        summary.samples = k + 1;
        summary.final_state = x;
        let y = sense(k, x[0]);
        let y_t = T::from_f64(y);
        if let Ok(est) = estimator.update(y_t) {
            velocity = est.velocity;
            acceleration = est.acceleration;
        }
        let signals = TrackingSignals {
            reference_position: T::from_f64(x1d),
            reference_velocity: T::from_f64(x2d),
            reference_acceleration: T::from_f64(x3d),
            reference_jerk: T::from_f64(jerk),
            position: y_t,
            velocity,
            acceleration,
        };
        let out = law.update(&signals, dt);
        if out.fault != Fault::None {
            summary.faults += 1;
            if summary.first_fault.is_none() {
                summary.first_fault = Some((k, out.fault));
            }
        }
        summary.final_u = out.u.to_f64();
        observe(k, &signals, &out);
        if k + 1 == samples {
            break;
        }
        let t_next = (k + 1) as f64 * ts;
        let sys = ClosedLoop {
            plant: &plant,
            spool_m: out.u.to_f64() * SPOOL_M_PER_UNIT,
            segment_end_s: t_next,
        };
        if integrate_rk4(&sys, t, t_next, SUBSTEPS, &mut x).is_err()
            || x[0].abs() > DIVERGENCE_BOUND_M
        {
            summary.diverged_at_s = Some(t_next);
            summary.final_state = x;
            break;
        }
    }
    summary.rmse_m = libm::sqrt(sum_e2 / summary.samples as f64);
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The load and reference against hand values.
    #[test]
    fn load_and_reference() {
        assert_eq!(load(0.5), (0.0, 0.0));
        let (f, df) = load(1.0005);
        // At the end of the interval that ends at the ramp's start: still no load rate; at the
        // start of the next: the ramp's.
        assert_eq!(load_in_segment(1.0, 1.0), (0.0, 0.0));
        assert_eq!(
            load_in_segment(1.0, 1.0001).1,
            LOAD_STEP_FORCE_N / LOAD_STEP_RAMP_S
        );
        assert_eq!(
            load_in_segment(1.001, 1.001).1,
            LOAD_STEP_FORCE_N / LOAD_STEP_RAMP_S
        );
        assert!((f - 1000.0).abs() < 1e-9 && df == 2.0e6);
        assert_eq!(load(1.5), (2000.0, 0.0));
        let r = reference(0.25);
        let w = 2.0 * core::f64::consts::PI;
        assert!((r[0] - 0.05).abs() < 1e-15 && r[1].abs() < 1e-15);
        assert!((r[2] + 0.05 * w * w).abs() < 1e-12);
        assert_eq!(measure(0.012_345_6), 0.012_346);
    }

    /// With the plant at rest and a NaN sample, the law returns the safe output at that sample
    /// and the loop goes on; the fault is counted once.
    #[test]
    fn nan_measurement_gives_the_safe_output_once() {
        let mut seen = None;
        let s = run::<f32, _>(LawKind::Vscpid, 200, Some(100), |k, _, out| {
            if k == 100 {
                seen = Some(*out);
            }
        })
        .unwrap();
        assert_eq!(seen, Some(ControlOutput::safe(Fault::NonFiniteInput)));
        assert_eq!(
            (s.faults, s.first_fault),
            (1, Some((100, Fault::NonFiniteInput)))
        );
        assert_eq!(s.samples, 200);
        assert!(s.diverged_at_s.is_none());
    }
}
