//! The floating-point abstraction shared by every law (`f32` and `f64`).

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Floating-point scalar used by the control laws. Implemented for `f32` and `f64`;
/// transcendental functions come from `libm` so the crate stays `no_std`.
pub trait Real:
    Copy
    + Debug
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The largest finite value.
    const MAX: Self;
    /// Converts from `f64` (rounding for `f32`).
    fn from_f64(v: f64) -> Self;
    /// Converts to `f64`.
    fn to_f64(self) -> f64;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// Exponential `e^self` (used by the exact discretisation of the derivative filter and of the
    /// back-calculation tracking loop).
    fn exp(self) -> Self;
    /// `true` unless NaN or infinite.
    fn is_finite(self) -> bool;
    /// The smaller of two values (NaN-free inputs assumed).
    fn min(self, other: Self) -> Self {
        if self < other {
            self
        } else {
            other
        }
    }
    /// The larger of two values (NaN-free inputs assumed).
    fn max(self, other: Self) -> Self {
        if self > other {
            self
        } else {
            other
        }
    }
    /// `sign(x)` as in the paper: +1, -1, and 0 at exactly 0 (`+0` for `±0` and NaN).
    ///
    /// Formed as `[x > 0] − [x < 0]` from two selects, without a branch: on a sliding surface
    /// the sign changes from one sample to the next, which a branch would mispredict.
    fn sign(self) -> Self {
        let positive = if self > Self::ZERO {
            Self::ONE
        } else {
            Self::ZERO
        };
        let negative = if self < Self::ZERO {
            Self::ONE
        } else {
            Self::ZERO
        };
        positive - negative
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MAX: Self = f64::MAX;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabs(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        libm::tanh(self)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::exp(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MAX: Self = f32::MAX;
    #[inline]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline]
    fn abs(self) -> Self {
        libm::fabsf(self)
    }
    #[inline]
    fn tanh(self) -> Self {
        libm::tanhf(self)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::expf(self)
    }
    #[inline]
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `sign` against the paper's definition, branch by branch, bit for bit.
    fn check<T: Real + core::fmt::Debug>(xs: &[T], bits: impl Fn(T) -> u64) {
        for &x in xs {
            let want = if x > T::ZERO {
                T::ONE
            } else if x < T::ZERO {
                -T::ONE
            } else {
                T::ZERO
            };
            assert_eq!(bits(x.sign()), bits(want), "sign({x:?})");
        }
    }

    #[test]
    fn sign_is_the_papers_definition() {
        check::<f64>(
            &[
                0.0,
                -0.0,
                f64::MIN_POSITIVE / 8.0,
                -f64::MIN_POSITIVE / 8.0,
                2.5,
                -1e-300,
                f64::MAX,
                f64::MIN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NAN,
            ],
            f64::to_bits,
        );
        check::<f32>(
            &[
                0.0,
                -0.0,
                1e-40,
                -1e-40,
                3.0,
                f32::MIN,
                f32::INFINITY,
                f32::NAN,
            ],
            |x| u64::from(x.to_bits()),
        );
        // ±0 and NaN give +0, not −0 (the safe output's sign is never flipped).
        assert_eq!((-0.0_f64).sign().to_bits(), 0.0_f64.to_bits());
        assert_eq!(f64::NAN.sign().to_bits(), 0.0_f64.to_bits());
    }
}
