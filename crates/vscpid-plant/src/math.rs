//! Floating-point functions for builds without `std`, from `libm`.
//!
//! With the `std` feature (the default) the inherent `f64` methods are used and this trait is
//! not imported; without it, importing [`FloatExt`] gives the same method names backed by
//! `libm` (a port of musl's libm), so the model code reads the same in both builds.
//! `sqrt` is correctly rounded in both, so the paper model gives the same bits with and
//! without `std`; `exp`, `exp_m1`, `ln`, `tanh` and `hypot` may differ from the platform's libm by an ulp.

/// The `f64` methods the models call that `core` does not provide.
pub(crate) trait FloatExt {
    /// Square root.
    fn sqrt(self) -> Self;
    /// `e^self`.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// `e^self - 1`, accurate near 0.
    fn exp_m1(self) -> Self;
    /// Hyperbolic tangent.
    fn tanh(self) -> Self;
    /// `sqrt(self² + other²)` without undue overflow.
    fn hypot(self, other: Self) -> Self;
    /// `self^n` by binary powering (the algorithm of compiler-rt's `__powidf2`, which `std`'s
    /// `powi` calls when it is not expanded inline): the same bits as `std` where the result is
    /// one rounding (`n` in -1..=2, what the models use), within `|n|` ulps otherwise (an
    /// optimised build may expand a constant exponent in another order).
    fn powi(self, n: i32) -> Self;
}

impl FloatExt for f64 {
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
    }
    #[inline]
    fn exp(self) -> f64 {
        libm::exp(self)
    }
    #[inline]
    fn ln(self) -> f64 {
        libm::log(self)
    }
    #[inline]
    fn exp_m1(self) -> f64 {
        libm::expm1(self)
    }
    #[inline]
    fn tanh(self) -> f64 {
        libm::tanh(self)
    }
    #[inline]
    fn hypot(self, other: f64) -> f64 {
        libm::hypot(self, other)
    }
    #[inline]
    fn powi(self, n: i32) -> f64 {
        let recip = n < 0;
        let mut b = n;
        let mut a = self;
        let mut r = 1.0;
        loop {
            if b & 1 != 0 {
                r *= a;
            }
            b /= 2;
            if b == 0 {
                break;
            }
            a *= a;
        }
        if recip {
            1.0 / r
        } else {
            r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::FloatExt;

    /// Against the inherent (std) methods: `sqrt` bit for bit; `powi` bit for bit where it is
    /// one rounding (`n` in -1..=2, the model uses `n = 2`) and to `|n|` ulps beyond (std's
    /// `powi` has unspecified precision: with a constant exponent an optimised build multiplies
    /// in another order than the libcall does); the others to 2 ulps.
    #[test]
    fn libm_methods_match_std() {
        let mut x = 1.0e-6_f64;
        while x < 1.0e6 {
            assert_eq!(FloatExt::sqrt(x), f64::sqrt(x));
            for n in [-1, 0, 1, 2] {
                assert_eq!(FloatExt::powi(x, n), f64::powi(x, n), "{x}^{n}");
            }
            for n in [-3, 3, 7] {
                let (a, b) = (FloatExt::powi(x, n), f64::powi(x, n));
                let ulps = f64::from(n.unsigned_abs()) * f64::EPSILON * b.abs();
                assert!((a - b).abs() <= ulps, "{x}^{n}: {a:e} vs {b:e}");
            }
            let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * b.abs();
            assert!(close(FloatExt::exp(-x.min(700.0)), f64::exp(-x.min(700.0))));
            assert!(close(FloatExt::ln(x), f64::ln(x)));
            assert!(close(FloatExt::tanh(x), f64::tanh(x)));
            let m = -x.min(700.0) * 1e-3;
            assert!(
                (FloatExt::exp_m1(m) - f64::exp_m1(m)).abs()
                    <= 2.0 * f64::EPSILON * f64::exp_m1(m).abs()
            );
            assert!(close(FloatExt::hypot(x, 3.0), f64::hypot(x, 3.0)));
            x *= 1.37;
        }
    }
}
