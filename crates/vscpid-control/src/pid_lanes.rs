//! `L` PID loops at once ([`crate::lanes`]): the baseline of the paper's Section 5 (eq. (24)
//! gains) in structure-of-arrays form, for a lockstep batch whose lanes all run a PID.
//!
//! Unlike the static laws ([`crate::VscpidLanes`], [`crate::VspidLanes`]) the PID has a state
//! (integral term, derivative filter, last error): [`PidLanes`] holds every lane's, and a lane
//! that faults keeps it unchanged, as [`Pid::update`](crate::ControlLaw::update) does. Lane `i`
//! gives the bits of the scalar [`Pid`] it was made of, update after update: every operation is
//! the scalar one in the same order, its branches (derivative not yet primed, conditional
//! integration's two cuts, the limits) written as selects with the scalar comparisons.

use crate::lanes::{self, faults, map2, LimitLanes, OutputLanes, SignalLanes};
use crate::pid::{with_feedforward, DtFactors, PidState};
use crate::{AntiWindup, DerivativeMode, Fault, Pid, PidConfig, Real};

/// How every lane obtains `e1'`: one [`DerivativeMode`] kind for all lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum DerivativeLanes<T, const L: usize> {
    /// `e1' = e2`.
    MeasuredRate,
    /// The exact discretisation, from each lane's `dt` factors.
    Filtered,
    /// Tustin, with each lane's filter time constant `τ` (s).
    FilteredTustin([T; L]),
}

/// Every lane's anti-windup: one [`AntiWindup`] kind for all lanes (back-calculation's tracking
/// factor is in each lane's `dt` factors).
#[derive(Clone, Copy, Debug, PartialEq)]
enum AntiWindupLanes {
    None,
    BackCalculation,
    Conditional,
}

/// `L` PID laws and their states ([`Pid`] per lane), updated together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidLanes<T, const L: usize> {
    configs: [PidConfig<T>; L],
    kp: [T; L],
    ki: [T; L],
    kd: [T; L],
    kff: [T; L],
    derivative: DerivativeLanes<T, L>,
    anti_windup: AntiWindupLanes,
    limits: LimitLanes<T, L>,
    /// The `dt` of `beta`, `gain`, `tracking`; 0 (never a valid `dt`) until the first update.
    factors_dt: T,
    beta: [T; L],
    gain: [T; L],
    tracking: [T; L],
    integral: [T; L],
    last_derivative: [T; L],
    last_e1: [T; L],
    primed: [bool; L],
}

impl<T: Real, const L: usize> PidLanes<T, L> {
    /// The lanes of `laws`, each with its configuration and its current state; `None` when their
    /// derivative modes or their anti-windup strategies are not all of one kind.
    pub fn of(laws: &[Pid<T>; L]) -> Option<Self> {
        let configs: [PidConfig<T>; L] = core::array::from_fn(|i| *laws[i].config());
        let first = configs.first()?;
        let derivative = match first.derivative() {
            DerivativeMode::MeasuredRate => configs
                .iter()
                .all(|c| matches!(c.derivative(), DerivativeMode::MeasuredRate))
                .then_some(DerivativeLanes::MeasuredRate)?,
            DerivativeMode::Filtered { .. } => configs
                .iter()
                .all(|c| matches!(c.derivative(), DerivativeMode::Filtered { .. }))
                .then_some(DerivativeLanes::Filtered)?,
            DerivativeMode::FilteredTustin { .. } => {
                let mut tau = [T::ZERO; L];
                for (t, c) in tau.iter_mut().zip(&configs) {
                    match c.derivative() {
                        DerivativeMode::FilteredTustin { time_constant_s } => *t = time_constant_s,
                        _ => return None,
                    }
                }
                DerivativeLanes::FilteredTustin(tau)
            }
        };
        let kind = |a: AntiWindup<T>| match a {
            AntiWindup::None => AntiWindupLanes::None,
            AntiWindup::BackCalculation { .. } => AntiWindupLanes::BackCalculation,
            AntiWindup::Conditional => AntiWindupLanes::Conditional,
        };
        let anti_windup = kind(first.anti_windup());
        if configs.iter().any(|c| kind(c.anti_windup()) != anti_windup) {
            return None;
        }
        let state: [PidState<T>; L] = core::array::from_fn(|i| laws[i].state);
        Some(Self {
            configs,
            kp: core::array::from_fn(|i| configs[i].gains().kp),
            ki: core::array::from_fn(|i| configs[i].gains().ki),
            kd: core::array::from_fn(|i| configs[i].gains().kd),
            kff: core::array::from_fn(|i| configs[i].velocity_feedforward()),
            derivative,
            anti_windup,
            limits: LimitLanes {
                min: core::array::from_fn(|i| configs[i].limits().min()),
                max: core::array::from_fn(|i| configs[i].limits().max()),
            },
            factors_dt: T::ZERO,
            beta: [T::ZERO; L],
            gain: [T::ZERO; L],
            tracking: [T::ZERO; L],
            integral: state.map(|s| s.integral),
            last_derivative: state.map(|s| s.derivative),
            last_e1: state.map(|s| s.last_e1),
            primed: state.map(|s| s.primed),
        })
    }

