//! Crash-safe output files.
//!
//! Every file vscpid produces (the CLI, the study crate and the Python package alike) is written
//! to a hidden temporary name in the *same directory* (so the final `rename` never crosses a
//! file system) and renamed onto its final name only once it is complete. A failed or
//! interrupted write therefore never leaves a truncated file under the final name: the
//! temporary is removed when the [`AtomicFile`] is dropped without [`AtomicFile::commit`].
//!
//! # What is guaranteed
//!
//! * **Process failure** (an error, a panic, `Ctrl-C`, `kill -9`, running out of disk space):
//!   every final name holds either its previous complete content (or does not exist) or the new
//!   complete content, never a prefix. This needs no `fsync`: `rename(2)` replaces the name
//!   atomically, and data written by a process that dies is still in the kernel's page cache,
//!   which the kernel writes back as usual. A killed process may leave a hidden
//!   `.vscpid-tmp-<pid>-<n>-<name>` temporary behind; the final names are unaffected, and the
//!   next [`prepare_output_dir`] of that folder (which every [`crate::begin`] does) removes it
//!   ([`remove_stale_temporaries`]). On every error path of this process (a failed write,
//!   flush, `fsync` or rename) the temporary is removed before the error is returned.
//! * **Special files**: an output path that exists and is not a regular file (a directory, a
//!   symbolic link, a fifo, a socket, a block or character device) is refused with an error
//!   that says which, before anything is written; so a rename never replaces such a node and
//!   never follows a link. The same holds for the folder a file is written into when it lies
//!   inside an output folder prepared by [`prepare_output_dir`]: a symbolic link below it is
//!   refused (a link given as the output folder itself is the user's choice and is used).
//! * **Power loss or an operating-system crash** before the kernel has written the data back
//!   (typically within 5–30 s): by default nothing is promised about the files of the last
//!   seconds. Depending on the file system a final name may be missing, hold its previous
//!   content, or (on file systems that order the rename before the data) be empty or short.
//!   With [`set_durable`]`(true)` (the CLI's `--fsync`), [`AtomicFile::commit`] `fsync`s the
//!   temporary before the rename and, on Unix, the directory after it, so a committed file
//!   survives power loss complete under its final name. This costs one or two disk flushes
//!   per file (27 files for `vscpid reproduce`), which waits for the disk.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use crate::OutputError;

/// Distinguishes temporaries created by one process (several threads may write at once).
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Whether [`AtomicFile::commit`] `fsync`s (see the module docs).
static DURABLE: AtomicBool = AtomicBool::new(false);

/// Buffer size of the writer: CSVs are megabytes, so fewer, larger `write`s.
const BUFFER_BYTES: usize = 256 * 1024;

/// The name prefix of every temporary: `.vscpid-tmp-<pid>-<n>-<final name>`.
pub const TMP_PREFIX: &str = ".vscpid-tmp-";

/// Makes every later [`AtomicFile::commit`] of this process durable across power loss
/// (`fsync` of the file before, and of its directory after, the rename) or not (the default:
/// atomic with respect to process failure only). See the module docs.
pub fn set_durable(durable: bool) {
    DURABLE.store(durable, Ordering::Relaxed);
}

/// Whether commits are durable, see [`set_durable`].
pub fn durable() -> bool {
    DURABLE.load(Ordering::Relaxed)
}

/// A file being written under a temporary name; becomes `path` on [`AtomicFile::commit`].
#[derive(Debug)]
pub struct AtomicFile {
    /// The final name.
    path: PathBuf,
    /// The temporary name, in the same directory.
    tmp_path: PathBuf,
    /// `None` once the commit began.
    writer: Option<BufWriter<File>>,
    /// Whether the temporary has been renamed onto the final name.
    committed: bool,
}

/// The directory holding `path` (`.` for a bare name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

