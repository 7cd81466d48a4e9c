//! Variable structure compensation PID (VSCPID), the paper's law, eq. (8):
//!
//! `u = -(Kp*e1 + Kd*e1') - h*switch(s)`, with `s = λ1*e1 + λ2*e2 + e3` (eq. (5)),
//!
//! where `switch = sign` in the paper (see [`Switching`] for continuous options) and
//! `e1' = e2`, the measured or estimated velocity error. The tuned PD part replaces the
//! model-based equivalent control of classic SMC (eq. (7)); the switching part compensates the
//! bounded disturbance and model error (Theorem 1, eq. (10)). Paper gains: eq. (24)
//! `Kp = 1000`, `Kd = 80`; eq. (25) `λ1 = 200`, `λ2 = 1`, `h = 2`.
//!
//! Output breakdown: `pd_term = -(Kp*e1 + Kd*e2)`, `switching_term = -h*switch(s)`, `s`.
//! The law is static (no state): [`Vscpid::set_config`] simply swaps the gains.

use crate::lanes::{self, faults, map2, OutputLanes, SignalLanes};
use crate::num::{add, dt_ok, errors, mul};
use crate::surface::sliding_surface;
use crate::vs_config::VsLanes;
use crate::{ControlLaw, ControlOutput, Fault, Real, TrackingSignals, VsConfig};

/// The configuration of a VSCPID law (the same type as VSPID's, [`VsConfig`]).
pub type VscpidConfig<T> = VsConfig<T>;

/// The VSCPID law of eq. (8).
///
/// ```
/// use vscpid_control::{ControlLaw, OutputLimits, Switching, TrackingSignals, Vscpid, VscpidConfig, VsGains};
/// // Eq. (24)–(25) gains, u in mm of spool.
/// let limits = OutputLimits::try_new(-1e6, 1e6)?;
/// let mut law = Vscpid::new(VscpidConfig::try_new(VsGains::paper(), Switching::Sign, limits)?);
/// // e1 = -0.02 m at rest: PD part -(Kp e1) = 20, s = -4 < 0 so -h sign(s) = +2: u = 22.
/// let signals = TrackingSignals {
///     reference_position: 0.02,
///     reference_velocity: 0.0,
///     reference_acceleration: 0.0,
///     reference_jerk: 0.0,
///     position: 0.0,
///     velocity: 0.0,
///     acceleration: 0.0,
/// };
/// let out = law.update(&signals, 1e-4);
/// assert_eq!((out.pd_term, out.switching_term, out.u), (20.0, 2.0, 22.0));
/// # Ok::<(), vscpid_control::ConfigError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vscpid<T> {
    config: VscpidConfig<T>,
}

impl<T: Real> Vscpid<T> {
    /// A VSCPID law.
    pub fn new(config: VscpidConfig<T>) -> Self {
        Self { config }
    }
    /// The active configuration.
    pub fn config(&self) -> &VscpidConfig<T> {
        &self.config
    }
    /// Swaps the configuration (the law has no state, so nothing else changes).
    pub fn set_config(&mut self, config: VscpidConfig<T>) {
        self.config = config;
    }
}

impl<T: Real> ControlLaw<T> for Vscpid<T> {
    fn update(&mut self, signals: &TrackingSignals<T>, dt: T) -> ControlOutput<T> {
        if !signals.is_finite() {
            return ControlOutput::safe(Fault::NonFiniteInput);
        }
        if !dt_ok(dt) {
            return ControlOutput::safe(Fault::InvalidDt);
        }
        let g = self.config.gains();
        let (e1, e2, e3) = errors(signals);
        let s = sliding_surface(g.lambda1, g.lambda2, e1, e2, e3);
        let pd_term = -add(mul(g.kp, e1), mul(g.kd, e2));
        let switching_term = -mul(g.h, self.config.switching().eval(s));
        let v = add(pd_term, switching_term);
        let limits = self.config.limits();
        ControlOutput {
            u: limits.clamp(v),
            pd_term,
            integral_term: T::ZERO,
            switching_term,
            equivalent_term: T::ZERO,
            s,
            saturated: limits.is_saturating(v),
            fault: Fault::None,
        }
    }

    fn reset(&mut self) {}
}

/// `L` VSCPID laws at once ([`crate::lanes`]): lane `i` gives the bits of
/// [`Vscpid::update`] of law `i`, with the switching as selects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VscpidLanes<T, const L: usize> {
    lanes: VsLanes<T, L>,
}

impl<T: Real, const L: usize> VscpidLanes<T, L> {
    /// The lanes of `laws`, or `None` when their switching functions are not all of one kind.
    pub fn of(laws: &[Vscpid<T>; L]) -> Option<Self> {
        VsLanes::of(core::array::from_fn(|i| *laws[i].config())).map(|lanes| Self { lanes })
    }

