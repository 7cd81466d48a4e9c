//! Hostile files and processes against the built binary: special files and links
//! under output names, a full or closed stdout, a damaged shard in `merge`, killed runs and their
//! temporaries, output folders that hold one run's results. Every case runs with a time bound
//! and asserts the exit code, the stderr text, no panic, and that nothing but complete results
//! is left under `--out` (`docs/reliability.md`). Hostile values: `hostile_inputs.rs`.

mod common;

use common::*;
use std::fs;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

/// Output names that are a fifo or a symbolic link (to a file outside `--out`) are refused
/// with an error that says which, and the node and its target are left alone; a fifo given as
/// `--out` is refused before anything runs.
#[cfg(unix)]
#[test]
fn special_files_under_output_names_are_refused() {
    use std::os::unix::fs::FileTypeExt;
    let t = tempfile::tempdir().unwrap();
    let scenario = short_scenario(t.path(), &[]);
    let s = scenario.to_str().unwrap();

    // A folder of an earlier run (a foreign non-empty folder is refused before anything else),
    // whose output names are then replaced by special files.
    let earlier_run = |name: &str| {
        let d = t.path().join(name);
        let out = vscpid(&["run", s, "-q", "--out", d.to_str().unwrap()], 300);
        assert_eq!(out.code, Some(0), "{out:?}");
        d
    };
    let out_dir = earlier_run("out-fifo");
    let fifo = out_dir.join("metrics.csv");
    fs::remove_file(&fifo).unwrap();
    mkfifo(&fifo);
    let out = vscpid(&["run", s, "-q", "--out", out_dir.to_str().unwrap()], 300);
    assert_error(&out, &["metrics.csv", "fifo"]);
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert_no_temporaries(&out_dir);

    let out_dir = earlier_run("out-link");
    let precious = t.path().join("precious.md");
    fs::write(&precious, "keep me").unwrap();
    let link = out_dir.join("report.md");
    fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(&precious, &link).unwrap();
    let out = vscpid(&["run", s, "-q", "--out", out_dir.to_str().unwrap()], 300);
    assert_error(&out, &["report.md", "symbolic link"]);
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(fs::read_to_string(&precious).unwrap(), "keep me");
    assert_no_temporaries(&out_dir);

    let fifo_out = t.path().join("fifo-as-out");
    mkfifo(&fifo_out);
    let out = vscpid(&["run", s, "-q", "--out", fifo_out.to_str().unwrap()], 60);
    assert_error(&out, &["fifo-as-out", "fifo"]);
    assert!(fs::symlink_metadata(&fifo_out)
        .unwrap()
        .file_type()
        .is_fifo());
}

/// `> /dev/full`: a one-line error naming standard output and exit code 1; a reader that
/// closed the pipe: a quiet exit 0.
#[cfg(unix)]
#[test]
fn full_stdout_is_an_error_and_a_closed_pipe_a_quiet_exit() {
    for args in [
        &["scenario", "paper-dynamic"][..],
        &["scenario", "--list"][..],
    ] {
        let full = fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let mut cmd = vscpid_cmd(args);
        cmd.stdout(full);
        let out = bounded(cmd, 60, false);
        assert_error(&out, &["cannot write to standard output", "No space left"]);
        assert_eq!(out.stderr.lines().count(), 2, "{out:?}");

        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let mut cmd = vscpid_cmd(args);
        cmd.stdout(writer);
        let out = bounded(cmd, 60, false);
        assert_eq!(out.code, Some(0), "{out:?}");
        assert_eq!(out.stderr, "", "{out:?}");
    }
}

