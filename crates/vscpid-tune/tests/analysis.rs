//! The linear analysis against hand formulas and against the simulated nonlinear plant.

use std::path::Path;

use vscpid_sim::observer::Recorder;
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::{ControllerSpec, PidSpec, Scenario};
use vscpid_tune::{analyze, AnalysisOptions, TuneError};

fn example(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name);
    Scenario::from_toml_file(&path).unwrap()
}

fn quick() -> AnalysisOptions {
    AnalysisOptions {
        convergence: false,
        ..AnalysisOptions::default()
    }
}

/// `ωh² = (βe(A1²/V1 + A2²/V2) + K)/M` with the chamber volumes `V1 = V10 + A1 y`,
/// `V2 = V20 − A2 y` of the scenario's own keys, computed here by hand.
#[test]
fn the_natural_frequency_of_the_ideal_valve_example_is_the_hand_formula_across_the_stroke() {
    let s = example("twochamber-ideal-valve.toml");
    let a = analyze(&s, &quick()).unwrap();
    let p = &s.plant.twochamber;
    let hand = |y: f64| {
        let v1 = p.cap_volume_m3 + p.cap_area_m2 * y;
        let v2 = p.rod_side_volume_m3 - p.rod_side_area_m2 * y;
        ((p.bulk_modulus_pa * (p.cap_area_m2.powi(2) / v1 + p.rod_side_area_m2.powi(2) / v2)
            + p.stiffness_n_per_m)
            / p.mass_kg)
            .sqrt()
    };
    // Mid-stroke: 1.4e9·(1.96e-3²/2e-4 + 1.47e-3²/1.5e-4)/100 → about 686 rad/s (109 Hz).
    let w0 = a.operating_point.natural_frequency_rad_s;
    assert!((w0 / hand(0.0) - 1.0).abs() < 1e-3, "{w0} vs {}", hand(0.0));
    assert!((680.0..692.0).contains(&w0), "{w0}");
    assert_eq!(a.stroke.len(), 41);
    for pt in &a.stroke {
        let h = hand(pt.position_m);
        assert!(
            (pt.natural_frequency_rad_s / h - 1.0).abs() < 1e-3,
            "y = {}: {} vs {h}",
            pt.position_m,
            pt.natural_frequency_rad_s
        );
    }
    // The lowest is where dω²/dy = 0: A1²/V1² · A1 = A2²/V2² · A2 (by hand, on the grid).
    let y_min = a.lowest.position_m;
    let grid_best = a
        .stroke
        .iter()
        .map(|pt| (pt.position_m, hand(pt.position_m)))
        .min_by(|x, y| x.1.total_cmp(&y.1))
        .unwrap();
    assert_eq!(y_min, grid_best.0);
    // Viscous damping alone: ζ ≈ B/(2 M ωh) (the closed valve's Kc is 0 at null, the
    // leakage is 1e-13 m³/s/Pa).
    let zeta = p.viscous_damping_n_s_per_m / (2.0 * p.mass_kg * w0);
    let z = a.operating_point.damping_ratio;
    assert!(z >= 0.9 * zeta && z < 3.0 * zeta, "ζ {z} vs viscous {zeta}");
}

/// Kq of the cap port by hand: `Cd·w·sqrt(2(ps − p1)/ρ)` extending, `Cd·w·sqrt(2 p1/ρ)`
/// retracting (tank at 0), with the rest pressure p1 the analysis reports; Kc = 0 at null.
#[test]
fn the_valve_coefficients_are_the_orifice_equation_by_hand() {
    let s = example("twochamber-ideal-valve.toml");
    let a = analyze(&s, &quick()).unwrap();
    let p = &s.plant.twochamber;
    let [ext, ret] = a.valve.unwrap();
    let cdw = p.discharge_coefficient * p.area_gradient_m;
    let rho = p.oil_density_kg_per_m3;
    let ps = p.supply_pressure_pa;
    // The orifice is regularised: sqrt-law above the laminar pressure (1e5 Pa), within 1 %.
    let kq_ext = cdw * (2.0 * (ps - ext.cap_pressure_pa) / rho).sqrt();
    let kq_ret = cdw * (2.0 * ret.cap_pressure_pa / rho).sqrt();
    assert!(
        (ext.flow_gain_m2_per_s / kq_ext - 1.0).abs() < 0.01,
        "{ext:?} {kq_ext}"
    );
    assert!(
        (ret.flow_gain_m2_per_s / kq_ret - 1.0).abs() < 0.01,
        "{ret:?} {kq_ret}"
    );
    assert!(ext.flow_pressure_m3_per_s_pa.abs() < 1e-15, "{ext:?}");
    // Rest pressures of the closed valve: n³ ps/(1 + n³) on the cap side.
    let n = p.rod_side_area_m2 / p.cap_area_m2;
    let p1 = n.powi(3) * ps / (1.0 + n.powi(3));
    assert!((ext.cap_pressure_pa / p1 - 1.0).abs() < 1e-3);
    // A spool opening gives Kc = Kq·xv/(2(ps − p1))·... : −∂Q1/∂p1 = Cd w xv /sqrt(2ρ(ps − p1)).
    let xv = 1e-4;
    let b = analyze(
        &s,
        &AnalysisOptions {
            spool_opening_m: xv,
            ..quick()
        },
    )
    .unwrap();
    let kc = cdw * xv / (2.0 * rho * (ps - p1)).sqrt();
    let got = b.valve.unwrap()[0].flow_pressure_m3_per_s_pa;
    assert!((got / kc - 1.0).abs() < 0.02, "{got} vs {kc}");
}

