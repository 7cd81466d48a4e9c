//! # vscpid-output
//!
//! The one crash-safe output writer of vscpid: every file the CLI, the study crate and the
//! Python package write goes through it (see `docs/reliability.md`); and the one bounded
//! reader of the files they read.
//!
//! * [`AtomicFile`], [`write_bytes`], [`write_with`]: a file is written under a hidden temporary
//!   name in its final folder and renamed onto its final name once complete; special files and
//!   symbolic links are refused; with [`set_durable`] the file and then its folder are
//!   `fsync`ed. See the [`atomic`] module docs for exactly what is guaranteed.
//! * [`begin`], [`OutputDir`], [`Manifest`]: one run's results per output folder. A non-empty
//!   folder vscpid did not write is refused; the folder's `.vscpid-manifest.toml` says
//!   `complete = false` from [`begin`] on and `complete = true` (with the files, their SHA-256
//!   checksums, the command's inputs and the vscpid version) only when
//!   [`OutputDir::finish`] writes it, last; a rerun removes the previous run's files it does
//!   not rewrite; an advisory lock keeps a second writer out of the folder. See the [`folder`]
//!   module docs.
//! * [`input`]: every file vscpid reads (scenario, CSV reference, shard files, FMU resources)
//!   must be a regular file within a size limit; fifos and devices are refused before they are
//!   opened, and the errors name the file without quoting it.
//! * [`escape`]: the user's names in the Markdown and HTML files shown as text, never as
//!   markup.
//! * [`suggest`]: "did you mean" by edit distance for every name lookup, and numbers in
//!   messages with sensible precision.
//!
//! ```
//! use vscpid_output::{begin, write_bytes, Inputs, Manifest};
//!
//! let tmp = std::env::temp_dir().join(format!("vscpid-output-doc-{}", std::process::id()));
//! let out = tmp.join("out");
//! let folder = begin(&out, "example", Inputs::new().with("scenario", "paper-static"))?;
//! // A second writer is refused while the first holds the folder.
//! assert!(begin(&out, "example", Inputs::new()).is_err());
//! write_bytes(&out.join("result.csv"), b"a,b\n1,2\n")?;
//! folder.finish()?;
//! let m = Manifest::read(&out)?.expect("a manifest");
//! assert!(m.complete);
//! assert_eq!(m.files, ["result.csv"]);
//! std::fs::remove_dir_all(&tmp)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
mod error;
pub mod escape;
pub mod folder;
pub mod input;
mod ledger;
pub mod suggest;

pub use atomic::{
    check_output_path, durable, node_kind, prepare_output_dir, remove_stale_temporaries,
    set_durable, write_bytes, write_with, AtomicFile, TMP_PREFIX,
};
pub use error::OutputError;
pub use folder::{begin, Input, Inputs, Manifest, OutputDir, FORMAT, LOCK, MANIFEST};
pub use input::InputError;
