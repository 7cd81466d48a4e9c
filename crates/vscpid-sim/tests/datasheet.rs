//! Datasheet keys of `[plant.twochamber]`: the shipped 63/36 mm × 400 mm example against a hand
//! computation, the per-land and total conventions of the valve's rated drop, and the errors for
//! a datasheet key beside the raw key it determines or without the key it needs.

use std::path::PathBuf;

use vscpid_plant::ValveDynamics;
use vscpid_sim::{Scenario, ScenarioError};

fn example() -> Scenario {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/datasheet-cylinder.toml");
    Scenario::from_toml_file(&path).unwrap()
}

fn close(what: &str, got: f64, hand: f64, rel: f64) {
    assert!(
        ((got - hand) / hand).abs() < rel,
        "{what}: {got} vs hand {hand}"
    );
}

/// Hand computation (4-5 significant digits):
/// * `A1 = π 0.063²/4 = π 0.003969/4 = 3.1172e-3 m²`;
/// * `A2 = π (0.003969 - 0.001296)/4 = π 0.002673/4 = 2.0994e-3 m²`;
/// * `V1 = 5e-5 + A1 0.4/2 = 5e-5 + 6.2345e-4 = 6.7345e-4 m³`,
///   `V2 = 5e-5 + 4.1987e-4 = 4.6987e-4 m³`;
/// * 40 L/min = 6.6667e-4 m³/s at 70 bar over the valve, 35 bar per land:
///   `sqrt(2 3.5e6/870) = 89.70 m/s`, `w = 6.6667e-4/(0.62 2e-3 89.70) = 5.994e-3 m`;
/// * 80 Hz at -90°: `ω = 2π 80 = 502.65 rad/s`, `ζ = 0.7` (the default).
#[test]
fn the_example_cylinder_equals_the_hand_computation() {
    let t = example().plant.twochamber;
    close("A1", t.cap_area_m2, 3.1172e-3, 1e-4);
    close("A2", t.rod_side_area_m2, 2.0994e-3, 1e-4);
    close("V1", t.cap_volume_m3, 6.7345e-4, 1e-4);
    close("V2", t.rod_side_volume_m3, 4.6987e-4, 1e-4);
    close("w", t.area_gradient_m, 5.994e-3, 2e-4);
    let ValveDynamics::SecondOrder {
        natural_frequency_rad_s,
        damping_ratio,
    } = t.valve_dynamics
    else {
        panic!("{:?}", t.valve_dynamics);
    };
    close("ω", natural_frequency_rad_s, 502.65, 1e-4);
    assert_eq!(damping_ratio, 0.7);
    assert_eq!(t.supply_pressure_pa, 2.0e7);
    // The dead volumes are what the data sheet said.
    close("V01", t.cap_volume_m3 - t.cap_area_m2 * 0.2, 5.0e-5, 1e-9);
    // The design model is this cylinder: 200 bar, its areas.
    let (d, _) = example().plant.design_model();
    assert_eq!(d.supply_pressure_pa, 2.0e7);
    assert_eq!(d.cap_area_m2, t.cap_area_m2);
}

#[test]
fn the_resolved_scenario_reads_back_with_raw_keys_only() {
    let s = example();
    let text = s.to_toml_string();
    assert!(!text.contains("bore_diameter_m"), "{text}");
    assert!(text.contains("cap_area_m2"), "{text}");
    let mut back = Scenario::from_toml_str(&text).unwrap();
    back.base_dir = s.base_dir.clone();
    assert_eq!(back, s);
}

fn valve(drop: &str) -> f64 {
    Scenario::from_toml_str(&format!(
        "[plant]\nmodel = \"twochamber\"\n[plant.twochamber]\n\
         valve_rated_flow_l_per_min = 40.0\n{drop}\n"
    ))
    .unwrap()
    .plant
    .twochamber
    .area_gradient_m
}

