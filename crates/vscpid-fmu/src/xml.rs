//! `modelDescription.xml` (FMI 2.0 Co-Simulation) of an FMU.

use std::fmt::Write;

use crate::config::{FmuConfig, Part};
use crate::log::CATEGORIES;
use crate::units;
use crate::variable::{Causality, Value, VarType, Variability};
use crate::vars::VarTable;

/// Escapes `s` for an XML attribute value.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\r' | '\t' => out.push(' '),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// A real number in XML Schema `double` syntax (shortest round trip).
fn real(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else if v.is_nan() {
        "NaN".into()
    } else if v > 0.0 {
        "INF".into()
    } else {
        "-INF".into()
    }
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn plant_model_name(s: &vscpid_sim::Scenario) -> &'static str {
    match s.plant.model {
        vscpid_sim::scenario::PlantModelKind::Paper => "paper",
        vscpid_sim::scenario::PlantModelKind::Twochamber => "twochamber",
    }
}

/// Whether the part declares `canGetAndSetFMUstate` and `canSerializeFMUstate` (every part).
pub const CAN_GET_SET_STATE: bool = true;

/// The model description of `config` with the variables of `table`.
pub(crate) fn render(config: &FmuConfig, table: &VarTable) -> String {
    let s = &config.scenario;
    let part = config.part;
    let controller_name = config
        .controller
        .and_then(|i| s.controllers.get(i))
        .map(|c| c.name());
    let model_name = match (&controller_name, part) {
        (Some(c), _) => format!("{} {} {c}", s.name, part.name()),
        (None, _) => format!("{} {}", s.name, part.name()),
    };
    let description = match part {
        Part::Plant => format!(
            "vscpid plant ({} model) of scenario {}: spool command and load in, piston motion \
             and pressures out",
            plant_model_name(s),
            s.name
        ),
        Part::Controller => format!(
            "vscpid controller {} of scenario {}, sampled at the communication step",
            controller_name.clone().unwrap_or_default(),
            s.name
        ),
        Part::Loop => format!(
            "vscpid closed loop of scenario {} with controller {} ({} plant model): outputs \
             are the CSV columns of `vscpid run`",
            s.name,
            controller_name.clone().unwrap_or_default(),
            plant_model_name(s)
        ),
    };
    let mut x = String::with_capacity(32 * 1024);
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{}\" description=\"{}\" \
         generationTool=\"vscpid {}\" version=\"{}\" license=\"MIT OR Apache-2.0\" \
         variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        escape(&model_name),
        config.guid(),
        escape(&description),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" \
         canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" \
         maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" \
         canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" \
         canGetAndSetFMUstate=\"{CAN_GET_SET_STATE}\" canSerializeFMUstate=\"{CAN_GET_SET_STATE}\" \
         providesDirectionalDerivative=\"false\"/>",
        part.model_identifier()
    );
    // Units, each once, in the order of `units::UNITS`.
    let used: Vec<&units::Unit> = units::UNITS
        .iter()
        .filter(|u| {
            table
                .vars
                .iter()
                .any(|v| matches!(v.ty, VarType::Real { unit } if unit == u.name))
        })
        .collect();
    x.push_str("  <UnitDefinitions>\n");
    for u in used {
        let mut attrs = String::new();
        for (k, e) in [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)] {
            if e != 0 {
                let _ = write!(attrs, " {k}=\"{e}\"");
            }
        }
        if u.factor != 1.0 {
            let _ = write!(attrs, " factor=\"{}\"", real(u.factor));
        }
        let _ = writeln!(
            x,
            "    <Unit name=\"{}\">\n      <BaseUnit{attrs}/>\n    </Unit>",
            escape(u.name)
        );
    }
    x.push_str("  </UnitDefinitions>\n");
    let enums = table.enum_types();
    if !enums.is_empty() {
        x.push_str("  <TypeDefinitions>\n");
        for t in enums {
            let _ = writeln!(
                x,
                "    <SimpleType name=\"{}\" description=\"{}\">\n      <Enumeration>",
                t.name,
                escape(t.description)
            );
            for (name, value, d) in t.items {
                let _ = writeln!(
                    x,
                    "        <Item name=\"{name}\" value=\"{value}\" description=\"{}\"/>",
                    escape(d)
                );
            }
            x.push_str("      </Enumeration>\n    </SimpleType>\n");
        }
        x.push_str("  </TypeDefinitions>\n");
    }
    x.push_str("  <LogCategories>\n");
    for (name, d) in CATEGORIES {
        let _ = writeln!(
            x,
            "    <Category name=\"{name}\" description=\"{}\"/>",
            escape(d)
        );
    }
    x.push_str("  </LogCategories>\n");
    let _ = writeln!(
        x,
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" stepSize=\"{}\"/>",
        real(s.duration_s),
        real(1.0 / s.sample.rate_hz)
    );
    x.push_str("  <ModelVariables>\n");
    for (i, v) in table.vars.iter().enumerate() {
        let _ = write!(
            x,
            "    <!-- index {} -->\n    <ScalarVariable name=\"{}\" valueReference=\"{}\" \
             description=\"{}\" causality=\"{}\" variability=\"{}\"",
            i + 1,
            escape(&v.name),
            v.vr,
            escape(&v.description),
            causality(v.causality),
            variability(v.variability)
        );
        if let Some(initial) = v.initial() {
            // `exact` is the default for parameters; written anyway for readers.
            let _ = write!(x, " initial=\"{initial}\"");
        }
        x.push_str(">\n      ");
        let start = |x: &mut String| match v.start {
            Some(Value::Real(r)) => {
                let _ = write!(x, " start=\"{}\"", real(r));
            }
            Some(Value::Integer(n)) => {
                let _ = write!(x, " start=\"{n}\"");
            }
            Some(Value::Boolean(b)) => {
                let _ = write!(x, " start=\"{b}\"");
            }
            None => {}
        };
        match v.ty {
            VarType::Real { unit } => {
                let _ = write!(x, "<Real unit=\"{}\"", escape(unit));
                start(&mut x);
                x.push_str("/>");
            }
            VarType::Integer { min, max } => {
                let _ = write!(x, "<Integer min=\"{min}\" max=\"{max}\"");
                start(&mut x);
                x.push_str("/>");
            }
            VarType::Boolean => {
                x.push_str("<Boolean");
                start(&mut x);
                x.push_str("/>");
            }
            VarType::Enumeration(t) => {
                let _ = write!(x, "<Enumeration declaredType=\"{}\"", t.name);
                start(&mut x);
                x.push_str("/>");
            }
        }
        x.push_str("\n    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let index_of = |vr: u32| table.get(vr).map(|(i, _)| i + 1);
    let outputs: Vec<(usize, &crate::variable::Variable)> = table
        .vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .collect();
    x.push_str("    <Outputs>\n");
    for (i, v) in &outputs {
        let deps: Vec<String> = v
            .depends_on
            .iter()
            .filter_map(|&vr| index_of(vr))
            .map(|i| i.to_string())
            .collect();
        let kinds = vec!["dependent"; deps.len()].join(" ");
        if deps.is_empty() {
            let _ = writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1);
        } else {
            let _ = writeln!(
                x,
                "      <Unknown index=\"{}\" dependencies=\"{}\" dependenciesKind=\"{kinds}\"/>",
                i + 1,
                deps.join(" ")
            );
        }
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for (i, v) in &outputs {
        if v.initial() == Some("calculated") {
            // No `dependencies`: an initial value may depend on every parameter and input.
            let _ = writeln!(x, "      <Unknown index=\"{}\"/>", i + 1);
        }
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
