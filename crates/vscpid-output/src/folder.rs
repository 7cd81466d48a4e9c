//! One run's results per output folder.
//!
//! Every command that writes a folder (the CLI's `run`, `reproduce` with its `robustness/`
//! study, `montecarlo`, `merge`, `claims`; the study crate's `run_study` and `merge`; the
//! Python package's `reproduce(out_dir=…)`, `montecarlo(out_dir=…)` and `merge`) opens it with
//! [`begin`] and closes it with [`OutputDir::finish`]:
//!
//! * [`begin`] refuses a **non-empty folder that vscpid did not write** (one without a
//!   [`MANIFEST`]), before anything is written into it, so a typo in the output path never
//!   mixes results into someone's files. It then creates the folder, takes its **advisory
//!   lock** (below), checks that it is writable, removes stale temporaries
//!   ([`crate::prepare_output_dir`]) and writes the manifest with `complete = false`, so
//!   results that a rerun has begun to replace are never taken for a complete run.
//! * While the command runs, every file committed by [`crate::AtomicFile`] below the folder is
//!   recorded.
//! * [`OutputDir::finish`] removes the files of the previous run that this run did not write
//!   (a rerun replaces the previous results as a whole: no metrics of a controller that is
//!   gone, no plot of a metric no longer studied), removes folders that became empty, and
//!   writes the manifest with the list of files, their SHA-256 checksums and `complete = true`,
//!   last. A command calls it only once nothing that could fail is left (its last line on
//!   standard output included), so `complete = true` means the command succeeded.
//! * A command that fails (an error or a panic) drops the [`OutputDir`], which writes the
//!   manifest with `complete = false` and every file of the previous and of this run, so the
//!   next run removes what it does not rewrite. A killed command leaves the `complete = false`
//!   manifest of [`begin`].
//!
//! # The lock
//!
//! From [`begin`] until [`OutputDir::finish`] returns or the [`OutputDir`] is dropped, the
//! folder's hidden lock file [`LOCK`] is held with an exclusive advisory lock
//! ([`std::fs::File::try_lock`]: `flock(2)` on Unix, `LockFileEx` on Windows). A second writer
//! into the same folder, in another process or in this one, is refused by [`begin`] with
//! [`OutputError::Busy`], which names the folder and the process id the first writer wrote
//! into the lock file. The operating system releases the lock when the process ends, however
//! it ends, so a killed writer never leaves the folder locked. The lock file stays in the
//! folder (removing it would let two writers lock two different files of the same name); it
//! is not listed in the manifest and a rerun does not count it as a foreign file. The lock is
//! advisory: it keeps vscpid writers apart, not other programs.
//!
//! # The manifest
//!
//! `.vscpid-manifest.toml`, readable TOML, format [`FORMAT`]:
//!
//! ```toml
//! format = "vscpid-output-2"
//! command = "run"
//! version = "0.1.0"          # the vscpid version that wrote the folder
//! complete = true
//! files = ["metrics.csv", "report.md"]
//!
//! [inputs]                   # what the command read, as it passed them
//! scenario = "paper-static"
//!
//! [sha256]                   # of each listed file, only in a complete manifest
//! "metrics.csv" = "3b1f…"
//! "report.md" = "9c0e…"
//! ```
//!
//! Manifests of the previous format (`vscpid-output-1`: no version, inputs or checksums) are
//! read as well, so a folder written by an earlier vscpid is rerun like any other.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File, OpenOptions, TryLockError};
use std::io::{Read as _, Seek as _, SeekFrom, Write as _};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest as _, Sha256};

use crate::atomic::{self, check_output_path, create_output_dir, prepare_output_dir};
use crate::ledger;
use crate::OutputError;

/// The manifest's file name, in the output folder.
pub const MANIFEST: &str = ".vscpid-manifest.toml";

/// The lock file's name, in the output folder (see the module docs).
pub const LOCK: &str = ".vscpid-lock";

/// The manifest's format identifier written.
pub const FORMAT: &str = "vscpid-output-2";

/// The previous format identifier, still read.
const FORMAT_1: &str = "vscpid-output-1";

/// The largest manifest read (a manifest lists a few dozen names).
const MAX_MANIFEST_BYTES: u64 = 1 << 20;

