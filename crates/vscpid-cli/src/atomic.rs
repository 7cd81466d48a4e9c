//! Crash-safe output files.
//!
//! Every file the CLI produces is written to a hidden temporary name in the *same directory*
//! (so the final `rename` never crosses a file system) and renamed onto its final name only
//! once it is complete. A failed or interrupted write therefore never leaves a truncated file
//! under the final name: the temporary is removed when the [`AtomicFile`] is dropped without
//! [`AtomicFile::commit`].
//!
//! # What is guaranteed
//!
//! * **Process failure** (an error, a panic, `Ctrl-C`, `kill -9`, running out of disk space):
//!   every final name holds either its previous complete content (or does not exist) or the new
//!   complete content, never a prefix. This needs no `fsync`: `rename(2)` replaces the name
//!   atomically, and data written by a process that dies is still in the kernel's page cache,
//!   which the kernel writes back as usual. An interrupted process may leave a hidden
//!   `.<name>.tmp-<pid>-<n>` temporary behind (`*.tmp` in `.gitignore`); the final names are
//!   unaffected.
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

use anyhow::{Context, Result};

/// Distinguishes temporaries created by one process (several threads may write at once).
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Whether [`AtomicFile::commit`] `fsync`s (see the module docs).
static DURABLE: AtomicBool = AtomicBool::new(false);

/// Buffer size of the writer: CSVs are megabytes, so fewer, larger `write`s.
const BUFFER_BYTES: usize = 256 * 1024;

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
    /// `None` once committed.
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Creates the temporary file for `path`. Fails when the directory does not exist or is not
    /// writable; the error names `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = path
            .file_name()
            .with_context(|| format!("output path {} has no file name", path.display()))?;
        let tmp_path = dir.join(format!(
            ".{}.tmp-{}-{}",
            name.to_string_lossy(),
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp_path,
            writer: Some(BufWriter::with_capacity(BUFFER_BYTES, file)),
        })
    }

    /// Flushes and renames the temporary onto the final name; when [`durable`], `fsync`s the
    /// file before and its directory after the rename.
    pub fn commit(mut self) -> Result<()> {
        let writer = self.writer.take().expect("AtomicFile committed twice");
        let file = writer
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        let durable = durable();
        if durable {
            file.sync_all()
                .with_context(|| format!("cannot write {}", self.path.display()))?;
        }
        drop(file);
        fs::rename(&self.tmp_path, &self.path)
            .with_context(|| format!("cannot rename into {}", self.path.display()))?;
        if durable {
            sync_dir(&self.path)
                .with_context(|| format!("cannot sync the directory of {}", self.path.display()))?;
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
fn sync_dir(path: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        File::open(dir)?.sync_all()?;
    }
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
        if self.writer.take().is_some() {
            // Not committed: the write failed or was abandoned. Leave nothing behind.
            let _ = fs::remove_file(&self.tmp_path);
        }
    }
}

/// Writes `path` atomically with `fill`; on any error nothing appears under `path`.
pub fn write_with<F>(path: &Path, fill: F) -> Result<()>
where
    F: FnOnce(&mut AtomicFile) -> Result<()>,
{
    let mut file = AtomicFile::create(path)?;
    fill(&mut file).with_context(|| format!("cannot write {}", path.display()))?;
    file.commit()
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_with(path, |f| f.write_all(bytes).map_err(Into::into))
}

/// Creates `dir` (and its parents) and checks that files can be written in it, so that an
/// unusable `--out` fails before any simulation runs. The error names `dir`.
pub fn prepare_output_dir(dir: &Path) -> Result<()> {
    fs::create_dir_all(dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    if !dir.is_dir() {
        anyhow::bail!("output path {} is not a directory", dir.display());
    }
    let probe = AtomicFile::create(&dir.join(".vscpid-write-probe"))
        .with_context(|| format!("output directory {} is not writable", dir.display()))?;
    drop(probe); // removes the temporary
    Ok(())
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
            f.write_all(b"partial,row\n")?;
            anyhow::bail!("simulated failure half-way")
        })
        .unwrap_err();
        assert!(format!("{err:#}").contains("b.csv"));
        assert!(!path.exists());
        assert!(entries(dir.path()).is_empty());
    }

    #[test]
    fn failed_rewrite_keeps_the_previous_complete_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.txt");
        write_bytes(&path, b"old").unwrap();
        let _ = write_with(&path, |f| {
            f.write_all(b"new but incomplete")?;
            anyhow::bail!("boom")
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
        assert!(format!("{err:#}").contains(&out.display().to_string()));
    }
}
