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
    // `clamp_big` leaves only NaN outside `±BIG`; three selects, without branches (a law
    // saturates some 15 intermediate values per update).
    let y = clamp_big(x);
    if y.is_finite() {
        y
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `sat` as its doc states it, branch by branch: the reference for the select form.
    fn sat_by_definition(x: f64) -> f64 {
        let b = f64::MAX / 16.0;
        if x > b {
            b
        } else if x < -b {
            -b
        } else if x.is_finite() {
            x
        } else {
            0.0
        }
    }

    fn specials() -> [f64; 14] {
        let b = f64::MAX / 16.0;
        [
            0.0,
            -0.0,
            1.5,
            -2.5e-300,
            f64::MIN_POSITIVE / 4.0, // subnormal
            b,
            -b,
            b * 1.000_000_1,
            -b * 1.000_000_1,
            f64::MAX,
            f64::MIN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ]
    }

    #[test]
    fn sat_is_its_definition_bit_for_bit() {
        let mut xs = specials().to_vec();
        // A spread over every binade, both signs.
        let mut r = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..20_000 {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            xs.push(f64::from_bits(r));
        }
        for x in xs {
            let (got, want) = (sat(x), sat_by_definition(x));
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "sat({x:e}) = {got:e}, not {want:e}"
            );
            if !x.is_nan() {
                assert_eq!(clamp_big(x).to_bits(), want.to_bits(), "clamp_big({x:e})");
            }
            // f32: the same definition at f32's BIG.
            let xf = x as f32;
            let bf = f32::MAX / 16.0;
            let wf = if xf > bf {
                bf
            } else if xf < -bf {
                -bf
            } else if xf.is_finite() {
                xf
            } else {
                0.0
            };
            assert_eq!(sat(xf).to_bits(), wf.to_bits(), "sat({xf:e}_f32)");
        }
    }
}
