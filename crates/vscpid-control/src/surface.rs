//! The sliding surface of eq. (5).

use crate::num::{add, mul};
use crate::Real;

/// The sliding surface `s = λ1*e1 + λ2*e2 + e3` of eq. (5).
///
/// `λ1` is in 1/s², `λ2` in 1/s; `e1` (m), `e2` (m/s), `e3` (m/s²); `s` is in m/s².
/// Each product and sum saturates at a huge finite value, so finite inputs give a finite `s`.
#[inline]
pub fn sliding_surface<T: Real>(lambda1: T, lambda2: T, e1: T, e2: T, e3: T) -> T {
    add(add(mul(lambda1, e1), mul(lambda2, e2)), crate::num::sat(e3))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked() {
        // 200*0.01 + 1*(-0.5) + 0.25 = 2 - 0.5 + 0.25
        assert_eq!(sliding_surface(200.0_f64, 1.0, 0.01, -0.5, 0.25), 1.75);
        assert!(sliding_surface(f64::MAX, f64::MAX, f64::MAX, f64::MAX, f64::MAX).is_finite());
    }
}