/// One input of a command, as recorded in the manifest's `[inputs]` table.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Input {
    /// One value, e.g. a scenario path or a seed.
    Text(String),
    /// Several values, e.g. the shard folders of a merge.
    List(Vec<String>),
}

/// The inputs a command records in its folder's manifest: a free table of names to values.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Inputs(BTreeMap<String, Input>);

impl Inputs {
    /// No inputs.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) the input `key` with one value.
    pub fn with(mut self, key: &str, value: impl Into<String>) -> Self {
        self.0.insert(key.to_string(), Input::Text(value.into()));
        self
    }

    /// Adds (or replaces) the input `key` with several values.
    pub fn with_list<I, S>(mut self, key: &str, values: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let v = values.into_iter().map(Into::into).collect();
        self.0.insert(key.to_string(), Input::List(v));
        self
    }

    /// Adds (or replaces) every input of `other`.
    pub fn extend(mut self, other: Inputs) -> Self {
        self.0.extend(other.0);
        self
    }

    /// The inputs by name.
    pub fn as_map(&self) -> &BTreeMap<String, Input> {
        &self.0
    }
}

/// The manifest of an output folder (see the module docs).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`FORMAT`] (or the previous format, when read from an older folder).
    pub format: String,
    /// The command that wrote the folder, e.g. `run` or `reproduce --robustness`.
    pub command: String,
    /// The vscpid version that wrote the folder (empty in the previous format).
    #[serde(default)]
    pub version: String,
    /// Whether that command completed. Only then are `files` one run's complete results.
    pub complete: bool,
    /// Files written, relative to the folder with `/` separators, sorted.
    pub files: Vec<String>,
    /// The command's inputs, as it passed them to [`begin`].
    #[serde(default)]
    pub inputs: BTreeMap<String, Input>,
    /// Lower-case hexadecimal SHA-256 of each file of `files`, in a complete manifest.
    #[serde(default)]
    pub sha256: BTreeMap<String, String>,
}

impl Manifest {
    /// Reads `dir`'s manifest: `None` when there is none. Fails when it is not a regular file,
    /// larger than a manifest can be, not valid TOML or of an unknown format.
    pub fn read(dir: &Path) -> Result<Option<Self>, OutputError> {
        let path = dir.join(MANIFEST);
        let meta = match fs::symlink_metadata(&path) {
            Ok(m) => m,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(OutputError::io("cannot read", &path, e)),
        };
        check_output_path(&path)?;
        let damaged = |message: String| OutputError::DamagedManifest {
            path: path.clone(),
            message,
        };
        if meta.len() > MAX_MANIFEST_BYTES {
            return Err(damaged(format!(
                "it is larger than {MAX_MANIFEST_BYTES} bytes, expected a vscpid manifest"
            )));
        }
        let mut text = String::new();
        File::open(&path)
            .and_then(|f| f.take(MAX_MANIFEST_BYTES).read_to_string(&mut text))
            .map_err(|e| OutputError::io("cannot read", &path, e))?;
        let m: Self = toml::from_str(&text).map_err(|e| damaged(e.message().to_string()))?;
        if m.format != FORMAT && m.format != FORMAT_1 {
            return Err(damaged(format!(
                "format {:?}, expected {FORMAT:?} or {FORMAT_1:?}",
                m.format
            )));
        }
        Ok(Some(m))
    }

    /// Writes the manifest into `dir` (atomically, durable when [`atomic::durable`]).
    pub fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let path = dir.join(MANIFEST);
        let text = toml::to_string(self).map_err(|e| {
            OutputError::io("cannot write", &path, std::io::Error::other(e.to_string()))
        })?;
        atomic::write_bytes(&path, text.as_bytes())
    }
}

/// An output folder being written by one command; see the module docs.
#[derive(Debug)]
pub struct OutputDir {
    root: PathBuf,
    command: String,
    inputs: BTreeMap<String, Input>,
    /// The files of the previous run (empty for a new folder).
    previous: Vec<String>,
    /// The locked lock file; the lock is released when it is closed.
    _lock: File,
    finished: bool,
}

/// Whether `name` is one of vscpid's own bookkeeping files (the lock, a temporary), which do
/// not make a folder someone else's.
fn bookkeeping(name: &str) -> bool {
    name == LOCK || atomic::is_temporary(name)
}

