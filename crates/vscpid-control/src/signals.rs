//! The signals struct through which the plant side (sensing) and the controller meet.

use crate::Real;

/// What a controller sees at one sample: the reference trajectory and its derivatives, and the
/// measured (or estimated) plant state. Errors are `e_i = x_i - x_id` as in eq. (4).
///
/// Units are those of the position signal (metres in the simulator) and its time derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingSignals<T> {
    /// Reference position `x1d` (m).
    pub reference_position: T,
    /// Reference velocity `x2d = x1d'` (m/s).
    pub reference_velocity: T,
    /// Reference acceleration `x3d = x1d''` (m/s²).
    pub reference_acceleration: T,
    /// Reference jerk `x3d'` (m/s³); only the SMC equivalent control uses it.
    pub reference_jerk: T,
    /// Measured or estimated position `x1 = y` (m).
    pub position: T,
    /// Measured or estimated velocity `x2 = y'` (m/s).
    pub velocity: T,
    /// Measured or estimated acceleration `x3 = y''` (m/s²).
    pub acceleration: T,
}

impl<T: Real> TrackingSignals<T> {
    /// `e1 = x1 - x1d` (eq. (4)).
    #[inline]
    pub fn e1(&self) -> T {
        self.position - self.reference_position
    }
    /// `e2 = e1' = x2 - x2d` (eq. (4)).
    #[inline]
    pub fn e2(&self) -> T {
        self.velocity - self.reference_velocity
    }
    /// `e3 = e2' = x3 - x3d` (eq. (4)).
    #[inline]
    pub fn e3(&self) -> T {
        self.acceleration - self.reference_acceleration
    }
    /// `true` when every field is finite.
    pub fn is_finite(&self) -> bool {
        self.reference_position.is_finite()
            && self.reference_velocity.is_finite()
            && self.reference_acceleration.is_finite()
            && self.reference_jerk.is_finite()
            && self.position.is_finite()
            && self.velocity.is_finite()
            && self.acceleration.is_finite()
    }
}

/// Why an update fell back to its safe output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Fault {
    /// No fault.
    #[default]
    None,
    /// A measurement or reference was NaN or infinite.
    NonFiniteInput,
    /// `dt` was not finite and positive.
    InvalidDt,
}

/// The result of one update, with its term breakdown for plots and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput<T> {
    /// The control output actually applied, after limits (controller units, see the law's docs).
    pub u: T,
    /// The linear part: `-(Kp*e1 + Kd*e1')` for PID/VSCPID (before limits).
    pub pd_term: T,
    /// The integral part of the PID (0 for the other laws).
    pub integral_term: T,
    /// The switching (variable structure) part: `-h*sign(s)` for VSCPID, the whole law for VSPID,
    /// `u_r` for SMC.
    pub switching_term: T,
    /// The equivalent-control part `u_eq` (SMC only, 0 otherwise).
    pub equivalent_term: T,
    /// The sliding surface `s = λ1*e1 + λ2*e2 + e3` of eq. (5) (0 for PID).
    pub s: T,
    /// `true` when the output limits were active.
    pub saturated: bool,
    /// Fault flag; when not [`Fault::None`], `u` is the safe output.
    pub fault: Fault,
}

impl<T: Real> ControlOutput<T> {
    /// The defined safe output for a fault: every term 0 (valve closed), fault set.
    pub fn safe(fault: Fault) -> Self {
        Self {
            u: T::ZERO,
            pd_term: T::ZERO,
            integral_term: T::ZERO,
            switching_term: T::ZERO,
            equivalent_term: T::ZERO,
            s: T::ZERO,
            saturated: false,
            fault,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals<T: Real>(v: [T; 7]) -> TrackingSignals<T> {
        TrackingSignals {
            reference_position: v[0],
            reference_velocity: v[1],
            reference_acceleration: v[2],
            reference_jerk: v[3],
            position: v[4],
            velocity: v[5],
            acceleration: v[6],
        }
    }

    fn check<T: Real + core::fmt::Debug>(finite: &[T], bad: &[T]) {
        // All-finite combinations, extremes included (`MAX − MAX` is `+0`).
        for (k, &a) in finite.iter().enumerate() {
            let v: [T; 7] = core::array::from_fn(|i| finite[(k + i) % finite.len()]);
            assert!(signals(v).is_finite(), "{v:?}");
            assert!(signals([a; 7]).is_finite(), "{a:?}");
        }
        // One non-finite field in each position, and two of opposite sign.
        for &b in bad {
            for i in 0..7 {
                let mut v: [T; 7] = core::array::from_fn(|j| finite[j % finite.len()]);
                v[i] = b;
                assert!(!signals(v).is_finite(), "{v:?}");
                v[(i + 3) % 7] = -b;
                assert!(!signals(v).is_finite(), "{v:?}");
            }
        }
    }

    #[test]
    fn is_finite_is_every_field_finite() {
        check::<f64>(
            &[
                0.0,
                -0.0,
                1.0,
                -3.5e7,
                f64::MAX,
                f64::MIN,
                f64::MIN_POSITIVE / 8.0,
            ],
            &[f64::INFINITY, f64::NEG_INFINITY, f64::NAN],
        );
        check::<f32>(
            &[
                0.0,
                -0.0,
                1.0,
                -3.5e7,
                f32::MAX,
                f32::MIN,
                f32::MIN_POSITIVE / 8.0,
            ],
            &[f32::INFINITY, f32::NEG_INFINITY, f32::NAN],
        );
    }
}
