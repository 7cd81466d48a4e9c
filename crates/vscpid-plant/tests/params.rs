//! Constructor errors: one test per invalid field class, checking the variant, the field, the
//! value and the allowed range in the message.

use vscpid_plant::{
    PaperParams, PaperParamsSpec, ParamError, ParameterScaling, TwoChamberParams, TwoChamberSpec,
    ValveDynamics,
};

fn assert_message(e: &ParamError, parts: &[&str]) {
    let msg = e.to_string();
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn paper_nan_is_non_finite() {
    let e = PaperParams::try_new(PaperParamsSpec {
        supply_pressure_pa: f64::NAN,
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            ParamError::NonFinite {
                field: "supply_pressure_pa",
                ..
            }
        ),
        "{e:?}"
    );
    assert_message(&e, &["supply_pressure_pa", "NaN", "> 0"]);
    let e = PaperParams::try_new(PaperParamsSpec {
        bulk_modulus_pa: f64::INFINITY,
        ..Default::default()
    })
    .unwrap_err();
    assert!(matches!(
        e,
        ParamError::NonFinite {
            field: "bulk_modulus_pa",
            ..
        }
    ));
    assert_message(&e, &["bulk_modulus_pa", "inf"]);
}

#[test]
fn paper_negative_mass_is_out_of_range() {
    let e = PaperParams::try_new(PaperParamsSpec {
        mass_kg: -5.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_eq!(
        e,
        ParamError::OutOfRange {
            field: "mass_kg",
            value: -5.0,
            allowed: "> 0"
        }
    );
    assert_message(&e, &["mass_kg", "-5", "> 0"]);
}

#[test]
fn paper_negative_damping_and_zero_stiffness() {
    let e = PaperParams::try_new(PaperParamsSpec {
        viscous_damping_n_s_per_m: -1.0,
        ..Default::default()
    })
    .unwrap_err();
    assert_message(&e, &["viscous_damping_n_s_per_m", "-1", ">= 0"]);
    // Zero damping and stiffness are allowed.
    assert!(PaperParams::try_new(PaperParamsSpec {
        viscous_damping_n_s_per_m: 0.0,
        stiffness_n_per_m: 0.0,
        ..Default::default()
    })
    .is_ok());
}

#[test]
fn paper_discharge_coefficient_range() {
    for cd in [0.0, 1.2, -0.1] {
        let e = PaperParams::try_new(PaperParamsSpec {
            discharge_coefficient: cd,
            ..Default::default()
        })
        .unwrap_err();
        assert!(matches!(
            e,
            ParamError::OutOfRange {
                field: "discharge_coefficient",
                ..
            }
        ));
        assert_message(&e, &["discharge_coefficient", &format!("{cd}"), "(0, 1]"]);
    }
}

#[test]
fn paper_rod_area_larger_than_cap_is_inconsistent() {
    let e = PaperParams::try_new(PaperParamsSpec {
        rod_side_area_m2: 2.5e-3,
        ..Default::default()
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            ParamError::Inconsistent {
                field: "rod_side_area_m2",
                ..
            }
        ),
        "{e:?}"
    );
    assert_message(
        &e,
        &["rod_side_area_m2", "0.0025", "cap_area_m2", "0.00196"],
    );
    // n = 1 (double rod) is allowed.
    assert!(PaperParams::try_new(PaperParamsSpec {
        rod_side_area_m2: 1.96e-3,
        ..Default::default()
    })
    .is_ok());
}

#[test]
fn paper_return_pressure_too_high_is_inconsistent() {
    let e = PaperParams::try_new(PaperParamsSpec {
        return_pressure_pa: 6.0e6,
        ..Default::default()
    })
    .unwrap_err();
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "return_pressure_pa",
            ..
        }
    ));
    assert_message(&e, &["return_pressure_pa", "6000000", "n * ps"]);
}

#[test]
fn paper_scaling_is_revalidated() {
    let s = PaperParamsSpec::default().scaled(&ParameterScaling {
        mass: -1.0,
        ..Default::default()
    });
    assert!(matches!(
        PaperParams::try_new(s),
        Err(ParamError::OutOfRange {
            field: "mass_kg",
            ..
        })
    ));
    let s = PaperParamsSpec::default().scaled(&ParameterScaling {
        bulk_modulus: f64::NAN,
        ..Default::default()
    });
    assert!(matches!(
        PaperParams::try_new(s),
        Err(ParamError::NonFinite {
            field: "bulk_modulus_pa",
            ..
        })
    ));
}

