//! Datasheet keys of `[plant.twochamber]`: a cylinder and a servo valve as their data sheets
//! state them (bore, rod, dead volumes, rated flow at a rated pressure drop, bandwidth), read
//! into the raw SI parameters of [`vscpid_plant::TwoChamberSpec`] that the model takes.
//!
//! The keys are taken out of the table before the table is read ([`take`]), and their raw
//! values are set once the rest of the section is known ([`Datasheet::apply`]): the valve's
//! area gradient needs the section's discharge coefficient, oil density and spool stroke, the
//! mid-stroke volumes its stroke. Each datasheet key determines raw keys; a file that gives both
//! is rejected naming both ([`ScenarioError::KeyConflict`]). The formulas are in
//! `docs/model.md`, "Datasheet inputs".

use std::f64::consts::PI;

use vscpid_plant::{TwoChamberSpec, ValveDynamics};

use crate::check::{invalid, pos};
use crate::error::ScenarioError;

/// The section the keys live in.
const SECTION: &str = "plant.twochamber";

/// Every datasheet key with the raw keys it determines.
pub const DATASHEET_KEYS: [(&str, &[&str]); 9] = [
    ("bore_diameter_m", &["cap_area_m2"]),
    ("rod_diameter_m", &["rod_side_area_m2"]),
    ("cap_dead_volume_m3", &["cap_volume_m3"]),
    ("rod_side_dead_volume_m3", &["rod_side_volume_m3"]),
    ("valve_rated_flow_l_per_min", &["area_gradient_m"]),
    (
        "valve_rated_pressure_drop_per_land_pa",
        &["area_gradient_m"],
    ),
    ("valve_rated_pressure_drop_total_pa", &["area_gradient_m"]),
    ("valve_bandwidth_90deg_hz", &["valve_dynamics"]),
    ("valve_damping_ratio", &["valve_dynamics"]),
];

/// The damping ratio taken with `valve_bandwidth_90deg_hz` when `valve_damping_ratio` is not
/// given (the default valve's).
pub const DEFAULT_VALVE_DAMPING_RATIO: f64 = 0.7;

/// The datasheet keys of one `[plant.twochamber]`, as given (SI units, flow in L/min).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Datasheet {
    /// Bore (piston) diameter `D` (m).
    pub bore_diameter_m: Option<f64>,
    /// Rod diameter `d` (m), `< D`.
    pub rod_diameter_m: Option<f64>,
    /// Cap-side dead volume `V01` (m³): ports and hose at the retracted end.
    pub cap_dead_volume_m3: Option<f64>,
    /// Rod-side dead volume `V02` (m³): ports and hose at the extended end.
    pub rod_side_dead_volume_m3: Option<f64>,
    /// Rated flow `QN` (L/min) at full opening (`spool_stroke_m`) and the rated drop.
    pub valve_rated_flow_l_per_min: Option<f64>,
    /// Rated pressure drop per metering land (Pa).
    pub valve_rated_pressure_drop_per_land_pa: Option<f64>,
    /// Rated pressure drop over the valve, both lands (P→A plus B→T) (Pa).
    pub valve_rated_pressure_drop_total_pa: Option<f64>,
    /// Frequency (Hz) at which the spool lags the command by 90°.
    pub valve_bandwidth_90deg_hz: Option<f64>,
    /// The spool's damping ratio (-).
    pub valve_damping_ratio: Option<f64>,
}

fn path(key: &str) -> String {
    format!("{SECTION}.{key}")
}

fn conflict(key: &str, other: &str, reason: &str) -> ScenarioError {
    ScenarioError::KeyConflict {
        key: path(key),
        other: path(other),
        reason: reason.into(),
    }
}

/// Takes the datasheet keys out of `table`'s `[plant.twochamber]` (when it has one), checking
/// that no raw key they determine is given beside them. `None` when the file has none.
///
/// # Errors
/// [`ScenarioError::KeyConflict`] for a datasheet key beside a raw key it determines or without
/// the datasheet key it needs; [`ScenarioError::Invalid`] for a value that is not a positive
/// number.
pub fn take(table: &mut toml::Table) -> Result<Option<Datasheet>, ScenarioError> {
    let Some(toml::Value::Table(plant)) = table.get_mut("plant") else {
        return Ok(None);
    };
    let Some(toml::Value::Table(two)) = plant.get_mut("twochamber") else {
        return Ok(None);
    };
    if !DATASHEET_KEYS.iter().any(|(k, _)| two.contains_key(*k)) {
        return Ok(None);
    }
    for (key, raws) in DATASHEET_KEYS {
        if two.contains_key(key) {
            if let Some(raw) = raws.iter().find(|r| two.contains_key(**r)) {
                return Err(conflict(
                    key,
                    raw,
                    &format!("both are given, and {key} determines {raw}: give one of them"),
                ));
            }
        }
    }
    let mut value = |key: &str| -> Result<Option<f64>, ScenarioError> {
        let Some(v) = two.remove(key) else {
            return Ok(None);
        };
        let x = match v {
            toml::Value::Float(x) => x,
            toml::Value::Integer(i) => i as f64,
            other => return Err(invalid(&path(key), other, "a number")),
        };
        pos(&path(key), x)?;
        Ok(Some(x))
    };
    let d = Datasheet {
        bore_diameter_m: value("bore_diameter_m")?,
        rod_diameter_m: value("rod_diameter_m")?,
        cap_dead_volume_m3: value("cap_dead_volume_m3")?,
        rod_side_dead_volume_m3: value("rod_side_dead_volume_m3")?,
        valve_rated_flow_l_per_min: value("valve_rated_flow_l_per_min")?,
        valve_rated_pressure_drop_per_land_pa: value("valve_rated_pressure_drop_per_land_pa")?,
        valve_rated_pressure_drop_total_pa: value("valve_rated_pressure_drop_total_pa")?,
        valve_bandwidth_90deg_hz: value("valve_bandwidth_90deg_hz")?,
        valve_damping_ratio: value("valve_damping_ratio")?,
    };
    d.check_pairs()?;
    Ok(Some(d))
}

