//! The model variables of each part: value references, names, types, causality, variability,
//! units and start values, and the parameters' link to the scenario keys they set.
//!
//! Value references are stable across scenarios and parts (one generic library serves every
//! FMU); `docs/fmu.md` lists them:
//!
//! | range | variables |
//! | --- | --- |
//! | 1–3 | plant inputs |
//! | 11–17 | plant outputs |
//! | 21–27 | controller inputs (the `TrackingSignals` fields) |
//! | 31–38 | controller outputs |
//! | 101–120 | loop outputs (the CSV columns of `vscpid run`) |
//! | 1001–1013 | `plant.paper.*` parameters |
//! | 1101–1143 | `plant.twochamber.*` parameters |
//! | 1201–1203 | initial position, RK4 substeps |
//! | 1301–1312 | the controller's gains and options |
//! | 1401–1402 | the controller's output limits |
//!
//! A parameter's name is the scenario key it sets (`plant.paper.mass_kg`,
//! `controllers[2].kp`), so a rejected value is reported with the same key path, value and
//! allowed range as `vscpid run` would report for the scenario file.

use std::collections::BTreeMap;

use vscpid_plant::ValveDynamics;
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::Scenario;

use crate::config::{FmuConfig, Part};
use crate::variable::{
    Access, Causality, EnumType, ParamDef, Params, Value, VarType, Variability, Variable,
};

macro_rules! paper {
    ($vr:expr, $field:ident, $unit:literal, $desc:literal) => {
        ParamDef {
            vr: $vr,
            name: concat!("plant.paper.", stringify!($field)).to_string(),
            ty: VarType::Real { unit: $unit },
            description: $desc,
            access: Access::Real(|p| Some(&mut p.scenario.plant.paper_mut().$field)),
        }
    };
}

macro_rules! two {
    ($vr:expr, $field:ident, $unit:literal, $desc:literal) => {
        ParamDef {
            vr: $vr,
            name: concat!("plant.twochamber.", stringify!($field)).to_string(),
            ty: VarType::Real { unit: $unit },
            description: $desc,
            access: Access::Real(|p| Some(&mut p.scenario.plant.twochamber.$field)),
        }
    };
    ($vr:expr, $field:ident, bool, $desc:literal) => {
        ParamDef {
            vr: $vr,
            name: concat!("plant.twochamber.", stringify!($field)).to_string(),
            ty: VarType::Boolean,
            description: $desc,
            access: Access::Bool(|p| Some(&mut p.scenario.plant.twochamber.$field)),
        }
    };
}

/// `[plant.paper]` as parameters, every field except `divergence_bound_m`: that is the bound of
/// the simulator's run classification (`vscpid_sim::outcome::PositionBound`), not a term of
/// eq. (1)-(4), and no part classifies runs (the loop part reports the trajectory; the host
/// judges it). It stays in `resources/scenario.toml`.
fn paper_params() -> Vec<ParamDef> {
    vec![
        paper!(
            1001,
            supply_pressure_pa,
            "Pa",
            "Supply pressure ps, eq. (23)"
        ),
        paper!(1002, return_pressure_pa, "Pa", "Return pressure p0"),
        paper!(1003, cap_area_m2, "m2", "Cap-side piston area A1, eq. (23)"),
        paper!(
            1004,
            rod_side_area_m2,
            "m2",
            "Rod-side annulus area A2, eq. (23)"
        ),
        paper!(
            1005,
            cap_volume_m3,
            "m3",
            "Cap-side chamber volume V1, eq. (23)"
        ),
        paper!(
            1006,
            rod_side_volume_m3,
            "m3",
            "Rod-side chamber volume V2, eq. (23)"
        ),
        paper!(
            1007,
            bulk_modulus_pa,
            "Pa",
            "Effective bulk modulus, eq. (23)"
        ),
        paper!(1008, mass_kg, "kg", "Moving mass M, eq. (23)"),
        paper!(
            1009,
            viscous_damping_n_s_per_m,
            "N.s/m",
            "Viscous damping B, eq. (23)"
        ),
        paper!(1010, stiffness_n_per_m, "N/m", "Load stiffness K, eq. (23)"),
        paper!(
            1011,
            discharge_coefficient,
            "1",
            "Valve discharge coefficient Cd, eq. (23)"
        ),
        paper!(
            1012,
            area_gradient_m,
            "m",
            "Valve area gradient w, eq. (23)"
        ),
        paper!(
            1013,
            oil_density_kg_per_m3,
            "kg/m3",
            "Oil density, eq. (23)"
        ),
    ]
}

