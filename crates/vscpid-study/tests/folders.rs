//! Study folders with a synthetic evaluator: thread-count independence, shards + merge equal the
//! unsharded run byte for byte, and merge's errors.

use std::fs;
use std::path::{Path, PathBuf};

use vscpid_study::runs::ControllerOutcome;
use vscpid_study::vscpid_output::{self, OutputError};
use vscpid_study::{
    merge, run_study, split_scenario, Evaluator, RunOptions, Sample, ScalingFactor, Shard,
    StudyError,
};

const SCENARIO: &str = r#"
name = "synthetic"
[montecarlo]
[montecarlo.parameters]
bulk_modulus = { distribution = "uniform", low = 0.8, high = 1.2 }
mass = { distribution = "normal", mean = 1.0, std = 0.3, low = 0.5, high = 1.5 }
leakage = { distribution = "log_normal", median = 1.0, sigma = 0.2 }
[montecarlo.load_step]
force_fraction = { distribution = "uniform", low = 0.0, high = 0.3 }
time_s = { distribution = "fixed", value = 1.0 }
"#;

/// Three "controllers" whose metrics are smooth functions of the sample, with a spin loop so
/// that threads actually interleave, and an occasional failure.
struct Synthetic;

impl Evaluator for Synthetic {
    fn controllers(&self) -> Vec<String> {
        vec!["pid".into(), "vspid".into(), "vscpid".into()]
    }
    fn metrics(&self) -> Vec<String> {
        vec!["rmse".into(), "max_abs".into()]
    }
    fn evaluate(&self, s: &Sample) -> Vec<ControllerOutcome> {
        let mut acc = 0.0f64;
        for k in 0..2000 {
            acc += (k as f64 * s.factor(ScalingFactor::Mass)).sin() * 1e-9;
        }
        let load = match s.load.unwrap().force {
            vscpid_study::sampling::LoadForce::FractionOfMax(f) => f,
            vscpid_study::sampling::LoadForce::Newtons(f) => f,
        };
        (0..3)
            .map(|c| {
                if c == 0 && s.index % 97 == 13 {
                    return Err(format!("synthetic blow-up at run {}", s.index));
                }
                let base = (3 - c) as f64 * s.factor(ScalingFactor::BulkModulus)
                    / s.factor(ScalingFactor::Mass);
                Ok(vec![
                    base * (1.0 + load) + acc,
                    base * 2.0 + s.factor(ScalingFactor::Leakage),
                ])
            })
            .collect()
    }
}

fn run(
    dir: &Path,
    runs: u64,
    seed: u64,
    threads: usize,
    shard: Shard,
) -> Result<vscpid_study::Summary, StudyError> {
    let split = split_scenario(SCENARIO, "synthetic.toml").unwrap();
    run_study(
        dir,
        &split.canonical,
        split.montecarlo.as_ref().unwrap(),
        &Synthetic,
        RunOptions {
            seed,
            runs,
            threads,
            shard,
        },
        &|_| {},
    )
}