impl Datasheet {
    /// The keys that need one another: bore and rod together, a rated flow with exactly one
    /// rated drop, a damping ratio with a bandwidth, the rod thinner than the bore.
    fn check_pairs(&self) -> Result<(), ScenarioError> {
        match (self.bore_diameter_m, self.rod_diameter_m) {
            (Some(_), None) => {
                return Err(conflict(
                    "bore_diameter_m",
                    "rod_diameter_m",
                    "the bore needs the rod diameter (the annulus area is pi (D² - d²)/4)",
                ))
            }
            (None, Some(_)) => {
                return Err(conflict(
                    "rod_diameter_m",
                    "bore_diameter_m",
                    "the rod diameter needs the bore (the annulus area is pi (D² - d²)/4)",
                ))
            }
            (Some(bore), Some(rod)) if rod >= bore => {
                return Err(invalid(
                    &path("rod_diameter_m"),
                    rod,
                    &format!("below bore_diameter_m = {bore} m"),
                ))
            }
            _ => {}
        }
        let land = self.valve_rated_pressure_drop_per_land_pa.is_some();
        let total = self.valve_rated_pressure_drop_total_pa.is_some();
        match (self.valve_rated_flow_l_per_min.is_some(), land, total) {
            (_, true, true) => {
                return Err(conflict(
                    "valve_rated_pressure_drop_per_land_pa",
                    "valve_rated_pressure_drop_total_pa",
                    "both are given: a data sheet states the rated drop one way; give one of them",
                ))
            }
            (true, false, false) => return Err(conflict(
                "valve_rated_flow_l_per_min",
                "valve_rated_pressure_drop_total_pa",
                "a rated flow needs its rated pressure drop (valve_rated_pressure_drop_total_pa \
                     or valve_rated_pressure_drop_per_land_pa)",
            )),
            (false, true, _) | (false, _, true) => {
                let key = if land {
                    "valve_rated_pressure_drop_per_land_pa"
                } else {
                    "valve_rated_pressure_drop_total_pa"
                };
                return Err(conflict(
                    key,
                    "valve_rated_flow_l_per_min",
                    "a rated pressure drop needs the rated flow",
                ));
            }
            _ => {}
        }
        if self.valve_damping_ratio.is_some() && self.valve_bandwidth_90deg_hz.is_none() {
            return Err(conflict(
                "valve_damping_ratio",
                "valve_bandwidth_90deg_hz",
                "the damping ratio needs the bandwidth",
            ));
        }
        Ok(())
    }

    /// Sets the raw values these keys determine in `spec` (whose other fields, stroke, `Cd`,
    /// `ρ` and spool stroke included, are the section's):
    ///
    /// * `A1 = π D²/4`, `A2 = π (D² - d²)/4`;
    /// * `V1 = V01 + A1 L/2`, `V2 = V02 + A2 L/2` (the volumes at mid-stroke, `y = 0`);
    /// * `w = QN / (Cd xv_max sqrt(2 Δp_land / ρ))`, with `Δp_land = ΔpN / 2` for a drop stated
    ///   over the whole valve (two lands in series, P→A and B→T, on a no-load test);
    /// * second-order spool with `ω = 2π f(-90°)` (a second-order lag is at -90° at its natural
    ///   frequency, whatever its damping) and `ζ` given or [`DEFAULT_VALVE_DAMPING_RATIO`].
    pub fn apply(&self, spec: &mut TwoChamberSpec) {
        if let (Some(bore), Some(rod)) = (self.bore_diameter_m, self.rod_diameter_m) {
            spec.cap_area_m2 = PI * bore * bore / 4.0;
            spec.rod_side_area_m2 = PI * (bore * bore - rod * rod) / 4.0;
        }
        if let Some(v0) = self.cap_dead_volume_m3 {
            spec.cap_volume_m3 = v0 + spec.cap_area_m2 * spec.stroke_m / 2.0;
        }
        if let Some(v0) = self.rod_side_dead_volume_m3 {
            spec.rod_side_volume_m3 = v0 + spec.rod_side_area_m2 * spec.stroke_m / 2.0;
        }
        if let Some(q) = self.valve_rated_flow_l_per_min {
            let land = self
                .valve_rated_pressure_drop_per_land_pa
                .or(self.valve_rated_pressure_drop_total_pa.map(|p| p / 2.0))
                .unwrap_or(f64::NAN);
            let q_m3_s = q / 60_000.0;
            spec.area_gradient_m = q_m3_s
                / (spec.discharge_coefficient
                    * spec.spool_stroke_m
                    * (2.0 * land / spec.oil_density_kg_per_m3).sqrt());
        }
        if let Some(f) = self.valve_bandwidth_90deg_hz {
            spec.valve_dynamics = ValveDynamics::SecondOrder {
                natural_frequency_rad_s: 2.0 * PI * f,
                damping_ratio: self
                    .valve_damping_ratio
                    .unwrap_or(DEFAULT_VALVE_DAMPING_RATIO),
            };
        }
    }
}
