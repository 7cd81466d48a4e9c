//! Classic sliding-mode control, eq. (7): `u = u_eq + u_r`.
//!
//! `u_eq` makes `s' = 0` (eq. (6)) for the nominal model (3) without disturbance,
//! `x3' = -ρ1*x1 - ρ2*x2 - ρ3*x3 + ρ4*u + d`:
//!
//! `u_eq = (x3d' - λ1*e2 - λ2*e3 + ρ1*x1 + ρ2*x2 + ρ3*x3) / ρ4`,
//!
//! and `u_r = -h*switch(s)` is the reaching (switching) part, `s = λ1*e1 + λ2*e2 + e3` (eq. (5)).
//!
//! **SmcDirection.** The valve-controlled asymmetric cylinder has different model coefficients for
//! extension (`u > 0`) and retraction (`u < 0`), see (1)–(3). The law first computes a tentative
//! `u` with the [`NominalModel::extension`] set; if that tentative `u` is `>= 0` it is used,
//! otherwise `u` is recomputed with the [`NominalModel::retraction`] set and that result is used
//! (even if its sign disagrees, which can only happen near `u = 0` where both sets are equally
//! plausible). [`Smc::last_direction`] reports the choice.
//!
//! Output breakdown: `equivalent_term = u_eq`, `switching_term = u_r`, `s`.

use crate::error::{non_negative, positive, ConfigError};
use crate::num::{add, dt_ok, errors, mul, sat};
use crate::surface::sliding_surface;
use crate::{ControlLaw, ControlOutput, Fault, OutputLimits, Real, Switching, TrackingSignals};

/// The coefficients of the nominal model (3) for one direction of motion.
///
/// `x3' = -ρ1*x1 - ρ2*x2 - ρ3*x3 + ρ4*u + d`; with the notation of (3),
/// `ρ1 = γ*Kc*K`, `ρ2 = γ*Kc*B + γ*A1² + K/M`, `ρ3 = γ*Kc*M + B/M`, `ρ4 = γ*A1*Kq`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rho<T> {
    /// `ρ1` (1/s³), finite and `>= 0`.
    pub rho1: T,
    /// `ρ2` (1/s²), finite and `>= 0`.
    pub rho2: T,
    /// `ρ3` (1/s), finite and `>= 0`.
    pub rho3: T,
    /// `ρ4` input gain (m/s³ per controller output unit), finite and `> 0`.
    pub rho4: T,
}

/// The nominal model used by the equivalent control: one [`Rho`] set per direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NominalModel<T> {
    /// Coefficients for extension (`u > 0`, oil into the cap-side chamber).
    pub extension: Rho<T>,
    /// Coefficients for retraction (`u < 0`, oil into the rod-side chamber).
    pub retraction: Rho<T>,
}

/// SMC gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcGains<T> {
    /// Surface weight `λ1` (1/s²), finite and `> 0`.
    pub lambda1: T,
    /// Surface weight `λ2` (1/s), finite and `> 0`.
    pub lambda2: T,
    /// Reaching gain `h` (controller output units), finite and `>= 0`.
    pub h: T,
}

/// Which [`Rho`] set the last update used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SmcDirection {
    /// The extension set (tentative `u >= 0`).
    #[default]
    Extension,
    /// The retraction set (tentative `u < 0`).
    Retraction,
}

/// A validated, immutable SMC configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmcConfig<T> {
    gains: SmcGains<T>,
    model: NominalModel<T>,
    switching: Switching<T>,
    limits: OutputLimits<T>,
}

fn check_rho<T: Real>(r: &Rho<T>, f: [&'static str; 4]) -> Result<(), ConfigError> {
    non_negative(r.rho1, f[0])?;
    non_negative(r.rho2, f[1])?;
    non_negative(r.rho3, f[2])?;
    positive(r.rho4, f[3])?;
    Ok(())
}

impl<T: Real> SmcConfig<T> {
    /// Validates and builds a configuration.
    ///
    /// # Errors
    /// `"gains.lambda1"`, `"gains.lambda2"`: finite and `> 0`; `"gains.h"`: finite and `>= 0`;
    /// `"model.extension.rho1"` … `"model.retraction.rho3"`: finite and `>= 0`;
    /// `"model.extension.rho4"`, `"model.retraction.rho4"`: finite and `> 0`; the switching width
    /// as in [`Switching::validate`].
    pub fn try_new(
        gains: SmcGains<T>,
        model: NominalModel<T>,
        switching: Switching<T>,
        limits: OutputLimits<T>,
    ) -> Result<Self, ConfigError> {
        positive(gains.lambda1, "gains.lambda1")?;
        positive(gains.lambda2, "gains.lambda2")?;
        non_negative(gains.h, "gains.h")?;
        check_rho(
            &model.extension,
            [
                "model.extension.rho1",
                "model.extension.rho2",
                "model.extension.rho3",
                "model.extension.rho4",
            ],
        )?;
        check_rho(
            &model.retraction,
            [
                "model.retraction.rho1",
                "model.retraction.rho2",
                "model.retraction.rho3",
                "model.retraction.rho4",
            ],
        )?;
        switching.validate()?;
        Ok(Self {
            gains,
            model,
            switching,
            limits,
        })
    }
    /// The gains.
    pub fn gains(&self) -> SmcGains<T> {
        self.gains
    }
    /// The nominal model.
    pub fn model(&self) -> NominalModel<T> {
        self.model
    }
    /// The switching function.
    pub fn switching(&self) -> Switching<T> {
        self.switching
    }
    /// The output limits.
    pub fn limits(&self) -> OutputLimits<T> {
        self.limits
    }
}

/// The classic SMC law of eq. (7) with the equivalent control from the nominal model (3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Smc<T> {
    config: SmcConfig<T>,
    direction: SmcDirection,
}

