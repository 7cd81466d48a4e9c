//! `L` loops of one law at once, in structure-of-arrays form: what a lockstep batch of
//! simulations (`vscpid_sim::batch`) needs, where the same law runs in `L` independent loops.
//!
//! **Same bits.** A lane's output equals the scalar [`ControlLaw::update`](crate::ControlLaw)
//! of that lane's law on that lane's signals, bit for bit, including the faults, NaN and
//! infinite inputs and the saturation of intermediate values (crate `num`): every operation is
//! the scalar one in the same order; only the branches are written as selects, each with the
//! scalar branch's own comparison, so the compiler can vectorise the loops over the lanes. The
//! laws with a lane form are the static ones, [`VscpidLanes`](crate::VscpidLanes) (eq. (8)) and
//! [`VspidLanes`](crate::VspidLanes) (eq. (26)), and the PID baseline,
//! [`PidLanes`](crate::PidLanes), which holds every lane's state; their tests compare every lane
//! with the scalar law over random and hostile signals (for the PID, over sequences of updates).
//!
//! The helpers here are `#[inline(always)]`: as plain `#[inline]` the compiler kept several of
//! them (`map2`, `faults`, the switching) as calls in a batch's law update, each a pass over the
//! lanes through memory (`bench/callgrind.py`).
//!
//! On a microcontroller there is one loop: use the scalar laws. Their branches are cheaper there
//! than selects: the same selects in the scalar laws cost the Cortex-M4 1.5–5 % more
//! instructions per update (`docs/performance.md`, "Where a batch's time goes, in
//! instructions").

use crate::num::big;
use crate::{ControlOutput, Fault, Real, Switching, TrackingSignals};

/// The signals of `L` loops ([`TrackingSignals`] per field, lane `i` at index `i`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SignalLanes<T, const L: usize> {
    /// Reference position `x1d` (m).
    pub reference_position: [T; L],
    /// Reference velocity `x2d` (m/s).
    pub reference_velocity: [T; L],
    /// Reference acceleration `x3d` (m/s²).
    pub reference_acceleration: [T; L],
    /// Reference jerk (m/s³).
    pub reference_jerk: [T; L],
    /// Measured or estimated position `x1` (m).
    pub position: [T; L],
    /// Measured or estimated velocity `x2` (m/s).
    pub velocity: [T; L],
    /// Measured or estimated acceleration `x3` (m/s²).
    pub acceleration: [T; L],
}

impl<T: Real, const L: usize> SignalLanes<T, L> {
    /// Every field of every lane 0.
    pub fn zeros() -> Self {
        let z = [T::ZERO; L];
        Self {
            reference_position: z,
            reference_velocity: z,
            reference_acceleration: z,
            reference_jerk: z,
            position: z,
            velocity: z,
            acceleration: z,
        }
    }

    /// Writes lane `lane`. Panics if `lane >= L`.
    #[inline(always)]
    pub fn set(&mut self, lane: usize, s: &TrackingSignals<T>) {
        self.reference_position[lane] = s.reference_position;
        self.reference_velocity[lane] = s.reference_velocity;
        self.reference_acceleration[lane] = s.reference_acceleration;
        self.reference_jerk[lane] = s.reference_jerk;
        self.position[lane] = s.position;
        self.velocity[lane] = s.velocity;
        self.acceleration[lane] = s.acceleration;
    }

    /// Lane `lane`. Panics if `lane >= L`.
    pub fn lane(&self, lane: usize) -> TrackingSignals<T> {
        TrackingSignals {
            reference_position: self.reference_position[lane],
            reference_velocity: self.reference_velocity[lane],
            reference_acceleration: self.reference_acceleration[lane],
            reference_jerk: self.reference_jerk[lane],
            position: self.position[lane],
            velocity: self.velocity[lane],
            acceleration: self.acceleration[lane],
        }
    }

    /// Per lane, [`TrackingSignals::is_finite`]: `x - x` is `+0` for a finite `x` and NaN for
    /// `±inf` and NaN, so the sum of the seven is `0` exactly when every field is finite
    /// (arithmetic the compiler vectorises across the lanes, where seven tests would not).
    #[inline(always)]
    pub(crate) fn finite(&self) -> [bool; L] {
        #[allow(clippy::eq_op)] // `x - x` on purpose: +0 when finite, NaN otherwise
        let z = |a: &[T; L], i: usize| a[i] - a[i];
        each_with(false, |i| {
            let sum = z(&self.reference_position, i)
                + z(&self.reference_velocity, i)
                + z(&self.reference_acceleration, i)
                + z(&self.reference_jerk, i)
                + z(&self.position, i)
                + z(&self.velocity, i)
                + z(&self.acceleration, i);
            sum == T::ZERO
        })
    }
}

