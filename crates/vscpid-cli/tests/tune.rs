//! End-to-end tests of `vscpid tune`: its outputs, the runnable tuned scenario, and refusals
//! that write nothing.

use std::fs;

mod common;
use common::{run as vscpid, text};

#[test]
fn tune_writes_the_tuned_scenario_history_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = vscpid(&[
        "tune",
        "paper-dynamic",
        "--controller",
        "PID",
        "--tune",
        "kp,kd",
        "--evaluations",
        "12",
        "--pareto",
        "1",
        "--ignore",
        "margins",
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("controller PID: kp, kd"), "{stdout}");
    for f in [
        "tuned.toml",
        "history.csv",
        "pareto.csv",
        "summary.json",
        "report.md",
        "report.html",
        "trajectories.svg",
        "spool.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let history = fs::read_to_string(out.join("history.csv")).unwrap();
    assert!(
        history.starts_with("evaluation,kp,kd,objective,feasible,"),
        "{history}"
    );
    assert_eq!(history.lines().count(), 13, "the start and 12 candidates");
    let manifest = fs::read_to_string(out.join(".vscpid-manifest.toml")).unwrap();
    assert!(manifest.contains("complete = true"));
    let run = dir.path().join("run");
    let o = vscpid(&[
        "run",
        out.join("tuned.toml").to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}

#[test]
fn bad_tune_input_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    for (args, expected) in [
        (vec!["--tune", "kpp"], "did you mean `kp`"),
        (
            vec!["--tune", "kp", "--bounds", "kp=1:10"],
            "lies outside the bounds 1:10",
        ),
        (
            vec!["--tune", "kp", "--controller", "PDI"],
            "did you mean `PID`",
        ),
        (
            vec!["--tune", "kp", "--aggregate", "median"],
            "mean, p90 or worst",
        ),
        (
            vec!["--tune", "kp", "--ignore", "spoool"],
            "one of spool, roughness",
        ),
        (
            vec![
                "--tune",
                "kp",
                "--pressure-margin",
                "0.99",
                "--evaluations",
                "6",
            ],
            "the closest is kp = ",
        ),
    ] {
        let mut a = vec![
            "tune",
            "twochamber-dynamic.toml",
            "--out",
            out.to_str().unwrap(),
            "-q",
        ];
        let example = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/twochamber-dynamic.toml");
        let example = example.to_str().unwrap().to_string();
        a[1] = &example;
        a.extend(args.iter().copied());
        let o = vscpid(&a);
        assert!(!o.status.success(), "{a:?}");
        let err = text(&o.stderr);
        assert!(err.contains(expected), "{a:?}: {err}");
        assert!(!out.exists(), "{a:?} wrote --out");
    }
}
