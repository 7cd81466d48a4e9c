//! Theorem 1's conditions (10) at the worst case over an operating envelope.

use core::fmt;

use crate::alphas::Alphas;
use crate::envelope::{Envelope, PlantCoefficientModel};
use crate::error::{non_negative, positive, StabilityError};
use vscpid_control::{Direction, Mechanics, Rho, VsGains};

use crate::rho::{rho_at, validate_gains, Qgp};

/// Everything Theorem 1 needs besides the plant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityInputs {
    /// The VSCPID gains (8) and surface coefficients (5).
    pub gains: VsGains<f64>,
    /// Metres of spool per unit of `u` (1.0: `u` in m; 1e-3: `u` in mm).
    pub spool_m_per_unit: f64,
    /// The operating envelope.
    pub envelope: Envelope,
    /// The bounds of Assumption A.
    pub bounds: Alphas,
}

/// An operating point of the envelope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Load pressure `pL` (Pa).
    pub load_pressure_pa: f64,
    /// Signed spool displacement `xv` (m).
    pub spool_m: f64,
}

/// One condition of (10), written as `lhs < rhs`, at its worst point of the envelope.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConditionResult {
    /// Its name, e.g. `C1: λ1 < ρ2 + ρ4·Kd`.
    pub name: &'static str,
    /// Left-hand side at the worst point.
    pub lhs: f64,
    /// Right-hand side at the worst point.
    pub rhs: f64,
    /// `rhs − lhs` (same unit as both sides); `> 0` when the condition holds.
    pub margin: f64,
    /// `margin / |rhs|` (dimensionless; `−∞`/`+∞`/NaN-free: 0 when `rhs = 0` and `lhs = 0`).
    pub relative_margin: f64,
    /// Whether `lhs < rhs` at every grid point.
    pub holds: bool,
    /// The grid point with the smallest relative margin.
    pub worst_point: OperatingPoint,
}

/// Names of the three conditions.
pub const CONDITION_NAMES: [&str; 3] = [
    "C1: λ1 < ρ2 + ρ4·Kd",
    "C2: λ2 < ρ3",
    "C3: ρ1α1+ρ2α2+ρ3α3+α4+α5 < ρ4·h",
];

/// The result for one direction of motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionReport {
    /// The direction.
    pub direction: Direction,
    /// C1, C2, C3, each at its own worst point.
    pub conditions: [ConditionResult; 3],
    /// The worst point of C3 (the largest required `h`).
    pub worst_point: OperatingPoint,
    /// The smallest `h` (control units) satisfying C3 everywhere:
    /// `max over the grid of (ρ1α1+ρ2α2+ρ3α3+α4+α5)/ρ4`.
    pub h_min: f64,
    /// `ρ1..ρ4` at [`Self::worst_point`].
    pub rhos: Rho<f64>,
    /// `q, g, p` at [`Self::worst_point`].
    pub qgp: Qgp,
    /// Smallest `q` over the grid.
    pub q_min: f64,
    /// Smallest `g` over the grid.
    pub g_min: f64,
}

impl DirectionReport {
    /// Whether all three conditions hold over the envelope.
    pub fn holds(&self) -> bool {
        self.conditions.iter().all(|c| c.holds)
    }
}

/// Theorem 1 evaluated over the envelope for both directions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityReport {
    /// `u > 0`.
    pub extension: DirectionReport,
    /// `u < 0`.
    pub retraction: DirectionReport,
}

impl StabilityReport {
    /// Whether every condition holds in both directions.
    pub fn holds(&self) -> bool {
        self.extension.holds() && self.retraction.holds()
    }

    /// The report of `direction`.
    pub fn direction(&self, direction: Direction) -> &DirectionReport {
        match direction {
            Direction::Extension => &self.extension,
            Direction::Retraction => &self.retraction,
        }
    }
}

/// Sides `(lhs, rhs)` of C1, C2, C3 at one point.
fn sides(r: &Rho<f64>, gains: &VsGains<f64>, al: &Alphas) -> [(f64, f64); 3] {
    [
        (gains.lambda1, r.rho2 + r.rho4 * gains.kd),
        (gains.lambda2, r.rho3),
        (
            r.rho1 * al.a1_m
                + r.rho2 * al.a2_m_per_s
                + r.rho3 * al.a3_m_per_s2
                + al.a4_m_per_s3
                + al.a5_m_per_s3,
            r.rho4 * gains.h,
        ),
    ]
}