fn tc(spec: TwoChamberSpec) -> ParamError {
    TwoChamberParams::try_new(spec).unwrap_err()
}

#[test]
fn two_chamber_nan_and_negative() {
    let e = tc(TwoChamberSpec {
        oil_density_kg_per_m3: f64::NAN,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::NonFinite {
            field: "oil_density_kg_per_m3",
            ..
        }
    ));
    assert_message(&e, &["oil_density_kg_per_m3", "NaN", "> 0"]);
    let e = tc(TwoChamberSpec {
        mass_kg: -3.0,
        ..Default::default()
    });
    assert_message(&e, &["mass_kg", "-3", "> 0"]);
    let e = tc(TwoChamberSpec {
        internal_leakage_m3_per_s_pa: -1e-12,
        ..Default::default()
    });
    assert_message(
        &e,
        &["internal_leakage_m3_per_s_pa", "-0.000000000001", ">= 0"],
    );
    let e = tc(TwoChamberSpec {
        volume_freeze_position_m: f64::NAN,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::NonFinite {
            field: "volume_freeze_position_m",
            ..
        }
    ));
}

#[test]
fn two_chamber_rod_area_larger_than_cap_is_inconsistent() {
    let e = tc(TwoChamberSpec {
        rod_side_area_m2: 2.0e-3,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "rod_side_area_m2",
            ..
        }
    ));
    assert_message(&e, &["rod_side_area_m2", "0.002", "cap_area_m2"]);
}

#[test]
fn two_chamber_stroke_making_a_volume_non_positive() {
    // 2 V1/A1 = 0.2041 m: a 0.21 m stroke empties the cap side at the retracted end.
    let e = tc(TwoChamberSpec {
        stroke_m: 0.21,
        ..Default::default()
    });
    assert!(
        matches!(
            e,
            ParamError::Inconsistent {
                field: "stroke_m",
                ..
            }
        ),
        "{e:?}"
    );
    assert_message(&e, &["stroke_m", "0.21", "cap_volume_m3", "> 0", "0.2040"]);
    // A small rod-side volume empties the rod side first.
    let e = tc(TwoChamberSpec {
        rod_side_volume_m3: 1.0e-4,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "stroke_m",
            ..
        }
    ));
    assert_message(&e, &["stroke_m", "0.18", "rod_side_volume_m3"]);
    let e = tc(TwoChamberSpec {
        stroke_m: 0.0,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::OutOfRange {
            field: "stroke_m",
            ..
        }
    ));
}

#[test]
fn two_chamber_valve_dynamics_fields() {
    let e = tc(TwoChamberSpec {
        valve_dynamics: ValveDynamics::FirstOrder {
            time_constant_s: 0.0,
        },
        ..Default::default()
    });
    assert_message(&e, &["valve_dynamics.time_constant_s", "0", "> 0"]);
    let e = tc(TwoChamberSpec {
        valve_dynamics: ValveDynamics::SecondOrder {
            natural_frequency_rad_s: 600.0,
            damping_ratio: f64::NAN,
        },
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::NonFinite {
            field: "valve_dynamics.damping_ratio",
            ..
        }
    ));
    let e = tc(TwoChamberSpec {
        spool_stroke_m: -1e-3,
        ..Default::default()
    });
    assert_message(&e, &["spool_stroke_m", "-0.001", "> 0"]);
}

#[test]
fn two_chamber_cross_field_checks() {
    let e = tc(TwoChamberSpec {
        static_friction_n: 50.0,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "static_friction_n",
            ..
        }
    ));
    assert_message(&e, &["static_friction_n", "50", "coulomb_friction_n = 100"]);
    let e = tc(TwoChamberSpec {
        pressure_floor_pa: 1.0e5,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "pressure_floor_pa",
            ..
        }
    ));
    assert_message(&e, &["pressure_floor_pa", "100000", "tank_pressure_pa"]);
    let e = tc(TwoChamberSpec {
        tank_pressure_pa: 7.0e6,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "tank_pressure_pa",
            ..
        }
    ));
    let e = tc(TwoChamberSpec {
        volume_freeze_position_m: 0.1,
        ..Default::default()
    });
    assert!(matches!(
        e,
        ParamError::Inconsistent {
            field: "volume_freeze_position_m",
            ..
        }
    ));
    assert_message(&e, &["volume_freeze_position_m", "0.1", "0.09"]);
    // A negative floor (below tank, e.g. a gauge vacuum) is fine.
    assert!(TwoChamberParams::try_new(TwoChamberSpec {
        pressure_floor_pa: -0.9e5,
        ..Default::default()
    })
    .is_ok());
}

