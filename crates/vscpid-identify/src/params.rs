//! The fitted parameters: scenario keys (as `docs/scenarios.md` spells them), their bounds and
//! starts, and the bounded transformation the optimiser works in.
//!
//! A key is a path into the scenario's TOML (`plant.twochamber.bulk_modulus_pa`,
//! `plant.twochamber.valve_dynamics.natural_frequency_rad_s`, `plant.paper.mass_kg`); it must
//! name a number of the scenario's plant model. The values are written into the scenario's
//! TOML tree and the scenario is rebuilt from it, so a fitted model is exactly the one every
//! other command builds from `identified.toml`.
//!
//! The optimiser sees each parameter as an unbounded internal coordinate `q`: the bounded
//! coordinate `c` (`ln p` for a parameter whose lower bound is positive, `p` otherwise) is
//! `c = a + (b − a)(sin q + 1)/2` on `[a, b]`, the transformation of MINUIT and lmfit. Standard
//! errors are computed in `p` directly, not through this transformation.

use std::collections::BTreeMap;

use vscpid_sim::scenario::{PlantModelKind, Scenario};

use crate::error::{did_you_mean, IdentifyError};

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct FitParameter {
    /// The scenario key.
    pub key: String,
    /// Its SI unit (from the key's name).
    pub unit: &'static str,
    /// The start value (the scenario's value unless `--start` gives one).
    pub start: f64,
    /// Lower bound, `>= 0`.
    pub lower: f64,
    /// Upper bound, `> lower`.
    pub upper: f64,
    /// Whether the bounded coordinate is `ln p` (lower bound `> 0`) or `p`.
    pub log_scale: bool,
}

impl FitParameter {
    /// The parameter `key` started at `start` within `[lower, upper]`, on a logarithmic
    /// coordinate when `lower > 0`; its unit from the key's name ([`unit_of_key`]).
    ///
    /// # Errors
    /// What is wrong with the values, for the caller to report under the key: bounds that are
    /// not finite with `0 <= lower < upper`, or a start outside them.
    pub fn try_new(key: &str, start: f64, lower: f64, upper: f64) -> Result<Self, String> {
        if !(lower.is_finite() && upper.is_finite() && lower >= 0.0 && lower < upper) {
            return Err(format!("bounds {lower}:{upper}: finite with 0 <= LO < HI"));
        }
        if !(lower..=upper).contains(&start) {
            return Err(format!(
                "the start {start} lies outside the bounds {lower}:{upper}"
            ));
        }
        Ok(Self {
            key: key.to_string(),
            unit: unit_of_key(key),
            start,
            lower,
            upper,
            log_scale: lower > 0.0,
        })
    }

    /// The bounded coordinate of `p`.
    fn coordinate(&self, p: f64) -> f64 {
        if self.log_scale {
            p.ln()
        } else {
            p
        }
    }

    fn coordinate_bounds(&self) -> (f64, f64) {
        (self.coordinate(self.lower), self.coordinate(self.upper))
    }

    /// The internal coordinate of `p` (inside the bounds), in `[2π − π/2, 2π + π/2]`: the
    /// transformation is 2π-periodic, and keeping the coordinates away from 0 keeps the
    /// optimiser's relative step tests (`‖Δq‖ <= xtol·‖q‖`) meaningful when a start lies at
    /// the middle of its bounds.
    pub fn to_internal(&self, p: f64) -> f64 {
        let (a, b) = self.coordinate_bounds();
        let u = (2.0 * (self.coordinate(p) - a) / (b - a) - 1.0).clamp(-1.0, 1.0);
        u.asin() + 2.0 * std::f64::consts::PI
    }

    /// The parameter value of the internal coordinate `q`.
    pub fn from_internal(&self, q: f64) -> f64 {
        let (a, b) = self.coordinate_bounds();
        let c = a + (b - a) * (q.sin() + 1.0) / 2.0;
        let p = if self.log_scale { c.exp() } else { c };
        p.clamp(self.lower, self.upper)
    }

