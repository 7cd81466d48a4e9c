//! The "traditional PID" baseline of the paper's Section 5 (tuned gains of eq. (24)).
//!
//! With the paper's sign convention (`e = x - x_d`, eq. (4)):
//!
//! `u = -(Kp*e1 + Ki*∫e1 dt + Kd*e1')`, then `u` is clamped to the [`OutputLimits`].
//!
//! Design choices:
//!
//! * **Integral in output units.** The state is the integral *term* `I = -Σ Ki*e1*dt`
//!   (backward Euler, the current sample included), not `∫e1`; so `Ki` can change between samples
//!   without a bump.
//! * **Derivative.** [`DerivativeMode::MeasuredRate`] uses `e1' = e2` (measured or estimated
//!   velocity error); [`DerivativeMode::Filtered`] filters the difference of `e1` through
//!   `s/(τ s + 1)`, discretised exactly for ramps; [`DerivativeMode::FilteredTustin`] uses the
//!   bilinear transform. Both discrete filters reproduce the slope of a ramp exactly in steady
//!   state. The first sample after [`reset`](crate::ControlLaw::reset) has no past value and
//!   yields a zero derivative (no derivative kick).
//! * **Anti-windup.** [`AntiWindup::BackCalculation`] feeds `u - v` (saturated minus unsaturated)
//!   back into the integrator with tracking time `Tt`, discretised exactly:
//!   `I += (1 - exp(-dt/Tt)) * (u - v)`, which is stable for any `dt`.
//!   [`AntiWindup::Conditional`] (integrator clamping) integrates only up to the point where the
//!   output reaches the limit in the direction of the step, and freezes the integral while the
//!   output is saturated in that direction; an error of the opposite sign integrates at once.
//!   [`AntiWindup::None`] integrates unconditionally (a windup-prone textbook PID, useful as a
//!   reference).
//! * **Bumpless gain changes.** [`Pid::set_config`] re-bases the integral term so that the new
//!   gains give, at the last sample's error and derivative, the same unsaturated output as the old
//!   ones.

use crate::error::{non_negative, positive, ConfigError};
use crate::num::{add, dt_ok, errors, mul, sat, sub};
use crate::{ControlLaw, ControlOutput, Fault, OutputLimits, Real, TrackingSignals};

/// PID gains, in controller output units ("units", e.g. mm of spool) per error unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains<T> {
    /// Proportional gain `Kp` (units/m), finite and `>= 0`. Paper eq. (24): 1000.
    pub kp: T,
    /// Integral gain `Ki` (units/(m·s)), finite and `>= 0`. Not given in the paper.
    pub ki: T,
    /// Derivative gain `Kd` (units/(m/s)), finite and `>= 0`. Paper eq. (24): 80.
    pub kd: T,
}

impl<T: Real> PidGains<T> {
    /// The paper's PID gains, eq. (24): `Kp = 1000`, `Kd = 80`, and `Ki = 0` (the paper gives
    /// none).
    pub fn paper() -> Self {
        Self {
            kp: T::from_f64(1000.0),
            ki: T::ZERO,
            kd: T::from_f64(80.0),
        }
    }
}

/// How the PID obtains `e1'`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DerivativeMode<T> {
    /// `e1' = e2`, the measured (or estimated) velocity error.
    MeasuredRate,
    /// First-order filtered derivative `s/(τ s + 1)` of `e1`, discretised exactly for ramp
    /// inputs: `d_k = β d_{k-1} + (1 - β)/dt * (e1_k - e1_{k-1})`, `β = exp(-dt/τ)`.
    Filtered {
        /// Filter time constant `τ` (s), finite and `> 0`.
        time_constant_s: T,
    },
    /// The same filter discretised by Tustin (bilinear) transform:
    /// `d_k = ((2τ - dt) d_{k-1} + 2 (e1_k - e1_{k-1})) / (2τ + dt)`.
    FilteredTustin {
        /// Filter time constant `τ` (s), finite and `> 0`.
        time_constant_s: T,
    },
}

