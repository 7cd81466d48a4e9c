//! The paper's third-order model, eq. (1)–(4), for both motion directions.
//!
//! States `x = [y, y', y'']` (the paper's `x1, x2, x3`), input `u = xv`. The extension branch
//! (`xv >= 0`) is eq. (2)–(3) verbatim; the retraction branch (`xv < 0`) is derived from eq. (1)
//! the same way (derivation in `docs/model.md`). Both branches share one form,
//!
//! `x3' = -γ Kc K x1 - (γ Kc B + γ A² + K/M) x2 - (γ Kc M + B/M) x3 + γ A Kq u - γ Kc FL - FL'/M`,
//!
//! with `(A, Kq, Kc, Vt)` of the active direction ([`DirectionCoefficients`]).

use crate::error::{non_negative, positive, unit_interval, ParamError};
#[cfg(not(feature = "std"))]
use crate::math::FloatExt;
use crate::plant::{Plant, PlantInput, PlantOutputs};
use crate::scaling::ParameterScaling;
pub use vscpid_control::Direction;
use vscpid_control::{Mechanics, PointCoefficients, Rho};

/// The floor of the valve pressure margin `ps_eff - pL`, as a fraction of `ps_eff` (domain guard).
///
/// The square roots of eq. (2) are undefined for `pL >= ps`; the margin is clamped at 1 % of the
/// effective supply pressure, so `Kq` stays small but positive and `Kc` finite: the model never
/// returns NaN, and the valve can still (weakly) move a load it could not hold in reality.
pub const PRESSURE_MARGIN_FLOOR_FRACTION: f64 = 0.01;

/// Parameters of the paper's model, eq. (23). SI units, unit in each name.
///
/// Only usable through [`PaperParams::try_new`]. With the `serde` feature, a scenario file may
/// set any subset of fields; the others keep the paper's values (`Default`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct PaperParamsSpec {
    /// Supply pressure `ps` (Pa); eq. (23): 7 MPa.
    pub supply_pressure_pa: f64,
    /// Return pressure `p0` (Pa); the paper takes 0.
    pub return_pressure_pa: f64,
    /// Cap-side (non-rod) piston area `A1` (m²); eq. (23): 1.96e-3.
    pub cap_area_m2: f64,
    /// Rod-side (annulus) area `A2` (m²); eq. (23): 1.47e-3.
    pub rod_side_area_m2: f64,
    /// Cap-side chamber volume `V1` (m³); eq. (23): 2e-4.
    pub cap_volume_m3: f64,
    /// Rod-side chamber volume `V2` (m³); eq. (23): 1.5e-4. Used by the retraction branch only.
    pub rod_side_volume_m3: f64,
    /// Effective bulk modulus `βe` (Pa); eq. (23): 1.4e9.
    pub bulk_modulus_pa: f64,
    /// Moving mass `M` (kg); eq. (23): 100.
    pub mass_kg: f64,
    /// Viscous damping `B` (N·s/m); eq. (23): 340.
    pub viscous_damping_n_s_per_m: f64,
    /// Load stiffness `K` (N/m); eq. (23): 1000.
    pub stiffness_n_per_m: f64,
    /// Valve discharge coefficient `Cd` (-); eq. (23): 0.62.
    pub discharge_coefficient: f64,
    /// Valve area gradient `w` (m of port width); eq. (23): 0.008.
    pub area_gradient_m: f64,
    /// Oil density `ρ` (kg/m³); eq. (23): 870.
    pub oil_density_kg_per_m3: f64,
    /// The largest `|y|` (m, from `y = 0`) at which the model still describes a cylinder; a run
    /// that goes further has diverged. Not used by eq. (1)–(4), which have no stroke; read by the
    /// simulator's run classification. Default 0.1 m: eq. (23)'s `V1/A1 = V2/A2 = 0.102 m` is
    /// the oil column of each chamber at `y = 0`, so beyond about 0.1 m one chamber would be
    /// empty (see `docs/model.md`).
    pub divergence_bound_m: f64,
}

impl Default for PaperParamsSpec {
    fn default() -> Self {
        Self::paper_eq23()
    }
}

