//! End-to-end tests of the `vscpid` binary.

use std::fs;
use std::path::Path;

mod common;
use common::{run as vscpid, text};

fn builtin_toml(name: &str) -> String {
    let out = vscpid(&["scenario", name]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    text(&out.stdout)
}

/// Replaces the first line starting with `key =` (after `after`, if given) by `key = value`.
fn set_key(toml: &str, after: Option<&str>, key: &str, value: &str) -> String {
    let mut seen_after = after.is_none();
    let mut done = false;
    toml.lines()
        .map(|line| {
            if Some(line.trim()) == after {
                seen_after = true;
            }
            if !done && seen_after && line.starts_with(&format!("{key} =")) {
                done = true;
                format!("{key} = {value}")
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn hidden_files(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        // The folder's manifest and lock file are the hidden files vscpid keeps
        // (docs/reliability.md).
        .filter(|n| n.starts_with('.') && n != ".vscpid-manifest.toml" && n != ".vscpid-lock")
        .collect()
}

#[test]
fn every_command_has_help() {
    // The subcommands as `vscpid --help` lists them, so a new one is checked too.
    let top = text(&vscpid(&["--help"]).stdout);
    let commands: Vec<&str> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .collect();
    for expected in [
        "reproduce",
        "run",
        "montecarlo",
        "tune",
        "identify",
        "excite",
        "fmu",
        "analyze",
    ] {
        assert!(
            commands.contains(&expected),
            "{expected} not in {commands:?}"
        );
    }
    for cmd in commands {
        let out = vscpid(&[cmd, "--help"]);
        assert!(out.status.success(), "{cmd}");
        let help = text(&out.stdout);
        assert!(help.contains("Usage"), "{cmd}: {help}");
    }
    // The long help documents the outputs.
    let help = text(&vscpid(&["reproduce", "--help"]).stdout);
    assert!(help.contains("fig3_static_trajectories_{model}.svg") && help.contains("metrics.csv"));
    let help = text(&vscpid(&["run", "--help"]).stdout);
    assert!(help.contains("{scenario}_{controller}.csv"));
    let help = text(&vscpid(&["analyze", "--help"]).stdout);
    assert!(help.contains("bode.svg") && help.contains("convergence.csv"));
}

#[test]
fn scenario_lists_and_prints_complete_toml() {
    let out = vscpid(&["scenario", "--list"]);
    assert!(out.status.success());
    let list = text(&out.stdout);
    assert!(list.contains("paper-static") && list.contains("paper-dynamic"));
    let toml = builtin_toml("paper-dynamic");
    for key in [
        "[plant.paper]",
        "[reference]",
        "kind = \"sinusoid\"",
        "[[controllers]]",
    ] {
        assert!(toml.contains(key), "missing {key}");
    }
    let out = vscpid(&["scenario", "no-such"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("paper-static"));
}

/// `--resolved FILE` prints the file with its datasheet keys as raw values, which reads back to
/// the same scenario; a datasheet key beside its raw key fails naming both.
#[test]
fn scenario_resolved_prints_the_raw_values_of_datasheet_keys() {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/datasheet-cylinder.toml"
    );
    let out = vscpid(&["scenario", "--resolved", example]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let resolved = text(&out.stdout);
    assert!(!resolved.contains("bore_diameter_m"), "{resolved}");
    assert!(resolved.contains("cap_area_m2 = 0.00311724"), "{resolved}");
    assert!(resolved.contains("# design model: derived from the two-chamber cylinder"));
    let back = vscpid_sim::Scenario::from_toml_str(&resolved).unwrap();
    let original = vscpid_sim::Scenario::from_toml_file(std::path::Path::new(example)).unwrap();
    assert_eq!(back.plant, original.plant);
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("both.toml");
    std::fs::write(
        &bad,
        "name = \"both\"\nduration_s = 1.0\n[plant]\nmodel = \"twochamber\"\n\
         [plant.twochamber]\nbore_diameter_m = 0.063\nrod_diameter_m = 0.036\ncap_area_m2 = 3e-3\n",
    )
    .unwrap();
    let out = vscpid(&["scenario", "--resolved", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let e = text(&out.stderr);
    assert!(
        e.contains("plant.twochamber.bore_diameter_m")
            && e.contains("plant.twochamber.cap_area_m2"),
        "{e}"
    );
}

/// A file whose every controller diverges writes its outputs (they say why) and exits
/// non-zero; with one controller that completes it exits 0.
#[test]
fn run_exits_non_zero_when_every_controller_fails() {
    let dir = tempfile::tempdir().unwrap();
    let diverging = "[[controllers]]\nkind = \"pid\"\nname = \"A\"\nkp = 1.0e6\nkd = 0.0\n\
                     [[controllers]]\nkind = \"pid\"\nname = \"B\"\nkp = 2.0e6\nkd = 0.0\n";
    let head = "name = \"diverge\"\nduration_s = 0.2\n[sample]\nrate_hz = 1000.0\n";
    for (file, extra, ok) in [
        ("all.toml", "", false),
        (
            "one.toml",
            "[[controllers]]\nkind = \"pid\"\nname = \"C\"\nkp = 100.0\nkd = 0.0\n",
            true,
        ),
    ] {
        let path = dir.path().join(file);
        std::fs::write(&path, format!("{head}{diverging}{extra}")).unwrap();
        let out_dir = dir.path().join(format!("out-{file}"));
        let out = vscpid(&[
            "run",
            path.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert_eq!(out.status.success(), ok, "{file}: {}", text(&out.stderr));
        let metrics = std::fs::read_to_string(out_dir.join("metrics.csv")).unwrap();
        assert_eq!(metrics.matches(",failed: diverged").count(), 2, "{metrics}");
        if !ok {
            assert!(
                text(&out.stderr).contains("every controller of"),
                "{}",
                text(&out.stderr)
            );
        }
    }
}

#[test]
fn reproduce_writes_csvs_metrics_figures_and_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("repro");
    let out = vscpid(&["reproduce", "--quiet", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));

    for exp in ["static", "dynamic"] {
        for model in ["paper", "twochamber"] {
            for ctl in ["pid", "vspid", "vscpid"] {
                let f = out_dir.join(format!("{exp}_{model}_{ctl}.csv"));
                let csv = fs::read_to_string(&f).unwrap_or_else(|_| panic!("{f:?}"));
                assert!(csv.starts_with("time_s,"), "{f:?}");
                assert!(csv.lines().count() > 100, "{f:?}");
            }
        }
    }

    let metrics = fs::read_to_string(out_dir.join("metrics.csv")).unwrap();
    let lines: Vec<&str> = metrics.lines().collect();
    assert_eq!(lines.len(), 13);
    assert!(lines[0].starts_with("experiment,model,controller,status,"));
    for col in [
        "rmse_m",
        "settling_time_s",
        "disturbance_peak_error_m",
        "phase_lag_deg",
    ] {
        assert!(lines[0].contains(col), "missing column {col}");
    }

    let svgs: Vec<_> = fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    assert!(svgs.len() >= 8, "{} SVGs", svgs.len());
    for fig in ["fig3", "fig4", "fig5", "fig6"] {
        for model in ["paper", "twochamber"] {
            let svg = svgs
                .iter()
                .find(|p| {
                    let n = p.file_name().unwrap().to_string_lossy();
                    n.starts_with(fig) && n.ends_with(&format!("_{model}.svg"))
                })
                .unwrap_or_else(|| panic!("no {fig} for {model}"));
            let body = fs::read_to_string(svg).unwrap();
            assert!(body.contains("<text"), "{svg:?} has no text");
            assert!(body.contains("time [s]"), "{svg:?}");
        }
    }

    let html = fs::read_to_string(out_dir.join("report.html")).unwrap();
    assert!(html.contains("<svg"), "SVGs are inlined");
    assert!(!html.contains("<img") && !html.contains("<link") && !html.contains("<script"));
    for model in ["paper", "twochamber"] {
        for n in 1..=6 {
            let head = format!("Claim {n} ({model} model)");
            let at = html.find(&head).unwrap_or_else(|| panic!("missing {head}"));
            let rest = &html[at..];
            let verdict = rest.find("Verdict: ").expect("a verdict follows");
            let v = &rest[verdict + 9..];
            assert!(
                v.starts_with("holds") || v.starts_with("partly") || v.starts_with("does not hold"),
                "{head}: {}",
                &v[..40.min(v.len())]
            );
        }
    }
    let md = fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(md.contains("Theorem 1"));
    assert!(md.contains("## How robust are these verdicts?") && md.contains("vscpid claims"));
    assert!(html.contains("How robust are these verdicts?"));
    assert!(md.contains("Rule: "));
    assert!(hidden_files(&out_dir).is_empty(), "temporaries left behind");
}

#[test]
fn run_writes_outputs_for_a_scenario_file() {
    let dir = tempfile::tempdir().unwrap();
    let toml = set_key(&builtin_toml("paper-dynamic"), None, "duration_s", "0.3");
    let toml = set_key(&toml, None, "name", "\"short dyn\"");
    let path = dir.path().join("short.toml");
    fs::write(&path, toml).unwrap();
    let out_dir = dir.path().join("out");
    let out = vscpid(&[
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for f in [
        "short-dyn_pid.csv",
        "short-dyn_vspid.csv",
        "short-dyn_vscpid.csv",
        "metrics.csv",
        "short-dyn_trajectories.svg",
        "short-dyn_errors.svg",
        "report.md",
        "report.html",
    ] {
        assert!(out_dir.join(f).is_file(), "missing {f}");
    }
    let md = fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(!md.contains("Claim 1"), "run reports have no claims");
    assert_eq!(
        fs::read_to_string(out_dir.join("metrics.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
}

#[test]
fn stability_prints_theorem1_for_both_directions() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("dyn.toml");
    fs::write(&path, builtin_toml("paper-dynamic")).unwrap();
    let out = vscpid(&["stability", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    for needle in [
        "extension",
        "retraction",
        "C1:",
        "C2:",
        "C3:",
        "h_min",
        "α5",
    ] {
        assert!(s.contains(needle), "missing {needle} in\n{s}");
    }
    // A scenario without VSCPID is a clear error.
    let toml = builtin_toml("paper-static");
    let cut = toml.find("[[controllers]]\nkind = \"vspid\"").unwrap();
    let end = toml.find("[metrics]").unwrap();
    let pid_only = format!("{}{}", &toml[..cut], &toml[end..]);
    fs::write(&path, pid_only).unwrap();
    let out = vscpid(&["stability", path.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("vscpid"));
}

/// Each bad scenario exits non-zero, names the field, states the allowed range, and does not
/// panic.
#[test]
fn bad_scenarios_fail_naming_the_field() {
    let good = builtin_toml("paper-static");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "unknown key",
            good.replacen("duration_s =", "bogus_key = 1\nduration_s =", 1),
            &["bogus_key"],
        ),
        (
            "negative mass",
            set_key(&good, Some("[plant.paper]"), "mass_kg", "-5.0"),
            &["mass_kg", "> 0"],
        ),
        (
            "NaN duration",
            set_key(&good, None, "duration_s", "nan"),
            &["duration_s", "(0, 3600]"],
        ),
        (
            "NaN gain",
            set_key(&good, Some("kind = \"vscpid\""), "kp", "nan"),
            &["controllers[2].kp", "finite"],
        ),
        (
            "infinite sample rate",
            set_key(&good, None, "rate_hz", "inf"),
            &["rate_hz"],
        ),
        (
            "wrong type",
            set_key(&good, None, "duration_s", "\"two\""),
            &["duration_s"],
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (what, toml, needles) in cases {
        let path = dir.path().join("bad.toml");
        fs::write(&path, &toml).unwrap();
        for cmd in ["run", "stability"] {
            let out_dir = dir.path().join("out");
            let out = vscpid(
                &[cmd, path.to_str().unwrap(), "--quiet"]
                    .into_iter()
                    .chain(if cmd == "run" {
                        vec!["--out", out_dir.to_str().unwrap()]
                    } else {
                        vec![]
                    })
                    .collect::<Vec<_>>(),
            );
            let err = text(&out.stderr);
            assert!(!out.status.success(), "{what} ({cmd}) was accepted");
            assert_eq!(out.status.code(), Some(1), "{what} ({cmd}): {err}");
            assert!(!err.contains("panicked"), "{what} ({cmd}) panicked: {err}");
            for n in needles {
                assert!(err.contains(n), "{what} ({cmd}): `{n}` not in: {err}");
            }
            assert!(
                !out_dir.exists(),
                "{what}: output written for a bad scenario"
            );
        }
    }
}

#[test]
fn a_missing_scenario_names_the_builtins_and_a_study_file_names_montecarlo() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = vscpid(&[
        "run",
        "paper-dynamc",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("paper-dynamc") && err.contains("did you mean the built-in paper-dynamic?"),
        "{err}"
    );
    // A study file is a scenario plus `[montecarlo]`: `run` refuses it and says who reads it.
    let study = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/montecarlo-dynamic.toml"
    );
    let out = vscpid(&["run", study, "--quiet", "--out", out_dir.to_str().unwrap()]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("vscpid montecarlo") && err.contains("[montecarlo]"),
        "{err}"
    );
    // An ordinary unknown key gets no such hint.
    let path = dir.path().join("bad.toml");
    let good = builtin_toml("paper-static");
    fs::write(
        &path,
        good.replacen("duration_s =", "bogus_key = 1\nduration_s =", 1),
    )
    .unwrap();
    let out = vscpid(&["stability", path.to_str().unwrap()]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("bogus_key") && !err.contains("vscpid montecarlo"),
        "{err}"
    );
    assert!(!out_dir.exists(), "output written for a bad scenario");
}

#[test]
fn unwritable_out_fails_cleanly_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plain-file");
    fs::write(&file, b"not a directory").unwrap();
    let bad = file.join("sub");
    for cmd in [vec!["reproduce"], vec!["run", "paper-static"]] {
        let mut args = cmd.clone();
        args.extend(["--quiet", "--out", bad.to_str().unwrap()]);
        let out = vscpid(&args);
        let err = text(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{cmd:?}: {err}");
        assert!(err.contains(bad.to_str().unwrap()), "{cmd:?}: {err}");
        assert!(!err.contains("panicked"));
    }
    assert_eq!(fs::read(&file).unwrap(), b"not a directory");

    // A read-only directory (only meaningful when not running as root, which bypasses modes).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = dir.path().join("read-only");
        fs::create_dir(&ro).unwrap();
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
        if fs::write(ro.join("probe"), b"").is_err() {
            let out = vscpid(&["reproduce", "--quiet", "--out", ro.to_str().unwrap()]);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{err}");
            assert!(err.contains(ro.to_str().unwrap()), "{err}");
            assert_eq!(fs::read_dir(&ro).unwrap().count(), 0);
        }
        fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
    }
}

#[test]
fn claims_writes_the_map_and_rejects_bad_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("claims");
    let o = out_dir.to_str().unwrap();
    let args = [
        "claims",
        "--quiet",
        "--out",
        o,
        "--axes",
        "valve,load_rise",
        "--runs",
        "3",
        "--search-passes",
        "1",
        "--duration",
        "1.3",
        "--threads",
        "2",
    ];
    let out = vscpid(&args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = fs::read_to_string(out_dir.join("claims.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let verdict = header.iter().position(|h| *h == "verdict").unwrap();
    let model = header.iter().position(|h| *h == "model").unwrap();
    // Every axis column sits between `source` and `model`.
    assert!(model - 2 >= 8, "{header:?}");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() % 12, 0);
    assert!(rows.len() >= 12 * 7, "{}", rows.len());
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    for r in reader.records() {
        let r = r.unwrap();
        assert!(
            ["holds", "partly", "does not hold", "failed"].contains(&&r[verdict]),
            "{r:?}"
        );
    }
    for f in ["summary.md", "sweep_valve.svg", "sweep_load_rise.svg"] {
        let body = fs::read_to_string(out_dir.join(f)).unwrap_or_else(|_| panic!("{f}"));
        assert!(!body.is_empty());
    }
    let md = fs::read_to_string(out_dir.join("summary.md")).unwrap();
    assert!(
        md.contains("## The reading under which the most claims hold"),
        "{md}"
    );
    assert!(hidden_files(&out_dir).is_empty(), "temporaries left behind");
    // Same files with one thread.
    let one = dir.path().join("one");
    let mut a1 = args.to_vec();
    a1[3] = one.to_str().unwrap();
    a1[13] = "1";
    assert!(vscpid(&a1).status.success());
    assert_eq!(fs::read_to_string(one.join("claims.csv")).unwrap(), csv);
    // Bad arguments: named, non-zero, nothing written.
    for (bad, needle) in [
        (vec!["--runs", "100001"], "`--runs` = 100001"),
        (vec!["--runs=-3"], "--runs"),
        (vec!["--axes", "valve,rate"], "`rate`"),
        (vec!["--threads", "9999"], "`--threads` = 9999"),
        (vec!["--search-passes", "11"], "search_passes = 11"),
    ] {
        let bad_dir = dir.path().join("bad");
        let mut a = vec!["claims", "--quiet", "--out", bad_dir.to_str().unwrap()];
        a.extend(bad);
        let out = vscpid(&a);
        assert!(!out.status.success(), "{a:?}");
        let err = text(&out.stderr);
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(!bad_dir.join("claims.csv").exists());
    }
}
