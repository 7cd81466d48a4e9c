//! The configuration shared by the variable-structure laws VSPID (eq. (26)) and VSCPID (eq. (8)).

use crate::error::ConfigError;
use crate::lanes::{self, LimitLanes, SwitchingLanes};
use crate::{OutputLimits, Real, Switching, VsGains};

/// A validated, immutable configuration of a variable-structure law: the VS gains of eq. (5),
/// (8) and (26), the switching function and the output limits. VSPID ([`crate::Vspid`], eq. (26))
/// and VSCPID ([`crate::Vscpid`], eq. (8)) take the same configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VsConfig<T> {
    gains: VsGains<T>,
    switching: Switching<T>,
    limits: OutputLimits<T>,
}

impl<T: Real> VsConfig<T> {
    /// Validates and builds a configuration.
    ///
    /// # Errors
    /// The gains as in [`VsGains::validate`] (`"gains.kp"`, `"gains.kd"`, `"gains.h"`: finite
    /// and `>= 0`; `"gains.lambda1"`, `"gains.lambda2"`: finite and `> 0`); the switching width
    /// as in [`Switching::validate`].
    pub fn try_new(
        gains: VsGains<T>,
        switching: Switching<T>,
        limits: OutputLimits<T>,
    ) -> Result<Self, ConfigError> {
        gains.validate()?;
        switching.validate()?;
        Ok(Self {
            gains,
            switching,
            limits,
        })
    }
    /// The gains.
    pub fn gains(&self) -> VsGains<T> {
        self.gains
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

/// The configurations of `L` VSPID or VSCPID laws as arrays ([`crate::VscpidLanes`],
/// [`crate::VspidLanes`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct VsLanes<T, const L: usize> {
    pub(crate) kp: [T; L],
    pub(crate) kd: [T; L],
    pub(crate) lambda1: [T; L],
    pub(crate) lambda2: [T; L],
    pub(crate) h: [T; L],
    pub(crate) switching: SwitchingLanes<T, L>,
    pub(crate) limits: LimitLanes<T, L>,
}

impl<T: Real, const L: usize> VsLanes<T, L> {
    /// `None` when the switching functions are not all of one kind.
    pub(crate) fn of(c: [VsConfig<T>; L]) -> Option<Self> {
        Some(Self {
            kp: core::array::from_fn(|i| c[i].gains.kp),
            kd: core::array::from_fn(|i| c[i].gains.kd),
            lambda1: core::array::from_fn(|i| c[i].gains.lambda1),
            lambda2: core::array::from_fn(|i| c[i].gains.lambda2),
            h: core::array::from_fn(|i| c[i].gains.h),
            switching: SwitchingLanes::of(core::array::from_fn(|i| c[i].switching))?,
            limits: LimitLanes {
                min: core::array::from_fn(|i| c[i].limits.min()),
                max: core::array::from_fn(|i| c[i].limits.max()),
            },
        })
    }

    /// The sliding surface of eq. (5) ([`crate::sliding_surface`]) of every lane.
    #[inline(always)]
    pub(crate) fn surface(&self, e1: &[T; L], e2: &[T; L], e3: &[T; L]) -> [T; L] {
        lanes::each(|i| {
            lanes::add(
                lanes::add(
                    lanes::mul(self.lambda1[i], e1[i]),
                    lanes::mul(self.lambda2[i], e2[i]),
                ),
                lanes::sat(e3[i]),
            )
        })
    }
}
