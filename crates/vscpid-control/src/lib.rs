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
//! Configuration is apart from state: each law has a validated, immutable `*Config` built with
//! `try_new`, and a small mutable state. Every update takes the sample period `dt` explicitly and
//! returns a [`ControlOutput`] with the term breakdown.
#![no_std]

mod real;
mod signals;

pub use real::Real;
pub use signals::{ControlOutput, Fault, TrackingSignals};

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
