//! The files a command reads besides its scenario, and what it writes about them, against the
//! built binary: CSV references, a shard's `study.toml` and `runs.csv` and a study file that
//! are devices, fifos or someone's private file; wrong types inside `kind` tables; invalid
//! `[montecarlo]` entries; a rest load the plant cannot hold; a full stdout after a study; names
//! that are markup. Every case runs with a time bound and asserts the message (it names the
//! key or the file), the exit code and what is left under `--out` (`docs/reliability.md`).

mod common;

use common::*;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// `short.toml` with its `[reference]` table replaced by `kind = "csv"` at `csv`.
fn csv_reference_scenario(dir: &Path, csv: &str) -> PathBuf {
    let path = short_scenario(dir, &[]);
    let text = fs::read_to_string(&path).unwrap();
    let start = text.find("[reference]\n").unwrap();
    let end = start + text[start..].find("\n\n").unwrap();
    let text = format!(
        "{}[reference]\nkind = \"csv\"\npath = \"{csv}\"{}",
        &text[..start],
        &text[end..]
    );
    let path = dir.join("csv-ref.toml");
    fs::write(&path, text).unwrap();
    path
}

/// A short two-controller study (0.6 s, a drawn load step inside the run): one second of work.
fn quick_study(dir: &Path, controllers: &str, metrics: &str) -> PathBuf {
    let text = format!(
        "name = \"quick\"\nduration_s = 0.6\n\
         [reference]\nkind = \"sinusoid\"\namplitude_m = 0.05\nfrequency_hz = 1.0\n\
         [[disturbance]]\nkind = \"load_step\"\ntime_s = 0.3\nforce_n = 2000.0\n\
         [[controllers]]\nkind = \"pid\"\nname = \"PID\"\n\
         [[controllers]]\nkind = \"vscpid\"\nname = \"VSCPID\"\n\
         [montecarlo]\ncontrollers = [{controllers}]\nmetrics = [{metrics}]\n"
    );
    let path = dir.join("quick.toml");
    fs::write(&path, text).unwrap();
    path
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A CSV reference at `/dev/zero`, at a fifo without a writer, or at a private file: `run`,
/// `stability` and `fmu` exit 1 at once with a message naming `reference.path` and the file,
/// create no output, and never quote the private file.
#[cfg(unix)]
#[test]
fn csv_references_to_devices_fifos_and_private_files_are_refused_at_once() {
    let t = tempfile::tempdir().unwrap();
    let fifo = t.path().join("ref.fifo");
    mkfifo(&fifo);
    let private = t.path().join("shadow");
    fs::write(&private, "root:$6$private-hash:19000:0:99999:7:::\n").unwrap();
    let cases = [
        ("/dev/zero".to_string(), "character device"),
        (fifo.display().to_string(), "fifo"),
        (private.display().to_string(), "time_s,position_m"),
    ];
    for (csv, what) in &cases {
        let scenario = csv_reference_scenario(t.path(), csv);
        let out_dir = t.path().join("out");
        let fmu = t.path().join("x.fmu");
        for args in [
            vec!["run", s(&scenario), "-q", "--out", s(&out_dir)],
            vec!["stability", s(&scenario)],
            vec!["fmu", s(&scenario), "--part", "loop", "--out", s(&fmu)],
        ] {
            let start = Instant::now();
            let out = vscpid(&args, 60);
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "{args:?} was slow"
            );
            assert_error(&out, &["reference.path", csv, what]);
            assert!(!out.stderr.contains("private-hash"), "{}", out.stderr);
            assert!(!out_dir.exists() && !fmu.exists(), "{args:?} wrote output");
        }
    }
}

