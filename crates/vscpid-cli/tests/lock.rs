//! The output folder's advisory lock against the built binary: two `vscpid run`s started at
//! the same time into the same `--out` (docs/reliability.md, "The folder lock").

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};

mod common;
use common::text;

/// The built-in `paper-static` scenario with `duration_s = 40` (about two seconds of work),
/// written to `dir/long.toml`: long enough that two runs started together overlap.
fn long_paper_static(dir: &Path) -> std::path::PathBuf {
    let out = Command::new(env!("CARGO_BIN_EXE_vscpid"))
        .args(["scenario", "paper-static"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    let toml = text(&out.stdout);
    assert!(toml.contains("\nduration_s = 2.0\n"), "{toml}");
    let path = dir.join("long.toml");
    fs::write(
        &path,
        toml.replace("\nduration_s = 2.0\n", "\nduration_s = 40.0\n"),
    )
    .unwrap();
    path
}

/// Two `vscpid run`s into one folder at the same time: exactly one exits 0; the other exits
/// non-zero with a message naming the folder (and the first writer's process), having written
/// nothing; the folder holds the one run's files and a complete manifest listing exactly them,
/// with their checksums.
#[test]
fn two_concurrent_runs_into_one_folder_one_wins_the_other_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let scenario = long_paper_static(t.path());
    let out = t.path().join("out");
    let start = || {
        Command::new(env!("CARGO_BIN_EXE_vscpid"))
            .args(["run", "-q", "--csv-every", "50", "--out"])
            .arg(&out)
            .arg(&scenario)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (a, b) = (start(), start());
    let results: Vec<Output> = [a, b]
        .into_iter()
        .map(|c| c.wait_with_output().unwrap())
        .collect();
    let ok: Vec<&Output> = results.iter().filter(|o| o.status.success()).collect();
    let failed: Vec<&Output> = results.iter().filter(|o| !o.status.success()).collect();
    let report = || {
        results
            .iter()
            .map(|o| format!("{:?}: {}", o.status.code(), text(&o.stderr)))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!((ok.len(), failed.len()), (1, 1), "{}", report());
    let err = text(&failed[0].stderr);
    assert_eq!(failed[0].status.code(), Some(1), "{err}");
    assert!(
        err.contains(&out.display().to_string()) && err.contains("in use by another vscpid"),
        "{err}"
    );
    assert!(err.contains("(process "), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        text(&ok[0].stdout).contains("wrote "),
        "{}",
        text(&ok[0].stdout)
    );

    let manifest = fs::read_to_string(out.join(".vscpid-manifest.toml")).unwrap();
    assert!(manifest.contains("complete = true"), "{manifest}");
    assert!(manifest.contains("command = \"run\""), "{manifest}");
    let listed: Vec<String> = manifest
        .split("files = [")
        .nth(1)
        .unwrap()
        .split(']')
        .next()
        .unwrap()
        .split(',')
        .map(|f| f.trim().trim_matches('"').to_string())
        .filter(|f| !f.is_empty())
        .collect();
    let mut present: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != ".vscpid-manifest.toml" && n != ".vscpid-lock")
        .collect();
    present.sort();
    assert_eq!(listed, present, "{manifest}");
    // One run's files: three controllers' CSVs, the metrics, four figures, two reports.
    assert_eq!(present.len(), 10, "{present:?}");
    for f in &present {
        assert!(!f.starts_with(".vscpid-tmp-"), "temporary left: {f}");
        assert!(
            manifest.contains(&format!("\"{f}\" = \"")),
            "no checksum of {f}"
        );
    }
    // The folder is free again: a rerun succeeds.
    let again = Command::new(env!("CARGO_BIN_EXE_vscpid"))
        .args(["run", "-q", "--csv-every", "50", "--out"])
        .arg(&out)
        .arg(&scenario)
        .output()
        .unwrap();
    assert!(again.status.success(), "{}", text(&again.stderr));
}