impl PaperParamsSpec {
    /// The paper's simulation parameters, eq. (23), with `p0 = 0`.
    pub fn paper_eq23() -> Self {
        Self {
            supply_pressure_pa: 7.0e6,
            return_pressure_pa: 0.0,
            cap_area_m2: 1.96e-3,
            rod_side_area_m2: 1.47e-3,
            cap_volume_m3: 2.0e-4,
            rod_side_volume_m3: 1.5e-4,
            bulk_modulus_pa: 1.4e9,
            mass_kg: 100.0,
            viscous_damping_n_s_per_m: 340.0,
            stiffness_n_per_m: 1000.0,
            discharge_coefficient: 0.62,
            area_gradient_m: 0.008,
            oil_density_kg_per_m3: 870.0,
            divergence_bound_m: 0.1,
        }
    }

    /// This spec with the factors of `s` applied (`leakage` and `coulomb_friction` do not apply
    /// to this model and are ignored). Re-validate the result with [`PaperParams::try_new`].
    #[must_use]
    pub fn scaled(&self, s: &ParameterScaling) -> Self {
        Self {
            supply_pressure_pa: self.supply_pressure_pa * s.supply_pressure,
            bulk_modulus_pa: self.bulk_modulus_pa * s.bulk_modulus,
            mass_kg: self.mass_kg * s.mass,
            viscous_damping_n_s_per_m: self.viscous_damping_n_s_per_m * s.viscous_damping,
            stiffness_n_per_m: self.stiffness_n_per_m * s.stiffness,
            ..*self
        }
    }
}

/// Validated parameters of the paper's model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperParams {
    spec: PaperParamsSpec,
}

impl PaperParams {
    /// Validates `spec`: pressures, areas, volumes, `βe`, `M`, `w`, `ρ` positive (`p0`, `B`,
    /// `K` non-negative), `Cd` in `(0, 1]`, `A2 <= A1` (`n = 1` is the symmetric double-rod
    /// case), and `p0 < n ps` so that both directions have a positive effective supply
    /// pressure (`ps - n p0` extending, `ps - p0/n` retracting).
    pub fn try_new(spec: PaperParamsSpec) -> Result<Self, ParamError> {
        let ps = positive("supply_pressure_pa", spec.supply_pressure_pa)?;
        let p0 = non_negative("return_pressure_pa", spec.return_pressure_pa)?;
        let a1 = positive("cap_area_m2", spec.cap_area_m2)?;
        let a2 = positive("rod_side_area_m2", spec.rod_side_area_m2)?;
        positive("cap_volume_m3", spec.cap_volume_m3)?;
        positive("rod_side_volume_m3", spec.rod_side_volume_m3)?;
        positive("bulk_modulus_pa", spec.bulk_modulus_pa)?;
        positive("mass_kg", spec.mass_kg)?;
        non_negative("viscous_damping_n_s_per_m", spec.viscous_damping_n_s_per_m)?;
        non_negative("stiffness_n_per_m", spec.stiffness_n_per_m)?;
        unit_interval("discharge_coefficient", spec.discharge_coefficient)?;
        positive("area_gradient_m", spec.area_gradient_m)?;
        positive("oil_density_kg_per_m3", spec.oil_density_kg_per_m3)?;
        positive("divergence_bound_m", spec.divergence_bound_m)?;
        if a2 > a1 {
            return Err(ParamError::Inconsistent {
                field: "rod_side_area_m2",
                value: a2,
                reason: format!(
                    "the annulus area must not exceed cap_area_m2 = {a1} (allowed: \
                     0 < rod_side_area_m2 <= cap_area_m2)"
                ),
            });
        }
        let n = a2 / a1;
        if p0 >= n * ps {
            return Err(ParamError::Inconsistent {
                field: "return_pressure_pa",
                value: p0,
                reason: format!(
                    "retraction needs supply_pressure_pa - return_pressure_pa / n > 0 with \
                     n = A2/A1 = {n}, ps = {ps} (allowed: 0 <= return_pressure_pa < n * ps = {})",
                    n * ps
                ),
            });
        }
        Ok(Self { spec })
    }

    /// The validated spec.
    pub fn spec(&self) -> &PaperParamsSpec {
        &self.spec
    }

