//! Test 9: the derivatives are finite for any finite state and input in a wide box (beyond the
//! stroke, pressures above ps and below 0, spool beyond its stroke), with effects on and off.

use proptest::prelude::*;
use vscpid_plant::{
    PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput, TwoChamberModel, TwoChamberParams,
    TwoChamberSpec, ValveDynamics,
};

fn specs() -> Vec<TwoChamberSpec> {
    vec![
        TwoChamberSpec::paper_defaults(),
        TwoChamberSpec::all_effects_off(),
        TwoChamberSpec {
            variable_volumes: true,
            end_stops: false,
            ..TwoChamberSpec::all_effects_off()
        },
        TwoChamberSpec {
            valve_dynamics: ValveDynamics::FirstOrder {
                time_constant_s: 5e-3,
            },
            spool_saturation: false,
            laminar_pressure_pa: 0.0,
            ..TwoChamberSpec::paper_defaults()
        },
    ]
}

proptest! {
    #[test]
    fn two_chamber_derivatives_are_finite(
        y in -1.0f64..1.0,
        v in -20.0f64..20.0,
        p1 in -5.0e7f64..5.0e7,
        p2 in -5.0e7f64..5.0e7,
        xv in -0.02f64..0.02,
        xv_dot in -50.0f64..50.0,
        cmd in -0.02f64..0.02,
        fl in -1.0e5f64..1.0e5,
        dfl in -1.0e6f64..1.0e6,
    ) {
        let x = [y, v, p1, p2, xv, xv_dot];
        let input = PlantInput { spool_command_m: cmd, load_force_n: fl, load_force_rate_n_per_s: dfl };
        for spec in specs() {
            let m = TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap());
            let mut dx = [f64::NAN; 6];
            m.derivatives(0.0, &x, &input, &mut dx);
            prop_assert!(dx.iter().all(|d| d.is_finite()), "{:?} at {:?}", dx, x);
            let out = m.outputs(&x, &input);
            prop_assert!(out.acceleration_m_s2.is_finite() && out.load_pressure_pa.is_finite());
        }
    }

    #[test]
    fn paper_derivatives_are_finite(
        y in -1.0f64..1.0,
        v in -20.0f64..20.0,
        a in -1.0e4f64..1.0e4,
        u in -1.0f64..1.0,
        fl in -1.0e5f64..1.0e5,
        dfl in -1.0e6f64..1.0e6,
    ) {
        let m = PaperModel::new(PaperParams::try_new(PaperParamsSpec::paper_eq23()).unwrap());
        let input = PlantInput { spool_command_m: u, load_force_n: fl, load_force_rate_n_per_s: dfl };
        let mut dx = [f64::NAN; 3];
        m.derivatives(0.0, &[y, v, a], &input, &mut dx);
        prop_assert!(dx.iter().all(|d| d.is_finite()), "{:?}", dx);
        let out = m.outputs(&[y, v, a], &input);
        prop_assert!(out.cap_pressure_pa.unwrap().is_finite() && out.rod_pressure_pa.unwrap().is_finite());
    }

    /// Mirror symmetry of the valve + chambers for n = 1 holds pointwise, for any state.
    #[test]
    fn symmetric_cylinder_rhs_is_odd(
        y in -0.08f64..0.08,
        v in -2.0f64..2.0,
        p1 in 0.0f64..7.0e6,
        p2 in 0.0f64..7.0e6,
        cmd in -0.002f64..0.002,
    ) {
        let spec = TwoChamberSpec {
            rod_side_area_m2: 1.96e-3,
            rod_side_volume_m3: 2.0e-4,
            valve_dynamics: ValveDynamics::None,
            ..TwoChamberSpec::paper_defaults()
        };
        let m = TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap());
        let (mut d, mut dm) = ([0.0; 6], [0.0; 6]);
        m.derivatives(0.0, &[y, v, p1, p2, 0.0, 0.0], &PlantInput { spool_command_m: cmd, ..Default::default() }, &mut d);
        m.derivatives(0.0, &[-y, -v, p2, p1, 0.0, 0.0], &PlantInput { spool_command_m: -cmd, ..Default::default() }, &mut dm);
        let tol = 1e-9;
        prop_assert!((d[1] + dm[1]).abs() <= tol * d[1].abs().max(1.0));
        prop_assert!((d[2] - dm[3]).abs() <= tol * d[2].abs().max(1.0));
        prop_assert!((d[3] - dm[2]).abs() <= tol * d[3].abs().max(1.0));
    }
}
