//! One of the crate's laws, chosen at run time: the type a scenario's controller is built into
//! and the firmware runs, so a front end matches on one enum instead of writing its own.

use crate::{ControlLaw, ControlOutput, Pid, Real, Smc, TrackingSignals, Vscpid, Vspid};

/// A PID, VSPID, VSCPID or SMC law, by value (cloning a freshly built law gives a law in its
/// initial state).
///
/// ```
/// use vscpid_control::{
///     ControlLaw, Law, OutputLimits, Switching, TrackingSignals, VsGains, Vscpid, VscpidConfig,
/// };
///
/// let limits = OutputLimits::try_new(-10.0, 10.0)?;
/// let config = VscpidConfig::try_new(VsGains::paper(), Switching::Sign, limits)?;
/// let mut law = Law::Vscpid(Vscpid::new(config));
/// let mut alone = Vscpid::new(config);
/// let s = TrackingSignals {
///     reference_position: 0.0,
///     reference_velocity: 0.0,
///     reference_acceleration: 0.0,
///     reference_jerk: 0.0,
///     position: 1e-3,
///     velocity: 0.0,
///     acceleration: 0.0,
/// };
/// assert_eq!(law.update(&s, 1e-4), alone.update(&s, 1e-4));
/// # Ok::<(), vscpid_control::ConfigError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum Law<T> {
    /// The PID baseline.
    Pid(Pid<T>),
    /// VSPID, eq. (26).
    Vspid(Vspid<T>),
    /// VSCPID, eq. (8).
    Vscpid(Vscpid<T>),
    /// SMC, eq. (7).
    Smc(Smc<T>),
}

impl<T: Real> ControlLaw<T> for Law<T> {
    #[inline]
    fn update(&mut self, signals: &TrackingSignals<T>, dt: T) -> ControlOutput<T> {
        match self {
            Self::Pid(l) => l.update(signals, dt),
            Self::Vspid(l) => l.update(signals, dt),
            Self::Vscpid(l) => l.update(signals, dt),
            Self::Smc(l) => l.update(signals, dt),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Pid(l) => l.reset(),
            Self::Vspid(l) => l.reset(),
            Self::Vscpid(l) => l.reset(),
            Self::Smc(l) => l.reset(),
        }
    }
}