/// The P controller's gain margin against the textbook rule for a valve-controlled cylinder:
/// with `P(s) = Kv/(s(s²/ωh² + 2ζh s/ωh + 1))`, `|L(jωh)| = Kv/(2 ζh ωh)`, so the gain margin
/// is `20·log10(2 ζh ωh / Kv)` (Merritt 1967, §8: the loop is stable for `Kv < 2 ζh ωh`), with
/// `Kv = kp·unit·Kq/A1` from the orifice equation, in each direction. The resonance is narrower
/// than the frequency grid's spacing: this holds only because the crossing is refined.
#[test]
fn the_p_gain_margin_is_the_hydraulic_damping_rule() {
    let s = example("twochamber-ideal-valve.toml");
    let a = analyze(&s, &quick()).unwrap();
    let r = a.p_only.kp_range.unwrap();
    assert!(
        r.lowest_at_scan_edge && !r.highest_at_scan_edge && r.contiguous,
        "{r:?}"
    );
    let unit = s.controller.output_unit.spool_m_per_unit();
    let p = &s.plant.twochamber;
    let (cdw, rho, ps) = (
        p.discharge_coefficient * p.area_gradient_m,
        p.oil_density_kg_per_m3,
        p.supply_pressure_pa,
    );
    let n = p.rod_side_area_m2 / p.cap_area_m2;
    let p1 = n.powi(3) * ps / (1.0 + n.powi(3));
    let p2 = n * n * (ps - p1);
    // Cap and rod ports' flow gains extending (supply to cap, rod to tank) and retracting
    // (cap to tank, supply to rod).
    let kq = [
        (
            cdw * (2.0 * (ps - p1) / rho).sqrt(),
            cdw * (2.0 * p2 / rho).sqrt(),
        ),
        (
            cdw * (2.0 * p1 / rho).sqrt(),
            cdw * (2.0 * (ps - p2) / rho).sqrt(),
        ),
    ];
    // The low-frequency velocity of the linearised chambers: with p1' = βe/V1 (Kq1 xv − A1 v)
    // and p2' = βe/V2 (A2 v − Kq2 xv) and no net force change, A1 p1' = A2 p2'.
    let (v1, v2) = (p.cap_volume_m3, p.rod_side_volume_m3);
    let (a1, a2) = (p.cap_area_m2, p.rod_side_area_m2);
    let kv_per_spool =
        |(k1, k2): (f64, f64)| (a1 * k1 / v1 + a2 * k2 / v2) / (a1 * a1 / v1 + a2 * a2 / v2);
    let (z, w) = (
        a.operating_point.damping_ratio,
        a.operating_point.natural_frequency_rad_s,
    );
    for (d, &k) in kq.iter().enumerate() {
        assert!((a.valve.unwrap()[d].velocity_gain_per_s / kv_per_spool(k) - 1.0).abs() < 0.01);
        let kv = r.highest * unit * kv_per_spool(k);
        let rule = 20.0 * (2.0 * z * w / kv).log10();
        let got = a.p_only.margins[d].gain_margin_db;
        assert!(
            (got - rule).abs() < 0.5,
            "direction {d}: {got} dB vs rule {rule} dB"
        );
    }
    // The top of the range is within one scan step (0.5 dB) of 6 dB in the worse direction.
    let gm = a.p_only.worse().gain_margin_db;
    assert!((6.0..6.6).contains(&gm), "{gm}");
}