impl AtomicFile {
    /// Creates the temporary file for `path`. Fails when `path` exists and is not a regular
    /// file, when a symbolic link lies below a prepared output folder on the way to it, or when
    /// the directory does not exist or is not writable; the error names `path`.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let dir = parent_dir(path);
        let name = path.file_name().ok_or_else(|| OutputError::NoFileName {
            path: path.to_path_buf(),
        })?;
        check_output_path(path)?;
        check_no_link_below_root(dir)?;
        let tmp_path = dir.join(format!(
            "{TMP_PREFIX}{}-{}-{}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed),
            name.to_string_lossy(),
        ));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
            .map_err(|e| OutputError::io("cannot write", path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp_path,
            writer: Some(BufWriter::with_capacity(BUFFER_BYTES, file)),
            committed: false,
        })
    }

    /// The final name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes and renames the temporary onto the final name; when [`durable`], `fsync`s the
    /// file before and its directory after the rename. On any error the temporary is removed
    /// and the final name is left as it was.
    pub fn commit(mut self) -> Result<(), OutputError> {
        // On every error below `self` is dropped uncommitted, which removes the temporary.
        let writer = self.writer.take().ok_or_else(|| {
            OutputError::io(
                "cannot write",
                &self.path,
                io::Error::other("committed twice"),
            )
        })?;
        let file = writer
            .into_inner()
            .map_err(|e| OutputError::io("cannot write", &self.path, e.into_error()))?;
        let durable = durable();
        if durable {
            file.sync_all()
                .map_err(|e| OutputError::io("cannot write", &self.path, e))?;
        }
        drop(file);
        // The final name may have changed since `create` (another process): check again.
        check_output_path(&self.path)?;
        fs::rename(&self.tmp_path, &self.path)
            .map_err(|e| OutputError::io("cannot rename into", &self.path, e))?;
        self.committed = true;
        crate::ledger::note_written(&self.path);
        if durable {
            sync_dir(&self.path)
                .map_err(|e| OutputError::io("cannot sync the directory of", &self.path, e))?;
        }
        Ok(())
    }

    fn writer(&mut self) -> io::Result<&mut BufWriter<File>> {
        self.writer
            .as_mut()
            .ok_or_else(|| io::Error::other("AtomicFile already committed"))
    }
}

/// `fsync`s the directory holding `path`, which makes a rename in it durable (Unix; elsewhere
/// a no-op).
pub(crate) fn sync_dir(path: &Path) -> io::Result<()> {
    #[cfg(unix)]
    File::open(parent_dir(path))?.sync_all()?;
    #[cfg(not(unix))]
    let _ = path;
    Ok(())
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer()?.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.writer()?.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            // Not committed: the write, flush, sync or rename failed, or the file was
            // abandoned. Leave nothing behind (close the file first).
            drop(self.writer.take());
            let _ = fs::remove_file(&self.tmp_path);
        }
    }
}

/// Writes `path` atomically with `fill`; on any error (of `fill`, returned as it is, or of
/// the writer) nothing appears under `path`.
pub fn write_with<F, E>(path: &Path, fill: F) -> Result<(), E>
where
    F: FnOnce(&mut AtomicFile) -> Result<(), E>,
    E: From<OutputError>,
{
    let mut file = AtomicFile::create(path)?;
    fill(&mut file)?;
    Ok(file.commit()?)
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    write_with(path, |f| {
        f.write_all(bytes)
            .map_err(|e| OutputError::io("cannot write", path, e))
    })
}

/// Creates `dir` (and its parents) and checks that files can be written in it, so that an
/// unusable output folder fails before any simulation runs; removes the stale temporaries of
/// killed vscpid processes in it ([`remove_stale_temporaries`]); and records `dir` as an output
/// root, below which no symbolic link is followed. The error names `dir`.
pub fn prepare_output_dir(dir: &Path) -> Result<(), OutputError> {
    create_output_dir(dir)?;
    let probe = AtomicFile::create(&dir.join(".vscpid-write-probe")).map_err(|e| match e {
        OutputError::Io { source, .. } => OutputError::io("cannot write into", dir, source),
        other => other,
    })?;
    drop(probe); // removes the temporary
    remove_stale_temporaries(dir)?;
    add_root(dir);
    Ok(())
}

/// `NotADirectory` when `dir` exists and is neither a directory nor a link to one (a file, a
/// device such as `/dev/full`, a fifo).
pub(crate) fn refuse_non_directory(dir: &Path) -> Result<(), OutputError> {
    if let Ok(meta) = fs::symlink_metadata(dir) {
        let dir_or_link_to_dir = meta.is_dir() || (meta.file_type().is_symlink() && dir.is_dir());
        if !dir_or_link_to_dir {
            return Err(OutputError::NotADirectory {
                path: dir.to_path_buf(),
                kind: node_kind(&meta),
            });
        }
    }
    Ok(())
}

