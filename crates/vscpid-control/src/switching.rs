//! Switching functions for the variable structure terms of eqs. (7), (8) and (26).
//!
//! The paper uses `sign(s)`; the continuous approximations trade a small tracking error inside a
//! boundary layer for the absence of chattering of the valve spool.

use crate::error::{positive, ConfigError};
use crate::Real;

/// The switching function `switch(s)` that replaces `sign(s)` in the laws.
///
/// All variants map `s` to `[-1, 1]`, are odd, and return 0 at `s = 0`. The widths are in units
/// of the sliding surface `s` (m/s², since `s = λ1*e1 + λ2*e2 + e3`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Switching<T> {
    /// The paper's `sign(s)`: +1, -1, and 0 at exactly 0.
    Sign,
    /// Saturation `sat(s/Φ) = clamp(s/Φ, -1, 1)` with boundary layer `Φ > 0`.
    Saturation {
        /// Boundary layer `Φ` (units of `s`), finite and `> 0`.
        boundary_layer: T,
    },
    /// Hyperbolic tangent `tanh(s/w)`, `w > 0`.
    Tanh {
        /// Width `w` (units of `s`), finite and `> 0`.
        width: T,
    },
    /// The smooth sigmoid `s/(|s| + δ)`, `δ > 0`.
    Smooth {
        /// Smoothing constant `δ` (units of `s`), finite and `> 0`.
        delta: T,
    },
}

impl<T: Real> Switching<T> {
    /// Checks that the width parameter, if any, is finite and `> 0`.
    ///
    /// # Errors
    /// [`ConfigError::NonFinite`] or [`ConfigError::NonPositive`] naming
    /// `"switching.boundary_layer"`, `"switching.width"` or `"switching.delta"`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match *self {
            Self::Sign => Ok(()),
            Self::Saturation { boundary_layer } => {
                positive(boundary_layer, "switching.boundary_layer").map(|_| ())
            }
            Self::Tanh { width } => positive(width, "switching.width").map(|_| ()),
            Self::Smooth { delta } => positive(delta, "switching.delta").map(|_| ()),
        }
    }

    /// A validated [`Switching::Saturation`].
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn saturation(boundary_layer: T) -> Result<Self, ConfigError> {
        let s = Self::Saturation { boundary_layer };
        s.validate().map(|()| s)
    }

    /// A validated [`Switching::Tanh`].
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn tanh(width: T) -> Result<Self, ConfigError> {
        let s = Self::Tanh { width };
        s.validate().map(|()| s)
    }

    /// A validated [`Switching::Smooth`].
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn smooth(delta: T) -> Result<Self, ConfigError> {
        let s = Self::Smooth { delta };
        s.validate().map(|()| s)
    }

    /// Evaluates `switch(s)` in `[-1, 1]`.
    ///
    /// For a validated function and finite `s` the result is finite; a NaN `s` gives 0.
    pub fn eval(&self, s: T) -> T {
        if !s.is_finite() {
            // ±inf saturates; NaN is treated as being on the surface.
            return if s > T::ZERO {
                T::ONE
            } else if s < T::ZERO {
                -T::ONE
            } else {
                T::ZERO
            };
        }
        let one = T::ONE;
        let v = match *self {
            Self::Sign => s.sign(),
            Self::Saturation { boundary_layer } => (s / boundary_layer).max(-one).min(one),
            Self::Tanh { width } => (s / width).tanh(),
            Self::Smooth { delta } => {
                // s/(|s|+δ) = sign(s) * |s|/(|s|+δ); written as 1/(1+δ/|s|) to avoid
                // inf/inf when |s| + δ overflows.
                let a = s.abs();
                if a == T::ZERO {
                    T::ZERO
                } else {
                    s.sign() / (one + delta / a)
                }
            }
        };
        // Guards against an unvalidated width (e.g. 0/0).
        if v.is_finite() {
            v.max(-one).min(one)
        } else {
            T::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::string::ToString;

    #[test]
    fn sign_values() {
        let f = Switching::<f64>::Sign;
        assert_eq!(f.eval(3.0), 1.0);
        assert_eq!(f.eval(-1e-9), -1.0);
        assert_eq!(f.eval(0.0), 0.0);
    }

    #[test]
    fn saturation_values() {
        let f = Switching::saturation(0.5_f64).unwrap();
        assert_eq!(f.eval(0.25), 0.5); // 0.25/0.5
        assert_eq!(f.eval(-0.1), -0.2);
        assert_eq!(f.eval(2.0), 1.0);
        assert_eq!(f.eval(-2.0), -1.0);
        assert_eq!(f.eval(0.0), 0.0);
    }

    #[test]
    fn tanh_values() {
        let f = Switching::tanh(2.0_f64).unwrap();
        // tanh(1) = 0.761594155955765
        assert!((f.eval(2.0) - 0.761_594_155_955_765).abs() < 1e-14);
        assert!((f.eval(-2.0) + 0.761_594_155_955_765).abs() < 1e-14);
        assert_eq!(f.eval(1e300), 1.0);
    }

    #[test]
    fn smooth_values() {
        let f = Switching::smooth(1.0_f64).unwrap();
        assert_eq!(f.eval(1.0), 0.5); // 1/(1+1)
        assert!((f.eval(-3.0) + 0.75).abs() < 1e-15); // -3/(3+1)
        assert_eq!(f.eval(0.0), 0.0);
        assert_eq!(f.eval(f64::MAX), 1.0);
        let g = Switching::smooth(f32::MAX).unwrap();
        assert!(g.eval(f32::MAX).is_finite());
    }

    #[test]
    fn non_finite_s() {
        let f = Switching::tanh(1.0_f32).unwrap();
        assert_eq!(f.eval(f32::INFINITY), 1.0);
        assert_eq!(f.eval(f32::NEG_INFINITY), -1.0);
        assert_eq!(f.eval(f32::NAN), 0.0);
    }

    #[test]
    fn validation_names_field() {
        let e = Switching::saturation(0.0_f64).unwrap_err();
        assert_eq!(
            e,
            ConfigError::NonPositive {
                field: "switching.boundary_layer"
            }
        );
        assert!(e.to_string().contains("switching.boundary_layer"));
        let e = Switching::tanh(f64::NAN).unwrap_err();
        assert!(e.to_string().contains("switching.width"));
        let e = Switching::smooth(-1.0_f32).unwrap_err();
        assert!(e.to_string().contains("switching.delta") && e.to_string().contains("> 0"));
        assert!(Switching::<f64>::Sign.validate().is_ok());
    }
}
