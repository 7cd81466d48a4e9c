//! A reference that leaves the cylinder's stroke is refused (or, allowed, warned about), and the
//! range it is judged by equals a brute-force scan of the trajectory.

use vscpid_sim::reference::{Reference, TableReference};
use vscpid_sim::scenario::plausibility_warnings;
use vscpid_sim::Scenario;

/// A two-chamber scenario (stroke 0.18 m: |x| <= 0.09 m) with a sinusoid of `amplitude_m`.
fn sinusoid_toml(amplitude_m: f64, extra: &str) -> String {
    format!(
        "name = \"long-sinusoid\"\nduration_s = 2.0\n{extra}\n\
         [plant]\nmodel = \"twochamber\"\n\
         [reference]\nkind = \"sinusoid\"\namplitude_m = {amplitude_m}\nfrequency_hz = 0.5\n\
         [[controllers]]\nkind = \"pid\"\n"
    )
}

#[test]
fn a_reference_beyond_the_stroke_is_refused_naming_the_range_and_the_key() {
    let err = Scenario::from_toml_str(&sinusoid_toml(0.5, ""))
        .unwrap_err()
        .to_string();
    for part in [
        "reference",
        "from -0.5 m to 0.5 m",
        "|x| <= plant.twochamber.stroke_m / 2 = 0.09 m",
        "allow_out_of_stroke = true",
    ] {
        assert!(err.contains(part), "{part:?} missing in: {err}");
    }
    // Inside the stroke the same file is fine and says nothing.
    let s = Scenario::from_toml_str(&sinusoid_toml(0.05, "")).unwrap();
    assert!(plausibility_warnings(&s).is_empty());
}

#[test]
fn allowed_it_runs_with_a_warning_and_the_key_round_trips() {
    let s = Scenario::from_toml_str(&sinusoid_toml(0.5, "allow_out_of_stroke = true")).unwrap();
    assert!(s.allow_out_of_stroke);
    let w = plausibility_warnings(&s);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].contains("leaves the stroke"), "{}", w[0]);
    assert!(w[0].contains("0.09 m"), "{}", w[0]);
    let text = s.to_toml_string();
    assert!(text.contains("allow_out_of_stroke = true"), "{text}");
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), s);
    // At its default the key is not written, so existing scenario files are unchanged.
    let inside = Scenario::from_toml_str(&sinusoid_toml(0.05, "")).unwrap();
    assert!(!inside.to_toml_string().contains("allow_out_of_stroke"));
}

#[test]
fn the_paper_model_is_bounded_by_its_divergence_bound() {
    let mut s = vscpid_sim::builtin("paper-static").unwrap();
    s.validate().unwrap();
    s.reference = vscpid_sim::reference::ReferenceSpec::Step {
        time_s: 0.5,
        initial_m: 0.0,
        height_m: 0.15,
    };
    let err = s.validate().unwrap_err().to_string();
    assert!(
        err.contains("plant.paper.divergence_bound_m = 0.1 m"),
        "{err}"
    );
    // A step after the end of the run never happens.
    s.reference = vscpid_sim::reference::ReferenceSpec::Step {
        time_s: 5.0,
        initial_m: 0.0,
        height_m: 0.15,
    };
    s.validate().unwrap();
}

/// The range against a scan of the trajectory at 10 µs: the exact extremes lie within the scan's
/// resolution of the scanned ones (sinusoid crests inside the window, a smooth step cut off
/// by the end of the run, steps on either side of the end, a table whose spline overshoots
/// its knots).
#[test]
fn the_range_equals_a_brute_force_scan() {
    let refs = [
        Reference::Sinusoid {
            offset_m: 0.01,
            amplitude_m: 0.05,
            frequency_hz: 0.25,
            phase_rad: 0.0,
        },
        Reference::Sinusoid {
            offset_m: 0.0,
            amplitude_m: -0.04,
            frequency_hz: 0.3,
            phase_rad: 2.0,
        },
        Reference::Sinusoid {
            offset_m: 0.0,
            amplitude_m: 0.03,
            frequency_hz: 0.05,
            phase_rad: 1.0,
        },
        // A phase far beyond 2π (reduced before the crests are placed).
        Reference::Sinusoid {
            offset_m: 0.0,
            amplitude_m: 0.02,
            frequency_hz: 0.2,
            phase_rad: 1e6 + 0.3,
        },
        Reference::SmoothStep {
            start_s: 0.5,
            duration_s: 2.0,
            initial_m: -0.02,
            height_m: 0.06,
        },
        Reference::Step {
            time_s: 0.2,
            initial_m: 0.01,
            height_m: -0.03,
        },
        Reference::Step {
            time_s: 3.0,
            initial_m: 0.01,
            height_m: -0.03,
        },
        // Knots 0 -> 0.04 -> 0 -> -0.03 -> -0.03: the natural spline swings past them.
        Reference::Table(
            TableReference::try_new(
                vec![0.3, 0.8, 1.1, 2.0, 3.5],
                vec![0.0, 0.04, 0.0, -0.03, -0.03],
            )
            .unwrap(),
        ),
    ];
    for duration_s in [0.7, 1.0, 2.9, 4.5] {
        for r in &refs {
            let (lo, hi) = r.position_range(duration_s);
            let n = (duration_s * 1e5) as u64;
            let (mut slo, mut shi) = (f64::INFINITY, f64::NEG_INFINITY);
            for k in 0..=n {
                let y = r.sample(k as f64 * 1e-5).position_m;
                slo = slo.min(y);
                shi = shi.max(y);
            }
            let y_end = r.sample(duration_s).position_m;
            slo = slo.min(y_end);
            shi = shi.max(y_end);
            // The scan never goes beyond the exact range, and comes within 1e-9 m of it.
            assert!(lo <= slo + 1e-15 && hi >= shi - 1e-15, "{r:?} {duration_s}");
            assert!(
                slo - lo <= 1e-9 && hi - shi <= 1e-9,
                "{r:?} {duration_s}: exact [{lo}, {hi}], scan [{slo}, {shi}]"
            );
        }
    }
}

/// Extreme phases and frequencies give a range at once (a phase of 1e300 once made the crest
/// search count in steps that no longer changed its counter).
#[test]
fn extreme_sinusoids_give_a_range_at_once() {
    for (phase_rad, frequency_hz) in [(1e300, 0.1), (-1e300, 0.3), (0.0, 1e-300), (f64::MAX, 0.4)] {
        let r = Reference::Sinusoid {
            offset_m: 0.0,
            amplitude_m: 0.05,
            frequency_hz,
            phase_rad,
        };
        let (lo, hi) = r.position_range(2.0);
        assert!(
            lo <= hi && lo >= -0.05 && hi <= 0.05,
            "{phase_rad} {frequency_hz}: [{lo}, {hi}]"
        );
    }
}