/// The study's files in `dir` with their bytes: the output writer's own manifest and lock
/// (`.vscpid-…`, which name the command and its inputs) left out.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .filter(|e| {
            !e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".vscpid-")
        })
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn assert_same_folders(a: &Path, b: &Path) {
    let fa = files(a);
    let fb = files(b);
    let na: Vec<&String> = fa.iter().map(|x| &x.0).collect();
    let nb: Vec<&String> = fb.iter().map(|x| &x.0).collect();
    assert_eq!(na, nb, "different file sets");
    for ((n, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn same_seed_same_bytes_with_one_and_two_threads() {
    let t = tempfile::tempdir().unwrap();
    let (a, b) = (t.path().join("t1"), t.path().join("t2"));
    // 600 runs: three chunks, the last one partial.
    run(&a, 600, 11, 1, Shard::WHOLE).unwrap();
    run(&b, 600, 11, 2, Shard::WHOLE).unwrap();
    assert_same_folders(&a, &b);
    let names: Vec<String> = files(&a).into_iter().map(|x| x.0).collect();
    assert_eq!(
        names,
        [
            "ecdf-max_abs.svg",
            "ecdf-rmse.svg",
            "pairwise.csv",
            "runs.csv",
            "scenario.toml",
            "study.toml",
            "summary.csv",
            "summary.md"
        ]
    );
    let runs = fs::read_to_string(a.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 601);
    assert!(runs.contains("synthetic blow-up at run 13"));
    // Another seed gives other samples.
    let c = t.path().join("other");
    run(&c, 600, 12, 2, Shard::WHOLE).unwrap();
    assert_ne!(fs::read(c.join("runs.csv")).unwrap(), runs.as_bytes());
}

fn shards(root: &Path, runs: u64, n: u64, seed: u64) -> Vec<PathBuf> {
    (1..=n)
        .map(|k| {
            let d = root.join(format!("shard-{k}"));
            run(
                &d,
                runs,
                seed,
                1 + (k as usize % 2),
                Shard::try_new(k, n).unwrap(),
            )
            .unwrap();
            d
        })
        .collect()
}

#[test]
fn merged_shards_equal_the_unsharded_run_file_for_file() {
    let t = tempfile::tempdir().unwrap();
    let whole = t.path().join("whole");
    let s = run(&whole, 301, 5, 2, Shard::WHOLE).unwrap();
    assert_eq!(s.runs, 301);
    // Uneven slices (301 = 100 + 100 + 101), given out of order.
    let mut parts = shards(t.path(), 301, 3, 5);
    parts.reverse();
    let merged = t.path().join("merged");
    merge(&parts, &merged).unwrap();
    assert_same_folders(&whole, &merged);
    // More shards than runs: empty shards merge too.
    let t2 = tempfile::tempdir().unwrap();
    let small = t2.path().join("whole");
    run(&small, 3, 5, 1, Shard::WHOLE).unwrap();
    let parts = shards(t2.path(), 3, 5, 5);
    let m2 = t2.path().join("merged");
    merge(&parts, &m2).unwrap();
    assert_same_folders(&small, &m2);
}

fn merge_err(parts: &[PathBuf], out: &Path) -> String {
    match merge(parts, out) {
        Err(e @ StudyError::Merge(_)) => e.to_string(),
        other => panic!("expected a merge error, got {other:?}"),
    }
}

#[test]
fn merge_rejects_mixed_missing_and_duplicate_shards() {
    let t = tempfile::tempdir().unwrap();
    let a = shards(&t.path().join("a"), 50, 2, 1);
    let out = t.path().join("out");
    // Missing.
    let msg = merge_err(&a[..1], &out);
    assert!(msg.contains("missing shard(s) 2/2"), "{msg}");
    // Duplicate.
    let msg = merge_err(&[a[0].clone(), a[0].clone()], &out);
    assert!(msg.contains("shard 1/2 given twice"), "{msg}");
    // Other seed.
    let b = shards(&t.path().join("b"), 50, 2, 2);
    let msg = merge_err(&[a[0].clone(), b[1].clone()], &out);
    assert!(msg.contains("different studies: seed 1 vs 2"), "{msg}");
    // Other N (runs).
    let c = shards(&t.path().join("c"), 60, 2, 1);
    let msg = merge_err(&[a[0].clone(), c[1].clone()], &out);
    assert!(msg.contains("runs 50 vs 60"), "{msg}");
    // Other shard count.
    let d = shards(&t.path().join("d"), 50, 3, 1);
    let msg = merge_err(&[a[0].clone(), d[1].clone()], &out);
    assert!(msg.contains("shard count 2 vs 3"), "{msg}");
    // Other scenario.
    let e_dir = t.path().join("e");
    let split = split_scenario(&SCENARIO.replace("synthetic\"", "other\""), "x").unwrap();
    run_study(
        &e_dir,
        &split.canonical,
        split.montecarlo.as_ref().unwrap(),
        &Synthetic,
        RunOptions {
            seed: 1,
            runs: 50,
            threads: 1,
            shard: Shard::try_new(2, 2).unwrap(),
        },
        &|_| {},
    )
    .unwrap();
    let msg = merge_err(&[a[0].clone(), e_dir], &out);
    assert!(msg.contains("scenario hash"), "{msg}");
    // Not a study folder.
    let msg = merge_err(&[a[0].clone(), t.path().to_path_buf()], &out);
    assert!(msg.contains("no study.toml"), "{msg}");
    // A damaged shard: a row removed.
    let runs = a[1].join("runs.csv");
    let text = fs::read_to_string(&runs).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    fs::write(&runs, cut[..cut.len() - 1].join("\n") + "\n").unwrap();
    let e = merge(&a, &out).unwrap_err();
    assert!(matches!(e, StudyError::Runs { .. }), "{e}");
    assert!(e.to_string().contains("should hold runs 25..50"), "{e}");
    assert!(!out.join("study.toml").exists());
}

#[test]
fn bad_runs_and_invalid_spec_are_errors() {
    let t = tempfile::tempdir().unwrap();
    let e = run(&t.path().join("x"), 0, 1, 1, Shard::WHOLE).unwrap_err();
    assert!(e.to_string().contains("--runs"), "{e}");
    let e = split_scenario(
        "[montecarlo.parameters]\nmass = { distribution = \"normal\", mean = 1.0, std = -1.0, low = 0.1 }",
        "bad.toml",
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("montecarlo.parameters.mass.std"),
        "{e}"
    );
}

/// A non-numeric cell in a shard's `runs.csv`: the error names that shard's file, the line and
/// the column, and no merged `runs.csv` (nor a completion mark) is left under `--out`.
#[test]
fn merge_names_the_shard_line_and_column_of_a_bad_cell_and_leaves_no_runs_csv() {
    let t = tempfile::tempdir().unwrap();
    let parts = shards(&t.path().join("s"), 40, 2, 7);
    let bad = parts[1].join("runs.csv");
    let text = fs::read_to_string(&bad).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "vspid.max_abs").unwrap();
    // Line 5 of the second shard (its 4th run).
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 4 {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells[col] = "1.5oops";
                cells.join(",")
            } else {
                l.to_string()
            }
        })
        .collect();
    fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let out = t.path().join("merged");
    let e = merge(&parts, &out).unwrap_err();
    match &e {
        StudyError::Runs { path, line, .. } => {
            assert_eq!(path, &bad);
            assert_eq!(*line, 5);
        }
        other => panic!("expected a runs error, got {other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains(&format!("column {} (vspid.max_abs)", col + 1)) && msg.contains("1.5oops"),
        "{msg}"
    );
    assert!(!out.join("runs.csv").exists());
    assert!(!out.join("study.toml").exists());
    // Only the output writer's manifest, saying incomplete, and its lock: no temporaries.
    let mut left: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, [vscpid_output::LOCK, vscpid_output::MANIFEST]);
    let m = vscpid_output::Manifest::read(&out).unwrap().unwrap();
    assert!(!m.complete && m.files.is_empty(), "{m:?}");
}

