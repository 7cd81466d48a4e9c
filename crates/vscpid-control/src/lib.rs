//! # vscpid-control
//!
//! `no_std`, allocation-free control laws for valve-controlled asymmetrical hydraulic cylinders,
//! generic over `f32` and `f64` through [`Real`].
//!
//! The laws follow the paper "Variable structure compensation PID control of asymmetrical
//! hydraulic cylinder trajectory tracking" (equation numbers cited in each file):
//!
//! * [`Pid`] — the traditional PID baseline of Section 5 (eq. (24) gains), with explicit `dt`,
//!   filtered derivative, asymmetric limits, back-calculation anti-windup and bumpless gain changes;
//! * [`Vspid`] — the variable structure PID of Jafarov et al., eq. (26);
//! * [`Vscpid`] — the paper's variable structure compensation PID, eq. (8), on the sliding
//!   surface of eq. (5);
//! * [`Smc`] — classic sliding-mode control with the equivalent control of eq. (7) computed from
//!   the nominal model (3).
//!
//! * [`AbgFilter`] — the α-β-γ estimator that turns a sampled position into the velocity and
//!   acceleration (`e2`, `e3`) the variable structure laws need.
//!
//! Configuration is apart from state: each law has a validated, immutable `*Config` built with
//! `try_new` (errors: [`ConfigError`]), and a small mutable state; `set_config` swaps gains
//! between samples (bumpless for the PID). Every update takes the sample period `dt` explicitly and
//! returns a [`ControlOutput`] with the term breakdown.
//!
//! **Units.** `u` is in *controller output units* ("units": whatever the actuator command is,
//! e.g. mm or m of spool travel, see [`OutputUnit`]); position errors are in m. So `Kp` is in units/m, `Kd` in
//! units/(m/s), `Ki` in units/(m·s), `λ1` in 1/s², `λ2` in 1/s, `h` in units, and the sliding
//! surface `s` in m/s².
//!
//! **Robustness.** A non-finite signal yields [`ControlOutput::safe`] with
//! [`Fault::NonFiniteInput`], a `dt` that is not finite and positive yields [`Fault::InvalidDt`];
//! in both cases the law's state is left unchanged. Finite inputs, however huge, give a finite
//! output within the limits: every intermediate product and sum saturates at `MAX/16`.
#![no_std]

mod direction;
mod error;
mod estimator;
mod gains;
pub mod lanes;
mod law;
mod limits;
mod num;
mod pid;
mod pid_lanes;
mod real;
mod rho;
mod signals;
mod smc;
mod surface;
mod switching;
mod unit;
mod vs_config;
mod vscpid;
mod vspid;

pub use direction::Direction;
pub use error::ConfigError;
pub use estimator::{abg_gains, AbgConfig, AbgEstimate, AbgFilter};
pub use gains::VsGains;
pub use law::Law;
pub use limits::OutputLimits;
pub use pid::{AntiWindup, DerivativeMode, Pid, PidConfig, PidGains};
pub use pid_lanes::PidLanes;
pub use real::Real;
pub use rho::{Mechanics, PointCoefficients, Rho};
pub use signals::{ControlOutput, Fault, TrackingSignals};
pub use smc::{NominalModel, Smc, SmcConfig, SmcGains};
pub use surface::sliding_surface;
pub use switching::Switching;
pub use unit::OutputUnit;
pub use vs_config::VsConfig;
pub use vscpid::{Vscpid, VscpidConfig, VscpidLanes};
pub use vspid::{Vspid, VspidConfig, VspidLanes};

/// A control law: one update per controller sample.
///
/// Implementations must never return a non-finite `u`: a non-finite input or `dt` yields
/// [`ControlOutput::safe`] with a [`Fault`] set.
pub trait ControlLaw<T: Real> {
    /// Computes the control output for one sample of length `dt` seconds.
    fn update(&mut self, signals: &TrackingSignals<T>, dt: T) -> ControlOutput<T>;
    /// Clears the internal state (integrator, filters) without touching the configuration.
    fn reset(&mut self);
}
