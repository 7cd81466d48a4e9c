//! Plausibility warnings: plant values far outside the engineering range of hydraulic
//! servo cylinders, with the unit slip that would explain them (a cap area of 3117 "m²" is
//! 3117 mm²; a supply of 200 "Pa" is 200 bar). Valid values, so warnings, not errors: a
//! study may mean them.
//!
//! ```
//! let mut s = vscpid_sim::builtin("paper-static").unwrap();
//! assert!(vscpid_sim::scenario::plausibility_warnings(&s).is_empty());
//! s.plant.paper_mut().supply_pressure_pa = 200.0;
//! let w = vscpid_sim::scenario::plausibility_warnings(&s);
//! assert_eq!(
//!     w,
//!     ["plant.paper.supply_pressure_pa = 200 Pa is far outside 1e5 to 1e8 Pa; \
//!       200 bar would be 2e7 Pa"]
//! );
//! ```

use vscpid_output::suggest::short_num;

use super::schema::PlantModelKind;
use super::Scenario;

/// One checked quantity: its SI unit, its plausible range, and the units a slip may have
/// come from (name, factor to SI).
struct Range {
    unit: &'static str,
    low: f64,
    high: f64,
    slips: &'static [(&'static str, f64)],
}

const PRESSURE: Range = Range {
    unit: "Pa",
    low: 1e5,
    high: 1e8,
    slips: &[("bar", 1e5), ("MPa", 1e6), ("psi", 6894.757)],
};
const AREA: Range = Range {
    unit: "m²",
    low: 1e-6,
    high: 1.0,
    slips: &[("mm²", 1e-6), ("cm²", 1e-4)],
};
const VOLUME: Range = Range {
    unit: "m³",
    low: 1e-9,
    high: 1.0,
    slips: &[("L", 1e-3), ("cm³", 1e-6), ("mm³", 1e-9)],
};
const BULK: Range = Range {
    unit: "Pa",
    low: 1e7,
    high: 1e10,
    slips: &[("bar", 1e5), ("MPa", 1e6), ("GPa", 1e9)],
};
const MASS: Range = Range {
    unit: "kg",
    low: 1e-3,
    high: 1e6,
    slips: &[("g", 1e-3), ("t", 1e3)],
};
const LENGTH: Range = Range {
    unit: "m",
    low: 1e-3,
    high: 20.0,
    slips: &[("mm", 1e-3), ("cm", 1e-2)],
};
const SPOOL: Range = Range {
    unit: "m",
    low: 1e-5,
    high: 0.05,
    slips: &[("mm", 1e-3), ("µm", 1e-6)],
};

/// The warning for `key = value` against `range`, if it is outside.
fn check(key: &str, value: f64, range: &Range) -> Option<String> {
    if !value.is_finite() || value <= 0.0 || (range.low..=range.high).contains(&value) {
        return None;
    }
    let mut text = format!(
        "{key} = {} {} is far outside {} to {} {}",
        short_num(value),
        range.unit,
        short_num(range.low),
        short_num(range.high),
        range.unit
    );
    let slip = range
        .slips
        .iter()
        .find(|(_, factor)| (range.low..=range.high).contains(&(value * factor)));
    if let Some((unit, factor)) = slip {
        text += &format!(
            "; {} {unit} would be {} {}",
            short_num(value),
            short_num(value * factor),
            range.unit
        );
    }
    Some(text)
}

/// Warnings for the plant's values far outside the engineering range, each naming the key,
/// the value, the range and the likely unit slip, and (with `allow_out_of_stroke = true`) a
/// reference that leaves the stroke; empty for a plausible scenario.
pub fn plausibility_warnings(s: &Scenario) -> Vec<String> {
    let mut checks: Vec<(String, f64, &Range)> = Vec::new();
    let mut add = |section: &str, key: &str, value: f64, range: &'static Range| {
        checks.push((format!("plant.{section}.{key}"), value, range));
    };
    match s.plant.model {
        PlantModelKind::Paper => {
            let p = &s.plant.paper_spec();
            add(
                "paper",
                "supply_pressure_pa",
                p.supply_pressure_pa,
                &PRESSURE,
            );
            add("paper", "cap_area_m2", p.cap_area_m2, &AREA);
            add("paper", "rod_side_area_m2", p.rod_side_area_m2, &AREA);
            add("paper", "cap_volume_m3", p.cap_volume_m3, &VOLUME);
            add("paper", "rod_side_volume_m3", p.rod_side_volume_m3, &VOLUME);
            add("paper", "bulk_modulus_pa", p.bulk_modulus_pa, &BULK);
            add("paper", "mass_kg", p.mass_kg, &MASS);
        }
        PlantModelKind::Twochamber => {
            let p = &s.plant.twochamber;
            add(
                "twochamber",
                "supply_pressure_pa",
                p.supply_pressure_pa,
                &PRESSURE,
            );
            add("twochamber", "cap_area_m2", p.cap_area_m2, &AREA);
            add("twochamber", "rod_side_area_m2", p.rod_side_area_m2, &AREA);
            add("twochamber", "cap_volume_m3", p.cap_volume_m3, &VOLUME);
            add(
                "twochamber",
                "rod_side_volume_m3",
                p.rod_side_volume_m3,
                &VOLUME,
            );
            add("twochamber", "bulk_modulus_pa", p.bulk_modulus_pa, &BULK);
            add("twochamber", "mass_kg", p.mass_kg, &MASS);
            add("twochamber", "stroke_m", p.stroke_m, &LENGTH);
            add("twochamber", "spool_stroke_m", p.spool_stroke_m, &SPOOL);
        }
    }
    let mut warnings: Vec<String> = checks
        .into_iter()
        .filter_map(|(key, value, range)| check(&key, value, range))
        .collect();
    // A reference outside the stroke is refused unless allowed; allowed, it is said.
    if s.allow_out_of_stroke {
        if let Some((value, allowed)) = s.build_reference().ok().and_then(|r| s.out_of_stroke(&r)) {
            let allowed = allowed.split(';').next().unwrap_or_default();
            warnings.push(format!(
                "reference: {value} leaves the stroke ({allowed}); it runs because \
                 allow_out_of_stroke = true, and the piston will sit in its stops"
            ));
        }
    }
    warnings
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_slips_are_named() {
        let mut s = crate::builtin("paper-dynamic").unwrap();
        s.plant.model = PlantModelKind::Twochamber;
        assert_eq!(plausibility_warnings(&s), Vec::<String>::new());
        s.plant.twochamber.cap_area_m2 = 3117.0;
        s.plant.twochamber.spool_stroke_m = 2.0;
        s.plant.twochamber.bulk_modulus_pa = 1.4;
        assert_eq!(
            plausibility_warnings(&s),
            [
                "plant.twochamber.cap_area_m2 = 3117 m² is far outside 1e-6 to 1 m²; 3117 mm² \
                 would be 0.003117 m²",
                "plant.twochamber.bulk_modulus_pa = 1.4 Pa is far outside 1e7 to 1e10 Pa; \
                 1.4 GPa would be 1.4e9 Pa",
                "plant.twochamber.spool_stroke_m = 2 m is far outside 1e-5 to 0.05 m; 2 mm \
                 would be 0.002 m",
            ]
        );
        // No unit explains it: the range alone.
        s = crate::builtin("paper-dynamic").unwrap();
        s.plant.paper_mut().mass_kg = 1e12;
        assert_eq!(
            plausibility_warnings(&s),
            ["plant.paper.mass_kg = 1e12 kg is far outside 0.001 to 1e6 kg"]
        );
    }
}
