//! The controllers' design model is the scenario's own cylinder: with a two-chamber plant and no
//! `[plant.paper]`, Theorem 1's pressure envelope, its margins (the tuner's check) and the SMC's
//! nominal model follow `[plant.twochamber]`'s supply; an explicit `[plant.paper]` is used as
//! written and reported beside the plant.

use vscpid_paper::{theorem1, theorem1_margins};
use vscpid_sim::scenario::DesignModelSource;
use vscpid_sim::Scenario;

fn cylinder(supply_pa: f64, extra: &str) -> Scenario {
    Scenario::from_toml_str(&format!(
        "duration_s = 0.05\n\
         [reference]\nkind = \"step\"\nheight_m = 0.02\n\
         [plant]\nmodel = \"twochamber\"\n\
         [plant.twochamber]\nsupply_pressure_pa = {supply_pa:e}\n\
         [[controllers]]\nkind = \"vscpid\"\n\
         [[controllers]]\nkind = \"smc\"\n{extra}"
    ))
    .unwrap()
}

#[test]
fn theorem1_and_the_nominal_model_follow_the_cylinder_s_supply() {
    let low = cylinder(7.0e6, "");
    let high = cylinder(2.0e7, "");
    assert_eq!(
        low.plant.design_model().1,
        DesignModelSource::DerivedFromTwoChamber
    );
    let (tl, th) = (theorem1(&low).unwrap(), theorem1(&high).unwrap());
    // The envelope is pL in [-ps/2, ps/2] of the cylinder's own supply.
    assert_eq!(tl.inputs.envelope.load_pressure_max_pa, 3.5e6);
    assert_eq!(th.inputs.envelope.load_pressure_max_pa, 1.0e7);
    assert_eq!(th.inputs.envelope.load_pressure_min_pa, -1.0e7);
    // The check itself (the margins the tuner constrains) changes with it.
    let (ml, mh) = (
        theorem1_margins(&low, 0).unwrap(),
        theorem1_margins(&high, 0).unwrap(),
    );
    assert_ne!(ml, mh, "{ml:?} vs {mh:?}");
    // The SMC's nominal model: the flow gain Kq grows with sqrt(ps), so its input gain ρ4 does.
    let (nl, nh) = (low.nominal_model().unwrap(), high.nominal_model().unwrap());
    let ratio = nh.extension.rho4 / nl.extension.rho4;
    assert!(
        (ratio - (2.0e7_f64 / 7.0e6).sqrt()).abs() < 1e-9,
        "ρ4 ratio {ratio}"
    );
    assert!(th
        .to_text()
        .contains("derived from the two-chamber cylinder"));
}

#[test]
fn an_explicit_paper_section_is_the_design_model_and_is_reported_beside_the_plant() {
    let s = cylinder(2.0e7, "[plant.paper]\nsupply_pressure_pa = 7e6\n");
    let (d, source) = s.plant.design_model();
    assert_eq!(source, DesignModelSource::Explicit);
    assert_eq!(d.supply_pressure_pa, 7.0e6);
    let t = theorem1(&s).unwrap();
    assert_eq!(t.inputs.envelope.load_pressure_max_pa, 3.5e6);
    let text = t.to_text();
    assert!(
        text.contains("supply_pressure_pa: design 7e6, plant 2e7"),
        "{text}"
    );
    // It survives a round trip through the writer (and a derived one stays derived).
    let back = Scenario::from_toml_str(&s.to_toml_string()).unwrap();
    assert_eq!(back.plant.design_model().1, DesignModelSource::Explicit);
    let derived = cylinder(2.0e7, "");
    let back = Scenario::from_toml_str(&derived.to_toml_string()).unwrap();
    assert_eq!(
        back.plant.design_model().1,
        DesignModelSource::DerivedFromTwoChamber
    );
}
