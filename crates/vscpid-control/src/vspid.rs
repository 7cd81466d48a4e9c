//! Variable structure PID (VSPID) of Jafarov et al. (the paper's ref. [17]), eq. (26):
//!
//! `u = -[h + Kp*|e1| + Kd*|e1'|] * switch(s)`, with `s = λ1*e1 + λ2*e2 + e3` (eq. (5)),
//!
//! `switch = sign` in the paper, `e1' = e2`. The whole law is variable-structure, so the output
//! breakdown puts it in `switching_term` (`pd_term = 0`); `s` is reported. The law is static.

use crate::lanes::{self, faults, OutputLanes, SignalLanes};
use crate::num::{add, dt_ok, errors, mul};
use crate::surface::sliding_surface;
use crate::vs_config::VsLanes;
use crate::{ControlLaw, ControlOutput, Fault, Real, TrackingSignals, VsConfig};

/// The configuration of a VSPID law (the same type as VSCPID's, [`VsConfig`]).
pub type VspidConfig<T> = VsConfig<T>;

/// The VSPID law of eq. (26).
///
/// ```
/// use vscpid_control::{ControlLaw, OutputLimits, Switching, TrackingSignals, Vspid, VspidConfig, VsGains};
/// // Eq. (24)–(25) gains, u in mm of spool.
/// let limits = OutputLimits::try_new(-1e6, 1e6)?;
/// let mut law = Vspid::new(VspidConfig::try_new(VsGains::paper(), Switching::Sign, limits)?);
/// // e1 = -0.02 m at rest: s = λ1 e1 = -4 < 0, so u = +(h + Kp |e1|) = 2 + 20 = 22.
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
/// assert_eq!(out.s, -4.0);
/// assert_eq!(out.u, 22.0);
/// # Ok::<(), vscpid_control::ConfigError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vspid<T> {
    config: VspidConfig<T>,
}

impl<T: Real> Vspid<T> {
    /// A VSPID law.
    pub fn new(config: VspidConfig<T>) -> Self {
        Self { config }
    }
    /// The active configuration.
    pub fn config(&self) -> &VspidConfig<T> {
        &self.config
    }
    /// Swaps the configuration (the law has no state).
    pub fn set_config(&mut self, config: VspidConfig<T>) {
        self.config = config;
    }
}

impl<T: Real> ControlLaw<T> for Vspid<T> {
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
        let magnitude = add(g.h, add(mul(g.kp, e1.abs()), mul(g.kd, e2.abs())));
        let switching_term = -mul(magnitude, self.config.switching().eval(s));
        let limits = self.config.limits();
        ControlOutput {
            u: limits.clamp(switching_term),
            pd_term: T::ZERO,
            integral_term: T::ZERO,
            switching_term,
            equivalent_term: T::ZERO,
            s,
            saturated: limits.is_saturating(switching_term),
            fault: Fault::None,
        }
    }

    fn reset(&mut self) {}
}

/// `L` VSPID laws at once ([`crate::lanes`]): lane `i` gives the bits of
/// [`Vspid::update`] of law `i`, with the switching as selects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VspidLanes<T, const L: usize> {
    lanes: VsLanes<T, L>,
}

impl<T: Real, const L: usize> VspidLanes<T, L> {
    /// The lanes of `laws`, or `None` when their switching functions are not all of one kind.
    pub fn of(laws: &[Vspid<T>; L]) -> Option<Self> {
        VsLanes::of(core::array::from_fn(|i| *laws[i].config())).map(|lanes| Self { lanes })
    }

