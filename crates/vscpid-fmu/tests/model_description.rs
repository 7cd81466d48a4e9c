//! `modelDescription.xml`: well-formed, FMI 2.0's rules on causality/variability/initial, every
//! Real with a declared unit, `ModelStructure` complete, parameters named by their scenario keys
//! with the scenario's values as start values.

use std::collections::{BTreeMap, BTreeSet};

use vscpid_fmu::{FmuConfig, Part};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{builtin, Scenario};

fn scenario(model: PlantModelKind) -> Scenario {
    let mut s = builtin("paper-dynamic").unwrap();
    s.plant.model = model;
    s
}

fn all_configs() -> Vec<(String, FmuConfig)> {
    let mut out = Vec::new();
    for model in [PlantModelKind::Paper, PlantModelKind::Twochamber] {
        let s = scenario(model);
        out.push((
            format!("plant {model:?}"),
            FmuConfig::new(&s, Part::Plant, None).unwrap(),
        ));
        for c in ["PID", "VSPID", "VSCPID"] {
            for part in [Part::Controller, Part::Loop] {
                out.push((
                    format!("{} {model:?} {c}", part.name()),
                    FmuConfig::new(&s, part, Some(c)).unwrap(),
                ));
            }
        }
    }
    out
}

/// The value at a scenario key path such as `plant.paper.mass_kg` or `controllers[2].kp`.
fn lookup<'a>(root: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut v = root;
    for part in path.split('.') {
        if let Some((name, index)) = part.strip_suffix(']').and_then(|p| p.split_once('[')) {
            v = v.get(name)?.get(index.parse::<usize>().ok()?)?;
        } else {
            v = v.get(part)?;
        }
    }
    Some(v)
}

