//! The constants ρ1..ρ4 of Theorem 1 (eq. (10)) and q, g, p of eq. (14).

use crate::error::{non_negative, positive, StabilityError};

/// Direction of motion; the paper's model (3) has one parameter set per sign of `u = xv`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Direction {
    /// `xv > 0`: oil into the cap side, area `A1`.
    Extension,
    /// `xv < 0`: oil into the rod side, the derived retraction coefficients (area `A2`).
    Retraction,
}

impl Direction {
    /// Both directions, extension first.
    pub const BOTH: [Direction; 2] = [Direction::Extension, Direction::Retraction];

    /// `+1` for extension, `−1` for retraction.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Extension => 1.0,
            Direction::Retraction => -1.0,
        }
    }
}

impl core::fmt::Display for Direction {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Direction::Extension => "extension (u > 0)",
            Direction::Retraction => "retraction (u < 0)",
        })
    }
}

/// Moving-load parameters of eq. (2): `A·pL = M y'' + B y' + K y + FL`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mechanics {
    /// Moving mass `M` (kg).
    pub mass_kg: f64,
    /// Viscous damping `B` (N·s/m).
    pub damping_n_s_per_m: f64,
    /// Load stiffness `K` (N/m).
    pub stiffness_n_per_m: f64,
}

/// Valve/cylinder coefficients of model (3) at one operating point and direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointCoefficients {
    /// Flow gain `Kq` (m³/s per m of spool, i.e. m²/s).
    pub kq_m2_per_s: f64,
    /// Flow–pressure coefficient `Kc` (m³/(s·Pa)); `∝ |xv|` in eq. (2), so 0 at a closed valve.
    pub kc_m3_per_s_pa: f64,
    /// `γ = βe/(M·Vt)` (Pa/(kg·m³) = 1/(m⁴·s²)).
    pub gamma: f64,
    /// Effective piston area `A` (m²): `A1` for extension, `A2` for retraction.
    pub area_m2: f64,
}

/// The gains of the VSCPID law (8) and of the sliding surface (5).
///
/// `u` is in *control units* (`spool_m_per_unit` metres of spool per unit, see
/// [`Rhos::new`]): `kp` is in units/m, `kd` in units/(m/s), `h` in units; `lambda1` is in 1/s²
/// and `lambda2` in 1/s (`s = λ1 e1 + λ2 e2 + e3` is in m/s²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gains {
    /// Proportional gain `Kp` (units/m).
    pub kp: f64,
    /// Derivative gain `Kd` (units/(m/s)).
    pub kd: f64,
    /// Surface coefficient `λ1` (1/s²).
    pub lambda1: f64,
    /// Surface coefficient `λ2` (1/s).
    pub lambda2: f64,
    /// Switching gain `h` (units).
    pub h: f64,
}

impl Gains {
    /// The paper's gains, eq. (24)–(25): `Kp = 1000, Kd = 80, λ1 = 200, λ2 = 1, h = 2`.
    pub fn paper() -> Self {
        Self {
            kp: 1000.0,
            kd: 80.0,
            lambda1: 200.0,
            lambda2: 1.0,
            h: 2.0,
        }
    }

    /// Checks that every gain is finite and `> 0` (Theorem 1 assumes `Kp, Kd, h, λ1, λ2 > 0`).
    ///
    /// # Errors
    /// [`StabilityError::InvalidInput`] naming the first offending gain.
    pub fn validate(&self) -> Result<(), StabilityError> {
        positive("gains.kp", self.kp)?;
        positive("gains.kd", self.kd)?;
        positive("gains.lambda1", self.lambda1)?;
        positive("gains.lambda2", self.lambda2)?;
        positive("gains.h", self.h)?;
        Ok(())
    }
}

/// `ρ1..ρ4` of Theorem 1 at one operating point, so that model (3) reads
/// `x3' = −ρ1 x1 − ρ2 x2 − ρ3 x3 + ρ4 u + d + f`.
///
/// The seed prints `ρ4 = γ A1 Kp`; `ρ4` is the input gain of (3), `γ A1 Kq`, and `Kp` (a
/// controller gain) cannot appear there, so this is read as `Kq`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rhos {
    /// `ρ1 = γ Kc K` (1/s³).
    pub rho1: f64,
    /// `ρ2 = γ Kc B + γ A² + K/M` (1/s²).
    pub rho2: f64,
    /// `ρ3 = γ Kc M + B/M` (1/s).
    pub rho3: f64,
    /// `ρ4 = γ A Kq · spool_m_per_unit` ((m/s³) per control unit).
    pub rho4: f64,
}

impl Rhos {
    /// Evaluates eq. (10)'s constants. `spool_m_per_unit` scales `ρ4` to the controller's unit
    /// of `u` (1.0 for metres, 1e-3 for millimetres of spool).
    ///
    /// # Errors
    /// [`StabilityError::InvalidInput`] if a coefficient is negative or not finite, or if the
    /// mass, area, `γ`, `Kq` or `spool_m_per_unit` is not `> 0`.
    pub fn new(
        c: &PointCoefficients,
        m: &Mechanics,
        spool_m_per_unit: f64,
    ) -> Result<Self, StabilityError> {
        let mass = positive("mechanics.mass_kg", m.mass_kg)?;
        let b = non_negative("mechanics.damping_n_s_per_m", m.damping_n_s_per_m)?;
        let k = non_negative("mechanics.stiffness_n_per_m", m.stiffness_n_per_m)?;
        let gamma = positive("coefficients.gamma", c.gamma)?;
        let area = positive("coefficients.area_m2", c.area_m2)?;
        let kq = positive("coefficients.kq_m2_per_s", c.kq_m2_per_s)?;
        let kc = non_negative("coefficients.kc_m3_per_s_pa", c.kc_m3_per_s_pa)?;
        let scale = positive("spool_m_per_unit", spool_m_per_unit)?;
        Ok(Self {
            rho1: gamma * kc * k,
            rho2: gamma * kc * b + gamma * area * area + k / mass,
            rho3: gamma * kc * mass + b / mass,
            rho4: gamma * area * kq * scale,
        })
    }
}

