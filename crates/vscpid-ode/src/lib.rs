//! # vscpid-ode
//!
//! Allocation-free integrators over fixed-size states `[f64; N]`.

/// A system `x' = f(t, x)` with `N` states.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, x)` into `dx`.
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]);
}