#[test]
fn every_model_description_follows_fmi_2_0() {
    for (label, config) in all_configs() {
        let xml = config.model_description();
        let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{label}: {e}"));
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "fmiModelDescription");
        assert_eq!(root.attribute("fmiVersion"), Some("2.0"), "{label}");
        assert_eq!(root.attribute("guid"), Some(config.guid().as_str()));
        let cs = root
            .children()
            .find(|n| n.has_tag_name("CoSimulation"))
            .unwrap();
        assert_eq!(
            cs.attribute("modelIdentifier"),
            Some(config.part.model_identifier())
        );
        for flag in [
            "canGetAndSetFMUstate",
            "canSerializeFMUstate",
            "canHandleVariableCommunicationStepSize",
        ] {
            assert_eq!(cs.attribute(flag), Some("true"), "{label} {flag}");
        }
        assert_eq!(cs.attribute("providesDirectionalDerivative"), Some("false"));

        let units: BTreeSet<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("Unit"))
            .map(|n| n.attribute("name").unwrap())
            .collect();
        let enums: BTreeSet<&str> = root
            .descendants()
            .filter(|n| n.has_tag_name("SimpleType"))
            .map(|n| n.attribute("name").unwrap())
            .collect();
        let vars: Vec<roxmltree::Node> = root
            .descendants()
            .filter(|n| n.has_tag_name("ScalarVariable"))
            .collect();
        assert!(!vars.is_empty());
        let mut vrs = BTreeSet::new();
        let mut names = BTreeSet::new();
        let mut outputs = Vec::new();
        let mut inputs = BTreeSet::new();
        let mut calculated = Vec::new();
        for (i, v) in vars.iter().enumerate() {
            let name = v.attribute("name").unwrap();
            assert!(names.insert(name), "{label}: duplicate name {name}");
            let vr: u32 = v.attribute("valueReference").unwrap().parse().unwrap();
            assert!(vrs.insert(vr), "{label}: duplicate value reference {vr}");
            let causality = v.attribute("causality").unwrap();
            let variability = v.attribute("variability").unwrap();
            let initial = v.attribute("initial");
            let ty = v.children().find(|n| n.is_element()).unwrap();
            let start = ty.attribute("start");
            // FMI 2.0 §2.2.7, table of causality × variability and the allowed `initial`.
            match causality {
                "parameter" => {
                    assert!(matches!(variability, "fixed" | "tunable"), "{label} {name}");
                    assert_eq!(initial, Some("exact"), "{label} {name}");
                    assert!(start.is_some(), "{label} {name}: a parameter needs a start");
                }
                "input" => {
                    assert!(
                        matches!(variability, "continuous" | "discrete"),
                        "{label} {name}"
                    );
                    assert_eq!(initial, None, "{label} {name}");
                    assert!(start.is_some(), "{label} {name}: an input needs a start");
                    inputs.insert(i + 1);
                }
                "output" => {
                    assert!(
                        matches!(variability, "continuous" | "discrete"),
                        "{label} {name}"
                    );
                    assert_eq!(initial, Some("calculated"), "{label} {name}");
                    assert!(start.is_none(), "{label} {name}: calculated has no start");
                    outputs.push(i + 1);
                    calculated.push(i + 1);
                }
                other => panic!("{label} {name}: causality {other}"),
            }
            match ty.tag_name().name() {
                "Real" => {
                    let unit = ty
                        .attribute("unit")
                        .unwrap_or_else(|| panic!("{label}: Real {name} has no unit"));
                    assert!(
                        units.contains(unit),
                        "{label}: {name}'s unit {unit} is undefined"
                    );
                    if let Some(s) = start {
                        assert!(s.parse::<f64>().unwrap().is_finite(), "{label} {name}");
                    }
                }
                "Enumeration" => {
                    let t = ty.attribute("declaredType").unwrap();
                    assert!(enums.contains(t), "{label}: {name}'s type {t} is undefined");
                }
                "Integer" | "Boolean" => {}
                other => panic!("{label} {name}: type {other}"),
            }
        }
        let structure = root
            .children()
            .find(|n| n.has_tag_name("ModelStructure"))
            .unwrap();
        let list = |tag: &str| -> Vec<(usize, Option<String>)> {
            structure
                .children()
                .find(|n| n.has_tag_name(tag))
                .map(|l| {
                    l.children()
                        .filter(|n| n.has_tag_name("Unknown"))
                        .map(|u| {
                            (
                                u.attribute("index").unwrap().parse().unwrap(),
                                u.attribute("dependencies").map(str::to_string),
                            )
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        let listed: Vec<usize> = list("Outputs").iter().map(|(i, _)| *i).collect();
        assert_eq!(
            listed, outputs,
            "{label}: Outputs must list every output, in order"
        );
        for (i, deps) in list("Outputs") {
            let deps = deps.unwrap_or_else(|| panic!("{label}: output {i} without dependencies"));
            for d in deps.split_whitespace() {
                let d: usize = d.parse().unwrap();
                assert!(
                    inputs.contains(&d),
                    "{label}: output {i} depends on non-input {d}"
                );
            }
        }
        let initial: Vec<usize> = list("InitialUnknowns").iter().map(|(i, _)| *i).collect();
        assert_eq!(initial, calculated, "{label}: InitialUnknowns");
    }
}

#[test]
fn units_are_their_si_definitions() {
    // Independent of the table: the SI expression of each derived unit (BIPM SI brochure).
    let config = FmuConfig::new(&scenario(PlantModelKind::Twochamber), Part::Plant, None).unwrap();
    let xml = config.model_description();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let mut got = BTreeMap::new();
    for u in doc.descendants().filter(|n| n.has_tag_name("Unit")) {
        let b = u.children().find(|n| n.has_tag_name("BaseUnit")).unwrap();
        let e = |k| {
            b.attribute(k)
                .map_or(0, |v: &str| v.parse::<i32>().unwrap())
        };
        got.insert(u.attribute("name").unwrap(), (e("kg"), e("m"), e("s")));
    }
    for (name, kg_m_s) in [
        ("Pa", (1, -1, -2)),
        ("N", (1, 1, -2)),
        ("N/m", (1, 0, -2)),
        ("N.s/m", (1, 0, -1)),
        ("kg/m3", (1, -3, 0)),
        ("m3/(s.Pa)", (-1, 4, 1)),
        ("m/s2", (0, 1, -2)),
        ("N/s", (1, 1, -3)),
    ] {
        assert_eq!(got.get(name), Some(&kg_m_s), "{name}");
    }
}

#[test]
fn parameters_are_scenario_keys_with_the_scenario_values() {
    for (label, config) in all_configs() {
        let toml: toml::Value = toml::from_str(&config.scenario.to_toml_string()).unwrap();
        let table = config.variables();
        let mut checked = 0;
        for v in table
            .vars
            .iter()
            .filter(|v| v.causality == vscpid_fmu::variable::Causality::Parameter)
        {
            if v.name == "rk4_substeps_per_step" {
                continue;
            }
            let at = lookup(&toml, &v.name)
                .unwrap_or_else(|| panic!("{label}: {} is not a scenario key", v.name));
            match v.start {
                Some(vscpid_fmu::variable::Value::Real(x)) => {
                    assert_eq!(at.as_float(), Some(x), "{label} {}", v.name);
                }
                Some(vscpid_fmu::variable::Value::Boolean(b)) => {
                    assert_eq!(at.as_bool(), Some(b), "{label} {}", v.name);
                }
                Some(vscpid_fmu::variable::Value::Integer(n)) => {
                    if let Some(i) = at.as_integer() {
                        assert_eq!(i, i64::from(n), "{label} {}", v.name);
                    } else {
                        // An enumeration: the item's name is the scenario's string.
                        let vscpid_fmu::variable::VarType::Enumeration(t) = v.ty else {
                            panic!("{label} {}", v.name)
                        };
                        let item = t.items.iter().find(|(_, x, _)| *x == n).unwrap().0;
                        assert_eq!(at.as_str(), Some(item), "{label} {}", v.name);
                    }
                }
                None => panic!("{label} {}: no start", v.name),
            }
            checked += 1;
        }
        assert!(checked >= 3, "{label}: {checked}");
    }
}

/// Plant-section fields that are deliberately not FMU parameters, with the reason (also in
/// `docs/fmu.md`, "Parameters"). Each must still be a field of its section (checked below), so
/// the list cannot go stale.
const NOT_PARAMETERS: &[(&str, &str)] = &[(
    "plant.paper.divergence_bound_m",
    "a bound of the simulator's run classification (vscpid_sim::outcome), not used by \
     eq. (1)-(4); no FMU part classifies runs",
)];

#[test]
fn the_plant_part_lists_every_field_of_its_plant_section() {
    for model in [PlantModelKind::Paper, PlantModelKind::Twochamber] {
        let config = FmuConfig::new(&scenario(model), Part::Plant, None).unwrap();
        let toml: toml::Value = toml::from_str(&config.scenario.to_toml_string()).unwrap();
        let section = match model {
            PlantModelKind::Paper => "paper",
            PlantModelKind::Twochamber => "twochamber",
        };
        let names: BTreeSet<String> = config
            .variables()
            .vars
            .iter()
            .map(|v| v.name.clone())
            .collect();
        let fields = toml["plant"][section].as_table().unwrap();
        for (excluded, why) in NOT_PARAMETERS {
            if let Some(key) = excluded.strip_prefix(&format!("plant.{section}.")) {
                assert!(fields.contains_key(key), "{excluded}: no longer a field");
                assert!(!names.contains(*excluded), "{excluded} is excluded ({why})");
            }
        }
        for (key, value) in fields {
            if let Some(sub) = value.as_table() {
                for (k, _) in sub.iter().filter(|(k, _)| *k != "kind") {
                    let name = format!("plant.{section}.{key}.{k}");
                    assert!(names.contains(&name), "{name} is not a parameter");
                }
            } else {
                let name = format!("plant.{section}.{key}");
                if NOT_PARAMETERS.iter().any(|(n, _)| *n == name) {
                    continue;
                }
                assert!(names.contains(&name), "{name} is not a parameter");
            }
        }
    }
}