/// The outputs of `L` loops ([`ControlOutput`] per field).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputLanes<T, const L: usize> {
    /// The applied output, after limits.
    pub u: [T; L],
    /// The linear part.
    pub pd_term: [T; L],
    /// The integral part.
    pub integral_term: [T; L],
    /// The switching part.
    pub switching_term: [T; L],
    /// The equivalent-control part.
    pub equivalent_term: [T; L],
    /// The sliding surface of eq. (5).
    pub s: [T; L],
    /// `true` where the output limits were active.
    pub saturated: [bool; L],
    /// The fault flag of each lane.
    pub fault: [Fault; L],
}

impl<T: Real, const L: usize> OutputLanes<T, L> {
    /// Lane `lane` as the scalar law returns it. Panics if `lane >= L`.
    #[inline(always)]
    pub fn lane(&self, lane: usize) -> ControlOutput<T> {
        ControlOutput {
            u: self.u[lane],
            pd_term: self.pd_term[lane],
            integral_term: self.integral_term[lane],
            switching_term: self.switching_term[lane],
            equivalent_term: self.equivalent_term[lane],
            s: self.s[lane],
            saturated: self.saturated[lane],
            fault: self.fault[lane],
        }
    }

    /// Lanes where `fault` is not [`Fault::None`] become [`ControlOutput::safe`] with that fault.
    #[inline(always)]
    pub(crate) fn apply_faults(&mut self) {
        for i in 0..L {
            if self.fault[i] != Fault::None {
                let safe = ControlOutput::<T>::safe(self.fault[i]);
                self.u[i] = safe.u;
                self.pd_term[i] = safe.pd_term;
                self.integral_term[i] = safe.integral_term;
                self.switching_term[i] = safe.switching_term;
                self.equivalent_term[i] = safe.equivalent_term;
                self.s[i] = safe.s;
                self.saturated[i] = safe.saturated;
            }
        }
    }
}

/// The fault of each lane as the scalar laws test it: a non-finite signal first, then `dt`.
#[inline(always)]
pub(crate) fn faults<T: Real, const L: usize>(s: &SignalLanes<T, L>, dt: T) -> [Fault; L] {
    let finite = s.finite();
    let dt_ok = crate::num::dt_ok(dt);
    each_with(Fault::None, |i| {
        if !finite[i] {
            Fault::NonFiniteInput
        } else if !dt_ok {
            Fault::InvalidDt
        } else {
            Fault::None
        }
    })
}

/// `[f(0), …, f(L − 1)]` (`core::array::from_fn`) as a loop over an array filled with `init`:
/// the compiler inlines and vectorises it, where it kept `from_fn`'s inner closure a call in a
/// batch's law update (`bench/callgrind.py`).
#[inline(always)]
pub(crate) fn each_with<T: Copy, const L: usize>(init: T, mut f: impl FnMut(usize) -> T) -> [T; L] {
    let mut out = [init; L];
    for (i, o) in out.iter_mut().enumerate() {
        *o = f(i);
    }
    out
}

/// [`each_with`] from zeros.
#[inline(always)]
pub(crate) fn each<T: Real, const L: usize>(f: impl FnMut(usize) -> T) -> [T; L] {
    each_with(T::ZERO, f)
}

/// `a op b` lane by lane.
#[inline(always)]
pub(crate) fn map2<T: Real, const L: usize>(
    a: &[T; L],
    b: &[T; L],
    f: impl Fn(T, T) -> T,
) -> [T; L] {
    each(|i| f(a[i], b[i]))
}

/// `crate::num::sat` as selects: NaN → 0, then `[-BIG, BIG]` (the same value for every `x`).
/// Calling `num::sat` here instead keeps its branches: a paper study's batches then took 6.7 %
/// more instructions and 53 % more mispredicted branches (`bench/callgrind.py`).
#[inline(always)]
pub(crate) fn sat<T: Real>(x: T) -> T {
    let b = big::<T>();
    #[allow(clippy::eq_op)] // `x == x` is false for NaN only
    let y = if x == x { x } else { T::ZERO };
    let y = if y > b { b } else { y };
    if y < -b {
        -b
    } else {
        y
    }
}

/// `sat(a * b)` (`crate::num::mul`).
#[inline(always)]
pub(crate) fn mul<T: Real>(a: T, b: T) -> T {
    sat(a * b)
}

/// `sat(a + b)` (`crate::num::add`).
#[inline(always)]
pub(crate) fn add<T: Real>(a: T, b: T) -> T {
    sat(a + b)
}

/// `sat(a - b)` (`crate::num::sub`).
#[inline(always)]
pub(crate) fn sub<T: Real>(a: T, b: T) -> T {
    sat(a - b)
}