#[test]
fn two_chamber_scaling_is_revalidated() {
    let s = TwoChamberSpec::default().scaled(&ParameterScaling {
        leakage: -1.0,
        ..Default::default()
    });
    assert!(matches!(
        TwoChamberParams::try_new(s),
        Err(ParamError::OutOfRange {
            field: "internal_leakage_m3_per_s_pa",
            ..
        })
    ));
    let s = TwoChamberSpec::default().scaled(&ParameterScaling {
        supply_pressure: 0.0,
        ..Default::default()
    });
    assert!(matches!(
        TwoChamberParams::try_new(s),
        Err(ParamError::OutOfRange {
            field: "supply_pressure_pa",
            ..
        })
    ));
}

#[test]
fn paper_divergence_bound_must_be_positive_and_finite() {
    assert_eq!(PaperParamsSpec::paper_eq23().divergence_bound_m, 0.1);
    for (v, needle) in [(0.0, "0"), (-0.2, "-0.2"), (f64::NAN, "NaN")] {
        let e = PaperParams::try_new(PaperParamsSpec {
            divergence_bound_m: v,
            ..Default::default()
        })
        .unwrap_err();
        assert_message(&e, &["divergence_bound_m", needle, "> 0"]);
    }
    // The default sits just inside eq. (23)'s oil column V1/A1 = V2/A2 = 0.102 m.
    let s = PaperParamsSpec::paper_eq23();
    let column = (s.cap_volume_m3 / s.cap_area_m2).min(s.rod_side_volume_m3 / s.rod_side_area_m2);
    assert!(s.divergence_bound_m < column && column < 0.103, "{column}");
}

/// The design model of a two-chamber cylinder: the same quantities, the chamber volumes at the
/// operating point (hand values for a cylinder frozen 30 mm out of mid-stroke), nothing of the
/// two-chamber model's extra effects.
#[test]
fn design_model_of_a_two_chamber_cylinder_is_the_same_cylinder() {
    let spec = TwoChamberSpec {
        supply_pressure_pa: 2.0e7,
        tank_pressure_pa: 3.0e5,
        cap_area_m2: 3.0e-3,
        rod_side_area_m2: 2.0e-3,
        cap_volume_m3: 8.0e-4,
        rod_side_volume_m3: 6.0e-4,
        stroke_m: 0.4,
        variable_volumes: false,
        volume_freeze_position_m: 0.03,
        mass_kg: 250.0,
        area_gradient_m: 6.0e-3,
        ..TwoChamberSpec::default()
    };
    let d = spec.design_model();
    // V1 + A1 y* = 8e-4 + 3e-3 * 0.03 = 8.9e-4; V2 - A2 y* = 6e-4 - 2e-3 * 0.03 = 5.4e-4.
    assert!(
        (d.cap_volume_m3 - 8.9e-4).abs() < 1e-18,
        "{}",
        d.cap_volume_m3
    );
    assert!((d.rod_side_volume_m3 - 5.4e-4).abs() < 1e-18);
    assert_eq!(d.supply_pressure_pa, 2.0e7);
    assert_eq!(d.return_pressure_pa, 3.0e5);
    assert_eq!((d.cap_area_m2, d.rod_side_area_m2), (3.0e-3, 2.0e-3));
    assert_eq!((d.mass_kg, d.area_gradient_m), (250.0, 6.0e-3));
    assert_eq!(d.divergence_bound_m, 0.2);
    assert!(PaperParams::try_new(d).is_ok());
    // With variable volumes the operating point is mid-stroke, where V1 and V2 are stated.
    let mid = TwoChamberSpec {
        variable_volumes: true,
        ..spec
    }
    .design_model();
    assert_eq!(
        (mid.cap_volume_m3, mid.rod_side_volume_m3),
        (8.0e-4, 6.0e-4)
    );
    // The default cylinder is eq. (23)'s: its design model is the paper's parameter set.
    let paper = TwoChamberSpec::default().design_model();
    assert_eq!(
        PaperParamsSpec {
            divergence_bound_m: 0.1,
            ..paper
        },
        PaperParamsSpec::paper_eq23()
    );
}
