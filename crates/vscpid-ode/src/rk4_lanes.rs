//! Classic RK4 over `L` independent systems in lockstep, structure-of-arrays
//! (`x[component][lane]`): [`rk4_step_lanes`], [`integrate_rk4_lanes`].
//!
//! Lane `i` performs exactly the operations of [`crate::rk4_step`] / [`crate::integrate_rk4`] on
//! its own state (same stage times, same update formulas, same substep boundaries), so a lane
//! gives the bits of the scalar integrator run alone, given a right-hand side that does. The lane
//! loops are branch-free `[f64; L]` arithmetic that the compiler vectorises.

use crate::error::{check_interval, check_substeps, substep_end};
use crate::OdeError;

/// `L` systems `x' = f(t, x)` with `N` states each, evaluated together.
pub trait LaneSystem<const N: usize, const L: usize> {
    /// Writes `f(t, x)` of every lane into every element of `dx` (`x[component][lane]`; `dx`
    /// holds stale values on entry).
    fn rhs(&self, t: f64, x: &[[f64; L]; N], dx: &mut [[f64; L]; N]);
}

/// Advances every lane of `x` by one RK4 step of length `h` from `t`, in place (the arithmetic of
/// [`crate::rk4_step`] lane by lane).
#[inline]
pub fn rk4_step_lanes<S, const N: usize, const L: usize>(
    sys: &S,
    t: f64,
    h: f64,
    x: &mut [[f64; L]; N],
) where
    S: LaneSystem<N, L> + ?Sized,
{
    Stages::new().step(sys, t, h, x);
}

/// The stage state `x + c k` of every lane (inlined always: as a closure the compiler kept it a
/// call, 4 % of a paper study's time).
#[inline(always)]
fn stage<const N: usize, const L: usize>(
    tmp: &mut [[f64; L]; N],
    x: &[[f64; L]; N],
    k: &[[f64; L]; N],
    c: f64,
) {
    for ((t, x), k) in tmp.iter_mut().zip(x).zip(k) {
        for ((t, x), k) in t.iter_mut().zip(x).zip(k) {
            *t = x + c * k;
        }
    }
}

/// The stage slopes and the stage state of one RK4 step, kept across the substeps of an
/// interval: every step overwrites them whole before reading them, so they are zeroed once per
/// interval instead of once per step (where the right-hand side is not inlined, the compiler
/// cannot see that and would zero them every step). [`LaneSystem::rhs`] writes every element of
/// `dx`, which holds the previous step's values on entry.
struct Stages<const N: usize, const L: usize> {
    k1: [[f64; L]; N],
    k2: [[f64; L]; N],
    k3: [[f64; L]; N],
    k4: [[f64; L]; N],
    tmp: [[f64; L]; N],
}

impl<const N: usize, const L: usize> Stages<N, L> {
    #[inline]
    fn new() -> Self {
        Self {
            k1: [[0.0; L]; N],
            k2: [[0.0; L]; N],
            k3: [[0.0; L]; N],
            k4: [[0.0; L]; N],
            tmp: [[0.0; L]; N],
        }
    }

    /// One RK4 step of every lane of `x` (see [`rk4_step_lanes`]).
    #[inline(always)]
    fn step<S>(&mut self, sys: &S, t: f64, h: f64, x: &mut [[f64; L]; N])
    where
        S: LaneSystem<N, L> + ?Sized,
    {
        let Self {
            k1,
            k2,
            k3,
            k4,
            tmp,
        } = self;
        let half = 0.5 * h;
        sys.rhs(t, x, k1);
        stage(tmp, x, k1, half);
        sys.rhs(t + half, tmp, k2);
        stage(tmp, x, k2, half);
        sys.rhs(t + half, tmp, k3);
        stage(tmp, x, k3, h);
        sys.rhs(t + h, tmp, k4);
        let sixth = h / 6.0;
        for j in 0..N {
            for i in 0..L {
                x[j][i] += sixth * (k1[j][i] + 2.0 * k2[j][i] + 2.0 * k3[j][i] + k4[j][i]);
            }
        }
    }
}