/// A sample cell that parses but is not the study's draw (`NaN`, a changed factor, a changed
/// load) is refused naming the shard's file, line, column, the cell and the drawn value; no
/// merged `runs.csv` is left.
#[test]
fn merge_refuses_a_tampered_sample_cell_naming_file_line_column_and_value() {
    let t = tempfile::tempdir().unwrap();
    let parts = shards(&t.path().join("s"), 40, 2, 7);
    let bad = parts[1].join("runs.csv");
    let original = fs::read_to_string(&bad).unwrap();
    let header: Vec<&str> = original.lines().next().unwrap().split(',').collect();
    let lines: Vec<&str> = original.lines().collect();
    for (column, value) in [
        ("bulk_modulus", "nan"),
        ("bulk_modulus", "NaN"),
        ("mass", "1.5"),
    ] {
        let col = header.iter().position(|h| *h == column).unwrap();
        let mut cells: Vec<&str> = lines[3].split(',').collect();
        let drawn = cells[col].to_string();
        assert_ne!(drawn, value);
        cells[col] = value;
        let mut edited: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        edited[3] = cells.join(",");
        fs::write(&bad, edited.join("\n") + "\n").unwrap();
        let out = t.path().join(format!("merged-{column}-{value}"));
        let e = merge(&parts, &out).unwrap_err();
        match &e {
            StudyError::Runs { path, line, .. } => {
                assert_eq!(path, &bad);
                assert_eq!(*line, 4);
            }
            other => panic!("expected a runs error, got {other:?}"),
        }
        let msg = e.to_string();
        for needle in [
            format!("column {} ({column})", col + 1),
            format!("{value:?}"),
            format!("draws {drawn}"),
            "seed 7".to_string(),
        ] {
            assert!(msg.contains(&needle), "{needle}: {msg}");
        }
        assert!(!out.join("runs.csv").exists());
        let m = vscpid_output::Manifest::read(&out).unwrap().unwrap();
        assert!(!m.complete && m.files.is_empty(), "{m:?}");
    }
    // The untouched file merges.
    fs::write(&bad, &original).unwrap();
    merge(&parts, &t.path().join("merged")).unwrap();
}

