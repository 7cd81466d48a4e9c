//! End-to-end tests of `vscpid excite` and `vscpid identify`: the outputs, the `[identify]`
//! table, and bad input refused before anything is written.

use std::fs;
use std::path::Path;

mod common;
use common::{run as vscpid, text};

fn example(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(name)
        .display()
        .to_string()
}

/// A 2 s multisine record of the two-chamber example in `dir`: `fit.csv` with its
/// `fit-reference.csv` and `fit-scenario.toml`.
fn excite(dir: &Path) -> String {
    let out = dir.join("fit.csv");
    let o = vscpid(&[
        "excite",
        &example("twochamber-dynamic.toml"),
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stdout).contains("multisine excitation"),
        "{}",
        text(&o.stdout)
    );
    for f in ["fit.csv", "fit-reference.csv", "fit-scenario.toml"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    out.display().to_string()
}

const BULK: &str = "plant.twochamber.bulk_modulus_pa";

#[test]
fn identify_writes_every_output_and_the_identified_scenario_runs() {
    let dir = tempfile::tempdir().unwrap();
    let data = excite(dir.path());
    let scenario = dir.path().join("fit-scenario.toml");
    let out = dir.path().join("id");
    let o = vscpid(&[
        "identify",
        scenario.to_str().unwrap(),
        "--data",
        &data,
        "--fit",
        BULK,
        "--start",
        &format!("{BULK}=2.1e9"),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains(BULK) && stdout.contains("±"), "{stdout}");
    for f in [
        "identified.toml",
        "fit.csv",
        "correlation.csv",
        "residuals.csv",
        "validation.csv",
        "summary.json",
        "report.md",
        "report.html",
        "record1_fit.svg",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let fit = fs::read_to_string(out.join("fit.csv")).unwrap();
    assert!(
        fit.starts_with("parameter,unit,start,estimate,std_error,ci95_low,ci95_high,at_bound\n")
    );
    let row: Vec<&str> = fit.lines().nth(1).unwrap().split(',').collect();
    let estimate: f64 = row[3].parse().unwrap();
    assert!((estimate / 1.4e9 - 1.0).abs() < 0.01, "{estimate}");
    let manifest = fs::read_to_string(out.join(".vscpid-manifest.toml")).unwrap();
    assert!(manifest.contains("complete = true"), "{manifest}");
    let json = fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(json.contains("\"findings\"") && json.contains("\"correlation\""));
    // identified.toml is a scenario every command runs.
    let run_out = dir.path().join("run");
    let o = vscpid(&[
        "run",
        out.join("identified.toml").to_str().unwrap(),
        "--out",
        run_out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let identified = fs::read_to_string(out.join("identified.toml")).unwrap();
    assert!(
        identified.contains(&format!("bulk_modulus_pa = {estimate}")),
        "{identified}"
    );
}

#[test]
fn the_identify_table_of_a_scenario_file_gives_the_options_and_maps_a_bench_log() {
    let dir = tempfile::tempdir().unwrap();
    let data = excite(dir.path());
    // The record as a bench log: millimetres and bar, other column names.
    let csv = fs::read_to_string(&data).unwrap();
    let mut log = String::from("t,cmd_mm,spool_mm,x_mm,pA_bar,pB_bar\n");
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        log += &format!(
            "{},{},{},{},{},{}\n",
            v[0],
            v[1] * 1e3,
            v[2] * 1e3,
            v[3] * 1e3,
            v[4] * 1e-5,
            v[5] * 1e-5
        );
    }
    fs::write(dir.path().join("bench.csv"), log).unwrap();
    let scenario = fs::read_to_string(dir.path().join("fit-scenario.toml")).unwrap();
    let with_table = format!(
        "{scenario}\n[identify]\ndata = [\"bench.csv\"]\nfit = [\"{BULK}\"]\nstart = {{ \"{BULK}\" = 1.0e9 }}\n\
         columns = {{ time_s = \"t\", spool_command_m = \"cmd_mm*0.001\", spool_m = \"spool_mm*0.001\", position_m = \"x_mm*0.001\", p1_pa = \"pA_bar*1e5\", p2_pa = \"pB_bar*1e5\" }}\n"
    );
    let file = dir.path().join("bench.toml");
    fs::write(&file, with_table).unwrap();
    let out = dir.path().join("id");
    let o = vscpid(&[
        "identify",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let fit = fs::read_to_string(out.join("fit.csv")).unwrap();
    let row: Vec<&str> = fit.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[2], "1000000000", "the table's start");
    let estimate: f64 = row[3].parse().unwrap();
    assert!((estimate / 1.4e9 - 1.0).abs() < 0.01, "{estimate}");
    // The command line wins over the table.
    let out2 = dir.path().join("id2");
    let o = vscpid(&[
        "identify",
        file.to_str().unwrap(),
        "--start",
        &format!("{BULK}=2e9"),
        "--out",
        out2.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let fit = fs::read_to_string(out2.join("fit.csv")).unwrap();
    assert_eq!(
        fit.lines().nth(1).unwrap().split(',').nth(2),
        Some("2000000000")
    );
}

/// Runs `identify` on `record` (text) with `extra` arguments; asserts it fails naming all of
/// `expected`, and that `--out` was not created.
fn refused(dir: &Path, record: &str, fit: &str, extra: &[&str], expected: &[&str]) {
    let data = dir.join("bad.csv");
    fs::write(&data, record).unwrap();
    let out = dir.join("refused");
    let scenario = dir.join("fit-scenario.toml");
    let mut args = vec![
        "identify",
        scenario.to_str().unwrap(),
        "--data",
        data.to_str().unwrap(),
        "--fit",
        fit,
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(extra);
    let o = vscpid(&args);
    let err = text(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded");
    for e in expected {
        assert!(err.contains(e), "{args:?}: expected `{e}` in: {err}");
    }
    assert!(!out.exists(), "{args:?} created --out");
}

#[test]
fn bad_records_keys_and_bounds_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let data = excite(dir.path());
    let good = fs::read_to_string(&data).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let with = |f: &dyn Fn(usize, &str) -> String| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| f(i, l) + "\n")
            .collect()
    };
    // A misnamed column: a required one, and an optional one spelt close to its name.
    let rename = |from: &str, to: &str| {
        with(&|i, l| {
            if i == 0 {
                l.replace(from, to)
            } else {
                l.to_string()
            }
        })
    };
    refused(
        dir.path(),
        &rename("time_s", "tme_s"),
        BULK,
        &[],
        &["bad.csv", "no column `time_s`", "did you mean `tme_s`"],
    );
    refused(
        dir.path(),
        &rename("position_m", "positon_m"),
        BULK,
        &[],
        &["bad.csv", "`positon_m` looks like a misspelt `position_m`"],
    );
    // Time going back on line 101.
    let back = with(&|i, l| {
        if i == 100 {
            let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
            f[0] = "0.001".into();
            f.join(",")
        } else {
            l.to_string()
        }
    });
    refused(
        dir.path(),
        &back,
        BULK,
        &[],
        &["bad.csv, line 101", "time must increase strictly"],
    );
    // NaN on line 51.
    let nan = with(&|i, l| {
        if i == 50 {
            let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
            f[3] = "NaN".into();
            f.join(",")
        } else {
            l.to_string()
        }
    });
    refused(
        dir.path(),
        &nan,
        BULK,
        &[],
        &["bad.csv, line 51", "column `position_m` = NaN"],
    );
    // Shorter than the model's time constants.
    let short: String = lines[..60].iter().map(|l| format!("{l}\n")).collect();
    refused(
        dir.path(),
        &short,
        BULK,
        &[],
        &[
            "bad.csv",
            "at least 20 of the model's slowest time constants",
        ],
    );
    // An unknown key, a key of the other plant model, bounds that exclude the start.
    refused(
        dir.path(),
        &good,
        "plant.twochamber.bulk_modulus",
        &[],
        &["did you mean `plant.twochamber.bulk_modulus_pa`"],
    );
    refused(
        dir.path(),
        &good,
        "plant.paper.mass_kg",
        &[],
        &["plant.paper.mass_kg", "does not have this parameter"],
    );
    refused(
        dir.path(),
        &good,
        BULK,
        &["--bounds", "plant.twochamber.bulk_modulus_pa=1e8:1e9"],
        &["the start 1400000000 lies outside the bounds 100000000:1000000000"],
    );
    refused(
        dir.path(),
        &good,
        BULK,
        &["--column", "positon_m=x"],
        &["did you mean `position_m`"],
    );
    refused(
        dir.path(),
        &good,
        BULK,
        &["--starts", "0"],
        &["starts = 0", "in [1, 1000]"],
    );
}

#[test]
fn excite_refuses_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    for (args, expected) in [
        (
            vec!["--kind", "multisin"],
            "one of multisine, chirp, prbs, steps",
        ),
        (
            vec!["--amplitude", "1.5"],
            "a fraction of the spool stroke in (0, 1]",
        ),
        (vec!["--duration=-1"], "in (0, 3600] s"),
    ] {
        let mut a = vec!["excite", "paper-dynamic", "--out", out.to_str().unwrap()];
        a.extend(args);
        let o = vscpid(&a);
        assert!(!o.status.success());
        assert!(text(&o.stderr).contains(expected), "{}", text(&o.stderr));
        assert!(!out.exists());
    }
}
