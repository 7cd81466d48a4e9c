//! Study folders: running a (shard of a) study into a folder, and merging shard folders.
//!
//! A folder holds `runs.csv`, `summary.csv`, `pairwise.csv`, `summary.md`, `ecdf-<metric>.svg`,
//! `scenario.toml` (the canonical scenario text) and `study.toml` (the [`Manifest`]: the
//! study's description, which [`merge`] reads). Every file goes through vscpid's one writer,
//! [`vscpid_output`]: written to a temporary name in the folder and renamed into place when
//! complete, inside an output folder opened with [`vscpid_output::begin`], whose
//! `.vscpid-manifest.toml` is the completion mark (`complete = true` only once the command that
//! wrote the folder succeeded), whose lock keeps a second writer out, and which refuses a
//! non-empty folder vscpid did not write.
//!
//! [`run_study`] and [`merge`] open and finish their folder themselves; [`run_study_in`] and
//! [`MergePlan::write`] write into a folder the caller has opened (the CLI, which finishes it
//! only after its last line on standard output; `vscpid reproduce --robustness`, whose study is
//! a subfolder of the reproduction's folder).

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use vscpid_output::input::{self, Limit};
use vscpid_output::{write_bytes, AtomicFile, Inputs, OutputDir, MANIFEST};

use crate::exec::{execute, Evaluator};
use crate::manifest::{Manifest, Shard, FORMAT};
use crate::runs::{header, read_runs, sample_cells, RunsWriter};
use crate::sampling::Sampler;
use crate::spec::split_scenario;
use crate::spec::{scenario_hash, MonteCarloSpec};
use crate::summary::{file_stem, Summary};
use crate::StudyError;

/// How to run a study.
#[derive(Clone, Copy, Debug)]
pub struct RunOptions {
    /// Study seed.
    pub seed: u64,
    /// Total runs of the whole study.
    pub runs: u64,
    /// Worker threads (0 = one per core).
    pub threads: usize,
    /// Which slice to run.
    pub shard: Shard,
}

/// The inputs of a study that its output folder's manifest records: the scenario hash, the
/// seed, the runs and the shard (a command adds where the scenario came from).
pub fn study_inputs(canonical_scenario: &str, opts: &RunOptions) -> Inputs {
    Inputs::new()
        .with(
            "scenario_hash",
            scenario_hash(canonical_scenario.as_bytes()),
        )
        .with("seed", opts.seed.to_string())
        .with("runs", opts.runs.to_string())
        .with("shard", opts.shard.to_string())
}

/// Checks a study's configuration (before any folder is created); returns its controllers and
/// metrics.
fn check_study<E: Evaluator + ?Sized>(
    spec: &MonteCarloSpec,
    evaluator: &E,
    opts: &RunOptions,
) -> Result<(Vec<String>, Vec<String>), StudyError> {
    spec.validate()?;
    if opts.runs == 0 {
        return Err(StudyError::invalid("--runs", 0, "must be >= 1"));
    }
    let controllers = evaluator.controllers();
    let metrics = evaluator.metrics();
    if controllers.is_empty() || metrics.is_empty() {
        return Err(StudyError::Setup(
            "the study has no controller or no metric".into(),
        ));
    }
    Ok((controllers, metrics))
}