/// `q, g, p` of eq. (14) and the shorthands of the closed-loop error equation (18).
///
/// With `a = ρ1 + ρ4 Kp`, `b = ρ2 + ρ4 Kd − λ1`, `c = ρ3 − λ2`:
/// `q = λ1 b + λ2 a`, `g = λ2 c + b`, `p = λ1 c + a`, and `Φ = [[q, p], [−p, g]]`.
///
/// Φ is not symmetric: its symmetric part is `diag(q, g)`, so `[e1 e2] Φ [e1 e2]ᵀ = q e1² + g e2²`
/// and "Φ positive definite" means exactly `q > 0` and `g > 0` (which (10) implies). `p` drops
/// out of `V` entirely — but not out of the paper's derivative (17); see [`vdot_exact`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Qgp {
    /// `q` of eq. (14) (1/s⁴).
    pub q: f64,
    /// `g` of eq. (14) (1/s²).
    pub g: f64,
    /// `p` of eq. (14) (1/s³).
    pub p: f64,
    /// `a = ρ1 + ρ4 Kp`, the closed-loop position coefficient of (18) (1/s³).
    pub a: f64,
    /// `b = ρ2 + ρ4 Kd − λ1` (1/s²); `> 0` is the first condition of (10).
    pub b: f64,
    /// `c = ρ3 − λ2` (1/s); `> 0` is the second condition of (10).
    pub c: f64,
}

impl Qgp {
    /// Evaluates eq. (14).
    pub fn new(r: &Rhos, gains: &Gains) -> Self {
        let a = r.rho1 + r.rho4 * gains.kp;
        let b = r.rho2 + r.rho4 * gains.kd - gains.lambda1;
        let c = r.rho3 - gains.lambda2;
        Self {
            q: gains.lambda1 * b + gains.lambda2 * a,
            g: gains.lambda2 * c + b,
            p: gains.lambda1 * c + a,
            a,
            b,
            c,
        }
    }

    /// Whether `Φ` is positive definite (`xᵀΦx > 0` for `x ≠ 0`), i.e. `q > 0` and `g > 0`.
    pub fn phi_positive_definite(&self) -> bool {
        self.q > 0.0 && self.g > 0.0
    }

    /// The Lyapunov function (16) for one axis: `V = ½ (s² + q e1² + g e2²)`.
    pub fn lyapunov(&self, s: f64, e1: f64, e2: f64) -> f64 {
        0.5 * (s * s + self.q * e1 * e1 + self.g * e2 * e2)
    }
}

/// The sliding variable (5): `s = λ1 e1 + λ2 e2 + e3`.
pub fn sliding_variable(gains: &Gains, e: [f64; 3]) -> f64 {
    gains.lambda1 * e[0] + gains.lambda2 * e[1] + e[2]
}

/// The exact `dV/dt` of `V = ½(s² + q e1² + g e2²)` along the frozen-coefficient closed loop
/// (3) + (8), at errors `e = (e1, e2, e3)` with `s ≠ 0`:
///
/// `V' = s (w − ρ4 h sign s) − λ1 a e1² − λ2 b e2² − c e3² − p e1 e3`,
///
/// where `w = −x3d' − ρ1 x1d − ρ2 x2d − ρ3 x3d + d + f` is the reference/disturbance drift of
/// (18). The paper's (17) instead evaluates `[E Ė] Φ [Ė; Ë]`, which is the derivative of the
/// quadratic form only for a *symmetric* Φ; it carries the extra term `p (e1 e3 − e2²)`, which
/// cancels `−p e1 e3` and yields the `−(λ2 b + p) e2²` of (22) (see [`vdot_paper`]). The
/// `(e1, e3)` block `[[λ1 a, p/2], [p/2, c]]` of the exact quadratic part has determinant
/// `λ1 a c − p²/4 = −(λ1 c − a)²/4 ≤ 0`: it is indefinite unless `a = λ1 c`.
pub fn vdot_exact(r: &Rhos, gains: &Gains, e: [f64; 3], w: f64) -> f64 {
    let k = Qgp::new(r, gains);
    let s = sliding_variable(gains, e);
    s * (w - r.rho4 * gains.h * sign(s))
        - gains.lambda1 * k.a * e[0] * e[0]
        - gains.lambda2 * k.b * e[1] * e[1]
        - k.c * e[2] * e[2]
        - k.p * e[0] * e[2]
}

/// The paper's expression for `V'` before bounding (the last lines of its proof, leading to
/// (22)): `s (w − ρ4 h sign s) − λ1 a e1² − (λ2 b + p) e2² − c e3²`. It equals
/// [`vdot_exact`] `+ p (e1 e3 − e2²)`, which is not zero in general.
pub fn vdot_paper(r: &Rhos, gains: &Gains, e: [f64; 3], w: f64) -> f64 {
    let k = Qgp::new(r, gains);
    let s = sliding_variable(gains, e);
    s * (w - r.rho4 * gains.h * sign(s))
        - gains.lambda1 * k.a * e[0] * e[0]
        - (gains.lambda2 * k.b + k.p) * e[1] * e[1]
        - k.c * e[2] * e[2]
}

/// `sign` with `sign(0) = 0`, as used for `sign(s)` in (8).
pub fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}
