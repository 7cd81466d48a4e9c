//! Floating-point functions of the models.
//!
//! The transcendental functions ([`exp`], [`exp_m1`], [`ln`], [`tanh`], [`hypot`]) always come
//! from `libm` (a port of musl's libm, pure Rust), with and without `std`: the platform's libm
//! may pick its implementation by the CPU at run time (glibc uses FMA variants of `exp`,
//! `expm1` and `sincos` where the CPU has FMA, which can round differently), and the models must
//! give the same bits on every machine, whatever instruction set runs the lanes.
//!
//! Without `std`, importing [`FloatExt`] gives the `f64` methods `core` lacks (`sqrt`, `powi`)
//! backed by `libm`; `sqrt` is correctly rounded in both, so the models give the same bits with
//! and without `std`.

/// `e^x` (`libm`, the same bits on every machine).
#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// `e^x - 1`, accurate near 0 (`libm`).
#[inline]
pub(crate) fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// Natural logarithm (`libm`).
#[inline]
pub(crate) fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// Hyperbolic tangent (`libm`).
#[inline]
pub(crate) fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// `sqrt(x² + y²)` without undue overflow (`libm`).
#[inline]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The `f64` methods the models call that `core` does not provide.
#[cfg(any(test, not(feature = "std")))]
pub(crate) trait FloatExt {
    /// Square root.
    fn sqrt(self) -> Self;
    /// `self^n` by binary powering (the algorithm of compiler-rt's `__powidf2`, which `std`'s
    /// `powi` calls when it is not expanded inline): the same bits as `std` where the result is
    /// one rounding (`n` in -1..=2, what the models use), within `|n|` ulps otherwise (an
    /// optimised build may expand a constant exponent in another order).
    fn powi(self, n: i32) -> Self;
}

#[cfg(any(test, not(feature = "std")))]
impl FloatExt for f64 {
    #[inline]
    fn sqrt(self) -> f64 {
        libm::sqrt(self)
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
    use super::{exp, exp_m1, hypot, ln, tanh, FloatExt};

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
            assert!(close(exp(-x.min(700.0)), f64::exp(-x.min(700.0))));
            assert!(close(ln(x), f64::ln(x)));
            assert!(close(tanh(x), f64::tanh(x)));
            let m = -x.min(700.0) * 1e-3;
            assert!(
                (exp_m1(m) - f64::exp_m1(m)).abs() <= 2.0 * f64::EPSILON * f64::exp_m1(m).abs()
            );
            assert!(close(hypot(x, 3.0), f64::hypot(x, 3.0)));
            x *= 1.37;
        }
    }
}
