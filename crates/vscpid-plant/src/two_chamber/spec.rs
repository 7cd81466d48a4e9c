//! The two-chamber model's parameters: [`TwoChamberSpec`] (plain SI values, a unit in every
//! name), validated into [`TwoChamberParams`] by [`TwoChamberParams::try_new`].

use crate::error::{finite, non_negative, positive, unit_interval, ParamError};
#[cfg(not(feature = "std"))]
use crate::math::FloatExt;
use crate::scaling::ParameterScaling;

/// Spool dynamics between the command and the actual spool position.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)
)]
pub enum ValveDynamics {
    /// `xv = clamp(command)`; states 4 and 5 are unused (their derivatives are 0).
    None,
    /// `xv' = (clamp(command) - xv)/τ`; state 5 is unused.
    FirstOrder {
        /// Time constant `τ` (s), `> 0`.
        time_constant_s: f64,
    },
    /// `xv'' = ω² (clamp(command) - xv) - 2 ζ ω xv'`, with the spool held at the stroke limit.
    SecondOrder {
        /// Natural frequency `ω` (rad/s), `> 0`.
        natural_frequency_rad_s: f64,
        /// Damping ratio `ζ` (-), `> 0`.
        damping_ratio: f64,
    },
}

impl Default for ValveDynamics {
    /// Second order, 100 Hz, `ζ = 0.7`: a Moog-class servo valve (bandwidth 10–200 Hz,
    /// response 4–10 ms, Moog G761/771 data sheets).
    fn default() -> Self {
        Self::SecondOrder {
            natural_frequency_rad_s: 2.0 * core::f64::consts::PI * 100.0,
            damping_ratio: 0.7,
        }
    }
}

/// Parameters of the two-chamber model. SI units, unit in each name; flat so that a scenario
/// file can override single fields (`serde` feature; missing fields keep `Default`).
///
/// Position `y = 0` is mid-stroke, `|y| <= stroke_m/2`. `cap_volume_m3`/`rod_side_volume_m3`
/// are the chamber volumes **at mid-stroke** (the paper's `V1`, `V2`), so
/// `V1(y) = V1 + A1 y`, `V2(y) = V2 - A2 y` and the dead volumes are `V1 - A1 L/2`, `V2 - A2 L/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields, default))]
pub struct TwoChamberSpec {
    /// Supply pressure `ps` (Pa); eq. (23): 7 MPa.
    pub supply_pressure_pa: f64,
    /// Tank pressure `pT` (Pa); the paper's `p0 = 0`.
    pub tank_pressure_pa: f64,
    /// Cap-side piston area `A1` (m²); eq. (23).
    pub cap_area_m2: f64,
    /// Rod-side annulus area `A2` (m²), `<= A1`; eq. (23).
    pub rod_side_area_m2: f64,
    /// Cap-side chamber volume at mid-stroke (m³); eq. (23): 2e-4.
    pub cap_volume_m3: f64,
    /// Rod-side chamber volume at mid-stroke (m³); eq. (23): 1.5e-4.
    pub rod_side_volume_m3: f64,
    /// Stroke `L` (m); default 0.18 (dead volumes 23.6 and 17.7 cm³).
    pub stroke_m: f64,
    /// `true`: volumes follow the piston; `false`: frozen at `volume_freeze_position_m`.
    pub variable_volumes: bool,
    /// Position (m) at which the volumes are frozen when `variable_volumes` is `false`.
    pub volume_freeze_position_m: f64,
    /// Effective bulk modulus `βe` (Pa), constant; eq. (23).
    pub bulk_modulus_pa: f64,
    /// Moving mass `M` (kg); eq. (23).
    pub mass_kg: f64,
    /// Viscous damping `B` (N·s/m); eq. (23).
    pub viscous_damping_n_s_per_m: f64,
    /// Load stiffness `K` (N/m), acting about mid-stroke; eq. (23).
    pub stiffness_n_per_m: f64,
    /// Valve discharge coefficient `Cd` (-); eq. (23).
    pub discharge_coefficient: f64,
    /// Valve area gradient `w` (m); eq. (23).
    pub area_gradient_m: f64,
    /// Oil density `ρ` (kg/m³); eq. (23).
    pub oil_density_kg_per_m3: f64,
    /// Maximum spool displacement (m), default 2e-3 (about 53 L/min at 70 bar valve drop).
    pub spool_stroke_m: f64,
    /// Whether the spool (and the command) is limited to `±spool_stroke_m`.
    pub spool_saturation: bool,
    /// Laminar transition pressure `p_lam` of the regularised orifice (Pa), default 1e5
    /// (1 bar); `0` selects the plain signed square root.
    pub laminar_pressure_pa: f64,
    /// Spool dynamics, default second order 100 Hz, `ζ = 0.7`.
    pub valve_dynamics: ValveDynamics,
    /// Internal (cross-piston) leakage coefficient `c_i` (m³/(s·Pa)); `0` = off.
    pub internal_leakage_m3_per_s_pa: f64,
    /// External leakage coefficient `c_e` of each chamber to drain (m³/(s·Pa)); `0` = off.
    pub external_leakage_m3_per_s_pa: f64,
    /// Whether chamber pressures are bounded below by `pressure_floor_pa` (cavitation: a
    /// chamber whose oil no longer fills it stays at the floor, the missing volume is vapour
    /// and released air; oil mass is conserved).
    pub pressure_floor: bool,
    /// The pressure floor (Pa), `<= tank_pressure_pa`; default 0 (Hopsan clamps at 0).
    pub pressure_floor_pa: f64,
    /// Coulomb friction force `Fc` (N); `0` (with `static_friction_n = 0`) = off.
    pub coulomb_friction_n: f64,
    /// Static (breakaway) friction force `Fs >= Fc` (N).
    pub static_friction_n: f64,
    /// Stribeck velocity `vs` (m/s), `> 0`.
    pub stribeck_velocity_m_s: f64,
    /// Velocity `v_eps` (m/s) of the `tanh(v/v_eps)` smoothing of the friction sign, `> 0`.
    pub friction_smoothing_velocity_m_s: f64,
    /// Whether the end stops at `±stroke_m/2` act.
    pub end_stops: bool,
    /// End-stop stiffness (N/m), default 1e9.
    pub end_stop_stiffness_n_per_m: f64,
    /// End-stop damping (N·s/m), default `2 sqrt(k M)` (ζ = 1 on the default mass).
    pub end_stop_damping_n_s_per_m: f64,
}