/// The previous run's files in `dir`: those its manifest lists, none for a missing or empty
/// folder. Refuses a non-empty folder without a manifest.
fn previous_files(dir: &Path) -> Result<Vec<String>, OutputError> {
    if let Some(m) = Manifest::read(dir)? {
        return Ok(m.files);
    }
    let mut names: Vec<String> = match fs::read_dir(dir) {
        Ok(entries) => entries
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !bookkeeping(n))
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
        // Not a directory, unreadable: said precisely by the checks that follow.
        Err(_) => Vec::new(),
    };
    if names.is_empty() {
        return Ok(Vec::new());
    }
    names.sort();
    let more = names.len().saturating_sub(3);
    names.truncate(3);
    Err(OutputError::ForeignFolder {
        path: dir.to_path_buf(),
        listing: format!(
            "{}{}",
            names.join(", "),
            if more > 0 {
                format!(" and {more} more")
            } else {
                String::new()
            }
        ),
    })
}

/// The process id the holder of the lock `file` wrote into it. The holder writes it just after
/// taking the lock, so an empty file is read again for a moment; `None` when it stays empty.
fn holder_pid(file: &File) -> Option<u32> {
    for _ in 0..20 {
        let mut text = String::new();
        let mut f = file;
        let read = f
            .seek(SeekFrom::Start(0))
            .and_then(|_| f.take(256).read_to_string(&mut text));
        let pid = read
            .ok()
            .and_then(|_| text.trim().strip_prefix("pid = ")?.parse().ok());
        if pid.is_some() {
            return pid;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    None
}

/// Opens and locks `dir`'s lock file; [`OutputError::Busy`] when another writer holds it.
fn lock(dir: &Path) -> Result<File, OutputError> {
    let path = dir.join(LOCK);
    check_output_path(&path)?;
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| OutputError::io("cannot open the lock file", &path, e))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            return Err(OutputError::Busy {
                path: dir.to_path_buf(),
                pid: holder_pid(&file),
            });
        }
        Err(TryLockError::Error(e)) => return Err(OutputError::io("cannot lock", &path, e)),
    }
    file.set_len(0)
        .and_then(|()| writeln!(file, "pid = {}", std::process::id()))
        .map_err(|e| OutputError::io("cannot write", &path, e))?;
    Ok(file)
}

/// Opens `dir` for the results of `command`, recording `inputs` in its manifest; see the
/// module docs. Fails (naming `dir`) when it cannot be created or written, is not empty and
/// holds no vscpid manifest, or is being written by another vscpid writer.
pub fn begin(dir: &Path, command: &str, inputs: Inputs) -> Result<OutputDir, OutputError> {
    // What `dir` is, first: a file or a device (`/dev/full`) is named as such, not through a
    // failed read of a manifest inside it.
    atomic::refuse_non_directory(dir)?;
    // Before anything is created: never a lock file in someone else's folder.
    previous_files(dir)?;
    create_output_dir(dir)?;
    let lock = lock(dir)?;
    prepare_output_dir(dir)?;
    // Under the lock: the manifest no other writer can change now.
    let previous = previous_files(dir)?;
    let out = OutputDir {
        root: dir.to_path_buf(),
        command: command.to_string(),
        inputs: inputs.0,
        previous,
        _lock: lock,
        finished: false,
    };
    // From here on the folder is marked incomplete until `finish`.
    out.manifest(
        false,
        out.previous.iter().cloned().collect(),
        BTreeMap::new(),
    )
    .write(dir)?;
    ledger::open(dir);
    Ok(out)
}

/// The lower-case hexadecimal SHA-256 of the file at `path`.
fn sha256_file(path: &Path) -> Result<String, OutputError> {
    let mut f = File::open(path).map_err(|e| OutputError::io("cannot read", path, e))?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 256 * 1024];
    loop {
        let n = f
            .read(&mut buf)
            .map_err(|e| OutputError::io("cannot read", path, e))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
    }
    Ok(hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect())
}

impl OutputDir {
    /// The folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Creates the folder `dir`, which must be the output folder or lie below it (e.g.
    /// `<out>/robustness`), refusing a symbolic link on the way, and removes stale
    /// temporaries in it.
    pub fn create_dir(&self, dir: &Path) -> Result<(), OutputError> {
        if dir != self.root && ledger::relative(&self.root, dir).is_none() {
            return Err(OutputError::OutsideFolder {
                path: dir.to_path_buf(),
                root: self.root.clone(),
            });
        }
        create_output_dir(dir)?;
        atomic::remove_stale_temporaries(dir)?;
        Ok(())
    }