fn relative(lhs: f64, rhs: f64) -> f64 {
    let m = rhs - lhs;
    if rhs != 0.0 {
        m / rhs.abs()
    } else if m == 0.0 {
        0.0
    } else {
        m.signum() * f64::INFINITY
    }
}

fn validate_alphas(a: &Alphas) -> Result<(), StabilityError> {
    non_negative("bounds.a1_m", a.a1_m)?;
    non_negative("bounds.a2_m_per_s", a.a2_m_per_s)?;
    non_negative("bounds.a3_m_per_s2", a.a3_m_per_s2)?;
    non_negative("bounds.a4_m_per_s3", a.a4_m_per_s3)?;
    non_negative("bounds.a5_m_per_s3", a.a5_m_per_s3)?;
    Ok(())
}

/// Evaluates the three conditions of (10) at every grid point of the envelope, for both
/// directions, and reports each at its worst point (smallest relative margin).
///
/// ```
/// use vscpid_plant::{PaperModel, PaperParams, PaperParamsSpec};
/// use vscpid_stability::{evaluate, Alphas, Direction, Envelope, StabilityInputs, VsGains};
/// // The paper's plant (23) and gains (24)–(25), u in mm of spool (1e-3 m per unit).
/// let model = PaperModel::new(PaperParams::try_new(PaperParamsSpec::paper_eq23())?);
/// let envelope = Envelope {
///     load_pressure_min_pa: -3.5e6,
///     load_pressure_max_pa: 3.5e6,
///     spool_max_m: 1e-3,
///     load_pressure_points: 5,
///     spool_points: 5,
/// };
/// // Assumption A (9) for x1d = 0.05 sin(2πt) m, no disturbance bound.
/// let bounds = Alphas::sinusoid(0.05, 2.0 * std::f64::consts::PI, 0.0, 0.0)?;
/// let inputs = StabilityInputs { gains: VsGains::paper(), spool_m_per_unit: 1e-3, envelope, bounds };
/// let report = evaluate(&model, &inputs)?;
/// let ext = report.direction(Direction::Extension);
/// // C3 of (10), ρ4 h > ρ1α1 + ρ2α2 + ρ3α3 + α4 + α5 everywhere, holds exactly when h > h_min.
/// assert_eq!(ext.conditions[2].holds, inputs.gains.h > ext.h_min);
/// assert!(ext.h_min > 0.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`StabilityError::InvalidInput`] for invalid gains, scale, envelope or bounds;
/// [`StabilityError::Coefficients`] from the model.
pub fn evaluate<Mdl: PlantCoefficientModel + ?Sized>(
    model: &Mdl,
    inputs: &StabilityInputs,
) -> Result<StabilityReport, StabilityError> {
    validate_gains(&inputs.gains)?;
    positive("spool_m_per_unit", inputs.spool_m_per_unit)?;
    inputs.envelope.validate()?;
    validate_alphas(&inputs.bounds)?;
    let mech = model.mechanics();
    let mut out = [None, None];
    for (slot, direction) in out.iter_mut().zip(Direction::BOTH) {
        *slot = Some(evaluate_direction(model, &mech, inputs, direction)?);
    }
    let [Some(extension), Some(retraction)] = out else {
        unreachable!("both directions evaluated")
    };
    Ok(StabilityReport {
        extension,
        retraction,
    })
}

