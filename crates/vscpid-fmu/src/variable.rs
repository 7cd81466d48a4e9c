//! One model variable and its parts (value reference, name, type and unit, causality,
//! variability, start value), and a parameter's link to the scenario key it sets ([`Params`]).
//! [`crate::vars`] lists the variables of each part.

use vscpid_sim::Scenario;

/// A variable's causality (FMI 2.0 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the environment before/at initialization.
    Parameter,
    /// Set by the environment at communication points.
    Input,
    /// Computed by the FMU.
    Output,
}

/// A variable's variability (FMI 2.0 §2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Settable before and during initialization only (a "tunable at initialization" parameter).
    Fixed,
    /// Changes only at communication points.
    Discrete,
    /// May change at any time.
    Continuous,
}

/// An enumeration type (`TypeDefinitions/SimpleType/Enumeration`).
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    /// Type name.
    pub name: &'static str,
    /// Description.
    pub description: &'static str,
    /// Items: name, value, description.
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// The type of a variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    /// `Real` with its unit (a name from [`crate::units::UNITS`]).
    Real {
        /// Unit name.
        unit: &'static str,
    },
    /// `Integer` in `[min, max]`.
    Integer {
        /// Smallest allowed value.
        min: i32,
        /// Largest allowed value.
        max: i32,
    },
    /// `Boolean`.
    Boolean,
    /// `Enumeration` of a declared type (read and written with the integer functions).
    Enumeration(&'static EnumType),
}

/// A value of one variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// Real.
    Real(f64),
    /// Integer or enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
}

/// One model variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Value reference.
    pub vr: u32,
    /// Name (structured naming: the scenario key path for parameters).
    pub name: String,
    /// Description.
    pub description: String,
    /// Type (and unit).
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Start value (`None` for outputs with `initial = "calculated"`).
    pub start: Option<Value>,
    /// For outputs: the value references of the inputs it depends on directly (direct
    /// feedthrough); empty when it depends on none.
    pub depends_on: Vec<u32>,
}

impl Variable {
    /// `"exact"`, `"calculated"` or `None` (inputs: no `initial` attribute).
    pub fn initial(&self) -> Option<&'static str> {
        match (self.causality, self.start) {
            (Causality::Input, _) => None,
            (Causality::Parameter, _) => Some("exact"),
            (Causality::Output, Some(_)) => Some("exact"),
            (Causality::Output, None) => Some("calculated"),
        }
    }
}

/// The values a parameter can set: the scenario (a parameter is a scenario key), the controller
/// index and, for the plant part, the RK4 substeps per communication step.
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The scenario with the parameters applied (for the plant part: its true plant, the
    /// `[uncertainty]` factors already applied to the plant section and reset to 1).
    pub scenario: Scenario,
    /// The controller (index into `scenario.controllers`) of the controller and loop parts.
    pub controller: usize,
    /// Plant part: RK4 steps per communication step.
    pub plant_substeps: usize,
}

/// How a parameter reads and writes its value inside [`Params`] (`None`: it does not exist for
/// this scenario, e.g. a gain the chosen law does not have).
#[derive(Clone, Copy)]
pub(crate) enum Access {
    Real(fn(&mut Params) -> Option<&mut f64>),
    Bool(fn(&mut Params) -> Option<&mut bool>),
    Count(fn(&mut Params) -> Option<&mut usize>),
    Enum(fn(&mut Params, Option<i32>) -> Option<i32>),
}

impl std::fmt::Debug for Access {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Real(_) => "Real",
            Self::Bool(_) => "Bool",
            Self::Count(_) => "Count",
            Self::Enum(_) => "Enum",
        })
    }
}

impl Access {
    /// Reads the value (`None` if the parameter does not exist for `p`).
    pub(crate) fn get(&self, p: &mut Params) -> Option<Value> {
        match self {
            Self::Real(f) => f(p).map(|v| Value::Real(*v)),
            Self::Bool(f) => f(p).map(|v| Value::Boolean(*v)),
            Self::Count(f) => f(p).map(|v| Value::Integer(i32::try_from(*v).unwrap_or(i32::MAX))),
            Self::Enum(f) => f(p, None).map(Value::Integer),
        }
    }
}

/// A parameter definition before it is checked against a scenario.
pub(crate) struct ParamDef {
    pub vr: u32,
    pub name: String,
    pub ty: VarType,
    pub description: &'static str,
    pub access: Access,
}