    /// Area ratio `n = A2/A1` of eq. (1), in `(0, 1]`.
    pub fn area_ratio(&self) -> f64 {
        self.spec.rod_side_area_m2 / self.spec.cap_area_m2
    }

    /// Effective supply pressure of a direction (Pa): `ps - n p0` extending, `ps - p0/n`
    /// retracting; both equal `ps` for the paper's `p0 = 0`.
    pub fn effective_supply_pa(&self, direction: Direction) -> f64 {
        let s = &self.spec;
        let n = self.area_ratio();
        match direction {
            Direction::Extension => s.supply_pressure_pa - n * s.return_pressure_pa,
            Direction::Retraction => s.supply_pressure_pa - s.return_pressure_pa / n,
        }
    }
}

/// The direction-dependent coefficients of eq. (2)–(3) at one `(pL, xv)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionCoefficients {
    /// Which branch these belong to.
    pub direction: Direction,
    /// Flow gain `Kq` (m²/s): `QL = Kq |xv| - Kc pL` in the active direction.
    pub kq: f64,
    /// Flow-pressure coefficient `Kc` (m³/(s·Pa)), `>= 0`, zero at `xv = 0`.
    pub kc: f64,
    /// Equivalent volume `Vt` (m³): `V1/(1+n³)` extending, `n³ V2/(1+n³)` retracting.
    pub effective_volume_m3: f64,
    /// `γ = βe/(M Vt)` (1/(kg·m³)·Pa, i.e. N/(kg·m⁵)).
    pub gamma: f64,
    /// Driving area `A` (m²): `A1` extending, `A2` retracting.
    pub area_m2: f64,
}

/// The paper's third-order model, eq. (1)–(4). States `[y, y', y'']`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperModel {
    params: PaperParams,
    /// State-independent constants of each branch, computed once (see [`BranchConstants`]).
    pub(crate) branches: [BranchConstants; 2],
    /// `K/M` (1/s²).
    pub(crate) k_over_m: f64,
    /// `B/M` (1/s).
    pub(crate) b_over_m: f64,
    /// `n = A2/A1` ([`PaperParams::area_ratio`], computed once: the outputs use it per sample).
    pub(crate) area_ratio: f64,
}

/// The state-independent factors of [`PaperModel::coefficients`] for one direction, computed
/// once by [`PaperModel::new`], so that [`Plant::derivatives`] does 2 divisions (one of them
/// `FL'/M`) and 1 square root per call instead of about 9 and 2 (the derivative is most of a
/// paper-model simulation's time).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BranchConstants {
    /// Effective supply pressure of the direction (Pa).
    pub(crate) ps_eff: f64,
    /// `PRESSURE_MARGIN_FLOOR_FRACTION * ps_eff` (Pa).
    pub(crate) floor: f64,
    /// `Cd w sqrt(2 gain/(ρ(1+n³)))`: `Kq = cdw_root * sqrt(Δ)`.
    pub(crate) cdw_root: f64,
    /// `½ Cd w`.
    pub(crate) half_cdw: f64,
    /// `sqrt(2 gain/(ρ(1+n³)))`.
    pub(crate) root: f64,
    /// `γ = βe/(M Vt)`.
    pub(crate) gamma: f64,
    /// Driving area `A` (m²).
    pub(crate) area_m2: f64,
    /// `1/A1` extending, `-1/A2` retracting: `pL = f · inverse_area` in [`Plant::derivatives`].
    pub(crate) inverse_area: f64,
    /// `γ A · cdw_root`: the valve term `γ A Kq u` is `gamma_area_cdw_root · u · √Δ`.
    pub(crate) gamma_area_cdw_root: f64,
    /// `γ A² + K/M` (1/s²): the part of `x2`'s coefficient that does not depend on `Kc`.
    pub(crate) gamma_area2_k_over_m: f64,
}

