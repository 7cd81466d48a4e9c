//! The instruction-set paths of the lockstep batches (`VSCPID_SIMD`, `vscpid_sim::simd`): a
//! study writes the same bytes on every path this CPU can run, and on the scalar path; a value
//! that names no path, or one this CPU lacks, is refused before any work.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use vscpid_sim::simd::SimdPath;

fn vscpid(env: Option<&str>, args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vscpid"));
    cmd.args(args).env_remove("VSCPID_SIMD");
    if let Some(v) = env {
        cmd.env("VSCPID_SIMD", v);
    }
    cmd.output().expect("the vscpid binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Every file of `dir` but the folder lock (it names the writer's process id), by name.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for entry in fs::read_dir(dir).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        if name != ".vscpid-lock" {
            out.insert(name, fs::read(entry.path()).unwrap());
        }
    }
    out
}

/// Runs `study` (40 runs: two full AVX2 batches of 16 and a part one, five portable batches)
/// under `simd` (and `--scalar` when `scalar`), returns its folder's files.
fn study(dir: &Path, study: &str, simd: &str, scalar: bool) -> BTreeMap<String, Vec<u8>> {
    let out = dir.join(format!("{}-{simd}-{scalar}", study.replace('/', "_")));
    let out_s = out.to_str().unwrap();
    let mut args = vec![
        "montecarlo",
        study,
        "--runs",
        "40",
        "--threads",
        "2",
        "--quiet",
        "--out",
        out_s,
    ];
    if scalar {
        args.push("--scalar");
    }
    let run = vscpid(Some(simd), &args);
    assert!(run.status.success(), "{simd}: {}", text(&run.stderr));
    assert!(
        !text(&run.stderr).contains("warning: VSCPID_SIMD"),
        "{}",
        text(&run.stderr)
    );
    files(&out)
}

fn assert_same(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{what}: the folders hold other files"
    );
    for (name, bytes) in a {
        assert!(bytes == &b[name], "{what}: {name} differs");
    }
}

#[test]
fn studies_write_the_same_bytes_on_every_available_path_and_the_scalar_path() {
    let dir = tempfile::tempdir().unwrap();
    let paper = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/paper-dynamic-mc.toml"
    );
    for name in [paper, "robustness"] {
        let portable = study(dir.path(), name, "portable", false);
        assert!(portable.contains_key("runs.csv") && portable.contains_key("summary.csv"));
        let native = study(dir.path(), name, "native", false);
        assert_same(
            &portable,
            &native,
            &format!("{name}: portable against native"),
        );
        if SimdPath::Avx2.available() {
            let avx2 = study(dir.path(), name, "avx2", false);
            assert_same(&portable, &avx2, &format!("{name}: portable against avx2"));
        }
        // The runs one at a time (no lanes): independent of every batch path.
        let scalar = study(dir.path(), name, "portable", true);
        assert_same(
            &portable,
            &scalar,
            &format!("{name}: batched against scalar"),
        );
    }
}

#[test]
fn a_simd_value_naming_no_path_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("never");
    let out = vscpid(
        Some("avx3"),
        &[
            "montecarlo",
            "robustness",
            "--runs",
            "8",
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("VSCPID_SIMD=\"avx3\"") && err.contains("portable, avx2 or native"),
        "{err}"
    );
    assert!(!out_dir.exists(), "an output folder was begun");
}

#[test]
fn a_path_this_cpu_lacks_is_refused_and_the_others_accepted() {
    for path in SimdPath::ALL {
        let out = vscpid(Some(path.name()), &["scenario", "--list"]);
        if path.available() {
            assert!(out.status.success(), "{path}: {}", text(&out.stderr));
        } else {
            assert_eq!(out.status.code(), Some(1), "{path}");
            let err = text(&out.stderr);
            assert!(
                err.contains(&format!("VSCPID_SIMD={path}")) && err.contains("lacks"),
                "{err}"
            );
        }
    }
}
