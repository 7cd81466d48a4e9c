//! The operating envelope (a grid over load pressure and spool opening) and the plant that
//! gives model (3)'s coefficients at each of its points.

use crate::error::{non_negative, StabilityError};
use vscpid_control::{Direction, Mechanics, PointCoefficients};

/// The most grid points per envelope axis `validate` accepts (10⁸ evaluations at most).
pub const MAX_GRID_POINTS: usize = 10_000;

/// A plant that can give the linearised coefficients of model (3) at an operating point.
pub trait PlantCoefficientModel {
    /// Mass, damping and stiffness of the load.
    fn mechanics(&self) -> Mechanics<f64>;
    /// `Kq, Kc, γ, A` for `direction` at load pressure `load_pressure_pa` (Pa) and signed spool
    /// displacement `spool_m` (m; `≥ 0` for extension, `≤ 0` for retraction, `±0` at a closed
    /// valve).
    ///
    /// # Errors
    /// [`StabilityError::Coefficients`] if the point is outside the model's domain.
    fn point_coefficients(
        &self,
        direction: Direction,
        load_pressure_pa: f64,
        spool_m: f64,
    ) -> Result<PointCoefficients<f64>, StabilityError>;
}

/// The operating envelope: a rectangular grid over load pressure and spool opening.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Envelope {
    /// Smallest load pressure `pL` (Pa) (may be negative: an assisting load).
    pub load_pressure_min_pa: f64,
    /// Largest load pressure `pL` (Pa) (must stay below the supply pressure).
    pub load_pressure_max_pa: f64,
    /// Largest spool opening `|xv|` (m); the grid runs over `[0, spool_max_m]`.
    pub spool_max_m: f64,
    /// Grid points over `pL` (`≥ 1`; 1 only when min = max).
    pub load_pressure_points: usize,
    /// Grid points over `|xv|` (`≥ 2`, so that both 0 and the maximum are included).
    pub spool_points: usize,
}

impl Envelope {
    /// Checks the ranges and the grid sizes.
    ///
    /// # Errors
    /// [`StabilityError::InvalidInput`] naming the offending field.
    pub fn validate(&self) -> Result<(), StabilityError> {
        let lo = self.load_pressure_min_pa;
        let hi = self.load_pressure_max_pa;
        if !(lo.is_finite() && hi.is_finite() && hi >= lo) {
            return Err(StabilityError::InvalidInput {
                field: "envelope.load_pressure_max_pa",
                value: hi,
                allowed: "finite, >= load_pressure_min_pa",
            });
        }
        non_negative("envelope.spool_max_m", self.spool_max_m)?;
        let need = if hi > lo { 2 } else { 1 };
        if self.load_pressure_points < need || self.load_pressure_points > MAX_GRID_POINTS {
            return Err(StabilityError::InvalidInput {
                field: "envelope.load_pressure_points",
                value: self.load_pressure_points as f64,
                allowed: "in [2, 10000] (>= 1 when min = max)",
            });
        }
        if !(2..=MAX_GRID_POINTS).contains(&self.spool_points) {
            return Err(StabilityError::InvalidInput {
                field: "envelope.spool_points",
                value: self.spool_points as f64,
                allowed: "in [2, 10000]",
            });
        }
        Ok(())
    }

    /// The grid points `(pL, xv)` for `direction` (`xv` carries the direction's sign; the closed
    /// valve is `+0.0` or `−0.0`).
    pub fn grid(&self, direction: Direction) -> impl Iterator<Item = (f64, f64)> + '_ {
        let np = self.load_pressure_points;
        let nx = self.spool_points;
        (0..np).flat_map(move |i| {
            let pl = if np == 1 {
                self.load_pressure_min_pa
            } else {
                self.load_pressure_min_pa
                    + (i as f64) * (self.load_pressure_max_pa - self.load_pressure_min_pa)
                        / ((np - 1) as f64)
            };
            (0..nx).map(move |j| {
                let xv = (j as f64) * self.spool_max_m / ((nx - 1) as f64);
                (pl, direction.sign::<f64>() * xv)
            })
        })
    }
}