/// Integrator anti-windup strategy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AntiWindup<T> {
    /// No anti-windup: the integrator always integrates (only the output is clamped).
    None,
    /// Back-calculation: `dI/dt = -Ki*e1 + (u - v)/Tt`, with the tracking term discretised exactly.
    BackCalculation {
        /// Tracking time constant `Tt` (s), finite and `> 0`; a common choice is
        /// `sqrt(Ti*Td)` with `Ti = Kp/Ki`, `Td = Kd/Kp`.
        tracking_time_s: T,
    },
    /// Conditional integration (clamping): the integration step is cut so that it never drives
    /// the output past a limit in the step's direction, so the integral is frozen while the output
    /// is saturated that way; steps that pull out of saturation are always taken.
    Conditional,
}

/// A validated, immutable PID configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidConfig<T> {
    gains: PidGains<T>,
    derivative: DerivativeMode<T>,
    limits: OutputLimits<T>,
    anti_windup: AntiWindup<T>,
    velocity_feedforward: T,
}

impl<T: Real> PidConfig<T> {
    /// Validates and builds a configuration.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] / [`ConfigError::Negative`] for `"gains.kp"`, `"gains.ki"`,
    /// `"gains.kd"`; [`ConfigError::NonFinite`] / [`ConfigError::NonPositive`] for
    /// `"derivative.time_constant_s"` and `"anti_windup.tracking_time_s"`.
    pub fn try_new(
        gains: PidGains<T>,
        derivative: DerivativeMode<T>,
        limits: OutputLimits<T>,
        anti_windup: AntiWindup<T>,
    ) -> Result<Self, ConfigError> {
        non_negative(gains.kp, "gains.kp")?;
        non_negative(gains.ki, "gains.ki")?;
        non_negative(gains.kd, "gains.kd")?;
        match derivative {
            DerivativeMode::MeasuredRate => {}
            DerivativeMode::Filtered { time_constant_s }
            | DerivativeMode::FilteredTustin { time_constant_s } => {
                positive(time_constant_s, "derivative.time_constant_s")?;
            }
        }
        if let AntiWindup::BackCalculation { tracking_time_s } = anti_windup {
            positive(tracking_time_s, "anti_windup.tracking_time_s")?;
        }
        Ok(Self {
            gains,
            derivative,
            limits,
            anti_windup,
            velocity_feedforward: T::ZERO,
        })
    }

    /// The configuration with a velocity feedforward `Kff` (output units per m/s): the output
    /// gains `+Kff·x2d`, the reference velocity times `Kff` (`Kff = 1/Kv`, the inverse of the
    /// valve-cylinder velocity gain, makes the valve open as far as the reference's speed
    /// needs, so the loop corrects only what the feedforward misses). Default 0: none.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] / [`ConfigError::Negative`] for `"velocity_feedforward"`.
    pub fn with_velocity_feedforward(self, kff: T) -> Result<Self, ConfigError> {
        non_negative(kff, "velocity_feedforward")?;
        Ok(Self {
            velocity_feedforward: kff,
            ..self
        })
    }

    /// The gains.
    pub fn gains(&self) -> PidGains<T> {
        self.gains
    }
    /// The derivative mode.
    pub fn derivative(&self) -> DerivativeMode<T> {
        self.derivative
    }
    /// The output limits.
    pub fn limits(&self) -> OutputLimits<T> {
        self.limits
    }
    /// The anti-windup strategy.
    pub fn anti_windup(&self) -> AntiWindup<T> {
        self.anti_windup
    }
    /// The velocity feedforward `Kff` (output units per m/s; 0: none).
    pub fn velocity_feedforward(&self) -> T {
        self.velocity_feedforward
    }
}

