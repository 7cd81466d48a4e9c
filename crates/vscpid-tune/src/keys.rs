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
//! `[0, 4·K_ref/ω_c]`, a PID's `velocity_feedforward` to `[0, 2/Kv]` (the feedforward `1/Kv`
//! opens the valve as far as the reference's speed needs), widened to ten times the start (a VS law's `kd`, which Theorem 1 needs
//! positive, to six decades below that, logarithmic). A VS law's `switching_width` `w`
//! defaults to `[w_ref/100, 100·w_ref]` (widened to contain the start), `w_ref = h·Kv·ω_h` in
//! metres of spool: inside the boundary layer the switching term feeds back the acceleration
//! with the gain `h/w`, which adds `h·Kv·ω_h/(2w)` to the damping ratio of the hydraulic
//! resonance, 0.5 at `w_ref`. Other keys default to `[start/10, 10·start]`; for VSCPID with
//! Theorem 1 enforced, [`crate::tune()`] raises `h`'s lower bound to the theorem's `h_min`.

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
    /// A plant-derived design, per key: `kp = K_ref`, `velocity_feedforward = 1/Kv`,
    /// `switching_width = w_ref`, the start for the other keys (within the bounds).
    pub design: Vec<f64>,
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
        let mut table = table;
        // Keys a scenario leaves out when they are at their default.
        if table.get("kind").and_then(|v| v.as_str()) == Some("pid") {
            table
                .entry("velocity_feedforward")
                .or_insert(toml::Value::Float(0.0));
        }
        let numeric: Vec<&str> = table
            .iter()
            .filter(|(_, v)| matches!(v, toml::Value::Float(_) | toml::Value::Integer(_)))
            .map(|(k, _)| k.as_str())
            .collect();
        let scales = PlantScales::of(scenario);
        let unit = scenario.controller.output_unit.spool_m_per_unit();
        let k_ref = scales.reference_gain / unit;
        let wc = scales.crossover_rad_s;
        let vs_law = matches!(
            scenario.controllers[index],
            ControllerSpec::Vspid(_) | ControllerSpec::Vscpid(_)
        );
        // The boundary layer whose small-signal acceleration gain `h·unit/w` adds 0.5 to the
        // damping ratio of the hydraulic resonance (`Δζ = h·unit·Kv·ω_h / (2w)`).
        let h_start = match table.get("h") {
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(i)) => *i as f64,
            _ => 0.0,
        };
        let w_ref = h_start.max(f64::MIN_POSITIVE)
            * unit
            * scales.velocity_gain_per_s
            * scales.hydraulic_rad_s;
        let mut params: Vec<FitParameter> = Vec::new();
        let mut design = Vec::new();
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
                    // Theorem 1 (the VS laws) needs `Kd > 0`: six decades, logarithmic.
                    ("kd", _) if vs_law => {
                        let hi = (4.0 * k_ref / wc).max(10.0 * start);
                        ((1e-6 * hi).min(start), hi)
                    }
                    ("kd", _) => (0.0, (4.0 * k_ref / wc).max(10.0 * start)),
                    // Up to twice the feedforward `1/Kv` that matches the valve's velocity gain.
                    ("velocity_feedforward", _) => (
                        0.0,
                        (2.0 / (scales.velocity_gain_per_s * unit)).max(10.0 * start),
                    ),
                    ("switching_width", _) if w_ref.is_finite() && w_ref > 0.0 => {
                        ((w_ref / 100.0).min(start), (100.0 * w_ref).max(start))
                    }
                    (_, true) => (start / 10.0, 10.0 * start),
                    (_, false) => (0.0, 1.0),
                },
            };
            let reference = match key {
                "kp" => k_ref,
                "velocity_feedforward" => 1.0 / (scales.velocity_gain_per_s * unit),
                "switching_width" if vs_law => w_ref,
                _ => start,
            };
            design.push(if reference.is_finite() {
                reference.clamp(lower, upper)
            } else {
                start
            });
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
            design,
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