    /// Every lane's [`Pid::update`](crate::ControlLaw::update): `u = -(Kp*e1 + Ki*∫e1 + Kd*e1')`,
    /// clamped; a lane with a non-finite signal (or every lane, for a bad `dt`) gets
    /// [`ControlOutput::safe`](crate::ControlOutput::safe) and keeps its state.
    #[inline(always)]
    pub fn update(&mut self, signals: &SignalLanes<T, L>, dt: T) -> OutputLanes<T, L> {
        let fault = faults(signals, dt);
        if crate::num::dt_ok(dt) && self.factors_dt != dt {
            // `Pid` recomputes its factors on the first update with a new `dt` (a pure function
            // of the configuration and `dt`, so the same values whenever it is computed).
            for i in 0..L {
                let f = DtFactors::compute(&self.configs[i], dt);
                (self.beta[i], self.gain[i], self.tracking[i]) = (f.beta, f.gain, f.tracking);
            }
            self.factors_dt = dt;
        }
        let (e1, e2, _) = lanes::errors(signals);
        let primed = self.primed;
        let zero = T::ZERO;
        let derivative: [T; L] = match self.derivative {
            DerivativeLanes::MeasuredRate => e2,
            DerivativeLanes::Filtered => lanes::each(|i| {
                let d = lanes::add(
                    lanes::mul(self.beta[i], self.last_derivative[i]),
                    lanes::mul(self.gain[i], lanes::sub(e1[i], self.last_e1[i])),
                );
                if primed[i] {
                    d
                } else {
                    zero
                }
            }),
            DerivativeLanes::FilteredTustin(tau) => lanes::each(|i| {
                let half = T::from_f64(0.5);
                let r = lanes::sat(dt / tau[i] * half);
                let a = (T::ONE - r) / (T::ONE + r);
                let b = T::ONE / (tau[i] + dt * half);
                let d = lanes::add(
                    lanes::mul(a, self.last_derivative[i]),
                    lanes::mul(b, lanes::sub(e1[i], self.last_e1[i])),
                );
                if primed[i] {
                    d
                } else {
                    zero
                }
            }),
        };
        let pd_term: [T; L] = lanes::each(|i| {
            with_feedforward(
                -lanes::add(
                    lanes::mul(self.kp[i], e1[i]),
                    lanes::mul(self.kd[i], derivative[i]),
                ),
                self.kff[i],
                signals.reference_velocity[i],
            )
        });
        // Backward-Euler integration step (paper sign): ΔI = -Ki*e1*dt.
        let step: [T; L] = lanes::each(|i| -lanes::mul(lanes::mul(self.ki[i], e1[i]), dt));
        let candidate = map2(&self.integral, &step, lanes::add);
        let (integral_term, next_integral) = match self.anti_windup {
            AntiWindupLanes::None => (candidate, candidate),
            AntiWindupLanes::Conditional => {
                let v = map2(&pd_term, &candidate, lanes::add);
                let (lo, hi) = (&self.limits.min, &self.limits.max);
                let i: [T; L] = lanes::each(|i| {
                    let up = self.integral[i].max(lanes::sub(hi[i], pd_term[i]));
                    let down = self.integral[i].min(lanes::sub(lo[i], pd_term[i]));
                    let x = if (step[i] < zero) & (v[i] < lo[i]) {
                        down
                    } else {
                        candidate[i]
                    };
                    if (step[i] > zero) & (v[i] > hi[i]) {
                        up
                    } else {
                        x
                    }
                });
                (i, i)
            }
            AntiWindupLanes::BackCalculation => {
                let v = map2(&pd_term, &candidate, lanes::add);
                let (u, _) = self.limits.clamp(&v);
                let next = lanes::each(|i| {
                    lanes::add(
                        candidate[i],
                        lanes::mul(self.tracking[i], lanes::sub(u[i], v[i])),
                    )
                });
                (candidate, next)
            }
        };
        let v = map2(&pd_term, &integral_term, lanes::add);
        let (u, saturated) = self.limits.clamp(&v);
        for i in 0..L {
            let ok = fault[i] == Fault::None;
            self.integral[i] = if ok {
                next_integral[i]
            } else {
                self.integral[i]
            };
            self.last_derivative[i] = if ok {
                derivative[i]
            } else {
                self.last_derivative[i]
            };
            self.last_e1[i] = if ok { e1[i] } else { self.last_e1[i] };
            self.primed[i] |= ok;
        }
        let mut out = OutputLanes {
            u,
            pd_term,
            integral_term,
            switching_term: [zero; L],
            equivalent_term: [zero; L],
            s: [zero; L],
            saturated,
            fault,
        };
        out.apply_faults();
        out
    }
}