/// The PID state: integral term, derivative filter and the last sample (for bumpless changes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PidState<T> {
    /// Integral term `I` (output units), already with the paper's minus sign.
    pub(crate) integral: T,
    /// Last (filtered) derivative `e1'` (m/s).
    pub(crate) derivative: T,
    /// Last `e1` (m).
    pub(crate) last_e1: T,
    /// `false` until the first valid update after construction or reset.
    pub(crate) primed: bool,
}

impl<T: Real> PidState<T> {
    fn cleared() -> Self {
        Self {
            integral: T::ZERO,
            derivative: T::ZERO,
            last_e1: T::ZERO,
            primed: false,
        }
    }
}

/// The `dt`-dependent factors of the derivative filter and of the back-calculation, for the last
/// `dt` seen: with a constant sample period they cost no `exp` per update (recomputed each
/// update they take about 2/3 of a full-featured update's time). A pure function of
/// `(config, dt)`, so the outputs equal those of a recomputation at every update bit for bit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct DtFactors<T> {
    /// The `dt` these are for; 0 (never a valid `dt`) means "not computed yet".
    dt: T,
    /// `β = exp(-dt/τ)` of [`DerivativeMode::Filtered`] (0 otherwise).
    pub(crate) beta: T,
    /// `(1 - β)/dt`, saturated.
    pub(crate) gain: T,
    /// `1 - exp(-dt/Tt)` of [`AntiWindup::BackCalculation`] (0 otherwise).
    pub(crate) tracking: T,
}

impl<T: Real> DtFactors<T> {
    fn unset() -> Self {
        Self {
            dt: T::ZERO,
            beta: T::ZERO,
            gain: T::ZERO,
            tracking: T::ZERO,
        }
    }

    pub(crate) fn compute(cfg: &PidConfig<T>, dt: T) -> Self {
        let beta = match cfg.derivative {
            DerivativeMode::Filtered { time_constant_s } => (-(dt / time_constant_s)).exp(),
            _ => T::ZERO,
        };
        let tracking = match cfg.anti_windup {
            AntiWindup::BackCalculation { tracking_time_s } => {
                T::ONE - (-(dt / tracking_time_s)).exp()
            }
            _ => T::ZERO,
        };
        Self {
            dt,
            beta,
            gain: sat((T::ONE - beta) / dt),
            tracking,
        }
    }
}

/// The traditional PID of Section 5: `u = -(Kp*e1 + Ki*∫e1 + Kd*e1')`, clamped.
///
/// ```
/// use vscpid_control::{
///     AntiWindup, ControlLaw, DerivativeMode, OutputLimits, Pid, PidConfig, PidGains,
///     TrackingSignals,
/// };
/// // Eq. (24): Kp = 1000, Kd = 80 (u in mm of spool); no integral gain.
/// let gains = PidGains { kp: 1000.0, ki: 0.0, kd: 80.0 };
/// let limits = OutputLimits::try_new(-10.0, 10.0)?;
/// let config = PidConfig::try_new(gains, DerivativeMode::MeasuredRate, limits, AntiWindup::Conditional)?;
/// let mut pid = Pid::new(config);
/// // 20 mm below the set-point, at rest: e1 = -0.02 m, so u = -Kp*e1 = +20, clamped to 10.
/// let signals = TrackingSignals {
///     reference_position: 0.02,
///     reference_velocity: 0.0,
///     reference_acceleration: 0.0,
///     reference_jerk: 0.0,
///     position: 0.0,
///     velocity: 0.0,
///     acceleration: 0.0,
/// };
/// let out = pid.update(&signals, 1e-4);
/// assert_eq!(out.u, 10.0);
/// assert!(out.saturated);
/// # Ok::<(), vscpid_control::ConfigError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pid<T> {
    config: PidConfig<T>,
    pub(crate) state: PidState<T>,
    factors: DtFactors<T>,
}

impl<T: Real> Pid<T> {
    /// A PID with cleared state.
    pub fn new(config: PidConfig<T>) -> Self {
        Self {
            config,
            state: PidState::cleared(),
            factors: DtFactors::unset(),
        }
    }