    /// Eq. (8) in every lane: [`Vscpid::update`] lane by lane.
    #[inline(always)]
    pub fn update(&self, signals: &SignalLanes<T, L>, dt: T) -> OutputLanes<T, L> {
        let g = &self.lanes;
        let fault = faults(signals, dt);
        let (e1, e2, e3) = lanes::errors(signals);
        let s = g.surface(&e1, &e2, &e3);
        let pd_term: [T; L] =
            lanes::each(|i| -lanes::add(lanes::mul(g.kp[i], e1[i]), lanes::mul(g.kd[i], e2[i])));
        let sw = g.switching.eval(&s);
        let switching_term: [T; L] = lanes::each(|i| -lanes::mul(g.h[i], sw[i]));
        let v = map2(&pd_term, &switching_term, lanes::add);
        let (u, saturated) = g.limits.clamp(&v);
        let mut out = OutputLanes {
            u,
            pd_term,
            integral_term: [T::ZERO; L],
            switching_term,
            equivalent_term: [T::ZERO; L],
            s,
            saturated,
            fault,
        };
        out.apply_faults();
        out
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::{OutputLimits, Switching, VsGains};
    use std::string::ToString;

    fn sig(e1: f64, e2: f64, e3: f64) -> TrackingSignals<f64> {
        TrackingSignals {
            reference_position: 1.0,
            reference_velocity: 0.5,
            reference_acceleration: -0.25,
            reference_jerk: 3.0,
            position: 1.0 + e1,
            velocity: 0.5 + e2,
            acceleration: -0.25 + e3,
        }
    }

    fn gains() -> VsGains<f64> {
        VsGains {
            kp: 2.0,
            kd: 4.0,
            lambda1: 200.0,
            lambda2: 1.0,
            h: 3.0,
        }
    }

    fn law(sw: Switching<f64>, lo: f64, hi: f64) -> Vscpid<f64> {
        let lim = OutputLimits::try_new(lo, hi).unwrap();
        Vscpid::new(VscpidConfig::try_new(gains(), sw, lim).unwrap())
    }

    #[test]
    fn hand_worked_eq8() {
        // e1 = 0.5, e2 = -0.25, e3 = 0: s = 200*0.5 - 0.25 = 99.75 > 0.
        // pd = -(2*0.5 + 4*(-0.25)) = -(1 - 1) = 0; switching = -3*sign(s) = -3; u = -3.
        let mut c = law(Switching::Sign, -10.0, 10.0);
        let out = c.update(&sig(0.5, -0.25, 0.0), 0.001);
        assert_eq!(out.s, 99.75);
        assert_eq!(out.pd_term, 0.0);
        assert_eq!(out.switching_term, -3.0);
        assert_eq!(out.u, -3.0);
        assert_eq!((out.integral_term, out.equivalent_term), (0.0, 0.0));
        assert!(!out.saturated);
        // Mirror: e1 = -0.5, e2 = 0.25 -> s < 0, u = +3.
        assert_eq!(c.update(&sig(-0.5, 0.25, 0.0), 0.001).u, 3.0);
    }

    #[test]
    fn pd_sign_convention() {
        // e1 = 0.5 (position above the reference), e2 = 0: pd = -kp*e1 = -1.
        let mut c = law(Switching::Sign, -10.0, 10.0);
        let out = c.update(&sig(0.5, 0.0, 0.0), 0.001);
        assert_eq!(out.pd_term, -1.0);
        assert_eq!(out.u, -4.0);
    }

    #[test]
    fn boundary_layer_and_saturation() {
        // s = 200*0.001 + 0 + 0 = 0.2; saturation layer 0.4 -> switch = 0.5; h*0.5 = 1.5.
        // pd = -0.002; v = -1.502; limits [-1, 5] -> u = -1, saturated.
        let mut c = law(Switching::saturation(0.4).unwrap(), -1.0, 5.0);
        let out = c.update(&sig(0.001, 0.0, 0.0), 0.001);
        assert!((out.switching_term + 1.5).abs() < 1e-12);
        assert!((out.pd_term + 0.002).abs() < 1e-15);
        assert_eq!(out.u, -1.0);
        assert!(out.saturated);
    }

    #[test]
    fn non_finite_input_is_safe() {
        let mut c = law(Switching::Sign, -10.0, 10.0);
        let mut s = sig(0.1, 0.0, 0.0);
        s.reference_jerk = f64::INFINITY;
        assert_eq!(
            c.update(&s, 0.001),
            ControlOutput::safe(Fault::NonFiniteInput)
        );
        assert_eq!(
            c.update(&sig(0.1, 0.0, 0.0), -0.001),
            ControlOutput::safe(Fault::InvalidDt)
        );
    }

    #[test]
    fn constructor_errors_name_fields() {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        let g = gains();
        let sw = Switching::Sign;
        let check = |g: VsGains<f64>, sw: Switching<f64>, field: &str, range: &str| {
            let t = VscpidConfig::try_new(g, sw, lim).unwrap_err().to_string();
            assert!(t.contains(field) && t.contains(range), "{t}");
        };
        check(VsGains { kp: -1.0, ..g }, sw, "gains.kp", ">= 0");
        check(VsGains { kd: f64::NAN, ..g }, sw, "gains.kd", "finite");
        check(VsGains { lambda1: 0.0, ..g }, sw, "gains.lambda1", "> 0");
        check(VsGains { lambda2: -1.0, ..g }, sw, "gains.lambda2", "> 0");
        check(VsGains { h: -2.0, ..g }, sw, "gains.h", ">= 0");
        check(g, Switching::Tanh { width: 0.0 }, "switching.width", "> 0");
    }
}