    /// Eq. (26) in every lane: [`Vspid::update`] lane by lane.
    #[inline(always)]
    pub fn update(&self, signals: &SignalLanes<T, L>, dt: T) -> OutputLanes<T, L> {
        let g = &self.lanes;
        let fault = faults(signals, dt);
        let (e1, e2, e3) = lanes::errors(signals);
        let s = g.surface(&e1, &e2, &e3);
        let sw = g.switching.eval(&s);
        let switching_term: [T; L] = lanes::each(|i| {
            let magnitude = lanes::add(
                g.h[i],
                lanes::add(
                    lanes::mul(g.kp[i], e1[i].abs()),
                    lanes::mul(g.kd[i], e2[i].abs()),
                ),
            );
            -lanes::mul(magnitude, sw[i])
        });
        let (u, saturated) = g.limits.clamp(&switching_term);
        let mut out = OutputLanes {
            u,
            pd_term: [T::ZERO; L],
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
            reference_position: 0.0,
            reference_velocity: 0.0,
            reference_acceleration: 0.0,
            reference_jerk: 0.0,
            position: e1,
            velocity: e2,
            acceleration: e3,
        }
    }

    fn gains() -> VsGains<f64> {
        VsGains {
            kp: 2.0,
            kd: 4.0,
            lambda1: 10.0,
            lambda2: 1.0,
            h: 0.5,
        }
    }

    fn law(lo: f64, hi: f64) -> Vspid<f64> {
        let lim = OutputLimits::try_new(lo, hi).unwrap();
        Vspid::new(VspidConfig::try_new(gains(), Switching::Sign, lim).unwrap())
    }

    #[test]
    fn magnitude_eq26() {
        // e1 = 0.5, e2 = -0.25, e3 = 0.5: s = 5 - 0.25 + 0.5 = 5.25 > 0.
        // |.| = 0.5 + 2*0.5 + 4*0.25 = 2.5; u = -2.5.
        let mut c = law(-10.0, 10.0);
        let out = c.update(&sig(0.5, -0.25, 0.5), 0.01);
        assert_eq!(out.s, 5.25);
        assert_eq!(out.switching_term, -2.5);
        assert_eq!(out.u, -2.5);
        assert_eq!(out.pd_term, 0.0);
        // s < 0: e1 = -0.5, e2 = 0.25, e3 = -0.5; same magnitude, opposite sign.
        assert_eq!(c.update(&sig(-0.5, 0.25, -0.5), 0.01).u, 2.5);
        // On the surface (s = 0): u = 0 with sign.
        let out = c.update(&sig(0.1, -1.0, 0.0), 0.01);
        assert_eq!((out.s, out.u), (0.0, 0.0));
    }

    #[test]
    fn saturates() {
        let mut c = law(-1.0, 2.0);
        let out = c.update(&sig(0.5, -0.25, 0.5), 0.01);
        assert_eq!((out.u, out.saturated), (-1.0, true));
    }

    #[test]
    fn faults() {
        let mut c = law(-1.0, 2.0);
        assert_eq!(
            c.update(&sig(f64::NAN, 0.0, 0.0), 0.01),
            ControlOutput::safe(Fault::NonFiniteInput)
        );
        assert_eq!(
            c.update(&sig(0.0, 0.0, 0.0), 0.0),
            ControlOutput::safe(Fault::InvalidDt)
        );
    }

    #[test]
    fn constructor_errors_name_fields() {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        let g = gains();
        let sw = Switching::Sign;
        let check = |g: VsGains<f64>, sw: Switching<f64>, field: &str, range: &str| {
            let t = VspidConfig::try_new(g, sw, lim).unwrap_err().to_string();
            assert!(t.contains(field) && t.contains(range), "{t}");
        };
        check(
            VsGains {
                kp: f64::INFINITY,
                ..g
            },
            sw,
            "gains.kp",
            "finite",
        );
        check(VsGains { kd: -1.0, ..g }, sw, "gains.kd", ">= 0");
        check(VsGains { lambda1: -3.0, ..g }, sw, "gains.lambda1", "> 0");
        check(VsGains { lambda2: 0.0, ..g }, sw, "gains.lambda2", "> 0");
        check(VsGains { h: f64::NAN, ..g }, sw, "gains.h", "finite");
        check(
            g,
            Switching::Smooth { delta: -1.0 },
            "switching.delta",
            "> 0",
        );
    }
}