/// Seeds and run counts beyond `i64::MAX` (TOML's integer range) are written, read back and
/// merged: `study.toml` holds them as strings.
#[test]
fn seeds_and_runs_beyond_i64_round_trip_through_study_toml_and_merge() {
    let t = tempfile::tempdir().unwrap();
    let seed = 1u64 << 63;
    let whole = t.path().join("whole");
    run(&whole, 6, seed, 1, Shard::WHOLE).unwrap();
    let manifest = fs::read_to_string(whole.join("study.toml")).unwrap();
    assert!(
        manifest.contains("seed = \"9223372036854775808\""),
        "{manifest}"
    );
    let parts = shards(&t.path().join("s"), 6, 2, seed);
    let merged = t.path().join("merged");
    merge(&parts, &merged).unwrap();
    assert_same_folders(&whole, &merged);
    // The last of u64::MAX shards of u64::MAX runs holds one run; the first too.
    for k in [1, u64::MAX] {
        let d = t.path().join(format!("huge-{k}"));
        let s = run(
            &d,
            u64::MAX,
            u64::MAX,
            1,
            Shard::try_new(k, u64::MAX).unwrap(),
        )
        .unwrap();
        assert_eq!(s.runs, 1);
        let m = fs::read_to_string(d.join("study.toml")).unwrap();
        assert!(m.contains("runs = \"18446744073709551615\""), "{m}");
    }
}

/// Every run of every controller fails: one reason the simulator classifies, one it does not.
struct AllFail;

impl Evaluator for AllFail {
    fn controllers(&self) -> Vec<String> {
        vec!["a".into(), "b".into()]
    }
    fn metrics(&self) -> Vec<String> {
        vec!["rmse".into()]
    }
    fn evaluate(&self, s: &Sample) -> Vec<ControllerOutcome> {
        vec![
            Err("metric disturbance_peak is undefined for this scenario".into()),
            if s.index.is_multiple_of(2) {
                Err("left_position_bound: diverged: |y| reached 1e16 m".into())
            } else {
                Err("metric disturbance_peak is undefined for this scenario".into())
            },
        ]
    }
}

