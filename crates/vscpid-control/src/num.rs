//! Overflow-safe arithmetic shared by the laws (crate-private).
//!
//! Every intermediate value of every law is kept within `±BIG`, where `BIG = MAX / 16`. A product
//! of finite numbers can overflow to `±inf`, and `inf - inf` is NaN; saturating each product and
//! each sum at `BIG` keeps every sum of up to 16 such terms finite, so huge (but finite) inputs
//! yield a saturated, finite output instead of a NaN.

use crate::{Real, TrackingSignals};

/// The saturation level of intermediate values: `MAX / 16`.
#[inline]
pub(crate) fn big<T: Real>() -> T {
    T::MAX / T::from_f64(16.0)
}

/// Saturates `x` to `[-BIG, BIG]` (maps `±inf` to `±BIG`; NaN maps to 0 as a last resort).
#[inline]
pub(crate) fn sat<T: Real>(x: T) -> T {
    let b = big::<T>();
    if x > b {
        b
    } else if x < -b {
        -b
    } else if x.is_finite() {
        x
    } else {
        T::ZERO
    }
}

/// Saturates `x` to `[-BIG, BIG]` when `x` is known **not to be NaN**: the same result as
/// [`sat`] for every non-NaN `x` (`±inf` still maps to `±BIG`), without the finiteness test.
///
/// Use it only where NaN is impossible: a product of two finite numbers (finite or `±inf`,
/// never NaN, since neither factor is infinite), a sum or difference of two numbers within
/// `±BIG` (finite, within `±2·BIG`), or a finite number divided by a finite non-zero one.
#[inline]
pub(crate) fn clamp_big<T: Real>(x: T) -> T {
    let b = big::<T>();
    // Two independent selects (not an if/else-if chain) so that the compiler emits branch-free
    // min/max instructions (`minsd`/`maxsd` on x86-64).
    let x = if x > b { b } else { x };
    if x < -b {
        -b
    } else {
        x
    }
}

/// Saturating product.
#[inline]
pub(crate) fn mul<T: Real>(a: T, b: T) -> T {
    sat(a * b)
}

/// Saturating sum.
#[inline]
pub(crate) fn add<T: Real>(a: T, b: T) -> T {
    sat(a + b)
}

/// Saturating difference.
#[inline]
pub(crate) fn sub<T: Real>(a: T, b: T) -> T {
    sat(a - b)
}

/// The tracking errors `(e1, e2, e3)` of eq. (4), saturated.
#[inline]
pub(crate) fn errors<T: Real>(s: &TrackingSignals<T>) -> (T, T, T) {
    (sat(s.e1()), sat(s.e2()), sat(s.e3()))
}

/// `true` when `dt` is finite and strictly positive.
#[inline]
pub(crate) fn dt_ok<T: Real>(dt: T) -> bool {
    dt.is_finite() && dt > T::ZERO
}
