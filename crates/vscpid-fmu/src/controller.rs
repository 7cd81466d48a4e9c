//! The controller part: one `[[controllers]]` law of the scenario, sampled at the communication
//! step.
//!
//! At `fmi2DoStep(t, h)` the law is updated once with the inputs as set for `t` and `dt = h`;
//! its output (and term breakdown) is then the control held over `[t, t + h)`. A master that
//! steps the controller before the plant at each communication point (Gauss–Seidel) therefore
//! reproduces the library's sampled-data loop, which has no computation delay
//! (`vscpid_sim::runner`). Before the first step the outputs are the law's safe output (all 0,
//! no fault).

use vscpid_control::{ControlLaw, ControlOutput, Fault, TrackingSignals};
use vscpid_sim::scenario::{AntiWindupKind, ControllerSpec, DerivativeKind, SwitchingKind};
use vscpid_sim::ScenarioLaw;

use crate::variable::{
    Access, Causality, EnumType, ParamDef, Params, Value, VarType, Variability, Variable,
};

/// Value references of the controller part's inputs and outputs.
pub mod controller_vr {
    /// `reference_position` (first input; the others follow in `TrackingSignals` order).
    pub const FIRST_INPUT: u32 = 21;
    /// `u`.
    pub const U: u32 = 31;
    /// `pd_term`.
    pub const PD_TERM: u32 = 32;
    /// `integral_term`.
    pub const INTEGRAL_TERM: u32 = 33;
    /// `switching_term`.
    pub const SWITCHING_TERM: u32 = 34;
    /// `equivalent_term`.
    pub const EQUIVALENT_TERM: u32 = 35;
    /// `s`.
    pub const S: u32 = 36;
    /// `saturated` (Boolean).
    pub const SATURATED: u32 = 37;
    /// `fault` (Enumeration `Fault`).
    pub const FAULT: u32 = 38;
}

/// `Switching`: the switching function of VSPID, VSCPID and SMC.
pub static SWITCHING: EnumType = EnumType {
    name: "Switching",
    description: "Switching function of the variable structure term",
    items: &[
        ("sign", 1, "sign(s), the paper"),
        ("saturation", 2, "sat(s/width)"),
        ("tanh", 3, "tanh(s/width)"),
        ("smooth", 4, "s/(|s| + width)"),
    ],
};

/// `Derivative`: the PID's derivative source.
pub static DERIVATIVE: EnumType = EnumType {
    name: "Derivative",
    description: "Source of the PID's derivative term",
    items: &[
        ("measured_rate", 1, "e1' = e2 (measured velocity error)"),
        (
            "filtered",
            2,
            "filtered difference of e1, exact-ramp discretisation",
        ),
        ("filtered_tustin", 3, "filtered difference of e1, Tustin"),
    ],
};

/// `AntiWindup`: the PID's anti-windup.
pub static ANTI_WINDUP: EnumType = EnumType {
    name: "AntiWindup",
    description: "Anti-windup of the PID's integrator",
    items: &[
        ("none", 1, "integrate unconditionally"),
        (
            "back_calculation",
            2,
            "back-calculation with tracking_time_s",
        ),
        ("conditional", 3, "conditional integration (clamping)"),
    ],
};

/// `Fault`: why an update fell back to the safe output.
pub static FAULT: EnumType = EnumType {
    name: "Fault",
    description: "Why the controller output its safe value (0)",
    items: &[
        ("none", 1, "no fault"),
        ("non_finite_input", 2, "an input was NaN or infinite"),
        ("invalid_dt", 3, "the step size was not finite and positive"),
    ],
};

/// The FMI value of a fault.
pub fn fault_value(f: Fault) -> i32 {
    match f {
        Fault::None => 1,
        Fault::NonFiniteInput => 2,
        Fault::InvalidDt => 3,
        _ => 0,
    }
}

/// `"mm"` or `"m"`: the unit of `u` for the scenario's `[controller] output_unit`.
pub fn output_unit_name(p: &Params) -> &'static str {
    p.scenario.controller.output_unit.symbol()
}

fn input(vr: u32, name: &str, unit: &'static str, description: &str) -> Variable {
    Variable {
        vr,
        name: name.into(),
        description: description.into(),
        ty: VarType::Real { unit },
        causality: Causality::Input,
        variability: Variability::Continuous,
        start: Some(Value::Real(0.0)),
        depends_on: Vec::new(),
    }
}

fn output(vr: u32, name: &str, ty: VarType, description: &str) -> Variable {
    Variable {
        vr,
        name: name.into(),
        description: description.into(),
        ty,
        causality: Causality::Output,
        variability: Variability::Discrete,
        start: None,
        depends_on: Vec::new(),
    }
}

