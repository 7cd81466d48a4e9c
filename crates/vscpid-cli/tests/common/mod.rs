//! Helpers shared by the CLI tests that drive the built binary: a run to completion and a
//! bounded run that fails on a panic or a hang, error and temporary-file assertions, and the
//! scenario files the tests start from.
// Each test crate uses a subset of these helpers.
#![allow(dead_code)]

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// What a bounded run of the binary produced.
#[derive(Debug)]
pub struct Out {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `cmd` (stdin closed; stdout piped unless already set) and kills it, failing the test,
/// if it takes longer than `secs`.
pub fn bounded(mut cmd: Command, secs: u64, pipe_stdout: bool) -> Out {
    cmd.stdin(Stdio::null()).stderr(Stdio::piped());
    if pipe_stdout {
        cmd.stdout(Stdio::piped());
    }
    let mut child = cmd.spawn().expect("the vscpid binary runs");
    let drain = |r: Option<Box<dyn Read + Send>>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut s);
            }
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let out_t = drain(
        child
            .stdout
            .take()
            .map(|r| Box::new(r) as Box<dyn Read + Send>),
    );
    let err_t = drain(
        child
            .stderr
            .take()
            .map(|r| Box::new(r) as Box<dyn Read + Send>),
    );
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not finish within {secs} s (hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = Out {
        code: status.code(),
        stdout: out_t.join().unwrap(),
        stderr: err_t.join().unwrap(),
    };
    assert!(
        !out.stderr.contains("panicked") && out.code != Some(101),
        "{cmd:?} panicked: {out:?}"
    );
    out
}

/// Runs the binary with `args` to completion and returns what it produced.
pub fn run(args: &[&str]) -> Output {
    vscpid_cmd(args).output().expect("the vscpid binary runs")
}

/// Bytes as text (invalid UTF-8 replaced).
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

pub fn vscpid_cmd(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vscpid"));
    c.args(args);
    c
}

pub fn vscpid(args: &[&str], secs: u64) -> Out {
    bounded(vscpid_cmd(args), secs, true)
}

/// A failed command: exit code 1 and an `error:` line that contains every one of `needles`.
pub fn assert_error(out: &Out, needles: &[&str]) {
    assert_eq!(out.code, Some(1), "{out:?}");
    assert!(out.stderr.starts_with("error: "), "{out:?}");
    for n in needles {
        assert!(out.stderr.contains(n), "stderr lacks {n:?}: {}", out.stderr);
    }
}

/// No temporary of any vscpid process (either name form) under `dir`, recursively.
pub fn assert_no_temporaries(dir: &Path) {
    if !dir.is_dir() {
        return;
    }
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        assert!(
            !name.starts_with(".vscpid-tmp-") && !name.contains(".tmp-"),
            "temporary left behind: {}",
            e.path().display()
        );
        if e.file_type().unwrap().is_dir() {
            assert_no_temporaries(&e.path());
        }
    }
}

/// `paper-dynamic` named `short`, with `duration_s = 0.3` unless `replace` sets it and each
/// `key = value` of `replace`, written to `dir/short.toml`.
pub fn short_scenario(dir: &Path, replace: &[(&str, &str)]) -> PathBuf {
    let out = vscpid(&["scenario", "paper-dynamic"], 60);
    assert_eq!(out.code, Some(0), "{out:?}");
    let mut pairs = replace.to_vec();
    for (k, v) in [("duration_s", "0.3"), ("name", "\"short\"")] {
        if !pairs.iter().any(|(a, _)| *a == k) {
            pairs.push((k, v));
        }
    }
    let mut done = vec![false; pairs.len()];
    let text: String = out
        .stdout
        .lines()
        .map(|line| {
            for (i, (k, v)) in pairs.iter().enumerate() {
                if !done[i] && line.starts_with(&format!("{k} =")) {
                    done[i] = true;
                    return format!("{k} = {v}\n");
                }
            }
            format!("{line}\n")
        })
        .collect();
    assert!(done.iter().all(|d| *d), "keys not found: {pairs:?}");
    let path = dir.join("short.toml");
    fs::write(&path, text).unwrap();
    path
}

#[cfg(unix)]
pub fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// A pid with no running process.
#[cfg(target_os = "linux")]
pub fn dead_pid() -> u32 {
    (3_000_000..4_000_000u32)
        .rev()
        .find(|p| !Path::new("/proc").join(p.to_string()).exists())
        .unwrap()
}

/// The `montecarlo` scenario of the issue: `duration_s = 0.2` with the load step drawn at
/// 0.8–1.2 s, so `disturbance_peak` is undefined in every run; `metrics` as given.
pub fn load_after_the_end_study(dir: &Path, metrics: &str) -> PathBuf {
    let text = format!(
        "name = \"late-load\"\nduration_s = 0.2\n\
         [reference]\nkind = \"sinusoid\"\namplitude_m = 0.05\nfrequency_hz = 1.0\n\
         [[disturbance]]\nkind = \"load_step\"\ntime_s = 1.0\nforce_n = 2000.0\n\
         [[controllers]]\nkind = \"pid\"\nname = \"PID\"\n\
         [[controllers]]\nkind = \"vscpid\"\nname = \"VSCPID\"\n\
         [montecarlo]\nmetrics = [{metrics}]\n\
         [montecarlo.load_step]\n\
         force_fraction = {{ distribution = \"uniform\", low = 0.0, high = 0.3 }}\n\
         time_s = {{ distribution = \"uniform\", low = 0.8, high = 1.2 }}\n"
    );
    let path = dir.join("late-load.toml");
    fs::write(&path, text).unwrap();
    path
}

/// The manifest of an output folder, as text.
pub fn manifest(dir: &Path) -> String {
    fs::read_to_string(dir.join(".vscpid-manifest.toml")).unwrap_or_default()
}
