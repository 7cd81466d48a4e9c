//! `vscpid analyze` end to end: its folder, its numbers against the scenario's keys, its errors.

use std::fs;

mod common;
use common::{run as vscpid, text};

const EXAMPLE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/twochamber-ideal-valve.toml"
);

#[test]
fn analyze_writes_the_csvs_plots_and_report_with_the_hand_natural_frequency() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("analysis");
    let out = vscpid(&["analyze", EXAMPLE, "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    for f in [
        "stroke.csv",
        "response.csv",
        "loops.csv",
        "convergence.csv",
        "bode.svg",
        "stroke.svg",
        "summary.json",
        "report.md",
        "report.html",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing; {stdout}");
    }
    // ωh = sqrt(βe(A1²/V1 + A2²/V2)/M + K/M) at mid-stroke with the example's (default) keys:
    // 1.4e9·(1.96e-3²/2e-4 + 1.47e-3²/1.5e-4)/100 + 1000/100.
    let hand = ((1.4e9 * (1.96e-3f64.powi(2) / 2e-4 + 1.47e-3f64.powi(2) / 1.5e-4) + 1000.0)
        / 100.0)
        .sqrt()
        / (2.0 * std::f64::consts::PI);
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    let got = json["natural_frequency_hz"].as_f64().unwrap();
    assert!((got / hand - 1.0).abs() < 1e-3, "{got} vs {hand}");
    let stroke = fs::read_to_string(out_dir.join("stroke.csv")).unwrap();
    assert!(stroke.starts_with("position_m,natural_frequency_hz,damping_ratio,formula_hz\n"));
    assert_eq!(stroke.lines().count(), 42);
    let response = fs::read_to_string(out_dir.join("response.csv")).unwrap();
    for l in ["plant,extension,", "PID,retraction,", "P,extension,"] {
        assert!(response.contains(l), "{l}");
    }
    let conv = fs::read_to_string(out_dir.join("convergence.csv")).unwrap();
    assert_eq!(conv.lines().count(), 4, "{conv}");
    let report = fs::read_to_string(out_dir.join("report.md")).unwrap();
    for h in [
        "## Hydraulic mode",
        "## Valve",
        "## Loops",
        "## Sample rate",
        "## Convergence",
    ] {
        assert!(report.contains(h), "{h}");
    }
    // The paper's PD gains are unstable on this plant's linearisation: said, not hidden.
    assert!(
        stdout.contains("PID is unstable in the linearisation"),
        "{stdout}"
    );
    assert!(stdout.contains("VSPID: no linear part"), "{stdout}");
}

#[test]
fn analyze_refuses_an_operating_point_outside_the_stroke_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("analysis");
    let out = vscpid(&[
        "analyze",
        EXAMPLE,
        "--position",
        "0.3",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(
        err.contains("position_m = 0.3") && err.contains("0.09"),
        "{err}"
    );
    assert!(!out_dir.exists());
}