    /// Whether `p` lies within 0.1 % of the bounded range of a bound.
    pub fn at_bound(&self, p: f64) -> bool {
        let (a, b) = self.coordinate_bounds();
        let c = self.coordinate(p.max(self.lower));
        (c - a) <= 1e-3 * (b - a) || (b - c) <= 1e-3 * (b - a)
    }
}

/// The unit of a key, from its name's suffix.
pub fn unit_of_key(key: &str) -> &'static str {
    let last = key.rsplit('.').next().unwrap_or(key);
    const SUFFIXES: [(&str, &str); 16] = [
        ("_m3_per_s_pa", "m³/(s·Pa)"),
        ("_n_s_per_m", "N·s/m"),
        ("_kg_per_m3", "kg/m³"),
        ("_n_per_m", "N/m"),
        ("_rad_s", "rad/s"),
        ("_m_s", "m/s"),
        ("_pa", "Pa"),
        ("_m3", "m³"),
        ("_m2", "m²"),
        ("_kg", "kg"),
        ("_hz", "Hz"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("coefficient", "-"),
        ("ratio", "-"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| last.ends_with(s))
        .map_or("-", |(_, u)| u)
}

/// Default bounds of a key starting at `start`: `[start/100, 100·start]` for a positive
/// start (a coefficient `<= 1`, a damping ratio `<= 10`), `[0, typical maximum]` for a start
/// of zero.
fn default_bounds(key: &str, start: f64) -> (f64, f64) {
    let last = key.rsplit('.').next().unwrap_or(key);
    if start > 0.0 {
        let mut hi = start * 100.0;
        if last == "discharge_coefficient" {
            hi = hi.min(1.0);
        }
        if last == "damping_ratio" {
            hi = hi.min(10.0);
        }
        return (start / 100.0, hi.max(start * 1.000_001));
    }
    let hi = match last {
        k if k.ends_with("_friction_n") => 1e4,
        k if k.ends_with("_m3_per_s_pa") => 1e-10,
        "laminar_pressure_pa" => 1e6,
        "viscous_damping_n_s_per_m" => 1e5,
        "stiffness_n_per_m" => 1e7,
        _ => 1.0,
    };
    (0.0, hi)
}

/// The fitted parameters of one identification, and the scenario they are written into.
#[derive(Clone, Debug)]
pub struct ParameterSpace {
    base: toml::Value,
    base_dir: Option<std::path::PathBuf>,
    params: Vec<FitParameter>,
}

/// The scenario key prefix of the model's parameters.
pub fn plant_prefix(model: PlantModelKind) -> &'static str {
    match model {
        PlantModelKind::Paper => "plant.paper",
        PlantModelKind::Twochamber => "plant.twochamber",
    }
}

/// Every numeric key below `value`, as dotted paths from `prefix`.
fn numeric_keys(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
    if let toml::Value::Table(t) = value {
        for (k, v) in t {
            let path = format!("{prefix}.{k}");
            match v {
                toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path),
                toml::Value::Table(_) => numeric_keys(v, &path, out),
                _ => {}
            }
        }
    }
}

fn lookup<'a>(value: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(value, |v, part| v.get(part))
}

fn lookup_mut<'a>(value: &'a mut toml::Value, key: &str) -> Option<&'a mut toml::Value> {
    key.split('.').try_fold(value, |v, part| v.get_mut(part))
}