fn twochamber_params() -> Vec<ParamDef> {
    let valve = |vr, field: &str, unit, description, access| ParamDef {
        vr,
        name: format!("plant.twochamber.valve_dynamics.{field}"),
        ty: VarType::Real { unit },
        description,
        access: Access::Real(access),
    };
    vec![
        two!(1101, supply_pressure_pa, "Pa", "Supply pressure ps"),
        two!(1102, tank_pressure_pa, "Pa", "Tank pressure pT"),
        two!(1103, cap_area_m2, "m2", "Cap-side piston area A1"),
        two!(1104, rod_side_area_m2, "m2", "Rod-side annulus area A2"),
        two!(
            1105,
            cap_volume_m3,
            "m3",
            "Cap-side chamber volume at mid-stroke"
        ),
        two!(
            1106,
            rod_side_volume_m3,
            "m3",
            "Rod-side chamber volume at mid-stroke"
        ),
        two!(1107, stroke_m, "m", "Stroke L (position 0 is mid-stroke)"),
        two!(
            1108,
            variable_volumes,
            bool,
            "Chamber volumes follow the piston"
        ),
        two!(
            1109,
            volume_freeze_position_m,
            "m",
            "Position at which frozen volumes are taken"
        ),
        two!(1110, bulk_modulus_pa, "Pa", "Effective bulk modulus"),
        two!(1111, mass_kg, "kg", "Moving mass M"),
        two!(
            1112,
            viscous_damping_n_s_per_m,
            "N.s/m",
            "Viscous damping B"
        ),
        two!(
            1113,
            stiffness_n_per_m,
            "N/m",
            "Load stiffness K about mid-stroke"
        ),
        two!(
            1114,
            discharge_coefficient,
            "1",
            "Valve discharge coefficient Cd"
        ),
        two!(1115, area_gradient_m, "m", "Valve area gradient w"),
        two!(1116, oil_density_kg_per_m3, "kg/m3", "Oil density"),
        two!(1117, spool_stroke_m, "m", "Maximum spool displacement"),
        two!(
            1118,
            spool_saturation,
            bool,
            "Spool and command limited to +-spool_stroke_m"
        ),
        two!(
            1119,
            laminar_pressure_pa,
            "Pa",
            "Laminar transition pressure of the orifices"
        ),
        two!(
            1120,
            internal_leakage_m3_per_s_pa,
            "m3/(s.Pa)",
            "Internal leakage coefficient"
        ),
        two!(
            1121,
            external_leakage_m3_per_s_pa,
            "m3/(s.Pa)",
            "External leakage coefficient"
        ),
        two!(
            1122,
            pressure_floor,
            bool,
            "Falling chamber pressures stop at the floor"
        ),
        two!(1123, pressure_floor_pa, "Pa", "Pressure floor"),
        two!(1124, coulomb_friction_n, "N", "Coulomb friction force Fc"),
        two!(
            1125,
            static_friction_n,
            "N",
            "Static (breakaway) friction force Fs"
        ),
        two!(1126, stribeck_velocity_m_s, "m/s", "Stribeck velocity"),
        two!(
            1127,
            friction_smoothing_velocity_m_s,
            "m/s",
            "tanh smoothing velocity of friction"
        ),
        two!(1128, end_stops, bool, "End stops at +-stroke_m/2 act"),
        two!(
            1129,
            end_stop_stiffness_n_per_m,
            "N/m",
            "End-stop stiffness"
        ),
        two!(
            1130,
            end_stop_damping_n_s_per_m,
            "N.s/m",
            "End-stop damping"
        ),
        valve(
            1141,
            "time_constant_s",
            "s",
            "First-order spool time constant",
            |p| match &mut p.scenario.plant.twochamber.valve_dynamics {
                ValveDynamics::FirstOrder { time_constant_s } => Some(time_constant_s),
                _ => None,
            },
        ),
        valve(
            1142,
            "natural_frequency_rad_s",
            "rad/s",
            "Second-order spool natural frequency",
            |p| match &mut p.scenario.plant.twochamber.valve_dynamics {
                ValveDynamics::SecondOrder {
                    natural_frequency_rad_s,
                    ..
                } => Some(natural_frequency_rad_s),
                _ => None,
            },
        ),
        valve(
            1143,
            "damping_ratio",
            "1",
            "Second-order spool damping ratio",
            |p| match &mut p.scenario.plant.twochamber.valve_dynamics {
                ValveDynamics::SecondOrder { damping_ratio, .. } => Some(damping_ratio),
                _ => None,
            },
        ),
    ]
}

