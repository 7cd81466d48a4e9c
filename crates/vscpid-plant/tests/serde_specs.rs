//! Scenario files override single fields; unknown fields are rejected.
#![cfg(feature = "serde")]

use vscpid_plant::{PaperParamsSpec, ParameterScaling, TwoChamberSpec, ValveDynamics};

#[test]
fn paper_spec_partial_override() {
    let s: PaperParamsSpec = toml::from_str("mass_kg = 150.0").unwrap();
    assert_eq!(
        s,
        PaperParamsSpec {
            mass_kg: 150.0,
            ..PaperParamsSpec::paper_eq23()
        }
    );
    let empty: PaperParamsSpec = toml::from_str("").unwrap();
    assert_eq!(empty, PaperParamsSpec::default());
    let e = toml::from_str::<PaperParamsSpec>("mass = 150.0").unwrap_err();
    assert!(e.to_string().contains("unknown field"), "{e}");
}

#[test]
fn two_chamber_spec_partial_override_and_valve_dynamics() {
    let s: TwoChamberSpec = toml::from_str(
        "coulomb_friction_n = 0.0\nstatic_friction_n = 0.0\nend_stops = false\n\
         valve_dynamics = { kind = \"first_order\", time_constant_s = 0.004 }\n",
    )
    .unwrap();
    assert_eq!(
        s.valve_dynamics,
        ValveDynamics::FirstOrder {
            time_constant_s: 0.004
        }
    );
    assert!(!s.end_stops);
    assert_eq!(s.supply_pressure_pa, 7.0e6);
    let s: TwoChamberSpec = toml::from_str("valve_dynamics = { kind = \"none\" }").unwrap();
    assert_eq!(s.valve_dynamics, ValveDynamics::None);
    assert!(toml::from_str::<TwoChamberSpec>("stroke = 0.2").is_err());
    let round = toml::to_string(&TwoChamberSpec::default()).unwrap();
    assert_eq!(
        toml::from_str::<TwoChamberSpec>(&round).unwrap(),
        TwoChamberSpec::default()
    );
}

#[test]
fn scaling_partial_override() {
    let s: ParameterScaling = toml::from_str("bulk_modulus = 0.8").unwrap();
    assert_eq!(
        s,
        ParameterScaling {
            bulk_modulus: 0.8,
            ..ParameterScaling::identity()
        }
    );
}