/// A study without a single valid run is an error that counts the reasons per controller
/// (the folder is still complete: its runs.csv holds every run's message); a study with some
/// failed runs says how many in its summary.
#[test]
fn a_study_without_a_valid_run_is_an_error_counting_the_reasons() {
    let t = tempfile::tempdir().unwrap();
    let split = split_scenario(SCENARIO, "synthetic.toml").unwrap();
    let e = run_study(
        t.path(),
        &split.canonical,
        split.montecarlo.as_ref().unwrap(),
        &AllFail,
        RunOptions {
            seed: 1,
            runs: 4,
            threads: 1,
            shard: Shard::WHOLE,
        },
        &|_| {},
    )
    .unwrap_err();
    assert!(matches!(e, StudyError::NoValidRun { runs: 4, .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains(
            "a: other: 4 (4× metric disturbance_peak is undefined for this scenario); \
             b: left_position_bound: 2, other: 2 (2× metric disturbance_peak is undefined"
        ),
        "{msg}"
    );
    assert!(msg.contains("all 4 runs failed"), "{msg}");
    assert!(t.path().join("study.toml").is_file());

    // Some failed runs: counted in summary.md and summary.csv.
    let d = t.path().join("some");
    let s = run(&d, 200, 1, 1, Shard::WHOLE).unwrap();
    assert!(!s.no_valid_run());
    let md = fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(md.contains("pid: 2 of 200 runs failed (other: 2 ("), "{md}");
}

/// summary.md names the scenario by its name beside the hash and gives every metric its unit.
#[test]
fn summary_md_names_the_scenario_and_the_units() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), 4, 1, 1, Shard::WHOLE).unwrap();
    let md = fs::read_to_string(t.path().join("summary.md")).unwrap();
    let study = fs::read_to_string(t.path().join("study.toml")).unwrap();
    let hash = study
        .lines()
        .find_map(|l| l.strip_prefix("scenario_hash = "))
        .unwrap()
        .trim_matches('"');
    assert!(
        md.contains(&format!("Scenario \"synthetic\" (hash {hash}), seed 1")),
        "{md}"
    );
    assert!(md.contains("**rmse** [m] over 4 runs"), "{md}");
    assert!(md.contains("**max_abs** [m] over 4 runs"), "{md}");
}

