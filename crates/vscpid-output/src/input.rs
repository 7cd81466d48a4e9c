//! The one rule for every file vscpid reads: a scenario, a CSV reference, a shard's
//! `runs.csv` and `study.toml`, an FMU's `resources/` files.
//!
//! * The path must name a **regular file** (a link to one is followed). A fifo, socket, device
//!   or directory is refused from its metadata, *before* it is opened: opening a fifo would
//!   block until a writer appears, and `/dev/zero` would never end.
//! * The file must not exceed the reader's **size limit** ([`Limit`]). The size is checked from
//!   the metadata and again while reading (a file that grows after the check is cut off one
//!   byte past the limit and refused), so memory stays bounded whatever the file does.
//! * Errors name the path, what the file is for and what was expected; they never quote the
//!   file's content (a CSV reference pointing at a private file must not echo its first line).
//!
//! ```
//! use vscpid_output::input::{read_text, Limit};
//!
//! let e = read_text(std::path::Path::new("/dev/zero"), Limit::TEXT, "scenario file")
//!     .unwrap_err();
//! assert!(e.to_string().contains("/dev/zero"), "{e}");
//! assert!(e.to_string().contains("not a regular file"), "{e}");
//! ```

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::atomic::node_kind;

/// The largest file one reader takes, in bytes, with its name for messages.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// Bytes.
    pub bytes: u64,
}

impl Limit {
    /// 1 MiB: a text file describing something (a scenario, a shard's `study.toml`, an FMU's
    /// `vscpid.toml`); a complete scenario is about 3 kB.
    pub const TEXT: Self = Self { bytes: 1 << 20 };
    /// 256 MiB: a table of samples (a CSV reference: about 8 million rows of
    /// `time_s,position_m` at full `f64` precision).
    pub const TABLE: Self = Self { bytes: 256 << 20 };
    /// 64 GiB: a study's `runs.csv`, which is streamed, never held in memory (about 10⁸ runs of
    /// three controllers with every metric).
    pub const RUNS: Self = Self { bytes: 64 << 30 };

    /// The limit in words, e.g. `1 MiB`.
    pub fn describe(self) -> String {
        let b = self.bytes;
        if b >= 1 << 30 && b.is_multiple_of(1 << 30) {
            format!("{} GiB", b >> 30)
        } else if b >= 1 << 20 && b.is_multiple_of(1 << 20) {
            format!("{} MiB", b >> 20)
        } else {
            format!("{b} bytes")
        }
    }
}

/// What was wrong with a file that was to be read.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Problem {
    /// The path is not a regular file.
    NotRegular {
        /// What it is, e.g. "fifo (named pipe)".
        kind: &'static str,
    },
    /// The file is larger than the limit.
    TooLarge {
        /// The limit.
        limit: Limit,
    },
    /// A text file that is not UTF-8.
    NotText,
    /// The operating system's error (missing file, no permission, ...).
    Io {
        /// The operating system's message.
        message: String,
        /// Its kind (for callers that treat a missing file apart).
        kind: std::io::ErrorKind,
    },
}

/// A file that could not be read: the path, its role and what was wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot read the {what} {}: {}", path.display(), self.explain())]
pub struct InputError {
    /// The file.
    pub path: PathBuf,
    /// What the file is for, e.g. "CSV reference".
    pub what: &'static str,
    /// What was wrong.
    pub problem: Problem,
}

impl InputError {
    fn new(path: &Path, what: &'static str, problem: Problem) -> Self {
        Self {
            path: path.to_path_buf(),
            what,
            problem,
        }
    }

    fn io(path: &Path, what: &'static str, e: &std::io::Error) -> Self {
        Self::new(
            path,
            what,
            Problem::Io {
                message: e.to_string(),
                kind: e.kind(),
            },
        )
    }

    fn explain(&self) -> String {
        match &self.problem {
            Problem::NotRegular { kind } => {
                format!(
                    "it is a {kind}, not a regular file (a {} is read from a regular file)",
                    self.what
                )
            }
            Problem::TooLarge { limit } => format!(
                "it is larger than the {} limit of a {}",
                limit.describe(),
                self.what
            ),
            Problem::NotText => "it is not UTF-8 text".into(),
            Problem::Io { message, .. } => message.clone(),
        }
    }

    /// Whether the file does not exist.
    pub fn is_not_found(&self) -> bool {
        matches!(
            self.problem,
            Problem::Io {
                kind: std::io::ErrorKind::NotFound,
                ..
            }
        )
    }
}

/// Checks that `path` is a regular file within `limit`, from its metadata (never opening it).
///
/// # Errors
/// [`InputError`] naming the path and `what`: missing, not a regular file, too large.
pub fn check(
    path: &Path,
    limit: Limit,
    what: &'static str,
) -> Result<std::fs::Metadata, InputError> {
    let meta = std::fs::metadata(path).map_err(|e| InputError::io(path, what, &e))?;
    if !meta.is_file() {
        return Err(InputError::new(
            path,
            what,
            Problem::NotRegular {
                kind: node_kind(&meta),
            },
        ));
    }
    if meta.len() > limit.bytes {
        return Err(InputError::new(path, what, Problem::TooLarge { limit }));
    }
    Ok(meta)
}