impl ParameterSpace {
    /// The parameters `keys` of `scenario`'s plant, with `bounds` and `starts` where given.
    ///
    /// # Errors
    /// [`IdentifyError::Key`] for no key, a repeated key, a key that is not a number of the
    /// scenario's plant model (naming the model, the nearest key and the prefix to use), a
    /// bound or start given for a key that is not fitted, bounds that are not finite with
    /// `0 <= lower < upper`, or a start outside its bounds.
    pub fn new(
        scenario: &Scenario,
        keys: &[String],
        bounds: &BTreeMap<String, (f64, f64)>,
        starts: &BTreeMap<String, f64>,
    ) -> Result<Self, IdentifyError> {
        if keys.is_empty() {
            return Err(IdentifyError::key(
                "--fit",
                "no parameter to fit: name at least one scenario key, e.g. plant.twochamber.bulk_modulus_pa",
            ));
        }
        let base = toml::Value::try_from(scenario).map_err(|e| {
            IdentifyError::key("scenario", format!("cannot be written as TOML: {e}"))
        })?;
        let model = scenario.plant.model;
        let prefix = plant_prefix(model);
        let mut available = Vec::new();
        if let Some(v) = lookup(&base, prefix) {
            numeric_keys(v, prefix, &mut available);
        }
        let mut params: Vec<FitParameter> = Vec::new();
        for key in keys {
            let key = key.trim();
            if params.iter().any(|p| p.key == key) {
                return Err(IdentifyError::key(key, "named twice in --fit"));
            }
            if !key.starts_with(&format!("{prefix}.")) {
                let other = match model {
                    PlantModelKind::Paper => "plant.twochamber.",
                    PlantModelKind::Twochamber => "plant.paper.",
                };
                let why = if key.starts_with(other) {
                    format!(
                        "the scenario's plant is `{}` ([plant] model), which does not have this parameter; its keys start with {prefix}.",
                        model_name(model)
                    )
                } else {
                    format!("not a plant parameter: fitted keys start with {prefix}.")
                };
                return Err(IdentifyError::key(
                    key,
                    format!(
                        "{why}{}",
                        did_you_mean(key, available.iter().map(String::as_str))
                    ),
                ));
            }
            let start_default = match lookup(&base, key) {
                Some(toml::Value::Float(f)) => *f,
                Some(toml::Value::Integer(i)) => *i as f64,
                Some(_) => {
                    return Err(IdentifyError::key(
                        key,
                        "not a number: only numeric keys can be fitted",
                    ))
                }
                None => {
                    let hint = if key.contains(".valve_dynamics.") {
                        " (the valve dynamics' keys exist for the kind the scenario sets: time_constant_s for first_order, natural_frequency_rad_s and damping_ratio for second_order)"
                    } else {
                        ""
                    };
                    return Err(IdentifyError::key(
                        key,
                        format!(
                            "no such parameter of the {} plant{hint}{}",
                            model_name(model),
                            did_you_mean(key, available.iter().map(String::as_str))
                        ),
                    ));
                }
            };
            let start = starts.get(key).copied().unwrap_or(start_default);
            if !start.is_finite() || start < 0.0 {
                return Err(IdentifyError::key(
                    key,
                    format!("start {start}: a finite value >= 0"),
                ));
            }
            let (lower, upper) = bounds
                .get(key)
                .copied()
                .unwrap_or_else(|| default_bounds(key, start));
            params.push(
                FitParameter::try_new(key, start, lower, upper)
                    .map_err(|m| IdentifyError::key(key, m))?,
            );
        }
        for given in bounds.keys().chain(starts.keys()) {
            if !params.iter().any(|p| &p.key == given) {
                return Err(IdentifyError::key(
                    given,
                    format!(
                        "a bound or start for a key that is not fitted (--fit {}){}",
                        keys.join(","),
                        did_you_mean(given, keys.iter().map(String::as_str))
                    ),
                ));
            }
        }
        Ok(Self {
            base,
            base_dir: scenario.base_dir.clone(),
            params,
        })
    }

    /// The fitted parameters.
    pub fn params(&self) -> &[FitParameter] {
        &self.params
    }

    /// The number of fitted parameters.
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// Whether no parameter is fitted (never, once built).
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// The start values.
    pub fn starts(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.start).collect()
    }

    /// The scenario with the values `p` (in [`ParameterSpace::params`] order) written in.
    ///
    /// # Errors
    /// [`IdentifyError::Scenario`] when the scenario with these values does not deserialise.
    pub fn scenario_at(&self, p: &[f64]) -> Result<Scenario, IdentifyError> {
        let mut v = self.base.clone();
        for (param, &value) in self.params.iter().zip(p) {
            if let Some(slot) = lookup_mut(&mut v, &param.key) {
                *slot = toml::Value::Float(value);
            }
        }
        let mut s: Scenario = v
            .try_into()
            .map_err(|e: toml::de::Error| vscpid_sim::ScenarioError::Parse(e.to_string()))?;
        s.base_dir.clone_from(&self.base_dir);
        Ok(s)
    }

    /// Internal coordinates of `p`.
    pub fn to_internal(&self, p: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(p)
            .map(|(f, &v)| f.to_internal(v))
            .collect()
    }

    /// Parameter values of the internal coordinates `q`.
    pub fn from_internal(&self, q: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(q)
            .map(|(f, &v)| f.from_internal(v))
            .collect()
    }
}