impl Default for TwoChamberSpec {
    fn default() -> Self {
        let mass_kg = 100.0;
        let end_stop_stiffness_n_per_m = 1.0e9;
        Self {
            supply_pressure_pa: 7.0e6,
            tank_pressure_pa: 0.0,
            cap_area_m2: 1.96e-3,
            rod_side_area_m2: 1.47e-3,
            cap_volume_m3: 2.0e-4,
            rod_side_volume_m3: 1.5e-4,
            stroke_m: 0.18,
            variable_volumes: true,
            volume_freeze_position_m: 0.0,
            bulk_modulus_pa: 1.4e9,
            mass_kg,
            viscous_damping_n_s_per_m: 340.0,
            stiffness_n_per_m: 1000.0,
            discharge_coefficient: 0.62,
            area_gradient_m: 0.008,
            oil_density_kg_per_m3: 870.0,
            spool_stroke_m: 2.0e-3,
            spool_saturation: true,
            laminar_pressure_pa: 1.0e5,
            valve_dynamics: ValveDynamics::default(),
            internal_leakage_m3_per_s_pa: 1.0e-13,
            external_leakage_m3_per_s_pa: 0.0,
            pressure_floor: true,
            pressure_floor_pa: 0.0,
            coulomb_friction_n: 100.0,
            static_friction_n: 150.0,
            stribeck_velocity_m_s: 0.01,
            friction_smoothing_velocity_m_s: 1.0e-3,
            end_stops: true,
            end_stop_stiffness_n_per_m,
            end_stop_damping_n_s_per_m: 2.0 * (end_stop_stiffness_n_per_m * mass_kg).sqrt(),
        }
    }
}

impl TwoChamberSpec {
    /// The defaults: eq. (23) plus the documented values of the extra effects.
    pub fn paper_defaults() -> Self {
        Self::default()
    }

    /// The defaults with every effect beyond the paper's model switched off: volumes frozen at
    /// mid-stroke (the paper's `V1`, `V2`), no leakage, no pressure floor, no Coulomb/Stribeck
    /// friction, no end stops, no spool dynamics, plain square-root orifice. The spool
    /// saturation stays on (set `spool_saturation = false` to drop it too).
    pub fn all_effects_off() -> Self {
        Self {
            variable_volumes: false,
            volume_freeze_position_m: 0.0,
            laminar_pressure_pa: 0.0,
            valve_dynamics: ValveDynamics::None,
            internal_leakage_m3_per_s_pa: 0.0,
            external_leakage_m3_per_s_pa: 0.0,
            pressure_floor: false,
            coulomb_friction_n: 0.0,
            static_friction_n: 0.0,
            end_stops: false,
            ..Self::default()
        }
    }