    /// The active configuration.
    pub fn config(&self) -> &PidConfig<T> {
        &self.config
    }

    /// The current integral term `I = -Σ Ki*e1*dt` (+ anti-windup corrections), output units.
    pub fn integral_term(&self) -> T {
        self.state.integral
    }

    /// Swaps the configuration between samples without a bump.
    ///
    /// The integral term is re-based by `pd_old - pd_new`, both evaluated at the last sample's
    /// `e1` and `e1'`, so the unsaturated output is continuous for a constant error. If the new
    /// `Ki` is 0 the integral term is cleared instead (a PD law has no integrator to absorb the
    /// difference, and a frozen offset would bias it forever), so that change may bump.
    pub fn set_config(&mut self, config: PidConfig<T>) {
        let st = &mut self.state;
        if config.gains.ki == T::ZERO {
            st.integral = T::ZERO;
        } else if st.primed {
            let pd_old = pd(&self.config.gains, st.last_e1, st.derivative);
            let pd_new = pd(&config.gains, st.last_e1, st.derivative);
            st.integral = add(st.integral, sub(pd_old, pd_new));
        }
        self.config = config;
        self.factors = DtFactors::unset();
    }
}

/// `-(Kp*e1 + Kd*d)`, saturated.
#[inline]
fn pd<T: Real>(g: &PidGains<T>, e1: T, d: T) -> T {
    -add(mul(g.kp, e1), mul(g.kd, d))
}

/// The PD part plus the velocity feedforward `Kff·x2d` (the PD part itself, bit for bit,
/// without one).
#[inline]
pub(crate) fn with_feedforward<T: Real>(pd_term: T, kff: T, reference_velocity: T) -> T {
    if kff == T::ZERO {
        pd_term
    } else {
        add(pd_term, mul(kff, reference_velocity))
    }
}

impl<T: Real> ControlLaw<T> for Pid<T> {
    fn update(&mut self, signals: &TrackingSignals<T>, dt: T) -> ControlOutput<T> {
        if !signals.is_finite() {
            return ControlOutput::safe(Fault::NonFiniteInput);
        }
        if !dt_ok(dt) {
            return ControlOutput::safe(Fault::InvalidDt);
        }
        let cfg = &self.config;
        let g = &cfg.gains;
        let (e1, e2, _) = errors(signals);
        let st = self.state;
        if self.factors.dt != dt {
            self.factors = DtFactors::compute(cfg, dt);
        }
        let factors = self.factors;

        // Derivative e1'.
        let derivative = match cfg.derivative {
            DerivativeMode::MeasuredRate => e2,
            DerivativeMode::Filtered { .. } => {
                if st.primed {
                    let (beta, gain) = (factors.beta, factors.gain);
                    add(mul(beta, st.derivative), mul(gain, sub(e1, st.last_e1)))
                } else {
                    T::ZERO
                }
            }
            DerivativeMode::FilteredTustin { time_constant_s } => {
                if st.primed {
                    let half = T::from_f64(0.5);
                    let r = sat(dt / time_constant_s * half); // dt/(2τ)
                    let a = (T::ONE - r) / (T::ONE + r);
                    let b = T::ONE / (time_constant_s + dt * half); // 2/(2τ + dt)
                    add(mul(a, st.derivative), mul(b, sub(e1, st.last_e1)))
                } else {
                    T::ZERO
                }
            }
        };

        let pd_term = with_feedforward(
            pd(g, e1, derivative),
            cfg.velocity_feedforward,
            signals.reference_velocity,
        );
        // Backward-Euler integration step (paper sign): ΔI = -Ki*e1*dt.
        let step = -mul(mul(g.ki, e1), dt);
        let candidate = add(st.integral, step);
        let limits = cfg.limits;

        let (integral_term, next_integral) = match cfg.anti_windup {
            AntiWindup::None => (candidate, candidate),
            AntiWindup::Conditional => {
                // Integrate, but never past the point where the step itself drives the output
                // beyond a limit; if the PD part alone saturates, the integral is frozen.
                let v = add(pd_term, candidate);
                let i = if step > T::ZERO && v > limits.max() {
                    st.integral.max(sub(limits.max(), pd_term))
                } else if step < T::ZERO && v < limits.min() {
                    st.integral.min(sub(limits.min(), pd_term))
                } else {
                    candidate
                };
                (i, i)
            }
            AntiWindup::BackCalculation { .. } => {
                let v = add(pd_term, candidate);
                let u = limits.clamp(v);
                let k = factors.tracking;
                (candidate, add(candidate, mul(k, sub(u, v))))
            }
        };

        let v = add(pd_term, integral_term);
        let u = limits.clamp(v);
        self.state = PidState {
            integral: next_integral,
            derivative,
            last_e1: e1,
            primed: true,
        };
        ControlOutput {
            u,
            pd_term,
            integral_term,
            switching_term: T::ZERO,
            equivalent_term: T::ZERO,
            s: T::ZERO,
            saturated: limits.is_saturating(v),
            fault: Fault::None,
        }
    }