/// The `[plant] model` name.
pub fn model_name(model: PlantModelKind) -> &'static str {
    match model {
        PlantModelKind::Paper => "paper",
        PlantModelKind::Twochamber => "twochamber",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn twochamber() -> Scenario {
        let mut s = Scenario::default();
        s.plant.model = PlantModelKind::Twochamber;
        s
    }

    fn space(keys: &[&str]) -> Result<ParameterSpace, IdentifyError> {
        let keys: Vec<String> = keys.iter().map(|k| k.to_string()).collect();
        ParameterSpace::new(&twochamber(), &keys, &BTreeMap::new(), &BTreeMap::new())
    }

    #[test]
    fn the_internal_coordinate_round_trips_inside_the_bounds() {
        let p = FitParameter {
            key: "k".into(),
            unit: "Pa",
            start: 1.4e9,
            lower: 1e8,
            upper: 3e9,
            log_scale: true,
        };
        for v in [1e8 * 1.01, 5e8, 1.4e9, 2.9e9] {
            let back = p.from_internal(p.to_internal(v));
            assert!((back - v).abs() < 1e-9 * v, "{v} -> {back}");
        }
        // Any internal value maps inside the bounds.
        for q in [-100.0, -2.0, 0.0, 3.0, 50.0] {
            let v = p.from_internal(q);
            assert!((1e8..=3e9).contains(&v));
        }
        assert!(p.at_bound(1e8) && p.at_bound(3e9) && !p.at_bound(1e9));
    }

    #[test]
    fn values_are_written_into_the_scenario_it_rebuilds() {
        let s = space(&[
            "plant.twochamber.bulk_modulus_pa",
            "plant.twochamber.valve_dynamics.natural_frequency_rad_s",
        ])
        .unwrap();
        assert_eq!(s.starts()[0], 1.4e9);
        let scn = s.scenario_at(&[0.9e9, 500.0]).unwrap();
        assert_eq!(scn.plant.twochamber.bulk_modulus_pa, 0.9e9);
        match scn.plant.twochamber.valve_dynamics {
            vscpid_plant::ValveDynamics::SecondOrder {
                natural_frequency_rad_s,
                ..
            } => assert_eq!(natural_frequency_rad_s, 500.0),
            other => panic!("{other:?}"),
        }
        assert_eq!(s.params()[0].unit, "Pa");
        assert_eq!(s.params()[1].unit, "rad/s");
    }

    #[test]
    fn unknown_and_foreign_keys_are_refused_with_a_suggestion() {
        let e = space(&["plant.twochamber.bulk_modulus"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("did you mean `plant.twochamber.bulk_modulus_pa`"),
            "{e}"
        );
        let e = space(&["plant.paper.bulk_modulus_pa"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("the scenario's plant is `twochamber`"), "{e}");
        let e = space(&["sample.rate_hz"]).unwrap_err().to_string();
        assert!(e.contains("not a plant parameter"), "{e}");
        let e = space(&["plant.twochamber.variable_volumes"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a number"), "{e}");
        let e = space(&["plant.twochamber.valve_dynamics.time_constant_s"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("first_order"), "{e}");
        assert!(space(&[]).is_err());
    }

    #[test]
    fn bounds_that_exclude_the_start_are_refused() {
        let keys = vec!["plant.twochamber.bulk_modulus_pa".to_string()];
        let mut bounds = BTreeMap::new();
        bounds.insert(keys[0].clone(), (1e8, 1e9));
        let e = ParameterSpace::new(&twochamber(), &keys, &bounds, &BTreeMap::new())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("the start 1400000000 lies outside the bounds"),
            "{e}"
        );
        let mut starts = BTreeMap::new();
        starts.insert("plant.twochamber.mass_kg".to_string(), 10.0);
        let e = ParameterSpace::new(&twochamber(), &keys, &BTreeMap::new(), &starts)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not fitted"), "{e}");
    }
}