/// `u_eq` of eq. (7) for one model set.
fn equivalent<T: Real>(g: &SmcGains<T>, r: &Rho<T>, sig: &TrackingSignals<T>, e2: T, e3: T) -> T {
    let num = add(
        add(
            add(sat(sig.reference_jerk), -mul(g.lambda1, e2)),
            -mul(g.lambda2, e3),
        ),
        add(
            add(
                mul(r.rho1, sat(sig.position)),
                mul(r.rho2, sat(sig.velocity)),
            ),
            mul(r.rho3, sat(sig.acceleration)),
        ),
    );
    sat(num / r.rho4)
}

impl<T: Real> Smc<T> {
    /// An SMC law.
    pub fn new(config: SmcConfig<T>) -> Self {
        Self {
            config,
            direction: SmcDirection::Extension,
        }
    }
    /// The active configuration.
    pub fn config(&self) -> &SmcConfig<T> {
        &self.config
    }
    /// Swaps the configuration (the law has no dynamic state).
    pub fn set_config(&mut self, config: SmcConfig<T>) {
        self.config = config;
    }
    /// The model set chosen by the last successful update.
    pub fn last_direction(&self) -> SmcDirection {
        self.direction
    }
}

impl<T: Real> ControlLaw<T> for Smc<T> {
    fn update(&mut self, signals: &TrackingSignals<T>, dt: T) -> ControlOutput<T> {
        if !signals.is_finite() {
            return ControlOutput::safe(Fault::NonFiniteInput);
        }
        if !dt_ok(dt) {
            return ControlOutput::safe(Fault::InvalidDt);
        }
        let cfg = self.config;
        let g = cfg.gains;
        let (e1, e2, e3) = errors(signals);
        let s = sliding_surface(g.lambda1, g.lambda2, e1, e2, e3);
        let switching_term = -mul(g.h, cfg.switching.eval(s));
        let mut equivalent_term = equivalent(&g, &cfg.model.extension, signals, e2, e3);
        self.direction = SmcDirection::Extension;
        if add(equivalent_term, switching_term) < T::ZERO {
            equivalent_term = equivalent(&g, &cfg.model.retraction, signals, e2, e3);
            self.direction = SmcDirection::Retraction;
        }
        let v = add(equivalent_term, switching_term);
        ControlOutput {
            u: cfg.limits.clamp(v),
            pd_term: T::ZERO,
            integral_term: T::ZERO,
            switching_term,
            equivalent_term,
            s,
            saturated: cfg.limits.is_saturating(v),
            fault: Fault::None,
        }
    }