/// A study writes through vscpid's one writer, which refuses special files under an output
/// name.
#[cfg(unix)]
#[test]
fn study_output_refuses_special_files() {
    use std::os::unix::fs::FileTypeExt;
    let t = tempfile::tempdir().unwrap();
    // A study folder whose runs.csv was replaced by a fifo.
    run(t.path(), 4, 1, 1, Shard::WHOLE).unwrap();
    let fifo = t.path().join("runs.csv");
    fs::remove_file(&fifo).unwrap();
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let e = run(t.path(), 4, 1, 1, Shard::WHOLE).unwrap_err();
    assert!(
        matches!(e, StudyError::Output(OutputError::SpecialFile { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("fifo"), "{e}");
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    let link = t.path().join("x.csv");
    std::os::unix::fs::symlink(t.path().join("nowhere"), &link).unwrap();
    let e = vscpid_output::write_bytes(&link, b"x").unwrap_err();
    assert!(e.to_string().contains("symbolic link"), "{e}");
    assert!(!t.path().join("nowhere").exists());
}

/// A cell that is not a number, read for a summary, is named by file, line and column.
#[test]
fn a_bad_cell_read_for_a_summary_names_its_line_and_column() {
    let t = tempfile::tempdir().unwrap();
    run(t.path(), 4, 1, 1, Shard::WHOLE).unwrap();
    let path = t.path().join("runs.csv");
    let text = fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<String> = lines[0].split(',').map(str::to_string).collect();
    let col = header.iter().position(|h| h == "vspid.rmse").unwrap();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    cells[col] = "oops".into();
    lines[2] = cells.join(",");
    fs::write(&path, lines.join("\n") + "\n").unwrap();
    let m = vscpid_study::Manifest::from_toml(
        &fs::read_to_string(t.path().join("study.toml")).unwrap(),
        "study.toml",
    )
    .unwrap();
    let e = vscpid_study::Summary::from_runs_file(&path, &m, &header).unwrap_err();
    let want = format!(
        "{}:3: column {} (vspid.rmse) holds \"oops\", not a number",
        path.display(),
        col + 1
    );
    assert_eq!(e.to_string(), want);
}

/// A study refuses a non-empty folder it did not write and leaves the files there alone; a
/// study folder is complete only when the study succeeded.
#[test]
fn a_study_refuses_a_foreign_folder_and_marks_its_own_complete() {
    let t = tempfile::tempdir().unwrap();
    fs::write(t.path().join("notes.txt"), b"mine").unwrap();
    let e = run(t.path(), 4, 1, 1, Shard::WHOLE).unwrap_err();
    assert!(
        matches!(e, StudyError::Output(OutputError::ForeignFolder { .. })),
        "{e}"
    );
    assert!(e.to_string().contains("notes.txt"), "{e}");
    let left: Vec<_> = fs::read_dir(t.path()).unwrap().collect();
    assert_eq!(left.len(), 1);
    assert_eq!(fs::read(t.path().join("notes.txt")).unwrap(), b"mine");

    let d = t.path().join("study");
    run(&d, 4, 1, 1, Shard::WHOLE).unwrap();
    let m = vscpid_output::Manifest::read(&d).unwrap().unwrap();
    assert!(m.complete && m.command == "montecarlo", "{m:?}");
    assert!(m.files.contains(&"runs.csv".to_string()) && m.sha256.contains_key("runs.csv"));
    assert_eq!(
        m.inputs.get("seed"),
        Some(&vscpid_output::Input::Text("1".into()))
    );
}

/// A shard folder whose run did not complete (its manifest says `complete = false`) is not
/// merged.
#[test]
fn merge_refuses_an_incomplete_shard() {
    let t = tempfile::tempdir().unwrap();
    let parts = shards(&t.path().join("s"), 20, 2, 3);
    let mut m = vscpid_output::Manifest::read(&parts[1]).unwrap().unwrap();
    m.complete = false;
    m.write(&parts[1]).unwrap();
    let msg = merge_err(&parts, &t.path().join("out"));
    assert!(msg.contains("complete = false"), "{msg}");
    assert!(!t.path().join("out").exists());
}

/// An evaluator that asks to stop once `after` runs were evaluated.
struct StopsAfter {
    after: usize,
    done: std::sync::atomic::AtomicUsize,
}

impl Evaluator for StopsAfter {
    fn controllers(&self) -> Vec<String> {
        Synthetic.controllers()
    }
    fn metrics(&self) -> Vec<String> {
        Synthetic.metrics()
    }
    fn evaluate(&self, s: &Sample) -> Vec<ControllerOutcome> {
        self.done.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        Synthetic.evaluate(s)
    }
    fn interrupted(&self) -> bool {
        self.done.load(std::sync::atomic::Ordering::SeqCst) >= self.after
    }
}

/// A study whose evaluator asks to stop ends within a group or so of runs with
/// `StudyError::Interrupted`: no runs.csv, no temporaries, a manifest saying complete = false.
#[test]
fn an_interrupted_study_stops_early_and_leaves_no_results() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("stopped");
    let split = split_scenario(SCENARIO, "synthetic.toml").unwrap();
    let ev = StopsAfter {
        after: 10,
        done: Default::default(),
    };
    let e = run_study(
        &d,
        &split.canonical,
        split.montecarlo.as_ref().unwrap(),
        &ev,
        RunOptions {
            seed: 1,
            runs: 100_000,
            threads: 2,
            shard: Shard::WHOLE,
        },
        &|_| {},
    )
    .unwrap_err();
    assert!(matches!(e, StudyError::Interrupted), "{e}");
    // Two workers each finish the group they had started: far fewer than one chunk.
    let done = ev.done.load(std::sync::atomic::Ordering::SeqCst);
    assert!(
        done < 10 + 4 * vscpid_study::exec::GROUP,
        "{done} runs evaluated"
    );
    let names: Vec<String> = fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| n == ".vscpid-manifest.toml" || n == ".vscpid-lock"),
        "{names:?}"
    );
    let m = fs::read_to_string(d.join(".vscpid-manifest.toml")).unwrap();
    assert!(m.contains("complete = false"), "{m}");
}