/// A reader of a checked file that fails, naming the file, once more than its limit has been
/// read (the file grew after the check).
#[derive(Debug)]
pub struct BoundedReader {
    inner: std::io::Take<File>,
    path: PathBuf,
    what: &'static str,
    limit: Limit,
}

impl BoundedReader {
    /// The error this reader returns once the file has grown beyond its limit.
    pub fn too_large(&self) -> InputError {
        InputError::new(
            &self.path,
            self.what,
            Problem::TooLarge { limit: self.limit },
        )
    }
}

impl Read for BoundedReader {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if self.inner.limit() == 0 {
            return Err(std::io::Error::other(self.too_large()));
        }
        Ok(n)
    }
}

/// Opens `path` for streaming after [`check`]; the reader fails once more than `limit` bytes
/// have come out of it.
///
/// # Errors
/// As [`check`], or the operating system's error of `open`.
pub fn open(path: &Path, limit: Limit, what: &'static str) -> Result<BoundedReader, InputError> {
    check(path, limit, what)?;
    let file = File::open(path).map_err(|e| InputError::io(path, what, &e))?;
    Ok(BoundedReader {
        // One byte past the limit tells a file that grew after the check.
        inner: file.take(limit.bytes + 1),
        path: path.to_path_buf(),
        what,
        limit,
    })
}

/// Reads the whole of `path` (a regular file of at most `limit` bytes).
///
/// # Errors
/// As [`open`]; a read error; [`Problem::TooLarge`] when the file grew beyond `limit`.
pub fn read(path: &Path, limit: Limit, what: &'static str) -> Result<Vec<u8>, InputError> {
    let mut reader = open(path, limit, what)?;
    let mut bytes = Vec::new();
    match reader.read_to_end(&mut bytes) {
        Ok(_) => Ok(bytes),
        Err(e) if reader.inner.limit() == 0 => {
            drop(e);
            Err(reader.too_large())
        }
        Err(e) => Err(InputError::io(path, what, &e)),
    }
}

/// Reads the whole of `path` as UTF-8 text (a regular file of at most `limit` bytes).
///
/// # Errors
/// As [`read`]; [`Problem::NotText`] for bytes that are not UTF-8.
pub fn read_text(path: &Path, limit: Limit, what: &'static str) -> Result<String, InputError> {
    String::from_utf8(read(path, limit, what)?)
        .map_err(|_| InputError::new(path, what, Problem::NotText))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    #[test]
    fn a_regular_file_within_its_limit_is_read() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("a.txt");
        std::fs::write(&p, "hello").unwrap();
        assert_eq!(read_text(&p, Limit::TEXT, "test file").unwrap(), "hello");
        let e = read(&p, Limit { bytes: 4 }, "test file").unwrap_err();
        assert_eq!(
            e.problem,
            Problem::TooLarge {
                limit: Limit { bytes: 4 }
            }
        );
        assert!(e.to_string().contains("a.txt"), "{e}");
        assert!(
            e.to_string()
                .contains("larger than the 4 bytes limit of a test file"),
            "{e}"
        );
    }

    #[test]
    fn missing_and_non_text_files_name_the_path() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("missing.csv");
        let e = read(&p, Limit::TABLE, "CSV reference").unwrap_err();
        assert!(e.is_not_found());
        assert!(
            e.to_string().starts_with("cannot read the CSV reference "),
            "{e}"
        );
        assert!(e.to_string().contains("missing.csv"), "{e}");
        let p = t.path().join("bin");
        std::fs::write(&p, [0xff, 0xfe, 0x00]).unwrap();
        let e = read_text(&p, Limit::TEXT, "scenario file").unwrap_err();
        assert_eq!(e.problem, Problem::NotText);
    }

    /// A directory, a fifo and a never-ending device are refused at once, from their metadata:
    /// no blocking open, no growing buffer.
    #[cfg(unix)]
    #[test]
    fn special_files_are_refused_without_opening_them() {
        let t = tempfile::tempdir().unwrap();
        let fifo = t.path().join("fifo");
        assert!(std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success());
        let start = Instant::now();
        for (path, kind) in [
            (fifo.as_path(), "fifo (named pipe)"),
            (Path::new("/dev/zero"), "character device"),
            (t.path(), "directory"),
        ] {
            let e = read(path, Limit::TABLE, "CSV reference").unwrap_err();
            assert_eq!(e.problem, Problem::NotRegular { kind }, "{e}");
            let text = e.to_string();
            assert!(text.contains(&path.display().to_string()), "{text}");
            assert!(text.contains("not a regular file"), "{text}");
        }
        assert!(start.elapsed() < Duration::from_secs(5));
    }

    /// A file that grows past the limit after the check is cut off and refused.
    #[test]
    fn a_file_that_grew_after_the_check_is_refused() {
        let t = tempfile::tempdir().unwrap();
        let p = t.path().join("growing");
        std::fs::write(&p, "12345").unwrap();
        let mut r = open(&p, Limit { bytes: 6 }, "test file").unwrap();
        std::fs::write(&p, "123456789").unwrap();
        let mut out = Vec::new();
        let e = r.read_to_end(&mut out).unwrap_err();
        assert!(
            e.to_string().contains("larger than the 6 bytes limit"),
            "{e}"
        );
        assert!(out.len() <= 7);
    }
}
