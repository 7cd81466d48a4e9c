//! Generated hostile scenarios: a proptest corpus of mutations of the
//! paper's dynamic scenario — random key deletions, type swaps, extreme and non-finite numbers,
//! one to four at a time — driven through
//!
//! * the library's parse and validation ([`Scenario::from_toml_str`], 192 cases), asserting no
//!   panic, a bounded time per case and either a scenario or a one-line error that names a
//!   mutated key (or the table it lies in), and
//! * the built binary (`vscpid run`, 12 cases, made short), asserting no panic, a time bound,
//!   exit code 0 or 1, an `error:` line with one line per cause naming the file and a mutated
//!   key, and nothing under `--out` but
//!   complete results (a folder whose manifest says `complete = true` and lists exactly its
//!   files) or, after an error, no temporaries and no manifest claiming completion.
//!
//! Proptest draws new cases on every run (no persisted failures); the file runs in about 1 s
//! on a warm build (192 + 12 cases).

mod common;

use std::fs;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use vscpid_sim::Scenario;

/// One step of a path into the TOML document.
#[derive(Clone, Debug)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Every path to a value (leaves and tables) of `v`.
fn paths(v: &toml::Value, at: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                at.push(Seg::Key(k.clone()));
                out.push(at.clone());
                paths(x, at, out);
                at.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                at.push(Seg::Index(i));
                out.push(at.clone());
                paths(x, at, out);
                at.pop();
            }
        }
        _ => {}
    }
}

/// The short paper-dynamic scenario every case starts from, and its paths.
fn base() -> (toml::Value, Vec<Vec<Seg>>) {
    let mut s = vscpid_sim::builtin("paper-dynamic").unwrap();
    s.duration_s = 0.05;
    let v: toml::Value = toml::from_str(&s.to_toml_string()).unwrap();
    let mut out = Vec::new();
    paths(&v, &mut Vec::new(), &mut out);
    (v, out)
}

/// The parent container of `path` and the last step, when the path still exists.
fn parent<'a>(root: &'a mut toml::Value, path: &[Seg]) -> Option<(&'a mut toml::Value, Seg)> {
    let (last, init) = path.split_last()?;
    let mut at = root;
    for seg in init {
        at = match (seg, at) {
            (Seg::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some((at, last.clone()))
}

/// Extreme numbers (and integers where floats are expected, and the reverse).
fn extreme(k: u8) -> toml::Value {
    use toml::Value::{Float, Integer};
    match k % 12 {
        0 => Float(f64::NAN),
        1 => Float(f64::INFINITY),
        2 => Float(f64::NEG_INFINITY),
        3 => Float(1e308),
        4 => Float(-1e308),
        5 => Float(0.0),
        6 => Float(-1.0),
        7 => Float(5e-324),
        8 => Integer(i64::MAX),
        9 => Integer(i64::MIN),
        10 => Float(-0.0),
        _ => Float(1e12),
    }
}

/// A value of another type.
fn swapped(k: u8) -> toml::Value {
    use toml::Value;
    match k % 7 {
        0 => Value::String("x".into()),
        1 => Value::String(String::new()),
        2 => Value::Boolean(true),
        3 => Value::Integer(7),
        4 => Value::Array(vec![Value::Float(1.0)]),
        5 => Value::Table(toml::Table::new()),
        _ => Value::Float(1.5),
    }
}

/// A mutation: what (0 delete, 1 swap the type, 2 an extreme number), where (an index into the
/// base's paths), and which value.
type Mutation = (u8, usize, u8);

/// The base scenario with `mutations` applied (a path removed by an earlier one is skipped).
fn mutate(mutations: &[Mutation]) -> String {
    let (mut v, all) = base();
    for &(what, at, value) in mutations {
        let path = &all[at % all.len()];
        let Some((container, last)) = parent(&mut v, path) else {
            continue;
        };
        match (container, last) {
            (toml::Value::Table(t), Seg::Key(k)) => {
                if !t.contains_key(&k) {
                    continue;
                }
                match what % 3 {
                    0 => {
                        t.remove(&k);
                    }
                    1 => {
                        t.insert(k, swapped(value));
                    }
                    _ => {
                        t.insert(k, extreme(value));
                    }
                }
            }
            (toml::Value::Array(a), Seg::Index(i)) if i < a.len() => match what % 3 {
                0 => {
                    a.remove(i);
                }
                1 => a[i] = swapped(value),
                _ => a[i] = extreme(value),
            },
            _ => {}
        }
    }
    toml::to_string(&v).unwrap_or_default()
}

/// What an error about `mutations` may name: for each mutated path, its own key and every
/// table or entry on the way to it, written as the messages write key paths (`plant.paper`,
/// `controllers[1]`, `kp`).
fn needles(mutations: &[Mutation]) -> Vec<String> {
    let (_, all) = base();
    let mut out = Vec::new();
    for &(_, at, _) in mutations {
        let path = &all[at % all.len()];
        let mut text = String::new();
        for seg in path {
            match seg {
                Seg::Key(k) => {
                    if !text.is_empty() {
                        text.push('.');
                    }
                    text.push_str(k);
                    out.push(k.clone());
                }
                Seg::Index(i) => text.push_str(&format!("[{i}]")),
            }
            out.push(text.clone());
        }
    }
    out
}

/// Whether an error about `mutations` names one of their keys or the tables they lie in.
fn names_a_mutated_key(message: &str, mutations: &[Mutation]) -> bool {
    needles(mutations)
        .iter()
        .any(|n| message.contains(n.as_str()))
}

/// The corpus is the same on every run (a CI failure reproduces locally); change the seed, or
/// set it from `PROPTEST_RNG_SEED` by hand, to explore other cases.
const CORPUS_SEED: u64 = 0x5eed_0009;

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec((0u8..3, 0usize..10_000, any::<u8>()), 1..=4)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 192, failure_persistence: None, rng_seed: RngSeed::Fixed(CORPUS_SEED), ..ProptestConfig::default() })]

    /// The library parses and validates any mutation in bounded time, without a panic, to a
    /// scenario or a one-line error.
    #[test]
    fn library_parse_and_validate_never_panics(m in mutations()) {
        let text = mutate(&m);
        let start = Instant::now();
        let r = Scenario::from_toml_str(&text);
        prop_assert!(start.elapsed() < Duration::from_secs(5), "slow case: {m:?}");
        if let Err(e) = r {
            let msg = e.to_string();
            prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{m:?}: {msg}");
            prop_assert!(
                names_a_mutated_key(&msg, &m),
                "{m:?}: the error names none of {:?}: {msg}",
                needles(&m)
            );
        }
    }
}