/// Integrates every lane of `x` from `t0` to `t1` with `substeps` equal RK4 steps (the substep
/// boundaries of [`crate::integrate_rk4`]).
///
/// A lane whose state has a non-finite component after a substep is marked in `failed` with
/// `(end time of that substep, first such component)`, as [`OdeError::NonFinite`] would report
/// it, if it was not marked already; the other lanes go on (a marked lane's state is
/// meaningless from then on, and its arithmetic cannot disturb the other lanes).
///
/// # Errors
/// [`OdeError::InvalidConfig`] if `substeps == 0`, [`OdeError::InvalidInterval`] for a bad
/// interval (nothing is integrated then).
#[inline(always)]
pub fn integrate_rk4_lanes<S, const N: usize, const L: usize>(
    sys: &S,
    t0: f64,
    t1: f64,
    substeps: usize,
    x: &mut [[f64; L]; N],
    failed: &mut [Option<(f64, usize)>; L],
) -> Result<(), OdeError>
where
    S: LaneSystem<N, L> + ?Sized,
{
    check_substeps(substeps)?;
    check_interval(t0, t1)?;
    if t1 == t0 {
        return Ok(());
    }
    let mut t = t0;
    let mut stages = Stages::new();
    for k in 1..=substeps {
        let t_next = substep_end(t0, t1, k, substeps);
        stages.step(sys, t, t_next - t, x);
        // `0 * v` is NaN exactly for a non-finite `v`: one branch-free pass, a scan only when
        // some lane is hit.
        let mut any = false;
        for i in 0..L {
            let mut probe = 0.0;
            for row in x.iter() {
                probe += 0.0 * row[i];
            }
            any |= probe.is_nan();
        }
        if any {
            for (i, slot) in failed.iter_mut().enumerate() {
                if slot.is_none() {
                    if let Some(c) = (0..N).find(|&c| !x[c][i].is_finite()) {
                        *slot = Some((t_next, c));
                    }
                }
            }
        }
        t = t_next;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{integrate_rk4, OdeSystem};

    /// `x0' = a x1 - x0², x1' = sin-free coupling`: nonlinear, different per lane.
    struct Nl(f64);
    impl OdeSystem<2> for Nl {
        fn rhs(&self, t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
            dx[0] = self.0 * x[1] - x[0] * x[0];
            dx[1] = -x[0] + t * x[1] / (1.0 + x[0] * x[0]);
        }
    }
    struct Lanes([f64; 3]);
    impl LaneSystem<2, 3> for Lanes {
        fn rhs(&self, t: f64, x: &[[f64; 3]; 2], dx: &mut [[f64; 3]; 2]) {
            for i in 0..3 {
                let mut d = [0.0; 2];
                Nl(self.0[i]).rhs(t, &[x[0][i], x[1][i]], &mut d);
                dx[0][i] = d[0];
                dx[1][i] = d[1];
            }
        }
    }

    #[test]
    fn each_lane_is_the_scalar_integrator_bit_for_bit() {
        let a = [0.5, -1.25, 3.0];
        let x0 = [[0.1, -0.3, 0.7], [1.0, 0.2, -0.4]];
        let mut x = x0;
        let mut failed = [None; 3];
        integrate_rk4_lanes(&Lanes(a), 0.25, 1.75, 7, &mut x, &mut failed).unwrap();
        assert_eq!(failed, [None; 3]);
        for i in 0..3 {
            let mut y = [x0[0][i], x0[1][i]];
            integrate_rk4(&Nl(a[i]), 0.25, 1.75, 7, &mut y).unwrap();
            assert_eq!(y[0].to_bits(), x[0][i].to_bits(), "lane {i}");
            assert_eq!(y[1].to_bits(), x[1][i].to_bits(), "lane {i}");
        }
    }

    #[test]
    fn a_blow_up_marks_its_lane_with_the_scalar_error() {
        // x' = x² from x0 = 1 blows up at t = 1; the other lanes stay finite.
        struct Sq;
        impl LaneSystem<1, 3> for Sq {
            fn rhs(&self, _: f64, x: &[[f64; 3]; 1], dx: &mut [[f64; 3]; 1]) {
                for i in 0..3 {
                    dx[0][i] = x[0][i] * x[0][i];
                }
            }
        }
        struct Sq1;
        impl OdeSystem<1> for Sq1 {
            fn rhs(&self, _: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
                dx[0] = x[0] * x[0];
            }
        }
        let mut x = [[0.01, 1.0, -0.5]];
        let mut failed = [None; 3];
        integrate_rk4_lanes(&Sq, 0.0, 3.0, 300, &mut x, &mut failed).unwrap();
        let mut y = [1.0];
        let want = integrate_rk4(&Sq1, 0.0, 3.0, 300, &mut y).unwrap_err();
        match want {
            OdeError::NonFinite { time_s, component } => {
                assert_eq!(failed[1], Some((time_s, component)));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!((failed[0], failed[2]), (None, None));
        assert!(x[0][0].is_finite() && x[0][2].is_finite());
        assert!(matches!(
            integrate_rk4_lanes(&Sq, 0.0, 1.0, 0, &mut x, &mut failed),
            Err(OdeError::InvalidConfig { .. })
        ));
    }
}
