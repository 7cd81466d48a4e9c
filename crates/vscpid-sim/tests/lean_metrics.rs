//! The lean metric modes (`MetricNeeds`) compute bit-identical values for every metric they
//! compute, on real scenarios, and leave the others blank.

use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{builtin, run_scenario, run_scenario_with_metrics, MetricNeeds, Metrics};

fn bits(x: f64) -> u64 {
    x.to_bits()
}

fn obits(x: Option<f64>) -> Option<u64> {
    x.map(f64::to_bits)
}

/// Asserts that every field `needs` computes is bit-identical in `lean` and `full`, and that the
/// others are `NaN` / `None`.
fn check(lean: &Metrics, full: &Metrics, needs: MetricNeeds, what: &str) {
    assert_eq!(lean.samples, full.samples, "{what}: samples");
    assert_eq!(bits(lean.rmse_m), bits(full.rmse_m), "{what}: rmse");
    assert_eq!(
        bits(lean.max_abs_error_m),
        bits(full.max_abs_error_m),
        "{what}: max_abs"
    );
    assert_eq!(bits(lean.iae_m_s), bits(full.iae_m_s), "{what}: iae");
    let plain = |on: bool, l: f64, f: f64, name: &str| {
        if on {
            assert_eq!(bits(l), bits(f), "{what}: {name}");
        } else {
            assert!(l.is_nan(), "{what}: {name} should be NaN, is {l}");
        }
    };
    let opt = |on: bool, l: Option<f64>, f: Option<f64>, name: &str| {
        if on {
            assert_eq!(obits(l), obits(f), "{what}: {name}");
        } else {
            assert_eq!(l, None, "{what}: {name} should be None");
        }
    };
    plain(needs.error_integrals, lean.ise_m2_s, full.ise_m2_s, "ise");
    plain(
        needs.error_integrals,
        lean.itae_m_s2,
        full.itae_m_s2,
        "itae",
    );
    plain(
        needs.control,
        lean.effort_u2_s,
        full.effort_u2_s,
        "effort_u2",
    );
    plain(
        needs.control,
        lean.effort_abs_u_s,
        full.effort_abs_u_s,
        "effort_abs",
    );
    plain(
        needs.control,
        lean.chattering_u_per_s,
        full.chattering_u_per_s,
        "chattering",
    );
    plain(
        needs.control,
        lean.zero_crossings_per_s,
        full.zero_crossings_per_s,
        "zero_crossings",
    );
    plain(
        needs.steady_state,
        lean.steady_state_error_m,
        full.steady_state_error_m,
        "steady_state",
    );
    plain(
        needs.direction,
        lean.max_abs_error_extension_m,
        full.max_abs_error_extension_m,
        "extension",
    );
    plain(
        needs.direction,
        lean.max_abs_error_retraction_m,
        full.max_abs_error_retraction_m,
        "retraction",
    );
    opt(
        needs.settling,
        lean.settling_time_s,
        full.settling_time_s,
        "settling",
    );
    opt(
        needs.settling,
        lean.overshoot_percent,
        full.overshoot_percent,
        "overshoot",
    );
    opt(
        needs.disturbance,
        lean.disturbance_peak_error_m,
        full.disturbance_peak_error_m,
        "disturbance_peak",
    );
    opt(
        needs.disturbance,
        lean.recovery_time_s,
        full.recovery_time_s,
        "recovery",
    );
    opt(
        needs.phase_lag,
        lean.phase_lag_deg,
        full.phase_lag_deg,
        "phase_lag",
    );
    opt(
        needs.reversal_roughness,
        lean.reversal_roughness_m_per_s,
        full.reversal_roughness_m_per_s,
        "roughness",
    );
    opt(
        needs.saturation,
        lean.spool_at_stop_fraction,
        full.spool_at_stop_fraction,
        "spool_at_stop",
    );
    opt(
        needs.saturation,
        lean.spool_command_at_stop_fraction,
        full.spool_command_at_stop_fraction,
        "spool_command_at_stop",
    );
    plain(
        needs.saturation,
        lean.control_at_limit_fraction,
        full.control_at_limit_fraction,
        "control_at_limit",
    );
}

/// `ALL`, `CORE` and each single optional group.
fn modes() -> Vec<(&'static str, MetricNeeds)> {
    let c = MetricNeeds::CORE;
    vec![
        ("all", MetricNeeds::ALL),
        ("core", c),
        (
            "error_integrals",
            MetricNeeds {
                error_integrals: true,
                ..c
            },
        ),
        ("control", MetricNeeds { control: true, ..c }),
        (
            "steady_state",
            MetricNeeds {
                steady_state: true,
                ..c
            },
        ),
        (
            "direction",
            MetricNeeds {
                direction: true,
                ..c
            },
        ),
        (
            "settling",
            MetricNeeds {
                settling: true,
                ..c
            },
        ),
        (
            "disturbance",
            MetricNeeds {
                disturbance: true,
                ..c
            },
        ),
        (
            "phase_lag",
            MetricNeeds {
                phase_lag: true,
                ..c
            },
        ),
        (
            "reversal_roughness",
            MetricNeeds {
                reversal_roughness: true,
                ..c
            },
        ),
        (
            "saturation",
            MetricNeeds {
                saturation: true,
                ..c
            },
        ),
    ]
}

#[test]
fn default_is_all() {
    assert_eq!(MetricNeeds::default(), MetricNeeds::ALL);
    assert_eq!(MetricNeeds::CORE.union(MetricNeeds::ALL), MetricNeeds::ALL);
}

#[test]
fn lean_modes_match_full_bit_for_bit_on_real_scenarios() {
    for (name, model) in [
        ("paper-dynamic", PlantModelKind::Twochamber),
        ("paper-static", PlantModelKind::Twochamber),
        ("paper-dynamic", PlantModelKind::Paper),
    ] {
        let mut s = builtin(name).unwrap();
        s.plant.model = model;
        if model == PlantModelKind::Twochamber {
            // As the Monte Carlo study (the paper model needs its default 4).
            s.sample.substeps = 1;
        }
        for ci in 0..s.controllers.len() {
            let full = run_scenario(&s, ci, &mut []).unwrap();
            // Every metric the scenario defines is really there in the full run.
            assert!(full.metrics.disturbance_peak_error_m.is_some());
            if name == "paper-dynamic" {
                assert!(full.metrics.phase_lag_deg.is_some());
                assert!(full.metrics.reversal_roughness_m_per_s.is_some());
            } else {
                assert!(full.metrics.overshoot_percent.is_some());
            }
            for (mode, needs) in modes() {
                let lean = run_scenario_with_metrics(&s, ci, needs, &mut []).unwrap();
                let what = format!("{name}/{model:?}/controller {ci}/{mode}");
                assert_eq!(lean.stats, full.stats, "{what}: stats");
                check(&lean.metrics, &full.metrics, needs, &what);
            }
        }
    }
}