/// Runs the binary with a time bound (stdout discarded); asserts no panic
/// ([`common::bounded`]).
fn run_bounded(args: &[&str], secs: u64) -> (Option<i32>, String) {
    let mut cmd = common::vscpid_cmd(args);
    cmd.stdout(Stdio::null());
    let out = common::bounded(cmd, secs, false);
    (out.code, out.stderr)
}

/// Every name under `dir` (recursively, relative, `/`-separated), the manifest and the lock
/// file excepted.
fn files_under(dir: &Path, rel: &str, out: &mut Vec<String>) {
    for e in fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let r = if rel.is_empty() {
            name.clone()
        } else {
            format!("{rel}/{name}")
        };
        if e.file_type().unwrap().is_dir() {
            files_under(&e.path(), &r, out);
        } else if r != ".vscpid-manifest.toml" && r != ".vscpid-lock" {
            out.push(r);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, failure_persistence: None, rng_seed: RngSeed::Fixed(CORPUS_SEED), ..ProptestConfig::default() })]

    /// Short runs of mutated scenarios through the binary: exit 0 with complete results, or
    /// exit 1 with an error line (one line per cause) and nothing passing for results.
    #[test]
    fn binary_runs_end_with_complete_results_or_a_clear_error(m in mutations()) {
        let text = mutate(&m);
        // Keep the runs short (the long ones are the library cases' business).
        let mut v: toml::Value = toml::from_str(&text).unwrap();
        if let Some(t) = v.as_table_mut() {
            if t.get("duration_s").and_then(toml::Value::as_float).is_some_and(|d| d > 0.05) {
                t.insert("duration_s".into(), toml::Value::Float(0.05));
            }
            if let Some(s) = t.get_mut("sample").and_then(toml::Value::as_table_mut) {
                if s.get("rate_hz").and_then(toml::Value::as_float).is_some_and(|r| r > 2e4) {
                    s.insert("rate_hz".into(), toml::Value::Float(2e4));
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("case.toml");
        fs::write(&path, toml::to_string(&v).unwrap()).unwrap();
        let out = dir.path().join("out");
        let (code, stderr) = run_bounded(
            &["run", path.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()],
            120,
        );
        prop_assert!(code == Some(0) || code == Some(1), "{m:?}: exit {code:?}: {stderr}");
        let manifest = fs::read_to_string(out.join(".vscpid-manifest.toml")).unwrap_or_default();
        if code == Some(0) {
            prop_assert!(manifest.contains("complete = true"), "{m:?}: {manifest}");
            let mut present = Vec::new();
            files_under(&out, "", &mut present);
            for f in &present {
                prop_assert!(manifest.contains(&format!("\"{f}\"")), "{m:?}: {f} not listed");
            }
        } else {
            prop_assert!(stderr.starts_with("error: "), "{m:?}: {stderr}");
            prop_assert!(
                stderr.lines().all(|l| l.starts_with("error: ") || l.starts_with("  caused by: ")),
                "{m:?}: not one line per cause: {stderr}"
            );
            prop_assert!(!manifest.contains("complete = true"), "{m:?}: {manifest}");
            // The error names the file, and the key (or its table) that was mutated.
            prop_assert!(stderr.contains("case.toml"), "{m:?}: the file is not named: {stderr}");
            prop_assert!(
                names_a_mutated_key(&stderr, &m),
                "{m:?}: the error names none of {:?}: {stderr}",
                needles(&m)
            );
            if out.is_dir() {
                let mut present = Vec::new();
                files_under(&out, "", &mut present);
                prop_assert!(
                    present.iter().all(|f| !f.contains(".vscpid-tmp-") && !f.contains(".tmp-")),
                    "{m:?}: temporaries left: {present:?}"
                );
            }
        }
    }
}
