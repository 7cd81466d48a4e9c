//! The divider's throughput: the floor of the lanes' right-hand sides.
//!
//! Every right-hand side of the plant models, as the lanes evaluate it, needs a fixed count of
//! divisions and square roots ([`DividerOps`]), and the divider's per-element rate does not grow
//! with the vector width. (The two-chamber lanes form the pressure floor band's blend, 2 of their
//! divisions, in every lane to stay branch-free; the scalar model needs it only in the band.)
//! [`divisions`] and [`square_roots`] run `rounds` rounds of one operation in each of [`DIVIDER_LANES`] independent lanes (so the
//! divider's throughput, not its latency, bounds them): their time / (`rounds` ·
//! `DIVIDER_LANES`) is the cost of one operation per lane.

use std::hint::black_box;

use vscpid_sim::simd::LaneKernel;

/// Independent lanes of [`divisions`] and [`square_roots`].
pub const DIVIDER_LANES: usize = 16;

/// `rounds` rounds of one division in each of [`DIVIDER_LANES`] lanes, compiled for the
/// process's SIMD path ([`vscpid_sim::simd::simd_path`]), as the batches are.
pub fn divisions(rounds: usize) -> [f64; DIVIDER_LANES] {
    vscpid_sim::simd::run(Divisions(rounds))
}

/// `rounds` rounds of one square root in each of [`DIVIDER_LANES`] lanes, compiled for the
/// process's SIMD path.
pub fn square_roots(rounds: usize) -> [f64; DIVIDER_LANES] {
    vscpid_sim::simd::run(SquareRoots(rounds))
}

/// [`divisions`] as a [`LaneKernel`] (its own lane count).
struct Divisions(usize);

impl LaneKernel for Divisions {
    type Output = [f64; DIVIDER_LANES];

    #[inline(always)]
    fn run_lanes<const IGNORED: usize>(self) -> Self::Output {
        divisions_with(self.0)
    }
}

/// [`square_roots`] as a [`LaneKernel`] (its own lane count).
struct SquareRoots(usize);

impl LaneKernel for SquareRoots {
    type Output = [f64; DIVIDER_LANES];

    #[inline(always)]
    fn run_lanes<const IGNORED: usize>(self) -> Self::Output {
        square_roots_with(self.0)
    }
}

#[inline(always)]
fn divisions_with(rounds: usize) -> [f64; DIVIDER_LANES] {
    let d: [f64; DIVIDER_LANES] = black_box(core::array::from_fn(|i| 1.0 + 1e-3 * i as f64));
    let mut x = black_box([3.0; DIVIDER_LANES]);
    for _ in 0..rounds {
        for i in 0..DIVIDER_LANES {
            x[i] = (x[i] + 1.0) / d[i];
        }
    }
    black_box(x)
}

#[inline(always)]
fn square_roots_with(rounds: usize) -> [f64; DIVIDER_LANES] {
    let d: [f64; DIVIDER_LANES] = black_box(core::array::from_fn(|i| 1.0 + 1e-3 * i as f64));
    let mut x = black_box([3.0; DIVIDER_LANES]);
    for _ in 0..rounds {
        for i in 0..DIVIDER_LANES {
            x[i] = (x[i] + d[i]).sqrt();
        }
    }
    black_box(x)
}

/// Divisions and square roots per lane in one right-hand side of a model, as the lanes
/// evaluate it (counted in `PaperLanes::derivatives` and `TwoChamberLanes::derivatives`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DividerOps {
    /// Divisions.
    pub divisions: u32,
    /// Square roots.
    pub square_roots: u32,
}

impl DividerOps {
    /// The paper model, eq. (3), without a load ramp: `Kc`'s `c/Δ` and `√Δ` (a ramp adds
    /// `FL'/M`).
    pub const PAPER: Self = Self {
        divisions: 1,
        square_roots: 1,
    };
    /// The two-chamber model as the built-in scenarios configure it (second-order valve, laminar
    /// orifices, pressure floor, Stribeck friction; a first-order valve adds `/τ`), without the
    /// conditional `(p − s)/βe` of a chamber in the floor's band or cavitating: the orifices
    /// `da/√ra`, `db/√rb` (2 divisions, 4 roots), `βe/V` (2), the floor band's blend in both
    /// chambers (2), `v/vs` and `v/v_eps` (2), `F/M` (1).
    pub const TWO_CHAMBER: Self = Self {
        divisions: 9,
        square_roots: 4,
    };

    /// The floor (s) of `rhs` right-hand sides per lane, at `division_s` and `square_root_s`
    /// per operation.
    pub fn floor_s(self, rhs: f64, division_s: f64, square_root_s: f64) -> f64 {
        rhs * (f64::from(self.divisions) * division_s
            + f64::from(self.square_roots) * square_root_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_compute_what_they_say() {
        // x ← (x + 1)/d from 3, and x ← √(x + d) from 3: one round by hand.
        let d1 = 1.0 + 1e-3;
        assert_eq!(divisions(1)[1], 4.0 / d1);
        assert_eq!(square_roots(1)[1], (3.0 + d1).sqrt());
        // √(x + d) converges to the root of x² = x + d, (1 + √(1 + 4d))/2.
        let fixed = (1.0 + (1.0 + 4.0 * d1).sqrt()) / 2.0;
        assert!((square_roots(200)[1] - fixed).abs() < 1e-12);
    }

    #[test]
    fn floor_counts_every_operation() {
        let f = DividerOps::TWO_CHAMBER.floor_s(4.0, 1.0, 10.0);
        assert_eq!(f, 4.0 * (9.0 + 40.0));
    }
}
