//! The crate's error type.

use std::path::PathBuf;

use crate::folder::MANIFEST;

/// Everything that can go wrong while writing output. Every message names the path and says
/// what was expected there, so that a user can act on it without reading the code.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// A file or folder could not be created, read, written, renamed, synced or removed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was attempted: "cannot write", "cannot rename into", ...
        action: &'static str,
        /// The path it was attempted on.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// An output file path exists and is not a regular file.
    #[error(
        "refusing to write {path}: it exists and is a {kind}, not a regular file (vscpid only \
         creates or replaces regular files; remove it or choose another path)"
    )]
    SpecialFile {
        /// The output path.
        path: PathBuf,
        /// What it is, e.g. "fifo (named pipe)".
        kind: &'static str,
    },
    /// An output folder path exists and is not a directory (nor a link to one).
    #[error("output directory {path} exists and is a {kind}, not a directory")]
    NotADirectory {
        /// The output folder.
        path: PathBuf,
        /// What it is instead.
        kind: &'static str,
    },
    /// An output path has no file name (it ends in `..` or is a root).
    #[error("output path {path} has no file name")]
    NoFileName {
        /// The path.
        path: PathBuf,
    },
    /// A symbolic link lies on the way from an output folder down to a file written into it.
    #[error(
        "refusing to write into {path}: it is a symbolic link inside the output directory \
         {root} (vscpid does not follow links out of its output folder)"
    )]
    LinkInsideOutput {
        /// The link.
        path: PathBuf,
        /// The output folder it lies in.
        root: PathBuf,
    },
    /// A path given to write into an open output folder lies outside it.
    #[error("{path} is not inside the output folder {root} that is open for writing")]
    OutsideFolder {
        /// The path.
        path: PathBuf,
        /// The open output folder.
        root: PathBuf,
    },
    /// A non-empty folder without a vscpid manifest: someone else's files.
    #[error(
        "refusing to write into {path}: it is not empty ({listing}) and has no {MANIFEST}, so \
         vscpid did not write it; give a new or empty folder for the output (or empty this one)"
    )]
    ForeignFolder {
        /// The folder.
        path: PathBuf,
        /// The first few names in it, e.g. `thesis.tex and 2 more`.
        listing: String,
    },
    /// Another writer holds the folder's lock.
    #[error(
        "output folder {path} is in use by another vscpid writer{}; wait until it has \
         finished or choose another folder",
        pid.map_or(String::new(), |p| format!(" (process {p})"))
    )]
    Busy {
        /// The folder.
        path: PathBuf,
        /// The process id the first writer recorded in the lock file, when readable.
        pid: Option<u32>,
    },
    /// A manifest that cannot be read as one.
    #[error(
        "{path} is damaged: {message} (remove it, and the folder's results, to reuse the folder)"
    )]
    DamagedManifest {
        /// The manifest file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

impl OutputError {
    /// An [`OutputError::Io`].
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }
}