impl PaperModel {
    /// A model with validated parameters.
    pub fn new(params: PaperParams) -> Self {
        let s = params.spec;
        let n = params.area_ratio();
        let n3 = n * n * n;
        let k_over_m = s.stiffness_n_per_m / s.mass_kg;
        let branch = |direction: Direction| {
            let ps_eff = params.effective_supply_pa(direction);
            let (gain, volume, area) = match direction {
                Direction::Extension => (1.0, s.cap_volume_m3 / (1.0 + n3), s.cap_area_m2),
                Direction::Retraction => (
                    n3,
                    n3 * s.rod_side_volume_m3 / (1.0 + n3),
                    s.rod_side_area_m2,
                ),
            };
            let cdw = s.discharge_coefficient * s.area_gradient_m;
            let root = (2.0 * gain / (s.oil_density_kg_per_m3 * (1.0 + n3))).sqrt();
            let gamma = s.bulk_modulus_pa / (s.mass_kg * volume);
            let inverse_area = match direction {
                Direction::Extension => 1.0 / s.cap_area_m2,
                Direction::Retraction => -1.0 / s.rod_side_area_m2,
            };
            BranchConstants {
                ps_eff,
                floor: PRESSURE_MARGIN_FLOOR_FRACTION * ps_eff,
                cdw_root: cdw * root,
                half_cdw: 0.5 * cdw,
                root,
                gamma,
                area_m2: area,
                inverse_area,
                gamma_area_cdw_root: gamma * area * (cdw * root),
                gamma_area2_k_over_m: gamma * area * area + k_over_m,
            }
        };
        Self {
            params,
            branches: [branch(Direction::Extension), branch(Direction::Retraction)],
            k_over_m,
            b_over_m: s.viscous_damping_n_s_per_m / s.mass_kg,
            area_ratio: n,
        }
    }

    /// Its parameters.
    pub fn params(&self) -> &PaperParams {
        &self.params
    }

    /// Load pressure `pL` (Pa) from the force balance of `direction` at state `x`:
    /// extending `A1 pL = M y'' + B y' + K y + FL` (eq. (2)); retracting
    /// `A2 pL = -(M y'' + B y' + K y + FL)` (from `pL = p2 - p1/n` of eq. (1)).
    pub fn load_pressure(&self, x: &[f64; 3], load_force_n: f64, direction: Direction) -> f64 {
        let s = &self.params.spec;
        let f = s.mass_kg * x[2]
            + s.viscous_damping_n_s_per_m * x[1]
            + s.stiffness_n_per_m * x[0]
            + load_force_n;
        match direction {
            Direction::Extension => f / s.cap_area_m2,
            Direction::Retraction => -f / s.rod_side_area_m2,
        }
    }

    /// `Kq`, `Kc`, `Vt`, `γ` and `A` of the branch selected by `spool_m`, at load pressure
    /// `load_pressure_pa` (in that branch's definition of eq. (1)).
    ///
    /// Extension: `Kq = Cd w sqrt(2 Δ/(ρ(1+n³)))`, `Kc = ½ Cd w |xv| sqrt(2/(ρ(1+n³)))/sqrt(Δ)`;
    /// retraction: `Kq = Cd w sqrt(2 n³ Δ/(ρ(1+n³)))`, `Kc = ½ Cd w |xv| sqrt(2 n³/(ρ(1+n³)))/sqrt(Δ)`;
    /// with `Δ = max(ps_eff - pL, 1 % ps_eff)` ([`PRESSURE_MARGIN_FLOOR_FRACTION`]).
    pub fn coefficients(&self, load_pressure_pa: f64, spool_m: f64) -> DirectionCoefficients {
        let s = &self.params.spec;
        let n = self.params.area_ratio();
        let n3 = n * n * n;
        let direction = Direction::from_spool(spool_m);
        let ps_eff = self.params.effective_supply_pa(direction);
        let floor = PRESSURE_MARGIN_FLOOR_FRACTION * ps_eff;
        let margin = (ps_eff - load_pressure_pa).max(floor);
        // Guard NaN pL too: `f64::max` returns the non-NaN operand.
        let margin = if margin.is_nan() { floor } else { margin };
        let (gain, volume, area) = match direction {
            Direction::Extension => (1.0, s.cap_volume_m3 / (1.0 + n3), s.cap_area_m2),
            Direction::Retraction => (
                n3,
                n3 * s.rod_side_volume_m3 / (1.0 + n3),
                s.rod_side_area_m2,
            ),
        };
        let cdw = s.discharge_coefficient * s.area_gradient_m;
        let root = (2.0 * gain / (s.oil_density_kg_per_m3 * (1.0 + n3))).sqrt();
        let kq = cdw * root * margin.sqrt();
        let kc = 0.5 * cdw * spool_m.abs() * root / margin.sqrt();
        DirectionCoefficients {
            direction,
            kq,
            kc,
            effective_volume_m3: volume,
            gamma: s.bulk_modulus_pa / (s.mass_kg * volume),
            area_m2: area,
        }
    }