    /// The paper's third-order model of this cylinder: the design model of the controllers
    /// (the SMC's nominal model, the Theorem 1 check) when a scenario states no other.
    ///
    /// Each parameter of eq. (1)–(4) is the same physical quantity of the same cylinder
    /// (`docs/model.md`, "The design model of a two-chamber cylinder"): `ps = ps`, `p0 = pT`,
    /// `A1`, `A2`, `βe`, `M`, `B`, `K`, `Cd`, `w` and `ρ` unchanged, and the chamber volumes at
    /// the operating point, `V1 + A1 y*` and `V2 - A2 y*` with `y* = volume_freeze_position_m`
    /// when the volumes are frozen and `y* = 0` (mid-stroke, where `cap_volume_m3` and
    /// `rod_side_volume_m3` are stated) otherwise. The divergence bound is the half stroke.
    /// What the third-order model has no term for (spool dynamics and stroke, leakage,
    /// friction, end stops, cavitation) is left out.
    pub fn design_model(&self) -> crate::PaperParamsSpec {
        let y = if self.variable_volumes {
            0.0
        } else {
            self.volume_freeze_position_m
        };
        crate::PaperParamsSpec {
            supply_pressure_pa: self.supply_pressure_pa,
            return_pressure_pa: self.tank_pressure_pa,
            cap_area_m2: self.cap_area_m2,
            rod_side_area_m2: self.rod_side_area_m2,
            cap_volume_m3: self.cap_volume_m3 + self.cap_area_m2 * y,
            rod_side_volume_m3: self.rod_side_volume_m3 - self.rod_side_area_m2 * y,
            bulk_modulus_pa: self.bulk_modulus_pa,
            mass_kg: self.mass_kg,
            viscous_damping_n_s_per_m: self.viscous_damping_n_s_per_m,
            stiffness_n_per_m: self.stiffness_n_per_m,
            discharge_coefficient: self.discharge_coefficient,
            area_gradient_m: self.area_gradient_m,
            oil_density_kg_per_m3: self.oil_density_kg_per_m3,
            divergence_bound_m: self.stroke_m / 2.0,
        }
    }

    /// This spec with the factors of `s` applied (`coulomb_friction` scales both `Fc` and
    /// `Fs`; `leakage` both coefficients). Re-validate with [`TwoChamberParams::try_new`].
    #[must_use]
    pub fn scaled(&self, s: &ParameterScaling) -> Self {
        Self {
            supply_pressure_pa: self.supply_pressure_pa * s.supply_pressure,
            bulk_modulus_pa: self.bulk_modulus_pa * s.bulk_modulus,
            mass_kg: self.mass_kg * s.mass,
            viscous_damping_n_s_per_m: self.viscous_damping_n_s_per_m * s.viscous_damping,
            stiffness_n_per_m: self.stiffness_n_per_m * s.stiffness,
            internal_leakage_m3_per_s_pa: self.internal_leakage_m3_per_s_pa * s.leakage,
            external_leakage_m3_per_s_pa: self.external_leakage_m3_per_s_pa * s.leakage,
            coulomb_friction_n: self.coulomb_friction_n * s.coulomb_friction,
            static_friction_n: self.static_friction_n * s.coulomb_friction,
            ..*self
        }
    }
}

/// Validated parameters of the two-chamber model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoChamberParams {
    pub(super) spec: TwoChamberSpec,
}