/// A study file or a shard's `study.toml`/`runs.csv` that is a device or a fifo: `montecarlo`
/// and `merge` exit 1 at once naming the file; `merge` creates no `--out`.
#[cfg(unix)]
#[test]
fn study_files_and_shard_files_that_are_devices_or_fifos_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let out = vscpid(
        &[
            "montecarlo",
            "/dev/zero",
            "-q",
            "--runs",
            "2",
            "--out",
            s(&t.path().join("o")),
        ],
        30,
    );
    assert_error(&out, &["/dev/zero", "not a regular file"]);
    assert!(!t.path().join("o").exists());

    let study = quick_study(t.path(), "\"PID\", \"VSCPID\"", "\"rmse\"");
    let shard = t.path().join("shard");
    let out = vscpid(
        &[
            "montecarlo",
            s(&study),
            "-q",
            "--runs",
            "2",
            "--out",
            s(&shard),
        ],
        300,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let merged = t.path().join("merged");
    for (file, hostile) in [
        ("runs.csv", "fifo"),
        ("study.toml", "zero"),
        ("scenario.toml", "fifo"),
    ] {
        let copy = t.path().join(format!("shard-{file}-{hostile}"));
        fs::create_dir_all(&copy).unwrap();
        for e in fs::read_dir(&shard).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() {
                fs::copy(e.path(), copy.join(e.file_name())).unwrap();
            }
        }
        let target = copy.join(file);
        fs::remove_file(&target).unwrap();
        if hostile == "fifo" {
            mkfifo(&target);
        } else {
            std::os::unix::fs::symlink("/dev/zero", &target).unwrap();
        }
        let start = Instant::now();
        let out = vscpid(&["merge", s(&copy), "-q", "--out", s(&merged)], 60);
        assert!(start.elapsed() < Duration::from_secs(30));
        assert_error(&out, &[s(&target), "not a regular file"]);
        assert!(
            !merged.exists(),
            "merge of {file} ({hostile}) created --out"
        );
    }
}

/// A wrong type inside a table chosen by its `kind` names the key's full path and the key's own
/// line, also in the third `[[controllers]]` entry (not its first header), in `run` and in
/// `montecarlo`; a misspelt `[sensing] acceleration` names `sensing.acceleration`.
#[test]
fn wrong_types_inside_kind_tables_name_the_key_and_its_line() {
    let t = tempfile::tempdir().unwrap();
    let base = fs::read_to_string(short_scenario(t.path(), &[])).unwrap();
    let third_kp = base.match_indices("kp = 1000.0").nth(2).unwrap().0;
    let cases = [
        (
            format!(
                "{}kp = \"abc\"{}",
                &base[..third_kp],
                &base[third_kp + 11..]
            ),
            "controllers[2].kp",
            "kp = \"abc\"",
            "invalid type: string \"abc\", expected f64",
        ),
        (
            base.replacen(
                "kind = \"ideal\"\n",
                "kind = \"ideal\"\nacceleration = \"pressurs\"\n",
                1,
            ),
            "sensing.acceleration",
            "acceleration = \"pressurs\"",
            "unknown variant `pressurs`; did you mean `pressures`?",
        ),
        (
            base.replacen("force_n = 2000.0", "force_n = true", 1),
            "disturbance[0].force_n",
            "force_n = true",
            "invalid type: boolean `true`",
        ),
    ];
    let o = t.path().join("o");
    for (text, path, line_text, message) in cases {
        let line = text.lines().position(|l| l == line_text).unwrap() + 1;
        let at = format!("{path} (line {line}, column 1): {message}");
        let file = t.path().join("bad.toml");
        fs::write(&file, &text).unwrap();
        let out = vscpid(&["run", s(&file), "-q", "--out", s(&o)], 60);
        assert_error(&out, &["bad.toml", &at]);
        let study = t.path().join("bad-study.toml");
        fs::write(
            &study,
            format!("{text}\n[montecarlo]\nmetrics = [\"rmse\"]\n"),
        )
        .unwrap();
        let out = vscpid(
            &["montecarlo", s(&study), "-q", "--runs", "1", "--out", s(&o)],
            60,
        );
        assert_error(&out, &["bad-study.toml", &at]);
        assert!(!o.exists());
    }
}

/// An unknown `[montecarlo] controllers` or `metrics` entry is refused before `--out` exists.
#[test]
fn invalid_montecarlo_entries_leave_no_output_folder() {
    let t = tempfile::tempdir().unwrap();
    let o = t.path().join("o");
    for (controllers, metrics, needles) in [
        (
            "\"PID\", \"NOPE\"",
            "\"rmse\"",
            &["montecarlo.controllers", "\"NOPE\"", "PID, VSCPID"][..],
        ),
        (
            "\"PID\"",
            "\"rmse\", \"iaee\"",
            &["montecarlo.metrics", "\"iaee\"", "did you mean \"iae\"?"][..],
        ),
    ] {
        let study = quick_study(t.path(), controllers, metrics);
        let out = vscpid(
            &["montecarlo", s(&study), "-q", "--runs", "2", "--out", s(&o)],
            60,
        );
        assert_error(&out, needles);
        assert!(!o.exists(), "{controllers} / {metrics}: --out was created");
    }
}