/// The controller part's inputs and outputs (`u` and the terms in `unit`, `"mm"` or `"m"`).
pub(crate) fn io(unit: &'static str) -> Vec<Variable> {
    use controller_vr::*;
    let r = |u| VarType::Real { unit: u };
    let names = [
        ("reference_position", "m", "Reference position x1d"),
        ("reference_velocity", "m/s", "Reference velocity x2d"),
        (
            "reference_acceleration",
            "m/s2",
            "Reference acceleration x3d",
        ),
        (
            "reference_jerk",
            "m/s3",
            "Reference jerk x3d' (SMC's equivalent control only)",
        ),
        ("position", "m", "Measured or estimated position x1 = y"),
        ("velocity", "m/s", "Measured or estimated velocity x2 = y'"),
        (
            "acceleration",
            "m/s2",
            "Measured or estimated acceleration x3 = y''",
        ),
    ];
    let mut v: Vec<Variable> = names
        .iter()
        .zip(FIRST_INPUT..)
        .map(|(&(n, unit, d), vr)| input(vr, n, unit, d))
        .collect();
    v.extend([
        output(
            U,
            "u",
            r(unit),
            "Control output after limits, held over [t, t+h)",
        ),
        output(PD_TERM, "pd_term", r(unit), "Linear part -(Kp e1 + Kd e1')"),
        output(
            INTEGRAL_TERM,
            "integral_term",
            r(unit),
            "Integral part (PID only)",
        ),
        output(
            SWITCHING_TERM,
            "switching_term",
            r(unit),
            "Variable structure part (-h sign(s) for VSCPID, eq. (8))",
        ),
        output(
            EQUIVALENT_TERM,
            "equivalent_term",
            r(unit),
            "Equivalent control (SMC only, eq. (7))",
        ),
        output(
            S,
            "s",
            r("m/s2"),
            "Sliding surface s = l1 e1 + l2 e2 + e3, eq. (5)",
        ),
        output(
            SATURATED,
            "saturated",
            VarType::Boolean,
            "The output limits were active",
        ),
        output(
            FAULT,
            "fault",
            VarType::Enumeration(&self::FAULT),
            "Fault of the last update",
        ),
    ]);
    v
}

fn spec(p: &mut Params) -> Option<&mut ControllerSpec> {
    let i = p.controller;
    p.scenario.controllers.get_mut(i)
}

macro_rules! gain {
    ($p:ident, $field:ident, [$($kind:ident),+]) => {{
        match spec($p)? {
            $(ControllerSpec::$kind(s) => Some(&mut s.$field),)+
            #[allow(unreachable_patterns)]
            _ => None,
        }
    }};
}

macro_rules! enum_access {
    ($p:ident, $set:ident, $field:ident, $ty:ident, [$($kind:ident),+], [$($variant:ident = $value:literal),+]) => {{
        let slot: &mut $ty = match spec($p)? {
            $(ControllerSpec::$kind(s) => &mut s.$field,)+
            #[allow(unreachable_patterns)]
            _ => return None,
        };
        if let Some(v) = $set {
            *slot = match v {
                $($value => $ty::$variant,)+
                _ => return None,
            };
        }
        #[allow(unreachable_patterns)]
        match *slot {
            $($ty::$variant => Some($value),)+
            _ => None,
        }
    }};
}