    fn reset(&mut self) {
        self.direction = SmcDirection::Extension;
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    fn rho(r1: f64, r2: f64, r3: f64, r4: f64) -> Rho<f64> {
        Rho {
            rho1: r1,
            rho2: r2,
            rho3: r3,
            rho4: r4,
        }
    }

    fn model() -> NominalModel<f64> {
        NominalModel {
            extension: rho(1.0, 2.0, 3.0, 4.0),
            retraction: rho(2.0, 4.0, 6.0, 2.0),
        }
    }

    fn gains() -> SmcGains<f64> {
        SmcGains {
            lambda1: 10.0,
            lambda2: 2.0,
            h: 1.0,
        }
    }

    fn law() -> Smc<f64> {
        let lim = OutputLimits::try_new(-100.0, 100.0).unwrap();
        Smc::new(SmcConfig::try_new(gains(), model(), Switching::Sign, lim).unwrap())
    }

    #[test]
    fn equivalent_control_solves_s_dot_zero() {
        // x = (1, 2, 3), x_d = (1, 1, 1), x3d' = 4: e = (0, 1, 2), s = 0 + 2 + 2 = 4 > 0.
        // Extension set: s' = λ1*e2 + λ2*e3 + (-1*1 - 2*2 - 3*3 + 4*u) - 4 = 10 + 4 - 14 + 4u - 4
        //              = 4u - 4 = 0  ->  u_eq = 1.
        // u_r = -h*sign(4) = -1 -> tentative u = 0 >= 0 -> extension set kept, u = 0.
        let sig = TrackingSignals {
            reference_position: 1.0,
            reference_velocity: 1.0,
            reference_acceleration: 1.0,
            reference_jerk: 4.0,
            position: 1.0,
            velocity: 2.0,
            acceleration: 3.0,
        };
        let mut c = law();
        let out = c.update(&sig, 0.001);
        assert_eq!(out.s, 4.0);
        assert_eq!(out.equivalent_term, 1.0);
        assert_eq!(out.switching_term, -1.0);
        assert_eq!(out.u, 0.0);
        assert_eq!(c.last_direction(), SmcDirection::Extension);
    }

    #[test]
    fn retraction_set_when_tentative_u_negative() {
        // x = (0, 0, 0), x_d = (0, 1, 0), x3d' = -8: e = (0, -1, 0), s = -2 < 0.
        // Extension: u_eq = (-8 + 10 - 0 + 0)/4 = 0.5; u_r = +1; tentative 1.5 >= 0 -> kept.
        let mut sig = TrackingSignals {
            reference_position: 0.0,
            reference_velocity: 1.0,
            reference_acceleration: 0.0,
            reference_jerk: -8.0,
            position: 0.0,
            velocity: 0.0,
            acceleration: 0.0,
        };
        let mut c = law();
        let out = c.update(&sig, 0.001);
        assert_eq!((out.equivalent_term, out.u), (0.5, 1.5));
        // x3d' = -20: extension u_eq = (-20 + 10)/4 = -2.5, tentative -1.5 < 0 ->
        // retraction: u_eq = (-20 + 10)/2 = -5, u = -5 + 1 = -4.
        sig.reference_jerk = -20.0;
        let out = c.update(&sig, 0.001);
        assert_eq!(
            (out.equivalent_term, out.switching_term, out.u),
            (-5.0, 1.0, -4.0)
        );
        assert_eq!(c.last_direction(), SmcDirection::Retraction);
    }

    #[test]
    fn faults() {
        let mut c = law();
        let mut sig = TrackingSignals {
            reference_position: 0.0,
            reference_velocity: 0.0,
            reference_acceleration: 0.0,
            reference_jerk: 0.0,
            position: 0.0,
            velocity: 0.0,
            acceleration: f64::NAN,
        };
        assert_eq!(
            c.update(&sig, 0.1),
            ControlOutput::safe(Fault::NonFiniteInput)
        );
        sig.acceleration = 0.0;
        assert_eq!(
            c.update(&sig, f64::NAN),
            ControlOutput::safe(Fault::InvalidDt)
        );
    }

    #[test]
    fn constructor_errors_name_fields() {
        let lim = OutputLimits::try_new(-1.0, 1.0).unwrap();
        let (g, m, sw) = (gains(), model(), Switching::Sign);
        let check = |g, m, sw, field: &str, range: &str| {
            let t = SmcConfig::try_new(g, m, sw, lim).unwrap_err().to_string();
            assert!(t.contains(field) && t.contains(range), "{t}");
        };
        check(
            SmcGains { lambda1: 0.0, ..g },
            m,
            sw,
            "gains.lambda1",
            "> 0",
        );
        check(
            SmcGains {
                lambda2: f64::NAN,
                ..g
            },
            m,
            sw,
            "gains.lambda2",
            "finite",
        );
        check(SmcGains { h: -1.0, ..g }, m, sw, "gains.h", ">= 0");
        let bad = |e: Rho<f64>, r: Rho<f64>| NominalModel {
            extension: e,
            retraction: r,
        };
        let ok = m.extension;
        check(
            g,
            bad(rho(-1.0, 2.0, 3.0, 4.0), ok),
            sw,
            "model.extension.rho1",
            ">= 0",
        );
        check(
            g,
            bad(rho(1.0, f64::NAN, 3.0, 4.0), ok),
            sw,
            "model.extension.rho2",
            "finite",
        );
        check(
            g,
            bad(rho(1.0, 2.0, -3.0, 4.0), ok),
            sw,
            "model.extension.rho3",
            ">= 0",
        );
        check(
            g,
            bad(rho(1.0, 2.0, 3.0, 0.0), ok),
            sw,
            "model.extension.rho4",
            "> 0",
        );
        check(
            g,
            bad(ok, rho(-1.0, 2.0, 3.0, 4.0)),
            sw,
            "model.retraction.rho1",
            ">= 0",
        );
        check(
            g,
            bad(ok, rho(1.0, 2.0, 3.0, -4.0)),
            sw,
            "model.retraction.rho4",
            "> 0",
        );
        check(
            g,
            m,
            Switching::Saturation {
                boundary_layer: f64::NAN,
            },
            "switching.boundary_layer",
            "finite",
        );
    }
}