/// `merge` with a non-numeric cell names the shard's file, line and column, and leaves no
/// merged `runs.csv` (nor `study.toml`) under `--out`.
#[test]
fn merge_names_the_damaged_shard_line_and_column() {
    let t = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for k in 1..=2 {
        let d = t.path().join(format!("s{k}"));
        let shard = format!("{k}/2");
        let out = vscpid(
            &[
                "montecarlo",
                "robustness",
                "-q",
                "--runs",
                "2",
                "--shard",
                &shard,
                "--out",
                d.to_str().unwrap(),
            ],
            600,
        );
        assert_eq!(out.code, Some(0), "{out:?}");
        dirs.push(d);
    }
    let runs = dirs[1].join("runs.csv");
    let text = fs::read_to_string(&runs).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header
        .iter()
        .position(|h| h.ends_with(".rmse_m") || h.contains(".rmse"))
        .expect("a metric column");
    let name = header[col].to_string();
    let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    cells[col] = "oops".into();
    lines[1] = cells.join(",");
    fs::write(&runs, lines.join("\n") + "\n").unwrap();
    let merged = t.path().join("merged");
    let out = vscpid(
        &[
            "merge",
            dirs[0].to_str().unwrap(),
            dirs[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        300,
    );
    let at = format!("{}:2:", runs.display());
    let column = format!("column {} ({name})", col + 1);
    assert_error(&out, &[&at, &column, "oops"]);
    assert!(!merged.join("runs.csv").exists());
    assert!(!merged.join("study.toml").exists());
    assert_no_temporaries(&merged);
}

/// A killed run leaves its temporaries (the process could not remove them); the next run into
/// the same folder removes them, and those of any other dead vscpid process, and leaves only
/// complete results.
#[cfg(target_os = "linux")]
#[test]
fn a_rerun_removes_the_temporaries_of_a_killed_run() {
    let t = tempfile::tempdir().unwrap();
    let long = short_scenario(t.path(), &[("duration_s", "600")]);
    let out_dir = t.path().join("out");
    let mut child = vscpid_cmd(&[
        "run",
        long.to_str().unwrap(),
        "-q",
        "--out",
        out_dir.to_str().unwrap(),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::null())
    .spawn()
    .unwrap();
    // Wait until the CSV temporaries exist, then kill (SIGKILL: no cleanup possible).
    let start = Instant::now();
    let temporaries = |d: &Path| -> Vec<String> {
        fs::read_dir(d)
            .map(|r| {
                r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .filter(|n| n.starts_with(".vscpid-tmp-"))
                    .collect()
            })
            .unwrap_or_default()
    };
    while temporaries(&out_dir).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no temporaries appeared"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!temporaries(&out_dir).is_empty());
    // Plus one of the older name form from another dead process.
    fs::write(out_dir.join(format!(".x.csv.tmp-{}-0", dead_pid())), "x").unwrap();

    let short = short_scenario(t.path(), &[]);
    let out = vscpid(
        &[
            "run",
            short.to_str().unwrap(),
            "-q",
            "--out",
            out_dir.to_str().unwrap(),
        ],
        300,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    assert_no_temporaries(&out_dir);
    assert!(out_dir.join("metrics.csv").is_file());
}

/// A non-empty folder vscpid did not write is refused; a rerun with fewer
/// controllers removes the CSV of the one gone; the manifest lists exactly the files.
#[test]
fn output_folders_hold_one_runs_results() {
    let t = tempfile::tempdir().unwrap();
    let foreign = t.path().join("thesis");
    fs::create_dir(&foreign).unwrap();
    fs::write(foreign.join("chapter1.tex"), "keep").unwrap();
    let s = short_scenario(t.path(), &[]);
    let out = vscpid(
        &[
            "run",
            s.to_str().unwrap(),
            "-q",
            "--out",
            foreign.to_str().unwrap(),
        ],
        120,
    );
    assert_error(
        &out,
        &["refusing to write into", "not empty (chapter1.tex)"],
    );
    assert_eq!(fs::read_dir(&foreign).unwrap().count(), 1);

    let d = t.path().join("out");
    let out = vscpid(
        &[
            "run",
            s.to_str().unwrap(),
            "-q",
            "--out",
            d.to_str().unwrap(),
        ],
        120,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    assert!(d.join("short_vspid.csv").is_file());
    // The same scenario without its VSPID entry.
    let text = fs::read_to_string(&s).unwrap();
    let at = text.find("kind = \"vspid\"").unwrap();
    let start = text[..at].rfind("[[controllers]]").unwrap();
    let end = start + text[start + 1..].find("[[controllers]]").unwrap() + 1;
    fs::write(&s, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let out = vscpid(
        &[
            "run",
            s.to_str().unwrap(),
            "-q",
            "--out",
            d.to_str().unwrap(),
        ],
        120,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    assert!(!d.join("short_vspid.csv").exists(), "stale result left");
    let m = manifest(&d);
    assert!(
        m.contains("complete = true") && m.contains("command = \"run\""),
        "{m}"
    );
    let mut listed: Vec<String> = m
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
    listed.sort();
    let mut present: Vec<String> = fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != ".vscpid-manifest.toml" && n != ".vscpid-lock")
        .collect();
    present.sort();
    assert_eq!(listed, present);
}

/// The study hash covers a CSV reference's contents: shards run against different
/// contents of the same file are refused by `merge`.
#[test]
fn merge_refuses_shards_of_different_csv_reference_contents() {
    let t = tempfile::tempdir().unwrap();
    let csv = t.path().join("move.csv");
    fs::write(&csv, "time_s,position_m\n0,0\n0.1,0.01\n0.2,0.0\n").unwrap();
    let s = t.path().join("csv-study.toml");
    fs::write(
        &s,
        "name = \"csv-study\"\nduration_s = 0.2\n[reference]\nkind = \"csv\"\npath = \"move.csv\"\n\
         [[controllers]]\nkind = \"pid\"\n[montecarlo]\nmetrics = [\"rmse\"]\n\
         [montecarlo.parameters]\nmass = { distribution = \"uniform\", low = 0.9, high = 1.1 }\n",
    )
    .unwrap();
    let mut dirs = Vec::new();
    for k in 1..=2 {
        if k == 2 {
            fs::write(&csv, "time_s,position_m\n0,0\n0.1,0.02\n0.2,0.0\n").unwrap();
        }
        let d = t.path().join(format!("s{k}"));
        let shard = format!("{k}/2");
        let out = vscpid(
            &[
                "montecarlo",
                s.to_str().unwrap(),
                "-q",
                "--runs",
                "2",
                "--shard",
                &shard,
                "--out",
                d.to_str().unwrap(),
            ],
            300,
        );
        assert_eq!(out.code, Some(0), "{out:?}");
        dirs.push(d);
    }
    let merged = t.path().join("merged");
    let out = vscpid(
        &[
            "merge",
            dirs[0].to_str().unwrap(),
            dirs[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        120,
    );
    assert_error(&out, &["come from different studies: scenario hash"]);
    assert!(!merged.join("runs.csv").exists());
}

/// A shard whose `runs.csv` has a sample cell that is not the study's draw (`bulk_modulus =
/// nan`, well-formed CSV and a valid float) is refused by `merge`: exit 1 naming the file, line,
/// column and value; `--out` holds no `runs.csv` and no completion claim.
#[test]
fn merge_refuses_a_tampered_sample_value() {
    let t = tempfile::tempdir().unwrap();
    let s = t.path().join("study.toml");
    fs::write(
        &s,
        "name = \"tamper\"\nduration_s = 0.05\n[[controllers]]\nkind = \"pid\"\n\
         [montecarlo]\nmetrics = [\"rmse\"]\n[montecarlo.parameters]\n\
         bulk_modulus = { distribution = \"uniform\", low = 0.9, high = 1.1 }\n",
    )
    .unwrap();
    let mut dirs = Vec::new();
    for k in 1..=2 {
        let d = t.path().join(format!("s{k}"));
        let shard = format!("{k}/2");
        let args = [
            "montecarlo",
            s.to_str().unwrap(),
            "-q",
            "--runs",
            "4",
            "--shard",
            &shard,
            "--out",
            d.to_str().unwrap(),
        ];
        let out = vscpid(&args, 300);
        assert_eq!(out.code, Some(0), "{out:?}");
        dirs.push(d);
    }
    let runs = dirs[1].join("runs.csv");
    let text = fs::read_to_string(&runs).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "bulk_modulus").unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[2].split(',').map(str::to_string).collect();
    let drawn = cells[col].clone();
    cells[col] = "nan".into();
    lines[2] = cells.join(",");
    fs::write(&runs, lines.join("\n") + "\n").unwrap();
    let merged = t.path().join("merged");
    let out = vscpid(
        &[
            "merge",
            dirs[0].to_str().unwrap(),
            dirs[1].to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
        ],
        120,
    );
    assert_error(
        &out,
        &[
            &format!("{}:3:", runs.display()),
            &format!("column {} (bulk_modulus) holds \"nan\"", col + 1),
            &format!("draws {drawn}"),
        ],
    );
    assert!(!merged.join("runs.csv").exists());
    assert!(!merged.join("summary.md").exists());
    let manifest = fs::read_to_string(merged.join(".vscpid-manifest.toml")).unwrap();
    assert!(manifest.contains("complete = false"), "{manifest}");
    assert_no_temporaries(&merged);
}