/// Creates `dir` (and its parents) after checking that it is not a file or special node and
/// that no symbolic link lies on the way from a prepared output root down to it.
pub(crate) fn create_output_dir(dir: &Path) -> Result<(), OutputError> {
    refuse_non_directory(dir)?;
    check_no_link_below_root(dir)?;
    fs::create_dir_all(dir)
        .map_err(|e| OutputError::io("cannot create output directory", dir, e))?;
    if !dir.is_dir() {
        return Err(OutputError::NotADirectory {
            path: dir.to_path_buf(),
            kind: fs::symlink_metadata(dir).map_or("special file", |m| node_kind(&m)),
        });
    }
    Ok(())
}

/// Output roots prepared by [`prepare_output_dir`] in this process.
static ROOTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn add_root(dir: &Path) {
    let mut roots = ROOTS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if !roots.iter().any(|r| r == dir) {
        roots.push(dir.to_path_buf());
    }
}

/// What kind of node `meta` describes, in words ("fifo (named pipe)", "symbolic link", ...).
pub fn node_kind(meta: &fs::Metadata) -> &'static str {
    let t = meta.file_type();
    if t.is_symlink() {
        return "symbolic link";
    }
    if t.is_dir() {
        return "directory";
    }
    if t.is_file() {
        return "regular file";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "fifo (named pipe)";
        }
        if t.is_socket() {
            return "socket";
        }
        if t.is_block_device() {
            return "block device";
        }
        if t.is_char_device() {
            return "character device";
        }
    }
    "special file"
}

/// Refuses an output file path that exists and is not a regular file (a directory, symbolic
/// link, fifo, socket or device: the error says which), so that a rename never replaces such a
/// node or follows a link. A missing path is fine.
pub fn check_output_path(path: &Path) -> Result<(), OutputError> {
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.is_file() => Ok(()),
        Ok(meta) => Err(OutputError::SpecialFile {
            path: path.to_path_buf(),
            kind: node_kind(&meta),
        }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(OutputError::io("cannot inspect output path", path, e)),
    }
}

/// For a `dir` inside a prepared output root: refuses a symbolic link on the way from the root
/// down to `dir` (the root itself may be a link). Directories outside every root are not
/// checked.
fn check_no_link_below_root(dir: &Path) -> Result<(), OutputError> {
    let roots = ROOTS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    for root in roots {
        let Ok(rest) = dir.strip_prefix(&root) else {
            continue;
        };
        let mut at = root.clone();
        for part in rest.components() {
            at.push(part);
            if fs::symlink_metadata(&at).is_ok_and(|m| m.file_type().is_symlink()) {
                return Err(OutputError::LinkInsideOutput { path: at, root });
            }
        }
    }
    Ok(())
}