#[test]
fn a_drop_per_land_is_half_the_total_drop() {
    let total = valve("valve_rated_pressure_drop_total_pa = 7.0e6");
    let land = valve("valve_rated_pressure_drop_per_land_pa = 3.5e6");
    assert_eq!(total, land);
    close("w", total, 5.994e-3, 2e-4);
    // 70 bar per land: sqrt(2) less area for the same flow.
    let per_land_70 = valve("valve_rated_pressure_drop_per_land_pa = 7.0e6");
    close("w(70 bar/land)", per_land_70, 5.994e-3 / 2f64.sqrt(), 2e-4);
}

fn conflict(body: &str) -> (String, String, String) {
    let text = format!("[plant]\nmodel = \"twochamber\"\n[plant.twochamber]\n{body}\n");
    match Scenario::from_toml_str(&text).unwrap_err() {
        ScenarioError::KeyConflict { key, other, reason } => (key, other, reason),
        e => panic!("{body}: {e}"),
    }
}

#[test]
fn a_datasheet_key_beside_its_raw_key_is_an_error_naming_both() {
    let cases = [
        (
            "bore_diameter_m = 0.063\nrod_diameter_m = 0.036\ncap_area_m2 = 3e-3",
            "plant.twochamber.bore_diameter_m",
            "plant.twochamber.cap_area_m2",
        ),
        (
            "cap_dead_volume_m3 = 5e-5\ncap_volume_m3 = 2e-4",
            "plant.twochamber.cap_dead_volume_m3",
            "plant.twochamber.cap_volume_m3",
        ),
        (
            "valve_rated_flow_l_per_min = 40\nvalve_rated_pressure_drop_total_pa = 7e6\n\
             area_gradient_m = 0.006",
            "plant.twochamber.valve_rated_flow_l_per_min",
            "plant.twochamber.area_gradient_m",
        ),
        (
            "valve_bandwidth_90deg_hz = 80\n[plant.twochamber.valve_dynamics]\nkind = \"none\"",
            "plant.twochamber.valve_bandwidth_90deg_hz",
            "plant.twochamber.valve_dynamics",
        ),
        // Keys that need one another.
        (
            "bore_diameter_m = 0.063",
            "plant.twochamber.bore_diameter_m",
            "plant.twochamber.rod_diameter_m",
        ),
        (
            "valve_rated_flow_l_per_min = 40",
            "plant.twochamber.valve_rated_flow_l_per_min",
            "plant.twochamber.valve_rated_pressure_drop_total_pa",
        ),
        (
            "valve_rated_flow_l_per_min = 40\nvalve_rated_pressure_drop_total_pa = 7e6\n\
             valve_rated_pressure_drop_per_land_pa = 3.5e6",
            "plant.twochamber.valve_rated_pressure_drop_per_land_pa",
            "plant.twochamber.valve_rated_pressure_drop_total_pa",
        ),
        (
            "valve_damping_ratio = 0.5",
            "plant.twochamber.valve_damping_ratio",
            "plant.twochamber.valve_bandwidth_90deg_hz",
        ),
    ];
    for (body, key, other) in cases {
        let (k, o, reason) = conflict(body);
        assert_eq!((k.as_str(), o.as_str()), (key, other), "{body}: {reason}");
    }
    let (_, _, reason) = conflict("cap_dead_volume_m3 = 5e-5\ncap_volume_m3 = 2e-4");
    assert!(reason.contains("give one of them"), "{reason}");
}

#[test]
fn bad_datasheet_values_name_the_key_and_the_line_of_other_errors_stays() {
    let e = Scenario::from_toml_str(
        "[plant]\nmodel = \"twochamber\"\n[plant.twochamber]\n\
         bore_diameter_m = 0.036\nrod_diameter_m = 0.063\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("plant.twochamber.rod_diameter_m = 0.063") && e.contains("below bore"),
        "{e}"
    );
    let e = Scenario::from_toml_str(
        "[plant]\nmodel = \"twochamber\"\n[plant.twochamber]\nbore_diameter_m = -1\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("plant.twochamber.bore_diameter_m = -1"), "{e}");
    // A wrong type elsewhere in a file with datasheet keys keeps its line number.
    let e = Scenario::from_toml_str(
        "[plant]\nmodel = \"twochamber\"\n[plant.twochamber]\n\
         bore_diameter_m = 0.063\nrod_diameter_m = 0.036\nmass_kg = \"heavy\"\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("line 6"), "{e}");
}