/// A two-chamber start holding a load beyond `ps A1` is refused before anything is written,
/// naming the load and the capacity.
#[test]
fn a_rest_load_beyond_the_supply_is_refused_before_any_output() {
    let t = tempfile::tempdir().unwrap();
    let path = t.path().join("heavy.toml");
    fs::write(
        &path,
        "name = \"heavy\"\nduration_s = 0.1\n[plant]\nmodel = \"twochamber\"\n\
         [[disturbance]]\nkind = \"load_step\"\ntime_s = 0.0\nforce_n = 200000.0\n",
    )
    .unwrap();
    let o = t.path().join("o");
    let out = vscpid(&["run", s(&path), "-q", "--out", s(&o)], 60);
    assert_error(
        &out,
        &[
            "heavy.toml",
            "200000 N",
            "cannot be held at rest",
            "13720.0] N",
        ],
    );
    assert!(!o.exists());
}

/// With stdout on `/dev/full`, `montecarlo` and `merge` exit 1 and their folders' manifests say
/// `complete = false` (no contradictory outcome).
#[cfg(unix)]
#[test]
fn a_full_stdout_leaves_study_folders_marked_incomplete() {
    let t = tempfile::tempdir().unwrap();
    let study = quick_study(t.path(), "\"PID\", \"VSCPID\"", "\"rmse\"");
    let shard = t.path().join("shard");
    let merged = t.path().join("merged");
    for (args, dir) in [
        (
            vec![
                "montecarlo",
                s(&study),
                "-q",
                "--runs",
                "2",
                "--out",
                s(&shard),
            ],
            &shard,
        ),
        (vec!["merge", s(&shard), "-q", "--out", s(&merged)], &merged),
    ] {
        // merge needs a complete shard: write it with a working stdout first.
        if args[0] == "merge" {
            let out = vscpid(
                &[
                    "montecarlo",
                    s(&study),
                    "-q",
                    "--runs",
                    "2",
                    "--out",
                    s(&shard),
                ],
                300,
            );
            assert_eq!(out.code, Some(0), "{out:?}");
        }
        let mut cmd = vscpid_cmd(&args);
        cmd.stdout(
            fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        );
        let out = bounded(cmd, 300, false);
        // The study's own line on stderr comes first; then the error.
        assert_eq!(out.code, Some(1), "{out:?}");
        assert!(
            out.stderr
                .contains("error: cannot write to standard output\n  caused by: No space left"),
            "{out:?}"
        );
        let m = manifest(dir);
        assert!(m.contains("complete = false"), "{args:?}: {m}");
        assert!(!m.contains("complete = true"), "{args:?}: {m}");
    }
}

/// Scenario and controller names that are markup are shown as text in `report.md` and
/// `report.html` (and in a study's `summary.md`), not passed through as HTML or links.
#[test]
fn names_that_are_markup_are_escaped_in_reports() {
    let t = tempfile::tempdir().unwrap();
    let path = short_scenario(t.path(), &[("name", "\"<script>alert(1)</script>\"")]);
    let text = fs::read_to_string(&path).unwrap().replacen(
        "name = \"PID\"",
        "name = \"[x](javascript:alert(2)) <img src=x>\"",
        1,
    );
    fs::write(&path, text).unwrap();
    let o = t.path().join("o");
    let out = vscpid(&["run", s(&path), "-q", "--out", s(&o)], 300);
    assert_eq!(out.code, Some(0), "{out:?}");
    let md = fs::read_to_string(o.join("report.md")).unwrap();
    let html = fs::read_to_string(o.join("report.html")).unwrap();
    // Outside the fenced scenario listing, no raw markup.
    let fence = md.find("```").unwrap();
    let prose = &md[..fence];
    assert!(
        prose.contains("&lt;script&gt;alert(1)&lt;/script&gt;"),
        "{prose}"
    );
    assert!(
        prose.contains("[x\\](javascript:alert(2)) &lt;img src=x&gt;"),
        "{prose}"
    );
    assert!(
        !prose.contains("<script>") && !prose.contains("<img"),
        "{prose}"
    );
    assert!(!prose.contains("[x](javascript"), "{prose}");
    assert!(
        !html.contains("<script>") && !html.contains("<img src=x>"),
        "html"
    );

    let study = quick_study(t.path(), "\"PID\"", "\"rmse\"");
    let text = fs::read_to_string(&study)
        .unwrap()
        .replace("\"PID\"", "\"<b>PID</b>\"");
    fs::write(&study, text).unwrap();
    let d = t.path().join("study");
    let out = vscpid(
        &["montecarlo", s(&study), "-q", "--runs", "2", "--out", s(&d)],
        300,
    );
    assert_eq!(out.code, Some(0), "{out:?}");
    let md = fs::read_to_string(d.join("summary.md")).unwrap();
    assert!(
        md.contains("&lt;b&gt;PID&lt;/b&gt;") && !md.contains("<b>"),
        "{md}"
    );
}
