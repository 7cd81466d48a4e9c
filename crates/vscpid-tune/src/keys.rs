//! The tuned keys: numbers of one `[[controllers]]` entry (`kp`, `kd`, `ki`, `lambda1`, `h`, …,
//! as docs/scenarios.md spells them), their bounds, and the candidate scenarios they make.
//!
//! The default bounds come from the plant. The valve's velocity gain `Kv = Cd·w·√(ps/ρ)/A1`
//! (m/s of piston per m of spool) makes a proportional position loop `xv = K·e` cross over at
//! `ω_c = K·Kv`. The reference gain `K_ref` puts `ω_c` at a quarter of the slower of the
//! hydraulic natural frequency at mid-stroke, `ω_h = √(β(A1²/V1 + A2²/V2)/M)`, and the valve's
//! bandwidth. `kp` (and a VS law's `kp`) defaults to `[K_ref/100, 10·K_ref]` in controller units
//! (the lightly damped resonance of a cylinder at the valve's null often admits far less),
//! widened to contain the start; `ki` and `kd` (which may vanish) to `[0, K_ref·ω_c]` and
//! `[0, 4·K_ref/ω_c]`, widened to ten times the start; other keys to `[start/10, 10·start]`.

use std::collections::BTreeMap;
use vscpid_identify::params::FitParameter;
pub use vscpid_identify::scales::PlantScales;
use vscpid_sim::scenario::{ControllerSpec, Scenario};

use crate::error::TuneError;

/// The tuned keys of one controller of a scenario.
#[derive(Clone, Debug)]
pub struct TunedKeys {
    base: toml::Value,
    base_dir: Option<std::path::PathBuf>,
    /// The controller's index in `[[controllers]]`.
    pub controller: usize,
    /// The controller's name.
    pub controller_name: String,
    /// The keys, with start, bounds and scale (`FitParameter::key` is the controller's key).
    pub params: Vec<FitParameter>,
}

fn controller_value(base: &toml::Value, index: usize) -> Option<&toml::Table> {
    base.get("controllers")?.as_array()?.get(index)?.as_table()
}

impl TunedKeys {
    /// The keys `keys` of the controller named `controller` (the first controller when
    /// `None`), with `bounds` where given.
    ///
    /// # Errors
    /// [`TuneError::Key`] for an unknown controller or key (with the nearest name), a key that
    /// is not a number, a repeated key, bounds that are not finite with `0 <= LO < HI`, or
    /// bounds that exclude the start.
    pub fn new(
        scenario: &Scenario,
        controller: Option<&str>,
        keys: &[String],
        bounds: &BTreeMap<String, (f64, f64)>,
    ) -> Result<Self, TuneError> {
        let names: Vec<String> = scenario
            .controllers
            .iter()
            .map(ControllerSpec::name)
            .collect();
        let index = match controller {
            None => 0,
            Some(n) => names.iter().position(|c| c == n).ok_or_else(|| {
                TuneError::key(
                    n,
                    format!(
                        "no such controller; the scenario's controllers are {}{}",
                        names.join(", "),
                        vscpid_identify::error::closest(n, names.iter().map(String::as_str))
                            .map(|c| format!(" (did you mean `{c}`?)"))
                            .unwrap_or_default()
                    ),
                )
            })?,
        };
        if scenario.controllers.is_empty() {
            return Err(TuneError::key(
                "controllers",
                "the scenario has no controller to tune",
            ));
        }
        if keys.is_empty() {
            return Err(TuneError::key(
                "--tune",
                "no key to tune: name at least one, e.g. kp",
            ));
        }
        let base = toml::Value::try_from(scenario)
            .map_err(|e| TuneError::key("scenario", format!("cannot be written as TOML: {e}")))?;
        let table = controller_value(&base, index)
            .ok_or_else(|| TuneError::key("controllers", "not a table"))?
            .clone();
        let numeric: Vec<&str> = table
            .iter()
            .filter(|(_, v)| matches!(v, toml::Value::Float(_) | toml::Value::Integer(_)))
            .map(|(k, _)| k.as_str())
            .collect();
        let scales = PlantScales::of(scenario);
        let unit = scenario.controller.output_unit.spool_m_per_unit();
        let k_ref = scales.reference_gain / unit;
        let wc = scales.crossover_rad_s;
        let mut params: Vec<FitParameter> = Vec::new();
        for key in keys {
            let key = key.trim();
            if params.iter().any(|p| p.key == key) {
                return Err(TuneError::key(key, "named twice in --tune"));
            }
            let start = match table.get(key) {
                Some(toml::Value::Float(f)) => *f,
                Some(toml::Value::Integer(i)) => *i as f64,
                Some(_) => {
                    return Err(TuneError::key(
                        key,
                        "not a number: only numeric keys can be tuned",
                    ))
                }
                None => {
                    return Err(TuneError::key(
                        key,
                        format!(
                            "not a key of controller `{}` ({}); its numeric keys are {}{}",
                            names[index],
                            table.get("kind").and_then(|v| v.as_str()).unwrap_or("?"),
                            numeric.join(", "),
                            vscpid_identify::error::closest(key, numeric.iter().copied())
                                .map(|c| format!(" (did you mean `{c}`?)"))
                                .unwrap_or_default()
                        ),
                    ))
                }
            };
            let (lower, upper) = match bounds.get(key) {
                Some(b) => *b,
                None => match (key, start > 0.0) {
                    ("kp", _) => ((k_ref / 100.0).min(start), (10.0 * k_ref).max(start)),
                    // Integral and derivative action may vanish.
                    ("ki", _) => (0.0, (k_ref * wc).max(10.0 * start)),
                    ("kd", _) => (0.0, (4.0 * k_ref / wc).max(10.0 * start)),
                    (_, true) => (start / 10.0, 10.0 * start),
                    (_, false) => (0.0, 1.0),
                },
            };
            params.push(
                FitParameter::try_new(key, start, lower, upper)
                    .map_err(|m| TuneError::key(key, m))?,
            );
        }
        for given in bounds.keys() {
            if !params.iter().any(|p| &p.key == given) {
                return Err(TuneError::key(
                    given,
                    "a bound for a key that is not tuned (--tune)",
                ));
            }
        }
        Ok(Self {
            base,
            base_dir: scenario.base_dir.clone(),
            controller: index,
            controller_name: names[index].clone(),
            params,
        })
    }

    /// The start values.
    pub fn starts(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.start).collect()
    }

    /// `scenario` (the base or one of its plants) with the values `v` written into the tuned
    /// controller.
    ///
    /// # Errors
    /// [`TuneError::Scenario`] when the values make the scenario invalid.
    pub fn apply(&self, scenario: &Scenario, v: &[f64]) -> Result<Scenario, TuneError> {
        let mut s = scenario.clone();
        let mut value = toml::Value::try_from(&s.controllers[self.controller])
            .map_err(|e| TuneError::key("controllers", e.to_string()))?;
        if let Some(t) = value.as_table_mut() {
            for (p, x) in self.params.iter().zip(v) {
                t.insert(p.key.clone(), toml::Value::Float(*x));
            }
        }
        s.controllers[self.controller] = value
            .try_into()
            .map_err(|e: toml::de::Error| vscpid_sim::ScenarioError::Parse(e.to_string()))?;
        s.base_dir.clone_from(&self.base_dir);
        Ok(s)
    }

    /// The base scenario (as given).
    pub fn base_value(&self) -> &toml::Value {
        &self.base
    }
}