    fn reset(&mut self) {
        self.state = PidState::cleared();
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    fn sig(e1: f64, e2: f64) -> TrackingSignals<f64> {
        TrackingSignals {
            reference_position: 0.0,
            reference_velocity: 0.0,
            reference_acceleration: 0.0,
            reference_jerk: 0.0,
            position: e1,
            velocity: e2,
            acceleration: 0.0,
        }
    }

    fn wide() -> OutputLimits<f64> {
        OutputLimits::try_new(-1e9, 1e9).unwrap()
    }

    fn cfg(
        kp: f64,
        ki: f64,
        kd: f64,
        aw: AntiWindup<f64>,
        lim: OutputLimits<f64>,
    ) -> PidConfig<f64> {
        PidConfig::try_new(
            PidGains { kp, ki, kd },
            DerivativeMode::MeasuredRate,
            lim,
            aw,
        )
        .unwrap()
    }

    #[test]
    fn velocity_feedforward_adds_kff_times_the_reference_velocity() {
        // On the reference (e1 = e2 = 0) the output is the feedforward alone; off it, the PD
        // part plus the feedforward: 1000·0.01 + 80·(-0.05) → -(10 - 4) + 2·0.3 = -5.4.
        let limits = OutputLimits::try_new(-1e6, 1e6).unwrap();
        let gains = PidGains {
            kp: 1000.0,
            ki: 0.0,
            kd: 80.0,
        };
        let cfg = PidConfig::try_new(
            gains,
            DerivativeMode::MeasuredRate,
            limits,
            AntiWindup::None,
        )
        .unwrap()
        .with_velocity_feedforward(2.0)
        .unwrap();
        let mut pid = Pid::new(cfg);
        let on = TrackingSignals {
            reference_position: 0.1,
            reference_velocity: 0.3,
            reference_acceleration: 0.0,
            reference_jerk: 0.0,
            position: 0.1,
            velocity: 0.3,
            acceleration: 0.0,
        };
        assert_eq!(pid.update(&on, 1e-4).u, 0.6);
        let off = TrackingSignals {
            position: 0.11,
            velocity: 0.25,
            ..on
        };
        let out = pid.update(&off, 1e-4);
        assert!(
            (out.u - (-(1000.0 * 0.01 + 80.0 * -0.05) + 0.6)).abs() < 1e-12,
            "{}",
            out.u
        );
        assert!(matches!(
            cfg.with_velocity_feedforward(-1.0),
            Err(ConfigError::Negative { .. })
        ));
    }

    #[test]
    fn proportional_and_derivative_signs() {
        // kp = 2, e1 = 0.5 -> pd = -1; kd = 3, e2 = -0.25 -> +0.75; total -0.25.
        let mut pid = Pid::new(cfg(2.0, 0.0, 3.0, AntiWindup::None, wide()));
        let out = pid.update(&sig(0.5, -0.25), 0.01);
        assert_eq!(out.pd_term, -0.25);
        assert_eq!(out.integral_term, 0.0);
        assert_eq!(out.u, -0.25);
        assert!(!out.saturated);
        assert_eq!(out.fault, Fault::None);
    }

    #[test]
    fn works_in_f32() {
        // kp = 2, e1 = 0.5 -> pd = -1; ki = 1, dt = 0.5 -> step -0.25 would give v = -1.25 below
        // min = -1.125, so conditional integration cuts I to min - pd = -0.125.
        let c = PidConfig::try_new(
            PidGains {
                kp: 2.0_f32,
                ki: 1.0,
                kd: 0.0,
            },
            DerivativeMode::MeasuredRate,
            OutputLimits::try_new(-1.125, 1.0).unwrap(),
            AntiWindup::Conditional,
        )
        .unwrap();
        let mut pid = Pid::new(c);
        let s = TrackingSignals {
            reference_position: 0.0_f32,
            reference_velocity: 0.0,
            reference_acceleration: 0.0,
            reference_jerk: 0.0,
            position: 0.5,
            velocity: 0.0,
            acceleration: 0.0,
        };
        let out = pid.update(&s, 0.5);
        assert_eq!(
            (out.pd_term, out.integral_term, out.u),
            (-1.0, -0.125, -1.125)
        );
        // Further steps in the same direction are frozen at the limit.
        let out = pid.update(&s, 0.5);
        assert_eq!(
            (out.integral_term, out.u, out.saturated),
            (-0.125, -1.125, false)
        );
    }

    #[test]
    fn integral_after_n_steps() {
        // ki = 4, e1 = 0.5, dt = 0.25: each step adds -4*0.5*0.25 = -0.5; after 8 steps -4.
        let mut pid = Pid::new(cfg(0.0, 4.0, 0.0, AntiWindup::None, wide()));
        let mut out = ControlOutput::safe(Fault::None);
        for _ in 0..8 {
            out = pid.update(&sig(0.5, 0.0), 0.25);
        }
        assert_eq!(out.integral_term, -4.0);
        assert_eq!(out.u, -4.0);
        assert_eq!(pid.integral_term(), -4.0);
        pid.reset();
        assert_eq!(pid.integral_term(), 0.0);
    }

    #[test]
    fn asymmetric_saturation() {
        let lim = OutputLimits::try_new(-1.0, 3.0).unwrap();
        let mut pid = Pid::new(cfg(10.0, 0.0, 0.0, AntiWindup::None, lim));
        let out = pid.update(&sig(-1.0, 0.0), 0.01); // v = +10
        assert_eq!((out.u, out.pd_term, out.saturated), (3.0, 10.0, true));
        let out = pid.update(&sig(1.0, 0.0), 0.01); // v = -10
        assert_eq!((out.u, out.saturated), (-1.0, true));
    }

    /// Saturates with e1 = -5 for 2 s, then reverses the error to +0.1 and returns the time
    /// (s) until u becomes negative (i.e. the integrator has unwound).
    fn unwind_time(aw: AntiWindup<f64>) -> f64 {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        let mut pid = Pid::new(cfg(1.0, 10.0, 0.0, aw, lim));
        let dt = 0.001;
        for _ in 0..2000 {
            let out = pid.update(&sig(-5.0, 0.0), dt);
            assert!(out.saturated && out.u == 1.0);
        }
        for k in 1..=1_000_000 {
            if pid.update(&sig(0.1, 0.0), dt).u < 0.0 {
                return k as f64 * dt;
            }
        }
        f64::INFINITY
    }

    #[test]
    fn back_calculation_unwinds_faster() {
        let none = unwind_time(AntiWindup::None);
        let bc = unwind_time(AntiWindup::BackCalculation {
            tracking_time_s: 0.05,
        });
        let cond = unwind_time(AntiWindup::Conditional);
        // Without anti-windup the integral reaches 10*5*2 = 100 and needs ~100/(10*0.1) = 100 s
        // of a 0.1 error to unwind. Back-calculation settles where ki*5 = (I + 4)/Tt, i.e.
        // I ≈ -1.5, and conditional integration keeps I = 0: both unwind at once.
        assert!(none > 90.0, "no anti-windup: {none} s");
        assert!(bc < 0.5, "back-calculation: {bc} s");
        assert!(cond < 0.5, "conditional: {cond} s");
        assert!(bc * 100.0 < none);
    }

    #[test]
    fn conditional_integration_freezes() {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        // kp = 1, e1 = -2: pd = +2 already saturates upwards; the step -ki*e1*dt = +0.2 would
        // push further, so the integral stays frozen at 0.
        let mut pid = Pid::new(cfg(1.0, 1.0, 0.0, AntiWindup::Conditional, lim));
        for _ in 0..50 {
            let out = pid.update(&sig(-2.0, 0.0), 0.1);
            assert!(out.saturated);
            assert_eq!((out.u, out.integral_term), (1.0, 0.0));
        }
        // Error reversal: integration resumes at once (-1*0.5*0.1 = -0.05 per step).
        let out = pid.update(&sig(0.5, 0.0), 0.1);
        assert_eq!(out.integral_term, -0.05);
        assert_eq!(out.u, -0.55);
    }

    #[test]
    fn conditional_integration_clamps_at_the_limit() {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        // kp = 0.1, e1 = -2: pd = 0.2, step = +0.2: I = 0.2, 0.4, 0.6, 0.8, then it would
        // overshoot, so I is held at max - pd = 0.8 and u sits exactly at the limit.
        let mut pid = Pid::new(cfg(0.1, 1.0, 0.0, AntiWindup::Conditional, lim));
        let mut out = ControlOutput::safe(Fault::None);
        for _ in 0..50 {
            out = pid.update(&sig(-2.0, 0.0), 0.1);
        }
        assert!(
            (out.integral_term - 0.8).abs() < 1e-12,
            "{}",
            out.integral_term
        );
        assert!((out.u - 1.0).abs() < 1e-12);
    }

    #[test]
    fn bumpless_gain_change() {
        let lim = OutputLimits::try_new(-100.0, 100.0).unwrap();
        let aw = AntiWindup::BackCalculation {
            tracking_time_s: 0.1,
        };
        let mut a = Pid::new(cfg(2.0, 3.0, 0.5, aw, lim));
        for _ in 0..10 {
            a.update(&sig(0.4, 0.1), 0.01);
        }
        let mut b = a;
        b.set_config(cfg(7.0, 3.0, 2.0, aw, lim));
        let ua = a.update(&sig(0.4, 0.1), 0.01).u;
        let ub = b.update(&sig(0.4, 0.1), 0.01).u;
        assert!((ua - ub).abs() < 1e-12, "{ua} vs {ub}");

        // Changing Ki only: the next output differs by the integration step only.
        let mut c = a;
        let mut d = a;
        d.set_config(cfg(2.0, 5.0, 0.5, aw, lim));
        let uc = c.update(&sig(0.4, 0.1), 0.01).u;
        let ud = d.update(&sig(0.4, 0.1), 0.01).u;
        assert!((uc - ud - 2.0 * 0.4 * 0.01).abs() < 1e-12, "{uc} vs {ud}");
    }

    #[test]
    fn set_config_to_pd_clears_integral() {
        let mut a = Pid::new(cfg(1.0, 1.0, 0.0, AntiWindup::None, wide()));
        a.update(&sig(1.0, 0.0), 1.0);
        assert_eq!(a.integral_term(), -1.0);
        a.set_config(cfg(1.0, 0.0, 0.0, AntiWindup::None, wide()));
        assert_eq!(a.integral_term(), 0.0);
    }

    fn ramp_derivative(mode: DerivativeMode<f64>) -> f64 {
        let c = PidConfig::try_new(
            PidGains {
                kp: 0.0,
                ki: 0.0,
                kd: 1.0,
            },
            mode,
            wide(),
            AntiWindup::None,
        )
        .unwrap();
        let mut pid = Pid::new(c);
        let (slope, dt) = (0.3, 0.001);
        let mut d = 0.0;
        for k in 0..2000 {
            // e1 = slope*t; velocity channel deliberately wrong to prove it is unused.
            d = -pid.update(&sig(slope * k as f64 * dt, 99.0), dt).pd_term;
        }
        d
    }

    #[test]
    fn filtered_derivative_of_ramp_converges_to_slope() {
        let exact = ramp_derivative(DerivativeMode::Filtered {
            time_constant_s: 0.02,
        });
        let tustin = ramp_derivative(DerivativeMode::FilteredTustin {
            time_constant_s: 0.02,
        });
        assert!((exact - 0.3).abs() < 1e-9, "{exact}");
        assert!((tustin - 0.3).abs() < 1e-9, "{tustin}");
    }

    #[test]
    fn first_filtered_sample_has_no_kick() {
        let c = PidConfig::try_new(
            PidGains {
                kp: 0.0,
                ki: 0.0,
                kd: 1.0,
            },
            DerivativeMode::Filtered {
                time_constant_s: 0.01,
            },
            wide(),
            AntiWindup::None,
        )
        .unwrap();
        let mut pid = Pid::new(c);
        assert_eq!(pid.update(&sig(5.0, 0.0), 0.001).pd_term, 0.0);
    }

    #[test]
    fn faults_leave_state_unchanged() {
        let mut pid = Pid::new(cfg(1.0, 1.0, 1.0, AntiWindup::Conditional, wide()));
        pid.update(&sig(0.1, 0.0), 0.01);
        let before = pid;
        let out = pid.update(&sig(f64::NAN, 0.0), 0.01);
        assert_eq!(out, ControlOutput::safe(Fault::NonFiniteInput));
        assert_eq!(pid, before);
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let out = pid.update(&sig(0.1, 0.0), dt);
            assert_eq!(out, ControlOutput::safe(Fault::InvalidDt));
            assert_eq!(pid, before);
        }
    }