/// Runs (a shard of) a study into the output folder `dir` and returns its summary: checks the
/// configuration, opens `dir` ([`vscpid_output::begin`], command `montecarlo`, inputs
/// [`study_inputs`]), runs [`run_study_in`] and finishes the folder when the study succeeded.
///
/// `canonical_scenario` is [`crate::spec::SplitScenario::canonical`]; it identifies the study.
pub fn run_study<E: Evaluator + ?Sized>(
    dir: &Path,
    canonical_scenario: &str,
    spec: &MonteCarloSpec,
    evaluator: &E,
    opts: RunOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Summary, StudyError> {
    check_study(spec, evaluator, &opts)?;
    let folder = vscpid_output::begin(dir, "montecarlo", study_inputs(canonical_scenario, &opts))?;
    let summary = run_study_in(
        &folder,
        dir,
        canonical_scenario,
        spec,
        evaluator,
        opts,
        progress,
    )?;
    folder.finish()?;
    Ok(summary)
}

/// Runs (a shard of) a study into `dir`, the open output folder `folder` or a folder below it
/// (created), and returns its summary. The caller finishes `folder`.
///
/// A study without a single valid run writes every file (its runs.csv says why each run
/// failed) and returns [`StudyError::NoValidRun`]: an error, not a result.
pub fn run_study_in<E: Evaluator + ?Sized>(
    folder: &OutputDir,
    dir: &Path,
    canonical_scenario: &str,
    spec: &MonteCarloSpec,
    evaluator: &E,
    opts: RunOptions,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Summary, StudyError> {
    let (controllers, metrics) = check_study(spec, evaluator, &opts)?;
    let (first, end) = opts.shard.range(opts.runs);
    folder.create_dir(dir)?;
    let manifest = Manifest {
        format: FORMAT.into(),
        scenario_hash: scenario_hash(canonical_scenario.as_bytes()),
        seed: opts.seed,
        runs: opts.runs,
        shard: opts.shard.to_string(),
        first_index: first,
        end_index: end,
        controllers: controllers.clone(),
        metrics: metrics.clone(),
    };
    let h = header(spec, &controllers, &metrics);
    let runs_path = dir.join("runs.csv");
    let file = AtomicFile::create(&runs_path)?;
    let mut w = RunsWriter::new(file, &runs_path, &h, metrics.len())?;
    execute(
        &Sampler::new(spec.clone(), opts.seed),
        evaluator,
        (first, end),
        opts.threads,
        &mut w,
        progress,
    )?;
    w.finish()?.commit()?;
    let summary = finish_folder(dir, &manifest, &h, canonical_scenario)?;
    summary.require_a_valid_run()?;
    Ok(summary)
}

/// The files of a study folder whose metrics are `metrics`, in the order they are written.
pub fn folder_files(metrics: &[String]) -> Vec<String> {
    let mut f: Vec<String> = ["runs.csv", "summary.csv", "pairwise.csv", "summary.md"]
        .map(String::from)
        .to_vec();
    f.extend(metrics.iter().map(|m| format!("ecdf-{}.svg", file_stem(m))));
    f.push("scenario.toml".into());
    f.push("study.toml".into());
    f
}

/// Writes the summary files, `scenario.toml` and `study.toml`.
fn finish_folder(
    dir: &Path,
    manifest: &Manifest,
    h: &[String],
    scenario: &str,
) -> Result<Summary, StudyError> {
    let summary = Summary::from_runs_file(&dir.join("runs.csv"), manifest, h)?;
    let name = crate::spec::split_scenario(scenario, "scenario.toml")
        .ok()
        .and_then(|s| s.scenario.get("name")?.as_str().map(String::from));
    write_bytes(&dir.join("summary.csv"), summary.to_csv().as_bytes())?;
    write_bytes(&dir.join("pairwise.csv"), summary.pairwise_csv().as_bytes())?;
    write_bytes(
        &dir.join("summary.md"),
        summary
            .to_markdown("Monte Carlo study", manifest, name.as_deref())
            .as_bytes(),
    )?;
    for (mi, m) in manifest.metrics.iter().enumerate() {
        let path = dir.join(format!("ecdf-{}.svg", file_stem(m)));
        let svg = crate::plot::ecdf_svg(&summary, mi).map_err(|message| StudyError::Plot {
            path: path.clone(),
            message,
        })?;
        write_bytes(&path, svg.as_bytes())?;
    }
    write_bytes(&dir.join("scenario.toml"), scenario.as_bytes())?;
    write_bytes(&dir.join("study.toml"), manifest.to_toml().as_bytes())?;
    Ok(summary)
}

/// A study folder's text file (`study.toml`, `scenario.toml`): a regular file of at most 1 MiB.
fn read_text(path: &Path) -> Result<String, StudyError> {
    Ok(input::read_text(path, Limit::TEXT, "study file")?)
}

/// A study folder's `runs.csv`, streamed: a regular file within [`Limit::RUNS`].
pub(crate) fn open_runs(path: &Path) -> Result<input::BoundedReader, StudyError> {
    Ok(input::open(path, Limit::RUNS, "runs file")?)
}

/// Reads the first line of `runs.csv` as a header.
fn read_header(path: &Path) -> Result<Vec<String>, StudyError> {
    let f = open_runs(path)?;
    let mut r = csv::ReaderBuilder::new().has_headers(true).from_reader(f);
    let h = r.headers().map_err(|e| StudyError::Runs {
        path: path.to_path_buf(),
        line: 1,
        message: e.to_string(),
    })?;
    Ok(h.iter().map(str::to_string).collect())
}

/// Refuses a shard folder whose vscpid manifest is missing or does not say `complete = true`.
fn require_complete(dir: &Path) -> Result<(), StudyError> {
    match vscpid_output::Manifest::read(dir)? {
        Some(m) if m.complete => Ok(()),
        Some(_) => Err(StudyError::Merge(format!(
            "{}: its {MANIFEST} says complete = false (the run that wrote it failed or was \
             interrupted; rerun that shard)",
            dir.display()
        ))),
        None => Err(StudyError::Merge(format!(
            "{} has no {MANIFEST} (not a folder written by vscpid's output writer)",
            dir.display()
        ))),
    }
}

/// A checked merge of shard folders of one study into `out`: [`MergePlan::new`] checks the
/// inputs, before any output folder is opened; [`MergePlan::write`] writes the merged folder.
#[derive(Debug)]
pub struct MergePlan {
    inputs: Vec<PathBuf>,
    out: PathBuf,
    shards: BTreeMap<u64, (PathBuf, Manifest)>,
    reference: Manifest,
    scenario: String,
    header: Vec<String>,
}

impl MergePlan {
    /// Checks that every input is a complete study folder (its vscpid manifest says
    /// `complete = true`), that all come from the same study (scenario hash, seed, runs, shard
    /// count, controllers, metrics), that the shards `1..=N` are each present once, and that
    /// `out` is not one of them.
    pub fn new(inputs: &[PathBuf], out: &Path) -> Result<Self, StudyError> {
        if inputs.is_empty() {
            return Err(StudyError::Merge("no shard folders given".into()));
        }
        let mut shards: BTreeMap<u64, (PathBuf, Manifest)> = BTreeMap::new();
        let mut reference: Option<(PathBuf, Manifest, Shard)> = None;
        for dir in inputs {
            let mpath = dir.join("study.toml");
            if !mpath.exists() {
                return Err(StudyError::Merge(format!(
                    "{} has no study.toml (not a study folder, or its run did not finish)",
                    dir.display()
                )));
            }
            require_complete(dir)?;
            let m = Manifest::from_toml(&read_text(&mpath)?, &mpath.display().to_string())?;
            let shard = m.shard()?;
            if let Some((rdir, r, rshard)) = &reference {
                let differ = |what: &str, a: String, b: String| {
                    StudyError::Merge(format!(
                        "{} and {} come from different studies: {what} {a} vs {b}",
                        rdir.display(),
                        dir.display()
                    ))
                };
                if m.scenario_hash != r.scenario_hash {
                    return Err(differ(
                        "scenario hash",
                        r.scenario_hash.clone(),
                        m.scenario_hash.clone(),
                    ));
                }
                if m.seed != r.seed {
                    return Err(differ("seed", r.seed.to_string(), m.seed.to_string()));
                }
                if m.runs != r.runs {
                    return Err(differ("runs", r.runs.to_string(), m.runs.to_string()));
                }
                if shard.count != rshard.count {
                    return Err(differ(
                        "shard count",
                        rshard.count.to_string(),
                        shard.count.to_string(),
                    ));
                }
                if m.controllers != r.controllers {
                    return Err(differ(
                        "controllers",
                        r.controllers.join(","),
                        m.controllers.join(","),
                    ));
                }
                if m.metrics != r.metrics {
                    return Err(differ("metrics", r.metrics.join(","), m.metrics.join(",")));
                }
            } else {
                reference = Some((dir.clone(), m.clone(), shard));
            }
            if shard.range(m.runs) != (m.first_index, m.end_index) {
                return Err(StudyError::Merge(format!(
                "{}: shard {shard} of {} runs should hold runs {:?}, its study.toml says {}..{}",
                dir.display(),
                m.runs,
                shard.range(m.runs),
                m.first_index,
                m.end_index
            )));
            }
            if let Some((other, _)) = shards.get(&shard.index) {
                return Err(StudyError::Merge(format!(
                    "shard {shard} given twice: {} and {}",
                    other.display(),
                    dir.display()
                )));
            }
            shards.insert(shard.index, (dir.clone(), m));
        }
        let (_, rm, rshard) = reference.expect("at least one input");
        let missing: Vec<String> = (1..=rshard.count)
            .filter(|k| !shards.contains_key(k))
            .map(|k| format!("{k}/{}", rshard.count))
            .collect();
        if !missing.is_empty() {
            return Err(StudyError::Merge(format!(
                "missing shard(s) {}",
                missing.join(", ")
            )));
        }
        // The output must not be one of the inputs.
        if let Ok(o) = fs::canonicalize(out) {
            for (d, _) in shards.values() {
                if fs::canonicalize(d).is_ok_and(|c| c == o) {
                    return Err(StudyError::Merge(format!(
                        "--out {} is one of the shard folders",
                        out.display()
                    )));
                }
            }
        }
        let (first_dir, _) = &shards[&1];
        let scenario = read_text(&first_dir.join("scenario.toml"))?;
        if scenario_hash(scenario.as_bytes()) != rm.scenario_hash {
            return Err(StudyError::Merge(format!(
                "{}: scenario.toml does not match the scenario hash of its study.toml",
                first_dir.display()
            )));
        }
        let h = read_header(&first_dir.join("runs.csv"))?;
        Ok(MergePlan {
            inputs: inputs.to_vec(),
            out: out.to_path_buf(),
            shards,
            reference: rm,
            scenario,
            header: h,
        })
    }

    /// The inputs the merged folder's manifest records: the shard folders and the study.
    pub fn inputs(&self) -> Inputs {
        Inputs::new()
            .with_list(
                "shards",
                self.inputs.iter().map(|d| d.display().to_string()),
            )
            .with("scenario_hash", self.reference.scenario_hash.clone())
            .with("seed", self.reference.seed.to_string())
            .with("runs", self.reference.runs.to_string())
    }

    /// Writes the merged study into `out`, which must be the open output folder `folder` or lie
    /// below it; the caller finishes `folder`. The result equals the folder of the unsharded
    /// run file for file.
    pub fn write(&self, folder: &OutputDir) -> Result<Summary, StudyError> {
        let MergePlan {
            out,
            shards,
            reference: rm,
            scenario,
            header: h,
            ..
        } = self;
        folder.create_dir(out)?;
        let runs_path = out.join("runs.csv");
        let metrics_n = rm.metrics.len();
        // Every column but the controllers' `.error` messages holds a number (`NaN` for a failed
        // run): check each cell while copying, so a damaged shard is named with its line and
        // column before anything appears under the merged names.
        let text_cols: Vec<String> = rm
            .controllers
            .iter()
            .map(|c| format!("{c}.error"))
            .collect();
        let numeric: Vec<bool> = h.iter().map(|name| !text_cols.contains(name)).collect();
        // The sample cells are checked against the study's own draw: run `i` of seed `s` is
        // ChaCha8(s) stream `i`, so every factor and load cell has one right value, and a
        // tampered one (`bulk_modulus = NaN`, a changed load) is named, not merged.
        let spec = split_scenario(scenario, "scenario.toml")?
            .montecarlo
            .unwrap_or_default();
        let sampler = Sampler::new(spec, rm.seed);
        let mut w = RunsWriter::new(AtomicFile::create(&runs_path)?, &runs_path, h, metrics_n)?;
        for (dir, m) in shards.values() {
            let p = dir.join("runs.csv");
            let f = open_runs(&p)?;
            read_runs(
                std::io::BufReader::new(f),
                &p,
                h,
                m.first_index,
                m.end_index,
                |idx, rec| {
                    let line = idx - m.first_index + 2;
                    check_numeric_cells(&p, rec, h, &numeric, line)?;
                    check_sample_cells(&p, rec, h, &sampler, line)?;
                    w.write_raw(rec)
                },
            )?;
        }
        w.finish()?.commit()?;
        let manifest = Manifest {
            shard: Shard::WHOLE.to_string(),
            first_index: 0,
            end_index: rm.runs,
            ..rm.clone()
        };
        let summary = finish_folder(out, &manifest, h, scenario).inspect_err(|_| {
            // The folder's manifest says incomplete; still, leave no `runs.csv` that looks
            // like the merge's result.
            let _ = fs::remove_file(&runs_path);
        })?;
        summary.require_a_valid_run()?;
        Ok(summary)
    }
}

/// Merges shard folders of one study into the output folder `out` ([`MergePlan::new`], then
/// [`vscpid_output::begin`] with command `merge`, [`MergePlan::write`] and the folder's
/// finish), which then equals the folder of the unsharded run file for file.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<Summary, StudyError> {
    let plan = MergePlan::new(inputs, out)?;
    let folder = vscpid_output::begin(out, "merge", plan.inputs())?;
    let summary = plan.write(&folder)?;
    folder.finish()?;
    Ok(summary)
}

/// Checks that the sample cells of `rec` (after its index) are the draw of its run index by
/// `sampler`, bit for bit; the error names `path`, the line, the column, the cell and the value
/// the study draws.
fn check_sample_cells(
    path: &Path,
    rec: &csv::StringRecord,
    header: &[String],
    sampler: &Sampler,
    fallback_line: u64,
) -> Result<(), StudyError> {
    let Some(idx) = rec.get(0).and_then(|s| s.parse::<u64>().ok()) else {
        return Ok(()); // `read_runs` has checked the index already.
    };
    for (k, want) in sample_cells(&sampler.sample(idx)).iter().enumerate() {
        let j = k + 1;
        let cell = rec.get(j).unwrap_or("");
        if cell != want {
            return Err(StudyError::Runs {
                path: path.to_path_buf(),
                line: rec.position().map_or(fallback_line, csv::Position::line),
                message: format!(
                    "column {} ({}) holds {cell:?}, but run {idx} of this study (seed {}) \
                     draws {want}: the file was altered or comes from another vscpid; rerun \
                     that shard",
                    j + 1,
                    header.get(j).map_or("?", String::as_str),
                    sampler.seed()
                ),
            });
        }
    }
    Ok(())
}

/// Checks that every `numeric[j]` cell of `rec` parses as a number; the error names `path`, the
/// line (the record's own position, else `fallback_line`), the column's number and name, and
/// the cell.
fn check_numeric_cells(
    path: &Path,
    rec: &csv::StringRecord,
    header: &[String],
    numeric: &[bool],
    fallback_line: u64,
) -> Result<(), StudyError> {
    for (j, cell) in rec.iter().enumerate() {
        if numeric.get(j).copied().unwrap_or(false) && cell.parse::<f64>().is_err() {
            return Err(StudyError::Runs {
                path: path.to_path_buf(),
                line: rec.position().map_or(fallback_line, csv::Position::line),
                message: format!(
                    "column {} ({}) holds {cell:?}, not a number",
                    j + 1,
                    header.get(j).map_or("?", String::as_str)
                ),
            });
        }
    }
    Ok(())
}