    /// Theorem 1's `ρ1..ρ4` (eq. (10)) from coefficients `c`, with `u` in controller units of
    /// `spool_m_per_unit` metres of spool: `ρ1 = γ Kc K`, `ρ2 = γ Kc B + γ A² + K/M`,
    /// `ρ3 = γ Kc M + B/M`, `ρ4 = γ A Kq · spool_m_per_unit` ([`Rho::from_coefficients`]).
    pub fn rho(&self, c: &DirectionCoefficients, spool_m_per_unit: f64) -> Rho<f64> {
        Rho::from_coefficients(
            &PointCoefficients {
                kq_m2_per_s: c.kq,
                kc_m3_per_s_pa: c.kc,
                gamma: c.gamma,
                area_m2: c.area_m2,
            },
            &self.mechanics(),
            spool_m_per_unit,
        )
    }

    /// Mass, damping and stiffness of the load (eq. (2)).
    pub fn mechanics(&self) -> Mechanics<f64> {
        let s = &self.params.spec;
        Mechanics {
            mass_kg: s.mass_kg,
            damping_n_s_per_m: s.viscous_damping_n_s_per_m,
            stiffness_n_per_m: s.stiffness_n_per_m,
        }
    }

    /// The chamber pressures `(p1, p2)` (Pa) implied by the steady-flow relations behind eq. (2)
    /// at load pressure `load_pressure_pa`:
    /// extending `p1 = (pL + n p0 + n³ ps)/(1+n³)`, `p2 = p0 + n² (ps - p1)`;
    /// retracting `p2 = (ps + n² p0 + n³ pL)/(1+n³)`, `p1 = p0 + (ps - p2)/n²`.
    pub fn implied_chamber_pressures(
        &self,
        load_pressure_pa: f64,
        direction: Direction,
    ) -> (f64, f64) {
        let s = &self.params.spec;
        let (ps, p0, pl) = (s.supply_pressure_pa, s.return_pressure_pa, load_pressure_pa);
        let n = self.area_ratio;
        let (n2, n3) = (n * n, n * n * n);
        match direction {
            Direction::Extension => {
                let p1 = (pl + n * p0 + n3 * ps) / (1.0 + n3);
                (p1, p0 + n2 * (ps - p1))
            }
            Direction::Retraction => {
                let p2 = (ps + n2 * p0 + n3 * pl) / (1.0 + n3);
                (p0 + (ps - p2) / n2, p2)
            }
        }
    }
}