/// The parameters of the chosen law (those it does not have are left out) and the shared
/// output limits; names are the scenario keys `controllers[i].key`, `controller.min_u`, ….
pub(crate) fn param_defs(params: &Params) -> Vec<ParamDef> {
    let i = params.controller;
    let u = output_unit_name(params);
    let (per_m, per_m_s, s_per_m) = if u == "m" {
        ("m/m", "m/(m.s)", "m.s/m")
    } else {
        ("mm/m", "mm/(m.s)", "mm.s/m")
    };
    let real = |vr, key: &str, unit, description, f| ParamDef {
        vr,
        name: format!("controllers[{i}].{key}"),
        ty: VarType::Real { unit },
        description,
        access: Access::Real(f),
    };
    let en = |vr, key: &str, t: &'static EnumType, description, f| ParamDef {
        vr,
        name: format!("controllers[{i}].{key}"),
        ty: VarType::Enumeration(t),
        description,
        access: Access::Enum(f),
    };
    vec![
        real(1301, "kp", per_m, "Proportional gain Kp, eq. (8)", |p| {
            gain!(p, kp, [Pid, Vspid, Vscpid])
        }),
        real(1302, "ki", per_m_s, "Integral gain Ki (PID)", |p| {
            gain!(p, ki, [Pid])
        }),
        real(1303, "kd", s_per_m, "Derivative gain Kd, eq. (8)", |p| {
            gain!(p, kd, [Pid, Vspid, Vscpid])
        }),
        real(
            1304,
            "lambda1",
            "1/s2",
            "Sliding surface coefficient l1, eq. (5)",
            |p| gain!(p, lambda1, [Vspid, Vscpid, Smc]),
        ),
        real(
            1305,
            "lambda2",
            "1/s",
            "Sliding surface coefficient l2, eq. (5)",
            |p| gain!(p, lambda2, [Vspid, Vscpid, Smc]),
        ),
        real(1306, "h", u, "Switching gain h, eq. (8)", |p| {
            gain!(p, h, [Vspid, Vscpid, Smc])
        }),
        en(
            1307,
            "switching",
            &SWITCHING,
            "Switching function",
            |p, set| {
                enum_access!(
                    p,
                    set,
                    switching,
                    SwitchingKind,
                    [Vspid, Vscpid, Smc],
                    [Sign = 1, Saturation = 2, Tanh = 3, Smooth = 4]
                )
            },
        ),
        real(
            1308,
            "switching_width",
            "m/s2",
            "Width of the continuous switching functions",
            |p| gain!(p, switching_width, [Vspid, Vscpid, Smc]),
        ),
        en(
            1309,
            "derivative",
            &DERIVATIVE,
            "PID derivative source",
            |p, set| {
                enum_access!(
                    p,
                    set,
                    derivative,
                    DerivativeKind,
                    [Pid],
                    [MeasuredRate = 1, Filtered = 2, FilteredTustin = 3]
                )
            },
        ),
        real(
            1310,
            "derivative_time_constant_s",
            "s",
            "PID derivative filter time constant",
            |p| gain!(p, derivative_time_constant_s, [Pid]),
        ),
        en(
            1311,
            "anti_windup",
            &ANTI_WINDUP,
            "PID anti-windup",
            |p, set| {
                enum_access!(
                    p,
                    set,
                    anti_windup,
                    AntiWindupKind,
                    [Pid],
                    [None = 1, BackCalculation = 2, Conditional = 3]
                )
            },
        ),
        real(
            1312,
            "tracking_time_s",
            "s",
            "PID back-calculation tracking time",
            |p| gain!(p, tracking_time_s, [Pid]),
        ),
        ParamDef {
            vr: 1401,
            name: "controller.min_u".into(),
            ty: VarType::Real { unit: u },
            description: "Lower output limit",
            access: Access::Real(|p| Some(&mut p.scenario.controller.min_u)),
        },
        ParamDef {
            vr: 1402,
            name: "controller.max_u".into(),
            ty: VarType::Real { unit: u },
            description: "Upper output limit",
            access: Access::Real(|p| Some(&mut p.scenario.controller.max_u)),
        },
    ]
}

/// A running controller: the law (by value, so a snapshot is a copy), the last output, and
/// the updates since initialization (what a serialized state replays).
#[derive(Clone, Debug)]
pub(crate) struct ControllerCore {
    law: ScenarioLaw,
    pub(crate) output: ControlOutput<f64>,
    /// `(signals, dt)` of every update, in order.
    pub(crate) history: Vec<([f64; 7], f64)>,
}

/// The inputs as `TrackingSignals`, in the order of the input value references.
pub(crate) fn signals(x: &[f64; 7]) -> TrackingSignals<f64> {
    TrackingSignals {
        reference_position: x[0],
        reference_velocity: x[1],
        reference_acceleration: x[2],
        reference_jerk: x[3],
        position: x[4],
        velocity: x[5],
        acceleration: x[6],
    }
}

impl ControllerCore {
    pub(crate) fn new(law: ScenarioLaw) -> Self {
        Self {
            law,
            output: ControlOutput::safe(Fault::None),
            history: Vec::new(),
        }
    }

    /// One update with `inputs` and `dt`.
    pub(crate) fn update(&mut self, inputs: &[f64; 7], dt: f64) {
        self.output = self.law.update(&signals(inputs), dt);
        self.history.push((*inputs, dt));
    }

    pub(crate) fn output_value(&self, vr: u32) -> Option<Value> {
        use controller_vr::*;
        let o = &self.output;
        Some(match vr {
            U => Value::Real(o.u),
            PD_TERM => Value::Real(o.pd_term),
            INTEGRAL_TERM => Value::Real(o.integral_term),
            SWITCHING_TERM => Value::Real(o.switching_term),
            EQUIVALENT_TERM => Value::Real(o.equivalent_term),
            S => Value::Real(o.s),
            SATURATED => Value::Boolean(o.saturated),
            FAULT => Value::Integer(fault_value(o.fault)),
            _ => return None,
        })
    }
}