/// Removes the temporaries in `dir` left by vscpid processes that no longer run: names
/// `.vscpid-tmp-<pid>-…`, and the older `.<name>.tmp-<pid>-<n>` (written by earlier versions
/// of the study crate), whose `<pid>` is not this process and not a running process. Whether a
/// process runs is read from `/proc/<pid>` (Linux); where `/proc` is missing nothing is
/// removed. Only regular files are removed. Returns the number removed.
pub fn remove_stale_temporaries(dir: &Path) -> Result<usize, OutputError> {
    let proc_fs = Path::new("/proc/self").exists();
    if !proc_fs {
        return Ok(0);
    }
    let me = std::process::id();
    let mut removed = 0;
    let list = |e| OutputError::io("cannot list", dir, e);
    for entry in fs::read_dir(dir).map_err(list)? {
        let entry = entry.map_err(list)?;
        let name = entry.file_name();
        let Some(pid) = temporary_pid(&name.to_string_lossy()) else {
            continue;
        };
        if pid == me || Path::new("/proc").join(pid.to_string()).exists() {
            continue;
        }
        let path = entry.path();
        if fs::symlink_metadata(&path).is_ok_and(|m| m.is_file()) {
            fs::remove_file(&path)
                .map_err(|e| OutputError::io("cannot remove stale temporary", &path, e))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Whether `name` is the name of a vscpid temporary (of any process, either name form).
pub(crate) fn is_temporary(name: &str) -> bool {
    temporary_pid(name).is_some()
}

/// The process id in a vscpid temporary's name, `None` for any other name.
fn temporary_pid(name: &str) -> Option<u32> {
    if let Some(rest) = name.strip_prefix(TMP_PREFIX) {
        // `<pid>-<n>-<name>`
        let mut parts = rest.splitn(3, '-');
        let pid = parts.next()?.parse().ok()?;
        parts.next()?.parse::<u64>().ok()?;
        parts.next().filter(|n| !n.is_empty())?;
        return Some(pid);
    }
    // `.<name>.tmp-<pid>-<n>`
    let stem = name.strip_prefix('.')?;
    let at = stem.rfind(".tmp-")?;
    if at == 0 {
        return None;
    }
    let (pid, n) = stem[at + 5..].split_once('-')?;
    n.parse::<u64>().ok()?;
    pid.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn committed_write_appears_complete() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_bytes(&path, b"hello").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"hello");
        assert_eq!(entries(dir.path()), vec!["a.txt".to_string()]);
    }

    #[test]
    fn failed_write_leaves_no_final_file_and_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("b.csv");
        let err = write_with(&path, |f| {
            f.write_all(b"partial,row\n")
                .map_err(|e| OutputError::io("cannot write", &path, e))?;
            Err(OutputError::io(
                "cannot write",
                &path,
                io::Error::other("simulated failure half-way"),
            ))
        })
        .unwrap_err();
        assert!(err.to_string().contains("b.csv"), "{err}");
        assert!(!path.exists());
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn failed_rewrite_keeps_the_previous_complete_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.txt");
        write_bytes(&path, b"old").unwrap();
        let _ = write_with(&path, |f| {
            f.write_all(b"new but incomplete")
                .map_err(|e| OutputError::io("cannot write", &path, e))?;
            Err(OutputError::io(
                "cannot write",
                &path,
                io::Error::other("boom"),
            ))
        });
        assert_eq!(fs::read(&path).unwrap(), b"old");
    }

    #[test]
    fn durable_commit_writes_the_same_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.txt");
        // Other tests run in parallel and use the default: only this test turns it on, and
        // the result must be identical either way.
        set_durable(true);
        let r = write_bytes(&path, b"durable");
        set_durable(false);
        r.unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"durable");
        assert_eq!(entries(dir.path()), vec!["e.txt".to_string()]);
    }

    #[test]
    fn dropped_file_is_removed() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.txt");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"x").unwrap();
        drop(f);
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn output_dir_under_a_regular_file_is_an_error_naming_it() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("plain");
        fs::write(&file, b"").unwrap();
        let out = file.join("sub");
        let err = prepare_output_dir(&out).unwrap_err();
        assert!(err.to_string().contains(&out.display().to_string()));
    }

    /// A pid with no running process (from the top of the pid range down).
    #[cfg(target_os = "linux")]
    fn dead_pid() -> u32 {
        (3_000_000..4_000_000u32)
            .rev()
            .find(|p| !Path::new("/proc").join(p.to_string()).exists())
            .unwrap()
    }

    #[cfg(unix)]
    fn mkfifo(path: &Path) {
        let ok = std::process::Command::new("mkfifo")
            .arg(path)
            .status()
            .unwrap()
            .success();
        assert!(ok, "mkfifo");
    }

    /// A fifo, a socket, a symbolic link (to a file and dangling) and a directory under an
    /// output name are refused with an error that says which; the node is left as it was and
    /// no temporary remains.
    #[cfg(unix)]
    #[test]
    fn special_files_and_links_are_refused_and_left_alone() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let outside = tempfile::tempdir().unwrap();
        let target = outside.path().join("precious.txt");
        fs::write(&target, b"keep me").unwrap();

        let fifo = dir.path().join("metrics.csv");
        mkfifo(&fifo);
        let e = format!("{}", write_bytes(&fifo, b"x").unwrap_err());
        assert!(e.contains("fifo") && e.contains("metrics.csv"), "{e}");
        assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());

        let link = dir.path().join("report.md");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let e = format!("{}", write_bytes(&link, b"x").unwrap_err());
        assert!(
            e.contains("symbolic link") && e.contains("report.md"),
            "{e}"
        );
        assert!(fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read(&target).unwrap(), b"keep me");

        let dangling = dir.path().join("gone.svg");
        std::os::unix::fs::symlink(outside.path().join("nothing"), &dangling).unwrap();
        let e = format!("{}", write_bytes(&dangling, b"x").unwrap_err());
        assert!(e.contains("symbolic link"), "{e}");
        assert!(!outside.path().join("nothing").exists());

        let sock = dir.path().join("s.csv");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        let e = format!("{}", write_bytes(&sock, b"x").unwrap_err());
        assert!(e.contains("socket"), "{e}");

        let sub = dir.path().join("a.csv");
        fs::create_dir(&sub).unwrap();
        let e = format!("{}", write_bytes(&sub, b"x").unwrap_err());
        assert!(e.contains("directory"), "{e}");
        assert!(sub.is_dir());

        let mut left = entries(dir.path());
        left.retain(|n| n.starts_with(TMP_PREFIX));
        assert!(left.is_empty(), "{left:?}");
        assert_eq!(entries(outside.path()), vec!["precious.txt".to_string()]);
    }

    /// Inside a prepared `--out`, a symbolic link on the way to a file is refused (nothing is
    /// written where it points); `--out` itself may be a link.
    #[cfg(unix)]
    #[test]
    fn links_below_the_output_root_are_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let outside = tempfile::tempdir().unwrap();
        let root = dir.path().join("out");
        prepare_output_dir(&root).unwrap();
        std::os::unix::fs::symlink(outside.path(), root.join("robustness")).unwrap();
        let e = format!(
            "{:#}",
            write_bytes(&root.join("robustness").join("runs.csv"), b"x").unwrap_err()
        );
        assert!(
            e.contains("symbolic link inside the output directory"),
            "{e}"
        );
        assert!(entries(outside.path()).is_empty());
        let e = format!(
            "{:#}",
            prepare_output_dir(&root.join("robustness")).unwrap_err()
        );
        assert!(e.contains("symbolic link"), "{e}");
        // A link given as the root itself is used.
        let real = dir.path().join("real");
        fs::create_dir(&real).unwrap();
        let alias = dir.path().join("alias");
        std::os::unix::fs::symlink(&real, &alias).unwrap();
        prepare_output_dir(&alias).unwrap();
        write_bytes(&alias.join("m.csv"), b"ok").unwrap();
        assert_eq!(fs::read(real.join("m.csv")).unwrap(), b"ok");
        // A fifo given as --out is refused, saying what it is.
        let fifo = dir.path().join("fifo-out");
        mkfifo(&fifo);
        let e = format!("{}", prepare_output_dir(&fifo).unwrap_err());
        assert!(e.contains("fifo"), "{e}");
    }

    /// A rename that fails (a directory appeared under the final name after the temporary was
    /// created) removes the temporary and leaves the directory.
    #[test]
    fn failed_rename_removes_the_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("late.csv");
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"data").unwrap();
        fs::create_dir(&path).unwrap();
        let e = format!("{}", f.commit().unwrap_err());
        assert!(e.contains("late.csv"), "{e}");
        assert!(path.is_dir());
        assert_eq!(entries(dir.path()), vec!["late.csv".to_string()]);
    }

    /// Temporaries are named `.vscpid-tmp-<pid>-<n>-<name>`.
    #[test]
    fn temporaries_are_named_recognisably() {
        let dir = tempfile::tempdir().unwrap();
        let f = AtomicFile::create(&dir.path().join("x.csv")).unwrap();
        let names = entries(dir.path());
        assert_eq!(names.len(), 1);
        let want = format!("{TMP_PREFIX}{}-", std::process::id());
        assert!(
            names[0].starts_with(&want) && names[0].ends_with("-x.csv"),
            "{names:?}"
        );
        assert_eq!(temporary_pid(&names[0]), Some(std::process::id()));
        drop(f);
        assert_eq!(temporary_pid(".vscpid-tmp-12-3-a-b.csv"), Some(12));
        assert_eq!(temporary_pid(".runs.csv.tmp-77-0"), Some(77));
        for other in [
            ".vscpid-tmp-x-1-a",
            ".vscpid-tmp-12-3-",
            ".hidden",
            "a.tmp-1-2",
            ".tmp-1-2",
        ] {
            assert_eq!(temporary_pid(other), None, "{other}");
        }
    }

    /// Preparing a folder removes the temporaries of dead vscpid processes (both name forms)
    /// and nothing else: not this process's, not a running process's, not other hidden files.
    #[cfg(target_os = "linux")]
    #[test]
    fn stale_temporaries_of_dead_processes_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let dead = dead_pid();
        let me = std::process::id();
        let stale = [
            format!("{TMP_PREFIX}{dead}-0-dynamic_paper_pid.csv"),
            format!(".runs.csv.tmp-{dead}-4"),
        ];
        let keep = [
            format!("{TMP_PREFIX}{me}-999999-mine.csv"),
            format!("{TMP_PREFIX}1-0-init.csv"),
            ".hidden".to_string(),
            "metrics.csv".to_string(),
        ];
        for n in stale.iter().chain(&keep) {
            fs::write(dir.path().join(n), b"x").unwrap();
        }
        prepare_output_dir(dir.path()).unwrap();
        let mut want: Vec<String> = keep.to_vec();
        want.sort();
        assert_eq!(entries(dir.path()), want);
    }
}