fn plant_section_params(model: PlantModelKind) -> Vec<ParamDef> {
    match model {
        PlantModelKind::Paper => paper_params(),
        PlantModelKind::Twochamber => twochamber_params(),
    }
}

fn initial_position() -> ParamDef {
    ParamDef {
        vr: 1201,
        name: "initial_position_m".into(),
        ty: VarType::Real { unit: "m" },
        description: "Initial piston position; the plant starts at rest there, holding the load",
        access: Access::Real(|p| Some(&mut p.scenario.initial_position_m)),
    }
}

fn real(
    vr: u32,
    name: &str,
    unit: &'static str,
    causality: Causality,
    description: &str,
) -> Variable {
    Variable {
        vr,
        name: name.into(),
        description: description.into(),
        ty: VarType::Real { unit },
        causality,
        variability: match causality {
            Causality::Parameter => Variability::Fixed,
            _ => Variability::Continuous,
        },
        start: match causality {
            Causality::Input => Some(Value::Real(0.0)),
            _ => None,
        },
        depends_on: Vec::new(),
    }
}

/// Value references of the plant part's inputs.
pub mod plant_vr {
    /// `spool_command_m`.
    pub const SPOOL_COMMAND: u32 = 1;
    /// `load_force_n`.
    pub const LOAD_FORCE: u32 = 2;
    /// `load_force_rate_n_per_s`.
    pub const LOAD_FORCE_RATE: u32 = 3;
    /// `position_m`.
    pub const POSITION: u32 = 11;
    /// `velocity_m_s`.
    pub const VELOCITY: u32 = 12;
    /// `acceleration_m_s2`.
    pub const ACCELERATION: u32 = 13;
    /// `load_pressure_pa`.
    pub const LOAD_PRESSURE: u32 = 14;
    /// `p1_pa`.
    pub const P1: u32 = 15;
    /// `p2_pa`.
    pub const P2: u32 = 16;
    /// `spool_position_m`.
    pub const SPOOL_POSITION: u32 = 17;
    /// `rk4_substeps_per_step`.
    pub const SUBSTEPS: u32 = 1202;
}

fn plant_io(model: PlantModelKind, scenario: &Scenario) -> Vec<Variable> {
    use plant_vr::*;
    use Causality::{Input, Output};
    let valve_follows_command = match model {
        PlantModelKind::Paper => true,
        PlantModelKind::Twochamber => {
            scenario.plant.twochamber.valve_dynamics == ValveDynamics::None
        }
    };
    let mut v = vec![
        real(
            SPOOL_COMMAND,
            "spool_command_m",
            "m",
            Input,
            "Commanded spool displacement xv (> 0 extends the rod), held over the step",
        ),
        real(
            LOAD_FORCE,
            "load_force_n",
            "N",
            Input,
            "External load force FL opposing extension, at the step's start",
        ),
        real(
            LOAD_FORCE_RATE,
            "load_force_rate_n_per_s",
            "N/s",
            Input,
            "Rate FL' of the load (eq. (3)); over a step the load is FL + FL' (t - t_start)",
        ),
        real(
            POSITION,
            "position_m",
            "m",
            Output,
            "Piston position y (0 at mid-stroke)",
        ),
        real(
            VELOCITY,
            "velocity_m_s",
            "m/s",
            Output,
            "Piston velocity y'",
        ),
        real(
            ACCELERATION,
            "acceleration_m_s2",
            "m/s2",
            Output,
            "Piston acceleration y''",
        ),
        real(
            LOAD_PRESSURE,
            "load_pressure_pa",
            "Pa",
            Output,
            "Load pressure pL of eq. (1)",
        ),
        real(P1, "p1_pa", "Pa", Output, "Cap-side chamber pressure p1"),
        real(P2, "p2_pa", "Pa", Output, "Rod-side chamber pressure p2"),
        real(
            SPOOL_POSITION,
            "spool_position_m",
            "m",
            Output,
            "Actual spool displacement xv",
        ),
    ];
    if model == PlantModelKind::Paper {
        v[7].description = "Cap-side pressure p1 implied by pL (eq. (1))".into();
        v[8].description = "Rod-side pressure p2 implied by pL (eq. (1))".into();
    }
    // Direct feedthrough (outputs evaluated from the state and the current inputs).
    for var in &mut v {
        var.depends_on = match (model, var.vr) {
            (PlantModelKind::Paper, LOAD_PRESSURE | P1 | P2) => vec![SPOOL_COMMAND, LOAD_FORCE],
            (PlantModelKind::Twochamber, ACCELERATION) => vec![LOAD_FORCE],
            (PlantModelKind::Twochamber, LOAD_PRESSURE) if valve_follows_command => {
                vec![SPOOL_COMMAND]
            }
            (_, SPOOL_POSITION) if valve_follows_command => vec![SPOOL_COMMAND],
            _ => Vec::new(),
        };
    }
    v
}

