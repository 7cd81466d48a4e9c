//! Quantities derived from a scenario's plant that identification, excitation and tuning
//! start from: the valve's velocity gain, the hydraulic natural frequency at mid-stroke, the
//! valve's bandwidth and strokes.

use std::f64::consts::PI;

use vscpid_plant::ValveDynamics;
use vscpid_sim::scenario::{PlantModelKind, Scenario};

/// The reference quantities of the plant the default bounds come from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantScales {
    /// Valve velocity gain `Kv` (m/s per m of spool).
    pub velocity_gain_per_s: f64,
    /// Hydraulic natural frequency at mid-stroke (rad/s).
    pub hydraulic_rad_s: f64,
    /// Valve bandwidth (rad/s); infinite for an ideal valve.
    pub valve_rad_s: f64,
    /// The reference crossover `ω_c` (rad/s).
    pub crossover_rad_s: f64,
    /// The proportional gain with that crossover (m of spool per m of error).
    pub reference_gain: f64,
    /// The valve's spool stroke (m): the two-chamber plant's `spool_stroke_m`, also the limit
    /// the command is held to on the paper model (which does not saturate).
    pub spool_stroke_m: f64,
    /// Half the piston's stroke (m) (the paper model takes `[plant.twochamber] stroke_m`).
    pub half_stroke_m: f64,
}

impl PlantScales {
    /// The scales of `scenario`'s plant.
    pub fn of(scenario: &Scenario) -> Self {
        let t = &scenario.plant.twochamber;
        let (beta, a1, a2, v1, v2, m, cd, w, ps, rho) = match scenario.plant.model {
            PlantModelKind::Paper => {
                let p = &scenario.plant.paper_spec();
                (
                    p.bulk_modulus_pa,
                    p.cap_area_m2,
                    p.rod_side_area_m2,
                    p.cap_volume_m3,
                    p.rod_side_volume_m3,
                    p.mass_kg,
                    p.discharge_coefficient,
                    p.area_gradient_m,
                    p.supply_pressure_pa,
                    p.oil_density_kg_per_m3,
                )
            }
            _ => (
                t.bulk_modulus_pa,
                t.cap_area_m2,
                t.rod_side_area_m2,
                t.cap_volume_m3,
                t.rod_side_volume_m3,
                t.mass_kg,
                t.discharge_coefficient,
                t.area_gradient_m,
                t.supply_pressure_pa,
                t.oil_density_kg_per_m3,
            ),
        };
        let kv = cd * w * (ps / rho).sqrt() / a1;
        let wh = (beta * (a1 * a1 / v1 + a2 * a2 / v2) / m).sqrt();
        let valve = if scenario.plant.model == PlantModelKind::Twochamber {
            match t.valve_dynamics {
                ValveDynamics::None => f64::INFINITY,
                ValveDynamics::FirstOrder { time_constant_s } => 1.0 / time_constant_s,
                ValveDynamics::SecondOrder {
                    natural_frequency_rad_s,
                    ..
                } => natural_frequency_rad_s,
            }
        } else {
            f64::INFINITY
        };
        let wc = 0.25 * wh.min(valve);
        Self {
            velocity_gain_per_s: kv,
            hydraulic_rad_s: wh,
            valve_rad_s: valve,
            crossover_rad_s: wc,
            reference_gain: wc / kv,
            spool_stroke_m: t.spool_stroke_m,
            half_stroke_m: t.stroke_m / 2.0,
        }
    }

    /// The natural frequency in Hz.
    pub fn hydraulic_hz(&self) -> f64 {
        self.hydraulic_rad_s / (2.0 * PI)
    }
}