    fn manifest(
        &self,
        complete: bool,
        files: BTreeSet<String>,
        sha256: BTreeMap<String, String>,
    ) -> Manifest {
        Manifest {
            format: FORMAT.into(),
            command: self.command.clone(),
            version: env!("CARGO_PKG_VERSION").into(),
            complete,
            files: files.into_iter().collect(),
            inputs: self.inputs.clone(),
            sha256,
        }
    }

    /// The files written so far (and forgets the folder).
    fn take_written(&self) -> BTreeSet<String> {
        let mut files = ledger::take(&self.root);
        files.remove(MANIFEST);
        files
    }

    /// Removes the previous run's files this run did not write (and folders that became
    /// empty), then writes the manifest with the files' checksums and `complete = true`, and
    /// releases the lock. Call it only when the command will succeed (see the module docs).
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.finished = true;
        let now = self.take_written();
        let result = self
            .replace_previous(&now)
            .and_then(|sha256| self.manifest(true, now.clone(), sha256).write(&self.root));
        if result.is_err() {
            // Not complete after all: list both runs' files, as a failed command does.
            let mut all = now;
            all.extend(self.previous.iter().cloned());
            let _ = self.manifest(false, all, BTreeMap::new()).write(&self.root);
        }
        result
    }

    /// Removes the previous run's files not in `now`; returns the checksums of `now`'s.
    fn replace_previous(
        &self,
        now: &BTreeSet<String>,
    ) -> Result<BTreeMap<String, String>, OutputError> {
        for old in self.previous.iter().filter(|f| !now.contains(*f)) {
            // Only names below the folder, only regular files (never a link or a folder).
            let Some(rel) = ledger::relative(&self.root, &self.root.join(old)) else {
                continue;
            };
            let path = self.root.join(&rel);
            if fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
                fs::remove_file(&path)
                    .map_err(|e| OutputError::io("cannot remove the previous run's", &path, e))?;
            }
            // Folders (e.g. `robustness/`) left empty.
            let mut dir = path.parent();
            while let Some(d) = dir.filter(|d| *d != self.root && d.starts_with(&self.root)) {
                if fs::remove_dir(d).is_err() {
                    break;
                }
                dir = d.parent();
            }
        }
        now.iter()
            .map(|f| Ok((f.clone(), sha256_file(&self.root.join(f))?)))
            .collect()
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.finished {
            // The command failed: the folder holds a mix of this and the previous run's files.
            let mut all = self.take_written();
            all.extend(self.previous.iter().cloned());
            let _ = self.manifest(false, all, BTreeMap::new()).write(&self.root);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::write_bytes;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    fn run(d: &Path) -> OutputDir {
        begin(d, "run", Inputs::new()).unwrap()
    }

    /// A rerun that writes fewer files removes the previous run's others (and a folder left
    /// empty), keeps files vscpid never listed, and marks the folder complete.
    #[test]
    fn a_rerun_replaces_the_previous_results_as_a_whole() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        let o = run(&d);
        write_bytes(&d.join("a.csv"), b"1").unwrap();
        write_bytes(&d.join("b.csv"), b"1").unwrap();
        o.create_dir(&d.join("sub")).unwrap();
        write_bytes(&d.join("sub").join("c.csv"), b"1").unwrap();
        o.finish().unwrap();
        let m = Manifest::read(&d).unwrap().unwrap();
        assert!(m.complete);
        assert_eq!(m.files, ["a.csv", "b.csv", "sub/c.csv"]);

        fs::write(d.join("notes.txt"), b"mine").unwrap();
        let o = run(&d);
        assert!(!Manifest::read(&d).unwrap().unwrap().complete);
        write_bytes(&d.join("a.csv"), b"2").unwrap();
        o.finish().unwrap();
        assert_eq!(names(&d), [LOCK, MANIFEST, "a.csv", "notes.txt"]);
        let m = Manifest::read(&d).unwrap().unwrap();
        assert_eq!((m.complete, m.files), (true, vec!["a.csv".to_string()]));
    }

    /// A non-empty folder without a manifest is refused, naming the folder and what it holds;
    /// nothing is written into it (not even the lock file).
    #[test]
    fn a_foreign_folder_is_refused() {
        let t = tempfile::tempdir().unwrap();
        fs::write(t.path().join("thesis.tex"), b"x").unwrap();
        let e = begin(t.path(), "run", Inputs::new()).unwrap_err();
        assert!(matches!(e, OutputError::ForeignFolder { .. }), "{e}");
        let e = e.to_string();
        assert!(
            e.contains("not empty (thesis.tex)")
                && e.contains(MANIFEST)
                && e.contains(&t.path().display().to_string()),
            "{e}"
        );
        assert_eq!(names(t.path()), ["thesis.tex"]);
    }

    /// A folder holding only vscpid's lock file (a first run that failed before its manifest,
    /// or whose manifest was removed) is not someone else's.
    #[test]
    fn a_lock_file_alone_does_not_make_a_folder_foreign() {
        let t = tempfile::tempdir().unwrap();
        fs::write(t.path().join(LOCK), b"pid = 1\n").unwrap();
        run(t.path()).finish().unwrap();
        assert!(Manifest::read(t.path()).unwrap().unwrap().complete);
    }

    /// A failed command leaves `complete = false` listing both runs' files; the next
    /// successful run removes those it does not write.
    #[test]
    fn a_failed_run_is_marked_incomplete_and_cleaned_by_the_next() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        let o = run(&d);
        write_bytes(&d.join("old.csv"), b"1").unwrap();
        o.finish().unwrap();
        let o = run(&d);
        write_bytes(&d.join("new.csv"), b"1").unwrap();
        drop(o); // an error
        let m = Manifest::read(&d).unwrap().unwrap();
        assert_eq!((m.complete, m.files.len()), (false, 2));
        assert!(m.sha256.is_empty());
        let o = run(&d);
        write_bytes(&d.join("third.csv"), b"1").unwrap();
        o.finish().unwrap();
        assert_eq!(names(&d), [LOCK, MANIFEST, "third.csv"]);
    }

    /// A manifest naming paths outside the folder (edited by hand) never removes them.
    #[test]
    fn listed_names_outside_the_folder_are_never_removed() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        fs::create_dir(&d).unwrap();
        let victim = t.path().join("victim.txt");
        fs::write(&victim, b"keep").unwrap();
        let m = Manifest {
            format: FORMAT.into(),
            command: "run".into(),
            version: String::new(),
            complete: true,
            files: vec!["../victim.txt".into(), victim.display().to_string()],
            inputs: BTreeMap::new(),
            sha256: BTreeMap::new(),
        };
        m.write(&d).unwrap();
        run(&d).finish().unwrap();
        assert_eq!(fs::read(&victim).unwrap(), b"keep");
    }

    /// The complete manifest records the version, the inputs and each file's SHA-256; it is
    /// readable TOML with the file list on one line.
    #[test]
    fn the_manifest_records_version_inputs_and_checksums() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        let inputs = Inputs::new()
            .with("scenario", "paper-static")
            .with_list("dirs", ["a", "b"]);
        let o = begin(&d, "merge", inputs).unwrap();
        write_bytes(&d.join("abc.txt"), b"abc").unwrap();
        o.finish().unwrap();
        let m = Manifest::read(&d).unwrap().unwrap();
        assert_eq!(m.format, FORMAT);
        assert_eq!(m.version, env!("CARGO_PKG_VERSION"));
        assert_eq!(
            m.inputs.get("scenario"),
            Some(&Input::Text("paper-static".into()))
        );
        assert_eq!(
            m.inputs.get("dirs"),
            Some(&Input::List(vec!["a".into(), "b".into()]))
        );
        // SHA-256("abc"), FIPS 180-2's first example.
        assert_eq!(
            m.sha256["abc.txt"],
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        let text = fs::read_to_string(d.join(MANIFEST)).unwrap();
        assert!(text.contains("complete = true\n"), "{text}");
        assert!(text.contains("files = [\"abc.txt\"]"), "{text}");
        assert!(text.contains("[sha256]"), "{text}");
    }

    /// A folder whose manifest has the previous format is rerun like any other.
    #[test]
    fn a_manifest_of_the_previous_format_is_read() {
        let t = tempfile::tempdir().unwrap();
        fs::write(t.path().join("old.csv"), b"1").unwrap();
        fs::write(
            t.path().join(MANIFEST),
            "format = \"vscpid-output-1\"\ncommand = \"run\"\ncomplete = true\n\
             files = [\"old.csv\"]\n",
        )
        .unwrap();
        let m = Manifest::read(t.path()).unwrap().unwrap();
        assert_eq!((m.format.as_str(), m.files.len()), (FORMAT_1, 1));
        run(t.path()).finish().unwrap();
        assert_eq!(names(t.path()), [LOCK, MANIFEST]);
        fs::write(t.path().join(MANIFEST), "format = \"other\"\n").unwrap();
        let e = Manifest::read(t.path()).unwrap_err().to_string();
        assert!(e.contains("is damaged") && e.contains(MANIFEST), "{e}");
    }

    /// While one writer holds a folder a second `begin` on it is refused, naming the folder and
    /// this process; it changes nothing there. After the first is dropped (or finished), a new
    /// `begin` succeeds.
    #[test]
    fn the_lock_refuses_a_second_writer_until_the_first_is_dropped() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        let first = run(&d);
        write_bytes(&d.join("a.csv"), b"1").unwrap();
        let before = fs::read(d.join(MANIFEST)).unwrap();
        let e = begin(&d, "run", Inputs::new()).unwrap_err();
        match &e {
            OutputError::Busy { path, pid } => {
                assert_eq!(path, &d);
                assert_eq!(*pid, Some(std::process::id()));
            }
            other => panic!("expected Busy, got {other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains(&d.display().to_string())
                && msg.contains(&format!("process {}", std::process::id())),
            "{msg}"
        );
        assert_eq!(fs::read(d.join(MANIFEST)).unwrap(), before);
        drop(first);
        let second = run(&d);
        // And after a finish.
        second.finish().unwrap();
        run(&d).finish().unwrap();
        let m = Manifest::read(&d).unwrap().unwrap();
        assert!(m.complete && m.files.is_empty(), "{m:?}");
    }

    /// A device or a file given as the folder is named as what it is (not "File exists" or a
    /// failed manifest read), and nothing is created.
    #[test]
    fn a_device_or_a_file_as_the_folder_is_refused_naming_what_it_is() {
        let t = tempfile::tempdir().unwrap();
        let file = t.path().join("notes.txt");
        fs::write(&file, "mine").unwrap();
        for (path, kind) in [
            (Path::new("/dev/full"), "character device"),
            (&file, "file"),
        ] {
            if !path.exists() {
                continue;
            }
            let e = begin(path, "test", Inputs::new())
                .err()
                .unwrap()
                .to_string();
            assert!(
                e.contains(&path.display().to_string()) && e.contains(kind),
                "{e}"
            );
            assert!(
                e.contains("not a directory") && !e.contains("File exists"),
                "{e}"
            );
        }
        assert_eq!(fs::read_to_string(&file).unwrap(), "mine");
        assert_eq!(fs::read_dir(t.path()).unwrap().count(), 1);
    }

    /// A subfolder must lie inside the open folder.
    #[test]
    fn create_dir_refuses_a_folder_outside() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        let o = run(&d);
        let e = o.create_dir(&t.path().join("elsewhere")).unwrap_err();
        assert!(matches!(e, OutputError::OutsideFolder { .. }), "{e}");
        assert!(!t.path().join("elsewhere").exists());
        o.create_dir(&d.join("robustness")).unwrap();
        assert!(d.join("robustness").is_dir());
    }

    /// A symbolic link as the lock file is refused (never followed).
    #[cfg(unix)]
    #[test]
    fn a_linked_lock_file_is_refused() {
        let t = tempfile::tempdir().unwrap();
        let d = t.path().join("out");
        run(&d).finish().unwrap();
        fs::remove_file(d.join(LOCK)).unwrap();
        std::os::unix::fs::symlink(t.path().join("elsewhere"), d.join(LOCK)).unwrap();
        let e = begin(&d, "run", Inputs::new()).unwrap_err().to_string();
        assert!(e.contains("symbolic link") && e.contains(LOCK), "{e}");
        assert!(!t.path().join("elsewhere").exists());
    }
}