fn plant_extra_params() -> Vec<ParamDef> {
    vec![
        initial_position(),
        ParamDef {
            vr: plant_vr::SUBSTEPS,
            name: "rk4_substeps_per_step".into(),
            ty: VarType::Integer { min: 1, max: 1000 },
            description: "RK4 steps per communication step (equal steps, the last one ends \
                          exactly at the step's end)",
            access: Access::Count(|p| Some(&mut p.plant_substeps)),
        },
    ]
}

/// The variables of one FMU and the parameters' access to [`Params`].
#[derive(Debug)]
pub struct VarTable {
    /// Every variable, in `ModelVariables` order (index `i` is `i + 1` in the XML).
    pub vars: Vec<Variable>,
    access: Vec<Option<Access>>,
    by_vr: BTreeMap<u32, usize>,
}

impl VarTable {
    /// The variables of `config`'s part, with the start values of `params`.
    pub(crate) fn new(config: &FmuConfig, params: &Params) -> Self {
        let model = params.scenario.plant.model;
        let (io, defs) = match config.part {
            Part::Plant => {
                let mut d = plant_section_params(model);
                d.extend(plant_extra_params());
                (plant_io(model, &params.scenario), d)
            }
            Part::Controller => (
                crate::controller::io(crate::controller::output_unit_name(params)),
                crate::controller::param_defs(params),
            ),
            Part::Loop => {
                let mut d = plant_section_params(model);
                d.extend(crate::controller::param_defs(params));
                d.push(initial_position());
                d.push(ParamDef {
                    vr: 1203,
                    name: "sample.substeps".into(),
                    ty: VarType::Integer { min: 1, max: 1000 },
                    description: "RK4 steps per controller sample period",
                    access: Access::Count(|p| Some(&mut p.scenario.sample.substeps)),
                });
                (
                    crate::looped::io(crate::controller::output_unit_name(params)),
                    d,
                )
            }
        };
        let mut vars = io;
        let mut access: Vec<Option<Access>> = vec![None; vars.len()];
        let mut scratch = params.clone();
        for d in defs {
            if let Some(start) = d.access.get(&mut scratch) {
                vars.push(Variable {
                    vr: d.vr,
                    name: d.name,
                    description: d.description.into(),
                    ty: d.ty,
                    causality: Causality::Parameter,
                    variability: Variability::Fixed,
                    start: Some(start),
                    depends_on: Vec::new(),
                });
                access.push(Some(d.access));
            }
        }
        let by_vr = vars.iter().enumerate().map(|(i, v)| (v.vr, i)).collect();
        Self {
            vars,
            access,
            by_vr,
        }
    }

    /// The variable with value reference `vr` and its index.
    pub fn get(&self, vr: u32) -> Option<(usize, &Variable)> {
        self.by_vr.get(&vr).map(|&i| (i, &self.vars[i]))
    }

    pub(crate) fn access(&self, index: usize) -> Option<Access> {
        self.access.get(index).copied().flatten()
    }

    /// The value references of the parameters, in order.
    pub(crate) fn parameters(&self) -> impl Iterator<Item = (usize, &Variable)> {
        self.vars
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Parameter)
    }

    /// The enumeration types used by the variables (each once).
    pub fn enum_types(&self) -> Vec<&'static EnumType> {
        let mut out: Vec<&'static EnumType> = Vec::new();
        for v in &self.vars {
            if let VarType::Enumeration(t) = v.ty {
                if !out.iter().any(|o| o.name == t.name) {
                    out.push(t);
                }
            }
        }
        out
    }
}