/// The saturated errors `e1, e2, e3` of eq. (4) (`crate::num::errors`) of every lane.
#[inline(always)]
pub(crate) fn errors<T: Real, const L: usize>(s: &SignalLanes<T, L>) -> ([T; L], [T; L], [T; L]) {
    (
        map2(&s.position, &s.reference_position, sub),
        map2(&s.velocity, &s.reference_velocity, sub),
        map2(&s.acceleration, &s.reference_acceleration, sub),
    )
}

/// [`Real::sign`] as selects: +1, -1, 0 at ±0 and NaN.
#[inline(always)]
pub(crate) fn sign<T: Real>(x: T) -> T {
    let p = if x > T::ZERO { T::ONE } else { T::ZERO };
    if x < T::ZERO {
        -T::ONE
    } else {
        p
    }
}

/// The switching function of `L` lanes of one kind, each with its own width.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SwitchingLanes<T, const L: usize> {
    Sign,
    Saturation([T; L]),
    Tanh([T; L]),
    Smooth([T; L]),
}

impl<T: Real, const L: usize> SwitchingLanes<T, L> {
    /// The lanes' switching functions, or `None` when they are not all of one kind.
    pub(crate) fn of(each: [Switching<T>; L]) -> Option<Self> {
        let width = |f: fn(&Switching<T>) -> Option<T>| -> Option<[T; L]> {
            let mut w = [T::ZERO; L];
            for (wi, s) in w.iter_mut().zip(&each) {
                *wi = f(s)?;
            }
            Some(w)
        };
        match each.first()? {
            Switching::Sign => each
                .iter()
                .all(|s| matches!(s, Switching::Sign))
                .then_some(Self::Sign),
            Switching::Saturation { .. } => width(|s| match *s {
                Switching::Saturation { boundary_layer } => Some(boundary_layer),
                _ => None,
            })
            .map(Self::Saturation),
            Switching::Tanh { .. } => width(|s| match *s {
                Switching::Tanh { width } => Some(width),
                _ => None,
            })
            .map(Self::Tanh),
            Switching::Smooth { .. } => width(|s| match *s {
                Switching::Smooth { delta } => Some(delta),
                _ => None,
            })
            .map(Self::Smooth),
        }
    }

    /// [`Switching::eval`] of every lane.
    #[inline(always)]
    pub(crate) fn eval(&self, s: &[T; L]) -> [T; L] {
        let one = T::ONE;
        // `Switching::eval`'s tail: the guard against an unvalidated width, then `max`, `min`.
        let tail = |v: T| {
            let finite = v.is_finite();
            let v = if v > -one { v } else { -one };
            let v = if v < one { v } else { one };
            if finite {
                v
            } else {
                T::ZERO
            }
        };
        let v: [T; L] = match self {
            // The non-finite branch of `eval` is `sign` too, and `tail` keeps ±1 and 0.
            Self::Sign => return each(|i| sign(s[i])),
            Self::Saturation(w) => each(|i| {
                let x = s[i] / w[i];
                let x = if x > -one { x } else { -one };
                if x < one {
                    x
                } else {
                    one
                }
            }),
            Self::Tanh(w) => each(|i| (s[i] / w[i]).tanh()),
            Self::Smooth(d) => each(|i| {
                let a = s[i].abs();
                let v = sign(s[i]) / (one + d[i] / a);
                if a == T::ZERO {
                    T::ZERO
                } else {
                    v
                }
            }),
        };
        each(|i| {
            if s[i].is_finite() {
                tail(v[i])
            } else {
                sign(s[i])
            }
        })
    }
}

/// Asymmetric limits of `L` lanes ([`crate::OutputLimits`] per lane).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct LimitLanes<T, const L: usize> {
    pub(crate) min: [T; L],
    pub(crate) max: [T; L],
}

impl<T: Real, const L: usize> LimitLanes<T, L> {
    /// [`crate::OutputLimits::clamp`] and [`crate::OutputLimits::is_saturating`] of every lane.
    #[inline(always)]
    pub(crate) fn clamp(&self, v: &[T; L]) -> ([T; L], [bool; L]) {
        let u = each(|i| {
            let (lo, hi, v) = (self.min[i], self.max[i], v[i]);
            // `clamp(0)` for NaN: 0 within the limits, else the nearer limit.
            let zero = if T::ZERO > hi { hi } else { T::ZERO };
            let zero = if T::ZERO < lo { lo } else { zero };
            let inner = if v.is_finite() { v } else { zero };
            let x = if v < lo { lo } else { inner };
            if v > hi {
                hi
            } else {
                x
            }
        });
        let saturated = each_with(false, |i| (v[i] > self.max[i]) | (v[i] < self.min[i]));
        (u, saturated)
    }
}