impl TwoChamberParams {
    /// Validates `spec` (see `docs/model.md` for every range). Cross-field checks
    /// ([`ParamError::Inconsistent`]): `A2 <= A1`, `pT < ps`, both dead volumes `> 0` (i.e. both
    /// chambers keep a positive volume over the whole stroke), `Fs >= Fc`,
    /// `pressure_floor_pa <= pT`, `|volume_freeze_position_m| <= L/2`.
    pub fn try_new(spec: TwoChamberSpec) -> Result<Self, ParamError> {
        let s = &spec;
        let ps = positive("supply_pressure_pa", s.supply_pressure_pa)?;
        let pt = non_negative("tank_pressure_pa", s.tank_pressure_pa)?;
        let a1 = positive("cap_area_m2", s.cap_area_m2)?;
        let a2 = positive("rod_side_area_m2", s.rod_side_area_m2)?;
        let v1 = positive("cap_volume_m3", s.cap_volume_m3)?;
        let v2 = positive("rod_side_volume_m3", s.rod_side_volume_m3)?;
        let l = positive("stroke_m", s.stroke_m)?;
        let y_freeze = finite("volume_freeze_position_m", s.volume_freeze_position_m)?;
        positive("bulk_modulus_pa", s.bulk_modulus_pa)?;
        positive("mass_kg", s.mass_kg)?;
        non_negative("viscous_damping_n_s_per_m", s.viscous_damping_n_s_per_m)?;
        non_negative("stiffness_n_per_m", s.stiffness_n_per_m)?;
        unit_interval("discharge_coefficient", s.discharge_coefficient)?;
        positive("area_gradient_m", s.area_gradient_m)?;
        positive("oil_density_kg_per_m3", s.oil_density_kg_per_m3)?;
        positive("spool_stroke_m", s.spool_stroke_m)?;
        non_negative("laminar_pressure_pa", s.laminar_pressure_pa)?;
        match s.valve_dynamics {
            ValveDynamics::None => {}
            ValveDynamics::FirstOrder { time_constant_s } => {
                positive("valve_dynamics.time_constant_s", time_constant_s)?;
            }
            ValveDynamics::SecondOrder {
                natural_frequency_rad_s,
                damping_ratio,
            } => {
                positive(
                    "valve_dynamics.natural_frequency_rad_s",
                    natural_frequency_rad_s,
                )?;
                positive("valve_dynamics.damping_ratio", damping_ratio)?;
            }
        }
        non_negative(
            "internal_leakage_m3_per_s_pa",
            s.internal_leakage_m3_per_s_pa,
        )?;
        non_negative(
            "external_leakage_m3_per_s_pa",
            s.external_leakage_m3_per_s_pa,
        )?;
        let floor = finite("pressure_floor_pa", s.pressure_floor_pa)?;
        let fc = non_negative("coulomb_friction_n", s.coulomb_friction_n)?;
        let fs = non_negative("static_friction_n", s.static_friction_n)?;
        positive("stribeck_velocity_m_s", s.stribeck_velocity_m_s)?;
        positive(
            "friction_smoothing_velocity_m_s",
            s.friction_smoothing_velocity_m_s,
        )?;
        positive("end_stop_stiffness_n_per_m", s.end_stop_stiffness_n_per_m)?;
        non_negative("end_stop_damping_n_s_per_m", s.end_stop_damping_n_s_per_m)?;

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
        if pt >= ps {
            return Err(ParamError::Inconsistent {
                field: "tank_pressure_pa",
                value: pt,
                reason: format!("must be below supply_pressure_pa = {ps} (allowed: 0 <= pT < ps)"),
            });
        }
        let dead1 = v1 - a1 * l / 2.0;
        if dead1 <= 0.0 {
            return Err(ParamError::Inconsistent {
                field: "stroke_m",
                value: l,
                reason: format!(
                    "the cap-side volume cap_volume_m3 - cap_area_m2 * stroke_m/2 = {dead1} m³ at \
                     the retracted end must be > 0 (allowed: stroke_m < 2 * cap_volume_m3 / \
                     cap_area_m2 = {} m)",
                    2.0 * v1 / a1
                ),
            });
        }
        let dead2 = v2 - a2 * l / 2.0;
        if dead2 <= 0.0 {
            return Err(ParamError::Inconsistent {
                field: "stroke_m",
                value: l,
                reason: format!(
                    "the rod-side volume rod_side_volume_m3 - rod_side_area_m2 * stroke_m/2 = \
                     {dead2} m³ at the extended end must be > 0 (allowed: stroke_m < 2 * \
                     rod_side_volume_m3 / rod_side_area_m2 = {} m)",
                    2.0 * v2 / a2
                ),
            });
        }
        if y_freeze.abs() > l / 2.0 {
            return Err(ParamError::Inconsistent {
                field: "volume_freeze_position_m",
                value: y_freeze,
                reason: format!(
                    "must lie on the stroke (allowed: |y| <= stroke_m/2 = {})",
                    l / 2.0
                ),
            });
        }
        if fs < fc {
            return Err(ParamError::Inconsistent {
                field: "static_friction_n",
                value: fs,
                reason: format!(
                    "the breakaway force must not be below coulomb_friction_n = {fc} (allowed: \
                     static_friction_n >= coulomb_friction_n)"
                ),
            });
        }
        if floor > pt {
            return Err(ParamError::Inconsistent {
                field: "pressure_floor_pa",
                value: floor,
                reason: format!("must not exceed tank_pressure_pa = {pt} (allowed: floor <= pT)"),
            });
        }
        Ok(Self { spec })
    }

    /// The validated spec.
    pub fn spec(&self) -> &TwoChamberSpec {
        &self.spec
    }

    /// Area ratio `n = A2/A1`, in `(0, 1]`.
    pub fn area_ratio(&self) -> f64 {
        self.spec.rod_side_area_m2 / self.spec.cap_area_m2
    }

    /// Cap-side dead volume `V1 - A1 L/2` (m³): the volume at the retracted end.
    pub fn cap_dead_volume_m3(&self) -> f64 {
        self.spec.cap_volume_m3 - self.spec.cap_area_m2 * self.spec.stroke_m / 2.0
    }

    /// Rod-side dead volume `V2 - A2 L/2` (m³): the volume at the extended end.
    pub fn rod_side_dead_volume_m3(&self) -> f64 {
        self.spec.rod_side_volume_m3 - self.spec.rod_side_area_m2 * self.spec.stroke_m / 2.0
    }
}