    #[test]
    fn constructor_errors_name_fields() {
        let lim = wide();
        let g = PidGains {
            kp: 1.0,
            ki: 1.0,
            kd: 1.0,
        };
        let m = DerivativeMode::MeasuredRate;
        let aw = AntiWindup::None;
        let check = |r: Result<PidConfig<f64>, ConfigError>, field: &str, range: &str| {
            let t = r.unwrap_err().to_string();
            assert!(t.contains(field) && t.contains(range), "{t}");
        };
        check(
            PidConfig::try_new(PidGains { kp: -1.0, ..g }, m, lim, aw),
            "gains.kp",
            ">= 0",
        );
        check(
            PidConfig::try_new(PidGains { ki: f64::NAN, ..g }, m, lim, aw),
            "gains.ki",
            "finite",
        );
        check(
            PidConfig::try_new(PidGains { kd: -0.1, ..g }, m, lim, aw),
            "gains.kd",
            ">= 0",
        );
        check(
            PidConfig::try_new(
                g,
                DerivativeMode::Filtered {
                    time_constant_s: 0.0,
                },
                lim,
                aw,
            ),
            "derivative.time_constant_s",
            "> 0",
        );
        check(
            PidConfig::try_new(
                g,
                DerivativeMode::FilteredTustin {
                    time_constant_s: f64::INFINITY,
                },
                lim,
                aw,
            ),
            "derivative.time_constant_s",
            "finite",
        );
        check(
            PidConfig::try_new(
                g,
                m,
                lim,
                AntiWindup::BackCalculation {
                    tracking_time_s: -1.0,
                },
            ),
            "anti_windup.tracking_time_s",
            "> 0",
        );
        assert!(PidConfig::try_new(g, m, lim, AntiWindup::Conditional).is_ok());
    }
}
