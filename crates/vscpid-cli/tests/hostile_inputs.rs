//! Hostile values against the built binary: seeds and counts beyond `i64`,
//! astronomically large values in plots, studies whose runs fail, unknown keys, validation gaps,
//! duplicate names, devices and empty files as scenarios. Every case runs with a time bound and
//! asserts the exit code, the stderr text, no panic, and that nothing but complete results is
//! left under `--out` (`docs/reliability.md`). Hostile files and processes: `hostile_files.rs`.

mod common;

use common::*;
use std::fs;
use std::path::Path;
use std::time::{Duration, Instant};

/// Seeds `>= 2^63` and run/shard counts near `u64::MAX` (valid values) complete with a
/// `study.toml` (the values as strings); the same through `reproduce --robustness-seed`.
#[test]
fn seeds_and_counts_beyond_i64_complete() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("mc");
    let out = vscpid(
        &[
            "montecarlo",
            "robustness",
            "-q",
            "--runs",
            "1",
            "--seed",
            "9223372036854775808",
            "--out",
            d.to_str().unwrap(),
        ],
        600,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let m = fs::read_to_string(d.join("study.toml")).unwrap();
    assert!(m.contains("seed = \"9223372036854775808\""), "{m}");
    assert_no_temporaries(&d);

    let max = u64::MAX.to_string();
    let shard = format!("{max}/{max}");
    let d = t.path().join("mc-max");
    let out = vscpid(
        &[
            "montecarlo",
            "robustness",
            "-q",
            "--runs",
            &max,
            "--shard",
            &shard,
            "--seed",
            &max,
            "--out",
            d.to_str().unwrap(),
        ],
        600,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let m = fs::read_to_string(d.join("study.toml")).unwrap();
    assert!(m.contains(&format!("runs = \"{max}\"")), "{m}");
    assert!(m.contains(&format!("end_index = \"{max}\"")), "{m}");
    assert_no_temporaries(&d);

    let d = t.path().join("repro");
    let out = vscpid(
        &[
            "reproduce",
            "-q",
            "--robustness",
            "1",
            "--robustness-seed",
            "18446744073709551615",
            "--out",
            d.to_str().unwrap(),
        ],
        900,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let m = fs::read_to_string(d.join("robustness").join("study.toml")).unwrap();
    assert!(m.contains(&format!("seed = \"{max}\"")), "{m}");
    assert_no_temporaries(&d);
    let m = manifest(&d);
    assert!(
        m.contains("command = \"reproduce --robustness\"") && m.contains("\"robustness/runs.csv\""),
        "{m}"
    );
    // A rerun without --robustness replaces the results as a whole: no robustness/
    // folder of the earlier run is left to be taken for this run's.
    let out = vscpid(&["reproduce", "-q", "--out", d.to_str().unwrap()], 900);
    assert_eq!(out.code, Some(0), "{out:?}");
    assert!(!d.join("robustness").exists(), "stale robustness/ left");
    let m = manifest(&d);
    assert!(
        m.contains("complete = true") && !m.contains("robustness/"),
        "{m}"
    );
}

/// `amplitude_m = 1e307` and `initial_position_m = 1e308` finish in bounded time without a
/// panic (the plots get a clipped axis instead of hanging the plotting library).
#[test]
fn astronomical_values_do_not_hang_the_plots() {
    let t = tempfile::tempdir().unwrap();
    for (k, v) in [("amplitude_m", "1e307"), ("initial_position_m", "1e308")] {
        let dir = t.path().join(k);
        fs::create_dir(&dir).unwrap();
        let scenario = short_scenario(&dir, &[(k, v)]);
        let out_dir = dir.join("out");
        let out = vscpid(
            &[
                "run",
                scenario.to_str().unwrap(),
                "-q",
                "--out",
                out_dir.to_str().unwrap(),
            ],
            300,
        );
        match out.code {
            Some(0) => {
                // The huge reference gets a clipped axis with its note; a run that diverged
                // from a huge start is drawn up to its divergence and says so in its legend.
                let svg = fs::read_to_string(out_dir.join("short_trajectories.svg")).unwrap();
                assert!(
                    svg.contains("clipped]") || svg.contains("(diverged: drawn up to ×)"),
                    "{k}: no clipping note"
                );
            }
            // Rejected up front (a validation error naming the key) is fine too.
            _ => assert_error(&out, &[k]),
        }
        assert_no_temporaries(&out_dir);
    }
}

/// A study whose every run failed exits 1 saying why, with the reasons counted per
/// controller; its folder is not marked complete. A study whose runs all succeed is unaffected.
#[test]
fn a_study_without_a_valid_run_exits_1_with_the_reasons_counted() {
    let t = tempfile::tempdir().unwrap();
    let s = load_after_the_end_study(t.path(), "\"rmse\", \"disturbance_peak\"");
    let d = t.path().join("mc");
    let out = vscpid(
        &[
            "montecarlo",
            s.to_str().unwrap(),
            "-q",
            "--runs",
            "4",
            "--out",
            d.to_str().unwrap(),
        ],
        300,
    );
    assert_error(
        &out,
        &[
            "no valid run: all 4 runs failed for every controller",
            "PID: other: 4 (4× metric disturbance_peak is undefined: no load event before \
             the end of the run (duration_s = 0.2))",
            "VSCPID: other: 4",
            ".error` columns of runs.csv",
        ],
    );
    assert!(
        manifest(&d).contains("complete = false"),
        "{}",
        manifest(&d)
    );
    assert_no_temporaries(&d);

    // Without the undefined metric every run is valid: exit 0, nothing on stderr but the line.
    let s = load_after_the_end_study(t.path(), "\"rmse\"");
    let out = vscpid(
        &[
            "montecarlo",
            s.to_str().unwrap(),
            "-q",
            "--runs",
            "4",
            "--out",
            d.to_str().unwrap(),
        ],
        300,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    assert!(!out.stderr.contains("warning"), "{out:?}");
    assert!(manifest(&d).contains("complete = true"), "{}", manifest(&d));
    // The rerun replaced the previous results as a whole: no ECDF of the metric gone.
    assert!(!d.join("ecdf-disturbance_peak.svg").exists());
    assert!(d.join("ecdf-rmse.svg").is_file());
}

/// Some failed runs are counted on stderr (one `warning:` line per controller) and in
/// summary.md, and the study exits 0.
#[test]
fn a_study_with_some_failed_runs_says_how_many_and_why() {
    let t = tempfile::tempdir().unwrap();
    // The load step lands inside the run in about half of the draws (time_s in 0.1..0.3,
    // duration 0.2): the others have no disturbance_peak.
    let s = load_after_the_end_study(t.path(), "\"disturbance_peak\"");
    let text = fs::read_to_string(&s)
        .unwrap()
        .replace("low = 0.8, high = 1.2", "low = 0.1, high = 0.3");
    fs::write(&s, text).unwrap();
    let d = t.path().join("mc");
    let out = vscpid(
        &[
            "montecarlo",
            s.to_str().unwrap(),
            "-q",
            "--runs",
            "8",
            "--out",
            d.to_str().unwrap(),
        ],
        300,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let warn: Vec<&str> = out
        .stderr
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect();
    assert_eq!(warn.len(), 2, "{out:?}");
    assert!(
        warn[0].contains("PID: ") && warn[0].contains(" of 8 runs failed (other: "),
        "{warn:?}"
    );
    assert!(warn[0].contains("no load event before the end of the run"));
    let md = fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(
        md.contains("**Failed runs**") && md.contains(" of 8 runs failed"),
        "{md}"
    );
}

/// Unknown keys in the table of a variant (`[sensing] kind = "ideal"`), and a `kind` typo, are
/// errors naming the table, its line, the key and the allowed keys (one line each).
#[test]
fn unknown_keys_in_every_variant_are_errors() {
    let t = tempfile::tempdir().unwrap();
    for (from, to, needles) in [
        (
            "kind = \"ideal\"",
            "kind = \"ideal\"\nposition_noise_std_m = 1e-6",
            &[
                "sensing.position_noise_std_m (line 77, column 1): unknown field \
                 `position_noise_std_m`",
                "expected `delay_samples` or `acceleration`",
            ][..],
        ),
        (
            "kind = \"ideal\"",
            "knd = \"ideal\"",
            &["sensing (line 75, column 1): missing field `kind`"][..],
        ),
        (
            "kind = \"second_order\"",
            "kind = \"none\"",
            &["unknown key `damping_ratio` in [plant.twochamber.valve_dynamics (kind = \"none\")]: allowed keys are kind"][..],
        ),
    ] {
        let base = short_scenario(t.path(), &[]);
        let text = fs::read_to_string(&base).unwrap().replacen(from, to, 1);
        fs::write(&base, text).unwrap();
        let out_dir = t.path().join("out");
        let out = vscpid(
            &["run", base.to_str().unwrap(), "-q", "--out", out_dir.to_str().unwrap()],
            120,
        );
        assert_error(&out, needles);
        assert!(
            out.stderr.lines().all(|l| l.starts_with("error: ") || l.starts_with("  caused by: ")),
            "{}",
            out.stderr
        );
        assert!(!out_dir.exists(), "nothing written for an invalid scenario");
    }
}

/// Errors that point the right way.
#[test]
fn errors_point_the_right_way() {
    let t = tempfile::tempdir().unwrap();
    let out = vscpid(
        &[
            "tune",
            "paper-static",
            "--tune",
            "kp",
            "--metric",
            "phase_lag",
            "--out",
            t.path().join("t").to_str().unwrap(),
        ],
        120,
    );
    assert_error(
        &out,
        &[
            "--metric = phase_lag",
            "undefined for a step (set-point) reference",
        ],
    );
    assert!(!t.path().join("t").exists());
    let out = vscpid(
        &[
            "reproduce",
            "-q",
            "--robustness",
            "0",
            "--out",
            t.path().join("r").to_str().unwrap(),
        ],
        60,
    );
    assert_error(&out, &["`--robustness` = 0"]);
    assert!(!out.stderr.contains("--runs"), "{out:?}");
    assert!(!t.path().join("r").exists());
    // A negative margin is read (not a clap usage error) and judged by its range.
    let out = vscpid(
        &[
            "tune",
            "paper-dynamic",
            "--tune",
            "kp",
            "--min-margin",
            "-0.1",
            "--out",
            t.path().join("t").to_str().unwrap(),
        ],
        120,
    );
    assert_error(&out, &["--min-margin = -0.1", "[0, 1)"]);
    // An --out that is a file fails before the tuning (which would print gains).
    let start = Instant::now();
    let file = t.path().join("a-file");
    std::fs::write(&file, "mine").unwrap();
    let out = vscpid(
        &[
            "tune",
            "paper-dynamic",
            "--tune",
            "kp",
            "--evaluations",
            "500",
            "--out",
            file.to_str().unwrap(),
        ],
        120,
    );
    assert_error(&out, &["a-file", "not a folder"]);
    assert_eq!(out.stdout, "", "tuning ran: {out:?}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    assert!(start.elapsed() < Duration::from_secs(20));
}

/// Every command that takes `--threads` refuses more than four per core (the machine's
/// `available_parallelism`, as this test process sees it) before it starts work or creates
/// its output folder; four per core itself is accepted.
#[test]
fn thread_counts_above_four_per_core_are_refused_by_every_command() {
    let t = tempfile::tempdir().unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = 4 * cores;
    let over = (max + 1).to_string();
    let out_dir = t.path().join("out");
    let out = out_dir.to_str().unwrap();
    let data = t.path().join("absent.csv");
    let data = data.to_str().unwrap();
    let fit = "plant.twochamber.bulk_modulus_pa";
    let cases: [Vec<&str>; 5] = [
        vec![
            "montecarlo",
            "robustness",
            "--runs",
            "2",
            "--threads",
            &over,
            "--out",
            out,
        ],
        vec!["claims", "--quiet", "--threads", &over, "--out", out],
        vec![
            "tune",
            "paper-dynamic",
            "--tune",
            "kp",
            "--threads",
            &over,
            "--out",
            out,
        ],
        vec![
            "identify",
            "paper-dynamic",
            "--data",
            data,
            "--fit",
            fit,
            "--threads",
            &over,
            "--out",
            out,
        ],
        vec![
            "montecarlo",
            "robustness",
            "--runs",
            "2",
            "--threads",
            "4096",
            "--out",
            out,
        ],
    ];
    for args in &cases {
        if args.contains(&"4096") && max >= 4096 {
            continue;
        }
        let start = Instant::now();
        let o = vscpid(args, 60);
        let given = if args.contains(&"4096") {
            "4096"
        } else {
            &over
        };
        assert_error(
            &o,
            &[
                &format!("threads` = {given}"),
                &format!("0..={max}"),
                "4 per core",
            ],
        );
        assert!(!out_dir.exists(), "{args:?} created its output folder");
        assert!(start.elapsed() < Duration::from_secs(20), "{args:?}");
    }
    // Four per core is allowed: a 2-run study completes with them.
    let m = max.to_string();
    let o = vscpid(
        &[
            "montecarlo",
            "robustness",
            "--runs",
            "2",
            "--threads",
            &m,
            "--quiet",
            "--out",
            out,
        ],
        120,
    );
    assert_eq!(o.code, Some(0), "{o:?}");
    let manifest = fs::read_to_string(out_dir.join(".vscpid-manifest.toml")).unwrap();
    assert!(manifest.contains("complete = true"), "{manifest}");
}

/// Validation gaps, decimation and the CSV limit.
#[test]
fn validation_gaps_are_closed() {
    let t = tempfile::tempdir().unwrap();
    for (key, value, needles) in [
        (
            "derivative_time_constant_s",
            "nan",
            &["controllers[0].derivative_time_constant_s = NaN", "> 0"][..],
        ),
        (
            "initial_position_m",
            "0.5",
            &["initial_position_m = 0.5", "divergence_bound_m = 0.1 m"][..],
        ),
    ] {
        let s = short_scenario(t.path(), &[(key, value)]);
        let o = t.path().join("o");
        let out = vscpid(
            &[
                "run",
                s.to_str().unwrap(),
                "-q",
                "--out",
                o.to_str().unwrap(),
            ],
            120,
        );
        assert_error(&out, needles);
        assert!(!o.exists());
    }
    // A disturbance above the controller's Nyquist rate (rate_hz = 10 kHz).
    let s = short_scenario(t.path(), &[]);
    let text = fs::read_to_string(&s).unwrap().replacen(
        "[[disturbance]]",
        "[[disturbance]]\nkind = \"sinusoid\"\namplitude_n = 1.0\nfrequency_hz = 6000.0\n\n[[disturbance]]",
        1,
    );
    fs::write(&s, text).unwrap();
    let out = vscpid(
        &[
            "run",
            s.to_str().unwrap(),
            "-q",
            "--out",
            t.path().join("o").to_str().unwrap(),
        ],
        120,
    );
    assert_error(
        &out,
        &["disturbance[0].frequency_hz = 6000", "< sample.rate_hz / 2"],
    );

    // --csv-every keeps every N-th sample and leaves the metrics unchanged.
    let s = short_scenario(t.path(), &[]);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    for (d, every) in [(&a, "1"), (&b, "10")] {
        let out = vscpid(
            &[
                "run",
                s.to_str().unwrap(),
                "-q",
                "--csv-every",
                every,
                "--out",
                d.to_str().unwrap(),
            ],
            120,
        );
        assert_eq!(out.code, Some(0), "{out:?}");
    }
    let rows = |d: &Path| {
        fs::read_to_string(d.join("short_pid.csv"))
            .unwrap()
            .lines()
            .count()
    };
    assert_eq!(rows(&a), 3002); // header + samples 0..=3000
    assert_eq!(rows(&b), 302); // header + samples 0, 10, ..., 3000
    assert_eq!(
        fs::read_to_string(a.join("metrics.csv")).unwrap(),
        fs::read_to_string(b.join("metrics.csv")).unwrap()
    );
    // Above the row limit: refused before anything runs, naming the --csv-every that fits.
    let s = short_scenario(t.path(), &[("duration_s", "3600")]);
    let o = t.path().join("big");
    let out = vscpid(
        &[
            "run",
            s.to_str().unwrap(),
            "-q",
            "--out",
            o.to_str().unwrap(),
        ],
        60,
    );
    assert_error(
        &out,
        &[
            "36000001 rows",
            "limit of 10000000 rows",
            "--csv-every 4",
            "--no-csv-limit",
        ],
    );
    assert!(!o.exists());
}

/// Items 3, 4 and 6: duplicate controller names (the same rule in `run` and `montecarlo`), a
/// device instead of a scenario file, and an empty file or one without the required keys are
/// errors naming the entries, the file and the keys; nothing is written.
#[test]
fn duplicate_names_devices_and_empty_files_are_errors() {
    let t = tempfile::tempdir().unwrap();
    let o = t.path().join("o");
    let dup = t.path().join("dup.toml");
    fs::write(
        &dup,
        "name = \"dup\"\nduration_s = 0.05\n\
         [[controllers]]\nkind = \"pid\"\nname = \"a\"\n\
         [[controllers]]\nkind = \"pid\"\nname = \"a-2\"\n\
         [[controllers]]\nkind = \"vscpid\"\nname = \"a\"\n",
    )
    .unwrap();
    let dup_study = t.path().join("dup-study.toml");
    let text = fs::read_to_string(&dup).unwrap() + "[montecarlo]\nmetrics = [\"rmse\"]\n";
    fs::write(&dup_study, text).unwrap();
    for cmd in ["run", "montecarlo"] {
        let file = if cmd == "run" { &dup } else { &dup_study };
        let mut args = vec![
            cmd,
            file.to_str().unwrap(),
            "-q",
            "--out",
            o.to_str().unwrap(),
        ];
        if cmd == "montecarlo" {
            args.extend(["--runs", "1"]);
        }
        let out = vscpid(&args, 120);
        assert_error(
            &out,
            &["controllers[0] (name \"a\") and controllers[2] (name \"a\") have the same name"],
        );
        assert!(!o.exists(), "{cmd} wrote output");
    }
    #[cfg(unix)]
    {
        let out = vscpid(
            &["run", "/dev/zero", "-q", "--out", o.to_str().unwrap()],
            30,
        );
        assert_error(&out, &["/dev/zero", "not a regular file"]);
    }
    let empty = t.path().join("empty.toml");
    fs::write(&empty, "").unwrap();
    let out = vscpid(
        &[
            "run",
            empty.to_str().unwrap(),
            "-q",
            "--out",
            o.to_str().unwrap(),
        ],
        30,
    );
    assert_error(&out, &["empty.toml: missing key `name`"]);
    fs::write(&empty, "name = \"x\"\n").unwrap();
    let out = vscpid(
        &[
            "run",
            empty.to_str().unwrap(),
            "-q",
            "--out",
            o.to_str().unwrap(),
        ],
        30,
    );
    assert_error(&out, &["missing key `duration_s`"]);
    assert!(!o.exists());
}

/// A misspelt key, flag, metric or built-in name gets the near name, not the whole list.
#[test]
fn misspelt_names_get_a_suggestion() {
    let t = tempfile::tempdir().unwrap();
    let out_dir = t.path().join("out");
    let out_arg = out_dir.to_str().unwrap();
    let file = t.path().join("typo.toml");
    fs::write(
        &file,
        "name = \"typo\"\nduration_s = 0.1\n[plant]\nmodel = \"twochamber\"\n\
         [plant.twochamber]\nsuply_pressure_pa = 1e7\n",
    )
    .unwrap();
    let key = vscpid(
        &["run", file.to_str().unwrap(), "-q", "--out", out_arg],
        120,
    );
    assert_error(
        &key,
        &[
            "plant.twochamber.suply_pressure_pa (line 6, column 1): unknown field \
           `suply_pressure_pa`; did you mean `supply_pressure_pa`?",
        ],
    );
    assert!(!key.stderr.contains("tank_pressure_pa"), "{}", key.stderr);
    let flag = vscpid(&["run", "paper-static", "--otu", out_arg], 60);
    assert_eq!(flag.code, Some(2), "{flag:?}");
    assert!(
        flag.stderr.contains("a similar argument exists: '--out'"),
        "{}",
        flag.stderr
    );
    let metric = vscpid(
        &[
            "tune",
            "paper-static",
            "--tune",
            "kp",
            "--metric",
            "rmes",
            "--out",
            out_arg,
        ],
        120,
    );
    assert_error(&metric, &["--metric", "did you mean \"rmse\"?"]);
    let builtin = vscpid(&["run", "paper-statc", "-q", "--out", out_arg], 60);
    assert_error(
        &builtin,
        &[
            "invalid scenario file paper-statc: no such file, nor a built-in; did you mean the \
           built-in paper-static?",
        ],
    );
    let study = vscpid(
        &[
            "montecarlo",
            "robustnes",
            "-q",
            "--runs",
            "1",
            "--out",
            out_arg,
        ],
        60,
    );
    assert_error(
        &study,
        &[
            "invalid study file robustnes: no such file, nor a built-in study; did you mean the \
           built-in robustness?",
        ],
    );
    assert!(!out_dir.exists(), "nothing written for a misspelt name");
    // A value in the wrong unit: a warning naming the likely slip, before anything else.
    fs::write(
        &file,
        "name = \"slip\"\nduration_s = 0.01\n[plant]\nmodel = \"twochamber\"\n\
         [plant.twochamber]\nsupply_pressure_pa = 200.0\n",
    )
    .unwrap();
    let slip = vscpid(&["stability", file.to_str().unwrap()], 60);
    assert!(
        slip.stderr.starts_with(
            "warning: plant.twochamber.supply_pressure_pa = 200 Pa is far outside 1e5 to 1e8 \
             Pa; 200 bar would be 2e7 Pa\n"
        ),
        "{slip:?}"
    );
}