/// The closed-loop bandwidth predicted for a P controller against a simulated 1 mm step of
/// the nonlinear plant: `1/τ` with `τ` the time to 63.2 % of the step.
#[test]
fn the_predicted_p_bandwidth_matches_a_simulated_small_step_within_20_percent() {
    let base = example("twochamber-ideal-valve.toml");
    let a = analyze(&base, &quick()).unwrap();
    let kp = a.p_only.kp.unwrap();
    let mut s = base.clone();
    s.controllers = vec![ControllerSpec::Pid(PidSpec {
        name: "P".into(),
        kp,
        ki: 0.0,
        kd: 0.0,
        velocity_feedforward: 0.0,
        ..PidSpec::default()
    })];
    s.disturbance.clear();
    let height = 1e-3;
    let t0 = 0.05;
    s.reference = ReferenceSpec::Step {
        time_s: t0,
        initial_m: 0.0,
        height_m: height,
    };
    let pred = analyze(&s, &quick()).unwrap();
    let wb = pred.loops[0].closed_loop_bandwidth_rad_s[0];
    assert!(wb.is_finite(), "{pred:?}");
    s.duration_s = t0 + 8.0 / wb;
    let mut rec = Recorder::default();
    vscpid_sim::run_scenario(&s, 0, &mut [&mut rec]).unwrap();
    let t63 = rec
        .records
        .iter()
        .find(|r| r.time_s > t0 && r.plant.position_m >= 0.632 * height)
        .expect("reaches 63 %")
        .time_s
        - t0;
    let measured = 1.0 / t63;
    println!("kp {kp}: predicted {wb} rad/s, simulated {measured} rad/s");
    assert!((measured / wb - 1.0).abs() < 0.2, "{measured} vs {wb}");
}

#[test]
fn the_sample_rate_advice_follows_its_two_rules() {
    let s = example("twochamber-ideal-valve.toml");
    let a = analyze(&s, &quick()).unwrap();
    let wc = a
        .loops
        .iter()
        .flat_map(|l| l.margins.iter())
        .filter(|m| m.gain_margin_db > 0.0 && m.phase_margin_deg > 0.0)
        .map(|m| m.crossover_rad_s)
        .fold(f64::NAN, f64::max);
    let wh = a.stroke.iter().map(|p| p.formula_rad_s).fold(0.0, f64::max);
    let r = a.sample_rate;
    // The paper's PD gains on this plant are unstable in the linearisation (they run held by
    // the spool's saturation): no loop sets the crossover rule here.
    assert!(wc.is_nan() && r.from_crossover_hz.is_nan(), "{wc} {r:?}");
    assert!((r.from_hydraulic_hz / (10.0 * wh / (2.0 * std::f64::consts::PI)) - 1.0).abs() < 1e-3);
    assert_eq!(r.suggested_hz, r.from_hydraulic_hz);
    // With a P controller at its largest gain meeting the margins, the crossover rule.
    let mut p = s.clone();
    p.controllers = vec![ControllerSpec::Pid(PidSpec {
        kp: a.p_only.kp.unwrap(),
        ki: 0.0,
        kd: 0.0,
        velocity_feedforward: 0.0,
        ..PidSpec::default()
    })];
    let b = analyze(&p, &quick()).unwrap();
    let wc = b.loops[0].margins[0]
        .crossover_rad_s
        .max(b.loops[0].margins[1].crossover_rad_s);
    assert!((b.sample_rate.from_crossover_hz / (wc / 0.15) - 1.0).abs() < 1e-12);
    assert_eq!(r.scenario_hz, s.sample.rate_hz);
}

#[test]
fn an_operating_point_outside_the_stroke_is_an_error_naming_it() {
    let s = example("twochamber-ideal-valve.toml");
    let e = analyze(
        &s,
        &AnalysisOptions {
            position_m: 0.5,
            ..quick()
        },
    )
    .unwrap_err();
    assert!(matches!(e, TuneError::Option { .. }), "{e}");
    let text = e.to_string();
    assert!(
        text.contains("position_m = 0.5") && text.contains("0.09"),
        "{text}"
    );
    for bad in [f64::NAN, -1e-3] {
        let e = analyze(
            &s,
            &AnalysisOptions {
                spool_opening_m: bad,
                ..quick()
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("spool_opening_m"), "{e}");
    }
}
