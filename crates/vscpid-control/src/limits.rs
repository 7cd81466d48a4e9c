//! Asymmetric output limits (e.g. the spool stroke of the valve).

use crate::error::ConfigError;
use crate::Real;

/// Validated, possibly asymmetric output limits `min < max` (controller output units).
///
/// The fields are private so that an `OutputLimits` is always valid; build it with
/// [`OutputLimits::try_new`] or [`OutputLimits::symmetric`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputLimits<T> {
    min: T,
    max: T,
}

impl<T: Real> OutputLimits<T> {
    /// Limits `[min, max]`; both finite and `min < max`.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] (`"limits.min"` / `"limits.max"`) or
    /// [`ConfigError::InvalidLimits`] when `min >= max`.
    pub fn try_new(min: T, max: T) -> Result<Self, ConfigError> {
        crate::error::finite(min, "limits.min")?;
        crate::error::finite(max, "limits.max")?;
        if min < max {
            Ok(Self { min, max })
        } else {
            Err(ConfigError::InvalidLimits {
                min: min.to_f64(),
                max: max.to_f64(),
            })
        }
    }

    /// Symmetric limits `[-max_abs, max_abs]`, `max_abs` finite and `> 0`.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] or [`ConfigError::NonPositive`] for `"limits.max_abs"`.
    pub fn symmetric(max_abs: T) -> Result<Self, ConfigError> {
        let m = crate::error::positive(max_abs, "limits.max_abs")?;
        Ok(Self { min: -m, max: m })
    }

    /// The lower limit.
    #[inline]
    pub fn min(&self) -> T {
        self.min
    }

    /// The upper limit.
    #[inline]
    pub fn max(&self) -> T {
        self.max
    }

    /// Clamps `v` into `[min, max]`; NaN maps to the nearest limit to 0 (never returned as NaN).
    #[inline]
    pub fn clamp(&self, v: T) -> T {
        if v > self.max {
            self.max
        } else if v < self.min {
            self.min
        } else if v.is_finite() {
            v
        } else {
            self.clamp(T::ZERO)
        }
    }

    /// `true` when `v` lies outside `[min, max]` (so [`clamp`](Self::clamp) changes it).
    #[inline]
    pub fn is_saturating(&self, v: T) -> bool {
        v > self.max || v < self.min
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn clamps_asymmetric() {
        let l = OutputLimits::try_new(-2.0_f64, 5.0).unwrap();
        assert_eq!(l.clamp(7.0), 5.0);
        assert_eq!(l.clamp(-3.0), -2.0);
        assert_eq!(l.clamp(1.5), 1.5);
        assert_eq!(l.clamp(f64::NAN), 0.0);
        assert!(l.is_saturating(5.1) && !l.is_saturating(5.0));
        let l = OutputLimits::try_new(1.0_f64, 2.0).unwrap();
        assert_eq!(l.clamp(f64::NAN), 1.0);
    }

    #[test]
    fn errors_name_fields() {
        let e = OutputLimits::try_new(f64::NAN, 1.0).unwrap_err();
        assert_eq!(
            e,
            ConfigError::NonFinite {
                field: "limits.min"
            }
        );
        assert!(e.to_string().contains("limits.min"));
        let e = OutputLimits::try_new(0.0, f64::INFINITY).unwrap_err();
        assert!(e.to_string().contains("limits.max"));
        let e = OutputLimits::try_new(1.0_f32, 1.0).unwrap_err();
        assert!(matches!(e, ConfigError::InvalidLimits { .. }));
        assert!(e.to_string().contains("min < max"));
        let e = OutputLimits::symmetric(0.0_f64).unwrap_err();
        assert!(e.to_string().contains("limits.max_abs") && e.to_string().contains("> 0"));
    }
}