fn evaluate_direction<Mdl: PlantCoefficientModel + ?Sized>(
    model: &Mdl,
    mech: &Mechanics<f64>,
    inputs: &StabilityInputs,
    direction: Direction,
) -> Result<DirectionReport, StabilityError> {
    let gains = &inputs.gains;
    let mut worst: [Option<(f64, f64, f64, OperatingPoint)>; 3] = [None; 3];
    let mut all_hold = [true; 3];
    let mut h_min = f64::NEG_INFINITY;
    let mut h_point = None;
    let mut q_min = f64::INFINITY;
    let mut g_min = f64::INFINITY;
    for (pl, xv) in inputs.envelope.grid(direction) {
        let point = OperatingPoint {
            load_pressure_pa: pl,
            spool_m: xv,
        };
        let c = model.point_coefficients(direction, pl, xv)?;
        let r = rho_at(&c, mech, inputs.spool_m_per_unit).map_err(|e| {
            StabilityError::Coefficients {
                load_pressure_pa: pl,
                spool_m: xv,
                reason: e.to_string(),
            }
        })?;
        let k = Qgp::new(&r, gains);
        q_min = q_min.min(k.q);
        g_min = g_min.min(k.g);
        for (i, (lhs, rhs)) in sides(&r, gains, &inputs.bounds).into_iter().enumerate() {
            all_hold[i] &= lhs < rhs;
            let rel = relative(lhs, rhs);
            if worst[i].is_none_or(|(_, _, w, _)| rel < w) {
                worst[i] = Some((lhs, rhs, rel, point));
            }
            if i == 2 {
                let need = lhs / r.rho4;
                if need > h_min {
                    h_min = need;
                    h_point = Some((point, r, k));
                }
            }
        }
    }
    let (worst_point, rhos, qgp) = h_point.ok_or(StabilityError::InvalidInput {
        field: "envelope",
        value: 0.0,
        allowed: "a non-empty grid",
    })?;
    let mut conditions = [ConditionResult {
        name: "",
        lhs: 0.0,
        rhs: 0.0,
        margin: 0.0,
        relative_margin: 0.0,
        holds: false,
        worst_point,
    }; 3];
    for i in 0..3 {
        let (lhs, rhs, rel, point) = worst[i].ok_or(StabilityError::InvalidInput {
            field: "envelope",
            value: 0.0,
            allowed: "a non-empty grid",
        })?;
        conditions[i] = ConditionResult {
            name: CONDITION_NAMES[i],
            lhs,
            rhs,
            margin: rhs - lhs,
            relative_margin: rel,
            holds: all_hold[i],
            worst_point: point,
        };
    }
    Ok(DirectionReport {
        direction,
        conditions,
        worst_point,
        h_min,
        rhos,
        qgp,
        q_min,
        g_min,
    })
}

impl fmt::Display for DirectionReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {}",
            self.direction,
            if self.holds() { "HOLDS" } else { "VIOLATED" }
        )?;
        writeln!(
            f,
            "  {:<34} {:>12} {:>12} {:>12} {:>9}  {:<5} {:>12} {:>12}",
            "condition", "lhs", "rhs", "margin", "rel", "ok", "pL (Pa)", "xv (m)"
        )?;
        for c in &self.conditions {
            writeln!(
                f,
                "  {:<34} {:>12.4e} {:>12.4e} {:>12.4e} {:>9.3} {:<5} {:>12.4e} {:>12.4e}",
                c.name,
                c.lhs,
                c.rhs,
                c.margin,
                c.relative_margin,
                if c.holds { "yes" } else { "NO" },
                c.worst_point.load_pressure_pa,
                c.worst_point.spool_m
            )?;
        }
        let r = &self.rhos;
        let k = &self.qgp;
        writeln!(
            f,
            "  h_min = {:.4e} (control units) at pL = {:.4e} Pa, xv = {:.4e} m",
            self.h_min, self.worst_point.load_pressure_pa, self.worst_point.spool_m
        )?;
        writeln!(
            f,
            "  there: ρ1 = {:.4e}, ρ2 = {:.4e}, ρ3 = {:.4e}, ρ4 = {:.4e}; q = {:.4e}, g = {:.4e}, p = {:.4e}",
            r.rho1, r.rho2, r.rho3, r.rho4, k.q, k.g, k.p
        )?;
        write!(
            f,
            "  Φ positive definite over the grid (q_min > 0, g_min > 0): {} (q_min = {:.4e}, g_min = {:.4e})",
            self.q_min > 0.0 && self.g_min > 0.0,
            self.q_min,
            self.g_min
        )
    }
}

impl fmt::Display for StabilityReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Theorem 1, conditions (10), worst case over the envelope"
        )?;
        writeln!(f, "{}", self.extension)?;
        write!(f, "{}", self.retraction)
    }
}
