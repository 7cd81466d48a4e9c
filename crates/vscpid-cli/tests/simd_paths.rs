//! The instruction-set paths of the lockstep batches (`VSCPID_SIMD`, `vscpid_sim::simd`): a
//! study writes the same bytes on every path this CPU can run, on the scalar path, and as on a
//! CPU without AVX or FMA (glibc told to hide them, so that its libm picks its baseline
//! variants: what a machine without them runs); a value that names no path, or one this CPU
//! lacks, is refused before any work.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use vscpid_sim::simd::SimdPath;

/// glibc's tunable that hides CPU features from its own run-time choices (its libm then uses
/// the variants of `exp`, `expm1`, `sincos`, ... compiled without FMA and AVX); other C
/// libraries ignore it.
const BASELINE_GLIBC: &str = "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX";

fn vscpid(env: Option<&str>, args: &[&str]) -> Output {
    vscpid_with(env, false, args)
}

/// The binary with `VSCPID_SIMD=env` (unset for `None`), as on a CPU without AVX and FMA when
/// `baseline_libc`.
fn vscpid_with(env: Option<&str>, baseline_libc: bool, args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vscpid"));
    cmd.args(args)
        .env_remove("VSCPID_SIMD")
        .env_remove("GLIBC_TUNABLES");
    if let Some(v) = env {
        cmd.env("VSCPID_SIMD", v);
    }
    if baseline_libc {
        cmd.env("GLIBC_TUNABLES", BASELINE_GLIBC);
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

/// How a study is run: `VSCPID_SIMD`, `--scalar`, as on a CPU without AVX and FMA.
#[derive(Debug, Clone, Copy)]
struct Way {
    simd: &'static str,
    scalar: bool,
    baseline_libc: bool,
}

impl Way {
    const fn batched(simd: &'static str) -> Self {
        Self {
            simd,
            scalar: false,
            baseline_libc: false,
        }
    }
}

/// Runs `study` (40 runs: two full AVX2 batches of 16 and a part one, five portable batches)
/// the `way` says, returns its folder's files.
fn study(dir: &Path, study: &str, way: Way) -> BTreeMap<String, Vec<u8>> {
    let Way {
        simd,
        scalar,
        baseline_libc,
    } = way;
    let out = dir.join(format!(
        "{}-{simd}-{scalar}-{baseline_libc}",
        study.replace('/', "_")
    ));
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
    let run = vscpid_with(Some(simd), baseline_libc, &args);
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
fn studies_write_the_same_bytes_on_every_path_the_scalar_path_and_a_baseline_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let paper = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../bench/paper-dynamic-mc.toml"
    );
    for name in [paper, "robustness"] {
        let native = study(dir.path(), name, Way::batched("native"));
        assert!(native.contains_key("runs.csv") && native.contains_key("summary.csv"));
        let mut ways = vec![Way::batched("portable")];
        if SimdPath::Avx2.available() {
            ways.push(Way::batched("avx2"));
        }
        // The runs one at a time (no lanes): independent of every batch path.
        ways.push(Way {
            scalar: true,
            ..Way::batched("portable")
        });
        // What a CPU without AVX2 and FMA computes: the portable lanes and the C library's
        // baseline functions.
        ways.push(Way {
            baseline_libc: true,
            ..Way::batched("portable")
        });
        for way in ways {
            let other = study(dir.path(), name, way);
            assert_same(&native, &other, &format!("{name}: native against {way:?}"));
        }
    }
}

#[test]
fn the_reproduction_writes_the_same_bytes_on_a_baseline_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let run = |baseline_libc: bool| {
        let out = dir.path().join(format!("reproduce-{baseline_libc}"));
        let simd = if baseline_libc { "portable" } else { "native" };
        let args = ["reproduce", "--quiet", "--out", out.to_str().unwrap()];
        let done = vscpid_with(Some(simd), baseline_libc, &args);
        assert!(done.status.success(), "{}", text(&done.stderr));
        files(&out)
    };
    let native = run(false);
    assert!(
        native.keys().any(|f| f.ends_with(".csv")),
        "{:?}",
        native.keys()
    );
    assert_same(
        &native,
        &run(true),
        "reproduce: native against a baseline CPU",
    );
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