impl Plant<3> for PaperModel {
    fn name(&self) -> &'static str {
        "paper"
    }

    fn state_names(&self) -> [&'static str; 3] {
        ["y", "y_dot", "y_ddot"]
    }

    /// `[y, 0, 0]`: at rest, the spring and the load are held by `pL = (K y + FL)/A1`.
    fn rest_state(&self, position_m: f64, _load_force_n: f64) -> [f64; 3] {
        [position_m, 0.0, 0.0]
    }

    /// Eq. (3) (extension) or its retraction counterpart, with `d = -γ Kc FL - FL'/M` and no
    /// uncertainty term `f`. The spool command is used as is (the paper has no saturation).
    ///
    /// **Evaluation order.** With the force `F = M x3 + B x2 + K x1 + FL` (`A1 pL` extending,
    /// `-A2 pL` retracting: the force balance of eq. (2)), eq. (3) is, exactly in real arithmetic,
    ///
    /// `x3' = (-(γ A² + K/M) x2 - (B/M) x3 - FL'/M + γ A Kq u) - γ F Kc`,
    ///
    /// with `Kq = cdw_root · √Δ`, `Kc = (½ Cd w |u| root / Δ) · √Δ` (as `1/√Δ = √Δ/Δ`) and
    /// `pL = F · (1/A1)` or `F · (-1/A2)`. This is what is computed. The chain from the state
    /// to `x3'` is `F → pL → Δ → √Δ → Kc → x3'`, with a multiplication in place of the division
    /// `F/A` and the division by `Δ` beside the square root instead of after it: a single run is
    /// bound by this chain's latency, a batch by its plant side, whose divider does one
    /// division and one root per call instead of two divisions and a root. The result differs
    /// from eq. (3) written term by term (with [`PaperModel::coefficients`], kept for
    /// Theorem 1) by rounding only. Both forms round `pL` once, and `Δ = ps − pL` magnifies that error by
    /// `|pL|/Δ` (up to about 100 at the 1 % floor), so the difference is tested against
    /// `ε · S · (16 + 4 |pL|/Δ)` with `S` the sum of the terms' magnitudes: a few units in the
    /// last place of `S` for most states, about 1e-14 of `S` at the floor.
    /// [`crate::PaperLanes`] evaluates the same arithmetic for several models at once, bit for
    /// bit.
    fn derivatives(&self, _t_s: f64, x: &[f64; 3], input: &PlantInput, dx: &mut [f64; 3]) {
        let s = &self.params.spec;
        let (m, b, k) = (s.mass_kg, s.viscous_damping_n_s_per_m, s.stiffness_n_per_m);
        let u = input.spool_command_m;
        let fl = input.load_force_n;
        let f = (m * x[2] + b * x[1]) + (k * x[0] + fl);
        let br = match Direction::from_spool(u) {
            Direction::Extension => &self.branches[0],
            Direction::Retraction => &self.branches[1],
        };
        let pl = f * br.inverse_area;
        let d = br.ps_eff - pl;
        // `max(Δ, floor)`, and the floor for a NaN `Δ` (NaN compares false).
        let margin = if d > br.floor { d } else { br.floor };
        let sq = margin.sqrt();
        let kc = br.half_cdw * u.abs() * br.root / margin * sq;
        // `FL'/M`, not divided out where `FL' = ±0` (every sample but a load ramp's): `±0/M` is
        // that zero itself (`M > 0`), so the result is the same number, and the divider is left
        // to the chain's own division and root.
        let rate = input.load_force_rate_n_per_s;
        let rate_over_m = if rate == 0.0 { rate } else { rate / m };
        let linear = -br.gamma_area2_k_over_m * x[1] - self.b_over_m * x[2] - rate_over_m;
        dx[0] = x[1];
        dx[1] = x[2];
        dx[2] = (linear + br.gamma_area_cdw_root * u * sq) - br.gamma * f * kc;
    }

    /// An ideal load step `ΔF` at fixed `(y, y', pL)` changes `M y'' = A pL - B y' - K y - FL`
    /// (eq. (2)) by `-ΔF`: `y''` jumps by `-ΔF/M`. This is the Dirac part of the `-FL'/M` term
    /// of eq. (3), which no integrator step can resolve.
    fn apply_load_jump(&self, x: &mut [f64; 3], delta_force_n: f64) {
        x[2] -= delta_force_n / self.params.spec.mass_kg;
    }

    /// Acceleration is the state `y''`; `pL` comes from the active direction's force balance;
    /// the chamber pressures are the *implied* steady-flow values
    /// ([`PaperModel::implied_chamber_pressures`]), not states of this model.
    fn outputs(&self, x: &[f64; 3], input: &PlantInput) -> PlantOutputs {
        let direction = Direction::from_spool(input.spool_command_m);
        let pl = self.load_pressure(x, input.load_force_n, direction);
        let (p1, p2) = self.implied_chamber_pressures(pl, direction);
        PlantOutputs {
            position_m: x[0],
            velocity_m_s: x[1],
            acceleration_m_s2: x[2],
            load_pressure_pa: pl,
            cap_pressure_pa: Some(p1),
            rod_pressure_pa: Some(p2),
            spool_position_m: input.spool_command_m,
        }
    }
}
